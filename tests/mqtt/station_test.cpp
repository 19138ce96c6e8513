// A station (swingspin/mqtt/station.hpp) against a real mosquitto broker
// with passwords and an ACL, read by Debian's mosquitto_sub.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "mosquitto_broker.hpp"
#include "swingspin/mqtt/station.hpp"

namespace swingspin::mqtt {
namespace {

using test::eventually;
using test::MosquittoBroker;
using test::Subscriber;

StationOptions options_for(const MosquittoBroker& b, const std::string& station = "lab1",
                           const std::string& user = "lab1", const std::string& pw = "secret1") {
  StationOptions o;
  o.broker = *parse_broker_url(b.url());
  o.credentials = Credentials{user, pw};
  o.station = station;
  o.info = {{"rig", "rigs/gimbal_yxy.toml"}, {"rate_hz", 100.0}};
  o.connect_wait_s = 30.0;  // a hang guard: the loopback broker answers at once
  return o;
}

nlohmann::json sample(int i) {
  return {{"schema", 2}, {"t_s", 0.01 * i}, {"isb", {{"elevation_deg", 1.5 * i}}}};
}

TEST(Station, SamplesArriveInOrderAsPublished) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  Subscriber sub(broker, "swingspin/lab1/sample");
  ASSERT_TRUE(sub.ready());
  auto station = Station::connect(options_for(broker));
  ASSERT_TRUE(station) << station.error().message;
  EXPECT_TRUE((*station)->warning().empty());
  for (int i = 0; i < 50; ++i) {
    (*station)->publish_sample(sample(i), 0.01 * i);
  }
  ASSERT_TRUE((*station)->drain(60.0));
  const auto got = sub.wait_messages(50);
  ASSERT_EQ(got.size(), 50U);
  for (int i = 0; i < 50; ++i) {
    const auto& [topic, payload] = got[static_cast<std::size_t>(i)];
    EXPECT_EQ(topic, "swingspin/lab1/sample");
    nlohmann::json j = nlohmann::json::parse(payload);
    ASSERT_TRUE(j.contains("utc"));
    EXPECT_EQ(j["utc"].get<std::string>().size(), 24U) << j["utc"];  // 2026-12-23T21:08:21.123Z
    j.erase("utc");
    EXPECT_EQ(j, sample(i));
  }
  const StationStats s = (*station)->stats();
  EXPECT_EQ(s.samples_sent, 50U);
  EXPECT_EQ(s.samples_dropped, 0U);
}

TEST(Station, RateCapSkipsSamplesBySourceTime) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  Subscriber sub(broker, "swingspin/lab1/sample");
  ASSERT_TRUE(sub.ready());
  StationOptions o = options_for(broker);
  o.max_rate_hz = 10.0;
  auto station = Station::connect(o);
  ASSERT_TRUE(station) << station.error().message;
  // 100 Hz for 1 s of source time, capped at 10 Hz: t = 0, 0.1, ..., 0.9.
  for (int i = 0; i < 100; ++i) {
    (*station)->publish_sample(sample(i), 0.01 * i + 1e-9);
  }
  ASSERT_TRUE((*station)->drain(60.0));
  const auto got = sub.wait_messages(10);
  ASSERT_EQ(got.size(), 10U);
  EXPECT_EQ((*station)->stats().samples_skipped, 90U);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(got[3].second)["t_s"].get<double>(), 0.3);
}

TEST(Station, StatusIsRetainedOnlineThenOfflineWhenTheStationEnds) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  {
    auto station = Station::connect(options_for(broker));
    ASSERT_TRUE(station) << station.error().message;
    ASSERT_TRUE((*station)->drain(60.0));
    // A subscriber that comes later gets the retained status at once.
    Subscriber late(broker, "swingspin/lab1/status");
    const auto got = late.wait_messages(1);
    ASSERT_EQ(got.size(), 1U);
    const nlohmann::json j = nlohmann::json::parse(got[0].second);
    EXPECT_EQ(j["state"], "online");
    EXPECT_EQ(j["station"], "lab1");
    EXPECT_EQ(j["rig"], "rigs/gimbal_yxy.toml");
    EXPECT_EQ(j["rate_hz"], 100.0);
  }
  Subscriber after(broker, "swingspin/lab1/status");
  const auto got = after.wait_messages(1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(nlohmann::json::parse(got[0].second)["state"], "offline");
}

TEST(Station, EventsAreAcknowledgedAtQos1) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  Subscriber sub(broker, "swingspin/lab1/event");
  ASSERT_TRUE(sub.ready());
  auto station = Station::connect(options_for(broker));
  ASSERT_TRUE(station) << station.error().message;
  (*station)->publish_event({{"event", "estop"}, {"message", "the e-stop was pressed"}});
  (*station)->publish_event({{"event", "fault_cleared"}});
  ASSERT_TRUE((*station)->drain(60.0));
  EXPECT_EQ((*station)->stats().events_sent, 2U);
  const auto got = sub.wait_messages(2);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(nlohmann::json::parse(got[0].second)["event"], "estop");
  EXPECT_EQ(nlohmann::json::parse(got[0].second)["station"], "lab1");
  EXPECT_EQ(nlohmann::json::parse(got[1].second)["event"], "fault_cleared");
}

TEST(Station, AWrongPasswordIsRefusedWithWhatToCheck) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  auto station = Station::connect(options_for(broker, "lab1", "lab1", "wrong"));
  ASSERT_FALSE(station);
  EXPECT_EQ(station.error().code, ErrorCode::device_config);
  const std::string& m = station.error().message;
  EXPECT_NE(m.find(broker.url()), std::string::npos) << m;
  EXPECT_NE(m.find("refused station lab1"), std::string::npos) << m;
  EXPECT_NE(m.find("password"), std::string::npos) << m;
}

TEST(Station, ATopicOutsideTheAclIsReported) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  // lab1 may write only swingspin/lab1/#.
  auto station = Station::connect(options_for(broker, "lab2"));
  ASSERT_TRUE(station) << station.error().message;
  ASSERT_TRUE(eventually([&] { return !(*station)->last_error().empty(); }));
  const std::string m = (*station)->last_error();
  EXPECT_NE(m.find("swingspin/lab2/status"), std::string::npos) << m;
  EXPECT_NE(m.find("ACL"), std::string::npos) << m;
}

TEST(Station, ABrokerDownAtTheStartIsNotAnError) {
  MosquittoBroker broker;  // not started yet
  StationOptions o = options_for(broker);
  o.connect_wait_s = 0.2;
  auto station = Station::connect(o);
  ASSERT_TRUE(station) << station.error().message;
  EXPECT_NE((*station)->warning().find("no answer from the broker"), std::string::npos)
      << (*station)->warning();
  for (int i = 0; i < 10; ++i) {
    (*station)->publish_sample(sample(i), 0.01 * i);  // never blocks
  }
  ASSERT_TRUE(eventually([&] { return (*station)->stats().samples_dropped == 10; }));
  ASSERT_TRUE(broker.start());
  ASSERT_TRUE(eventually([&] { return (*station)->stats().connects == 1; }));
}

TEST(Station, EventsWaitForTheBrokerAndAFullQueueDropsTheOldestCounted) {
  MosquittoBroker broker;  // not started yet: nothing can leave the queue
  StationOptions o = options_for(broker);
  o.connect_wait_s = 0.2;
  o.queue_capacity = 8;
  auto station = Station::connect(o);
  ASSERT_TRUE(station) << station.error().message;
  for (int i = 0; i < 12; ++i) {
    (*station)->publish_event({{"event", "move"}, {"index", i}});  // never blocks
  }
  EXPECT_EQ((*station)->stats().events_dropped, 4U);
  ASSERT_TRUE(broker.start());
  // The eight kept (the newest) are delivered once the station is back.
  ASSERT_TRUE(eventually([&] { return (*station)->stats().events_sent == 8; }));
  EXPECT_EQ((*station)->stats().events_dropped, 4U);
}

TEST(Station, ReconnectsByItselfAfterTheBrokerRestartsAndCountsWhatItDropped) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  auto station = Station::connect(options_for(broker));
  ASSERT_TRUE(station) << station.error().message;
  ASSERT_TRUE(eventually([&] { return (*station)->stats().connected; }));
  broker.kill();
  ASSERT_TRUE(eventually([&] { return !(*station)->stats().connected; }));
  EXPECT_NE((*station)->last_error().find("lost the broker"), std::string::npos);
  for (int i = 0; i < 20; ++i) {
    (*station)->publish_sample(sample(i), 0.01 * i);
  }
  ASSERT_TRUE(eventually([&] { return (*station)->stats().samples_dropped == 20; }));
  ASSERT_TRUE(broker.start());
  ASSERT_TRUE(eventually([&] { return (*station)->stats().connects == 2; }));
  Subscriber sub(broker, "swingspin/lab1/sample");
  ASSERT_TRUE(sub.ready());
  (*station)->publish_sample(sample(99), 0.99);
  const auto got = sub.wait_messages(1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(nlohmann::json::parse(got[0].second)["t_s"], 0.99);
  EXPECT_TRUE((*station)->last_error().empty()) << (*station)->last_error();
}

TEST(Station, TheReconnectedStatusSaysWhatWasDropped) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  auto station = Station::connect(options_for(broker));
  ASSERT_TRUE(station) << station.error().message;
  // Killed at once: the first status may not have been acknowledged, and
  // the client library sends it again after the reconnection; the fresh
  // one must still be the retained status.
  broker.kill();
  ASSERT_TRUE(eventually([&] { return !(*station)->stats().connected; }));
  for (int i = 0; i < 7; ++i) {
    (*station)->publish_sample(sample(i), 0.01 * i);
  }
  ASSERT_TRUE(eventually([&] { return (*station)->stats().samples_dropped == 7; }));
  ASSERT_TRUE(broker.start());  // the same port
  ASSERT_TRUE(eventually([&] { return (*station)->stats().connects == 2; }));
  {
    // The count goes up when the connection is made, before the fresh
    // status is written: wait until a subscriber has seen it.
    Subscriber live(broker, "swingspin/lab1/status");
    ASSERT_TRUE(live.ready());
    ASSERT_TRUE(eventually([&] {
      for (const auto& m : live.messages()) {
        const auto j = nlohmann::json::parse(m.second, nullptr, false);
        if (j.is_object() && j.value("connects", 0) == 2) {
          return true;
        }
      }
      return false;
    }));
  }
  // The retained status, read by a client that comes afterwards.
  Subscriber sub(broker, "swingspin/lab1/status");
  const auto got = sub.wait_messages(1);
  ASSERT_EQ(got.size(), 1U);
  const nlohmann::json status = nlohmann::json::parse(got[0].second);
  EXPECT_EQ(status["state"], "online");
  EXPECT_EQ(status["connects"], 2);
  EXPECT_EQ(status["samples_dropped"], 7);
}

// The producer (a command's sample loop, between control ticks) never
// waits on the broker: with the broker frozen, its socket buffers fill and
// the station's sender can hand nothing more to the connection, yet every
// publish returns, the queue stays bounded (the oldest samples dropped),
// and afterwards what was sent and what was dropped account for every
// sample, as the independent subscriber counts them.
TEST(Station, PublishingNeverWaitsOnAFrozenBroker) {
  MosquittoBroker broker;
  ASSERT_TRUE(broker.start());
  Subscriber sub(broker, "swingspin/lab1/sample");
  ASSERT_TRUE(sub.ready());
  StationOptions o = options_for(broker);
  o.queue_capacity = 32;
  o.keepalive_s = 600;  // the frozen broker is not declared lost meanwhile
  auto station = Station::connect(o);
  ASSERT_TRUE(station) << station.error().message;
  broker.freeze();
  // 4000 samples of 4 KiB: 16 MiB, far more than the loopback socket's
  // buffers take while nothing reads them.
  const std::string filler(4096, 'x');
  constexpr int kSamples = 4000;
  for (int i = 0; i < kSamples; ++i) {
    nlohmann::json j = sample(i);
    j["filler"] = filler;
    (*station)->publish_sample(std::move(j), 0.01 * i);
  }
  const StationStats frozen = (*station)->stats();
  broker.thaw();
  EXPECT_EQ(frozen.samples_offered, static_cast<std::uint64_t>(kSamples));
  EXPECT_GT(frozen.samples_dropped, 0U);
  EXPECT_TRUE(frozen.connected);
  ASSERT_TRUE((*station)->drain(60.0));
  const StationStats s = (*station)->stats();
  EXPECT_EQ(s.samples_sent + s.samples_dropped, static_cast<std::uint64_t>(kSamples));
  EXPECT_EQ(sub.wait_messages(s.samples_sent).size(), s.samples_sent);
}

}  // namespace
}  // namespace swingspin::mqtt

namespace swingspin::mqtt {
namespace {

TEST(Station, EndsWhileTheBrokerIsAwayWithoutWaitingForItsBackoff) {
  MosquittoBroker broker;  // never started: the station is in its backoff
  StationOptions o = options_for(broker);
  o.connect_wait_s = 0.1;
  auto station = Station::connect(o);
  ASSERT_TRUE(station) << station.error().message;
  (*station)->publish_event({{"event", "estop"}});  // waits for a connection that never comes
  const auto t0 = std::chrono::steady_clock::now();
  station->reset();
  // A hang guard, not a timing window: a destructor that waited out the
  // reconnection backoff (up to 30 s) or the queued event would show here.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
}

}  // namespace
}  // namespace swingspin::mqtt
