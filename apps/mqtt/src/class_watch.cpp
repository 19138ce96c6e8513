#include "swingspin/mqtt/class_watch.hpp"

#include <mosquitto.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <utility>

#include "client.hpp"
#include "swingspin/mqtt/remote_source.hpp"

namespace swingspin::mqtt {
namespace {

using nlohmann::json;

constexpr std::string_view kPrefix = "swingspin/";
constexpr std::size_t kMaxEventsHeld = 64;  // per station between two collects
constexpr std::size_t kMaxText = 200;

Error bad(const std::string& what) {
  return Error{ErrorCode::parse, what};
}

bool finite(const json& v) {
  return v.is_number() && std::isfinite(v.get<double>());
}

std::string short_text(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_string()) {
    return {};
  }
  return it->get<std::string>().substr(0, kMaxText);
}

}  // namespace

const char* station_state_name(StationState state) noexcept {
  switch (state) {
    case StationState::waiting:
      return "waiting";
    case StationState::live:
      return "live";
    case StationState::stale:
      return "stale";
    case StationState::offline:
      return "offline";
  }
  return "waiting";
}

Result<ViewSample> parse_view_sample(std::string_view payload, std::size_t max_bytes) {
  if (payload.size() > max_bytes) {
    return bad("sample: over " + std::to_string(max_bytes) + " bytes");
  }
  ViewSample out;
  out.object = json::parse(payload.begin(), payload.end(), nullptr, false);
  const json& j = out.object;
  if (j.is_discarded() || !j.is_object()) {
    return bad("sample: not a JSON object");
  }
  const auto t = j.find("t_s");
  if (t == j.end() || !finite(*t)) {
    return bad("t_s: a finite number is needed");
  }
  out.t_s = t->get<double>();
  if (const auto q = j.find("q_thorax_humerus"); q != j.end()) {
    if (!q->is_array() || q->size() != 4 || !std::all_of(q->begin(), q->end(), finite)) {
      return bad("q_thorax_humerus: an array of 4 finite numbers [w, x, y, z] is needed");
    }
    double n2 = 0.0;
    for (const json& c : *q) {
      n2 += c.get<double>() * c.get<double>();
    }
    if (!(std::abs(std::sqrt(n2) - 1.0) < 1e-3)) {
      return bad("q_thorax_humerus: a unit quaternion is needed");
    }
  }
  if (const auto isb = j.find("isb"); isb != j.end()) {
    if (!isb->is_object()) {
      return bad("isb: an object of angles is needed");
    }
    for (const char* key : {"plane_deg", "elevation_deg", "axial_deg"}) {
      const auto a = isb->find(key);
      if (a == isb->end() || !finite(*a)) {
        return bad(std::string("isb.") + key + ": a finite number (deg) is needed");
      }
    }
  }
  if (const auto s = j.find("stale"); s != j.end()) {
    if (!s->is_boolean()) {
      return bad("stale: true or false is needed");
    }
    out.stale = s->get<bool>();
  }
  if (const auto u = j.find("utc"); u != j.end()) {
    if (u->is_string()) {
      out.utc_s = parse_utc(u->get_ref<const std::string&>());
    }
    if (!out.utc_s) {
      return bad(R"(utc: a UTC time "YYYY-MM-DDTHH:MM:SS.mmmZ" is needed)");
    }
  }
  return out;
}

std::optional<StationTopic> parse_station_topic(std::string_view topic) {
  if (!topic.starts_with(kPrefix)) {
    return std::nullopt;
  }
  topic.remove_prefix(kPrefix.size());
  const std::size_t slash = topic.find('/');
  if (slash == std::string_view::npos) {
    return std::nullopt;
  }
  const std::string_view station = topic.substr(0, slash);
  const std::string_view leaf = topic.substr(slash + 1);
  if (!check_station_name(station, "topic")) {
    return std::nullopt;
  }
  if (leaf != "sample" && leaf != "status" && leaf != "event") {
    return std::nullopt;
  }
  return StationTopic{std::string(station), std::string(leaf)};
}

ClassRoster::ClassRoster(std::vector<std::string> stations, RosterLimits limits)
    : listed_(stations.begin(), stations.end()), limits_(limits) {
  for (const std::string& s : listed_) {
    entries_.emplace(s, Entry{});
  }
}

ClassRoster::Entry* ClassRoster::entry(const std::string& station) {
  if (const auto it = entries_.find(station); it != entries_.end()) {
    return &it->second;
  }
  if (!listed_.empty()) {
    return nullptr;
  }
  if (entries_.size() >= limits_.max_stations) {
    return nullptr;
  }
  return &entries_.emplace(station, Entry{}).first->second;
}

bool ClassRoster::on_message(std::string_view topic, std::string_view payload, double now_s,
                             double now_utc_s) {
  ++stats_.received;
  const auto where = parse_station_topic(topic);
  if (!where) {
    ++stats_.rejected;
    return false;
  }
  if (!listed_.empty() && !listed_.contains(where->station)) {
    ++stats_.ignored;
    return false;
  }
  Entry* e = entry(where->station);
  if (e == nullptr) {
    ++stats_.overflow;
    return false;
  }
  bool ok = false;
  if (where->leaf == "sample") {
    ok = on_sample(*e, where->station, payload, now_s, now_utc_s);
  } else if (where->leaf == "status") {
    ok = on_status(*e, payload);
  } else {
    ok = on_event(*e, where->station, payload);
  }
  if (ok) {
    ++stats_.accepted;
  }
  return ok;
}

bool ClassRoster::on_sample(Entry& e, const std::string& station, std::string_view payload,
                            double now_s, double now_utc_s) {
  auto s = parse_view_sample(payload, limits_.max_sample_bytes);
  if (!s) {
    ++stats_.rejected;
    return false;
  }
  if (e.last_t_s && s->t_s <= *e.last_t_s) {
    ++stats_.stale_order;
    return false;
  }
  if (s->utc_s) {
    const double transit_s = now_utc_s - *s->utc_s;
    if (transit_s >= 0.0 && transit_s <= 2.0) {
      const auto bin = std::min<std::size_t>(static_cast<std::size_t>(transit_s * 1e3),
                                             stats_.transit_ms_histogram.size() - 1);
      ++stats_.transit_ms_histogram[bin];
      ++stats_.transit_count;
    }
  }
  e.last_t_s = s->t_s;
  e.last_sample_s = now_s;
  e.sample_stale = s->stale;
  ++e.samples;
  s->object["station"] = station;
  e.last = s->object;
  e.pending = std::move(s->object);
  return true;
}

bool ClassRoster::on_status(Entry& e, std::string_view payload) {
  if (payload.size() > limits_.max_status_bytes) {
    ++stats_.rejected;
    return false;
  }
  auto st = parse_remote_status(payload);
  if (!st) {
    ++stats_.rejected;
    return false;
  }
  if (st->online && !e.online.value_or(false)) {
    // Online again after offline (or for the first time): a restarted
    // station counts its time from its own start, so its samples are not
    // compared with the old run's.
    e.last_t_s.reset();
  }
  e.online = st->online;
  if (st->online) {
    e.rate_hz = st->rate_hz;
    e.source = st->source;
    const json j = json::parse(payload.begin(), payload.end(), nullptr, false);
    e.command = short_text(j, "command");
  }
  return true;
}

bool ClassRoster::on_event(Entry& e, const std::string& station, std::string_view payload) {
  if (payload.size() > limits_.max_event_bytes) {
    ++stats_.rejected;
    return false;
  }
  json j = json::parse(payload.begin(), payload.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    ++stats_.rejected;
    return false;
  }
  const auto name = j.find("event");
  if (name == j.end() || !name->is_string() || name->get_ref<const std::string&>().empty() ||
      name->get_ref<const std::string&>().size() > 64) {
    ++stats_.rejected;
    return false;
  }
  j["station"] = station;  // the topic's, whatever the payload said
  j["view"] = "event";
  if (e.events.size() >= kMaxEventsHeld) {
    e.events.erase(e.events.begin());
  }
  e.events.push_back(std::move(j));
  ++e.event_count;
  return true;
}

void ClassRoster::set_broker_lost(bool lost) {
  broker_lost_ = lost;
}

StationState ClassRoster::state_of(const Entry& e, double now_s) const {
  if (e.online && !*e.online) {
    return StationState::offline;
  }
  if (!e.last_sample_s) {
    return StationState::waiting;
  }
  const double period_s = e.rate_hz > 0.0 ? 1.0 / e.rate_hz : limits_.default_period_s;
  if (broker_lost_ || e.sample_stale ||
      now_s - *e.last_sample_s > 3.0 * period_s + limits_.stale_margin_s) {
    return StationState::stale;
  }
  return StationState::live;
}

json ClassRoster::state_json(const std::string& station, const Entry& e, StationState s) const {
  return json{{"view", "station"},    {"station", station}, {"state", station_state_name(s)},
              {"command", e.command}, {"source", e.source}, {"rate_hz", e.rate_hz}};
}

void ClassRoster::collect(double now_s, std::vector<json>& out) {
  for (auto& [name, e] : entries_) {
    if (e.pending) {
      out.push_back(std::move(*e.pending));
      e.pending.reset();
    }
    const StationState s = state_of(e, now_s);
    if (!e.announced || s != e.shown) {
      e.announced = true;
      e.shown = s;
      out.push_back(state_json(name, e, s));
    }
    for (json& ev : e.events) {
      out.push_back(std::move(ev));
    }
    e.events.clear();
  }
}

std::optional<StationState> ClassRoster::state(const std::string& station) const {
  const auto it = entries_.find(station);
  if (it == entries_.end() || !it->second.announced) {
    return std::nullopt;
  }
  return it->second.shown;
}

json ClassRoster::roster_json(double now_s) const {
  json stations = json::array();
  for (const auto& [name, e] : entries_) {
    json s = state_json(name, e, state_of(e, now_s));
    s.erase("view");
    s["samples"] = e.samples;
    s["events"] = e.event_count;
    s["age_s"] = e.last_sample_s ? json(now_s - *e.last_sample_s) : json(nullptr);
    s["sample"] = e.last ? *e.last : json(nullptr);
    stations.push_back(std::move(s));
  }
  return json{{"view", "roster"},
              {"stations", std::move(stations)},
              {"broker", broker_lost_ ? "lost" : "connected"},
              {"received", stats_.received},
              {"accepted", stats_.accepted},
              {"rejected", stats_.rejected},
              {"ignored", stats_.ignored},
              {"overflow", stats_.overflow}};
}

double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double utc_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct ClassWatch::Impl {
  detail::ClientPtr client;
  std::string broker;
  std::vector<std::string> topics;

  mutable std::mutex mu;
  std::condition_variable cv;
  ClassRoster roster;
  bool connected = false;
  bool subscribed = false;
  std::optional<int> refused_rc;
  std::optional<std::string> subscribe_refused;
  int subscribe_mid = -1;

  Impl(std::vector<std::string> stations, RosterLimits limits)
      : roster(std::move(stations), limits) {}

  static void on_connect(mosquitto* m, void* obj, int rc, int /*flags*/,
                         const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    if (rc != 0) {
      self->refused_rc = rc;
    } else {
      self->connected = true;
      self->roster.set_broker_lost(false);
      std::vector<char*> subs;
      subs.reserve(self->topics.size());
      for (std::string& t : self->topics) {
        subs.push_back(t.data());
      }
      // QoS 1: events and statuses are not lost on the way to the view;
      // samples are published at QoS 0 and arrive so.
      mosquitto_subscribe_multiple(m, &self->subscribe_mid, static_cast<int>(subs.size()),
                                   subs.data(), 1, 0, nullptr);
    }
    self->cv.notify_all();
  }
  static void on_subscribe(mosquitto* /*m*/, void* obj, int mid, int count, const int* granted,
                           const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    if (mid == self->subscribe_mid) {
      for (int i = 0; i < count; ++i) {
        if (granted[i] >= 0x80) {
          self->subscribe_refused =
              self->topics[static_cast<std::size_t>(i)] + ": " + detail::reason(granted[i]);
          break;
        }
      }
      self->subscribed = true;
    }
    self->cv.notify_all();
  }
  static void on_disconnect(mosquitto* /*m*/, void* obj, int /*rc*/,
                            const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    self->connected = false;
    self->roster.set_broker_lost(true);
    self->cv.notify_all();
  }
  static void on_message(mosquitto* /*m*/, void* obj, const mosquitto_message* msg) {
    auto* self = static_cast<Impl*>(obj);
    const std::string_view payload(static_cast<const char*>(msg->payload),
                                   static_cast<std::size_t>(std::max(0, msg->payloadlen)));
    const double now = monotonic_s();
    const double now_utc = utc_s();
    const std::lock_guard lock(self->mu);
    self->roster.on_message(msg->topic != nullptr ? msg->topic : "", payload, now, now_utc);
  }
};

Result<std::unique_ptr<ClassWatch>> ClassWatch::start(const ClassWatchOptions& o) {
  for (const std::string& s : o.stations) {
    if (Status st = check_station_name(s, "--stations"); !st) {
      return st.error();
    }
  }
  auto impl = std::make_unique<Impl>(o.stations, o.limits);
  impl->broker = o.broker.url();
  if (o.stations.empty()) {
    for (const char* leaf : {"sample", "status", "event"}) {
      impl->topics.push_back(station_topic("+", leaf));
    }
  } else {
    for (const std::string& s : o.stations) {
      for (const char* leaf : {"sample", "status", "event"}) {
        impl->topics.push_back(station_topic(s, leaf));
      }
    }
  }
  auto client = detail::make_client("swingspin-view-" + std::to_string(getpid()), impl.get(),
                                    o.broker, o.credentials, o.ca_file);
  if (!client) {
    return client.error();
  }
  impl->client = std::move(client).value();
  mosquitto* m = impl->client.get();
  mosquitto_connect_v5_callback_set(m, &Impl::on_connect);
  mosquitto_subscribe_v5_callback_set(m, &Impl::on_subscribe);
  mosquitto_disconnect_v5_callback_set(m, &Impl::on_disconnect);
  mosquitto_message_callback_set(m, &Impl::on_message);
  if (const int rc = mosquitto_loop_start(m); rc != MOSQ_ERR_SUCCESS) {
    return Error{ErrorCode::io,
                 "MQTT: cannot start the client's thread: " + std::string(mosquitto_strerror(rc))};
  }
  // From here the client's thread may call back into *impl: wrap it at
  // once, so that every early return stops that thread first.
  std::unique_ptr<ClassWatch> watch(new ClassWatch(std::move(impl)));
  Impl& w = *watch->impl_;
  const int rc = mosquitto_connect_async(m, o.broker.host.c_str(), o.broker.port, 10);
  std::unique_lock lock(w.mu);
  if (rc == MOSQ_ERR_SUCCESS) {
    w.cv.wait_for(lock, std::chrono::duration<double>(o.connect_wait_s),
                  [&] { return w.subscribed || w.refused_rc.has_value(); });
  }
  if (w.refused_rc) {
    const int refused = *w.refused_rc;
    return Error{ErrorCode::device_config,
                 "view: the broker at " + w.broker +
                     " refused this client: " + detail::reason(refused) +
                     (detail::login_refused(refused) ? detail::kCheckCredentials : "")};
  }
  if (!w.subscribed) {
    return Error{ErrorCode::timeout,
                 "view: no answer from the broker at " + w.broker +
                     (rc == MOSQ_ERR_SUCCESS ? std::string()
                                             : " (" + std::string(mosquitto_strerror(rc)) + ")")};
  }
  if (w.subscribe_refused) {
    return Error{ErrorCode::device_config,
                 "view: the broker at " + w.broker + " refused the subscription " +
                     *w.subscribe_refused + " (the broker's ACL must let this user read " +
                     "swingspin/#, or each listed station's swingspin/NAME/#)"};
  }
  return watch;
}

ClassWatch::ClassWatch(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ClassWatch::~ClassWatch() {
  if (impl_->client) {
    bool connected = false;
    {
      const std::lock_guard lock(impl_->mu);
      connected = impl_->connected;
    }
    mosquitto_disconnect_v5(impl_->client.get(), 0, nullptr);
    mosquitto_loop_stop(impl_->client.get(), !connected);
  }
}

void ClassWatch::collect(std::vector<json>& out) {
  const double now = monotonic_s();
  const std::lock_guard lock(impl_->mu);
  impl_->roster.collect(now, out);
}

json ClassWatch::roster_json() const {
  const double now = monotonic_s();
  const std::lock_guard lock(impl_->mu);
  return impl_->roster.roster_json(now);
}

RosterStats ClassWatch::stats() const {
  const std::lock_guard lock(impl_->mu);
  return impl_->roster.stats();
}

bool ClassWatch::connected() const {
  const std::lock_guard lock(impl_->mu);
  return impl_->connected;
}

}  // namespace swingspin::mqtt
