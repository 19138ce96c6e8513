#include "readout_cmd.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "readout_loop.hpp"
#include "source_cli.hpp"
#include "swingspin/mqtt/station_sink.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/web/publisher.hpp"

namespace swingspin::app {

using rig::conflicting_source_options;
using rig::is_usage_error;
using rig::readout_setup;
using rig::ReadoutSetup;
using rig::resolve_source_options;
using rig::SampleSource;
using rig::SourceOptions;

CLI::App* add_readout_command(CLI::App& app, ReadoutOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "readout",
      "Live anatomical angles of a sensor on the upper arm: ISB plane/elevation/axial, swing and "
      "spin, the globe, the quaternion, in the terminal (or --json, --record). Default: the "
      "simulated rig moving through Codman's paradox.");
  sub->add_option("--rig", o.rig_path,
                  "Rig file (TOML): the sensor's nominal mounting, the simulated rig, and with "
                  "--hardware or --port the sensor's [devices.sensor]; default: the gimbal");
  add_source_options(sub, o.source, false);
  sub->add_option("--calibration", o.calibration_path,
                  "Calibration file from `swingspin calibrate` (without one the readout is "
                  "uncalibrated: the rig's nominal mounting)");
  sub->add_flag("--json", o.json, "One JSON object per sample, flushed (docs/READOUT.md)");
  sub->add_option("--record", o.record_path,
                  "Write every sample to this CSV file (header with units and the calibration; "
                  "flushed per row); an existing file is kept unless --force");
  sub->add_flag("--force", o.force, "Replace an existing --record file");
  sub->add_option("--rate-hz", o.rate_hz, "Terminal refresh rate")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 100.0));
  sub->add_option("--duration", o.duration_s,
                  "Stop after this many seconds of sensor time (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  add_web_options(sub, o.web);
  add_mqtt_options(sub, o.mqtt, MqttRole::publish_or_read);
  sub->footer(
      "Angles in degrees, ISB (Wu et al. 2005), right arm: plane of elevation 0 = abduction, 90 = "
      "forward flexion; elevation positive raised; axial rotation positive internal. "
      "Quaternions w first. A sensor: --hardware (the rig file's [devices.sensor]) or --port / "
      "--hid / --bridge; the command line wins over the rig file. See docs/READOUT.md.");
  return sub;
}

namespace {

int fail(const char* command, const std::string& message, int code) {
  std::fprintf(stderr, "swingspin %s: %s\n", command, message.c_str());
  return code;
}

}  // namespace

int run_readout(const ReadoutOptions& options) {
  constexpr const char* kCmd = "readout";
  if (std::string why = conflicting_source_options(options.source); !why.empty()) {
    return fail(kCmd, why, 2);
  }
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto rig = rigfile::load_rig_file(rig_path);
  if (!rig) {
    return fail(kCmd, rig.error().message, 1);
  }
  auto resolved = resolve_source_options(options.source, rig_path);
  if (!resolved) {
    return fail(kCmd, resolved.error().message, is_usage_error(resolved.error()) ? 2 : 1);
  }
  for (const std::string& w : resolved->warnings) {
    std::fprintf(stderr, "swingspin %s: warning: %s\n", kCmd, w.c_str());
  }
  const SourceOptions& source_options = resolved->options;
  // An existing recording is kept (said before a device opens; the
  // recording's own creation checks again, atomically).
  if (!options.record_path.empty() && !options.force) {
    std::error_code ec;
    if (std::filesystem::exists(options.record_path, ec)) {
      return fail(kCmd,
                  "the recording " + options.record_path +
                      " exists: not overwritten (--force replaces it, or record to another file)",
                  1);
    }
  }
  // The calibration before the sensor: a bad file fails before a device opens.
  std::optional<readout_io::CalibrationFile> calibration;
  if (!options.calibration_path.empty()) {
    auto c = readout_io::load_calibration(options.calibration_path);
    if (!c) {
      return fail(kCmd, c.error().message, 1);
    }
    calibration = std::move(c).value();
  }
  // The browser view before the sensor and the recording: a port in use
  // fails before a device opens or a file is made.
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(kCmd, view.error().message, 1);
  }
  auto source = open_sample_source(*rig, options.source, source_options, options.mqtt);
  if (!source) {
    return fail(kCmd, source.error().message, is_usage_error(source.error()) ? 2 : 1);
  }
  SampleSource& src = **source;
  ReadoutSetup setup = readout_setup(*rig, src, calibration, options.calibration_path);
  for (const std::string& w : setup.warnings) {
    std::fprintf(stderr, "swingspin %s: warning: %s\n", kCmd, w.c_str());
  }
  // The station after the sensor: its retained status says what it reads.
  auto station = start_station(
      options.mqtt, {{"command", kCmd},
                     {"rig", rig_path},
                     {"source", src.description()},
                     {"calibration", setup.calibration_text},
                     {"rate_hz", src.nominal_rate_hz()},
                     {"up_world", {src.up_world().x(), src.up_world().y(), src.up_world().z()}},
                     {"thorax_sensor", src.has_thorax_sensor()}});
  if (!station) {
    return fail(kCmd, station.error().message, is_usage_error(station.error()) ? 2 : 1);
  }
  std::optional<mqtt::StationSink> station_sink;
  if (*station != nullptr && !(*station)->warning().empty()) {
    std::fprintf(stderr, "swingspin %s: warning: %s\n", kCmd, (*station)->warning().c_str());
  }

  std::optional<readout_io::RecordingWriter> recorder;
  if (!options.record_path.empty()) {
    readout_io::RecordingHeader header;
    header.created_utc = readout_io::utc_timestamp_now();
    header.source = src.description();
    header.calibration = calibration ? options.calibration_path : std::string();
    // The mounting in use, also uncalibrated (then with "calibration:
    // none"), so that a replay reproduces the readout exactly.
    header.mounting = setup.pipeline.mounting();
    auto w = readout_io::RecordingWriter::create(options.record_path, header, options.force);
    if (!w) {
      return fail(kCmd, w.error().message, 1);
    }
    recorder = std::move(w).value();
  }

  web::WebPublisher publisher(view->get());
  LoopConfig config;
  config.json = options.json;
  config.tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  config.rate_hz = options.rate_hz;
  config.duration_s = options.duration_s;
  config.command = kCmd;
  config.calibration_text = setup.calibration_text;
  config.recorder = recorder ? &*recorder : nullptr;
  if (*view != nullptr) {
    config.web = &publisher;
    config.web_url = (*view)->url();
    std::fprintf(stderr, "swingspin %s: the browser view is at %s\n", kCmd, config.web_url.c_str());
  }
  if (*station != nullptr) {
    config.extra_sinks.push_back(&station_sink.emplace(**station, src));
    std::fprintf(stderr, "swingspin %s: publishing as station %s on %s\n", kCmd,
                 options.mqtt.station.c_str(), options.mqtt.url.c_str());
  }
  install_readout_signals();
  if (!config.tty && !config.json) {
    std::printf("swingspin readout | %s\n%s\n", src.description().c_str(),
                setup.calibration_text.c_str());
    std::fflush(stdout);
  }
  auto result = run_display_loop(src, setup.pipeline, config, stdout);
  publisher.flush();
  if (*station != nullptr) {
    print_station_summary(kCmd, **station, stderr);
  }
  if (recorder) {
    if (Status st = recorder->close(); !st && result) {
      return fail(kCmd, st.error().message, 1);
    }
  }
  if (!result) {
    return fail(kCmd, result.error().message, 1);
  }
  print_summary(kCmd, *result, options.json ? stderr : stdout, recorder ? &*recorder : nullptr);
  if (source_options.save_bno055_profile) {
    const std::string& path = *source_options.save_bno055_profile;
    if (Status st = src.save_sensor_profile(path); !st) {
      return fail(kCmd, st.error().message, 1);
    }
    std::fprintf(options.json ? stderr : stdout,
                 "  BNO055 calibration profile saved to %s (restored at setup when the rig "
                 "file's [devices.sensor] calibration_file or --bno055-profile names it)\n",
                 path.c_str());
  }
  return 0;
}

}  // namespace swingspin::app
