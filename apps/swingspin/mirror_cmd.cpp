#include "mirror_cmd.hpp"

#include <poll.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "report.hpp"
#include "source_cli.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/mirror.hpp"
#include "swingspin/rig/mirror_loop.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/web/publisher.hpp"

namespace swingspin::app {
namespace {

using rig::format;
using rig::MirrorReport;
using rig::MirrorState;

constexpr double kDegPerRad = 180.0 / 3.141592653589793;

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "swingspin mirror: %s\n", message.c_str());
  return code;
}

/// A line on standard input (the key that resumes after a long gap),
/// without blocking.
/// A --record row: the student's sample as the readout records it, and the
/// model's pose as it stands when the sample is handed over (between ticks:
/// measured, or the last command on hobby servos).
readout_io::RecordingRow record_row(const rig::SourceSample& sample, const AnatomicalReadout& a,
                                    rig::RigSession& session) {
  readout_io::RecordingRow row{sample.t_s, sample.q_world_imu, sample.q_world_thorax_imu,
                               sample.raw, rig::displayed_angles(a)};
  row.q_thorax_humerus_model = session.measured_orientation();
  return row;
}

bool enter_pressed() {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0 || (p.revents & POLLIN) == 0) {
    return false;
  }
  std::array<char, 256> buf{};
  return ::read(STDIN_FILENO, buf.data(), buf.size()) > 0;
}

std::string state_text(const rig::MirrorStatus& s) {
  switch (s.state) {
    case MirrorState::waiting_for_sample:
      return "waiting for the sensor";
    case MirrorState::following:
      return s.clamped ? format("CLAMPED %.1f deg", rad_to_deg(s.clamp_distance_rad))
                       : std::string("following");
    case MirrorState::holding:
      return "HOLDING (" + std::string(rig::to_string(s.hold_reason)) + ")";
    case MirrorState::waiting_for_key:
      return format("WAITING: the sensor was gone %.1f s; press Enter to follow", s.last_gap_s);
    case MirrorState::stopped:
      return "STOPPED (e-stop)";
    case MirrorState::fault:
      return "FAULT";
  }
  return "";
}

std::string line(const MirrorReport& r) {
  const rig::MirrorStatus& s = r.status;
  std::string student = "   (no sample)          ";
  std::string student_ss = "          ";
  if (r.student != nullptr) {
    student = isb_columns(r.student->q_thorax_humerus);
    student_ss = format("%5.1f/%6.1f", r.student->swing_spin.swing_rad * kDegPerRad,
                        r.student->swing_spin.spin_rad * kDegPerRad);
  }
  const std::string err =
      s.error_rad ? format("%5.1f", rad_to_deg(*s.error_rad)) : std::string("    -");
  const std::string lag = s.lag_s ? format("%4.0f", 1000.0 * *s.lag_s) : std::string("   -");
  return format(
      "%7.2f s  student %s sw/sp %s | model %s sw/sp %5.1f/%6.1f | err %s deg lag %s ms "
      "| %s",
      s.t_s, student.c_str(), student_ss.c_str(), isb_columns(s.model).c_str(),
      r.model.swing_spin.swing_rad * kDegPerRad, r.model.swing_spin.spin_rad * kDegPerRad,
      err.c_str(), lag.c_str(), state_text(s).c_str());
}

/// --web: the view gets the report's JSON (the same object as --json, from
/// the loop's view callback between ticks, 30 times a second of rig time),
/// paced by the publisher, which never waits for a page.
void attach_web_view(const web::WebView* view, web::WebPublisher& publisher,
                     rig::MirrorLoopConfig& config) {
  if (view == nullptr) {
    return;
  }
  std::fprintf(stderr, "swingspin mirror: the browser view is at %s\n", view->url().c_str());
  config.on_view = [&publisher](const MirrorReport& r) { publisher.offer(rig::mirror_json(r)); };
}

}  // namespace

CLI::App* add_mirror_command(CLI::App& app, MirrorCmdOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "mirror",
      "The model follows a sensor on a student's arm, live, within its joints' speed and "
      "acceleration limits. Default: a simulated student arm (--motion) and the simulated "
      "model, in process.");
  sub->add_option("--rig", o.rig_path, "The model's rig file (TOML); default: the gimbal");
  o.source.sim.motion = "circumduction";
  add_source_options(sub, o.source, false);
  sub->add_option("--servo-port", o.servo_port,
                  "Drive the model's servo controller on this serial port (a `swingspin sim` "
                  "pseudo-terminal counts); default: the simulated model in process");
  sub->add_option("--servo-baud", o.servo_baud, "The servo port's baud rate");
  sub->add_option("--calibration", o.calibration_path,
                  "Calibration file from `swingspin calibrate` (the student's sensor)");
  sub->add_flag("--json", o.json, "One JSON object per report, flushed (docs/MIRROR.md)");
  sub->add_option("--record", o.record_path,
                  "Write every sample of the student, and the model's pose when it came, to "
                  "this CSV file (the readout's format with the model's columns; an existing "
                  "file is kept unless --force)");
  sub->add_flag("--force", o.force, "Replace an existing --record file");
  sub->add_option("--rate-hz", o.rate_hz, "Control loop rate")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 1000.0));
  sub->add_option("--report-hz", o.report_hz, "Terminal / JSON lines per second")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 100.0));
  sub->add_option("--duration", o.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  sub->add_option("--long-gap-s", o.long_gap_s,
                  "A sensor gone longer than this: wait for Enter before following again")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  sub->add_option("--lead-ms", o.lead_ms,
                  "Lead the target along its speed by this much (to make up for the servos' "
                  "lag; 0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  add_mqtt_options(sub, o.mqtt, MqttRole::publish_or_read);
  add_web_options(sub, o.web);
  sub->footer(
      "--hardware takes both the sensor and the servos from the rig file's [devices]; --port, "
      "--hid or --bridge choose the student's sensor, --servo-port the model's servos. Angles "
      "ISB degrees (plane elevation axial), swing/spin of the long axis from hanging. Out of "
      "reach the model goes to the nearest reachable pose (CLAMPED, with the distance); a stale "
      "or lost sensor holds it; after a gap longer than --long-gap-s it waits for Enter. "
      "Ctrl-C stops it as `drive` does. --web serves the browser view: both arms (the student's "
      "as a ghost) and the tracking error. See docs/MIRROR.md.");
  return sub;
}

int run_mirror(const MirrorCmdOptions& options) {
  if (std::string why = rig::conflicting_source_options(options.source); !why.empty()) {
    return fail(why, 2);
  }
  // The broker's options before any device is opened.
  if (Status st = check_mqtt_options(options.mqtt); !st) {
    return fail(st.error().message, rig::is_usage_error(st.error()) ? 2 : 1);
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(rig.error().message, 1);
  }
  auto resolved = rig::resolve_source_options(options.source, rig_path);
  if (!resolved) {
    return fail(resolved.error().message, rig::is_usage_error(resolved.error()) ? 2 : 1);
  }
  for (const std::string& w : resolved->warnings) {
    std::fprintf(stderr, "swingspin mirror: warning: %s\n", w.c_str());
  }
  std::optional<readout_io::CalibrationFile> calibration;
  if (!options.calibration_path.empty()) {
    auto c = readout_io::load_calibration(options.calibration_path);
    if (!c) {
      return fail(c.error().message, 1);
    }
    calibration = std::move(c).value();
  }
  // The browser view before any device: a port in use fails first.
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(view.error().message, 1);
  }
  web::WebPublisher publisher(view->get());
  // The student's sensor first: a sensor that fails moves nothing.
  auto source = open_sample_source(*rig, options.source, resolved->options, options.mqtt);
  if (!source) {
    return fail(source.error().message, rig::is_usage_error(source.error()) ? 2 : 1);
  }
  rig::SampleSource& src = **source;
  rig::ReadoutSetup setup = rig::readout_setup(*rig, src, calibration, options.calibration_path);
  for (const std::string& w : setup.warnings) {
    std::fprintf(stderr, "swingspin mirror: warning: %s\n", w.c_str());
  }
  // The model.
  rig::BackendOptions backend;
  backend.port = options.servo_port;
  backend.hardware = options.source.hardware;
  backend.baud = options.servo_baud;
  rig::SessionOptions so;
  so.rate_hz = options.rate_hz;
  // In process the simulated model keeps the wall clock's pace, as the
  // student's arm does.
  so.realtime = true;
  auto session = rig::open_session(*rig, rig_path, backend, so);
  if (!session) {
    return fail(session.error().message, 1);
  }
  rig::RigSession& s = **session;

  std::optional<readout_io::RecordingWriter> recorder;
  if (!options.record_path.empty()) {
    readout_io::RecordingHeader header;
    header.created_utc = readout_io::utc_timestamp_now();
    header.source = src.description();
    header.calibration = calibration ? options.calibration_path : std::string();
    header.mounting = setup.pipeline.mounting();
    header.model_columns = true;
    auto w = readout_io::RecordingWriter::create(options.record_path, header, options.force);
    if (!w) {
      return fail(w.error().message, 1);
    }
    recorder = std::move(w).value();
  }

  rig::MirrorOptions mo;
  mo.long_gap_s = options.long_gap_s;
  mo.tracking.lead_s = options.lead_ms * 1e-3;
  adapt_mirror_to_source(src, mo);
  rig::Mirror mirror(s, mo);
  CommandStation station("mirror");
  if (Status st = station.start(options.mqtt, {{"rig", rig_path},
                                               {"student", src.description()},
                                               {"model", s.backend_description()},
                                               {"rate_hz", options.rate_hz}});
      !st) {
    return fail(st.error().message, rig::is_usage_error(st.error()) ? 2 : 1);
  }
  station.watch(s);
  rig::RigSession::install_stop_signals();
  const bool tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  std::FILE* info = options.json ? stderr : stdout;
  std::fprintf(info, "swingspin mirror | student: %s\n  %s\n  model: %s on %s\n",
               src.description().c_str(), setup.calibration_text.c_str(), rig->name.c_str(),
               s.backend_description().c_str());
  std::fflush(info);

  rig::MirrorLoopConfig config;
  config.duration_s = options.duration_s;
  config.report_hz = options.report_hz;
  config.key_pressed = enter_pressed;
  if (recorder) {
    config.on_sample = [&](const rig::SourceSample& sample, const AnatomicalReadout& a) {
      return recorder->write(record_row(sample, a, s));
    };
  }
  attach_web_view(view->get(), publisher, config);
  Status record_status;
  auto report = [&](const MirrorReport& r) {
    station.mirror_report(r);
    if (options.json) {
      std::printf("%s\n", rig::mirror_json(r).dump().c_str());
    } else if (tty) {
      std::printf("\r\033[K%s", line(r).c_str());
    } else {
      std::printf("%s\n", line(r).c_str());
    }
    return std::fflush(stdout) == 0;
  };
  auto result = rig::run_mirror_loop(s, mirror, src, setup.pipeline, config, report);
  publisher.flush();
  if (tty) {
    std::printf("\n");
  }
  if (recorder) {
    if (Status st = recorder->close(); !st && record_status) {
      record_status = st;
    }
  }
  if (!result) {
    return fail(result.error().message, 1);
  }
  if (!record_status) {
    return fail(record_status.error().message, 1);
  }
  const rig::MirrorSummary& m = *result;
  if (options.json) {
    nlohmann::json j = json::event_json("summary");
    j.update({{"end", m.end_reason},
              {"ticks", m.ticks},
              {"samples", m.samples},
              {"duration_s", m.duration_s},
              {"rms_error_deg", rad_to_deg(m.rms_error_rad)},
              {"max_error_deg", rad_to_deg(m.max_error_rad)},
              {"clamped_reports", m.clamped_reports},
              {"holds", m.holds},
              {"loop", loop_stats_json(s.loop_stats(), s.paced())}});
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "mirror ended (%s) after %.1f s: %zu samples, %zu ticks; error while following rms "
        "%.2f deg, max %.2f deg; %zu holds; %s\n",
        m.end_reason.c_str(), m.duration_s, m.samples, m.ticks, rad_to_deg(m.rms_error_rad),
        rad_to_deg(m.max_error_rad), m.holds, loop_stats_text(s.loop_stats(), s.paced()).c_str());
  }
  std::fflush(stdout);
  if (m.end_reason == "stopped" || m.end_reason == "fault") {
    return fail(m.end_reason == "stopped" ? "the e-stop latched: the model holds where it stopped"
                                          : std::string("a fault latched: ") +
                                                std::string(to_string(s.controller().fault())),
                1);
  }
  return 0;
}

}  // namespace swingspin::app
