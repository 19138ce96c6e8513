#include "client.hpp"

#include <map>
#include <mutex>

namespace swingspin::mqtt::detail {

namespace {

/// The clients whose TLS failures are watched (the library's log callback
/// knows the client, not its TlsErrors).
std::mutex g_watch_mu;                       // NOLINT: guards g_watched
std::map<mosquitto*, TlsErrors*> g_watched;  // NOLINT

void on_log(mosquitto* m, void* /*obj*/, int level, const char* line) {
  if (level != MOSQ_LOG_ERR || line == nullptr) {
    return;  // debug lines come with every packet, from any thread
  }
  TlsErrors* tls = nullptr;
  {
    const std::lock_guard lock(g_watch_mu);
    const auto it = g_watched.find(m);
    if (it != g_watched.end()) {
      tls = it->second;
    }
  }
  const std::string_view text(line);
  if (tls != nullptr && (text.find("OpenSSL") != std::string_view::npos ||
                         text.find("TLS") != std::string_view::npos ||
                         text.find("certificate") != std::string_view::npos)) {
    tls->record(text);
  }
}

}  // namespace

void TlsErrors::record(std::string_view line) {
  {
    const std::lock_guard lock(mu_);
    if (first_.empty()) {
      first_ = std::string(line);
    }
  }
  failed_.store(true);
  if (on_error_) {
    on_error_();
  }
}

void TlsErrors::clear() {
  const std::lock_guard lock(mu_);
  first_.clear();
  failed_.store(false);
}

void ClientDeleter::operator()(mosquitto* m) const noexcept {
  {
    const std::lock_guard lock(g_watch_mu);
    g_watched.erase(m);
  }
  mosquitto_destroy(m);
}

Error tls_error(const BrokerAddress& broker, const std::string& ca_file, const TlsErrors& tls,
                std::string_view option) {
  return Error{
      ErrorCode::device_config,
      std::string(option) + " " + broker.url() + ": the TLS handshake failed (" + tls.first() +
          "): the broker's certificate must be signed by the CA in " +
          (ca_file.empty() ? std::string("the system's certificates (or give --mqtt-ca FILE)")
                           : "--mqtt-ca " + ca_file) +
          " and be made for the host " + broker.host};
}

Result<ClientPtr> make_client(const std::string& client_id, void* obj, const BrokerAddress& broker,
                              const std::optional<Credentials>& credentials,
                              const std::string& ca_file, TlsErrors* tls) {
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
  if (broker.tls && tls != nullptr) {
    const std::lock_guard lock(g_watch_mu);
    g_watched[m.get()] = tls;
    mosquitto_log_callback_set(m.get(), &on_log);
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
