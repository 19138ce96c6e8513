// The timing rule of `swingspin jog`'s step keys, apart from the terminal
// and the rig so that it is tested with the loop's clock alone.
//
// A terminal sends a held key as the same character again and again
// (autorepeat: after a first delay of about 0.25..0.7 s, every 30..90 ms);
// nothing marks the release, it is the absence of further repeats. So:
//  - a press is one step, at the rig's own speed and acceleration limits;
//    presses are taken in order, one step each, never more than were
//    pressed;
//  - a repeat (the same key again within kRepeatWindow_s, while the joint
//    still moves or the key already counts as held; a key pressed again at
//    rest is a press, however quickly) means the key is held: it adds no step, it keeps the joint
//    going at the jog speed, in short rest-to-rest pieces of kPiece_s (the planner plans from rest
//    to rest), for as long as repeats keep coming;
//  - the key counts as released when no repeat came for kRelease_s
//    (longer than the usual repeat intervals, 30..40 ms; a slower or late
//    repeat makes a short pause, never a jump); no piece starts after
//    that, and the one running ends within 0.05 s (a rest-to-rest piece of
//    kPiece_s at the jog speed, with its acceleration and deceleration).
// A held key thus stops within 0.1 s of its last repeat. The pieces start
// and end at rest: on average a held key moves at about half the jog
// speed, never faster than it. A burst of repeats read at once (a busy
// machine) moves no further than its first press's step and one piece.
// Times are the loop's clock (rig time), in seconds.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace swingspin::app {

class JogKeys {
 public:
  static constexpr double kRepeatWindow_s = 0.1;
  static constexpr double kRelease_s = 0.05;
  static constexpr double kPiece_s = 0.025;

  /// A step key (`key` tells keys apart: + - ] [ are four keys) with its
  /// step, signed, at loop time `t_s`; `moving`: a move is still running.
  void key(int key, double step_rad, double t_s, bool moving);
  /// Any other key: a held key is released, pending presses are dropped.
  void other_key() noexcept;

  struct Move {
    double delta_rad = 0.0;
    bool at_jog_speed = false;  ///< a held key's piece (else a press's step)
  };
  /// What to do at loop time `t_s` when the joint is at rest (the last move
  /// ended): the next press's step, else a held key's next piece (the jog
  /// speed times kPiece_s, in the key's direction), else nothing.
  std::optional<Move> next(double t_s, double jog_speed_rad_s);
  /// Whether a held key still counts as held at `t_s`.
  [[nodiscard]] bool held(double t_s) const noexcept { return t_s < held_until_s_; }
  [[nodiscard]] std::size_t pending_presses() const noexcept { return presses_.size(); }

 private:
  std::deque<double> presses_;
  int last_key_ = -1;
  double last_s_ = -1e9;
  double held_step_rad_ = 0.0;
  double held_until_s_ = -1e9;
};

}  // namespace swingspin::app
