#include "swingspin/mqtt/station.hpp"

#include <mosquitto.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include "client.hpp"

namespace swingspin::mqtt {

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()) % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  const std::size_t n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%.*s.%03dZ", static_cast<int>(n), buf,
                static_cast<int>(ms.count()));
  return out;
}

namespace {

using detail::reason;

struct Message {
  std::string topic;
  std::string payload;
  int qos = 0;
  bool retain = false;
};

}  // namespace

struct Station::Impl {
  StationOptions o;
  detail::TlsErrors tls;  ///< before the client: it outlives it
  detail::ClientPtr client;
  mosquitto* m = nullptr;  ///< client.get()
  std::string status_topic;
  std::string sample_topic;
  std::string event_topic;

  mutable std::mutex mu;
  std::condition_variable cv;
  std::deque<Message> samples;
  std::deque<Message> events;
  std::size_t in_flight = 0;
  std::map<int, std::string> acknowledged;  ///< QoS 1 mid -> topic, until PUBACK
  /// QoS 0 samples handed to the client library and not yet written to the
  /// connection (mids): lost, and counted so, if the connection goes first.
  std::set<int> samples_unwritten;
  bool status_after_resend = false;  ///< the online status waits for a resent one's PUBACK
  std::optional<int> refused_rc;     ///< a CONNACK that refused us
  std::optional<double> last_sample_t_s;
  StationStats stats;
  std::string last_error;
  std::string warning;
  bool stopping = false;
  std::thread sender;

  // --- libmosquitto's thread ---------------------------------------------
  static void on_connect(mosquitto* /*m*/, void* obj, int rc, int /*flags*/,
                         const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    if (rc == 0) {
      self->stats.connected = true;
      ++self->stats.connects;
      self->last_error.clear();
      self->tls.clear();
      // A status the broker had not acknowledged when the connection went
      // is sent again first by the client library: the fresh one waits for
      // its PUBACK, or the stale one would end up the retained status.
      if (self->status_unacknowledged()) {
        self->status_after_resend = true;
      } else {
        self->publish_locked(self->status_message("online"));
      }
    } else {
      self->refused_rc = rc;
      self->last_error = "the broker at " + self->o.broker.url() + " refused station " +
                         self->o.station + ": " + reason(rc);
    }
    self->cv.notify_all();
  }
  static void on_disconnect(mosquitto* /*m*/, void* obj, int rc,
                            const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    self->stats.connected = false;
    self->in_flight = 0;
    // The client library discards QoS 0 messages it had not written.
    self->stats.samples_dropped += self->samples_unwritten.size();
    self->samples_unwritten.clear();
    if (rc != 0 && !self->stopping && !self->refused_rc) {
      self->last_error = "lost the broker at " + self->o.broker.url() +
                         "; retrying (samples meanwhile are dropped and counted)";
    }
    self->cv.notify_all();
  }
  static void on_publish(mosquitto* /*m*/, void* obj, int mid, int rc,
                         const mosquitto_property* /*props*/) {
    auto* self = static_cast<Impl*>(obj);
    const std::lock_guard lock(self->mu);
    if (self->in_flight > 0) {
      --self->in_flight;
    }
    if (self->samples_unwritten.erase(mid) > 0) {
      ++self->stats.samples_sent;
    }
    const auto it = self->acknowledged.find(mid);
    if (it != self->acknowledged.end()) {
      if (rc >= 128) {
        self->last_error = "the broker at " + self->o.broker.url() + " refused station " +
                           self->o.station + "'s message on " + it->second + ": " + reason(rc) +
                           " (the broker's ACL must let this user write swingspin/" +
                           self->o.station + "/#)";
      } else if (it->second == self->event_topic) {
        ++self->stats.events_sent;
      }
      self->acknowledged.erase(it);
      if (self->status_after_resend && self->stats.connected && !self->status_unacknowledged()) {
        self->status_after_resend = false;
        self->publish_locked(self->status_message("online"));
      }
    }
    self->cv.notify_all();
  }

  // --- under mu ------------------------------------------------------------
  [[nodiscard]] bool status_unacknowledged() const {
    return std::any_of(acknowledged.begin(), acknowledged.end(),
                       [&](const auto& a) { return a.second == status_topic; });
  }
  /// `counts`: with "connects" and "samples_dropped" (not in the last
  /// will, set once before the first connection).
  [[nodiscard]] Message status_message(const char* state, bool counts = true) const {
    nlohmann::json j = o.info;
    j["schema"] = 2;
    j["station"] = o.station;
    j["state"] = state;
    j["utc"] = utc_now();
    // What was lost so far, for whoever watches the station: after a
    // reconnection, the samples dropped while the broker was away.
    if (counts) {
      j["connects"] = stats.connects;
      j["samples_dropped"] = stats.samples_dropped;
    }
    return Message{status_topic, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                   1, true};
  }
  /// Hands one message to the client library. True when it took it.
  bool publish_locked(const Message& msg, bool is_sample = false) {
    int mid = 0;
    const int rc =
        mosquitto_publish_v5(m, &mid, msg.topic.c_str(), static_cast<int>(msg.payload.size()),
                             msg.payload.data(), msg.qos, msg.retain, nullptr);
    if (rc != MOSQ_ERR_SUCCESS) {
      return false;
    }
    ++in_flight;
    if (is_sample) {
      samples_unwritten.insert(mid);
    }
    if (msg.qos > 0) {
      acknowledged[mid] = msg.topic;
    }
    return true;
  }

  // --- the sender thread -----------------------------------------------------
  void run() {
    std::unique_lock lock(mu);
    for (;;) {
      cv.wait(lock, [&] {
        const bool work = !samples.empty() || (stats.connected && !events.empty());
        return stopping || (work && (in_flight < kMaxInFlight || !stats.connected));
      });
      if (stopping && (samples.empty() || !stats.connected) &&
          (events.empty() || !stats.connected)) {
        return;
      }
      if (!stats.connected) {
        // The broker is away: samples are not kept (the newest is what a
        // viewer wants); events wait for the connection.
        stats.samples_dropped += samples.size();
        samples.clear();
        continue;
      }
      if (in_flight >= kMaxInFlight) {
        continue;
      }
      std::deque<Message>& from = !events.empty() ? events : samples;
      const bool is_sample = &from == &samples;
      Message msg = std::move(from.front());
      from.pop_front();
      if (publish_locked(msg, is_sample)) {
        // A sample counts as sent once written (on_publish).
      } else if (is_sample) {
        ++stats.samples_dropped;
      } else {
        events.push_front(std::move(msg));  // the connection went: try again later
        cv.wait_for(lock, std::chrono::milliseconds(100));
      }
      cv.notify_all();
    }
  }
};

Station::Station(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Result<std::unique_ptr<Station>> Station::connect(const StationOptions& options) {
  if (Status st = check_station_name(options.station); !st) {
    return st.error();
  }
  auto impl = std::make_unique<Impl>();
  Impl& s = *impl;
  s.o = options;
  s.status_topic = station_topic(options.station, "status");
  s.sample_topic = station_topic(options.station, "sample");
  s.event_topic = station_topic(options.station, "event");
  const std::string url = options.broker.url();
  auto client =
      detail::make_client("swingspin-" + options.station + "-" + std::to_string(getpid()), &s,
                          options.broker, options.credentials, options.ca_file, &s.tls);
  if (!client) {
    return client.error();
  }
  s.client = std::move(client).value();
  s.m = s.client.get();
  const Message will = s.status_message("offline", false);
  mosquitto_will_set_v5(s.m, will.topic.c_str(), static_cast<int>(will.payload.size()),
                        will.payload.data(), 1, true, nullptr);
  s.tls.on_error([&s] { s.cv.notify_all(); });
  mosquitto_connect_v5_callback_set(s.m, &Impl::on_connect);
  mosquitto_disconnect_v5_callback_set(s.m, &Impl::on_disconnect);
  mosquitto_publish_v5_callback_set(s.m, &Impl::on_publish);
  if (const int rc = mosquitto_loop_start(s.m); rc != MOSQ_ERR_SUCCESS) {
    return Error{ErrorCode::io,
                 "MQTT: cannot start the client's thread: " + std::string(mosquitto_strerror(rc))};
  }
  const int rc = mosquitto_connect_async(s.m, options.broker.host.c_str(), options.broker.port,
                                         options.keepalive_s);
  {
    std::unique_lock lock(s.mu);
    if (rc == MOSQ_ERR_SUCCESS) {
      s.cv.wait_for(lock, std::chrono::duration<double>(options.connect_wait_s), [&] {
        return s.stats.connected || s.refused_rc.has_value() || s.tls.failed();
      });
    }
    if (!s.stats.connected && s.tls.failed()) {
      lock.unlock();
      mosquitto_disconnect(s.m);
      mosquitto_loop_stop(s.m, true);
      return detail::tls_error(options.broker, options.ca_file, s.tls);
    }
    if (s.refused_rc) {
      const std::string message = s.last_error;
      lock.unlock();
      mosquitto_disconnect(s.m);
      mosquitto_loop_stop(s.m, true);
      return Error{
          ErrorCode::device_config,
          message + (detail::login_refused(*s.refused_rc) ? detail::kCheckCredentials : "")};
    }
    if (!s.stats.connected) {
      s.warning = "no answer from the broker at " + url +
                  (rc == MOSQ_ERR_SUCCESS ? std::string()
                                          : " (" + std::string(mosquitto_strerror(rc)) + ")") +
                  "; station " + options.station + " works locally and keeps trying to connect";
      if (rc != MOSQ_ERR_SUCCESS) {
        // The first attempt failed at once (nothing listening): the
        // client's thread retries with its backoff.
        mosquitto_reconnect_async(s.m);
      }
    }
  }
  s.sender = std::thread([&s] { s.run(); });
  return std::unique_ptr<Station>(new Station(std::move(impl)));
}

Station::~Station() {
  Impl& s = *impl_;
  {
    std::unique_lock lock(s.mu);
    if (s.stats.connected) {
      // Said before going: the retained status becomes offline at once,
      // not only when the will fires.
      s.events.push_back(s.status_message("offline"));
      s.cv.notify_all();
      s.cv.wait_for(lock, std::chrono::seconds(2), [&] {
        return !s.stats.connected || (s.events.empty() && s.acknowledged.empty());
      });
    }
    s.stopping = true;
    s.cv.notify_all();
  }
  if (s.sender.joinable()) {
    s.sender.join();
  }
  mosquitto_disconnect_v5(s.m, 0, nullptr);
  mosquitto_loop_stop(s.m, false);
}

void Station::publish_sample(nlohmann::json sample, double t_s) {
  Impl& s = *impl_;
  sample["utc"] = utc_now();
  // Text that is not UTF-8 (a device's path, a message) is replaced, not
  // thrown.
  std::string payload = sample.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  const std::lock_guard lock(s.mu);
  ++s.stats.samples_offered;
  if (s.o.max_rate_hz > 0.0 && s.last_sample_t_s &&
      t_s - *s.last_sample_t_s < 1.0 / s.o.max_rate_hz) {
    ++s.stats.samples_skipped;
    return;
  }
  s.last_sample_t_s = t_s;
  if (s.samples.size() >= s.o.queue_capacity) {
    s.samples.pop_front();
    ++s.stats.samples_dropped;
  }
  s.samples.push_back(Message{s.sample_topic, std::move(payload), 0, false});
  s.cv.notify_all();
}

void Station::publish_event(nlohmann::json event) {
  Impl& s = *impl_;
  event["station"] = s.o.station;
  event["utc"] = utc_now();
  std::string payload = event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  const std::lock_guard lock(s.mu);
  if (s.events.size() >= s.o.queue_capacity) {
    s.events.pop_front();
    ++s.stats.events_dropped;
  }
  s.events.push_back(Message{s.event_topic, std::move(payload), 1, false});
  s.cv.notify_all();
}

bool Station::drain(double timeout_s) {
  Impl& s = *impl_;
  std::unique_lock lock(s.mu);
  return s.cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    return s.samples.empty() && s.events.empty() && s.acknowledged.empty() &&
           (s.samples_unwritten.empty() || !s.stats.connected) &&
           (s.in_flight == 0 || !s.stats.connected);
  });
}

StationStats Station::stats() const {
  const std::lock_guard lock(impl_->mu);
  return impl_->stats;
}

std::string Station::last_error() const {
  const std::lock_guard lock(impl_->mu);
  if (impl_->last_error.empty() && impl_->tls.failed()) {
    // A handshake that failed after connect() went on (the broker did not
    // answer in time, then refused the certificate on a retry).
    return detail::tls_error(impl_->o.broker, impl_->o.ca_file, impl_->tls).message;
  }
  return impl_->last_error;
}

const std::string& Station::warning() const noexcept {
  return impl_->warning;
}

const std::string& Station::station() const noexcept {
  return impl_->o.station;
}

}  // namespace swingspin::mqtt
