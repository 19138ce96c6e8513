#include "swingspin/rig/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

constexpr double kIdle_s = 0.005;  ///< between polls of a paced source

Error interrupted() {
  return Error{ErrorCode::out_of_range, std::string(kCalibrationInterrupted)};
}

/// One poll; a paced source then gets a short rest.
Status pump(SampleSource& source, std::vector<SourceSample>& batch, CalibrationObserver& observer) {
  if (observer.stop_requested()) {
    return interrupted();
  }
  batch.clear();
  if (Status st = source.poll(batch); !st) {
    return st;
  }
  if (batch.empty() && source.status().finished) {
    return Error{ErrorCode::out_of_range, "the recording ended before the step was done"};
  }
  if (source.paced()) {
    drivers::SystemClock wall;
    wall.sleep_until(wall.now_s() + kIdle_s);
  }
  return {};
}

/// Waits `seconds` of wall time with a countdown, keeping the source read.
Status countdown(SampleSource& source, double seconds, CalibrationObserver& observer) {
  if (seconds <= 0.0) {
    return {};
  }
  drivers::SystemClock wall;
  const double end = wall.now_s() + seconds;
  std::vector<SourceSample> batch;
  int last = -1;
  while (wall.now_s() < end) {
    const int left = static_cast<int>(std::ceil(end - wall.now_s()));
    if (left != last) {
      observer.countdown(left);
      last = left;
    }
    if (observer.stop_requested()) {
      return interrupted();
    }
    batch.clear();
    if (Status st = source.poll(batch); !st) {
      return st;
    }
    wall.sleep_until(wall.now_s() + kIdle_s);
  }
  return {};
}

/// Lets the simulated rig carry out an action to its end.
Status perform_and_wait(SampleSource& source, RigAction action, double timeout_s,
                        CalibrationObserver& observer) {
  if (!source.performs_actions()) {
    return {};
  }
  if (Status st = source.perform(action); !st) {
    return st;
  }
  const double t0 = source.status().now_s;
  std::vector<SourceSample> batch;
  while (!source.action_done()) {
    if (Status st = pump(source, batch, observer); !st) {
      return st;
    }
    if (source.status().now_s - t0 > timeout_s) {
      return Error{ErrorCode::timeout, "the simulated rig did not finish its move"};
    }
  }
  return {};
}

/// The rotation of the humerus sensor since `reference` (relative to the
/// sternum sensor, when both are there).
double turned_rad(const CalibrationSample& reference, const SourceSample& s) {
  if (reference.q_world_thorax_imu && s.q_world_thorax_imu) {
    const Rotation rel0 = reference.q_world_thorax_imu->inverse() * reference.q_world_imu;
    const Rotation rel = s.q_world_thorax_imu->inverse() * s.q_world_imu;
    return rel0.angular_distance_rad(rel);
  }
  return reference.q_world_imu.angular_distance_rad(s.q_world_imu);
}

/// pump(), keeping only the samples a calibration can use: a two-sensor
/// source's samples without their thorax part are dropped.
Status pump_usable(SampleSource& source, std::vector<SourceSample>& batch,
                   CalibrationObserver& observer) {
  if (Status st = pump(source, batch, observer); !st) {
    return st;
  }
  if (source.has_thorax_sensor()) {
    std::erase_if(batch, [](const SourceSample& s) { return !s.q_world_thorax_imu; });
  }
  return {};
}

Result<SegmentCalibration> static_window(SampleSource& source, const CalibrationProcedure& p,
                                         CalibrationObserver& observer, std::size_t& restarts) {
  if (Status st = perform_and_wait(source, RigAction::hold_reference, p.timeout_s, observer); !st) {
    return st.error();
  }
  if (Status st = countdown(source, p.countdown_s, observer); !st) {
    return st.error();
  }
  std::vector<CalibrationSample> window;
  std::vector<SourceSample> batch;
  const double t0 = source.status().now_s;
  const double limit = p.core.max_deviation_rad;
  for (;;) {
    if (Status st = pump_usable(source, batch, observer); !st) {
      return st.error();
    }
    for (const SourceSample& s : batch) {
      if (!window.empty()) {
        const CalibrationSample& first = window.front();
        double moved = first.q_world_imu.angular_distance_rad(s.q_world_imu);
        if (first.q_world_thorax_imu && s.q_world_thorax_imu) {
          moved = std::max(moved,
                           first.q_world_thorax_imu->angular_distance_rad(*s.q_world_thorax_imu));
        }
        if (moved > limit) {
          observer.sensor_moved(moved, limit);
          ++restarts;
          window.clear();
        }
      }
      window.push_back({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      const double held = window.back().t_s - window.front().t_s;
      if (held < p.static_s || window.size() < p.core.min_samples) {
        continue;
      }
      auto cal = calibrate_static(window, p.core);
      observer.holding(held, p.static_s);
      if (cal) {
        observer.held_still(window.size(), held);
        return cal;
      }
      if (cal.error().code != ErrorCode::out_of_range ||
          cal.error().message.find("moved") == std::string::npos) {
        return cal.error();
      }
      observer.spread_too_large(cal.error().message);
      ++restarts;
      window.clear();
    }
    if (!window.empty()) {
      observer.holding(window.back().t_s - window.front().t_s, p.static_s);
    }
    if (source.status().now_s - t0 > p.timeout_s) {
      return Error{ErrorCode::out_of_range,
                   format("the arm was not held still for %.1f s within %.0f s (the window "
                          "started again %zu times)",
                          p.static_s, p.timeout_s, restarts)};
    }
  }
}

Result<SegmentCalibration> static_step(SampleSource& source, const CalibrationProcedure& p,
                                       CalibrationObserver& observer, std::size_t& restarts) {
  observer.step_started(CalibrationStep::reference_pose, p, source.performs_actions());
  auto result = static_window(source, p, observer, restarts);
  observer.step_finished(CalibrationStep::reference_pose);
  return result;
}

Result<SegmentCalibration> flexion_movement(SampleSource& source, const CalibrationProcedure& p,
                                            const SegmentCalibration& still,
                                            CalibrationObserver& observer) {
  if (Status st = countdown(source, p.countdown_s, observer); !st) {
    return st.error();
  }
  if (source.performs_actions()) {
    if (Status st = source.perform(RigAction::flexion); !st) {
      return st.error();
    }
  }
  const CalibrationSample reference{still.t_end_s, still.q_world_imu_static,
                                    still.q_world_thorax_imu_static};
  std::vector<CalibrationSample> movement;
  std::vector<SourceSample> batch;
  const double t0 = source.status().now_s;
  double peak_rad = 0.0;
  double now_rad = 0.0;
  for (;;) {
    if (Status st = pump_usable(source, batch, observer); !st) {
      return st.error();
    }
    for (const SourceSample& s : batch) {
      movement.push_back({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      now_rad = turned_rad(reference, s);
      peak_rad = std::max(peak_rad, now_rad);
    }
    const bool up = rad_to_deg(peak_rad) >= p.flexion_target_deg;
    observer.flexing(now_rad, peak_rad, up);
    const bool done = source.performs_actions() ? source.action_done()
                                                : up && rad_to_deg(now_rad) <= p.return_deg;
    if (done) {
      break;
    }
    if (source.status().now_s - t0 > p.timeout_s) {
      if (peak_rad >= p.core.min_flexion_range_rad) {
        break;  // enough of a movement to use
      }
      return Error{
          ErrorCode::out_of_range,
          format("the arm was raised only %.1f deg within %.0f s (at least %.0f needed)",
                 rad_to_deg(peak_rad), p.timeout_s, rad_to_deg(p.core.min_flexion_range_rad))};
    }
  }
  observer.movement_done(movement.size(), peak_rad);
  return refine_with_flexion(still, movement, p.core);
}

Result<SegmentCalibration> flexion_step(SampleSource& source, const CalibrationProcedure& p,
                                        const SegmentCalibration& still,
                                        CalibrationObserver& observer) {
  observer.step_started(CalibrationStep::flexion, p, source.performs_actions());
  auto result = flexion_movement(source, p, still, observer);
  observer.step_finished(CalibrationStep::flexion);
  return result;
}

}  // namespace

Result<CalibrationOutcome> run_calibration(SampleSource& source,
                                           const CalibrationProcedure& procedure,
                                           CalibrationObserver& observer) {
  CalibrationProcedure p = procedure;
  p.core.up_world = source.up_world();
  CalibrationOutcome outcome;
  auto still = static_step(source, p, observer, outcome.static_restarts);
  if (!still) {
    return still.error();
  }
  outcome.calibration = *still;
  if (p.functional) {
    auto refined = flexion_step(source, p, *still, observer);
    if (!refined) {
      return refined.error();
    }
    outcome.calibration = *refined;
    // Back to the reference pose, so the rig ends where it started.
    if (Status st = perform_and_wait(source, RigAction::hold_reference, p.timeout_s, observer);
        !st) {
      return st.error();
    }
  }
  if (std::optional<Rotation> truth = source.true_q_humerus_imu()) {
    outcome.true_mounting_error_rad =
        outcome.calibration.mounting.q_humerus_imu.angular_distance_rad(*truth);
  }
  return outcome;
}

}  // namespace swingspin::rig
