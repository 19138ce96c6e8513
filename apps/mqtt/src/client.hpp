// What a station and a remote source share (not public): a libmosquitto
// client set up for a broker (MQTT 5, credentials, TLS, backoff).
#pragma once

#include <mosquitto.h>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"

namespace swingspin::mqtt::detail {

/// A TLS handshake that fails (a certificate the CA did not sign, a host
/// name it was not made for) reaches no callback of the client library: it
/// logs it and retries. This keeps the first such log line, for a person.
/// Threading: record() from the client's thread, the rest from any.
class TlsErrors {
 public:
  [[nodiscard]] bool failed() const noexcept { return failed_.load(); }
  [[nodiscard]] std::string first() const {
    const std::lock_guard lock(mu_);
    return first_;
  }
  /// Called after each record() (without the caller's locks).
  void on_error(std::function<void()> f) { on_error_ = std::move(f); }
  void record(std::string_view line);
  /// Forgets what was recorded: the connection was made (a later lost
  /// connection logs TLS lines that are not a refused certificate).
  void clear();

 private:
  mutable std::mutex mu_;
  std::string first_;
  std::atomic<bool> failed_{false};
  std::function<void()> on_error_;
};

/// The client's destruction also ends its TlsErrors' watch.
struct ClientDeleter {
  void operator()(mosquitto* m) const noexcept;
};
using ClientPtr = std::unique_ptr<mosquitto, ClientDeleter>;

/// A client named `client_id` with `obj` for its callbacks: MQTT 5, the
/// credentials, TLS for mqtts (ca_file, else the system's CAs), reconnect
/// backoff 1 s doubling to 30 s. Errors: a TLS set-up the library refuses.
/// `tls` (for mqtts, may be null) gets the handshake's failures; it must
/// outlive the client.
Result<ClientPtr> make_client(const std::string& client_id, void* obj, const BrokerAddress& broker,
                              const std::optional<Credentials>& credentials,
                              const std::string& ca_file, TlsErrors* tls = nullptr);

/// The error for a failed TLS handshake: what the library said, and what
/// to check (the CA file, the host name).
Error tls_error(const BrokerAddress& broker, const std::string& ca_file, const TlsErrors& tls,
                std::string_view option = "--mqtt");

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
