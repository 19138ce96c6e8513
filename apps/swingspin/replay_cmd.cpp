// `swingspin replay`: a recording of `readout --record` through the readout
// again (readout_cmd.hpp declares it).
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "readout_cmd.hpp"
#include "readout_loop.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/readout_io/recording_export.hpp"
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

// A short sleep between looks at a state (the page count, the stop flag):
// a signal cuts it short.
void nap() {
  const timespec ts{0, 50'000'000};
  nanosleep(&ts, nullptr);
}

// The exports and the plot, from the recomputed readout. 0, or 1 when a
// file cannot be written.
int write_exports(const ReplayOptions& o, const readout_io::Recording& recording,
                  const std::vector<AnatomicalReadout>& readouts) {
  std::string name = o.path;
  if (const std::size_t slash = name.find_last_of('/'); slash != std::string::npos) {
    name = name.substr(slash + 1);
  }
  auto write = [&](const std::string& path, const std::string& text) {
    if (path.empty()) {
      return true;
    }
    if (Status s = readout_io::write_text_file(path, text); !s) {
      fail(s.error().message, 1);
      return false;
    }
    std::fprintf(stderr, "swingspin replay: wrote %s (%zu samples)\n", path.c_str(),
                 readouts.size());
    return true;
  };
  const bool ok =
      write(o.export_sto,
            o.export_sto.empty() ? "" : readout_io::opensense_orientations(recording)) &&
      write(o.export_mot, o.export_mot.empty() ? "" : readout_io::motion_file(readouts, name)) &&
      write(o.plot_svg, o.plot_svg.empty()
                            ? ""
                            : readout_io::svg_plot(readouts, name, recording.header.source));
  return ok ? 0 : 1;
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
  sub->add_flag("--web-start-now", o.web_start_now,
                "With --web: start at once instead of waiting for a page to open");
  sub->add_flag("--strict", o.strict,
                "Exit with status 3, playing nothing, when the recording has a defect (time "
                "going backwards, recorded angles that disagree with the recomputed ones, a "
                "cut-short last row)");
  sub->add_option("--export-sto", o.export_sto,
                  "Write the sensors' orientations as an OpenSense orientations file (.sto) "
                  "and exit (docs/EXPORTS.md)");
  sub->add_option("--export-mot", o.export_mot,
                  "Write the ISB angles and swing/spin as an OpenSim motion file (.mot, "
                  "degrees) and exit");
  sub->add_option("--plot", o.plot_svg,
                  "Draw the angles against time and the elbow's path on the globe as an SVG "
                  "file and exit");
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
  const std::vector<AnatomicalReadout> readouts =
      readout_io::replay_readouts(*recording, setup.pipeline);
  const std::vector<std::string> defects =
      readout_io::check_recording(*recording, readouts, options.path);
  for (const std::string& w : defects) {
    std::fprintf(stderr, "swingspin replay: warning: %s\n", w.c_str());
  }
  if (options.strict && !(defects.empty() && recording->warnings.empty())) {
    return fail(options.path +
                    ": the recording has defects (the warnings above); --strict: "
                    "nothing played",
                3);
  }
  if (!options.export_sto.empty() || !options.export_mot.empty() || !options.plot_svg.empty()) {
    return write_exports(options, *recording, readouts);
  }
  auto view = start_web_view(options.web);
  if (!view) {
    return fail(view.error().message, 1);
  }
  install_readout_signals();
  if (*view != nullptr && !options.web_start_now) {
    std::fprintf(stderr,
                 "swingspin replay: waiting for a page at %s: the replay starts when one is "
                 "open (--web-start-now starts at once; Ctrl-C quits)\n",
                 (*view)->url().c_str());
    while ((*view)->stats().viewers == 0) {
      if (readout_stop_requested()) {
        return 0;
      }
      nap();
    }
  }
  // Opened now, so that the recording's pace starts when the page is there.
  auto source = open_replay_source(std::move(recording).value(), options.speed, options.path);
  if (!source) {
    return fail(source.error().message, 2);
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
  if (*view != nullptr && !readout_stop_requested()) {
    std::fprintf(stderr,
                 "swingspin replay: the recording has ended; the browser view keeps showing its "
                 "last pose at %s until Ctrl-C\n",
                 config.web_url.c_str());
    std::fflush(stderr);
    while (!readout_stop_requested()) {
      publisher.idle(false);
      nap();
    }
  }
  return 0;
}

}  // namespace swingspin::app
