// The fixed-rate control loop: ticks on absolute deadlines of a Clock, with
// SCHED_FIFO and mlockall when the process may use them and a clear report
// when it may not; overruns are counted, and tick-time and wake-up latency
// statistics are kept for the apps.
//
// Threading: run() executes the tick on the calling thread until the tick
// returns false or stop() is called (stop() may be called from any thread
// or a signal handler: it only stores to an atomic flag). The statistics
// are read after run() returns.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "swingspin/core/seams.hpp"

namespace swingspin::drivers {

/// CLOCK_MONOTONIC, sleeping with clock_nanosleep on absolute deadlines.
class SystemClock final : public Clock {
 public:
  [[nodiscard]] double now_s() const noexcept override;
  void sleep_until(double t_s) noexcept override;
};

struct RealtimeSetup {
  bool requested = false;
  bool sched_fifo = false;  ///< SCHED_FIFO is in effect
  bool memory_locked = false;
  std::string report;  ///< what was done, or why not (for the user)
};

/// Tries SCHED_FIFO at `priority` for the calling thread and mlockall; each
/// failure is reported (e.g. "SCHED_FIFO not permitted (EPERM): running
/// with normal scheduling") and is not an error.
RealtimeSetup try_realtime(int priority);

struct LoopStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;  ///< ticks that started a whole period late or more
  double tick_median_s = 0.0;  ///< time spent inside the tick
  double tick_p99_s = 0.0;
  double tick_max_s = 0.0;
  /// Wake-up latency: how late each tick started past its deadline (the
  /// clock read just after the sleep, minus the deadline slept to; what
  /// cyclictest reports as latency). Median, 99th percentile and maximum
  /// over the kept ticks, in seconds (apps print and serialise them in us:
  /// wake_latency_median_us and so on).
  double wake_latency_median_s = 0.0;
  double wake_latency_p99_s = 0.0;
  double wake_latency_max_s = 0.0;
};

class RtLoop {
 public:
  /// `capacity`: how many ticks' timings are kept for the statistics
  /// (allocated here, never on the tick path); later ticks overwrite the
  /// oldest.
  RtLoop(Clock& clock, double period_s, std::size_t capacity = 1 << 16);

  /// Ticks every period until `tick()` returns false or stop() is called.
  /// `tick` must be real-time safe. Returns the number of ticks run.
  /// Ticks every period until `tick()` returns false or stop() is called.
  /// `tick` must be real-time safe. The grid of deadlines carries over from
  /// one run() to the next (so bursts of ticks keep the period), unless the
  /// caller paused for longer than a period, which starts a new grid.
  /// Returns the number of ticks run.
  template <class Tick>
  std::uint64_t run(Tick&& tick) noexcept {
    stop_.store(false, std::memory_order_relaxed);
    const double start = clock_.now_s();
    if (!started_ || start > deadline_ + period_s_) {
      deadline_ = start;
      started_ = true;
    }
    std::uint64_t n = 0;
    while (!stop_.load(std::memory_order_relaxed)) {
      clock_.sleep_until(deadline_);
      const double late_s = clock_.wake_lateness_s(deadline_);
      const auto t0 = std::chrono::steady_clock::now();
      const bool go_on = tick();
      const auto t1 = std::chrono::steady_clock::now();
      record(late_s, std::chrono::duration<double>(t1 - t0).count());
      ++n;
      deadline_ += period_s_;
      // A tick that ends past the next deadline has overrun: count the
      // missed periods and keep the grid of absolute deadlines.
      const double now = clock_.now_s();
      if (now >= deadline_ + period_s_) {
        const double missed = std::floor((now - deadline_) / period_s_);
        overruns_ += static_cast<std::uint64_t>(missed);
        deadline_ += missed * period_s_;
      }
      if (!go_on) {
        break;
      }
    }
    return n;
  }

  void stop() noexcept { stop_.store(true, std::memory_order_relaxed); }
  [[nodiscard]] LoopStats stats() const;
  [[nodiscard]] double period_s() const noexcept { return period_s_; }

 private:
  void record(double lateness_s, double tick_s) noexcept;
  Clock& clock_;
  double period_s_;
  std::vector<double> lateness_;
  std::vector<double> tick_time_;
  std::size_t next_ = 0;
  std::uint64_t recorded_ = 0;
  std::uint64_t overruns_ = 0;
  double deadline_ = 0.0;
  bool started_ = false;
  std::atomic<bool> stop_{false};
};

}  // namespace swingspin::drivers
