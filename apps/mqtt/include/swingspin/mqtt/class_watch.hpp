// The class view's side of the broker (`swingspin view --mqtt URL`,
// docs/MQTT.md): every listed station's samples, status and events, turned
// into the messages a browser page shows (one card per station).
//
// ClassRoster is the logic, without a network: each message from the
// broker (topic and payload) is checked strictly and either kept or
// dropped and counted; collect() says what the page should get since the
// last call:
//
//   a sample   the station's own object, unchanged (the one encoder's field
//              names, swingspin/json/sample_json.hpp or the model's pose of
//              `drive`), plus "station": its name from the topic; only the
//              newest per station per call (a page needs no more)
//   a state    {"view": "station", "station", "state", "command", "source",
//              "rate_hz"} when a station's state changes: "waiting" (listed
//              or online, no sample yet), "live", "stale" (no sample for 3
//              of its periods + stale_margin_s, or the station says its
//              sample is stale), "offline" (its retained status: its last
//              will, or its own clean end)
//   an event   {"view": "event", "station", ...the event's fields}
//
// and roster_json() the whole class at once (for a page that opens late).
// Nothing received is ever executed or moves anything: the view only shows.
//
// Dropped (counted in RosterStats, never an exception): a topic that is not
// swingspin/<station>/{sample,status,event} with a valid station name, a
// payload over the limit, anything that is not a JSON object of the
// expected shape (a sample needs a finite t_s; a q_thorax_humerus, when
// there, 4 finite numbers of unit norm; an isb, when there, an object with
// finite plane_deg, elevation_deg, axial_deg), a station beyond max_stations.
//
// ClassWatch is the client: it subscribes (swingspin/+/... for every
// station, else each listed station's topics) and feeds a roster from
// libmosquitto's thread; a lost broker is retried with backoff.
//
// Threading: ClassRoster is not thread-safe (one owner); ClassWatch's
// collect(), roster_json() and stats() from any thread (a mutex).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"

namespace swingspin::mqtt {

enum class StationState : std::uint8_t { waiting, live, stale, offline };
const char* station_state_name(StationState state) noexcept;

struct RosterLimits {
  std::size_t max_stations = 256;
  std::size_t max_sample_bytes = std::size_t{16} * 1024;
  std::size_t max_status_bytes = std::size_t{8} * 1024;
  std::size_t max_event_bytes = std::size_t{4} * 1024;
  /// Beyond 3 periods: the network's latency and jitter.
  double stale_margin_s = 0.1;
  /// A station's period when its status gives no rate.
  double default_period_s = 0.1;
};

struct RosterStats {
  std::uint64_t received = 0;     ///< messages offered
  std::uint64_t accepted = 0;     ///< kept (samples, statuses, events)
  std::uint64_t rejected = 0;     ///< malformed: bad topic, schema, size
  std::uint64_t ignored = 0;      ///< well formed but not a listed station
  std::uint64_t overflow = 0;     ///< a new station beyond max_stations
  std::uint64_t stale_order = 0;  ///< a sample older than the newest (skipped)
  /// Transit of samples (this machine's clock minus the sample's "utc"),
  /// when between 0 and 2 s, in ms: count, and a histogram by whole ms
  /// (the utc field's resolution; the last bin holds 100 ms and more).
  std::uint64_t transit_count = 0;
  std::vector<std::uint64_t> transit_ms_histogram = std::vector<std::uint64_t>(101, 0);
};

/// A sample payload checked for the view: the object, its t_s, whether it
/// says it is stale, and its "utc" (seconds since 1970) when given.
struct ViewSample {
  nlohmann::json object;
  double t_s = 0.0;
  bool stale = false;
  std::optional<double> utc_s;
};
/// Errors (parse) name the field.
Result<ViewSample> parse_view_sample(std::string_view payload, std::size_t max_bytes);

/// "swingspin/<station>/<leaf>" with a valid station name and leaf sample,
/// status or event; none otherwise.
struct StationTopic {
  std::string station;
  std::string leaf;
};
std::optional<StationTopic> parse_station_topic(std::string_view topic);

class ClassRoster {
 public:
  /// `stations`: the names to show (each a valid station name); empty:
  /// every station the broker has.
  explicit ClassRoster(std::vector<std::string> stations, RosterLimits limits = {});

  /// One message from the broker at this machine's monotonic time now_s
  /// and wall clock now_utc_s (seconds since 1970). False when dropped.
  bool on_message(std::string_view topic, std::string_view payload, double now_s, double now_utc_s);
  /// The broker's connection was lost (true) or is back (false): while
  /// lost, every station is shown stale (nothing new can come).
  void set_broker_lost(bool lost);
  /// What the page should get since the last call (appended to out).
  void collect(double now_s, std::vector<nlohmann::json>& out);
  /// {"view": "roster", "stations": [{"station", "state", "command",
  /// "source", "rate_hz", "samples", "events", "age_s", "sample": the
  /// newest sample as collect() gives it, or null}...], "broker":
  /// "connected"|"lost", and the counts of RosterStats}.
  [[nodiscard]] nlohmann::json roster_json(double now_s) const;
  [[nodiscard]] const RosterStats& stats() const noexcept { return stats_; }
  [[nodiscard]] std::optional<StationState> state(const std::string& station) const;

 private:
  struct Entry {
    StationState shown = StationState::waiting;
    bool announced = false;
    std::optional<bool> online;  ///< none: no status yet
    std::string command;
    std::string source;
    double rate_hz = 0.0;
    std::optional<double> last_sample_s;  ///< monotonic arrival
    std::optional<double> last_t_s;
    bool sample_stale = false;
    std::optional<nlohmann::json> pending;  ///< newest sample not yet collected
    std::optional<nlohmann::json> last;     ///< newest sample, for the roster
    std::vector<nlohmann::json> events;     ///< not yet collected
    std::uint64_t samples = 0;
    std::uint64_t event_count = 0;
  };
  Entry* entry(const std::string& station);
  [[nodiscard]] StationState state_of(const Entry& e, double now_s) const;
  bool on_sample(Entry& e, const std::string& station, std::string_view payload, double now_s,
                 double now_utc_s);
  bool on_status(Entry& e, std::string_view payload);
  bool on_event(Entry& e, const std::string& station, std::string_view payload);
  [[nodiscard]] nlohmann::json state_json(const std::string& station, const Entry& e,
                                          StationState s) const;

  std::set<std::string> listed_;
  RosterLimits limits_;
  std::map<std::string, Entry> entries_;
  RosterStats stats_;
  bool broker_lost_ = false;
};

struct ClassWatchOptions {
  BrokerAddress broker;
  std::optional<Credentials> credentials;
  std::string ca_file;
  /// Empty: every station.
  std::vector<std::string> stations;
  RosterLimits limits;
  /// How long start() waits for the broker's first answer.
  double connect_wait_s = 10.0;
};

class ClassWatch {
 public:
  /// Connects and subscribes. Errors: a bad station name (out_of_range), a
  /// refused login (device_config, with what to check), no answer from
  /// the broker within connect_wait_s (timeout), a subscription refused
  /// (device_config: the ACL must let this user read swingspin/...).
  static Result<std::unique_ptr<ClassWatch>> start(const ClassWatchOptions& options);
  ~ClassWatch();
  ClassWatch(const ClassWatch&) = delete;
  ClassWatch& operator=(const ClassWatch&) = delete;
  ClassWatch(ClassWatch&&) = delete;
  ClassWatch& operator=(ClassWatch&&) = delete;

  void collect(std::vector<nlohmann::json>& out);
  [[nodiscard]] nlohmann::json roster_json() const;
  [[nodiscard]] RosterStats stats() const;
  [[nodiscard]] bool connected() const;

  struct Impl;

 private:
  explicit ClassWatch(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Seconds on the monotonic clock and since 1970 (what ClassWatch feeds
/// its roster).
double monotonic_s();
double utc_s();

}  // namespace swingspin::mqtt
