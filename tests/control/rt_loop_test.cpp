// The fixed-rate loop: ticks on a grid of absolute deadlines (no drift),
// the grid carried from one run() to the next, overruns counted without
// losing the grid, and timing statistics. Deterministic on the simulated
// clock; on the system clock only a short run, with no timing assertions
// but the lower bound that sleeping on absolute deadlines implies.
#include <gtest/gtest.h>

#include <sys/mman.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/sim/sim_clock.hpp"

namespace swingspin::drivers {
namespace {

constexpr double kPeriod = 0.01;

TEST(RtLoop, TenThousandTicksStartOnTheirAbsoluteDeadlinesWithNoDrift) {
  sim::SimClock clock;
  ASSERT_TRUE(clock.advance(3.25));  // the grid starts wherever the clock is
  const double t0 = clock.now_s();
  RtLoop loop(clock, kPeriod, 1024);
  std::vector<double> starts;
  starts.reserve(10000);
  const std::uint64_t n = loop.run([&]() noexcept {
    starts.push_back(clock.now_s());
    return starts.size() < 10000;
  });
  ASSERT_EQ(n, 10000U);
  ASSERT_EQ(starts.size(), 10000U);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    ASSERT_NEAR(starts[k], t0 + static_cast<double>(k) * kPeriod, 1e-9) << "tick " << k;
  }
  // The next run's first tick: exactly 10,000 periods after the first.
  double next = 0.0;
  (void)loop.run([&]() noexcept {
    next = clock.now_s();
    return false;
  });
  EXPECT_NEAR(next - t0, 10000 * kPeriod, 1e-9);
  const LoopStats s = loop.stats();
  EXPECT_EQ(s.ticks, 10001U);
  EXPECT_EQ(s.overruns, 0U);
  EXPECT_EQ(s.wake_latency_max_s, 0.0);
}

TEST(RtLoop, TheGridOfDeadlinesCarriesOverBetweenRuns) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  std::vector<double> starts;
  auto burst = [&](int ticks) {
    int left = ticks;
    return loop.run([&]() noexcept {
      starts.push_back(clock.now_s());
      return --left > 0;
    });
  };
  EXPECT_EQ(burst(7), 7U);
  // The caller works between bursts for less than a period: the next burst
  // starts on the grid, not at the caller's now.
  ASSERT_TRUE(clock.advance(0.4 * kPeriod));
  EXPECT_EQ(burst(5), 5U);
  ASSERT_TRUE(clock.advance(0.9 * kPeriod));
  EXPECT_EQ(burst(1), 1U);
  EXPECT_EQ(burst(1), 1U);
  ASSERT_EQ(starts.size(), 14U);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    EXPECT_NEAR(starts[k], static_cast<double>(k) * kPeriod, 1e-12) << "tick " << k;
  }
  // A long pause starts a new grid at the caller's now.
  ASSERT_TRUE(clock.advance(5.37));
  const double resumed = clock.now_s();
  starts.clear();
  EXPECT_EQ(burst(3), 3U);
  ASSERT_EQ(starts.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(starts[k], resumed + static_cast<double>(k) * kPeriod, 1e-12);
  }
  EXPECT_EQ(loop.stats().overruns, 0U);
}

TEST(RtLoop, ATickTwoAndAHalfPeriodsLongIsAnOverrunAndTheGridIsKept) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  std::vector<double> starts;
  const std::uint64_t n = loop.run([&]() noexcept {
    starts.push_back(clock.now_s());
    if (starts.size() == 11) {  // tick 10, due at 10 periods
      (void)clock.advance(2.5 * kPeriod);
    }
    return starts.size() < 40;
  });
  ASSERT_EQ(n, 40U);
  const LoopStats s = loop.stats();
  // The deadline at 11 periods passed while tick 10 ran: one missed period.
  EXPECT_EQ(s.overruns, 1U);
  EXPECT_EQ(s.ticks, 40U);
  // The late tick runs at once (12.5 periods, for the deadline at 12), and
  // every later tick is back on the original grid.
  EXPECT_NEAR(starts[11], 12.5 * kPeriod, 1e-12);
  for (std::size_t k = 12; k < starts.size(); ++k) {
    EXPECT_NEAR(starts[k], static_cast<double>(k + 1) * kPeriod, 1e-12) << "tick " << k;
  }
  EXPECT_NEAR(s.wake_latency_max_s, 0.5 * kPeriod, 1e-12);
}

TEST(RtLoop, ATickThreeAndAHalfPeriodsLongMissesTwoDeadlines) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  std::vector<double> starts;
  (void)loop.run([&]() noexcept {
    starts.push_back(clock.now_s());
    if (starts.size() == 3) {
      (void)clock.advance(3.5 * kPeriod);
    }
    return starts.size() < 10;
  });
  EXPECT_EQ(loop.stats().overruns, 2U);
  ASSERT_EQ(starts.size(), 10U);
  EXPECT_NEAR(starts[3], 5.5 * kPeriod, 1e-12);
  EXPECT_NEAR(starts[4], 6.0 * kPeriod, 1e-12);
  EXPECT_NEAR(starts[9], 11.0 * kPeriod, 1e-12);
}

TEST(RtLoop, ATickThatOverrunsByLessThanAPeriodIsLateButNotAnOverrun) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  std::vector<double> starts;
  (void)loop.run([&]() noexcept {
    starts.push_back(clock.now_s());
    if (starts.size() == 5) {
      (void)clock.advance(1.5 * kPeriod);
    }
    return starts.size() < 10;
  });
  EXPECT_EQ(loop.stats().overruns, 0U);
  EXPECT_NEAR(starts[5], 5.5 * kPeriod, 1e-12);
  EXPECT_NEAR(starts[6], 6.0 * kPeriod, 1e-12);
}

TEST(RtLoop, StatsGiveTheMedianP99AndMaxOfTheLateness) {
  // Tick i starts late by x_i when tick i - 1 takes P + x_i - x_(i-1): the
  // lateness of 100 ticks is set to 0, u, 2u, ..., 99u (u = P / 200), in a
  // scrambled order.
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  const double u = kPeriod / 200.0;
  std::vector<double> late(100);
  for (std::size_t i = 0; i < 100; ++i) {
    late[i] = static_cast<double>((37 * i) % 100) * u;  // 37 is prime to 100: a permutation
  }
  std::size_t i = 0;
  (void)loop.run([&]() noexcept {
    if (i + 1 < late.size()) {
      (void)clock.advance(kPeriod + late[i + 1] - late[i]);
    }
    return ++i < late.size();
  });
  const LoopStats s = loop.stats();
  EXPECT_EQ(s.ticks, 100U);
  EXPECT_EQ(s.overruns, 0U);
  // Median of 0..99 u: 49 u or 50 u by the nearest-rank rule, 49.5 u by
  // interpolation; the 99th percentile 98 u .. 99 u; the max 99 u.
  EXPECT_GE(s.wake_latency_median_s, 49 * u - 1e-12);
  EXPECT_LE(s.wake_latency_median_s, 50 * u + 1e-12);
  EXPECT_GE(s.wake_latency_p99_s, 98 * u - 1e-12);
  EXPECT_LE(s.wake_latency_p99_s, 99 * u + 1e-12);
  EXPECT_NEAR(s.wake_latency_max_s, 99 * u, 1e-12);
  // Tick times are wall time inside the tick (not controllable here).
  EXPECT_GE(s.tick_median_s, 0.0);
  EXPECT_LE(s.tick_median_s, s.tick_p99_s);
  EXPECT_LE(s.tick_p99_s, s.tick_max_s);
}

// A simulated clock paced to the wall clock (what `--realtime` runs on)
// keeps exact simulated time, so its own now_s() says every tick woke on
// time; the loop asks the clock how late the wake-up really was. Here a
// clock whose sleeps wake 3 ms of "wall" time late on every fifth tick and
// 1 ms on the others.
class LateWakingClock final : public Clock {
 public:
  [[nodiscard]] double now_s() const noexcept override { return sim_.now_s(); }
  void sleep_until(double t_s) noexcept override {
    sim_.sleep_until(t_s);
    ++sleeps_;
  }
  [[nodiscard]] double wake_lateness_s(double /*deadline_s*/) const noexcept override {
    return sleeps_ % 5 == 0 ? 3e-3 : 1e-3;
  }

 private:
  sim::SimClock sim_;
  std::uint64_t sleeps_ = 0;
};

TEST(RtLoop, TheWakeUpLatencyIsTheSleepingClocksOwn) {
  LateWakingClock clock;
  RtLoop loop(clock, kPeriod, 1024);
  std::size_t n = 0;
  (void)loop.run([&]() noexcept { return ++n < 100; });
  const LoopStats s = loop.stats();
  EXPECT_EQ(s.ticks, 100U);
  EXPECT_EQ(s.overruns, 0U);  // the simulated time itself kept the grid
  EXPECT_DOUBLE_EQ(s.wake_latency_median_s, 1e-3);
  EXPECT_DOUBLE_EQ(s.wake_latency_p99_s, 3e-3);
  EXPECT_DOUBLE_EQ(s.wake_latency_max_s, 3e-3);
}

TEST(RtLoop, StatsCoverTheNewestTicksWhenTheCapacityIsExceeded) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 16);
  // The first 80 ticks start 0.4 P late, the last 20 0.1 P late.
  std::size_t i = 0;
  auto lateness = [](std::size_t k) { return k == 0 ? 0.0 : (k < 80 ? 0.4 : 0.1) * kPeriod; };
  (void)loop.run([&]() noexcept {
    (void)clock.advance(kPeriod + lateness(i + 1) - lateness(i));
    return ++i < 100;
  });
  const LoopStats s = loop.stats();
  EXPECT_EQ(s.ticks, 100U);
  EXPECT_NEAR(s.wake_latency_max_s, 0.1 * kPeriod, 1e-12);
  EXPECT_NEAR(s.wake_latency_median_s, 0.1 * kPeriod, 1e-12);
}

TEST(RtLoop, StopEndsTheRunAfterTheCurrentTick) {
  sim::SimClock clock;
  RtLoop loop(clock, kPeriod, 64);
  int ticks = 0;
  const std::uint64_t n = loop.run([&]() noexcept {
    if (++ticks == 6) {
      loop.stop();
    }
    return true;
  });
  EXPECT_EQ(n, 6U);
  // A later run is not stopped by the old request.
  int more = 0;
  EXPECT_EQ(loop.run([&]() noexcept { return ++more < 3; }), 3U);
}

TEST(RtLoop, AShortRunOnTheSystemClockCompletesWithPlausibleStats) {
  SystemClock clock;
  RtLoop loop(clock, 0.001, 1024);
  int ticks = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::uint64_t n = loop.run([&]() noexcept { return ++ticks < 200; });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_EQ(n, 200U);
  const LoopStats s = loop.stats();
  EXPECT_EQ(s.ticks, 200U);
  // Sleeping on absolute deadlines cannot finish 200 ticks in less than
  // 199 periods (a lower bound only: a loaded machine may take longer).
  EXPECT_GE(wall_s, 0.199 - 1e-4);
  for (const double v : {s.tick_median_s, s.tick_p99_s, s.tick_max_s, s.wake_latency_median_s,
                         s.wake_latency_p99_s, s.wake_latency_max_s}) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
  }
  EXPECT_LE(s.tick_median_s, s.tick_p99_s);
  EXPECT_LE(s.tick_p99_s, s.tick_max_s);
  EXPECT_LE(s.wake_latency_median_s, s.wake_latency_p99_s);
  EXPECT_LE(s.wake_latency_p99_s, s.wake_latency_max_s);
  RecordProperty("system_clock_wake_latency_p99_us", std::to_string(1e6 * s.wake_latency_p99_s));
  RecordProperty("system_clock_overruns", std::to_string(s.overruns));
}

TEST(RtLoop, SystemClockIsMonotonicAndSleepsUntilItsDeadline) {
  SystemClock clock;
  const double a = clock.now_s();
  clock.sleep_until(a + 0.002);
  const double b = clock.now_s();
  EXPECT_GE(b, a + 0.002);
  clock.sleep_until(a);  // a deadline already past returns at once
  EXPECT_GE(clock.now_s(), b);
}

TEST(RtLoop, TryRealtimeExplainsARefusal) {
  // An invalid SCHED_FIFO priority is refused whoever runs the test.
  std::string report;
  bool fifo = true;
  std::thread t([&] {
    const RealtimeSetup r = try_realtime(100000);
    report = r.report;
    fifo = r.sched_fifo;
    EXPECT_TRUE(r.requested);
  });
  t.join();
  EXPECT_FALSE(fifo);
  EXPECT_NE(report.find("SCHED_FIFO not permitted"), std::string::npos) << report;
  EXPECT_NE(report.find("memory"), std::string::npos) << report;
  munlockall();
}

TEST(RtLoop, TryRealtimeReportsWhatItDidWhetherOrNotPermitted) {
  // On a thread of its own, so that SCHED_FIFO (granted to root) ends with
  // it; memory is unlocked again afterwards.
  RealtimeSetup r;
  std::thread t([&] { r = try_realtime(10); });
  t.join();
  munlockall();
  EXPECT_TRUE(r.requested);
  EXPECT_FALSE(r.report.empty());
  if (r.sched_fifo) {
    EXPECT_NE(r.report.find("SCHED_FIFO priority 10"), std::string::npos) << r.report;
  } else {
    EXPECT_NE(r.report.find("not permitted"), std::string::npos) << r.report;
  }
  EXPECT_NE(r.report.find(r.memory_locked ? "memory locked" : "mlockall failed"), std::string::npos)
      << r.report;
  RecordProperty("realtime_report", r.report);
}

}  // namespace
}  // namespace swingspin::drivers
