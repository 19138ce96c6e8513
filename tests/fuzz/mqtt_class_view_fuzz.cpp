// What the class view receives from a broker (swingspin/mqtt/class_watch.hpp):
// any messages on any topics, fed to a ClassRoster. Each input is lines:
// the first byte of a line picks the topic (a station's sample, status or
// event, a station beyond the limit, a topic that is not a station's),
// the rest is the payload. Whatever comes, every message is counted once
// (kept or dropped), what reaches the page is a sample with its station's
// name and a finite time, a state the page knows or an event, and the
// roster holds no more stations than its limit.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_input.hpp"
#include "swingspin/mqtt/class_watch.hpp"

namespace mqtt = swingspin::mqtt;

namespace {

constexpr const char* kTopics[] = {
    "swingspin/a/sample", "swingspin/a/status",   "swingspin/a/event",  "swingspin/b/sample",
    "swingspin/b/status", "swingspin/c/sample",   "swingspin/d/event",  "swingspin/e/sample",
    "swingspin/a",        "swingspin/a/b/sample", "swingspin/+/sample", "other/a/sample",
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  mqtt::RosterLimits limits;
  limits.max_stations = 3;
  mqtt::ClassRoster roster({}, limits);
  std::vector<nlohmann::json> out;
  double now_s = 0.0;
  std::size_t from = 0;
  std::uint64_t messages = 0;
  while (from < text.size()) {
    const std::size_t end = std::min(text.find('\n', from), text.size());
    const std::string_view line = text.substr(from, end - from);
    from = end + 1;
    if (line.empty()) {
      continue;
    }
    const auto pick = static_cast<unsigned char>(line[0]);
    const char* topic = kTopics[pick % std::size(kTopics)];
    now_s += static_cast<double>(pick / std::size(kTopics)) * 0.01;
    roster.on_message(topic, line.substr(1), now_s, 1798081200.0 + now_s);
    ++messages;
    if ((pick & 1U) != 0) {
      roster.set_broker_lost((pick & 2U) != 0);
    }
    out.clear();
    roster.collect(now_s, out);
    for (const nlohmann::json& m : out) {
      FUZZ_CHECK(m.is_object(), "a message for the page that is not an object");
      const auto view = m.find("view");
      const auto station = m.find("station");
      FUZZ_CHECK(station != m.end() && station->is_string(), "a message without its station");
      if (view == m.end()) {
        const auto t = m.find("t_s");
        FUZZ_CHECK(t != m.end() && t->is_number() && std::isfinite(t->get<double>()),
                   "a sample without a finite time");
        continue;
      }
      FUZZ_CHECK(view->is_string(), "view not a string");
      const std::string& kind = view->get_ref<const std::string&>();
      if (kind == "station") {
        const auto st = m.find("state");
        FUZZ_CHECK(st != m.end() && st->is_string(), "a state that is not a word");
        const std::string& state = st->get_ref<const std::string&>();
        FUZZ_CHECK(state == "waiting" || state == "live" || state == "stale" || state == "offline",
                   "state %s", state.c_str());
      } else {
        const auto ev = m.find("event");
        FUZZ_CHECK(kind == "event" && ev != m.end() && ev->is_string(), "an event without a name");
      }
    }
  }
  const mqtt::RosterStats& s = roster.stats();
  FUZZ_CHECK(s.received == messages, "messages not counted");
  FUZZ_CHECK(s.accepted + s.rejected + s.ignored + s.overflow + s.stale_order == s.received,
             "a message neither kept nor dropped");
  const nlohmann::json r = roster.roster_json(now_s);
  FUZZ_CHECK(r["stations"].size() <= limits.max_stations, "more stations than the limit");
  // Everything the page gets serialises (the web view dumps it).
  (void)r.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return 0;
}
