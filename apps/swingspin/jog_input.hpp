// What `swingspin jog` reads from the keyboard and shows, apart from its
// loop (jog_cmd.cpp): the raw terminal, the keys the bytes make, a typed
// target, the joint limits a servo mapping reaches.
#pragma once

#include <termios.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/rig.hpp"

namespace swingspin::app::jog {

/// Raw keyboard input while it lives (a terminal only; a pipe is left as
/// it is), restored on every exit path.
class RawTerminal {
 public:
  RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  RawTerminal(RawTerminal&&) = delete;
  RawTerminal& operator=(RawTerminal&&) = delete;
  ~RawTerminal();
  [[nodiscard]] bool active() const noexcept { return active_; }

 private:
  termios saved_{};
  bool active_ = false;
};

enum class Key : std::uint8_t {
  none,
  select1,
  select2,
  select3,
  next_joint,
  plus,
  minus,
  big_plus,
  big_minus,
  to_zero,
  set_zero,
  reverse,
  write,
  go_to,
  help,
  quit
};

/// Turns the bytes read from the keyboard into keys; arrows arrive as
/// ESC [ A..D, possibly split over reads.
class KeyDecoder {
 public:
  /// The key a byte completes (none while inside an escape sequence, and
  /// for bytes that are no key).
  Key feed(unsigned char c);

 private:
  int escape_ = 0;
};

/// The keys, for `?`.
extern const char* const kHelp;

/// "counts" for a Dynamixel bus, "us" for hobby servos.
const char* unit_name(BusKind kind);

/// A typed target for the selected joint: a number, in degrees unless it
/// ends in u, us, c or counts (servo units). Nullopt for anything else.
struct TypedValue {
  double value = 0.0;
  bool units = false;
};
std::optional<TypedValue> parse_typed(std::string_view text);

/// v with one decimal ("-0.0" never).
std::string fixed1(double v);

/// The joint limits a servo mapping can reach, in degrees, rounded inwards
/// to 0.1 deg: the old limits where the servo still reaches them.
struct Limits {
  double min_deg = 0.0;
  double max_deg = 0.0;
};
Limits reachable_limits(const JointSpec& joint, const ServoMapping& m);

}  // namespace swingspin::app::jog
