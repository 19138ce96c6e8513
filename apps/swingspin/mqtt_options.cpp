#include "mqtt_options.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <utility>

#include <CLI/CLI.hpp>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/mqtt/remote_source.hpp"

namespace swingspin::app {

void add_mqtt_options(CLI::App* sub, MqttOptions& o, MqttRole role) {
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
  if (role == MqttRole::publish_or_read) {
    sub->add_option("--from", o.from,
                    "Read another station's samples from the --mqtt broker instead of a local "
                    "sensor (its published sensor orientations, with this rig file and "
                    "calibration)");
  }
  sub->add_option("--mqtt-rate", o.rate_hz, "Publish at most this many samples a second (0: all)")
      ->check(CLI::Range(0.0, 10000.0));
}

Result<BrokerLogin> broker_login(const MqttOptions& o) {
  auto broker = mqtt::parse_broker_url(o.url);
  if (!broker) {
    return broker.error();
  }
  if (!o.ca_file.empty() && !broker->tls) {
    return Error{ErrorCode::out_of_range, "--mqtt-ca is for an mqtts:// broker"};
  }
  if (!o.ca_file.empty() && !std::ifstream(o.ca_file).good()) {
    return Error{ErrorCode::out_of_range,
                 "--mqtt-ca " + o.ca_file + ": cannot be read (the CA certificate, PEM)"};
  }
  auto credentials = mqtt::read_credentials(o.credentials_file);
  if (!credentials) {
    return credentials.error();
  }
  return BrokerLogin{*broker, *credentials, o.ca_file};
}

Result<std::unique_ptr<rig::SampleSource>> open_remote(const MqttOptions& o) {
  if (o.url.empty()) {
    return Error{ErrorCode::out_of_range, "--from needs --mqtt URL (the broker to read it from)"};
  }
  auto login = broker_login(o);
  if (!login) {
    return login.error();
  }
  mqtt::RemoteSourceOptions ro;
  ro.broker = login->broker;
  ro.credentials = login->credentials;
  ro.ca_file = login->ca_file;
  ro.station = o.from;
  return mqtt::open_remote_source(ro);
}

Result<std::unique_ptr<rig::SampleSource>> open_sample_source(const RigDescription& rig,
                                                              const rig::SourceOptions& given,
                                                              const rig::SourceOptions& resolved,
                                                              const MqttOptions& mqtt) {
  if (mqtt.from.empty()) {
    return rig::open_source(rig, resolved);
  }
  if (given.sim_options_given) {
    return Error{ErrorCode::out_of_range,
                 "--from reads another station's sensor: no simulated rig's options"};
  }
  if (!resolved.port.empty() || resolved.hid || !resolved.bridge_port.empty()) {
    return Error{ErrorCode::out_of_range,
                 "--from reads another station's sensor: give it or a local sensor (--port, "
                 "--hid, --bridge, the rig file's [devices.sensor] with --hardware), not both"};
  }
  return open_remote(mqtt);
}

void adapt_mirror_to_source(const rig::SampleSource& source, rig::MirrorOptions& options) {
  if (source.kind() != rig::SourceKind::remote) {
    return;
  }
  const double rate_hz = source.nominal_rate_hz();
  const double periods_s = rate_hz > 0.0 ? 3.0 / rate_hz : 0.0;
  options.stale_after_s = std::max(options.stale_after_s, periods_s) + kRemoteLatencyAllowance_s;
}

Status check_mqtt_options(const MqttOptions& o) {
  if (o.url.empty()) {
    if (!o.station.empty() || !o.credentials_file.empty() || !o.ca_file.empty() ||
        o.rate_hz > 0.0 || !o.from.empty()) {
      return Error{ErrorCode::out_of_range,
                   o.from.empty() ? "--station, --mqtt-credentials, --mqtt-ca and --mqtt-rate "
                                    "need --mqtt URL"
                                  : "--station, --from, --mqtt-credentials, --mqtt-ca and "
                                    "--mqtt-rate need --mqtt URL"};
    }
    return {};
  }
  if (o.station.empty() && o.from.empty()) {
    return Error{ErrorCode::out_of_range,
                 "--mqtt needs --station NAME to publish (e.g. --station bench1)"};
  }
  if (!o.station.empty()) {
    if (Status st = mqtt::check_station_name(o.station); !st) {
      return st.error();
    }
  }
  if (!o.from.empty()) {
    if (Status st = mqtt::check_station_name(o.from, "--from"); !st) {
      return st.error();
    }
  }
  auto login = broker_login(o);
  if (!login) {
    return login.error();
  }
  return {};
}

Result<std::unique_ptr<mqtt::Station>> start_station(const MqttOptions& o, nlohmann::json info) {
  if (Status st = check_mqtt_options(o); !st) {
    return st.error();
  }
  if (o.url.empty() || o.station.empty()) {
    return std::unique_ptr<mqtt::Station>();  // no station (--from alone: read, publish nothing)
  }
  auto login = broker_login(o);
  if (!login) {
    return login.error();
  }
  mqtt::StationOptions so;
  so.broker = login->broker;
  so.credentials = login->credentials;
  so.ca_file = login->ca_file;
  so.station = o.station;
  so.info = std::move(info);
  so.max_rate_hz = o.rate_hz;
  return mqtt::Station::connect(so);
}

void print_station_summary(const char* command, mqtt::Station& st, std::FILE* out) {
  st.drain(5.0);
  const mqtt::StationStats s = st.stats();
  std::fprintf(out,
               "swingspin %s: station %s: %llu samples published, %llu dropped, %llu under "
               "the rate cap, %llu events acknowledged, %llu dropped%s%s\n",
               command, st.station().c_str(), static_cast<unsigned long long>(s.samples_sent),
               static_cast<unsigned long long>(s.samples_dropped),
               static_cast<unsigned long long>(s.samples_skipped),
               static_cast<unsigned long long>(s.events_sent),
               static_cast<unsigned long long>(s.events_dropped),
               st.last_error().empty() ? "" : "; ", st.last_error().c_str());
}

Status CommandStation::start(const MqttOptions& options, nlohmann::json info) {
  info["command"] = command_;
  auto station = start_station(options, std::move(info));
  if (!station) {
    return station.error();
  }
  station_ = std::move(station).value();
  if (station_ != nullptr) {
    if (!station_->warning().empty()) {
      std::fprintf(stderr, "swingspin %s: warning: %s\n", command_, station_->warning().c_str());
    }
    std::fprintf(stderr, "swingspin %s: publishing as station %s on %s\n", command_,
                 options.station.c_str(), options.url.c_str());
  }
  return {};
}

void CommandStation::sample(nlohmann::json sample, double t_s) {
  if (station_ != nullptr) {
    station_->publish_sample(std::move(sample), t_s);
  }
}

void CommandStation::event(const char* name, double t_s, nlohmann::json fields) {
  if (station_ != nullptr) {
    fields["event"] = name;
    fields["t_s"] = t_s;
    station_->publish_event(std::move(fields));
  }
}

void CommandStation::model_sample(double t_s, const Rotation& q_thorax_humerus) {
  if (station_ == nullptr) {
    return;
  }
  const AnatomicalReadout a = anatomical_readout(q_thorax_humerus);
  nlohmann::json j = json::event_json("model");
  j.update({{"t_s", json::clean(t_s)},
            {"q_thorax_humerus", json::rotation_json(q_thorax_humerus)},
            {"isb", json::isb_json(a.isb)},
            {"swing_spin", json::swing_spin_json(a.swing_spin)}});
  station_->publish_sample(std::move(j), t_s);
}

void CommandStation::mirror_report(const rig::MirrorReport& r) {
  if (station_ == nullptr) {
    return;
  }
  const rig::MirrorStatus& st = r.status;
  station_->publish_sample(rig::mirror_json(r), st.t_s);
  if (st.state != mirror_state_) {
    mirror_state_ = st.state;
    nlohmann::json fields = nlohmann::json::object();
    if (st.state == rig::MirrorState::holding) {
      fields["hold_reason"] = std::string(rig::to_string(st.hold_reason));
    }
    if (st.state == rig::MirrorState::stopped || st.state == rig::MirrorState::fault) {
      fields["message"] = session_ != nullptr ? session_->halt_text() : std::string();
      halt_published_ = true;
    }
    const char* name = st.state == rig::MirrorState::stopped ? "stop"
                       : st.state == rig::MirrorState::fault ? "fault"
                                                             : nullptr;
    const std::string state(rig::to_string(st.state));
    event(name != nullptr ? name : state.c_str(), st.t_s, std::move(fields));
  }
  if (st.clamped != clamped_) {
    clamped_ = st.clamped;
    event(clamped_ ? "clamped" : "unclamped", st.t_s,
          clamped_ ? nlohmann::json{{"distance_deg", rad_to_deg(st.clamp_distance_rad)}}
                   : nlohmann::json::object());
  }
}

void CommandStation::finish() {
  if (station_ != nullptr) {
    if (session_ != nullptr) {
      const ControllerState cs = session_->controller().state();
      if (!halt_published_ && (cs == ControllerState::stopped || cs == ControllerState::fault)) {
        event(cs == ControllerState::stopped ? "stop" : "fault", session_->time_s(),
              {{"message", session_->halt_text()}});
      }
    }
    print_station_summary(command_, *station_, stderr);
    station_.reset();
  }
}

}  // namespace swingspin::app
