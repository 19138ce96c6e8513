// SimClock: simulated time for the in-process rig. Time starts at 0 and
// moves only when told to (advance, or sleep_until, which returns at once
// with the time set to its deadline), so a simulated run is deterministic
// and as fast as the machine allows.
//
// Threading: single-threaded use; no member locks. Every member is
// noexcept, allocation-free and bounded (real-time safe).
#pragma once

#include "swingspin/core/seams.hpp"

namespace swingspin::sim {

class SimClock final : public Clock {
 public:
  SimClock() = default;

  /// Simulated seconds since the clock was made (starts at 0.0).
  [[nodiscard]] double now_s() const noexcept override { return now_s_; }
  /// Sets the time to t_s at once when t_s is later than now; an earlier
  /// (or non-finite) deadline leaves the time as it is, as a real clock's
  /// sleep returns at once for a deadline already past.
  void sleep_until(double t_s) noexcept override;
  /// Moves the time on by dt_s. False (and no effect) when dt_s is negative
  /// or not finite: simulated time never goes back.
  bool advance(double dt_s) noexcept;

 private:
  double now_s_ = 0.0;
};

}  // namespace swingspin::sim
