// The class view's logic (swingspin/mqtt/class_watch.hpp), without a
// network: what a station's messages become on the page, the stale and
// offline rules of docs/MQTT.md (3 periods + 0.1 s), and what is dropped.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "swingspin/mqtt/class_watch.hpp"

namespace swingspin::mqtt {
namespace {

using nlohmann::json;

// A readout sample as `readout --json` writes it (abridged): 90 deg about
// thorax Z, the arm abducted... any unit quaternion will do for the view.
std::string sample(double t_s, bool stale = false) {
  return json{{"schema", 2},
              {"t_s", t_s},
              {"stale", stale},
              {"q_thorax_humerus", {0.7071067811865476, 0.0, 0.0, 0.7071067811865476}},
              {"isb",
               {{"plane_deg", 0.0},
                {"elevation_deg", 90.0},
                {"axial_deg", -3.5},
                {"singular", false},
                {"singularity", "none"}}},
              {"source", "simulated"}}
      .dump();
}

std::string status(const char* state, double rate_hz = 100.0) {
  return json{{"schema", 2},
              {"state", state},
              {"command", "readout"},
              {"rate_hz", rate_hz},
              {"source", "simulated rig"}}
      .dump();
}

std::vector<json> collect(ClassRoster& r, double now_s) {
  std::vector<json> out;
  r.collect(now_s, out);
  return out;
}

const json* find_state(const std::vector<json>& msgs, const std::string& station) {
  for (const json& m : msgs) {
    if (m.value("view", "") == "station" && m["station"] == station) {
      return &m;
    }
  }
  return nullptr;
}

TEST(ClassRoster, ASampleReachesThePageUnchangedWithItsStationsName) {
  ClassRoster r({});
  ASSERT_TRUE(r.on_message("swingspin/lab1/status", status("online"), 0.0, 0.0));
  ASSERT_TRUE(r.on_message("swingspin/lab1/sample", sample(1.0), 0.0, 0.0));
  const auto out = collect(r, 0.0);
  ASSERT_EQ(out.size(), 2u);
  json expected = json::parse(sample(1.0));
  expected["station"] = "lab1";
  EXPECT_EQ(out[0], expected);  // every field of the encoder as it came, plus the name
  ASSERT_NE(find_state(out, "lab1"), nullptr);
  EXPECT_EQ((*find_state(out, "lab1"))["state"], "live");
  EXPECT_EQ((*find_state(out, "lab1"))["command"], "readout");
  EXPECT_EQ((*find_state(out, "lab1"))["rate_hz"], 100.0);
  // A page that opens later gets it from the roster.
  const json roster = r.roster_json(0.0);
  ASSERT_EQ(roster["stations"].size(), 1u);
  EXPECT_EQ(roster["stations"][0]["sample"], expected);
  EXPECT_EQ(roster["stations"][0]["state"], "live");
}

TEST(ClassRoster, OnlyTheNewestSamplePerStationPerCollect) {
  ClassRoster r({});
  for (int i = 1; i <= 5; ++i) {
    r.on_message("swingspin/a/sample", sample(i * 0.01), 0.0, 0.0);
  }
  r.on_message("swingspin/b/sample", sample(7.0), 0.0, 0.0);
  // One that arrives late (older than the newest) is skipped.
  EXPECT_FALSE(r.on_message("swingspin/a/sample", sample(0.02), 0.0, 0.0));
  EXPECT_EQ(r.stats().stale_order, 1u);
  std::vector<double> a_times;
  for (const json& m : collect(r, 0.0)) {
    if (!m.contains("view") && m["station"] == "a") {
      a_times.push_back(m["t_s"].get<double>());
    }
  }
  ASSERT_EQ(a_times.size(), 1u);
  EXPECT_DOUBLE_EQ(a_times[0], 0.05);
}

TEST(ClassRoster, StaleAfterThreePeriodsAndAMarginOfSilence) {
  ClassRoster r({});
  r.on_message("swingspin/a/status", status("online", 100.0), 0.0, 0.0);
  r.on_message("swingspin/a/sample", sample(1.0), 10.0, 0.0);
  collect(r, 10.0);
  // 3 / 100 Hz + 0.1 s = 0.13 s after the last sample.
  EXPECT_EQ(find_state(collect(r, 10.129), "a"), nullptr);  // no change: live
  EXPECT_EQ(r.state("a"), StationState::live);
  const auto out = collect(r, 10.131);
  ASSERT_NE(find_state(out, "a"), nullptr);
  EXPECT_EQ((*find_state(out, "a"))["state"], "stale");
  // A new sample: live again.
  r.on_message("swingspin/a/sample", sample(1.5), 10.5, 0.0);
  EXPECT_EQ((*find_state(collect(r, 10.5), "a"))["state"], "live");
  // At 10 Hz the same rule gives 0.4 s.
  r.on_message("swingspin/a/status", status("online", 10.0), 10.5, 0.0);
  collect(r, 10.5);
  EXPECT_EQ(find_state(collect(r, 10.899), "a"), nullptr);
  EXPECT_EQ(r.state("a"), StationState::live);
  EXPECT_EQ((*find_state(collect(r, 10.901), "a"))["state"], "stale");
}

TEST(ClassRoster, TheStationsOwnStaleAndTheBrokerLostAreStale) {
  ClassRoster r({});
  r.on_message("swingspin/a/sample", sample(1.0, true), 0.0, 0.0);
  EXPECT_EQ((*find_state(collect(r, 0.0), "a"))["state"], "stale");
  r.on_message("swingspin/a/sample", sample(1.01), 0.01, 0.0);
  EXPECT_EQ((*find_state(collect(r, 0.01), "a"))["state"], "live");
  r.set_broker_lost(true);
  EXPECT_EQ((*find_state(collect(r, 0.02), "a"))["state"], "stale");
  EXPECT_EQ(r.roster_json(0.02)["broker"], "lost");
}

TEST(ClassRoster, TheLastWillMarksTheStationOffline) {
  ClassRoster r({});
  r.on_message("swingspin/a/status", status("online"), 0.0, 0.0);
  r.on_message("swingspin/a/sample", sample(1.0), 0.0, 0.0);
  collect(r, 0.0);
  // What the broker publishes for a station that vanished (station.cpp's will).
  r.on_message("swingspin/a/status", R"({"schema":2,"station":"a","state":"offline"})", 0.01, 0.0);
  const auto out = collect(r, 0.01);
  ASSERT_NE(find_state(out, "a"), nullptr);
  EXPECT_EQ((*find_state(out, "a"))["state"], "offline");
  EXPECT_EQ((*find_state(out, "a"))["command"], "readout");  // still says what it was
}

TEST(ClassRoster, AStationThatRestartsIsLiveAgainFromItsNewStart) {
  ClassRoster r({});
  r.on_message("swingspin/a/status", status("online"), 0.0, 0.0);
  ASSERT_TRUE(r.on_message("swingspin/a/sample", sample(30.0), 0.0, 0.0));
  // Within one run a sample older than the newest is out of order.
  EXPECT_FALSE(r.on_message("swingspin/a/sample", sample(29.0), 0.01, 0.0));
  r.on_message("swingspin/a/status", R"({"schema":2,"station":"a","state":"offline"})", 0.02, 0.0);
  EXPECT_EQ((*find_state(collect(r, 0.02), "a"))["state"], "offline");
  // The process started again: its time starts again from 0.
  r.on_message("swingspin/a/status", status("online"), 1.0, 0.0);
  ASSERT_TRUE(r.on_message("swingspin/a/sample", sample(0.01), 1.0, 0.0));
  const auto out = collect(r, 1.0);
  ASSERT_NE(find_state(out, "a"), nullptr);
  EXPECT_EQ((*find_state(out, "a"))["state"], "live");
  EXPECT_FALSE(r.on_message("swingspin/a/sample", sample(0.005), 1.01, 0.0));
}

TEST(ClassRoster, ListedStationsWaitAndOthersAreIgnored) {
  ClassRoster r({"a", "b"});
  const auto out = collect(r, 0.0);
  ASSERT_NE(find_state(out, "a"), nullptr);
  EXPECT_EQ((*find_state(out, "b"))["state"], "waiting");
  EXPECT_FALSE(r.on_message("swingspin/c/sample", sample(1.0), 0.0, 0.0));
  EXPECT_EQ(r.stats().ignored, 1u);
  EXPECT_EQ(r.roster_json(0.0)["stations"].size(), 2u);
}

TEST(ClassRoster, EventsArePassedOnWithTheTopicsStation) {
  ClassRoster r({});
  ASSERT_TRUE(r.on_message("swingspin/a/event",
                           R"({"event":"fault","message":"lost the sensor","station":"b"})", 0.0,
                           0.0));
  const auto out = collect(r, 0.0);
  const auto ev = std::find_if(out.begin(), out.end(),
                               [](const json& m) { return m.value("view", "") == "event"; });
  ASSERT_NE(ev, out.end());
  EXPECT_EQ((*ev)["station"], "a");
  EXPECT_EQ((*ev)["event"], "fault");
  EXPECT_EQ((*ev)["message"], "lost the sensor");
}

TEST(ClassRoster, WhatIsNotAMessageOfAStationIsDroppedAndCounted) {
  ClassRoster r({});
  const std::string big(20000, ' ');
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"swingspin/a/sample", "not json"},
      {"swingspin/a/sample", "[1,2,3]"},
      {"swingspin/a/sample", R"({"t_s":"soon"})"},
      {"swingspin/a/sample", R"({"t_s":1,"q_thorax_humerus":[1,1,0,0]})"},  // not unit
      {"swingspin/a/sample", R"({"t_s":1,"q_thorax_humerus":[1,0,0]})"},
      {"swingspin/a/sample", R"({"t_s":1,"isb":{"plane_deg":"x"}})"},
      {"swingspin/a/sample", R"({"t_s":1,"stale":"yes"})"},
      {"swingspin/a/sample", R"({"t_s":1,"utc":"yesterday"})"},
      {"swingspin/a/sample", "{\"t_s\":1,\"pad\":\"" + big + "\"}"},  // over 16 KiB
      {"swingspin/a/status", R"({"state":"asleep"})"},
      {"swingspin/a/event", R"({"message":"no name"})"},
      {"swingspin/a/event", R"({"event":""})"},
      {"swingspin/a/command", R"({"t_s":1})"},  // no such topic
      {"swingspin/a+b/sample", sample(1.0)},    // not a station name
      {"swingspin/a", sample(1.0)},
      {"other/a/sample", sample(1.0)},
  };
  for (const auto& [topic, payload] : bad) {
    EXPECT_FALSE(r.on_message(topic, payload, 0.0, 0.0)) << topic << " " << payload;
  }
  EXPECT_EQ(r.stats().rejected, bad.size());
  EXPECT_EQ(r.stats().accepted, 0u);
  // Nothing reached the page but the station seen on a valid topic, waiting.
  for (const json& m : collect(r, 0.0)) {
    EXPECT_EQ(m.value("view", ""), "station") << m.dump();
    EXPECT_EQ(m["state"], "waiting");
  }
}

TEST(ClassRoster, StationsBeyondTheLimitAreCountedNotKept) {
  RosterLimits limits;
  limits.max_stations = 3;
  ClassRoster r({}, limits);
  for (int i = 0; i < 5; ++i) {
    r.on_message("swingspin/s" + std::to_string(i) + "/sample", sample(1.0), 0.0, 0.0);
  }
  EXPECT_EQ(r.stats().overflow, 2u);
  EXPECT_EQ(r.roster_json(0.0)["stations"].size(), 3u);
}

TEST(ClassRoster, TransitIsTimedFromTheSamplesUtc) {
  ClassRoster r({});
  // 2026-12-24T03:00:00.000Z = 1798081200 s since 1970 (date -u -d ... +%s).
  json s = json::parse(sample(1.0));
  s["utc"] = "2026-12-24T03:00:00.000Z";
  ASSERT_TRUE(r.on_message("swingspin/a/sample", s.dump(), 0.0, 1798081200.0035));
  EXPECT_EQ(r.stats().transit_count, 1u);
  EXPECT_EQ(r.stats().transit_ms_histogram[3], 1u);
}

TEST(StationList, TopicsAreParsedStrictly) {
  const auto t = parse_station_topic("swingspin/lab-1/event");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->station, "lab-1");
  EXPECT_EQ(t->leaf, "event");
  EXPECT_FALSE(parse_station_topic("swingspin//sample"));
  EXPECT_FALSE(parse_station_topic("swingspin/a/sample/x"));
}

}  // namespace
}  // namespace swingspin::mqtt
