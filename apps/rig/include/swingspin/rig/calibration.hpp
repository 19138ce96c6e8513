// The sensor-to-segment calibration procedure (core/segment_calibration.hpp)
// on a sample source, step by step, as a person does it:
//  1. the static pose (arm hanging at the side, palm facing in, still): a
//     countdown, then a window of static_s seconds of sensor time; the
//     window starts again whenever a sensor turns further than the
//     stillness limit from where the window began, or the core finds its
//     spread too large;
//  2. with `functional`, the movement: forward flexion in the sagittal
//     plane to about 90 deg and back down; the flexion axis fixes the
//     heading, which the static pose cannot see;
//  3. calibrate_static / refine_with_flexion give the mounting and its
//     quality figures.
// On the simulated rig the model performs the pose and the movement itself
// (SampleSource::perform), so the procedure runs end to end without a
// person, and the mounting found is compared with the true (injected) one.
//
// What to tell the person comes out through a CalibrationObserver: the
// command line prints prompts and progress bars (apps/swingspin), another
// program shows them its own way.
//
// Threading: single-threaded; not real-time (waits on the wall clock for
// the countdowns).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/segment_calibration.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

struct CalibrationProcedure {
  double static_s = 3.0;     ///< the still window (sensor time)
  double countdown_s = 3.0;  ///< before each step (wall time); 0: none
  /// Give up a step after this long (sensor time) without success.
  double timeout_s = 60.0;
  bool functional = false;
  /// Stillness limits, minimum samples, the reference pose and the nominal
  /// mountings (core); up_world is taken from the source.
  CalibrationOptions core;
  /// Movement complete (a person): at least this flexion, then back within
  /// return_deg of the start.
  double flexion_target_deg = 60.0;
  double return_deg = 15.0;
};

struct CalibrationOutcome {
  SegmentCalibration calibration;
  /// Windows started again because the sensor moved.
  std::size_t static_restarts = 0;
  /// Simulated rig: the angle between the mounting found and the true one.
  std::optional<double> true_mounting_error_rad;
};

enum class CalibrationStep : std::uint8_t {
  reference_pose,  ///< step 1: the static pose
  flexion,         ///< step 2: the functional movement
};

/// What the procedure tells whoever does it. Every call comes from
/// run_calibration's thread.
class CalibrationObserver {
 public:
  CalibrationObserver() = default;
  CalibrationObserver(const CalibrationObserver&) = delete;
  CalibrationObserver& operator=(const CalibrationObserver&) = delete;
  CalibrationObserver(CalibrationObserver&&) = delete;
  CalibrationObserver& operator=(CalibrationObserver&&) = delete;
  virtual ~CalibrationObserver() = default;

  /// A step begins: the person takes the pose or makes the movement (the
  /// simulated rig does it itself when `rig_performs`).
  virtual void step_started(CalibrationStep step, const CalibrationProcedure& procedure,
                            bool rig_performs) = 0;
  /// The countdown before a step: once a second, the whole seconds left.
  virtual void countdown(int seconds_left) = 0;
  /// The still window so far: `held_s` of `static_s` seconds.
  virtual void holding(double held_s, double static_s) = 0;
  /// A sensor turned `moved_rad` from where the window began (more than
  /// `limit_rad`): the window starts again.
  virtual void sensor_moved(double moved_rad, double limit_rad) = 0;
  /// The window was long enough but the core found it not still enough
  /// (`why`: its message): the window starts again.
  virtual void spread_too_large(const std::string& why) = 0;
  /// The still window is complete: `samples` over `held_s`.
  virtual void held_still(std::size_t samples, double held_s) = 0;
  /// The movement so far: the angle turned from the reference pose now and
  /// at its highest; `raised` once the highest reached the target.
  virtual void flexing(double now_rad, double peak_rad, bool raised) = 0;
  /// The movement is complete: `samples`, the highest angle.
  virtual void movement_done(std::size_t samples, double peak_rad) = 0;
  /// A step ends, done or failed (a progress display closes its line).
  virtual void step_finished(CalibrationStep step) = 0;
  /// Asked between polls: true ends the procedure (Ctrl-C).
  [[nodiscard]] virtual bool stop_requested() { return false; }
};

/// The message of the error run_calibration gives when stopped.
inline constexpr std::string_view kCalibrationInterrupted = "interrupted";

/// Runs the steps on `source`. Errors: out_of_range when a step does not
/// succeed within timeout_s (saying why: moving, too small a movement, the
/// window started again N times), the core's errors, the source's; a
/// recording that ends first; out_of_range kCalibrationInterrupted when the
/// observer asks to stop.
Result<CalibrationOutcome> run_calibration(SampleSource& source,
                                           const CalibrationProcedure& procedure,
                                           CalibrationObserver& observer);

}  // namespace swingspin::rig
