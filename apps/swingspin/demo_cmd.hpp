// `swingspin demo`: Codman's paradox on the simulated rig, the main job.
#pragma once

#include <string>

#include "mqtt_options.hpp"
#include "swingspin/rig/backend.hpp"
#include "web_options.hpp"

namespace swingspin::app {

struct DemoOptions {
  std::string rig_path;  ///< empty: the default rig
  bool json = false;
  bool realtime = false;
  double rate_hz = 100.0;
  rig::BackendOptions backend;  ///< the simulated rig unless hardware is asked for
  /// --web: serve the browser view; the simulated rig then runs in real
  /// time, and the view stays up after the demo until Ctrl-C.
  WebOptions web;
  /// With --web, start at once instead of waiting for a page to open.
  bool web_start_now = false;
  /// Plan and check the whole demo, print what each move would do, move
  /// nothing; exit 0 only when all of it would run.
  bool check = false;
  /// --mqtt URL --station NAME: publish the model's pose (the readout's
  /// sample JSON, as the browser view gets it), each move and the e-stop
  /// and faults as a station (docs/MQTT.md).
  MqttOptions mqtt;
};

/// Runs the demo, printing to standard output (with --json, one event per
/// line: swingspin/json/report_json.hpp); returns the exit status.
int run_demo(const DemoOptions& options);

}  // namespace swingspin::app
