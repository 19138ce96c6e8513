// `swingspin calibrate`: sensor-to-segment calibration of the sensor on the
// upper arm (core/segment_calibration.hpp), walking a person through it:
//  1. the static pose: "stand upright with the arm hanging at the side,
//     palm facing in, and keep still", a countdown, then a window of
//     --static-s seconds with a progress bar; the window starts again
//     (and says so) whenever a sensor turns further than the stillness
//     limit from where the window began, or the core finds its spread too
//     large;
//  2. with --functional, the movement: forward flexion in the sagittal
//     plane to about 90 deg and back down, with its progress (the angle
//     reached); the flexion axis fixes the heading, which the static pose
//     cannot see;
//  3. calibrate_static / refine_with_flexion, the mounting found and the
//     quality figures printed, and the file saved (readout_io's
//     save_calibration) for `swingspin readout --calibration FILE`.
// On the simulated rig the model performs the pose and the movement itself
// (SampleSource::perform), so the command runs end to end without a
// person, and the mounting found is compared with the true (injected) one.
//
// Threading: single-threaded; not real-time (prompts, files).
#pragma once

#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>

#include "sensor_source.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/segment_calibration.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct CalibrateOptions {
  std::string rig_path;  ///< empty: the default rig
  SourceOptions source;
  std::string output_path = "calibration.toml";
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

// --- the procedure, public for the tests -------------------------------------------

struct CalibrationProcedure {
  double static_s = 3.0;
  double countdown_s = 3.0;
  double timeout_s = 60.0;
  bool functional = false;
  /// Stillness limits, minimum samples, the reference pose and the nominal
  /// mountings (core); up_world is taken from the source.
  CalibrationOptions core;
  /// Movement complete (a person): at least this flexion, then back within
  /// return_deg of the start.
  double flexion_target_deg = 60.0;
  double return_deg = 15.0;
  bool tty = false;  ///< redraw progress bars in place
};

struct CalibrationOutcome {
  SegmentCalibration calibration;
  /// Windows started again because the sensor moved.
  std::size_t static_restarts = 0;
  /// Simulated rig: the angle between the mounting found and the true one.
  std::optional<double> true_mounting_error_rad;
};

/// Runs the steps on `source`, writing prompts and progress to `out`.
/// Errors: out_of_range when a step does not succeed within timeout_s
/// (saying why: moving, too small a movement), the core's errors, the
/// source's; an interrupted run (Ctrl-C) gives out_of_range "interrupted".
Result<CalibrationOutcome> run_calibration(SampleSource& source,
                                           const CalibrationProcedure& procedure, std::FILE* out);

/// The report printed after a calibration: the mounting (w first), how it
/// differs from the nominal one, the thorax in the world, the quality
/// figures, and on the simulated rig the error against the truth.
std::string describe_calibration(const CalibrationOutcome& outcome,
                                 const Rotation& q_humerus_imu_nominal);

}  // namespace swingspin::app
