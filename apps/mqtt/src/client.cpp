#include "client.hpp"

#include <mutex>

namespace swingspin::mqtt::detail {

Result<ClientPtr> make_client(const std::string& client_id, void* obj, const BrokerAddress& broker,
                              const std::optional<Credentials>& credentials,
                              const std::string& ca_file) {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
  ClientPtr m(mosquitto_new(client_id.c_str(), true, obj));
  if (!m) {
    return Error{ErrorCode::io, "MQTT: cannot make a client for " + broker.url()};
  }
  mosquitto_int_option(m.get(), MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
  if (credentials) {
    mosquitto_username_pw_set(m.get(), credentials->username.c_str(),
                              credentials->password.c_str());
  }
  if (broker.tls) {
    const char* ca = ca_file.empty() ? nullptr : ca_file.c_str();
    const char* ca_dir = ca_file.empty() ? "/etc/ssl/certs" : nullptr;
    if (const int rc = mosquitto_tls_set(m.get(), ca, ca_dir, nullptr, nullptr, nullptr);
        rc != MOSQ_ERR_SUCCESS) {
      return Error{ErrorCode::device_config,
                   "--mqtt-ca " + (ca_file.empty() ? std::string("(the system's CAs)") : ca_file) +
                       ": " + mosquitto_strerror(rc)};
    }
  }
  mosquitto_reconnect_delay_set(m.get(), 1, 30, true);
  return m;
}

std::string reason(int rc) {
  return std::string(mosquitto_reason_string(rc)) + " (MQTT reason " + std::to_string(rc) + ")";
}

bool login_refused(int rc) noexcept {
  return rc == 134 || rc == 135 || rc == 4 || rc == 5;
}

}  // namespace swingspin::mqtt::detail
