// A command's MQTT options (`readout`; docs/MQTT.md): --mqtt URL,
// --station NAME, --mqtt-credentials FILE, --mqtt-ca FILE, --mqtt-rate HZ.
// Credentials never on the command line: a file, or the environment
// (SWINGSPIN_MQTT_USERNAME, SWINGSPIN_MQTT_PASSWORD).
//
// Threading: setup-time code only.
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/station.hpp"
#include "swingspin/rig/source.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct MqttOptions {
  std::string url;  ///< empty: no station
  std::string station;
  std::string credentials_file;
  std::string ca_file;
  double rate_hz = 0.0;
  std::string from;  ///< --from STATION: read that station's samples
};

/// Registers the options on `sub`.
void add_mqtt_options(CLI::App* sub, MqttOptions& options);

/// The remote station's samples (--from), as a sample source.
Result<std::unique_ptr<rig::SampleSource>> open_remote(const MqttOptions& options);

/// The station, connected when options.url is given (else a null pointer);
/// `info` goes into its retained status. Errors name the option to change.
Result<std::unique_ptr<mqtt::Station>> start_station(const MqttOptions& options,
                                                     nlohmann::json info);

}  // namespace swingspin::app
