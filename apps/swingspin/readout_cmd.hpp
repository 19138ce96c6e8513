// `swingspin readout` and `swingspin replay`: the live anatomical readout of a
// sensor on the humerus (core/readout.hpp), in the terminal, as JSON lines,
// and recorded to CSV (readout_io/recording.hpp); docs/READOUT.md is the
// user's description (sign conventions, singular poses, tolerances, file
// formats, the flush policy). The sources, the pipeline and the loop are the
// rig layer's (swingspin/rig/); the display is readout_loop.hpp's.
#pragma once

#include <string>

#include "mqtt_options.hpp"
#include "swingspin/rig/source_options.hpp"
#include "web_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct ReadoutOptions {
  std::string rig_path;  ///< empty: the default rig
  rig::SourceOptions source;
  std::string calibration_path;  ///< empty: uncalibrated (the rig's nominal mounting)
  bool json = false;
  std::string record_path;  ///< empty: no recording
  bool force = false;       ///< --force: replace an existing recording
  double rate_hz = 30.0;    ///< terminal refresh, 20..100
  double duration_s = 0.0;  ///< of sensor time; 0: until Ctrl-C
  WebOptions web;           ///< --web: the browser view
  MqttOptions mqtt;         ///< --mqtt: a station on a broker
};

struct ReplayOptions {
  std::string path;
  std::string rig_path;  ///< for a recording without a mounting in its header
  bool json = false;
  double speed = 1.0;  ///< times the recorded pace; 0: as fast as it goes
  double rate_hz = 30.0;
  WebOptions web;              ///< --web: the browser view
  bool web_start_now = false;  ///< --web-start-now: do not wait for a page
  bool strict = false;         ///< --strict: a defect in the recording is an error
  std::string export_sto;      ///< --export-sto: OpenSense orientations
  std::string export_mot;      ///< --export-mot: the angles as an OpenSim motion
  std::string plot_svg;        ///< --plot: an SVG plot
};

/// Registers `readout` on `app` (filling `options` when parsed); the caller
/// checks ->parsed() and calls run_readout.
CLI::App* add_readout_command(CLI::App& app, ReadoutOptions& options);
/// Exit status: 0 after a clean stop (duration, Ctrl-C, a closed pipe), 1
/// when the rig file (--hardware without [devices.sensor] included), the
/// calibration file, the sensor, the recording or --save-bno055-profile
/// fails (the message says which and where), 2 for options that conflict.
int run_readout(const ReadoutOptions& options);

CLI::App* add_replay_command(CLI::App& app, ReplayOptions& options);
/// Exit status: 0 at the end of the recording (a cut-short last row is
/// skipped with a warning on stderr, as are time going backwards and
/// recorded angles that disagree with the recomputed ones), 1 for a file
/// that cannot be read or parsed or an export that cannot be written, 2 for
/// bad options, 3 with --strict when the recording has a defect (the
/// warnings say which lines; nothing is played or written). With
/// --export-sto, --export-mot or --plot it writes those files and exits
/// without playing. With --web it waits for a page (unless
/// --web-start-now) and, after the end, keeps serving the last pose until
/// Ctrl-C.
int run_replay(const ReplayOptions& options);

}  // namespace swingspin::app
