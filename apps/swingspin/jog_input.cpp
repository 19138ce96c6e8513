#include "jog_input.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "swingspin/core/angles.hpp"

namespace swingspin::app::jog {

RawTerminal::RawTerminal() {
  if (isatty(STDIN_FILENO) != 1 || tcgetattr(STDIN_FILENO, &saved_) != 0) {
    return;
  }
  termios raw = saved_;
  raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG);
  raw.c_iflag &= ~static_cast<tcflag_t>(ICRNL);
  raw.c_cc[VMIN] = 1;
  raw.c_cc[VTIME] = 0;
  active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
}

RawTerminal::~RawTerminal() {
  if (active_) {
    tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
}

Key KeyDecoder::feed(unsigned char c) {
  if (escape_ == 1) {
    escape_ = c == '[' ? 2 : 0;
    return Key::none;
  }
  if (escape_ == 2) {
    escape_ = 0;
    switch (c) {
      case 'C':
        return Key::plus;
      case 'D':
        return Key::minus;
      case 'A':
        return Key::big_plus;
      case 'B':
        return Key::big_minus;
      default:
        return Key::none;
    }
  }
  switch (c) {
    case 'q':
    case 'Q':
    case 3:  // Ctrl-C
    case 4:  // Ctrl-D
      return Key::quit;
    case '1':
      return Key::select1;
    case '2':
      return Key::select2;
    case '3':
      return Key::select3;
    case '\t':
      return Key::next_joint;
    case '+':
    case '=':
      return Key::plus;
    case '-':
    case '_':
      return Key::minus;
    case ']':
      return Key::big_plus;
    case '[':
      return Key::big_minus;
    case '0':
      return Key::to_zero;
    case 'z':
      return Key::set_zero;
    case 'r':
      return Key::reverse;
    case 'w':
      return Key::write;
    case 'g':
      return Key::go_to;
    case '?':
    case 'h':
      return Key::help;
    case 27:
      escape_ = 1;
      return Key::none;
    default:
      return Key::none;  // spaces, newlines and unknown keys
  }
}

const char* const kHelp =
    "keys: 1 2 3 or Tab select a joint; + - (right/left) small step; ] [ (up/down) big step\n"
    "      (a held key moves at the jog speed and stops when let go);\n"
    "      g then a value and Enter: move the joint there (45 = degrees; 1300u = servo units);\n"
    "      0 move the joint to its zero; z this position is the joint's zero; r reverse its\n"
    "      direction; w write zero, direction (and limits z or r changed) to the rig file;\n"
    "      ? help; q quit\n";

const char* unit_name(BusKind kind) {
  return kind == BusKind::dynamixel ? "counts" : "us";
}

std::optional<TypedValue> parse_typed(std::string_view text) {
  while (!text.empty() && text.front() == ' ') {
    text.remove_prefix(1);
  }
  while (!text.empty() && text.back() == ' ') {
    text.remove_suffix(1);
  }
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
  }
  TypedValue v;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v.value);
  if (ec != std::errc() || !std::isfinite(v.value)) {
    return std::nullopt;
  }
  std::string_view suffix = text.substr(static_cast<std::size_t>(end - text.data()));
  while (!suffix.empty() && suffix.front() == ' ') {
    suffix.remove_prefix(1);
  }
  if (suffix.empty() || suffix == "d" || suffix == "deg") {
    return v;
  }
  if (suffix == "u" || suffix == "us" || suffix == "c" || suffix == "counts") {
    v.units = true;
    return v;
  }
  return std::nullopt;
}

std::string fixed1(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.1f", v + 0.0);
  return buf.data();
}

Limits reachable_limits(const JointSpec& joint, const ServoMapping& m) {
  const double a = rad_to_deg(m.to_angle_rad(m.min_units));
  const double b = rad_to_deg(m.to_angle_rad(m.max_units));
  const double lo = std::ceil(std::min(a, b) * 10.0 - 1e-6) / 10.0;
  const double hi = std::floor(std::max(a, b) * 10.0 + 1e-6) / 10.0;
  return Limits{std::max(rad_to_deg(joint.min_rad), lo), std::min(rad_to_deg(joint.max_rad), hi)};
}

}  // namespace swingspin::app::jog
