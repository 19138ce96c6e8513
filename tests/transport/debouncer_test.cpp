// The e-stop debouncer as a pure function of hand-made edge sequences
// (times in seconds), and against a sample-by-sample counter debouncer on
// random sequences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "swingspin/drivers/gpio.hpp"

namespace swingspin::transport_test {
namespace {

using drivers::DebounceConfig;
using drivers::Debouncer;

// 2 ms to assert, 50 ms to release (the defaults).
constexpr DebounceConfig cfg{0.002, 0.050};

TEST(Debouncer, StartsAtTheLevelReadWhenTheLineWasOpened) {
  EXPECT_TRUE(Debouncer(cfg, true, 0.0).asserted(0.0));
  EXPECT_FALSE(Debouncer(cfg, false, 0.0).asserted(0.0));
  EXPECT_FALSE(Debouncer(cfg, false, 0.0).asserted(100.0));
}

TEST(Debouncer, ACleanPressAssertsOnceItHasHeldTheAssertTime) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.000, true);
  EXPECT_FALSE(d.asserted(1.000));
  EXPECT_FALSE(d.asserted(1.0019));
  EXPECT_TRUE(d.asserted(1.0021));
  EXPECT_TRUE(d.raw_level());
}

TEST(Debouncer, AGlitchShorterThanTheAssertTimeIsRejected) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0000, true);
  d.edge(1.0015, false);  // 1.5 ms
  EXPECT_FALSE(d.asserted(1.0015));
  EXPECT_FALSE(d.asserted(1.0030));
  EXPECT_FALSE(d.asserted(5.0));
}

TEST(Debouncer, ABounceBurstOnPressAssertsAfterTheLastBounceHasSettled) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0000, true);
  d.edge(1.0003, false);
  d.edge(1.0007, true);
  d.edge(1.0010, false);
  d.edge(1.0012, true);
  EXPECT_FALSE(d.asserted(1.0025));  // 2.5 ms after the first edge, 1.3 ms after the last
  EXPECT_FALSE(d.asserted(1.0031));
  EXPECT_TRUE(d.asserted(1.0033));
}

TEST(Debouncer, AHeldPressStaysAsserted) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0, true);
  EXPECT_TRUE(d.asserted(1.5));
  EXPECT_TRUE(d.asserted(3600.0));
}

TEST(Debouncer, ReleaseNeedsTheReleaseTimeWithoutBounce) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0, true);
  d.edge(2.0, false);
  EXPECT_TRUE(d.asserted(2.0));
  EXPECT_TRUE(d.asserted(2.0499));
  EXPECT_FALSE(d.asserted(2.0501));
}

TEST(Debouncer, BounceAtReleaseKeepsItAssertedUntilTheLastBounceSettles) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0, true);
  d.edge(2.0000, false);
  d.edge(2.0100, true);
  d.edge(2.0120, false);
  d.edge(2.0300, true);  // 0.5 ms: too short to assert anew, but it restarts the release
  d.edge(2.0305, false);
  EXPECT_TRUE(d.asserted(2.0600));  // 60 ms after the first release edge
  EXPECT_TRUE(d.asserted(2.0804));
  EXPECT_FALSE(d.asserted(2.0806));
}

TEST(Debouncer, AShortReleaseGlitchWhileHeldDoesNotRelease) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.000, true);
  d.edge(2.000, false);
  EXPECT_TRUE(d.asserted(2.0005));
  d.edge(2.001, true);
  EXPECT_TRUE(d.asserted(2.5));
}

TEST(Debouncer, APressSeenOnlyAfterItEndedStillAsserts) {
  // Both edges were queued by the kernel and read in one later call: the
  // press held 3 ms (over the assert time), so the stop was pressed, and it
  // reads asserted until the release time has passed.
  Debouncer d(cfg, false, 0.0);
  d.edge(1.000, true);
  d.edge(1.003, false);
  EXPECT_TRUE(d.asserted(1.004));
  EXPECT_TRUE(d.asserted(1.052));
  EXPECT_FALSE(d.asserted(1.054));
}

TEST(Debouncer, AGlitchSeenLateIsStillRejected) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0000, true);
  d.edge(1.0005, false);
  EXPECT_FALSE(d.asserted(1.1));
}

TEST(Debouncer, AnEdgeDatedBeforeThePreviousOneCountsAtThePreviousTime) {
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0, true);
  d.edge(0.9, false);  // zero-length press
  EXPECT_FALSE(d.asserted(1.0));
  EXPECT_FALSE(d.asserted(2.0));
}

TEST(Debouncer, ARepeatedEdgeToTheSameLevelRestartsTheStableTime) {
  // A rising edge while already high means a falling edge was missed.
  Debouncer d(cfg, false, 0.0);
  d.edge(1.0000, true);
  d.edge(1.0015, true);
  EXPECT_FALSE(d.asserted(1.0025));
  EXPECT_TRUE(d.asserted(1.0036));
}

TEST(Debouncer, ZeroAssertTimeAssertsOnTheFirstEdge) {
  Debouncer d(DebounceConfig{0.0, 0.050}, false, 0.0);
  d.edge(1.0, true);
  EXPECT_TRUE(d.asserted(1.0));
  d.edge(1.0001, false);
  EXPECT_TRUE(d.asserted(1.0001));
  EXPECT_FALSE(d.asserted(1.0502));
}

TEST(Debouncer, AnActiveLevelAtOpenReleasesOnlyAfterTheReleaseTime) {
  Debouncer d(cfg, true, 0.0);  // pressed when the rig started
  d.edge(0.5, false);
  EXPECT_TRUE(d.asserted(0.53));
  EXPECT_FALSE(d.asserted(0.551));
}

TEST(DebounceConfigCheck, AcceptsTheDefaultsAndZero) {
  EXPECT_TRUE(drivers::check_debounce(DebounceConfig{}).ok());
  EXPECT_TRUE(drivers::check_debounce(DebounceConfig{0.0, 0.0}).ok());
  EXPECT_TRUE(drivers::check_debounce(DebounceConfig{10.0, 10.0}).ok());
}

TEST(DebounceConfigCheck, RejectsNegativeNonFiniteAndHugeTimesNamingTheField) {
  const auto fails = [](DebounceConfig c, const char* field) {
    const Status s = drivers::check_debounce(c);
    ASSERT_FALSE(s.ok()) << field;
    EXPECT_EQ(s.error().code, ErrorCode::out_of_range);
    EXPECT_NE(s.error().message.find(field), std::string::npos) << s.error().message;
  };
  fails({-0.001, 0.05}, "assert_stable_s");
  fails({std::nan(""), 0.05}, "assert_stable_s");
  fails({0.002, std::numeric_limits<double>::infinity()}, "release_stable_s");
  fails({0.002, 10.5}, "release_stable_s");
}

// The reference: a counter debouncer sampled every microsecond, as firmware
// would run it (the level is taken once the raw input has held it for the
// stable time in samples). Edge times are whole microseconds, queries half
// way between samples, so the comparison never sits on a boundary.
TEST(Debouncer, AgreesWithASampledCounterDebouncerOnRandomEdgeSequences) {
  constexpr std::int64_t assert_us = 2000;
  constexpr std::int64_t release_us = 20000;
  const DebounceConfig c{assert_us * 1e-6, release_us * 1e-6};
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> gap_us(1, 4000);
  std::uniform_int_distribution<int> burst(0, 3);
  int checked = 0;
  for (int seq = 0; seq < 150; ++seq) {
    // Edges: alternating levels, gaps from 1 us to 4 ms, sometimes a long rest.
    std::vector<std::int64_t> edges;
    std::int64_t t = 1000;
    for (int i = 0; i < 40; ++i) {
      t += gap_us(rng) + (burst(rng) == 0 ? 30000 : 0);
      edges.push_back(t);
    }
    const std::int64_t end_us = t + 40000;
    Debouncer d(c, false, 0.0);
    // Reference state.
    bool raw = false;
    bool deb = false;
    std::int64_t last_edge_us = 0;
    std::size_t next_edge = 0;
    for (std::int64_t tick = 0; tick < end_us; ++tick) {
      // The sample at this tick sees the level held since the last edge...
      if (raw != deb && tick - last_edge_us >= (raw ? assert_us : release_us)) {
        deb = raw;
      }
      // ...then the edge at this tick, if any.
      if (next_edge < edges.size() && edges[next_edge] == tick) {
        raw = !raw;
        last_edge_us = tick;
        d.edge(static_cast<double>(tick) * 1e-6, raw);
        ++next_edge;
      }
      if (tick % 97 == 0) {
        ASSERT_EQ(d.asserted((static_cast<double>(tick) + 0.5) * 1e-6), deb)
            << "sequence " << seq << " at " << tick << " us";
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

}  // namespace
}  // namespace swingspin::transport_test
