// What a station and a remote source share (not public): a libmosquitto
// client set up for a broker (MQTT 5, credentials, TLS, backoff).
#pragma once

#include <mosquitto.h>

#include <memory>
#include <optional>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"

namespace swingspin::mqtt::detail {

struct ClientDeleter {
  void operator()(mosquitto* m) const noexcept { mosquitto_destroy(m); }
};
using ClientPtr = std::unique_ptr<mosquitto, ClientDeleter>;

/// A client named `client_id` with `obj` for its callbacks: MQTT 5, the
/// credentials, TLS for mqtts (ca_file, else the system's CAs), reconnect
/// backoff 1 s doubling to 30 s. Errors: a TLS set-up the library refuses.
Result<ClientPtr> make_client(const std::string& client_id, void* obj, const BrokerAddress& broker,
                              const std::optional<Credentials>& credentials,
                              const std::string& ca_file);

/// A CONNACK or PUBACK reason code for a person: "Not authorized (MQTT
/// reason 135)".
std::string reason(int rc);

/// True for a CONNACK that refuses the login (MQTT 5: 134, 135; 3.1.1: 4, 5).
bool login_refused(int rc) noexcept;

/// What to check after a refused login.
inline constexpr const char* kCheckCredentials =
    " (check the user name and password in --mqtt-credentials FILE or "
    "SWINGSPIN_MQTT_USERNAME/SWINGSPIN_MQTT_PASSWORD)";

}  // namespace swingspin::mqtt::detail
