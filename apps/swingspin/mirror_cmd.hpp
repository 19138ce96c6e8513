// `swingspin mirror`: the model follows a sensor on a student's arm, live
// (apps/rig mirror.hpp: the tracking law, the states; mirror_loop.hpp: the
// loop). Options and printing only. The student's sensor as `readout` takes
// it (--port / --hid / --bridge / --hardware; by default the simulated
// student arm in process, moving through --motion); the model's servos as
// `drive` drives them (the simulated rig in process by default,
// --servo-port for a servo controller on a serial port, --hardware for the
// rig file's [devices]); or with --mqtt URL --from STATION another
// station's sensor over a broker (docs/MQTT.md); --web for the browser
// view. docs/MIRROR.md is the user's description.
#pragma once

#include <string>

#include "mqtt_options.hpp"
#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/source_options.hpp"
#include "web_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct MirrorCmdOptions {
  std::string rig_path;  ///< the model's rig file; empty: the default rig
  rig::SourceOptions source;
  std::string servo_port;  ///< the model's servo controller port
  int servo_baud = 0;
  std::string calibration_path;
  bool json = false;
  std::string record_path;  ///< the student's and the model's pose per sample
  bool force = false;       ///< replace an existing record_path
  double rate_hz = 100.0;   ///< control loop
  double report_hz = 10.0;  ///< terminal / JSON lines
  double duration_s = 0.0;  ///< rig time; 0: until Ctrl-C
  double long_gap_s = 1.0;
  double lead_ms = 0.0;
  /// --mqtt URL --from STATION: the student's sensor on another machine
  /// (the only way anything received over MQTT moves a model); --station:
  /// publish this mirror's student samples and events.
  MqttOptions mqtt;
  /// --web: the browser view shows both arms (the student's as a ghost)
  /// and plots the tracking error (docs/MIRROR.md).
  WebOptions web;
};

CLI::App* add_mirror_command(CLI::App& app, MirrorCmdOptions& options);
/// Exit status: 0 after the duration or Ctrl-C, 1 when a file or device
/// fails (the message says which) or the e-stop or a fault ended it, 2 for
/// options that conflict.
int run_mirror(const MirrorCmdOptions& options);

}  // namespace swingspin::app
