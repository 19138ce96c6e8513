#include "swingspin/core/controller.hpp"

#include <algorithm>
#include <cmath>

namespace swingspin {

std::string_view to_string(ControllerState state) noexcept {
  switch (state) {
    case ControllerState::inactive:
      return "inactive";
    case ControllerState::idle:
      return "idle";
    case ControllerState::moving:
      return "moving";
    case ControllerState::stopped:
      return "stopped";
    case ControllerState::fault:
      return "fault";
  }
  return "unknown";
}

std::string_view to_string(ControlFault fault) noexcept {
  switch (fault) {
    case ControlFault::none:
      return "none";
    case ControlFault::non_finite_command:
      return "non_finite_command";
    case ControlFault::joint_limit:
      return "joint_limit";
    case ControlFault::servo_limit:
      return "servo_limit";
    case ControlFault::bus_write_failed:
      return "bus_write_failed";
    case ControlFault::plan_mismatch:
      return "plan_mismatch";
  }
  return "unknown";
}

Controller::Controller(const RigDescription& rig, ServoBus& bus, DigitalInput* estop) noexcept
    : rig_(rig), bus_(bus), estop_(estop) {}

std::optional<ServoBus::Units> Controller::to_units(const JointAngles& angles_rad,
                                                    ControlFault* why) const noexcept {
  ServoBus::Units units{};
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig_.joints[i];
    const double a = angles_rad[i];
    if (!std::isfinite(a)) {
      *why = ControlFault::non_finite_command;
      return std::nullopt;
    }
    if (a < j.min_rad - 1e-9 || a > j.max_rad + 1e-9) {
      *why = ControlFault::joint_limit;
      return std::nullopt;
    }
    units[i] = j.servo.to_units(a);
    // A joint limit that maps onto the end of the servo range may round a
    // hair past it: within 1e-9 units it is the end (as check_rig allows).
    if (!std::isfinite(units[i]) || units[i] < j.servo.min_units - 1e-9 ||
        units[i] > j.servo.max_units + 1e-9) {
      *why = ControlFault::servo_limit;
      return std::nullopt;
    }
    units[i] = std::clamp(units[i], j.servo.min_units, j.servo.max_units);
  }
  return units;
}

JointAngles Controller::to_angles(const ServoBus::Units& units) const noexcept {
  JointAngles a{};
  for (std::size_t i = 0; i < 3; ++i) {
    a[i] = rig_.joints[i].servo.to_angle_rad(units[i]);
  }
  return a;
}

Status Controller::start(const JointAngles& measured_rad) {
  ControlFault why = ControlFault::none;
  const auto units = to_units(measured_rad, &why);
  if (!units) {
    return Error{ErrorCode::out_of_range,
                 std::string("cannot start: the measured pose fails the checks (") +
                     std::string(to_string(why)) + ")"};
  }
  if (!bus_.activate(*units)) {
    // Why, in the bus's words (setup-time: status() may allocate).
    const DeviceStatus st = bus_.status();
    std::string why_not =
        "cannot start: the servo bus did not activate (" + std::string(to_string(st.state));
    if (st.fault != DeviceFault::none) {
      why_not += ", " + std::string(to_string(st.fault));
    }
    why_not += ")";
    if (!st.last_error.empty()) {
      why_not += ": " + st.last_error;
    }
    return Error{st.state == DeviceState::reconnecting ? ErrorCode::io : ErrorCode::device,
                 why_not};
  }
  command_ = measured_rad;
  plan_ = nullptr;
  state_ = ControllerState::idle;
  fault_ = ControlFault::none;
  stop_latched_ = false;
  unpowered_ = false;
  return {};
}

bool Controller::load_plan(const Plan* plan) noexcept {
  if (plan == nullptr || state_ != ControllerState::idle || stop_latched_ || unpowered_) {
    return false;
  }
  const JointAngles& first = plan->at_tick(0).angles_rad;
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(std::abs(first[i] - command_[i]) <= 1e-6)) {
      latch_fault(ControlFault::plan_mismatch);
      return false;
    }
  }
  plan_ = plan;
  plan_tick_ = 0;
  state_ = ControllerState::moving;
  return true;
}

bool Controller::stream_command(const JointAngles& angles_rad) noexcept {
  if (state_ != ControllerState::idle || stop_latched_ || plan_ != nullptr || unpowered_) {
    return false;
  }
  command_ = angles_rad;
  return true;
}

void Controller::latch_fault(ControlFault f) noexcept {
  fault_ = f;
  state_ = ControllerState::fault;
  plan_ = nullptr;
}

TickReport Controller::tick() noexcept {
  TickReport r;
  if (estop_ != nullptr && estop_->asserted()) {
    stop_latched_ = true;
  }
  if (stop_latched_ && state_ != ControllerState::inactive && state_ != ControllerState::fault) {
    state_ = ControllerState::stopped;
    plan_ = nullptr;
  }
  if (state_ == ControllerState::moving && plan_ != nullptr) {
    ++plan_tick_;
    const PlanSample& s = plan_->at_tick(plan_tick_);
    command_ = s.angles_rad;
    r.phase = s.phase;
    r.plan_tick = plan_tick_;
    if (plan_tick_ + 1 >= plan_->ticks()) {
      plan_ = nullptr;
      state_ = ControllerState::idle;
    }
  }
  r.command_rad = command_;
  r.unpowered = unpowered_;
  // In the unpowered hold nothing reaches the bus.
  if (!unpowered_ && (state_ == ControllerState::idle || state_ == ControllerState::moving ||
                      state_ == ControllerState::stopped)) {
    ControlFault why = ControlFault::none;
    const auto units = to_units(command_, &why);
    if (!units) {
      latch_fault(why);
    } else if (!bus_.write_targets(*units)) {
      latch_fault(ControlFault::bus_write_failed);
    } else {
      r.command_units = *units;
      r.wrote = true;
    }
  }
  r.state = state_;
  return r;
}

bool Controller::acknowledge_stop() noexcept {
  if (estop_ != nullptr && estop_->asserted()) {
    return false;
  }
  // Seed from where the rig is, so that resuming does not jump (not from
  // unpowered servos: they may not answer; start() seeds it then).
  if (auto measured = unpowered_ ? std::nullopt : bus_.read_positions()) {
    const JointAngles a = to_angles(*measured);
    ControlFault why = ControlFault::none;
    if (to_units(a, &why)) {
      command_ = a;
    }
  }
  stop_latched_ = false;
  plan_ = nullptr;
  fault_ = ControlFault::none;
  state_ = bus_.state() == DeviceState::active && !unpowered_ ? ControllerState::idle
                                                              : ControllerState::inactive;
  return true;
}

void Controller::hold_unpowered() noexcept {
  unpowered_ = true;
  plan_ = nullptr;
  if (state_ == ControllerState::idle || state_ == ControllerState::moving) {
    state_ = ControllerState::stopped;
    stop_latched_ = true;
  }
}

}  // namespace swingspin
