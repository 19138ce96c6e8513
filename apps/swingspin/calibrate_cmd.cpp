#include "calibrate_cmd.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <optional>
#include <string_view>

#include <CLI/CLI.hpp>

#include "readout_loop.hpp"
#include "source_cli.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {

using rig::CalibrationProcedure;
using rig::conflicting_source_options;
using rig::is_usage_error;
using rig::kCalibrationInterrupted;
using rig::open_source;
using rig::resolve_source_options;
using rig::run_calibration;
using rig::SampleSource;
using rig::SourceOptions;

using rig::format;

namespace {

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

// --- the printer ---------------------------------------------------------------------

void CalibrationPrinter::bar(double fraction, const std::string& text) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int width = 30;
  const int filled = static_cast<int>(fraction * width);
  const std::string b = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                        std::string(static_cast<std::size_t>(width - filled), '-') + "]";
  if (tty_) {
    // At most about 20 redraws a second (a poll comes every few ms).
    const double now = wall_.now_s();
    if (shown_ && fraction < 1.0 && now - drawn_s_ < 0.05) {
      return;
    }
    drawn_s_ = now;
    std::fprintf(out_, "\r  %s %3.0f%%  %s\x1b[K", b.c_str(), 100.0 * fraction, text.c_str());
    std::fflush(out_);
    shown_ = true;
    return;
  }
  const int quarter = static_cast<int>(fraction * 4.0);
  if (quarter > last_quarter_) {
    last_quarter_ = quarter;
    std::fprintf(out_, "  %s %3.0f%%  %s\n", b.c_str(), 100.0 * fraction, text.c_str());
    std::fflush(out_);
  }
}

void CalibrationPrinter::end_line() {
  if (tty_ && shown_) {
    std::fputc('\n', out_);
    shown_ = false;
  }
}

void CalibrationPrinter::step_started(rig::CalibrationStep step,
                                      const rig::CalibrationProcedure& procedure,
                                      bool rig_performs) {
  last_quarter_ = -1;
  if (step == rig::CalibrationStep::reference_pose) {
    std::fprintf(out_,
                 "\nStep 1: the reference pose. Stand upright, let the arm hang at the side with "
                 "the palm facing in, and keep still for %.0f s.\n",
                 procedure.static_s);
    if (rig_performs) {
      std::fprintf(out_, "  (simulated rig: the model takes the pose itself)\n");
    }
  } else {
    std::fprintf(out_,
                 "\nStep 2: the functional movement. From the reference pose, raise the straight "
                 "arm forwards in the sagittal plane (forward flexion) to about 90 deg, slowly, "
                 "then lower it back to the side.\n");
    if (rig_performs) {
      std::fprintf(out_, "  (simulated rig: the model makes the movement itself)\n");
    }
  }
  std::fflush(out_);
}

void CalibrationPrinter::countdown(int seconds_left) {
  std::fprintf(out_, "  starting in %d ...\n", seconds_left);
  std::fflush(out_);
}

void CalibrationPrinter::holding(double held_s, double static_s) {
  bar(held_s / static_s, format("%.1f / %.1f s  keep still", held_s, static_s));
}

void CalibrationPrinter::sensor_moved(double moved_rad, double limit_rad) {
  end_line();
  std::fprintf(out_,
               "  movement: a sensor turned %.1f deg from where the window began (the limit is "
               "%.1f): keep still; the window starts again\n",
               rad_to_deg(moved_rad), rad_to_deg(limit_rad));
  std::fflush(out_);
  last_quarter_ = -1;
}

void CalibrationPrinter::spread_too_large(const std::string& why) {
  end_line();
  std::fprintf(out_, "  %s: keep still; the window starts again\n", why.c_str());
  last_quarter_ = -1;
}

void CalibrationPrinter::held_still(std::size_t samples, double held_s) {
  end_line();
  std::fprintf(out_, "  held still: %zu samples over %.2f s\n", samples, held_s);
}

void CalibrationPrinter::flexing(double now_rad, double peak_rad, bool raised) {
  bar(rad_to_deg(peak_rad) / 90.0,
      format("flexion %5.1f deg (highest %5.1f)%s", rad_to_deg(now_rad), rad_to_deg(peak_rad),
             raised ? ": now lower the arm" : ""));
}

void CalibrationPrinter::movement_done(std::size_t samples, double peak_rad) {
  end_line();
  std::fprintf(out_, "  movement: %zu samples, highest %.1f deg\n", samples, rad_to_deg(peak_rad));
}

void CalibrationPrinter::step_finished(rig::CalibrationStep /*step*/) {
  end_line();
}

bool CalibrationPrinter::stop_requested() {
  return readout_stop_requested();
}

// --- the command ---------------------------------------------------------------------

std::string describe_calibration(const rig::CalibrationOutcome& outcome,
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
  sub->add_option("--output,-o", o.output_path,
                  "Where to save the calibration (an existing file is kept unless --force)")
      ->capture_default_str();
  sub->add_flag("--force", o.force, "Replace an existing --output file");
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
  // An existing calibration is kept: said before the procedure (and again
  // before saving, should one appear meanwhile).
  auto exists = [&options]() {
    std::error_code ec;
    return !options.force && std::filesystem::exists(options.output_path, ec);
  };
  const std::string kept =
      options.output_path + " exists: not overwritten (--force replaces it, or -o another file)";
  if (exists()) {
    return fail(kept, 1);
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
  install_readout_signals();
  std::printf("swingspin calibrate | %s\n", src.description().c_str());
  std::fflush(stdout);
  CalibrationPrinter printer(stdout, isatty(STDOUT_FILENO) == 1);
  auto outcome = run_calibration(src, p, printer);
  if (!outcome) {
    const bool interrupted = outcome.error().message == kCalibrationInterrupted;
    return fail(interrupted ? "interrupted: nothing saved" : outcome.error().message,
                interrupted ? 130 : 1);
  }
  std::printf("%s", describe_calibration(*outcome, rig->q_humerus_imu).c_str());
  if (exists()) {
    return fail(kept + "; the calibration found is above", 1);
  }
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
