#include "jog_cmd.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>

#include "swingspin/core/angles.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

using rig::BackendOptions;
using rig::RigSession;
using rig::SessionOptions;

/// Raw keyboard input while it lives (a terminal only; a pipe is left as
/// it is), restored on every exit path.
class RawTerminal {
 public:
  RawTerminal() {
    if (isatty(STDIN_FILENO) != 1 || tcgetattr(STDIN_FILENO, &saved_) != 0) {
      return;
    }
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG);
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  RawTerminal(RawTerminal&&) = delete;
  RawTerminal& operator=(RawTerminal&&) = delete;
  ~RawTerminal() {
    if (active_) {
      tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
    }
  }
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
  help,
  quit
};

/// The next key from standard input; arrows arrive as ESC [ A..D.
/// The next key; `idle` runs every 20 ms while none comes (the rig keeps
/// ticking: the firmware bridge's failsafe wants a frame at least every
/// heartbeat, 250 ms, and every bus gets its hold command refreshed).
Key read_key(const std::function<void()>& idle) {
  auto get = [&idle]() -> int {
    unsigned char c = 0;
    for (;;) {
      pollfd p{};
      p.fd = STDIN_FILENO;
      p.events = POLLIN;
      const int ready = ::poll(&p, 1, 20);
      if (ready == 0) {
        idle();
        continue;
      }
      if (ready < 0) {
        if (errno == EINTR) {
          continue;
        }
        return -1;
      }
      const ssize_t n = ::read(STDIN_FILENO, &c, 1);
      if (n == 1) {
        return c;
      }
      if (n < 0 && errno == EINTR) {
        continue;
      }
      return -1;
    }
  };
  for (;;) {
    const int c = get();
    switch (c) {
      case -1:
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
      case '?':
      case 'h':
        return Key::help;
      case 27: {
        if (get() != '[') {
          continue;
        }
        switch (get()) {
          case 'C':
            return Key::plus;
          case 'D':
            return Key::minus;
          case 'A':
            return Key::big_plus;
          case 'B':
            return Key::big_minus;
          default:
            continue;
        }
      }
      default:
        continue;  // spaces, newlines and unknown keys
    }
  }
}

const char* kHelp =
    "keys: 1 2 3 or Tab select a joint; + - (or right/left) small step; ] [ (or up/down) big "
    "step;\n"
    "      0 move the joint to its zero; z this position is the joint's zero; r reverse its "
    "direction;\n"
    "      w write zero and direction to the rig file; ? help; q quit\n";

const char* unit_name(BusKind kind) {
  return kind == BusKind::dynamixel ? "counts" : "us";
}

}  // namespace

int run_jog(const JogOptions& options) {
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto loaded = rigfile::load_rig_file(rig_path);
  if (!loaded) {
    std::cerr << "swingspin jog: " << loaded.error().message << "\n";
    return 1;
  }
  if (!(options.step_deg > 0.0) || !(options.big_step_deg > 0.0)) {
    std::cerr << "swingspin jog: --step-deg and --big-step-deg must be above 0\n";
    return 2;
  }
  RigDescription rig = *loaded;
  SessionOptions so;
  so.rate_hz = options.rate_hz;
  so.realtime = true;
  BackendOptions backend = options.backend;
  auto opened = swingspin::rig::open_session(rig, rig_path, backend, so);
  if (!opened) {
    std::cerr << "swingspin jog: " << opened.error().message << "\n";
    return 1;
  }
  std::unique_ptr<RigSession> session = std::move(opened).value();
  RawTerminal terminal;
  const bool tty = terminal.active();
  std::printf("swingspin jog: %s (%s) on %s\n%s", rig.name.c_str(), rig_path.c_str(),
              session->backend_description().c_str(), kHelp);
  std::array<bool, 3> changed{false, false, false};
  std::size_t joint = 0;
  std::string note;

  auto show = [&]() {
    const JointSpec& j = rig.joints[joint];
    const double a = session->controller().command_rad()[joint];
    const bool unsaved = changed[0] || changed[1] || changed[2];
    std::printf("%sjoint %zu %-18s %7.1f deg = %7.1f %s  [%.0f..%.0f deg] zero %.1f dir %+d%s%s%s",
                tty ? "\r\033[K" : "", joint + 1, j.name.c_str(), rad_to_deg(a) + 0.0,
                j.servo.to_units(a), unit_name(j.servo.bus), rad_to_deg(j.min_rad),
                rad_to_deg(j.max_rad), j.servo.zero_units, j.servo.direction,
                unsaved ? "  *unsaved*" : "", note.empty() ? "" : "  ", note.c_str());
    std::printf(tty ? "" : "\n");
    std::fflush(stdout);
    note.clear();
  };
  auto move_joint_to = [&](double angle_rad) {
    const JointSpec& j = rig.joints[joint];
    const double clamped = std::clamp(angle_rad, j.min_rad, j.max_rad);
    if (clamped != angle_rad) {
      note = "at the joint limit";
    }
    JointAngles target = session->controller().command_rad();
    target[joint] = clamped;
    auto m = session->move_joints(target);
    if (!m) {
      note = m.error().message;
    }
  };
  // A new mapping for the selected joint: the servo stays where it is, so
  // the session is reopened with the joint's angle under the new mapping.
  auto remap = [&](const ServoMapping& mapping) {
    const JointAngles now = session->controller().command_rad();
    const double units = rig.joints[joint].servo.to_units(now[joint]);
    RigDescription next = rig;
    next.joints[joint].servo = mapping;
    JointAngles start = now;
    start[joint] = mapping.to_angle_rad(units);
    if (auto st = check_rig(next); !st) {
      note = "refused: " + st.error().message;
      return;
    }
    if (start[joint] < next.joints[joint].min_rad - 1e-9 ||
        start[joint] > next.joints[joint].max_rad + 1e-9) {
      note = "refused: the servo would stand outside the joint's limits under that mapping";
      return;
    }
    start[joint] = std::clamp(start[joint], next.joints[joint].min_rad, next.joints[joint].max_rad);
    session.reset();  // close the devices before reopening them
    BackendOptions b = backend;
    b.assumed_start_rad = start;
    SessionOptions s2 = so;
    s2.sim.initial_angles_rad = start;
    auto reopened = swingspin::rig::open_session(next, rig_path, b, s2);
    if (!reopened) {
      // Back to the old mapping, where the servo still is.
      b.assumed_start_rad = now;
      s2.sim.initial_angles_rad = now;
      auto back = swingspin::rig::open_session(rig, rig_path, b, s2);
      if (!back) {
        std::fprintf(stderr, "\nswingspin jog: cannot reopen the rig: %s\n",
                     back.error().message.c_str());
        std::exit(1);
      }
      session = std::move(back).value();
      note = "refused: " + reopened.error().message;
      return;
    }
    session = std::move(reopened).value();
    rig = next;
    changed[joint] = true;
  };

  show();
  for (;;) {
    const Key k = read_key([&session]() { session->hold(1.0 / session->options().rate_hz); });
    if (k == Key::quit) {
      break;
    }
    const double step = deg_to_rad(options.step_deg);
    const double big = deg_to_rad(options.big_step_deg);
    const double a = session->controller().command_rad()[joint];
    switch (k) {
      case Key::select1:
      case Key::select2:
      case Key::select3:
        joint = static_cast<std::size_t>(static_cast<int>(k) - static_cast<int>(Key::select1));
        break;
      case Key::next_joint:
        joint = (joint + 1) % 3;
        break;
      case Key::plus:
        move_joint_to(a + step);
        break;
      case Key::minus:
        move_joint_to(a - step);
        break;
      case Key::big_plus:
        move_joint_to(a + big);
        break;
      case Key::big_minus:
        move_joint_to(a - big);
        break;
      case Key::to_zero:
        move_joint_to(0.0);
        break;
      case Key::set_zero: {
        ServoMapping m = rig.joints[joint].servo;
        m.zero_units = std::round(m.to_units(a) * 10.0) / 10.0;
        remap(m);
        break;
      }
      case Key::reverse: {
        ServoMapping m = rig.joints[joint].servo;
        m.direction = -m.direction;
        remap(m);
        break;
      }
      case Key::write: {
        bool ok = true;
        for (std::size_t i = 0; i < 3; ++i) {
          if (!changed[i]) {
            continue;
          }
          const ServoMapping& m = rig.joints[i].servo;
          if (auto st = rigfile::write_servo_calibration(
                  rig_path, i, rigfile::ServoCalibration{m.zero_units, m.direction});
              !st) {
            note = "not written: " + st.error().message;
            ok = false;
            break;
          }
          changed[i] = false;
        }
        if (ok) {
          note = "written to " + rig_path;
        }
        break;
      }
      case Key::help:
        std::printf("%s%s", tty ? "\n" : "", kHelp);
        break;
      default:
        break;
    }
    show();
  }
  std::printf("\n");
  if (changed[0] || changed[1] || changed[2]) {
    std::printf(
        "swingspin jog: unsaved zero/direction changes were discarded (press w to "
        "write them)\n");
  }
  return 0;
}

}  // namespace swingspin::app
