#include "swingspin/sim/sim_servo_bus.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace swingspin::sim {
namespace {

// Times within this fraction of a substep of a grid point count as on it,
// so that a loop whose ticks are whole substeps is not put off by rounding.
constexpr double kGridSnap = 1e-6;

// Commands this close outside a servo range count as at its end (the
// tolerance of check_rig), so a joint limit that maps onto the end of the
// range is not lost to rounding.
constexpr double kRangeTolerance = 1e-9;

std::string joint_label(const RigDescription& rig, std::size_t i) {
  return "joint " + std::to_string(i + 1) + " (" + rig.joints[i].name + ")";
}

Error config_error(ErrorCode code, const std::string& what) {
  return Error{code, "simulated servo bus: " + what};
}

// The fraction of the remaining error that the lag closes in duration_s.
double lag_alpha(double duration_s, double tau_s) noexcept {
  if (!(duration_s > 0.0)) {
    return 0.0;
  }
  if (tau_s <= 0.0) {
    return 1.0;
  }
  return -std::expm1(-duration_s / tau_s);
}

double move_servo(double from, double target, double alpha, double limit,
                  double deadband) noexcept {
  const double error = target - from;
  if (std::abs(error) <= deadband) {
    return from;
  }
  return from + std::clamp(error * alpha, -limit, limit);
}

void clamp_to_range(const RigDescription& rig, ServoBus::Units& units) noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    units[i] = std::clamp(units[i], rig.joints[i].servo.min_units, rig.joints[i].servo.max_units);
  }
}

}  // namespace

ServoDynamics default_dynamics(BusKind bus) noexcept {
  switch (bus) {
    case BusKind::dynamixel:
      return ServoDynamics{1.0, 0.010, 1.0};
    case BusKind::bridge_pwm:
    case BusKind::maestro:
      break;
  }
  return ServoDynamics{1.0, 0.020, 5.0};
}

SimServoBusConfig default_bus_config(const RigDescription& rig) noexcept {
  SimServoBusConfig config;
  for (std::size_t i = 0; i < 3; ++i) {
    config.servos[i] = default_dynamics(rig.joints[i].servo.bus);
  }
  return config;
}

Result<std::unique_ptr<SimServoBus>> SimServoBus::create(const RigDescription& rig,
                                                         const Clock& clock,
                                                         const SimServoBusConfig& config) {
  if (Status rig_ok = check_rig(rig); !rig_ok) {
    return rig_ok.error();
  }
  if (!std::isfinite(config.substep_s) || !(config.substep_s > 0.0) || config.substep_s > 0.01) {
    return config_error(ErrorCode::out_of_range, "substep_s must lie in (0, 0.01] s, got " +
                                                     std::to_string(config.substep_s));
  }
  if (!std::isfinite(config.history_s) || config.history_s < 0.0 || config.history_s > 10.0) {
    return config_error(ErrorCode::out_of_range,
                        "history_s must lie in [0, 10] s, got " + std::to_string(config.history_s));
  }
  Units initial{};
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoDynamics& d = config.servos[i];
    const ServoMapping& servo = rig.joints[i].servo;
    const std::string label = joint_label(rig, i);
    if (!std::isfinite(d.speed_factor) || !std::isfinite(d.lag_time_constant_s) ||
        !std::isfinite(d.deadband_units)) {
      return config_error(ErrorCode::non_finite, label + ": a servo dynamics value is not finite");
    }
    if (!(d.speed_factor > 0.0)) {
      return config_error(ErrorCode::out_of_range, label + ": speed_factor must be positive, got " +
                                                       std::to_string(d.speed_factor));
    }
    if (d.lag_time_constant_s < 0.0) {
      return config_error(ErrorCode::out_of_range,
                          label + ": lag_time_constant_s must not be negative, got " +
                              std::to_string(d.lag_time_constant_s));
    }
    if (d.deadband_units < 0.0 || d.deadband_units >= servo.max_units - servo.min_units) {
      return config_error(ErrorCode::out_of_range,
                          label + ": deadband_units must lie in [0, servo range), got " +
                              std::to_string(d.deadband_units));
    }
    initial[i] = config.initial_units ? (*config.initial_units)[i] : servo.to_units(0.0);
    if (!std::isfinite(initial[i])) {
      return config_error(ErrorCode::non_finite, label + ": initial_units is not finite");
    }
    if (initial[i] < servo.min_units - kRangeTolerance ||
        initial[i] > servo.max_units + kRangeTolerance) {
      return config_error(ErrorCode::out_of_range,
                          label + ": initial_units " + std::to_string(initial[i]) +
                              " lies outside the servo range " + std::to_string(servo.min_units) +
                              ".." + std::to_string(servo.max_units));
    }
  }
  clamp_to_range(rig, initial);
  // The constructor is private: make_unique cannot reach it.
  return std::unique_ptr<SimServoBus>(new SimServoBus(rig, clock, config, initial));
}

SimServoBus::SimServoBus(const RigDescription& rig, const Clock& clock,
                         const SimServoBusConfig& config, const Units& initial_units)
    : rig_(rig),
      clock_(clock),
      config_(config),
      t0_s_(clock.now_s()),
      substep_s_(config.substep_s),
      feedback_(std::all_of(rig.joints.begin(), rig.joints.end(),
                            [](const JointSpec& j) { return j.servo.bus == BusKind::dynamixel; })),
      position_units_(initial_units),
      current_{initial_units, false},
      pending_{initial_units, false} {
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig_.joints[i];
    const ServoDynamics& d = config_.servos[i];
    rated_speed_units_s_[i] = j.max_speed_rad_s * d.speed_factor * j.servo.units_per_rad;
    full_step_alpha_[i] = lag_alpha(substep_s_, d.lag_time_constant_s);
    full_step_limit_units_[i] = rated_speed_units_s_[i] * substep_s_;
  }
  const auto entries = static_cast<std::size_t>(std::ceil(config_.history_s / substep_s_)) + 2;
  history_.assign(entries, HistoryEntry{initial_units, current_});
}

std::int64_t SimServoBus::index_floor(double t_s) const noexcept {
  const double r = (t_s - t0_s_) / substep_s_;
  if (!(r > 0.0)) {
    return 0;
  }
  return static_cast<std::int64_t>(std::floor(r + kGridSnap));
}

double SimServoBus::grid_time_s(std::int64_t index) const noexcept {
  return t0_s_ + static_cast<double>(index) * substep_s_;
}

SimServoBus::Input SimServoBus::input_for_step(std::int64_t index) const noexcept {
  return has_pending_ && pending_index_ <= index ? pending_ : current_;
}

SimServoBus::Units SimServoBus::step(const Units& from, const Input& input,
                                     double duration_s) const noexcept {
  if (!input.driving) {
    return from;
  }
  Units to{};
  for (std::size_t i = 0; i < 3; ++i) {
    to[i] = move_servo(from[i], input.target_units[i],
                       lag_alpha(duration_s, config_.servos[i].lag_time_constant_s),
                       rated_speed_units_s_[i] * duration_s, config_.servos[i].deadband_units);
  }
  return to;
}

SimServoBus::Units SimServoBus::full_step(const Units& from, const Input& input) const noexcept {
  if (!input.driving) {
    return from;
  }
  Units to{};
  for (std::size_t i = 0; i < 3; ++i) {
    to[i] = move_servo(from[i], input.target_units[i], full_step_alpha_[i],
                       full_step_limit_units_[i], config_.servos[i].deadband_units);
  }
  return to;
}

void SimServoBus::record(std::int64_t index, const Units& position,
                         const Input& input) const noexcept {
  const auto n = static_cast<std::int64_t>(history_.size());
  history_[static_cast<std::size_t>(index % n)] = HistoryEntry{position, input};
}

void SimServoBus::sync_to(double t_s) const noexcept {
  const std::int64_t target = index_floor(t_s);
  while (index_ < target) {
    if (has_pending_ && pending_index_ <= index_) {
      current_ = pending_;
      has_pending_ = false;
    }
    const Units next = full_step(position_units_, current_);
    record(index_, position_units_, current_);
    const bool at_rest = next == position_units_;
    position_units_ = next;
    ++index_;
    if (at_rest && !has_pending_) {
      // Nothing changes until the next command: skip to the target, keeping
      // the history that a look back can still reach.
      const auto n = static_cast<std::int64_t>(history_.size());
      for (std::int64_t k = std::max(index_, target - n); k < target; ++k) {
        record(k, position_units_, current_);
      }
      index_ = target;
    }
  }
}

void SimServoBus::sync() const noexcept {
  sync_to(clock_.now_s());
}

SimServoBus::Units SimServoBus::actual_units() const noexcept {
  return actual_units_at(clock_.now_s());
}

SimServoBus::Units SimServoBus::actual_units_at(double t_s) const noexcept {
  const double now_s = clock_.now_s();
  sync_to(now_s);
  double t = std::isnan(t_s) ? now_s : std::min(t_s, now_s);
  std::int64_t k = index_floor(t);
  if (k >= index_) {
    const double d = std::clamp(t - grid_time_s(index_), 0.0, substep_s_);
    return step(position_units_, input_for_step(index_), d);
  }
  const std::int64_t oldest =
      std::max<std::int64_t>(0, index_ - static_cast<std::int64_t>(history_.size()));
  if (k < oldest) {
    k = oldest;
    t = grid_time_s(k);
  }
  const HistoryEntry& e =
      history_[static_cast<std::size_t>(k % static_cast<std::int64_t>(history_.size()))];
  const double d = std::clamp(t - grid_time_s(k), 0.0, substep_s_);
  return step(e.position_units, e.input, d);
}

void SimServoBus::apply(const Input& input) noexcept {
  const double now_s = clock_.now_s();
  sync_to(now_s);
  const double r = (now_s - t0_s_) / substep_s_;
  const auto boundary = static_cast<std::int64_t>(std::ceil(r - kGridSnap));
  if (boundary <= index_) {
    current_ = input;
    has_pending_ = false;
  } else {
    pending_ = input;
    pending_index_ = boundary;
    has_pending_ = true;
  }
}

const SimServoBus::Input& SimServoBus::latest_input() const noexcept {
  return has_pending_ ? pending_ : current_;
}

bool SimServoBus::within_range(const Units& units) const noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoMapping& servo = rig_.joints[i].servo;
    // Written so that NaN fails.
    if (!(std::isfinite(units[i]) && units[i] >= servo.min_units - kRangeTolerance &&
          units[i] <= servo.max_units + kRangeTolerance)) {
      return false;
    }
  }
  return true;
}

bool SimServoBus::activate(const Units& hold_units) noexcept {
  if (state_ == DeviceState::fault || !within_range(hold_units)) {
    return false;
  }
  state_ = DeviceState::active;
  has_command_ = true;
  Input input{hold_units, true};
  clamp_to_range(rig_, input.target_units);
  apply(input);
  return true;
}

void SimServoBus::deactivate() noexcept {
  if (state_ != DeviceState::active) {
    return;
  }
  state_ = DeviceState::inactive;
  apply(Input{latest_input().target_units, false});
}

bool SimServoBus::write_targets(const Units& units) noexcept {
  if (state_ != DeviceState::active || !within_range(units)) {
    ++rejected_writes_;
    return false;
  }
  ++accepted_writes_;
  Input input{units, true};
  clamp_to_range(rig_, input.target_units);
  apply(input);
  return true;
}

std::optional<SimServoBus::Units> SimServoBus::read_positions() noexcept {
  if (state_ == DeviceState::fault) {
    return std::nullopt;
  }
  if (!feedback_) {
    return commanded_units();
  }
  Units units = actual_units();
  for (double& u : units) {
    u = std::round(u);
  }
  return units;
}

bool SimServoBus::has_position_feedback() const noexcept {
  return feedback_;
}

std::optional<SimServoBus::Units> SimServoBus::commanded_units() const noexcept {
  if (!has_command_) {
    return std::nullopt;
  }
  return latest_input().target_units;
}

bool SimServoBus::inject_fault(DeviceFault fault) noexcept {
  if (fault == DeviceFault::none) {
    return false;
  }
  state_ = DeviceState::fault;
  fault_ = fault;
  apply(Input{latest_input().target_units, false});
  return true;
}

Status SimServoBus::clear_fault() noexcept {
  if (state_ == DeviceState::fault) {
    state_ = DeviceState::inactive;
    fault_ = DeviceFault::none;
  }
  return {};
}

Status SimServoBus::reconnect() {
  if (state_ == DeviceState::active) {
    return Error{ErrorCode::invalid_state,
                 "simulated servo bus: reconnect while Active; deactivate first"};
  }
  return clear_fault();
}

DeviceStatus SimServoBus::status() const {
  DeviceStatus st;
  st.name = "simulated servo bus";
  st.state = state_;
  st.fault = fault_;
  st.counters.transactions = accepted_writes_ + rejected_writes_;
  if (fault_ != DeviceFault::none) {
    st.last_error = "fault injected: " + std::string(to_string(fault_));
  }
  return st;
}

}  // namespace swingspin::sim
