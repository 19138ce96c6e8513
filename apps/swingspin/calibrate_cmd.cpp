#include "calibrate_cmd.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "readout_cmd.hpp"
#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

constexpr double kIdle_s = 0.005;  ///< between polls of a paced source

const Error kInterrupted{ErrorCode::out_of_range, "interrupted"};

/// A progress bar: redrawn in place on a terminal; elsewhere a line at
/// each quarter.
class Progress {
 public:
  Progress(std::FILE* out, bool tty) : out_(out), tty_(tty) {}

  void show(double fraction, const std::string& text) {
    fraction = std::clamp(fraction, 0.0, 1.0);
    const int width = 30;
    const int filled = static_cast<int>(fraction * width);
    const std::string bar = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                            std::string(static_cast<std::size_t>(width - filled), '-') + "]";
    if (tty_) {
      // At most about 20 redraws a second (a poll comes every few ms).
      const double now = wall_.now_s();
      if (shown_ && fraction < 1.0 && now - drawn_s_ < 0.05) {
        return;
      }
      drawn_s_ = now;
      std::fprintf(out_, "\r  %s %3.0f%%  %s\x1b[K", bar.c_str(), 100.0 * fraction, text.c_str());
      std::fflush(out_);
      shown_ = true;
      return;
    }
    const int quarter = static_cast<int>(fraction * 4.0);
    if (quarter > last_quarter_) {
      last_quarter_ = quarter;
      std::fprintf(out_, "  %s %3.0f%%  %s\n", bar.c_str(), 100.0 * fraction, text.c_str());
      std::fflush(out_);
    }
  }
  /// Ends the bar's line (before a message, or when done).
  void end_line() {
    if (tty_ && shown_) {
      std::fputc('\n', out_);
      shown_ = false;
    }
  }
  void reset() { last_quarter_ = -1; }

 private:
  std::FILE* out_;
  bool tty_;
  bool shown_ = false;
  int last_quarter_ = -1;
  drivers::SystemClock wall_;
  double drawn_s_ = 0.0;
};

/// One poll; a paced source then gets a short rest.
Status pump(SampleSource& source, std::vector<SourceSample>& batch) {
  if (readout_stop_requested()) {
    return kInterrupted;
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
Status countdown(SampleSource& source, double seconds, std::FILE* out) {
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
      std::fprintf(out, "  starting in %d ...\n", left);
      std::fflush(out);
      last = left;
    }
    if (readout_stop_requested()) {
      return kInterrupted;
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
Status perform_and_wait(SampleSource& source, RigAction action, double timeout_s) {
  if (!source.performs_actions()) {
    return {};
  }
  if (Status st = source.perform(action); !st) {
    return st;
  }
  const double t0 = source.status().now_s;
  std::vector<SourceSample> batch;
  while (!source.action_done()) {
    if (Status st = pump(source, batch); !st) {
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

Result<SegmentCalibration> static_step(SampleSource& source, const CalibrationProcedure& p,
                                       std::FILE* out, std::size_t& restarts) {
  std::fprintf(out,
               "\nStep 1: the reference pose. Stand upright, let the arm hang at the side with the "
               "palm facing in, and keep still for %.0f s.\n",
               p.static_s);
  if (source.performs_actions()) {
    std::fprintf(out, "  (simulated rig: the model takes the pose itself)\n");
  }
  std::fflush(out);
  if (Status st = perform_and_wait(source, RigAction::hold_reference, p.timeout_s); !st) {
    return st.error();
  }
  if (Status st = countdown(source, p.countdown_s, out); !st) {
    return st.error();
  }
  Progress bar(out, p.tty);
  std::vector<CalibrationSample> window;
  std::vector<SourceSample> batch;
  const double t0 = source.status().now_s;
  const bool thorax = source.has_thorax_sensor();
  const double limit = p.core.max_deviation_rad;
  for (;;) {
    if (Status st = pump(source, batch); !st) {
      bar.end_line();
      return st.error();
    }
    for (const SourceSample& s : batch) {
      if (thorax && !s.q_world_thorax_imu) {
        continue;
      }
      if (!window.empty()) {
        const CalibrationSample& first = window.front();
        double moved = first.q_world_imu.angular_distance_rad(s.q_world_imu);
        if (first.q_world_thorax_imu && s.q_world_thorax_imu) {
          moved = std::max(moved,
                           first.q_world_thorax_imu->angular_distance_rad(*s.q_world_thorax_imu));
        }
        if (moved > limit) {
          bar.end_line();
          std::fprintf(out,
                       "  movement: a sensor turned %.1f deg from where the window began (the "
                       "limit is %.1f): keep still; the window starts again\n",
                       rad_to_deg(moved), rad_to_deg(limit));
          std::fflush(out);
          bar.reset();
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
      bar.show(1.0, format("%.1f / %.1f s  keep still", held, p.static_s));
      bar.end_line();
      if (cal) {
        std::fprintf(out, "  held still: %zu samples over %.2f s\n", window.size(), held);
        return cal;
      }
      if (cal.error().code != ErrorCode::out_of_range ||
          cal.error().message.find("moved") == std::string::npos) {
        return cal.error();
      }
      std::fprintf(out, "  %s: keep still; the window starts again\n", cal.error().message.c_str());
      bar.reset();
      ++restarts;
      window.clear();
    }
    if (!window.empty()) {
      const double held = window.back().t_s - window.front().t_s;
      bar.show(held / p.static_s, format("%.1f / %.1f s  keep still", held, p.static_s));
    }
    if (source.status().now_s - t0 > p.timeout_s) {
      bar.end_line();
      return Error{ErrorCode::out_of_range,
                   format("the arm was not held still for %.1f s within %.0f s (the window "
                          "started again %zu times)",
                          p.static_s, p.timeout_s, restarts)};
    }
  }
}

Result<SegmentCalibration> flexion_step(SampleSource& source, const CalibrationProcedure& p,
                                        const SegmentCalibration& still, std::FILE* out) {
  std::fprintf(out,
               "\nStep 2: the functional movement. From the reference pose, raise the straight arm "
               "forwards in the sagittal plane (forward flexion) to about 90 deg, slowly, then "
               "lower it back to the side.\n");
  if (source.performs_actions()) {
    std::fprintf(out, "  (simulated rig: the model makes the movement itself)\n");
  }
  std::fflush(out);
  if (Status st = countdown(source, p.countdown_s, out); !st) {
    return st.error();
  }
  if (source.performs_actions()) {
    if (Status st = source.perform(RigAction::flexion); !st) {
      return st.error();
    }
  }
  const CalibrationSample reference{still.t_end_s, still.q_world_imu_static,
                                    still.q_world_thorax_imu_static};
  Progress bar(out, p.tty);
  std::vector<CalibrationSample> movement;
  std::vector<SourceSample> batch;
  const double t0 = source.status().now_s;
  const bool thorax = source.has_thorax_sensor();
  double peak_rad = 0.0;
  double now_rad = 0.0;
  for (;;) {
    if (Status st = pump(source, batch); !st) {
      bar.end_line();
      return st.error();
    }
    for (const SourceSample& s : batch) {
      if (thorax && !s.q_world_thorax_imu) {
        continue;
      }
      movement.push_back({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      now_rad = turned_rad(reference, s);
      peak_rad = std::max(peak_rad, now_rad);
    }
    const bool up = rad_to_deg(peak_rad) >= p.flexion_target_deg;
    bar.show(rad_to_deg(peak_rad) / 90.0,
             format("flexion %5.1f deg (highest %5.1f)%s", rad_to_deg(now_rad),
                    rad_to_deg(peak_rad), up ? ": now lower the arm" : ""));
    const bool done = source.performs_actions() ? source.action_done()
                                                : up && rad_to_deg(now_rad) <= p.return_deg;
    if (done) {
      break;
    }
    if (source.status().now_s - t0 > p.timeout_s) {
      if (peak_rad >= p.core.min_flexion_range_rad) {
        break;  // enough of a movement to use
      }
      bar.end_line();
      return Error{
          ErrorCode::out_of_range,
          format("the arm was raised only %.1f deg within %.0f s (at least %.0f needed)",
                 rad_to_deg(peak_rad), p.timeout_s, rad_to_deg(p.core.min_flexion_range_rad))};
    }
  }
  bar.end_line();
  std::fprintf(out, "  movement: %zu samples, highest %.1f deg\n", movement.size(),
               rad_to_deg(peak_rad));
  return refine_with_flexion(still, movement, p.core);
}

std::string q_text(const Rotation& q) {
  const std::array<double, 4> c = q.canonical().wxyz();
  return format("[%.6f, %.6f, %.6f, %.6f]", c[0], c[1], c[2], c[3]);
}

std::string turn_text(const Rotation& r) {
  if (const std::optional<Eigen::Vector3d> a = r.canonical().axis()) {
    return format("%.2f deg about [%.3f, %.3f, %.3f]", rad_to_deg(r.angle_rad()), a->x(), a->y(),
                  a->z());
  }
  return "0 deg";
}

}  // namespace

Result<CalibrationOutcome> run_calibration(SampleSource& source,
                                           const CalibrationProcedure& procedure, std::FILE* out) {
  CalibrationProcedure p = procedure;
  p.core.up_world = source.up_world();
  CalibrationOutcome outcome;
  auto still = static_step(source, p, out, outcome.static_restarts);
  if (!still) {
    return still.error();
  }
  outcome.calibration = *still;
  if (p.functional) {
    auto refined = flexion_step(source, p, *still, out);
    if (!refined) {
      return refined.error();
    }
    outcome.calibration = *refined;
    // Back to the reference pose, so the rig ends where it started.
    if (Status st = perform_and_wait(source, RigAction::hold_reference, p.timeout_s); !st) {
      return st.error();
    }
  }
  if (std::optional<Rotation> truth = source.true_q_humerus_imu()) {
    outcome.true_mounting_error_rad =
        outcome.calibration.mounting.q_humerus_imu.angular_distance_rad(*truth);
  }
  return outcome;
}

std::string describe_calibration(const CalibrationOutcome& outcome,
                                 const Rotation& q_humerus_imu_nominal) {
  const SegmentCalibration& c = outcome.calibration;
  const CalibrationQuality& q = c.quality;
  std::string s;
  s += "\nMounting found (q_humerus_imu, sensor -> humerus, w first): " +
       q_text(c.mounting.q_humerus_imu) + "\n";
  s += "  the nominal mounting turned " +
       turn_text(q_humerus_imu_nominal.inverse() * c.mounting.q_humerus_imu) + " (sensor axes)\n";
  if (c.mounting.q_thorax_thorax_imu) {
    s += "Sternum sensor (q_thorax_thorax_imu): " + q_text(*c.mounting.q_thorax_thorax_imu) + "\n";
  }
  s += "Thorax in the sensors' world (q_world_thorax): " + q_text(c.mounting.q_world_thorax) +
       "; heading from " + std::string(to_string(c.heading_source)) + "\n";
  s += format("Static pose: %zu samples over %.2f s; spread rms %.2f deg, max %.2f deg\n",
              q.static_samples, q.static_duration_s, rad_to_deg(q.static_rms_deviation_rad),
              rad_to_deg(q.static_max_deviation_rad));
  if (q.thorax_rms_deviation_rad) {
    s += format("  sternum sensor: spread rms %.2f deg, max %.2f deg\n",
                rad_to_deg(*q.thorax_rms_deviation_rad),
                rad_to_deg(q.thorax_max_deviation_rad.value_or(0.0)));
  }
  if (outcome.static_restarts > 0) {
    s += format("  (the window started again %zu times)\n", outcome.static_restarts);
  }
  if (q.flexion) {
    const FlexionFit& f = *q.flexion;
    s += format(
        "Flexion: %zu samples, range %.1f deg, off-axis rms %.2f deg, axis tilt %.2f deg; the "
        "heading moved %.2f deg\n",
        f.samples, rad_to_deg(f.range_rad), rad_to_deg(f.axis_residual_rms_rad),
        rad_to_deg(f.axis_tilt_rad), rad_to_deg(f.heading_change_rad));
  } else {
    s += "No functional movement (--functional): a turn of the sensor about the arm's long axis "
         "is not seen and shows as a turned plane of elevation\n";
  }
  if (outcome.true_mounting_error_rad) {
    s += format("Simulated rig: the mounting found is %.3f deg from the true one\n",
                rad_to_deg(*outcome.true_mounting_error_rad));
  }
  return s;
}

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Sensor-to-segment calibration of the sensor on the upper arm: a static pose (arm hanging, "
      "palm in) and optionally a forward flexion, with prompts and progress; saves a file for "
      "`swingspin readout --calibration`. On the simulated rig the model performs the poses.");
  sub->add_option("--rig", o.rig_path,
                  "Rig file (TOML): the sensor's nominal mounting, the simulated rig, and with "
                  "--hardware or --port the sensor's [devices.sensor]; default: the gimbal");
  add_source_options(sub, o.source, true);
  sub->add_option("--output,-o", o.output_path, "Where to save the calibration")
      ->capture_default_str();
  sub->add_flag("--functional", o.functional,
                "Also the functional movement (forward flexion): fixes the heading of the "
                "sensor about the arm's long axis");
  sub->add_option("--static-s", o.static_s, "How long to keep still")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 60.0));
  sub->add_option("--countdown-s", o.countdown_s, "Countdown before each step (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 30.0));
  sub->add_option("--timeout-s", o.timeout_s, "Give up a step after this long")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 3600.0));
  sub->footer(
      "A sensor: --hardware (the rig file's [devices.sensor]) or --port / --hid / --bridge; the "
      "command line wins over the rig file. See docs/READOUT.md.");
  return sub;
}

int run_calibrate(const CalibrateOptions& options) {
  auto fail = [](const std::string& message, int code) {
    std::fprintf(stderr, "swingspin calibrate: %s\n", message.c_str());
    return code;
  };
  if (std::string why = conflicting_source_options(options.source); !why.empty()) {
    return fail(why, 2);
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(rig.error().message, 1);
  }
  auto resolved = resolve_source_options(options.source, rig_path);
  if (!resolved) {
    return fail(resolved.error().message, is_usage_error(resolved.error()) ? 2 : 1);
  }
  for (const std::string& w : resolved->warnings) {
    std::fprintf(stderr, "swingspin calibrate: warning: %s\n", w.c_str());
  }
  SourceOptions so = resolved->options;
  so.sim.motion = "still";
  auto source = open_source(*rig, so);
  if (!source) {
    return fail(source.error().message, is_usage_error(source.error()) ? 2 : 1);
  }
  SampleSource& src = **source;

  CalibrationProcedure p;
  p.static_s = options.static_s;
  p.countdown_s = options.countdown_s;
  p.timeout_s = options.timeout_s;
  p.functional = options.functional;
  p.core.q_humerus_imu_nominal = rig->q_humerus_imu;
  p.tty = isatty(STDOUT_FILENO) == 1;
  install_readout_signals();
  std::printf("swingspin calibrate | %s\n", src.description().c_str());
  std::fflush(stdout);
  auto outcome = run_calibration(src, p, stdout);
  if (!outcome) {
    const bool interrupted = outcome.error().message == kInterrupted.message;
    return fail(interrupted ? "interrupted: nothing saved" : outcome.error().message,
                interrupted ? 130 : 1);
  }
  std::printf("%s", describe_calibration(*outcome, rig->q_humerus_imu).c_str());
  if (Status st = readout_io::save_calibration(options.output_path, outcome->calibration,
                                               readout_io::utc_timestamp_now());
      !st) {
    return fail(st.error().message, 1);
  }
  std::printf("Saved to %s (use it: swingspin readout --calibration %s)\n",
              options.output_path.c_str(), options.output_path.c_str());
  if (so.save_bno055_profile) {
    if (Status st = src.save_sensor_profile(*so.save_bno055_profile); !st) {
      return fail(st.error().message + " (the segment calibration is saved)", 1);
    }
    std::printf("BNO055 calibration profile saved to %s\n", so.save_bno055_profile->c_str());
  }
  return 0;
}

}  // namespace swingspin::app
