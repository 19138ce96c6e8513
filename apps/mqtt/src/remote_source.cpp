#include "swingspin/mqtt/remote_source.hpp"

#include <mosquitto.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <mutex>
#include <utility>

#include <nlohmann/json.hpp>

#include "client.hpp"

namespace swingspin::mqtt {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxPayload = std::size_t{64} * 1024;
constexpr std::size_t kQueueCapacity = 1024;

Error bad(const std::string& what) {
  return Error{ErrorCode::parse, what};
}

Result<json> parse_object(std::string_view payload, const char* what) {
  if (payload.size() > kMaxPayload) {
    return bad(std::string(what) + ": over 64 KiB");
  }
  json j = json::parse(payload.begin(), payload.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    return bad(std::string(what) + ": not a JSON object");
  }
  return j;
}

Result<double> finite_number(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) {
    return bad(std::string(key) + ": a number is needed");
  }
  const double v = it->get<double>();
  if (!std::isfinite(v)) {
    return bad(std::string(key) + ": not finite");
  }
  return v;
}

Result<Rotation> quaternion(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 4) {
    return bad(std::string(key) + ": an array of 4 numbers [w, x, y, z] is needed");
  }
  double c[4];
  for (std::size_t i = 0; i < 4; ++i) {
    const json& v = (*it)[i];
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      return bad(std::string(key) + "[" + std::to_string(i) + "]: a finite number is needed");
    }
    c[i] = v.get<double>();
  }
  auto r = Rotation::from_quaternion(Quaternion::from_wxyz(c[0], c[1], c[2], c[3]));
  if (!r) {
    return bad(std::string(key) + ": " + r.error().message);
  }
  return *r;
}

bool digits(std::string_view t, std::size_t from, std::size_t n, int& out) {
  out = 0;
  for (std::size_t i = from; i < from + n; ++i) {
    if (t[i] < '0' || t[i] > '9') {
      return false;
    }
    out = out * 10 + (t[i] - '0');
  }
  return true;
}

}  // namespace

std::optional<double> parse_utc(std::string_view t) {
  // YYYY-MM-DDTHH:MM:SS[.mmm]Z
  if ((t.size() != 20 && t.size() != 24) || t[4] != '-' || t[7] != '-' || t[10] != 'T' ||
      t[13] != ':' || t[16] != ':' || t.back() != 'Z') {
    return std::nullopt;
  }
  int year = 0;
  int month = 0;
  int day = 0;
  int hour = 0;
  int minute = 0;
  int second = 0;
  int ms = 0;
  if (!digits(t, 0, 4, year) || !digits(t, 5, 2, month) || !digits(t, 8, 2, day) ||
      !digits(t, 11, 2, hour) || !digits(t, 14, 2, minute) || !digits(t, 17, 2, second)) {
    return std::nullopt;
  }
  if (t.size() == 24 && (t[19] != '.' || !digits(t, 20, 3, ms))) {
    return std::nullopt;
  }
  if (year < 1970 || month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 ||
      second > 60) {
    return std::nullopt;
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  const std::time_t secs = timegm(&tm);
  if (secs == static_cast<std::time_t>(-1) || tm.tm_mday != day) {
    return std::nullopt;  // e.g. 31 February
  }
  return static_cast<double>(secs) + ms * 1e-3;
}

Result<RemoteSample> parse_remote_sample(std::string_view payload) {
  auto j = parse_object(payload, "sample");
  if (!j) {
    return j.error();
  }
  RemoteSample out;
  auto t = finite_number(*j, "t_s");
  if (!t) {
    return t.error();
  }
  out.sample.t_s = *t;
  auto q = quaternion(*j, "q_world_imu");
  if (!q) {
    return q.error();
  }
  out.sample.q_world_imu = *q;
  if (j->contains("q_world_thorax_imu")) {
    auto qt = quaternion(*j, "q_world_thorax_imu");
    if (!qt) {
      return qt.error();
    }
    out.sample.q_world_thorax_imu = *qt;
  }
  if (const auto it = j->find("stale"); it != j->end()) {
    if (!it->is_boolean()) {
      return bad("stale: true or false is needed");
    }
    out.stale = it->get<bool>();
  }
  if (j->contains("age_s")) {
    auto a = finite_number(*j, "age_s");
    if (!a) {
      return a.error();
    }
    out.age_s = std::max(0.0, *a);
  }
  if (const auto it = j->find("utc"); it != j->end()) {
    std::optional<double> utc;
    if (it->is_string()) {
      utc = parse_utc(it->get_ref<const std::string&>());
    }
    if (!utc) {
      return bad(R"(utc: a UTC time "YYYY-MM-DDTHH:MM:SS.mmmZ" is needed)");
    }
    out.utc_s = utc;
  }
  if (const auto it = j->find("sensor_calibration"); it != j->end() && !it->is_null()) {
    if (!it->is_number_integer() || it->get<std::int64_t>() < 0 || it->get<std::int64_t>() > 3) {
      return bad("sensor_calibration: 0..3 or null is needed");
    }
    out.sample.sensor_calibration = static_cast<std::uint8_t>(it->get<std::int64_t>());
  }
  out.sample.stale = out.stale;
  return out;
}

Result<RemoteStatus> parse_remote_status(std::string_view payload) {
  auto j = parse_object(payload, "status");
  if (!j) {
    return j.error();
  }
  RemoteStatus s;
  const auto state = j->find("state");
  if (state == j->end() || !state->is_string() || (*state != "online" && *state != "offline")) {
    return bad(R"(state: "online" or "offline" is needed)");
  }
  s.online = *state == "online";
  if (const auto up = j->find("up_world"); up != j->end()) {
    if (!up->is_array() || up->size() != 3) {
      return bad("up_world: an array of 3 numbers is needed");
    }
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(*up)[i].is_number() || !std::isfinite((*up)[i].get<double>())) {
        return bad("up_world: finite numbers are needed");
      }
      s.up_world[static_cast<Eigen::Index>(i)] = (*up)[i].get<double>();
    }
    const double n = s.up_world.norm();
    if (!(std::abs(n - 1.0) < 1e-3)) {
      return bad("up_world: a unit vector is needed");
    }
    s.up_world /= n;
  }
  if (const auto t = j->find("thorax_sensor"); t != j->end()) {
    if (!t->is_boolean()) {
      return bad("thorax_sensor: true or false is needed");
    }
    s.thorax_sensor = t->get<bool>();
  }
  if (j->contains("rate_hz")) {
    auto r = finite_number(*j, "rate_hz");
    if (!r || *r < 0.0 || *r > 100000.0) {
      return bad("rate_hz: a rate from 0 to 100000 Hz is needed");
    }
    s.rate_hz = *r;
  }
  if (const auto src = j->find("source"); src != j->end() && src->is_string()) {
    s.source = src->get<std::string>().substr(0, 200);
  }
  return s;
}

namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Seconds since 1970, this machine's clock (to compare with a station's "utc").
double utc_s_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The transit from the station to here, when the clocks agree well enough
/// to tell (0..2 s; a little below 0 is the milliseconds' rounding or a
/// small skew: none); else 0, unknown.
double transit_s(const std::optional<double>& sent_utc_s, double now_utc_s) {
  if (!sent_utc_s) {
    return 0.0;
  }
  const double d = now_utc_s - *sent_utc_s;
  return d > 0.0 && d <= 2.0 ? d : 0.0;
}

class RemoteSource final : public rig::SampleSource {
 public:
  static Result<std::unique_ptr<rig::SampleSource>> open(const RemoteSourceOptions& o);
  RemoteSource() = default;
  RemoteSource(const RemoteSource&) = delete;
  RemoteSource& operator=(const RemoteSource&) = delete;
  RemoteSource(RemoteSource&&) = delete;
  RemoteSource& operator=(RemoteSource&&) = delete;
  ~RemoteSource() override {
    if (client_) {
      mosquitto_disconnect_v5(client_.get(), 0, nullptr);
      mosquitto_loop_stop(client_.get(), !connected_);
    }
  }

  Status poll(std::vector<rig::SourceSample>& out) override {
    std::deque<Arrival> got;
    {
      const std::lock_guard lock(mu_);
      got.swap(queue_);
    }
    for (Arrival& a : got) {
      if (last_t_s_ && a.sample.sample.t_s <= *last_t_s_) {
        continue;  // a repeat or one out of order: the newest counts
      }
      last_t_s_ = a.sample.sample.t_s;
      last_arrival_wall_s_ = a.wall_s;
      last_age_s_ = a.sample.sample.age_s;
      last_stale_ = a.sample.stale;
      out.push_back(a.sample.sample);
    }
    return {};
  }

  [[nodiscard]] rig::SourceStatus status() const override {
    rig::SourceStatus st;
    const double now_wall = wall_s();
    bool online = false;
    bool connected = false;
    std::uint64_t rejected = 0;
    std::uint64_t dropped = 0;
    {
      const std::lock_guard lock(mu_);
      online = remote_.online;
      connected = connected_;
      rejected = rejected_;
      dropped = dropped_;
    }
    if (last_t_s_) {
      const double since_s = now_wall - *last_arrival_wall_s_;
      st.now_s = *last_t_s_ + since_s;
      st.age_s = last_age_s_ + since_s;
      const double period_s = remote_.rate_hz > 0.0 ? 1.0 / remote_.rate_hz : 0.1;
      st.stale = last_stale_ || since_s > 3.0 * period_s;
    }
    if (!connected || !online) {
      st.fault = DeviceFault::link_lost;
      st.stale = true;
      st.fault_message = !connected ? "lost the broker at " + broker_ + "; reconnecting"
                                    : "station " + station_ + " is offline (its status says so)";
    }
    if (rejected > 0 || dropped > 0) {
      st.calibration_detail = std::to_string(rejected) + " messages not samples, " +
                              std::to_string(dropped) + " dropped";
    }
    return st;
  }
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] rig::SourceKind kind() const noexcept override { return rig::SourceKind::remote; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return remote_.rate_hz > 0.0 ? remote_.rate_hz : 100.0;
  }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return remote_.up_world; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return remote_.thorax_sensor; }

 private:
  struct Arrival {
    RemoteSample sample;
    double wall_s = 0.0;
  };

  static void on_connect(mosquitto* m, void* obj, int rc, int /*flags*/,
                         const mosquitto_property* /*props*/) {
    auto* self = static_cast<RemoteSource*>(obj);
    const std::lock_guard lock(self->mu_);
    if (rc != 0) {
      self->refused_rc_ = rc;
    } else {
      self->connected_ = true;
      self->tls_.clear();
      mosquitto_subscribe(m, nullptr, self->sample_topic_.c_str(), 0);
      mosquitto_subscribe(m, nullptr, self->status_topic_.c_str(), 1);
    }
    self->cv_.notify_all();
  }
  static void on_disconnect(mosquitto* /*m*/, void* obj, int /*rc*/,
                            const mosquitto_property* /*props*/) {
    auto* self = static_cast<RemoteSource*>(obj);
    const std::lock_guard lock(self->mu_);
    self->connected_ = false;
    self->cv_.notify_all();
  }
  static void on_message(mosquitto* /*m*/, void* obj, const mosquitto_message* msg) {
    auto* self = static_cast<RemoteSource*>(obj);
    const std::string_view payload(static_cast<const char*>(msg->payload),
                                   static_cast<std::size_t>(std::max(0, msg->payloadlen)));
    const std::string_view topic(msg->topic);
    if (topic == self->status_topic_) {
      auto s = parse_remote_status(payload);
      const std::lock_guard lock(self->mu_);
      if (s) {
        self->remote_ = *s;
        self->have_status_ = true;
      } else {
        ++self->rejected_;
      }
      self->cv_.notify_all();
      return;
    }
    auto s = parse_remote_sample(payload);
    const double arrived = wall_s();
    if (s) {
      s->sample.age_s = s->age_s + transit_s(s->utc_s, utc_s_now());
    }
    const std::lock_guard lock(self->mu_);
    if (!s) {
      ++self->rejected_;
      return;
    }
    if (self->queue_.size() >= kQueueCapacity) {
      self->queue_.pop_front();
      ++self->dropped_;
    }
    self->queue_.push_back(Arrival{std::move(s).value(), arrived});
  }

  detail::TlsErrors tls_;  ///< before the client: it outlives it
  detail::ClientPtr client_;
  std::string broker_;
  std::string station_;
  std::string sample_topic_;
  std::string status_topic_;
  std::string description_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Arrival> queue_;
  RemoteStatus remote_;
  bool have_status_ = false;
  bool connected_ = false;
  std::optional<int> refused_rc_;
  std::uint64_t rejected_ = 0;
  std::uint64_t dropped_ = 0;

  // The loop's thread only.
  std::optional<double> last_t_s_;
  std::optional<double> last_arrival_wall_s_;
  double last_age_s_ = 0.0;
  bool last_stale_ = false;
};

Result<std::unique_ptr<rig::SampleSource>> RemoteSource::open(const RemoteSourceOptions& o) {
  if (Status st = check_station_name(o.station, "--from"); !st) {
    return st.error();
  }
  std::unique_ptr<RemoteSource> s(new RemoteSource());
  s->broker_ = o.broker.url();
  s->station_ = o.station;
  s->sample_topic_ = station_topic(o.station, "sample");
  s->status_topic_ = station_topic(o.station, "status");
  auto client = detail::make_client("swingspin-from-" + o.station + "-" + std::to_string(getpid()),
                                    s.get(), o.broker, o.credentials, o.ca_file, &s->tls_);
  if (!client) {
    return client.error();
  }
  s->client_ = std::move(client).value();
  mosquitto* m = s->client_.get();
  s->tls_.on_error([p = s.get()] { p->cv_.notify_all(); });
  mosquitto_connect_v5_callback_set(m, &RemoteSource::on_connect);
  mosquitto_disconnect_v5_callback_set(m, &RemoteSource::on_disconnect);
  mosquitto_message_callback_set(m, &RemoteSource::on_message);
  if (const int rc = mosquitto_loop_start(m); rc != MOSQ_ERR_SUCCESS) {
    return Error{ErrorCode::io,
                 "MQTT: cannot start the client's thread: " + std::string(mosquitto_strerror(rc))};
  }
  const int rc = mosquitto_connect_async(m, o.broker.host.c_str(), o.broker.port, 10);
  std::unique_lock lock(s->mu_);
  if (rc == MOSQ_ERR_SUCCESS) {
    s->cv_.wait_for(lock, std::chrono::duration<double>(o.open_wait_s), [&] {
      return s->have_status_ || s->refused_rc_.has_value() || s->tls_.failed();
    });
  }
  if (!s->connected_ && s->tls_.failed()) {
    lock.unlock();
    return detail::tls_error(o.broker, o.ca_file, s->tls_, "--from " + o.station + ": --mqtt");
  }
  const std::string where = "station " + o.station + " on " + s->broker_;
  if (s->refused_rc_) {
    const int refused = *s->refused_rc_;
    lock.unlock();
    return Error{ErrorCode::device_config,
                 "--from " + o.station + ": the broker at " + s->broker_ +
                     " refused this client: " + detail::reason(refused) +
                     (detail::login_refused(refused) ? detail::kCheckCredentials : "")};
  }
  if (!s->connected_) {
    lock.unlock();
    return Error{ErrorCode::timeout,
                 "--from " + o.station + ": no answer from the broker at " + s->broker_ +
                     (rc == MOSQ_ERR_SUCCESS ? std::string()
                                             : " (" + std::string(mosquitto_strerror(rc)) + ")")};
  }
  if (!s->have_status_) {
    lock.unlock();
    return Error{ErrorCode::not_found,
                 "--from " + o.station + ": " + where +
                     " has no status (is it publishing? `swingspin readout --mqtt URL --station " +
                     o.station + "` on its machine)"};
  }
  if (!s->remote_.online) {
    lock.unlock();
    return Error{ErrorCode::invalid_state, "--from " + o.station + ": " + where + " is offline"};
  }
  s->description_ = "station " + o.station + " on " + s->broker_ +
                    (s->remote_.source.empty() ? std::string() : " (" + s->remote_.source + ")");
  lock.unlock();
  return std::unique_ptr<rig::SampleSource>(std::move(s));
}

}  // namespace

Result<std::unique_ptr<rig::SampleSource>> open_remote_source(const RemoteSourceOptions& options) {
  return RemoteSource::open(options);
}

}  // namespace swingspin::mqtt
