// The control tick: executes a plan on the servos, one sample per tick,
// with the safety checks that no command may skip.
//
// Execution context: tick(), load_plan(), request_stop() and the accessors
// are real-time safe (noexcept, no allocation, no locks); they are meant to
// be called from one thread, the loop's. start() and acknowledge_stop() are
// setup-time calls made between ticks from the same thread.
//
// Safety, always on: every command passes the joint limits and the servo
// unit limits and must be finite before it reaches ServoBus::write_targets;
// a command that fails latches a fault and nothing is written. The e-stop
// (request_stop(), or the optional DigitalInput) latches and freezes motion
// within one tick: the command is held where it was; it needs an explicit
// acknowledge_stop(), after which the command is seeded from where the rig
// is (measured where the bus can tell) so nothing jumps, and the plan is
// dropped.
//
// The unpowered hold: when the servo power is cut (hold_unpowered(), from
// the session that switches the power-enable line), the tick writes
// nothing to the bus: unpowered servos cannot follow a command, and a bus
// that checks its link on a write (a Dynamixel's periodic health check, a
// read that gets no answer from unpowered servos) would time out inside
// the tick and latch a fault. Nothing is loaded or streamed meanwhile.
// Only start() (after the power is back, the bus re-activated holding the
// pose measured then) resumes writing; acknowledge_stop() during an
// unpowered hold clears the latch but lands Inactive for that reason.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"

namespace swingspin {

enum class ControllerState : std::uint8_t { inactive, idle, moving, stopped, fault };
std::string_view to_string(ControllerState state) noexcept;

/// Why the controller latched a fault (stable numbers).
enum class ControlFault : std::uint8_t {
  none = 0,
  non_finite_command = 1,
  joint_limit = 2,
  servo_limit = 3,
  bus_write_failed = 4,
  plan_mismatch = 5,  ///< a plan that does not start where the command is
};
std::string_view to_string(ControlFault fault) noexcept;

struct TickReport {
  ControllerState state = ControllerState::inactive;
  JointAngles command_rad{};
  ServoBus::Units command_units{};
  PlanPhase phase = PlanPhase::hold;
  std::size_t plan_tick = 0;
  bool wrote = false;
  bool unpowered = false;  ///< an unpowered hold: nothing was written
};

class Controller {
 public:
  /// `rig` and `bus` (and `estop`, when given) must outlive the controller.
  Controller(const RigDescription& rig, ServoBus& bus, DigitalInput* estop = nullptr) noexcept;

  /// Activates the bus holding `measured_rad` (where the rig is now).
  /// out_of_range if outside the limits. When the bus does not activate:
  /// io when its link is lost, else device, the message carrying the bus's
  /// state, fault and last error (ServoBus::status()).
  Status start(const JointAngles& measured_rad);

  /// Runs `plan` from the next tick; the plan must start at the current
  /// command (within 1e-6 rad per joint) and outlive its execution. False
  /// (and a latched plan_mismatch fault) otherwise, or when not idle.
  bool load_plan(const Plan* plan) noexcept;

  /// Streams a command (the mirror's tracking law): while idle (no plan
  /// running, no stop, no fault) the next tick writes `angles_rad`, after
  /// the same checks as every command (finite, joint and servo limits: one
  /// that fails latches the fault there). The caller keeps the command
  /// within the joints' speed and acceleration limits (core/tracking.hpp).
  /// False, nothing changed, in any other state. Real-time safe.
  bool stream_command(const JointAngles& angles_rad) noexcept;
  /// One control period. Real-time safe.
  TickReport tick() noexcept;

  /// Latches the e-stop (from any cause). Real-time safe.
  void request_stop() noexcept { stop_latched_ = true; }
  /// Clears a latched stop (not while the e-stop input is still asserted)
  /// and a latched fault; the command is reseeded from the measured
  /// position. False when the input is still asserted. During an unpowered
  /// hold it lands Inactive (start() again once the servos are powered).
  bool acknowledge_stop() noexcept;

  /// The servo power was cut: from the next tick on, hold without writing
  /// to the bus (no command, hence none of the bus's checks folded into
  /// its writes) until start(). A running plan or streamed command stops
  /// there (the state becomes stopped unless it is a fault or inactive).
  /// Real-time safe.
  void hold_unpowered() noexcept;
  [[nodiscard]] bool unpowered() const noexcept { return unpowered_; }

  [[nodiscard]] ControllerState state() const noexcept { return state_; }
  [[nodiscard]] ControlFault fault() const noexcept { return fault_; }
  [[nodiscard]] const JointAngles& command_rad() const noexcept { return command_; }
  [[nodiscard]] bool plan_done() const noexcept { return plan_ == nullptr; }

  /// Joint angles -> servo units, checked (finite, joint limits, servo
  /// limits). Real-time safe.
  [[nodiscard]] std::optional<ServoBus::Units> to_units(const JointAngles& angles_rad,
                                                        ControlFault* why) const noexcept;
  /// Servo units -> joint angles through the rig's mapping.
  [[nodiscard]] JointAngles to_angles(const ServoBus::Units& units) const noexcept;

 private:
  void latch_fault(ControlFault f) noexcept;
  const RigDescription& rig_;
  ServoBus& bus_;
  DigitalInput* estop_;
  const Plan* plan_ = nullptr;
  std::size_t plan_tick_ = 0;
  JointAngles command_{};
  ControllerState state_ = ControllerState::inactive;
  ControlFault fault_ = ControlFault::none;
  bool stop_latched_ = false;
  bool unpowered_ = false;
};

}  // namespace swingspin
