#include "jog_cmd.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "jog_input.hpp"
#include "jog_keys.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

using rig::BackendOptions;
using rig::RigSession;
using rig::SessionOptions;
using namespace jog;  // NOLINT(google-build-using-namespace): jog's own input and texts

}  // namespace

int run_jog(const JogOptions& options) {
  const std::string rig_path =
      options.rig_path.empty() ? rigfile::default_rig_path() : options.rig_path;
  auto loaded = rigfile::load_rig_file(rig_path);
  if (!loaded) {
    std::cerr << "swingspin jog: " << loaded.error().message << "\n";
    return 1;
  }
  if (!(options.step_deg > 0.0) || !(options.big_step_deg > 0.0) ||
      !(options.jog_speed_deg_s > 0.0) || !std::isfinite(options.jog_speed_deg_s)) {
    std::cerr << "swingspin jog: --step-deg, --big-step-deg and --jog-speed-deg-s must be above "
                 "0\n";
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
  std::array<std::optional<Limits>, 3> new_limits{};
  std::size_t joint = 0;
  const double jog_speed = deg_to_rad(options.jog_speed_deg_s);
  JogKeys keys;
  bool entering = false;  // after g: typing a value
  std::string typed;
  std::string last_line;

  // Events (a refusal, a write, a joint's mapping) go on their own lines
  // above the status line; the status line is redrawn in place.
  auto say = [&](const std::string& text) {
    std::printf("%s%s\n", tty ? "\r\033[K" : "", text.c_str());
    last_line.clear();
  };
  auto describe_joint = [&]() {
    const JointSpec& j = rig.joints[joint];
    const ServoMapping& m = j.servo;
    const char* u = unit_name(m.bus);
    say("joint " + std::to_string(joint + 1) + " " + j.name + ": limits " +
        fixed1(rad_to_deg(j.min_rad)) + ".." + fixed1(rad_to_deg(j.max_rad)) + " deg; servo zero " +
        fixed1(m.zero_units) + " " + u + ", " + fixed1(deg_to_rad(m.units_per_rad)) + " " + u +
        "/deg, direction " + (m.direction > 0 ? "+1" : "-1") + ", range " + fixed1(m.min_units) +
        ".." + fixed1(m.max_units) + " " + u);
  };
  auto status_line = [&]() {
    const JointSpec& j = rig.joints[joint];
    const double a = session->controller().command_rad()[joint];
    const double servo = j.servo.to_units(session->measured_angles_rad()[joint]);
    const bool unsaved = changed[0] || changed[1] || changed[2];
    const bool moving = !session->move_done() || keys.pending_presses() > 0;
    std::array<char, 160> buf{};
    if (entering) {
      std::snprintf(buf.data(), buf.size(),
                    "joint %zu %s: go to (deg, or u for %s; Enter, Esc cancels): %s", joint + 1,
                    j.name.c_str(), unit_name(j.servo.bus), typed.c_str());
    } else {
      std::snprintf(buf.data(), buf.size(),
                    "joint %zu %-18.18s %6.1f deg = %6.1f %s  servo %6.1f %s%s%s", joint + 1,
                    j.name.c_str(), rad_to_deg(a) + 0.0, j.servo.to_units(a),
                    unit_name(j.servo.bus), servo, unit_name(j.servo.bus),
                    moving ? "  moving" : "  still", unsaved ? "  *" : "");
    }
    return std::string(buf.data());
  };
  double shown_s = -1.0;
  auto show = [&](bool force) {
    // At most 20 times a second (a Dynamixel is read for it), and at once
    // after a key.
    if (!force && session->time_s() - shown_s < 0.05) {
      return;
    }
    shown_s = session->time_s();
    const std::string line = status_line();
    if (!force && line == last_line) {
      return;
    }
    last_line = line;
    std::printf("%s%s%s", tty ? "\r\033[K" : "", line.c_str(), tty ? "" : "\n");
    std::fflush(stdout);
  };
  auto start_move_to = [&](double angle_rad, double speed_rad_s) {
    const JointSpec& j = rig.joints[joint];
    const double clamped = std::clamp(angle_rad, j.min_rad, j.max_rad);
    if (clamped != angle_rad) {
      say("joint " + std::to_string(joint + 1) + " at its limit (" +
          (angle_rad > j.max_rad ? "max_deg = " + fixed1(rad_to_deg(j.max_rad))
                                 : "min_deg = " + fixed1(rad_to_deg(j.min_rad))) +
          ")");
      keys.other_key();
    }
    JointAngles target = session->controller().command_rad();
    if (std::abs(target[joint] - clamped) < 1e-12) {
      return;
    }
    target[joint] = clamped;
    if (auto st = session->start_joint_move(target, speed_rad_s); !st) {
      say("not moved: " + st.error().message);
      keys.other_key();
    }
  };
  // A new mapping for the selected joint: the servo stays where it is, so
  // the session is reopened with the joint's angle under the new mapping.
  // Where the servo no longer reaches a joint limit under the new mapping,
  // that limit comes in to what it reaches (and w writes it).
  auto remap = [&](const ServoMapping& mapping, const char* what) {
    const JointAngles now = session->controller().command_rad();
    const double units = rig.joints[joint].servo.to_units(now[joint]);
    RigDescription next = rig;
    JointSpec& j = next.joints[joint];
    j.servo = mapping;
    const Limits old{rad_to_deg(j.min_rad), rad_to_deg(j.max_rad)};
    const Limits lim = reachable_limits(j, mapping);
    JointAngles start = now;
    start[joint] = mapping.to_angle_rad(units);
    const double start_deg = rad_to_deg(start[joint]);
    if (!(lim.min_deg < lim.max_deg) || start_deg < lim.min_deg - 1e-6 ||
        start_deg > lim.max_deg + 1e-6) {
      say(std::string("refused (") + what + "): under that mapping the servo, at " + fixed1(units) +
          " " + unit_name(mapping.bus) + ", would stand at " + fixed1(start_deg) +
          " deg, outside the joint limits min_deg = " + fixed1(old.min_deg) +
          ", max_deg = " + fixed1(old.max_deg) + " it can reach; nothing changed");
      return;
    }
    j.min_rad = deg_to_rad(lim.min_deg);
    j.max_rad = deg_to_rad(lim.max_deg);
    if (lim.min_deg == old.min_deg) {
      j.min_rad = rig.joints[joint].min_rad;  // unchanged to the last bit
    }
    if (lim.max_deg == old.max_deg) {
      j.max_rad = rig.joints[joint].max_rad;
    }
    start[joint] = std::clamp(start[joint], j.min_rad, j.max_rad);
    if (auto st = check_rig(next); !st) {
      say(std::string("refused (") + what + "): " + st.error().message);
      return;
    }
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
      say(std::string("refused (") + what + "): " + reopened.error().message);
      return;
    }
    session = std::move(reopened).value();
    rig = next;
    changed[joint] = true;
    std::string text = std::string(what) + ": joint " + std::to_string(joint + 1) + " servo zero " +
                       fixed1(mapping.zero_units) + " " + unit_name(mapping.bus) + ", direction " +
                       (mapping.direction > 0 ? "+1" : "-1");
    if (lim.min_deg != old.min_deg || lim.max_deg != old.max_deg) {
      new_limits[joint] = lim;
      text += "; the servo no longer reaches the old limits:";
      if (lim.min_deg != old.min_deg) {
        text += " min_deg " + fixed1(old.min_deg) + " -> " + fixed1(lim.min_deg) + " (by " +
                fixed1(lim.min_deg - old.min_deg) + ")";
      }
      if (lim.max_deg != old.max_deg) {
        text += " max_deg " + fixed1(old.max_deg) + " -> " + fixed1(lim.max_deg) + " (by " +
                fixed1(lim.max_deg - old.max_deg) + ")";
      }
    }
    say(text + " (w writes it)");
  };
  auto write_file = [&]() {
    for (std::size_t i = 0; i < 3; ++i) {
      if (!changed[i]) {
        continue;
      }
      const ServoMapping& m = rig.joints[i].servo;
      rigfile::JointLimitsEdit limits;
      if (new_limits[i]) {
        limits.min_deg = new_limits[i]->min_deg;
        limits.max_deg = new_limits[i]->max_deg;
      }
      if (auto st = rigfile::write_servo_calibration(
              rig_path, i, rigfile::ServoCalibration{m.zero_units, m.direction}, limits);
          !st) {
        say("not written: " + st.error().message);
        return;
      }
      changed[i] = false;
      new_limits[i].reset();
    }
    say("written to " + rig_path);
  };
  auto go_to = [&](const std::string& text) {
    const JointSpec& j = rig.joints[joint];
    const auto v = parse_typed(text);
    const char* u = unit_name(j.servo.bus);
    if (!v) {
      say("not a value: \"" + text +
          "\" (write degrees, e.g. 45 or -12.5, or servo units, e.g. "
          "1300u)");
      return;
    }
    if (v->units && (v->value < j.servo.min_units || v->value > j.servo.max_units)) {
      say(fixed1(v->value) + " " + u +
          " is outside the servo's range (min = " + fixed1(j.servo.min_units) +
          ", max = " + fixed1(j.servo.max_units) + " in [joint.servo]); nothing moved");
      return;
    }
    const double angle = v->units ? j.servo.to_angle_rad(v->value) : deg_to_rad(v->value);
    if (angle < j.min_rad - 1e-9 || angle > j.max_rad + 1e-9) {
      say(fixed1(rad_to_deg(angle)) + " deg is outside joint " + std::to_string(joint + 1) +
          "'s limits (min_deg = " + fixed1(rad_to_deg(j.min_rad)) +
          ", max_deg = " + fixed1(rad_to_deg(j.max_rad)) + "); nothing moved");
      return;
    }
    start_move_to(std::clamp(angle, j.min_rad, j.max_rad), j.max_speed_rad_s);
  };

  describe_joint();
  show(true);
  bool quitting = false;
  bool input_open = true;
  KeyDecoder decoder;
  for (;;) {
    session->tick(1);
    const double t_s = session->time_s();
    // Every byte waiting now, stamped with this tick's time. On a pipe
    // (a script) one key at a time, each once the joint is at rest: there
    // is no typing speed to read there, every key is a press.
    const bool at_rest = session->move_done() && keys.pending_presses() == 0;
    bool key_seen = false;
    while (input_open && !quitting && (tty || at_rest)) {
      pollfd p{};
      p.fd = STDIN_FILENO;
      p.events = POLLIN;
      const int ready = ::poll(&p, 1, 0);
      if (ready < 0 && errno == EINTR) {
        continue;
      }
      if (ready <= 0) {
        break;
      }
      unsigned char c = 0;
      const ssize_t n = ::read(STDIN_FILENO, &c, 1);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n != 1) {
        input_open = false;  // end of input: quit once the joint is at rest
        break;
      }
      if (entering) {
        if (c == '\r' || c == '\n') {
          entering = false;
          go_to(typed);
        } else if (c == 27 || c == 3) {
          entering = false;
          decoder = KeyDecoder{};
        } else if (c == 127 || c == 8) {
          if (!typed.empty()) {
            typed.pop_back();
          }
        } else if (c >= 32 && c < 127 && typed.size() < 24) {
          typed.push_back(static_cast<char>(c));
        }
        key_seen = true;
        continue;
      }
      const Key k = decoder.feed(c);
      key_seen = true;
      if (!tty) {
        keys.other_key();  // a pipe: every key is a press
      }
      const double step = deg_to_rad(options.step_deg);
      const double big = deg_to_rad(options.big_step_deg);
      switch (k) {
        case Key::none:
          break;
        case Key::quit:
          quitting = true;
          break;
        case Key::plus:
          keys.key(0, step, t_s, !session->move_done());
          break;
        case Key::minus:
          keys.key(1, -step, t_s, !session->move_done());
          break;
        case Key::big_plus:
          keys.key(2, big, t_s, !session->move_done());
          break;
        case Key::big_minus:
          keys.key(3, -big, t_s, !session->move_done());
          break;
        default:
          // Every other key waits for the joint to come to rest.
          keys.other_key();
          if (!session->move_done()) {
            say("moving: wait until the joint is still");
            break;
          }
          switch (k) {
            case Key::select1:
            case Key::select2:
            case Key::select3:
              joint =
                  static_cast<std::size_t>(static_cast<int>(k) - static_cast<int>(Key::select1));
              describe_joint();
              break;
            case Key::next_joint:
              joint = (joint + 1) % 3;
              describe_joint();
              break;
            case Key::to_zero:
              start_move_to(0.0, rig.joints[joint].max_speed_rad_s);
              break;
            case Key::set_zero: {
              ServoMapping m = rig.joints[joint].servo;
              m.zero_units =
                  std::round(m.to_units(session->controller().command_rad()[joint]) * 10.0) / 10.0;
              remap(m, "zero set");
              break;
            }
            case Key::reverse: {
              ServoMapping m = rig.joints[joint].servo;
              m.direction = -m.direction;
              remap(m, "direction reversed");
              break;
            }
            case Key::write:
              write_file();
              break;
            case Key::go_to:
              entering = true;
              typed.clear();
              break;
            case Key::help:
              say(std::string(kHelp).substr(0, std::string(kHelp).size() - 1));
              break;
            default:
              break;
          }
          break;
      }
      if (!tty) {
        break;  // a pipe: one key, then at rest again before the next
      }
    }
    if (session->move_done()) {
      if (quitting || (!input_open && keys.pending_presses() == 0)) {
        break;
      }
      if (auto m = keys.next(t_s, jog_speed)) {
        start_move_to(session->controller().command_rad()[joint] + m->delta_rad,
                      m->at_jog_speed ? jog_speed : rig.joints[joint].max_speed_rad_s);
      }
    }
    const ControllerState state = session->controller().state();
    if (state == ControllerState::stopped || state == ControllerState::fault) {
      say(std::string("the controller ") +
          (state == ControllerState::stopped ? "stopped (e-stop)" : "faulted: ") +
          (state == ControllerState::fault ? std::string(to_string(session->controller().fault()))
                                           : std::string()) +
          "; the arm holds where it was. Quitting.");
      break;
    }
    show(key_seen);
  }
  // Where the servos are (measured where the bus can tell; else the last
  // command), in both terms, for the record: once they have stopped (no
  // change over a tick; at most a second).
  JointAngles at = session->measured_angles_rad();
  const bool halted = session->controller().state() == ControllerState::stopped ||
                      session->controller().state() == ControllerState::fault;
  for (int i = 0; i < static_cast<int>(options.rate_hz) && !halted; ++i) {
    session->tick(1);
    const JointAngles now = session->measured_angles_rad();
    const bool same = now == at;
    at = now;
    if (same) {
      break;
    }
  }
  std::string where = session->measures_position() ? "servos at:" : "servos commanded to:";
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig.joints[i];
    where += ' ';
    where += std::to_string(i + 1);
    where += ' ';
    where += j.name;
    where += ' ';
    where += fixed1(rad_to_deg(at[i]));
    where += " deg = ";
    where += fixed1(j.servo.to_units(at[i]));
    where += ' ';
    where += unit_name(j.servo.bus);
    where += i < 2 ? ";" : "";
  }
  show(true);
  std::printf("%sswingspin jog: %s\n", tty ? "\n" : "", where.c_str());
  if (changed[0] || changed[1] || changed[2]) {
    std::printf(
        "swingspin jog: unsaved zero/direction changes were discarded (press w to "
        "write them)\n");
  }
  return 0;
}

}  // namespace swingspin::app
