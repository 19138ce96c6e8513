// A session on a rig: the controller, the fixed-rate loop and the device
// backend, with moves planned and executed one after another. The backend
// is the in-process simulated rig (open_simulated), or hardware behind the
// same seams (open_hardware: a servo driver, and optionally the e-stop
// input and the servo power-enable output), where the simulated devices on
// pseudo-terminals count as hardware: the real drivers talk to them.
// backend.hpp opens one from a rig file and the command line's choice.
//
// Two ways to move. move_to() / move_joints() plan, run the plan to its end
// and wait for the servos to settle (the commands `drive` and `demo`).
// start_move() plans and loads a move and returns at once; the caller then
// runs the loop a few ticks at a time (tick()) and does its own work in
// between (the simulated rig's sample source reads its sensors after every
// tick), until move_done().
//
// Threading: single-threaded (the loop ticks on the caller's thread).
// Setup and planning allocate; the tick (tick(), and the ticks inside
// move_to() and hold()) calls only real-time-safe code (Controller::tick,
// the bus's write, the e-stop and power-enable lines): no allocation, no
// lock, no exception. Progress is reported between bursts of ticks,
// outside the tick.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::rig {

/// The devices of a hardware session (see open_hardware).
struct HardwareParts {
  std::unique_ptr<ServoBus> bus;        ///< required: the servo driver, opened (Inactive)
  std::unique_ptr<DigitalInput> estop;  ///< optional: latches the stop when asserted
  /// optional: servo power, off on stop and fault, on again by recover()
  std::unique_ptr<DigitalOutput> power;
  std::string description;  ///< for the user: "Maestro on /dev/ttyACM0"
  /// optional: the session's clock instead of the system clock (a test's
  /// simulated time, shared with a fake bus); must outlive the session
  Clock* clock = nullptr;
};

struct SessionOptions {
  double rate_hz = 100.0;  ///< loop rate (hobby servos: 100 Hz; up to 1000)
  bool realtime = false;   ///< pace the simulated rig to the wall clock
  double settle_timeout_s = 1.0;
  /// How often move_to calls its progress callback, per second of rig
  /// time (between bursts of ticks; at most once a tick).
  double progress_hz = 20.0;
  /// Hardware with a power-enable line: how long recover() waits after it
  /// powers the servos again, before it reads or commands them (they boot:
  /// a Dynamixel answers nothing meanwhile). An assumed figure, not a
  /// datasheet value: set it to the servos' own boot time.
  double power_on_settle_s = 0.5;
  /// Hardware (`drive --resume`): a servo bus that opens with a latched
  /// fault or a lost link (the stop of an earlier run, or of the device
  /// itself) is acknowledged at open: recovered through its lifecycle face
  /// (ServoBus::recover: clear_fault, or reconnect), then read, and the
  /// controller starts from the pose measured then. Without it such a bus
  /// refuses the session (invalid_state, naming the fault), nothing moved.
  bool acknowledge_latched = false;
  sim::SimConfig sim;
};

struct MoveProgress {
  double fraction = 0.0;  ///< of the plan's duration
  PlanPhase phase = PlanPhase::hold;
  Rotation q_thorax_humerus = Rotation::identity();  ///< where the rig is
};

struct MoveResult {
  Rotation target = Rotation::identity();
  Rotation reached = Rotation::identity();  ///< measured on the rig after settling
  double error_rad = 0.0;
  double plan_duration_s = 0.0;
  double time_taken_s = 0.0;  ///< rig time from start to settled
  SwingSpin swing_spin;       ///< of the planned rotation, relative to the long axis
  /// Measured on the rig: position differences over the time between the
  /// readings (the middle of each reading's bracket, below).
  JointAngles peak_speed_rad_s{};
  /// The plan's own peak speeds (what was commanded), beside the measured
  /// ones: over a port, measured speeds include the servos' own response.
  JointAngles commanded_peak_speed_rad_s{};
  /// The least speed the readings prove, per joint: each reading is
  /// bracketed by the clock just before the request and just after the
  /// reply (the device sampled its position in between; in process the
  /// simulated clock is the device's own, exact), so between two readings
  /// a joint moved at least (|difference| - one position unit) over (the
  /// later reply - the earlier request). Timing jitter and the position's
  /// resolution cannot raise it; only motion can. 0 without feedback.
  JointAngles proven_speed_rad_s{};
  /// Set when a joint's proven speed exceeds its limit (max_speed_deg_s):
  /// a real overspeed, a fault, in plain words. Empty otherwise.
  std::string overspeed;
  JointAngles final_angles_rad{};
};

class RigSession {
 public:
  static Result<std::unique_ptr<RigSession>> open_simulated(const RigDescription& rig,
                                                            const SessionOptions& options);
  /// A session on hardware: the loop runs on the system clock (real time,
  /// SCHED_FIFO when permitted). The bus must be Inactive and readable;
  /// the controller starts from its measured position (the last command
  /// for a bus without feedback, which must then be given as
  /// `assumed_start_rad`: where the servos are believed to stand; nullopt
  /// means the bus's own reading). Power is switched on before activation.
  static Result<std::unique_ptr<RigSession>> open_hardware(
      const RigDescription& rig, const SessionOptions& options, HardwareParts parts,
      const std::optional<JointAngles>& assumed_start_rad = std::nullopt);

  /// Plans from where the rig is commanded and runs the plan to the end,
  /// then waits for the servos to settle. The plan is checked completely
  /// before anything moves: on error nothing has moved.
  Result<MoveResult> move_to(const Rotation& target, PlanMode mode,
                             const std::function<void(const MoveProgress&)>& progress = {});
  /// Runs `plan`, made beforehand (rig::plan_lesson), to its end and waits
  /// for the servos to settle, as move_to. Refused, with nothing moved,
  /// when the controller's command is not where the plan starts (within
  /// 1e-6 rad a joint): the rig was moved since it was planned.
  Result<MoveResult> run_plan(const Plan& plan,
                              const std::function<void(const MoveProgress&)>& progress = {});
  /// The largest orientation error (rad) a settled move may end with: the
  /// sum over the joints of the deadband settled() allows (the sim's own,
  /// or 2 units on hardware with feedback), in joint terms, and 1e-6 rad
  /// more for rounding. Hobby servos report no position: there the
  /// reached pose is the command, within the same bound.
  [[nodiscard]] double settle_tolerance_rad() const noexcept;
  /// After a stop or a fault, in plain words: what happened (Ctrl-C, the
  /// e-stop, a lost link to the controller, a device fault), that the arm
  /// holds where it was, and how to go on; the controller's and the bus's
  /// own names of it in parentheses.
  [[nodiscard]] std::string halt_text() const;
  /// The deadband settled() allows joint `joint` (0..2; rad, joint terms).
  [[nodiscard]] double deadband_rad(std::size_t joint) const noexcept;
  /// Moves the joints straight (in joint space) to exactly `target_rad`,
  /// within the limits (for jogging one joint).
  Result<MoveResult> move_joints(const JointAngles& target_rad,
                                 const std::function<void(const MoveProgress&)>& progress = {});
  /// Holds the pose for `seconds` of rig time (none for NaN, infinite or
  /// negative times). Ends within a tick of a stop signal, or of a stop or
  /// fault that latches meanwhile.
  void hold(double seconds);

  /// Plans a move from where the rig is commanded to `target` (checked
  /// completely, as move_to) and loads it into the controller; it runs as
  /// the loop ticks (tick()). Refused, with nothing changed, while a move
  /// is running (out_of_range "still moving"), after a stop or a fault, or
  /// when the controller refuses the plan. Setup-time (plans, allocates).
  Status start_move(const Rotation& target, PlanMode mode);
  /// Plans a straight joint-space move to exactly `target_rad` (as
  /// move_joints), no joint faster than `max_speed_rad_s` (nor the margin
  /// below its own limit that every plan keeps), and loads it, returning at once; refused as
  /// start_move is. For jogging: the caller ticks and reads its keys meanwhile. Setup-time (plans,
  /// allocates). Defined in session_jog.cpp.
  Status start_joint_move(const JointAngles& target_rad, double max_speed_rad_s);
  /// Runs at most `n` ticks of the loop: rig time moves on a period a tick
  /// (the simulated clock, or the wall clock on hardware). Real-time safe
  /// inside; the Ctrl-C flag (install_stop_signals) latches the stop and
  /// ends the ticks after that one, as does a stop or fault that latches
  /// during them.
  void tick(std::size_t n = 1);
  /// No move is running (the last one ended, stopped or faulted).
  [[nodiscard]] bool move_done() const noexcept { return controller_->plan_done(); }
  /// The move loaded last (start_move, move_to, move_joints); null before.
  [[nodiscard]] const Plan* plan() const noexcept { return plan_ ? &*plan_ : nullptr; }
  /// Where the controller commands the arm (forward kinematics of the
  /// command): the start of the next move.
  [[nodiscard]] Rotation commanded_orientation() const noexcept;
  /// The in-process simulated rig (its model, clock and sensors); null on
  /// hardware.
  [[nodiscard]] sim::SimRig* simulated_rig() noexcept { return sim_.get(); }

  [[nodiscard]] Rotation measured_orientation() const noexcept;
  [[nodiscard]] JointAngles measured_angles_rad() const noexcept;
  /// Rig time: the simulated clock, or on hardware seconds since open.
  [[nodiscard]] double time_s() const noexcept;
  /// False on hardware whose servos cannot be read back (hobby servos):
  /// the measured pose is then the last command.
  [[nodiscard]] bool measures_position() noexcept { return sim_ || bus().has_position_feedback(); }
  [[nodiscard]] const RigDescription& rig() const noexcept { return rig_; }
  [[nodiscard]] drivers::LoopStats loop_stats() const { return loop_->stats(); }
  [[nodiscard]] const SessionOptions& options() const noexcept { return options_; }
  /// Wall-clock seconds spent in moves (planning included) and holds, for
  /// the speed-up over real time.
  [[nodiscard]] double wall_s() const noexcept { return wall_s_; }
  /// True when the loop sleeps to the wall clock (hardware, or a simulated
  /// rig with SessionOptions::realtime): only then do the loop's wake-up
  /// latencies mean anything.
  [[nodiscard]] bool paced() const noexcept { return pacing_ != nullptr; }
  [[nodiscard]] Controller& controller() noexcept { return *controller_; }
  /// True on hardware (or simulated devices on the wire); false in process.
  [[nodiscard]] bool is_hardware() const noexcept { return sim_ == nullptr; }
  /// The servo bus in use.
  [[nodiscard]] ServoBus& bus() noexcept;
  /// What the backend is, for the user ("simulated rig (in process)",
  /// "Maestro on /dev/ttyACM0").
  [[nodiscard]] const std::string& backend_description() const noexcept { return description_; }
  /// Hardware after a lost link or a device fault: re-opens the link or
  /// clears the device's fault; the bus lands Inactive (never straight
  /// back to Active) and the controller's latch stays until recover().
  /// The servo power comes on for it (a Dynamixel answers only when
  /// powered), except while the e-stop input is asserted, a stop signal
  /// came or the controller is stopped. Setup-time (between moves). Ok
  /// when there is nothing to do.
  Status reconnect_devices();
  /// After a stop or a fault (the explicit acknowledge): refused, with
  /// nothing changed, while the e-stop input is asserted or a stop signal
  /// came (install_stop_signals). Otherwise clears the latch; then, when
  /// the servo power was cut (the tick cuts it on a stop or a fault), the
  /// link was lost or the bus faulted: the bus is taken down, the power
  /// comes back on, the bus is re-opened as above if need be, and the
  /// controller restarts from the position measured with the power on
  /// (the bus re-activated holding it). Setup-time (between moves).
  Status recover();
  /// What opening acknowledged (SessionOptions::acknowledge_latched), in
  /// plain words ("the Dynamixel bus on PORT had latched a fault
  /// (device_error): ..."); empty when nothing was latched.
  [[nodiscard]] const std::string& acknowledged_at_open() const noexcept {
    return acknowledged_at_open_;
  }
  /// What the real-time set-up did (only tried when pacing to the wall
  /// clock; a simulated clock needs no priority).
  [[nodiscard]] const std::string& realtime_report() const noexcept { return realtime_.report; }

  /// The host's e-stop: Ctrl-C (SIGINT) or SIGTERM latch the controller's
  /// stop at the next tick (the handler only stores to an atomic flag).
  static void install_stop_signals();
  /// Whether SIGINT or SIGTERM came since install_stop_signals().
  [[nodiscard]] static bool stop_requested() noexcept;

 private:
  RigSession(const RigDescription& rig, const SessionOptions& options)
      : rig_(rig), options_(options) {}
  bool settled() noexcept;
  /// Whether the servo power may come on: no e-stop asserted, no stop
  /// signal, no latched stop showing.
  bool may_power() noexcept;
  void set_power(bool on) noexcept;
  Status start_controller(const JointAngles& start_rad);
  /// At open: a bus in Fault or Reconnecting refuses the session, or is
  /// recovered with SessionOptions::acknowledge_latched.
  Status acknowledge_latched_at_open();
  /// Loads `plan` (kept in plan_: the controller holds a pointer to it).
  Status load(Plan plan);
  Result<MoveResult> execute(const Rotation& target,
                             const std::function<void(const MoveProgress&)>& progress);
  Result<MoveResult> move_to_timed(const Rotation& target, PlanMode mode,
                                   const std::function<void(const MoveProgress&)>& progress);
  void run_ticks(std::size_t n);
  /// MoveResult::overspeed for these proven speeds.
  [[nodiscard]] std::string overspeed_text(const JointAngles& proven_rad_s) const;

  RigDescription rig_;
  SessionOptions options_;
  std::unique_ptr<sim::SimRig> sim_;  ///< the in-process backend, or null
  HardwareParts hw_;                  ///< the hardware backend (bus null in process)
  std::unique_ptr<Clock> pacing_;     ///< the loop's clock when it is not the sim's
  std::string description_;
  double hobby_settle_s_ = 0.3;
  double t_open_s_ = 0.0;  ///< hardware: the system clock when the session opened
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<drivers::RtLoop> loop_;
  /// The plan the controller runs or ran last; replaced only while the
  /// controller holds none (it is not moving).
  std::optional<Plan> plan_;
  double wall_s_ = 0.0;
  /// The tick (or a failed start) switched the servo power off and it has
  /// not been switched on since: the bus must be re-activated after power.
  bool power_cut_ = false;
  std::string acknowledged_at_open_;
  drivers::RealtimeSetup realtime_;
};

}  // namespace swingspin::rig
