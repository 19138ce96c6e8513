#include "swingspin/sim/sim_clock.hpp"

#include <cmath>

namespace swingspin::sim {

void SimClock::sleep_until(double t_s) noexcept {
  if (std::isfinite(t_s) && t_s > now_s_) {
    now_s_ = t_s;
  }
}

bool SimClock::advance(double dt_s) noexcept {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    return false;
  }
  now_s_ += dt_s;
  return true;
}

}  // namespace swingspin::sim
