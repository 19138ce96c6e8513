// `swingspin calibrate`: sensor-to-segment calibration of the sensor on the
// upper arm, walking a person through the rig layer's procedure
// (swingspin/rig/calibration.hpp): the prompts ("stand upright with the arm
// hanging at the side, palm facing in, and keep still"), the countdowns,
// the progress bars (redrawn in place on a terminal, a line at each quarter
// elsewhere), the report of the mounting found, and the file saved
// (readout_io's save_calibration) for `swingspin readout --calibration
// FILE`. On the simulated rig the model performs the pose and the movement
// itself.
//
// Threading: single-threaded; not real-time (prompts, files).
#pragma once

#include <cstdio>
#include <string>

#include "swingspin/core/rotation.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/calibration.hpp"
#include "swingspin/rig/source_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct CalibrateOptions {
  std::string rig_path;  ///< empty: the default rig
  rig::SourceOptions source;
  std::string output_path = "calibration.toml";
  bool force = false;  ///< --force: replace an existing output file
  bool functional = false;
  double static_s = 3.0;     ///< the still window (sensor time)
  double countdown_s = 3.0;  ///< before each step (wall time); 0: none
  /// Give up a step after this long (sensor time) without success.
  double timeout_s = 60.0;
};

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& options);
/// Exit status: 0 when saved; 1 when the rig file (--hardware without
/// [devices.sensor] included), the sensor, the calibration (never still,
/// movement too small, ...), the file or --save-bno055-profile (after the
/// calibration file is saved) fails; 2 for options that conflict; 130 after
/// Ctrl-C (nothing saved).
int run_calibrate(const CalibrateOptions& options);

/// The procedure's prompts and progress for a person, written to `out`; a
/// terminal (`tty`) gets its progress bars redrawn in place. Ctrl-C (the
/// readout's signal flag) stops the procedure.
class CalibrationPrinter final : public rig::CalibrationObserver {
 public:
  CalibrationPrinter(std::FILE* out, bool tty) : out_(out), tty_(tty) {}

  void step_started(rig::CalibrationStep step, const rig::CalibrationProcedure& procedure,
                    bool rig_performs) override;
  void countdown(int seconds_left) override;
  void holding(double held_s, double static_s) override;
  void sensor_moved(double moved_rad, double limit_rad) override;
  void spread_too_large(const std::string& why) override;
  void held_still(std::size_t samples, double held_s) override;
  void flexing(double now_rad, double peak_rad, bool raised) override;
  void movement_done(std::size_t samples, double peak_rad) override;
  void step_finished(rig::CalibrationStep step) override;
  [[nodiscard]] bool stop_requested() override;

 private:
  /// The progress bar at `fraction`, with `text` after it.
  void bar(double fraction, const std::string& text);
  /// Ends the bar's line (before a message, or when done).
  void end_line();

  std::FILE* out_;
  bool tty_;
  bool shown_ = false;
  int last_quarter_ = -1;
  drivers::SystemClock wall_;
  double drawn_s_ = 0.0;
};

/// The report printed after a calibration: the mounting (w first), how it
/// differs from the nominal one, the thorax in the world, the quality
/// figures, and on the simulated rig the error against the truth.
std::string describe_calibration(const rig::CalibrationOutcome& outcome,
                                 const Rotation& q_humerus_imu_nominal);

}  // namespace swingspin::app
