#include "swingspin/rig/session.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/kinematics.hpp"

namespace swingspin::rig {
namespace {

std::atomic<bool> g_stop_requested{false};  // NOLINT: set by the signal handler

extern "C" void on_stop_signal(int /*signal*/) {
  g_stop_requested.store(true);
}

/// The longest piece a hold() runs as one run_ticks (an hour).
constexpr double kHoldChunk_s = 3600.0;

/// The simulated rig's clock, slowed to the wall clock when asked.
class PacedClock final : public Clock {
 public:
  explicit PacedClock(sim::SimClock& sim) : sim_(sim), wall0_(wall_.now_s() - sim.now_s()) {}
  [[nodiscard]] double now_s() const noexcept override { return sim_.now_s(); }
  void sleep_until(double t_s) noexcept override {
    wall_.sleep_until(wall0_ + t_s);
    sim_.sleep_until(t_s);
  }
  /// The wall clock's lateness: how late the paced loop really woke.
  [[nodiscard]] double wake_lateness_s(double deadline_s) const noexcept override {
    return wall_.now_s() - (wall0_ + deadline_s);
  }
  /// Before a run of ticks: a caller that paused for more than a period
  /// (planning, printing, waiting for a page) left the simulated time
  /// behind the wall clock. The loop on the system clock starts a new grid
  /// of deadlines then (RtLoop::run); here the simulated time is taken up
  /// from the wall clock's now, so the pause is neither run as a burst of
  /// late ticks nor counted as lateness. Within a run, lateness counts.
  void resume(double period_s) noexcept {
    const double behind = wall_.now_s() - (wall0_ + sim_.now_s());
    if (behind > period_s) {
      wall0_ += behind;
    }
  }

 private:
  sim::SimClock& sim_;
  drivers::SystemClock wall_;
  double wall0_;
};

/// A clock owned elsewhere (HardwareParts::clock).
class ForwardingClock final : public Clock {
 public:
  explicit ForwardingClock(Clock& inner) : inner_(inner) {}
  [[nodiscard]] double now_s() const noexcept override { return inner_.now_s(); }
  void sleep_until(double t_s) noexcept override { inner_.sleep_until(t_s); }
  [[nodiscard]] double wake_lateness_s(double deadline_s) const noexcept override {
    return inner_.wake_lateness_s(deadline_s);
  }

 private:
  Clock& inner_;
};

}  // namespace

Result<std::unique_ptr<RigSession>> RigSession::open_simulated(const RigDescription& rig,
                                                               const SessionOptions& options) {
  if (!(options.rate_hz >= 1.0 && options.rate_hz <= 1000.0)) {
    return Error{ErrorCode::out_of_range, "the loop rate must be within 1..1000 Hz"};
  }
  std::unique_ptr<RigSession> s(new RigSession(rig, options));
  auto sim = sim::SimRig::create(s->rig_, options.sim);
  if (!sim) {
    return sim.error();
  }
  s->sim_ = std::move(sim).value();
  Clock* clock = &s->sim_->clock();
  if (options.realtime) {
    s->pacing_ = std::make_unique<PacedClock>(s->sim_->clock());
    clock = s->pacing_.get();
    s->realtime_ = drivers::try_realtime(50);
  } else {
    s->realtime_.report = "simulated clock (as fast as it goes): no real-time scheduling needed";
  }
  s->controller_ = std::make_unique<Controller>(s->rig_, s->sim_->bus());
  s->loop_ = std::make_unique<drivers::RtLoop>(*clock, 1.0 / options.rate_hz);
  s->description_ = "simulated rig (in process)";
  if (auto st = s->controller_->start(s->sim_->model().joint_angles_rad()); !st) {
    return st.error();
  }
  return s;
}

Result<std::unique_ptr<RigSession>> RigSession::open_hardware(
    const RigDescription& rig, const SessionOptions& options, HardwareParts parts,
    const std::optional<JointAngles>& assumed_start_rad) {
  if (!(options.rate_hz >= 1.0 && options.rate_hz <= 1000.0)) {
    return Error{ErrorCode::out_of_range, "the loop rate must be within 1..1000 Hz"};
  }
  if (parts.bus == nullptr) {
    return Error{ErrorCode::not_found, "no servo bus was opened"};
  }
  if (parts.estop && parts.estop->asserted()) {
    if (parts.power) {
      parts.power->set(false);
    }
    return Error{ErrorCode::out_of_range,
                 parts.description + ": the e-stop is pressed: release it first (nothing powered)"};
  }
  if (!(options.power_on_settle_s >= 0.0 && options.power_on_settle_s <= 10.0)) {
    return Error{ErrorCode::out_of_range, "power_on_settle_s must lie within 0..10 s"};
  }
  std::unique_ptr<RigSession> s(new RigSession(rig, options));
  s->hw_ = std::move(parts);
  s->description_ = s->hw_.description;
  if (s->hw_.clock != nullptr) {
    s->pacing_ = std::make_unique<ForwardingClock>(*s->hw_.clock);
  } else {
    s->pacing_ = std::make_unique<drivers::SystemClock>();
  }
  s->t_open_s_ = s->pacing_->now_s();
  s->realtime_ = drivers::try_realtime(50);
  s->controller_ = std::make_unique<Controller>(s->rig_, *s->hw_.bus, s->hw_.estop.get());
  s->loop_ = std::make_unique<drivers::RtLoop>(*s->pacing_, 1.0 / options.rate_hz);
  if (auto st = s->acknowledge_latched_at_open(); !st) {
    return st.error();
  }
  JointAngles start{};
  if (assumed_start_rad) {
    start = *assumed_start_rad;
  } else if (auto units = s->hw_.bus->read_positions()) {
    start = s->controller_->to_angles(*units);
  } else {
    return Error{
        ErrorCode::device,
        s->description_ + ": the servos' positions cannot be read, and no start pose was given"};
  }
  if (auto st = s->start_controller(start); !st) {
    return st.error();
  }
  return s;
}

Status RigSession::acknowledge_latched_at_open() {
  const DeviceState state = hw_.bus->state();
  if (state != DeviceState::fault && state != DeviceState::reconnecting) {
    return {};
  }
  const DeviceStatus st = hw_.bus->status();
  std::string what = state == DeviceState::reconnecting
                         ? "had lost its link"
                         : "had latched a fault (" + std::string(to_string(st.fault)) + ")";
  if (!st.last_error.empty()) {
    what += ": " + st.last_error;
  }
  if (!options_.acknowledge_latched) {
    return Error{ErrorCode::invalid_state, description_ + " " + what +
                                               "; it must be acknowledged before anything moves " +
                                               "(nothing moved)"};
  }
  if (auto r = hw_.bus->recover(); !r) {
    return Error{r.error().code, description_ + " " + what + "; acknowledging it failed: " +
                                     r.error().message + " (nothing moved)"};
  }
  acknowledged_at_open_ = description_ + " " + what + "; acknowledged (cleared)";
  return {};
}

void RigSession::set_power(bool on) noexcept {
  if (hw_.power) {
    hw_.power->set(on);
    power_cut_ = !on;
  }
}

bool RigSession::may_power() noexcept {
  return !stop_requested() && (hw_.estop == nullptr || !hw_.estop->asserted()) &&
         controller_->state() != ControllerState::stopped;
}

Status RigSession::start_controller(const JointAngles& start_rad) {
  // Never powered while the e-stop is pressed (at open either).
  if (hw_.estop && hw_.estop->asserted()) {
    return Error{ErrorCode::out_of_range,
                 description_ + ": the e-stop is pressed: release it first (nothing powered)"};
  }
  // Servo power first: powered servos are what the bus activates.
  set_power(true);
  if (auto st = controller_->start(start_rad); !st) {
    set_power(false);
    return Error{st.error().code, description_ + ": " + st.error().message};
  }
  return {};
}

ServoBus& RigSession::bus() noexcept {
  return sim_ ? static_cast<ServoBus&>(sim_->bus()) : *hw_.bus;
}

Status RigSession::reconnect_devices() {
  if (!hw_.bus ||
      (hw_.bus->state() != DeviceState::reconnecting && hw_.bus->state() != DeviceState::fault)) {
    return {};
  }
  if (may_power()) {
    set_power(true);  // a Dynamixel answers only when powered
  }
  // The bus's own lifecycle face: reconnect() after a lost link,
  // clear_fault() in Fault, each landing Inactive (never Active).
  return hw_.bus->recover();
}

Status RigSession::recover() {
  // Nothing is acknowledged, powered or re-opened while a stop is asked for.
  if (stop_requested()) {
    return Error{ErrorCode::out_of_range,
                 "a stop signal (Ctrl-C or SIGTERM) came: the session cannot resume"};
  }
  const Error pressed{ErrorCode::out_of_range, "the e-stop is still pressed: release it first"};
  if (hw_.estop && hw_.estop->asserted()) {
    return pressed;
  }
  if (!sim_ && (power_cut_ || hw_.bus->state() != DeviceState::active)) {
    // The servos were unpowered since the stop or the fault (run_ticks),
    // or the bus is down: the bus goes down (the controller acknowledges
    // into Inactive), the power comes on once the latch is cleared, and
    // the bus is activated again holding where the servos stand, measured
    // with the power on (a Dynamixel comes back from a power cut with its
    // torque off). Nothing is commanded before.
    if (hw_.bus->state() == DeviceState::active) {
      hw_.bus->deactivate();
    }
    // Power first, then wait for the servos to boot: the acknowledge reads
    // where they stand, and an unpowered or booting Dynamixel answers
    // nothing (every read would time out and count towards a fault).
    const bool was_cut = power_cut_ && hw_.power;
    set_power(true);
    if (was_cut && options_.power_on_settle_s > 0.0) {
      pacing_->sleep_until(pacing_->now_s() + options_.power_on_settle_s);
    }
    if (!controller_->acknowledge_stop()) {
      set_power(false);
      return pressed;
    }
    if (auto st = reconnect_devices(); !st) {
      set_power(false);
      return st.error();
    }
    return start_controller(measured_angles_rad());
  }
  // Powered and active all along (or in process): clear the latch.
  if (!controller_->acknowledge_stop()) {
    return pressed;
  }
  if (controller_->state() == ControllerState::inactive) {
    return start_controller(measured_angles_rad());
  }
  return {};
}

Rotation RigSession::measured_orientation() const noexcept {
  if (sim_) {
    return sim_->model().q_thorax_humerus();
  }
  return forward_kinematics(mechanism_of(rig_), measured_angles_rad());
}

JointAngles RigSession::measured_angles_rad() const noexcept {
  if (sim_) {
    return sim_->model().joint_angles_rad();
  }
  // Where the bus can tell (Dynamixel: present position); else the last
  // command (hobby servos have no feedback).
  if (hw_.bus->has_position_feedback()) {
    if (auto units = hw_.bus->read_positions()) {
      return controller_->to_angles(*units);
    }
  }
  return controller_->command_rad();
}

double RigSession::time_s() const noexcept {
  return sim_ ? sim_->clock().now_s() : pacing_->now_s() - t_open_s_;
}

void RigSession::run_ticks(std::size_t n) {
  std::size_t left = n;
  DigitalOutput* power = hw_.power.get();
  const ControllerState at_start = controller_->state();
  if (sim_ && pacing_) {  // a simulated rig paced to the wall clock
    static_cast<PacedClock*>(pacing_.get())->resume(loop_->period_s());
  }
  loop_->run([&]() noexcept {
    const bool stop = g_stop_requested.load(std::memory_order_relaxed);
    if (stop) {
      controller_->request_stop();
    }
    const TickReport r = controller_->tick();
    const bool halted = r.state == ControllerState::stopped || r.state == ControllerState::fault;
    // Servo power off the moment the controller stops or faults (on again
    // only by recover()), and from then on an unpowered hold: nothing is
    // written to the servos, so no check of the bus runs against servos
    // that cannot answer.
    if (power != nullptr && halted) {
      power->set(false);
      power_cut_ = true;
      controller_->hold_unpowered();
    }
    // A stop request, or a stop or fault that latched during these ticks,
    // ends them after this one (a wait of an hour ends within a tick of
    // Ctrl-C); the caller sees the controller's state.
    return !stop && !(halted && r.state != at_start) && --left > 0;
  });
}

double RigSession::deadband_rad(std::size_t joint) const noexcept {
  // The sim's own deadband; on hardware with feedback, 2 units (counts).
  const double deadband_units = sim_ ? sim_->bus().config().servos[joint].deadband_units : 2.0;
  return deadband_units / std::abs(rig_.joints[joint].servo.units_per_rad);
}

double RigSession::settle_tolerance_rad() const noexcept {
  double sum = 1e-6;
  for (std::size_t i = 0; i < 3; ++i) {
    sum += deadband_rad(i);
  }
  return sum;
}

bool RigSession::settled() noexcept {
  if (!sim_ && !hw_.bus->has_position_feedback()) {
    return false;  // no feedback: move_to waits hobby_settle_s_ instead
  }
  const JointAngles actual = measured_angles_rad();
  const JointAngles& cmd = controller_->command_rad();
  for (std::size_t i = 0; i < 3; ++i) {
    // Within the servo's deadband (in joint terms) of the command.
    if (std::abs(actual[i] - cmd[i]) > deadband_rad(i) + 1e-9) {
      return false;
    }
  }
  return true;
}

Result<MoveResult> RigSession::move_to(const Rotation& target, PlanMode mode,
                                       const std::function<void(const MoveProgress&)>& progress) {
  const auto w0 = std::chrono::steady_clock::now();
  auto result = move_to_timed(target, mode, progress);
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return result;
}

Result<MoveResult> RigSession::move_to_timed(
    const Rotation& target, PlanMode mode,
    const std::function<void(const MoveProgress&)>& progress) {
  if (Status st = start_move(target, mode); !st) {
    return st.error();
  }
  return execute(target, progress);
}

Result<MoveResult> RigSession::run_plan(const Plan& plan,
                                        const std::function<void(const MoveProgress&)>& progress) {
  const auto w0 = std::chrono::steady_clock::now();
  Result<MoveResult> result = Error{ErrorCode::out_of_range, "not run"};
  const JointAngles& from = plan.at_tick(0).angles_rad;
  const JointAngles& cmd = controller_->command_rad();
  bool here = true;
  for (std::size_t i = 0; i < 3; ++i) {
    here = here && std::abs(from[i] - cmd[i]) <= 1e-6;
  }
  if (controller_->state() == ControllerState::moving) {
    result = Error{ErrorCode::invalid_state, "still moving: the last move has not ended"};
  } else if (!here) {
    result = Error{ErrorCode::invalid_state,
                   "the rig is not where this move was planned to start (it was moved since "
                   "the lesson was checked): nothing moved"};
  } else if (Status loaded = load(plan); !loaded) {
    result = loaded.error();
  } else {
    result = execute(plan.target(), progress);
  }
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return result;
}

Result<MoveResult> RigSession::move_joints(
    const JointAngles& target_rad, const std::function<void(const MoveProgress&)>& progress) {
  const auto w0 = std::chrono::steady_clock::now();
  PlanOptions po;
  po.period_s = 1.0 / options_.rate_hz;
  auto plan = plan_joint_move(rig_, controller_->command_rad(), target_rad, po);
  Result<MoveResult> result = Error{ErrorCode::out_of_range, "not run"};
  if (!plan) {
    result = plan.error();
  } else {
    const Rotation target = plan->target();
    Status loaded = load(std::move(plan).value());
    result = loaded ? execute(target, progress) : Result<MoveResult>(loaded.error());
  }
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  return result;
}

Status RigSession::start_move(const Rotation& target, PlanMode mode) {
  if (controller_->state() == ControllerState::moving) {
    return Error{ErrorCode::out_of_range, "still moving: the last move has not ended"};
  }
  PlanOptions po;
  po.mode = mode;
  po.period_s = 1.0 / options_.rate_hz;
  auto plan = plan_motion(rig_, controller_->command_rad(), target, po);
  if (!plan) {
    return plan.error();
  }
  return load(std::move(plan).value());
}

Status RigSession::load(Plan plan) {
  if (controller_->state() == ControllerState::stopped) {
    return Error{ErrorCode::out_of_range,
                 "the e-stop is latched: acknowledge it before moving (nothing moved)"};
  }
  if (controller_->state() == ControllerState::inactive) {
    return Error{ErrorCode::out_of_range,
                 "the servos are not active: recover after the stop or fault (nothing moved)"};
  }
  if (controller_->state() == ControllerState::moving) {
    return Error{ErrorCode::out_of_range, "still moving: the last move has not ended"};
  }
  // Not moving: the controller holds no pointer into plan_ now.
  plan_.emplace(std::move(plan));
  if (!controller_->load_plan(&*plan_)) {
    if (controller_->state() == ControllerState::fault) {
      return Error{ErrorCode::io, "before the move started: " + halt_text()};
    }
    return Error{ErrorCode::out_of_range, std::string("the controller refused the plan (") +
                                              std::string(to_string(controller_->fault())) + ")"};
  }
  return {};
}

std::string RigSession::halt_text() const {
  const std::string fault_name(to_string(controller_->fault()));
  const std::string details = sim_ ? "controller: " + fault_name
                                   : "controller: " + fault_name + "; " + description_ + ": " +
                                         std::string(to_string(hw_.bus->state())) + ", " +
                                         std::string(to_string(hw_.bus->fault()));
  const std::string holds = hw_.power ? "the arm holds where it was as far as the unpowered "
                                        "servos let it (their power is cut)"
                                      : "the arm holds where it was";
  const std::string again =
      "run the command again: a new run measures where the arm stands and starts from there";
  if (controller_->state() == ControllerState::stopped) {
    if (stop_requested()) {
      return "stopped by Ctrl-C; " + holds + ". To go on, " + again + " (" + details + ")";
    }
    return "stopped: the e-stop was pressed (the stop latched); " + holds +
           ". To go on, release the e-stop, then " + again + " (" + details + ")";
  }
  if (!sim_ && (hw_.bus->state() == DeviceState::reconnecting ||
                hw_.bus->fault() == DeviceFault::link_lost)) {
    return "lost the link to the " + description_ + "; " + holds +
           ". To go on, check its cable, port and power, then " + again + " (" + details + ")";
  }
  if (!sim_ && hw_.bus->state() == DeviceState::fault) {
    return "the servo controller reported a fault (" + std::string(to_string(hw_.bus->fault())) +
           "); " + holds +
           ". To go on, look at the servos (overload, overheating, a blocked joint) and the "
           "supply, then " +
           again + " (" + details + ")";
  }
  return "the controller stopped on a fault (" + fault_name + "); " + holds + ". To go on, " +
         again + " (" + details + ")";
}

Rotation RigSession::commanded_orientation() const noexcept {
  return forward_kinematics(mechanism_of(rig_), controller_->command_rad());
}

void RigSession::tick(std::size_t n) {
  if (n > 0) {
    run_ticks(n);
  }
}

Result<MoveResult> RigSession::execute(const Rotation& target,
                                       const std::function<void(const MoveProgress&)>& progress) {
  const Plan* plan = &*plan_;
  MoveResult r;
  r.target = target;
  r.plan_duration_s = plan->duration_s();
  r.swing_spin = plan->swing_spin();
  r.commanded_peak_speed_rad_s = plan->peak_speed_rad_s();
  const double t0 = time_s();
  const double dt = 1.0 / options_.rate_hz;
  // Progress progress_hz times a second of rig time, between bursts of ticks.
  const double progress_period_s = 1.0 / std::clamp(options_.progress_hz, 1.0, 1000.0);
  const auto burst = static_cast<std::size_t>(std::max(1.0, std::round(progress_period_s / dt)));
  // Joint speeds from positions read at least kSpeedSpan_s apart. Each
  // reading is bracketed by the clock before the request and after the
  // reply: the nominal speed is over the brackets' middles, the proven
  // one (MoveResult::proven_speed_rad_s) over the widest time the brackets
  // allow, less one position unit, so that neither the arrival times'
  // jitter nor the resolution can make a speed look over its limit.
  constexpr double kSpeedSpan_s = 0.02;
  const bool feedback_speeds = sim_ || hw_.bus->has_position_feedback();
  JointAngles resolution_rad{};
  for (std::size_t i = 0; i < 3; ++i) {
    resolution_rad[i] = sim_ ? 0.0 : 1.0 / std::abs(rig_.joints[i].servo.units_per_rad);
  }
  struct Reading {
    JointAngles angles_rad{};
    double before_s = 0.0;  ///< the clock just before the request
    double after_s = 0.0;   ///< and just after the reply
  };
  const auto read = [this]() -> std::optional<Reading> {
    Reading rd;
    rd.before_s = time_s();
    if (sim_ || !hw_.bus->has_position_feedback()) {
      rd.angles_rad = measured_angles_rad();
    } else if (auto units = hw_.bus->read_positions()) {
      rd.angles_rad = controller_->to_angles(*units);
    } else {
      return std::nullopt;
    }
    rd.after_s = time_s();
    return rd;
  };
  Reading last{measured_angles_rad(), time_s(), time_s()};
  auto track_speed = [&] {
    if (time_s() - last.after_s < kSpeedSpan_s - 1e-9) {
      return;
    }
    const std::optional<Reading> now = read();
    if (!now) {
      return;
    }
    const double mid_dt_s = 0.5 * (now->before_s + now->after_s - last.before_s - last.after_s);
    const double widest_dt_s = now->after_s - last.before_s;
    for (std::size_t i = 0; i < 3; ++i) {
      const double moved = std::abs(now->angles_rad[i] - last.angles_rad[i]);
      if (mid_dt_s > 0.0) {
        r.peak_speed_rad_s[i] = std::max(r.peak_speed_rad_s[i], moved / mid_dt_s);
      }
      if (feedback_speeds && widest_dt_s > 0.0) {
        r.proven_speed_rad_s[i] = std::max(r.proven_speed_rad_s[i],
                                           std::max(0.0, moved - resolution_rad[i]) / widest_dt_s);
      }
    }
    last = *now;
  };
  while (!controller_->plan_done() && controller_->state() == ControllerState::moving) {
    for (std::size_t k = 0; k < burst && !controller_->plan_done(); ++k) {
      run_ticks(1);
      track_speed();
    }
    if (progress) {
      const PlanSample& s =
          plan->at_tick(static_cast<std::size_t>(std::llround((time_s() - t0) / dt)));
      progress(MoveProgress{std::min(1.0, (time_s() - t0) / std::max(dt, r.plan_duration_s)),
                            s.phase, measured_orientation()});
    }
  }
  if (controller_->state() == ControllerState::stopped ||
      controller_->state() == ControllerState::fault) {
    return Error{controller_->fault() == ControlFault::bus_write_failed ? ErrorCode::io
                                                                        : ErrorCode::out_of_range,
                 "during the move: " + halt_text()};
  }
  const bool feedback = sim_ || hw_.bus->has_position_feedback();
  const double deadline = time_s() + (feedback ? options_.settle_timeout_s : hobby_settle_s_);
  while (!settled() && time_s() < deadline) {
    run_ticks(1);
    track_speed();
  }
  r.time_taken_s = time_s() - t0;
  r.overspeed = overspeed_text(r.proven_speed_rad_s);
  r.reached = measured_orientation();
  r.error_rad = r.reached.angular_distance_rad(target);
  r.final_angles_rad = measured_angles_rad();
  return r;
}

std::string RigSession::overspeed_text(const JointAngles& proven_rad_s) const {
  std::string text;
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig_.joints[i];
    if (proven_rad_s[i] > j.max_speed_rad_s * (1.0 + 1e-9)) {
      text += std::string(text.empty() ? "" : "; ") + "joint " + std::to_string(i + 1) + " (" +
              j.name + ") moved at least " +
              std::to_string(static_cast<int>(std::floor(rad_to_deg(proven_rad_s[i])))) +
              " deg/s, over its limit of " +
              std::to_string(static_cast<int>(std::lround(rad_to_deg(j.max_speed_rad_s)))) +
              " deg/s (max_speed_deg_s)";
    }
  }
  if (text.empty()) {
    return text;
  }
  return "overspeed fault: " + text +
         ", although every command kept the limit: the servo did not follow its command (a "
         "slipping horn or coupling, a servo set to a faster profile, a wrong servo.per_deg "
         "in the rig file). Check the model before going on";
}

void RigSession::install_stop_signals() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

bool RigSession::stop_requested() noexcept {
  return g_stop_requested.load(std::memory_order_relaxed);
}

void RigSession::hold(double seconds) {
  // NaN, infinite and negative holds are none. A long hold runs in chunks
  // of at most kHoldChunk_s (tick counts stay small), ending early as
  // run_ticks does: on a stop signal, or a stop or fault that latched.
  if (!(seconds > 0.0) || !std::isfinite(seconds)) {
    return;
  }
  const ControllerState at_start = controller_->state();
  const auto w0 = std::chrono::steady_clock::now();
  while (seconds > 0.0) {
    const double chunk = std::min(seconds, kHoldChunk_s);
    seconds -= chunk;
    const auto n = static_cast<std::size_t>(std::llround(chunk * options_.rate_hz));
    if (n > 0) {
      run_ticks(n);
    }
    const ControllerState now = controller_->state();
    const bool halted = now == ControllerState::stopped || now == ControllerState::fault;
    if (stop_requested() || (halted && now != at_start)) {
      break;
    }
  }
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
}

}  // namespace swingspin::rig
