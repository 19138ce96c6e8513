// `swingspin sim --student-arm ... --track-report FILE`: the tracking
// figure over the pseudo-terminals. The sim knows both true poses, the
// student arm's servos and the model's, so it can tell how well `mirror`
// (another process, through the real BNO055 and servo drivers) makes the
// model follow the student: the rms angle between the two poses at the
// same instant, and the lag (the shift of the student's path that lines it
// up best with the model's), as tests/rig/mirror_test.cpp measures them in
// process.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::rig {
class SimDevices;
}

namespace swingspin::app {

/// Both true poses at one instant (steady clock, s).
struct TrackPoseSample {
  double t_s = 0.0;
  Rotation student = Rotation::identity();  ///< q_thorax_humerus of the student arm
  Rotation model = Rotation::identity();    ///< the model's
  /// The model's servo controller received bytes since the previous sample
  /// (something drives it).
  bool driven = false;
};

struct TrackFigures {
  std::size_t samples = 0;      ///< in the window
  double window_start_s = 0.0;  ///< the window, from the first sample
  double window_end_s = 0.0;
  double rms_error_deg = 0.0;  ///< model against student at the same instant
  double max_error_deg = 0.0;
  double lag_s = 0.0;           ///< the best shift, in [0, max_lag_s], 1 ms steps
  double rms_at_lag_deg = 0.0;  ///< the rms error after that shift
};

/// The figures over the time the model was driven, after its first
/// `settle_s` (samples in time order). nullopt: no driven sample past it.
std::optional<TrackFigures> track_figures(const std::vector<TrackPoseSample>& samples,
                                          double settle_s = 1.0, double max_lag_s = 0.3);

/// The JSON object the report file holds (schema 1, event "track_report").
std::string track_report_json(const std::optional<TrackFigures>& figures,
                              std::size_t samples_taken);

/// Samples both simulators' true poses every `period_s` on its own thread
/// (not a control tick: it allocates as the record grows).
class TrackRecorder {
 public:
  TrackRecorder(const Mechanism& mechanism, rig::SimDevices& model, rig::SimDevices& student,
                double period_s = 0.01);
  TrackRecorder(const TrackRecorder&) = delete;
  TrackRecorder& operator=(const TrackRecorder&) = delete;
  TrackRecorder(TrackRecorder&&) = delete;
  TrackRecorder& operator=(TrackRecorder&&) = delete;
  ~TrackRecorder();

  /// A copy of what was sampled so far.
  [[nodiscard]] std::vector<TrackPoseSample> samples() const;
  void stop();

 private:
  void run();

  Mechanism mechanism_;
  rig::SimDevices& model_;
  rig::SimDevices& student_;
  double period_s_;
  mutable std::mutex mutex_;
  std::vector<TrackPoseSample> samples_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Writes `json` to `path` whole (a temporary file renamed over it, so a
/// reader never sees half a report). Returns an error message, or empty.
std::string write_report_file(const std::string& path, const std::string& json);

}  // namespace swingspin::app
