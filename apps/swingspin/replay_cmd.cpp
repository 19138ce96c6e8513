// `swingspin replay`: a recording of `readout --record` through the readout
// again (readout_cmd.hpp declares it).
#include <unistd.h>

#include <cstdio>
#include <optional>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "readout_cmd.hpp"
#include "readout_loop.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/replay_source.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/web/publisher.hpp"

namespace swingspin::app {

using rig::open_replay_source;
using rig::ReadoutSetup;
using rig::replay_needs_rig;
using rig::replay_setup;
namespace {

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "swingspin replay: %s\n", message.c_str());
  return code;
}

}  // namespace

CLI::App* add_replay_command(CLI::App& app, ReplayOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "replay", "Play a recording made with `swingspin readout --record` through the readout.");
  sub->add_option("FILE", o.path, "The recording (CSV)")->required();
  sub->add_option("--rig", o.rig_path,
                  "Rig file, for a recording without a mounting in its header (default: the "
                  "gimbal)");
  sub->add_flag("--json", o.json, "One JSON object per sample, flushed (docs/READOUT.md)");
  sub->add_option("--speed", o.speed, "Times the recorded pace (0: as fast as it goes)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  sub->add_option("--rate-hz", o.rate_hz, "Terminal refresh rate")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 100.0));
  add_web_options(sub, o.web);
  return sub;
}

int run_replay(const ReplayOptions& options) {
  auto recording = readout_io::read_recording(options.path);
  if (!recording) {
    return fail(recording.error().message, 1);
  }
  for (const std::string& w : recording->warnings) {
    std::fprintf(stderr, "swingspin replay: warning: %s\n", w.c_str());
  }
  if (recording->rows.empty()) {
    return fail(options.path + ": the recording has no samples", 1);
  }
  const bool thorax = recording->rows.front().q_world_thorax_imu.has_value();
  std::optional<RigDescription> rig;
  if (replay_needs_rig(recording->header)) {
    const std::string rig_path =
        options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
    auto loaded = rigfile::load_rig_file(rig_path);
    if (!loaded) {
      return fail(loaded.error().message, 1);
    }
    rig = std::move(loaded).value();
  }
  ReadoutSetup setup = replay_setup(recording->header, thorax, rig ? &*rig : nullptr);
  auto source = open_replay_source(std::move(recording).value(), options.speed, options.path);
  if (!source) {
    return fail(source.error().message, 2);
  }
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(view.error().message, 1);
  }
  web::WebPublisher publisher(view->get());
  LoopConfig config;
  config.json = options.json;
  config.tty = isatty(STDOUT_FILENO) == 1 && !options.json;
  config.rate_hz = options.rate_hz;
  config.command = "replay";
  config.calibration_text = setup.calibration_text;
  if (*view != nullptr) {
    config.web = &publisher;
    config.web_url = (*view)->url();
    std::fprintf(stderr, "swingspin replay: the browser view is at %s\n", config.web_url.c_str());
  }
  install_readout_signals();
  if (!config.tty && !config.json) {
    std::printf("swingspin replay | %s\n%s\n", (*source)->description().c_str(),
                setup.calibration_text.c_str());
    std::fflush(stdout);
  }
  auto result = run_display_loop(**source, setup.pipeline, config, stdout);
  publisher.flush();
  if (!result) {
    return fail(result.error().message, 1);
  }
  print_summary("replay", *result, options.json ? stderr : stdout, nullptr);
  return 0;
}

}  // namespace swingspin::app
