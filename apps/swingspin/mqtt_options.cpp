#include "mqtt_options.hpp"

#include <utility>

#include <CLI/CLI.hpp>

#include "swingspin/mqtt/remote_source.hpp"

namespace swingspin::app {

void add_mqtt_options(CLI::App* sub, MqttOptions& o) {
  sub->add_option("--mqtt", o.url,
                  "Publish on this MQTT broker as a station: mqtt://HOST[:PORT] or "
                  "mqtts://HOST[:PORT] (docs/MQTT.md)");
  sub->add_option("--station", o.station,
                  "The station's name, one topic level: swingspin/NAME/sample, .../status, "
                  ".../event (letters, digits, _ and -)");
  sub->add_option("--mqtt-credentials", o.credentials_file,
                  "File of two lines, the broker's user name and password (else "
                  "SWINGSPIN_MQTT_USERNAME and SWINGSPIN_MQTT_PASSWORD)");
  sub->add_option("--mqtt-ca", o.ca_file,
                  "mqtts: the CA certificate that signed the broker's (default: the system's)");
  sub->add_option("--from", o.from,
                  "Read another station's samples from the --mqtt broker instead of a local sensor "
                  "(its published sensor orientations, with this rig file and calibration)");
  sub->add_option("--mqtt-rate", o.rate_hz, "Publish at most this many samples a second (0: all)")
      ->check(CLI::Range(0.0, 10000.0));
}

Result<std::unique_ptr<rig::SampleSource>> open_remote(const MqttOptions& o) {
  if (o.url.empty()) {
    return Error{ErrorCode::out_of_range, "--from needs --mqtt URL (the broker to read it from)"};
  }
  auto broker = mqtt::parse_broker_url(o.url);
  if (!broker) {
    return broker.error();
  }
  auto credentials = mqtt::read_credentials(o.credentials_file);
  if (!credentials) {
    return credentials.error();
  }
  mqtt::RemoteSourceOptions ro;
  ro.broker = *broker;
  ro.credentials = *credentials;
  ro.ca_file = o.ca_file;
  ro.station = o.from;
  return mqtt::open_remote_source(ro);
}

Result<std::unique_ptr<mqtt::Station>> start_station(const MqttOptions& o, nlohmann::json info) {
  if (o.url.empty()) {
    if (!o.station.empty() || !o.credentials_file.empty() || !o.ca_file.empty() ||
        o.rate_hz > 0.0 || !o.from.empty()) {
      return Error{ErrorCode::out_of_range,
                   "--station, --from, --mqtt-credentials, --mqtt-ca and "
                   "--mqtt-rate need --mqtt URL"};
    }
    return std::unique_ptr<mqtt::Station>();
  }
  if (o.station.empty()) {
    if (!o.from.empty()) {
      return std::unique_ptr<mqtt::Station>();  // --from alone: read, publish nothing
    }
    return Error{ErrorCode::out_of_range,
                 "--mqtt needs --station NAME to publish (e.g. --station bench1) or --from "
                 "STATION to read"};
  }
  auto broker = mqtt::parse_broker_url(o.url);
  if (!broker) {
    return broker.error();
  }
  if (!o.ca_file.empty() && !broker->tls) {
    return Error{ErrorCode::out_of_range, "--mqtt-ca is for an mqtts:// broker"};
  }
  auto credentials = mqtt::read_credentials(o.credentials_file);
  if (!credentials) {
    return credentials.error();
  }
  mqtt::StationOptions so;
  so.broker = *broker;
  so.credentials = *credentials;
  so.ca_file = o.ca_file;
  so.station = o.station;
  so.info = std::move(info);
  so.max_rate_hz = o.rate_hz;
  return mqtt::Station::connect(so);
}

}  // namespace swingspin::app
