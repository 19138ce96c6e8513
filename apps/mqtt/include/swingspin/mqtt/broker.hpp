// Where a station's broker is and who the station is: the broker's URL,
// the credentials (from a file or the environment, never the command line),
// the station's name and its topics (docs/MQTT.md).
//
//   mqtt://HOST[:PORT]   plain TCP, port 1883 by default
//   mqtts://HOST[:PORT]  TLS, port 8883 by default (a CA file to check the
//                        broker's certificate: --mqtt-ca FILE)
//
// Topics: swingspin/<station>/sample (QoS 0), .../status (retained, QoS 1,
// the broker's last will says offline), .../event (QoS 1).
//
// Threading: pure functions, except read_credentials (reads a file and the
// environment). Setup-time only.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"

namespace swingspin::mqtt {

struct BrokerAddress {
  bool tls = false;
  std::string host;
  int port = 1883;
  /// As a person writes it: "mqtt://host:1883".
  [[nodiscard]] std::string url() const;
};

/// Parses mqtt://HOST[:PORT] or mqtts://HOST[:PORT] (IPv6 in brackets).
/// Errors (usage) name the option and say what was wrong.
Result<BrokerAddress> parse_broker_url(std::string_view url);

struct Credentials {
  std::string username;
  std::string password;
};

/// The environment variables read when no credentials file is given.
inline constexpr const char* kUsernameVariable = "SWINGSPIN_MQTT_USERNAME";
inline constexpr const char* kPasswordVariable = "SWINGSPIN_MQTT_PASSWORD";

/// From `file` (two lines: user name, password; a file over 4 KiB or with
/// more lines is refused) when it is not empty, else from
/// SWINGSPIN_MQTT_USERNAME / SWINGSPIN_MQTT_PASSWORD; none when neither
/// gives a user name (an anonymous client).
Result<std::optional<Credentials>> read_credentials(const std::string& file);

/// A station's name: 1..64 of [A-Za-z0-9_-] (no '/', '+', '#': it is one
/// topic level). `option` names the option in the error.
Status check_station_name(std::string_view name, std::string_view option = "--station");

/// swingspin/<station>/<leaf>.
std::string station_topic(std::string_view station, std::string_view leaf);

}  // namespace swingspin::mqtt
