#include "jog_keys.hpp"

namespace swingspin::app {

void JogKeys::key(int key, double step_rad, double t_s, bool moving) {
  const double since = t_s - last_s_;
  const bool busy = moving || !presses_.empty() || held(t_s);
  const bool repeat = key == last_key_ && since >= 0.0 && since <= kRepeatWindow_s && busy;
  last_key_ = key;
  last_s_ = t_s;
  if (!repeat) {
    held_until_s_ = -1e9;
    presses_.push_back(step_rad);
    return;
  }
  held_step_rad_ = step_rad;
  held_until_s_ = t_s + kRelease_s;
}

void JogKeys::other_key() noexcept {
  presses_.clear();
  last_key_ = -1;
  held_until_s_ = -1e9;
}

std::optional<JogKeys::Move> JogKeys::next(double t_s, double jog_speed_rad_s) {
  if (!presses_.empty()) {
    const double step = presses_.front();
    presses_.pop_front();
    return Move{step, false};
  }
  if (held(t_s)) {
    const double piece = jog_speed_rad_s * kPiece_s;
    return Move{held_step_rad_ < 0.0 ? -piece : piece, true};
  }
  return std::nullopt;
}

}  // namespace swingspin::app
