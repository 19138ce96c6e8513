// `swingspin view --mqtt URL`: the class view (docs/MQTT.md#the-class-view):
// every listed station's samples, status and events from the broker
// (swingspin::mqtt::ClassWatch), served as a browser page with one small
// arm and its ISB angles per station (apps/web/page/class.html). It only
// shows: it publishes nothing and nothing it receives moves anything.
#pragma once

#include <string>
#include <vector>

#include "mqtt_options.hpp"
#include "web_options.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct ViewCmdOptions {
  MqttOptions mqtt;            ///< url, credentials_file, ca_file
  std::string stations = "+";  ///< "a,b,c" or "+" (every station)
  WebOptions web;              ///< always enabled
  /// Stop after this many seconds (0: at Ctrl-C or SIGTERM).
  double duration_s = 0.0;
};

CLI::App* add_view_command(CLI::App& app, ViewCmdOptions& options);

/// The station names of --stations: empty for "+"; else each checked
/// (a usage error names the bad one). Duplicates are kept once.
Result<std::vector<std::string>> parse_station_list(const std::string& text);

/// Exit status: 0 at Ctrl-C / SIGTERM / the duration, 1 when the broker
/// refuses or does not answer or the page cannot be served, 2 for bad
/// options.
int run_view(const ViewCmdOptions& options);

}  // namespace swingspin::app
