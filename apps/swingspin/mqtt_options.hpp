// A command's MQTT options (docs/MQTT.md): --mqtt URL, --station NAME,
// --mqtt-credentials FILE, --mqtt-ca FILE, --mqtt-rate HZ, and for the
// commands that read a sensor (readout, mirror) --from STATION.
// Credentials never on the command line: a file, or the environment
// (SWINGSPIN_MQTT_USERNAME, SWINGSPIN_MQTT_PASSWORD).
//
// One helper per use, shared by the commands: add_mqtt_options() registers
// the options, open_sample_source() picks the local sensor or --from,
// CommandStation publishes a command's samples and events.
//
// Threading: setup-time code, except CommandStation's sample() and event()
// (the command's sample or report loop: they allocate, never from a
// control tick).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"
#include "swingspin/mqtt/station.hpp"
#include "swingspin/rig/mirror.hpp"
#include "swingspin/rig/mirror_loop.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/source.hpp"
#include "swingspin/rig/source_options.hpp"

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

/// Whether a command may read another station's sensor (--from).
enum class MqttRole : std::uint8_t { publish, publish_or_read };

/// Registers the options on `sub` (--from only for publish_or_read).
void add_mqtt_options(CLI::App* sub, MqttOptions& options, MqttRole role = MqttRole::publish);

/// The broker and how to log in, from --mqtt, --mqtt-credentials (or the
/// environment) and --mqtt-ca: what --from and --station share.
struct BrokerLogin {
  mqtt::BrokerAddress broker;
  std::optional<mqtt::Credentials> credentials;
  std::string ca_file;
};
/// Errors name the option to change (usage errors: "--mqtt...").
Result<BrokerLogin> broker_login(const MqttOptions& options);

/// The remote station's samples (--from), as a sample source.
Result<std::unique_ptr<rig::SampleSource>> open_remote(const MqttOptions& options);

/// The command's sensor: --from's station when given (then `given`, the
/// command line's source options, must name no local sensor nor simulated
/// rig's option: a usage error), else rig::open_source(rig, resolved).
Result<std::unique_ptr<rig::SampleSource>> open_sample_source(const RigDescription& rig,
                                                              const rig::SourceOptions& given,
                                                              const rig::SourceOptions& resolved,
                                                              const MqttOptions& mqtt);

/// The mirror's timing for a remote student's sensor: a sample counts as
/// fresh for three of the station's periods plus kRemoteLatencyAllowance_s
/// (the network's latency and jitter; each sample's age on arrival counts
/// against it). Unchanged for a local source.
inline constexpr double kRemoteLatencyAllowance_s = 0.1;
void adapt_mirror_to_source(const rig::SampleSource& source, rig::MirrorOptions& options);

/// The options checked as far as can be without a broker: the URL, the
/// station's name, the credentials file and the CA file (readable). For a
/// command to call before it opens a device: a bad option then fails
/// first, with nothing opened (usage errors name the option).
Status check_mqtt_options(const MqttOptions& options);

/// The station, connected when options.url is given (else a null pointer);
/// `info` goes into its retained status. Errors name the option to change.
Result<std::unique_ptr<mqtt::Station>> start_station(const MqttOptions& options,
                                                     nlohmann::json info);

/// "station lab1: 150 samples published, 0 dropped, ..." on `out`, after
/// draining the queue (up to 5 s).
void print_station_summary(const char* command, mqtt::Station& station, std::FILE* out);

/// A command's station (demo, drive, sim, mirror): nothing when --mqtt is
/// not given. start() connects (warnings and "publishing as" on stderr);
/// sample() and event() publish (never blocking: the station's queues);
/// finish() drains and prints the summary on stderr.
class CommandStation {
 public:
  explicit CommandStation(const char* command) : command_(command) {}
  /// `info`: what the station is (rig, source, rate...), for its status.
  Status start(const MqttOptions& options, nlohmann::json info);
  [[nodiscard]] bool active() const noexcept { return station_ != nullptr; }
  [[nodiscard]] mqtt::Station* station() noexcept { return station_.get(); }
  void sample(nlohmann::json sample, double t_s);
  /// The model's pose as a sample: {"schema", "event": "model", "t_s",
  /// "q_thorax_humerus", "isb", "swing_spin"} (the readout's encoders).
  void model_sample(double t_s, const Rotation& q_thorax_humerus);
  /// A mirror's report: published as a sample (rig::mirror_json, what
  /// `mirror --json` prints), and its changes as events: "following",
  /// "holding" (with hold_reason), "waiting_for_key", "clamped" (with the
  /// distance) and "unclamped", "stop", "fault".
  void mirror_report(const rig::MirrorReport& report);
  /// At finish(), a session that ended stopped or in a fault publishes a
  /// "stop" or "fault" event with what happened (RigSession::halt_text()).
  void watch(rig::RigSession& session) noexcept { session_ = &session; }
  /// {"event": name, "t_s": t_s, ...fields}.
  void event(const char* name, double t_s, nlohmann::json fields = nlohmann::json::object());
  void finish();
  ~CommandStation() { finish(); }
  CommandStation(const CommandStation&) = delete;
  CommandStation& operator=(const CommandStation&) = delete;
  CommandStation(CommandStation&&) = delete;
  CommandStation& operator=(CommandStation&&) = delete;

 private:
  const char* command_;
  rig::RigSession* session_ = nullptr;
  std::optional<rig::MirrorState> mirror_state_;
  bool clamped_ = false;
  bool halt_published_ = false;
  std::unique_ptr<mqtt::Station> station_;
};

}  // namespace swingspin::app
