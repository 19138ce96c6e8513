// A station on an MQTT broker (docs/MQTT.md): what `readout --mqtt URL
// --station NAME` publishes.
//
//   swingspin/<station>/sample  each sample, the readout sample's JSON
//                               (swingspin/json/sample_json.hpp, schema 2)
//                               with "utc" added; QoS 0; capped at
//                               max_rate_hz when given
//   swingspin/<station>/status  retained, QoS 1: {"state": "online", ...what
//                               the station is, "connects" (1, then 2 after
//                               a first reconnection...), "samples_dropped"
//                               (so far)}; the broker's last will
//                               sets {"state": "offline"} when the station
//                               vanishes (kill -9, a lost network)
//   swingspin/<station>/event   QoS 1: stop, fault, link lost/back, ...
//
// Never blocking: publish_*() put the message in a bounded queue (a full
// queue drops its oldest sample, counted) and return; the client's own
// thread (libmosquitto's loop) sends. A broker that is down at the start or
// goes away is retried with exponential backoff (1 s .. 30 s); samples
// produced meanwhile are dropped and counted, the station goes on locally.
// At most kMaxInFlight messages are handed to the client library and not
// yet sent, so its own queue stays bounded too.
//
// Refusals that a person must fix are errors of connect() (a wrong user
// name or password, a TLS failure) or, found later, last_error() (a topic
// outside the broker's ACL: MQTT 5's "not authorized" on the status).
//
// Threading: publish_*() and stats() from any thread (a mutex, held for a
// queue operation); never from a control tick (they allocate).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"

namespace swingspin::mqtt {

struct StationOptions {
  BrokerAddress broker;
  std::optional<Credentials> credentials;
  std::string ca_file;  ///< mqtts: the CA that signed the broker's certificate
  std::string station;
  /// What the station is (rig, sensor, calibration, rate): the retained
  /// status's fields besides "state", "station", "utc".
  nlohmann::json info = nlohmann::json::object();
  /// Samples a second at most; 0: every sample.
  double max_rate_hz = 0.0;
  std::size_t queue_capacity = 256;
  /// How long connect() waits for the broker's first answer before going
  /// on and retrying in the background.
  double connect_wait_s = 3.0;
  int keepalive_s = 10;
};

struct StationStats {
  std::uint64_t samples_offered = 0;
  /// Written to the broker's connection (a sample the client library held
  /// when the connection went counts as dropped instead).
  std::uint64_t samples_sent = 0;
  std::uint64_t samples_skipped = 0;  ///< under the rate cap (not a loss)
  std::uint64_t samples_dropped = 0;  ///< lost: queue full or broker away
  std::uint64_t events_sent = 0;      ///< acknowledged by the broker (QoS 1)
  /// Lost: the event queue was full (the broker away that long); the oldest
  /// goes first.
  std::uint64_t events_dropped = 0;
  std::uint64_t connects = 0;  ///< successful connections so far
  bool connected = false;
};

class Station {
 public:
  static constexpr std::size_t kMaxInFlight = 64;

  /// Connects (waiting up to options.connect_wait_s for the broker's
  /// answer), publishes the retained status. Errors: a refused login or
  /// TLS set-up (device_config, naming the broker and what to change), a
  /// bad station name (out_of_range). A broker that does not answer is
  /// not an error: the station retries in the background (warning()).
  static Result<std::unique_ptr<Station>> connect(const StationOptions& options);
  ~Station();
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;
  Station(Station&&) = delete;
  Station& operator=(Station&&) = delete;

  /// One sample (a sample_json object; "utc" is added). `t_s`: the
  /// source's time, for the rate cap.
  void publish_sample(nlohmann::json sample, double t_s);
  /// One event (e.g. {"event": "link_lost", "message": ...}; "utc" and
  /// "station" are added), QoS 1.
  void publish_event(nlohmann::json event);
  /// Waits (up to timeout_s of wall time) until every queued message has
  /// been handed to the connection, for a clean end; false if not.
  bool drain(double timeout_s);

  [[nodiscard]] StationStats stats() const;
  /// What went wrong after connect() (a refused topic, a lost broker), for
  /// a person; empty while all is well.
  [[nodiscard]] std::string last_error() const;
  /// Why connect() went on without an answer; empty when it connected.
  [[nodiscard]] const std::string& warning() const noexcept;
  [[nodiscard]] const std::string& station() const noexcept;

  struct Impl;

 private:
  explicit Station(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// "2026-12-23T21:08:21.123Z": now, UTC, milliseconds.
std::string utc_now();

}  // namespace swingspin::mqtt
