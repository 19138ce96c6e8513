// Mirror mode: the model follows a student's arm. The student's
// q_thorax_humerus (a sensor's sample through the readout pipeline) is the
// target; every control tick the tracking law (core/tracking.hpp) moves the
// model's joints one step towards its IK solution, within every joint's
// speed and acceleration limits, and streams the command to the session's
// controller (Controller::stream_command), whose tick checks and writes it.
//
// States (MirrorState):
//  - waiting_for_sample: no sample yet; the model holds.
//  - following: samples arrive; the model tracks them. Out of the model's
//    reach it goes to the nearest reachable pose and status() says clamped,
//    with the distance; back in reach it follows again, without a jump
//    (the law never jumps).
//  - holding: the sensor is stale (the driver says so), its link is lost
//    (set_link_lost), or no sample came for stale_after_s of rig time: the
//    model brakes to rest within its limits and holds. When samples return
//    after a gap of at most long_gap_s it moves to the new target within
//    its limits; after a longer gap it waits for a key:
//  - waiting_for_key: holding until resume() (the person checks the
//    student is ready); then it follows from where it stands.
//  - stopped / fault: the controller latched an e-stop (the input, Ctrl-C,
//    request_stop) or a fault; the model holds where the stop froze it. The
//    session's recover() and then restart() follow again.
//
// Threading and context: one thread. The constructor is setup-time
// (allocates the sample history); on_sample(), set_link_lost() and tick()
// are real-time safe (no allocation, no lock, no exception: tick() runs the
// tracking law and one RigSession::tick()); resume() too; status() and
// restart() are display/setup-time (status() reads the measured pose).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "swingspin/core/tracking.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {

enum class MirrorState : std::uint8_t {
  waiting_for_sample,
  following,
  holding,
  waiting_for_key,
  stopped,
  fault,
};
std::string_view to_string(MirrorState state) noexcept;

enum class HoldReason : std::uint8_t { none, stale_sensor, no_samples, link_lost };
std::string_view to_string(HoldReason reason) noexcept;

struct MirrorOptions {
  /// The law's tuning (period_s is taken from the session's rate).
  TrackingOptions tracking;
  /// No new sample for this long (rig seconds): hold (3 periods of a
  /// 100 Hz sensor, and a margin).
  double stale_after_s = 0.05;
  /// A gap in the samples longer than this (rig seconds): wait for a key
  /// before following again. The documented threshold: 1 s, about what a
  /// student moves through at a teaching pace in a gap (90 deg at
  /// 90 deg/s): more than that and the model's run to the new pose would
  /// surprise the class.
  double long_gap_s = 1.0;
  /// Samples kept for the lag estimate (about 2.5 s at 100 Hz).
  std::size_t history = 256;
};

struct MirrorStatus {
  MirrorState state = MirrorState::waiting_for_sample;
  HoldReason hold_reason = HoldReason::none;
  double t_s = 0.0;             ///< rig time
  std::optional<double> age_s;  ///< of the newest sample, rig time
  double last_gap_s = 0.0;      ///< the longest gap seen since following again
  bool clamped = false;         ///< the target is out of the model's reach
  double clamp_distance_rad = 0.0;
  bool damped = false;                    ///< near a singular pose: the damped IK step
  std::optional<Rotation> student;        ///< the newest sample's q_thorax_humerus
  Rotation model = Rotation::identity();  ///< measured (the command on hobby servos)
  /// Student to model, measured (none before a sample).
  std::optional<double> error_rad;
  /// How far the model is behind: the age of the recent sample nearest the
  /// model's pose (none while the student keeps still: then it means
  /// nothing).
  std::optional<double> lag_s;
  JointAngles command_rad{};
  JointAngles speed_rad_s{};
  ControllerState controller = ControllerState::idle;
};

class Mirror {
 public:
  /// `session` must outlive the mirror and be idle (no move running).
  Mirror(RigSession& session, const MirrorOptions& options);

  /// A student's sample (its time on the source's clock, for the speed
  /// estimate; its arrival is taken on the rig's clock, less `age_s`, how
  /// old it already was when it arrived: a remote station's latency, so
  /// that the staleness, the age and the lag count it). Real-time safe.
  void on_sample(const Rotation& q_thorax_humerus, double source_t_s, bool stale,
                 double age_s = 0.0) noexcept;
  /// The source's link is lost (true) or back (false). Real-time safe.
  void set_link_lost(bool lost) noexcept { link_lost_ = lost; }
  /// One control tick. Real-time safe.
  void tick() noexcept;
  /// The key after a long gap: follow again. False when not waiting.
  bool resume() noexcept;
  /// After RigSession::recover(): the tracker restarts from the controller's
  /// command and follows the samples again (from waiting_for_key when the
  /// gap grew long meanwhile). Setup-time.
  void restart() noexcept;
  [[nodiscard]] MirrorState state() const noexcept { return state_; }
  [[nodiscard]] const OrientationTracker& tracker() const noexcept { return tracker_; }
  [[nodiscard]] MirrorStatus status() const;
  [[nodiscard]] const MirrorOptions& options() const noexcept { return options_; }

 private:
  struct Kept {
    double arrival_s = 0.0;
    Rotation q = Rotation::identity();
  };
  void enter_hold(HoldReason why) noexcept;

  RigSession& session_;
  MirrorOptions options_;
  OrientationTracker tracker_;
  MirrorState state_ = MirrorState::waiting_for_sample;
  HoldReason hold_reason_ = HoldReason::none;
  bool link_lost_ = false;
  // The newest sample.
  bool have_sample_ = false;
  bool pending_ = false;  ///< not yet given to the tracker
  bool newest_stale_ = false;
  Rotation newest_ = Rotation::identity();
  double newest_arrival_s_ = 0.0;
  double newest_source_t_s_ = 0.0;
  double previous_arrival_s_ = 0.0;
  double previous_source_t_s_ = 0.0;
  double last_gap_s_ = 0.0;
  double hold_started_s_ = 0.0;
  std::vector<Kept> history_;  ///< ring, allocated once
  std::size_t history_next_ = 0;
  std::size_t history_count_ = 0;
};

}  // namespace swingspin::rig
