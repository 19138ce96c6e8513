// The planner and the control tick (planner.hpp, controller.hpp) on the
// shipped rigs, against arbitrary targets, start poses, options and
// feedback: a target given as any quaternion or as joint angles (inside the
// limits or not, NaN among them), a plan in any mode at any loop rate, then
// ticked on a servo bus that fails writes, loses activation and reports
// any position as its feedback, with e-stops, acknowledgements, servo power
// cuts and restarts at any tick. No command outside the limits, ever, and
// none at all in an unpowered hold: every plan the planner
// returns keeps the joint limits, speeds and accelerations (from its
// samples, by finite differences), every unit the bus is sent is finite
// and inside the servo range and maps to an angle inside the joint limits,
// and consecutive commands of a running plan keep the speed limit.
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/rigfile/rigfile.hpp"

#ifndef SWINGSPIN_FUZZ_RIGS_DIR
#error "SWINGSPIN_FUZZ_RIGS_DIR must name the source tree's rigs/ folder"
#endif

using swingspin::fuzz::FuzzInput;
namespace ss = swingspin;

namespace {

const std::vector<ss::RigDescription>& rigs() {
  static const std::vector<ss::RigDescription> all = [] {
    std::vector<ss::RigDescription> out;
    for (const char* f : {"gimbal_yxy.toml", "gimbal_yxy_maestro.toml", "gimbal_yxy_dynamixel.toml",
                          "flexion_abduction_zxy.toml"}) {
      auto rig = ss::rigfile::load_rig_file(std::string(SWINGSPIN_FUZZ_RIGS_DIR) + "/" + f);
      FUZZ_CHECK(rig.has_value(), "%s", rig ? "" : rig.error().message.c_str());
      out.push_back(*rig);
    }
    return out;
  }();
  return all;
}

void check_units(const ss::RigDescription& rig, const ss::ServoBus::Units& u, const char* what) {
  for (std::size_t i = 0; i < 3; ++i) {
    const ss::JointSpec& j = rig.joints[i];
    FUZZ_CHECK(std::isfinite(u[i]) && u[i] >= j.servo.min_units && u[i] <= j.servo.max_units,
               "%s: joint %zu sent %.17g units, outside %g..%g", what, i + 1, u[i],
               j.servo.min_units, j.servo.max_units);
    const double a = j.servo.to_angle_rad(u[i]);
    FUZZ_CHECK(a >= j.min_rad - 1e-9 && a <= j.max_rad + 1e-9,
               "%s: joint %zu sent to %.17g rad, outside its limits", what, i + 1, a);
  }
}

void check_plan(const ss::RigDescription& rig, const ss::Plan& plan) {
  const auto& s = plan.samples();
  const double dt = plan.period_s();
  for (std::size_t k = 0; k < s.size(); ++k) {
    const auto& a = s[k].angles_rad;
    const auto& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const auto& next = s[k + 1 < s.size() ? k + 1 : k].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      const ss::JointSpec& j = rig.joints[i];
      FUZZ_CHECK(std::isfinite(a[i]) && a[i] >= j.min_rad - 1e-12 && a[i] <= j.max_rad + 1e-12,
                 "sample %zu joint %zu at %.17g rad", k, i + 1, a[i]);
      const double v = std::abs(a[i] - prev[i]) / dt;
      const double acc = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
      FUZZ_CHECK(v <= j.max_speed_rad_s * (1.0 + 1e-9), "sample %zu joint %zu at %.17g rad/s", k,
                 i + 1, v);
      FUZZ_CHECK(acc <= j.max_accel_rad_s2 * (1.0 + 1e-9), "sample %zu joint %zu at %.17g rad/s^2",
                 k, i + 1, acc);
    }
  }
}

/// A bus that does what the fuzzer says, and keeps what it was sent.
class FuzzedBus final : public ss::ServoBus {
 public:
  FuzzedBus(const ss::RigDescription& rig, FuzzInput& in) : rig_(rig), in_(in) {}
  bool activate(const Units& hold) noexcept override {
    check_units(rig_, hold, "activate");
    last_ = hold;
    active_ = in_.integer<int>(0, 15) != 0;
    return active_;
  }
  void deactivate() noexcept override { active_ = false; }
  bool write_targets(const Units& units) noexcept override {
    check_units(rig_, units, "write_targets");
    last_ = units;
    ++writes;
    return in_.integer<int>(0, 31) != 0;
  }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override {
    if (in_.integer<int>(0, 7) == 0) {
      return std::nullopt;
    }
    Units u = last_;
    for (double& v : u) {
      v += in_.mostly(-20.0, 20.0);  // near the command, or anywhere, or NaN
    }
    return u;
  }
  [[nodiscard]] bool has_position_feedback() const noexcept override { return true; }
  [[nodiscard]] ss::DeviceState state() const noexcept override {
    return active_ ? ss::DeviceState::active : ss::DeviceState::inactive;
  }
  [[nodiscard]] ss::DeviceFault fault() const noexcept override { return ss::DeviceFault::none; }
  int writes = 0;

 private:
  const ss::RigDescription& rig_;
  FuzzInput& in_;
  Units last_{};
  bool active_ = false;
};

class FuzzedEstop final : public ss::DigitalInput {
 public:
  [[nodiscard]] bool asserted() noexcept override { return pressed; }
  bool pressed = false;
};

ss::JointAngles angles(FuzzInput& in, const ss::RigDescription& rig) {
  ss::JointAngles a{};
  for (std::size_t i = 0; i < 3; ++i) {
    a[i] = in.mostly(rig.joints[i].min_rad, rig.joints[i].max_rad);
  }
  return a;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const ss::RigDescription& rig = rigs()[in.integer<std::size_t>(0, rigs().size() - 1)];
  const ss::JointAngles start = in.boolean() ? ss::JointAngles{} : angles(in, rig);
  ss::PlanOptions options;
  options.mode = static_cast<ss::PlanMode>(in.integer<int>(0, 2));
  const double periods[] = {0.01, 0.002, 0.001, 0.02, 0.005};
  options.period_s = in.boolean() ? periods[in.integer<int>(0, 4)] : in.mostly(0.001, 0.05);
  // Short moves keep the executions fast (a 120 s plan at 1 kHz is 120,000
  // ticks); the properties are the same for any length.
  options.max_duration_s = in.boolean() ? in.mostly(0.5, 10.0) : 10.0;
  if (in.boolean()) {
    options.limit_fraction = in.mostly(0.05, 1.0);
    options.path_step_rad = in.mostly(0.001, 0.02);
  }
  std::optional<ss::Result<ss::Plan>> plan;
  switch (in.integer<int>(0, 2)) {
    case 0: {  // a reachable orientation (the forward kinematics of angles)
      const ss::JointAngles goal = angles(in, rig);
      bool finite = true;
      for (const double g : goal) {
        finite = finite && std::isfinite(g);
      }
      if (finite) {
        plan = ss::plan_motion(rig, start, ss::forward_kinematics(ss::mechanism_of(rig), goal),
                               options);
      }
      break;
    }
    case 1: {  // any quaternion at all
      const double w = in.mostly(-1, 1);
      const double x = in.mostly(-1, 1);
      const double y = in.mostly(-1, 1);
      const double z = in.mostly(-1, 1);
      if (auto q = ss::Rotation::from_quaternion(ss::Quaternion::from_wxyz(w, x, y, z))) {
        plan = ss::plan_motion(rig, start, *q, options);
      }
      break;
    }
    default:
      plan = ss::plan_joint_move(rig, start, angles(in, rig), options);
      break;
  }
  if (!plan || !*plan) {
    return 0;
  }
  const ss::Plan& p = **plan;
  check_plan(rig, p);
  FuzzedBus bus(rig, in);
  FuzzedEstop estop;
  ss::Controller controller(rig, bus, &estop);
  if (!controller.start(start)) {
    return 0;
  }
  static_cast<void>(controller.load_plan(&p));
  ss::JointAngles previous{};  // the command of the tick before, while moving
  bool have_previous = false;
  std::size_t previous_tick = 0;
  for (std::size_t n = 0; n < p.ticks() + 8; ++n) {
    switch (in.integer<int>(0, 31)) {
      case 0:
        controller.request_stop();
        break;
      case 1:
        estop.pressed = !estop.pressed;
        break;
      case 2:
        static_cast<void>(controller.acknowledge_stop());
        static_cast<void>(controller.load_plan(&p));  // refused unless it starts here
        break;
      case 3:
        controller.hold_unpowered();  // the servo power cut
        break;
      case 4:
        if (controller.unpowered() && !estop.pressed) {  // powered again, re-measured
          static_cast<void>(controller.start(controller.command_rad()));
        }
        break;
      default:
        break;
    }
    const bool unpowered = controller.unpowered();
    const auto writes_before = bus.writes;
    const ss::TickReport r = controller.tick();
    FUZZ_CHECK(!unpowered || (bus.writes == writes_before && !r.wrote),
               "tick %zu: a command was written in an unpowered hold", n);
    if (r.wrote && r.state == ss::ControllerState::moving) {
      if (have_previous && r.plan_tick == previous_tick + 1) {
        for (std::size_t i = 0; i < 3; ++i) {
          const double v = std::abs(r.command_rad[i] - previous[i]) / p.period_s();
          FUZZ_CHECK(v <= rig.joints[i].max_speed_rad_s * (1.0 + 1e-9),
                     "tick %zu: joint %zu commanded at %.17g rad/s", n, i + 1, v);
        }
      }
      previous = r.command_rad;
      have_previous = true;
      previous_tick = r.plan_tick;
    } else {
      have_previous = false;
    }
  }
  return 0;
}
