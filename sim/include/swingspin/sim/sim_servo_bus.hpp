// SimServoBus: the three servos of a rig as a physical model behind the
// ServoBus seam (core/include/swingspin/core/seams.hpp), a full
// implementation of the seam, not a mock.
//
// The servo model, per joint, in servo units (pulse microseconds for hobby
// servos, position counts for Dynamixel):
//  - Deadband: while the command lies within deadband_units of the
//    position, the servo does not move (a command that close to where it
//    stands is ignored, and a move ends once the servo is within the band:
//    it rests at most deadband_units from its command).
//  - First-order lag: outside the band the position p approaches the
//    command c as dp/dt = (c - p) / tau, integrated exactly over each
//    substep (p += (c - p) (1 - exp(-h / tau))), so a small step reaches
//    1 - 1/e = 63.2% of its size after one tau.
//  - Rated speed: no substep moves faster than the joint's max_speed_rad_s
//    (from the rig) times speed_factor, in units (units_per_rad of the
//    joint's mapping). A large step therefore runs at exactly the rated
//    speed until it is within about speed * tau of the command, then
//    settles with the lag.
//  - Pulses or torque off (Inactive, Fault): the servo holds where it is.
//
// Time. The physics runs on a fixed grid of substeps (substep_s, default
// 0.5 ms) from the time the bus was made, up to the clock's now_s(); it is
// brought up to date lazily whenever the bus is accessed, and between grid
// points the position is the exact partial step. A command (write,
// activate, deactivate, fault) takes effect at the first grid point at or
// after the clock's time when it is given (at once when the loop's ticks lie
// on the grid, as with a 10 ms tick and 0.5 ms substeps). So every reading
// depends only on the commands and the times they were given, never on how
// often the bus was read; two runs with the same inputs are identical to the
// bit. Time moves only through the clock.
//
// Feedback. has_position_feedback() is true when every joint is on a
// Dynamixel bus: read_positions() then gives the true positions rounded to
// whole counts (as Present Position does). For hobby servos it is false and
// read_positions() gives the last accepted command (as a pulse driver can),
// nullopt before the first one. While faulted there is no reading.
//
// Lifecycle (docs/ARCHITECTURE.md): starts Inactive; activate() -> Active with the
// command seeded; deactivate() -> Inactive; inject_fault() -> Fault
// (latched: writes fail, the servos go limp and hold) until clear_fault()
// -> Inactive (never straight back to Active).
//
// Threading: single-threaded use (the caller's control thread). Execution
// context: create() is setup-time (allocates the history once); every other
// member is noexcept, allocation-free and lock-free (real-time safe). The
// time a call takes grows with the simulated time since the last access
// (one cheap substep per substep_s, skipped while every servo is at rest).
// Lifetime: the clock must outlive the bus.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"

namespace swingspin::sim {

/// How one simulated servo moves (see the model above).
struct ServoDynamics {
  /// Rated speed as a multiple of the joint's max_speed_rad_s: 1.0 is a
  /// servo whose full speed is the rig's speed limit.
  double speed_factor = 1.0;
  /// The first-order lag's time constant; 0 means no lag (the servo runs at
  /// its rated speed right up to the command).
  double lag_time_constant_s = 0.020;
  /// Half-width of the deadband, in servo units.
  double deadband_units = 5.0;
};

/// The defaults by bus kind: hobby servos (bridge_pwm, maestro) 20 ms lag
/// and 5 us deadband (SG90 class, docs/HARDWARE.md); Dynamixel 10 ms lag (an
/// assumed figure for an X-series in position mode, not a datasheet value)
/// and a 1 count deadband. Speed factor 1.0 for both.
ServoDynamics default_dynamics(BusKind bus) noexcept;

struct SimServoBusConfig {
  /// Per joint, from the thorax outwards.
  std::array<ServoDynamics, 3> servos{};
  /// Where the servos stand when the bus is made, in servo units; absent:
  /// the units of joint angle 0 of each joint.
  std::optional<ServoBus::Units> initial_units;
  /// The integration substep.
  double substep_s = 0.5e-3;
  /// How far back actual_units_at() can look (a simulated sensor with
  /// latency reads the past through it).
  double history_s = 0.1;
};

/// The configuration a rig gets by default: default_dynamics of each
/// joint's bus kind, the rest as in SimServoBusConfig.
SimServoBusConfig default_bus_config(const RigDescription& rig) noexcept;

class SimServoBus final : public ServoBus {
 public:
  /// Checks the rig (check_rig) and the configuration: substep_s in
  /// (0, 0.01] s, history_s in [0, 10] s, per joint a finite speed_factor
  /// > 0, lag_time_constant_s >= 0 and deadband_units >= 0, and initial
  /// units finite and within the joint's servo range. Errors name the joint
  /// and the field (out_of_range, non_finite). Setup-time: allocates.
  static Result<std::unique_ptr<SimServoBus>> create(const RigDescription& rig, const Clock& clock,
                                                     const SimServoBusConfig& config);

  // --- the ServoBus seam ------------------------------------------------
  /// Inactive or Active -> Active, the command set to hold_units. False (no
  /// effect) while faulted, or when a value is non-finite or outside its
  /// joint's servo range (as write_targets).
  bool activate(const Units& hold_units) noexcept override;
  /// Active -> Inactive: pulses off, the servos hold where they are. No
  /// effect in other states.
  void deactivate() noexcept override;
  /// The new command of all three servos. Rejected (false, no effect,
  /// counted in rejected_writes()) when the bus is not Active, or when any
  /// value is non-finite or outside its joint's [min_units, max_units]
  /// (by more than 1e-9 units, check_rig's tolerance: such a value is
  /// taken as the end of the range).
  bool write_targets(const Units& units) noexcept override;
  /// See "Feedback" above.
  [[nodiscard]] std::optional<Units> read_positions() noexcept override;
  [[nodiscard]] bool has_position_feedback() const noexcept override;
  [[nodiscard]] DeviceState state() const noexcept override { return state_; }
  [[nodiscard]] DeviceFault fault() const noexcept override { return fault_; }

  // --- the simulation's side ---------------------------------------------
  /// The true servo positions now (what the physical model sees).
  [[nodiscard]] Units actual_units() const noexcept;
  /// The true positions at an earlier time t_s: clamped to the clock's now
  /// and to the oldest time the history holds (now - history_s).
  [[nodiscard]] Units actual_units_at(double t_s) const noexcept;
  /// The last accepted command (activate or write_targets), nullopt before.
  [[nodiscard]] std::optional<Units> commanded_units() const noexcept;
  /// Latches a fault: state() is fault, fault() says which, writes fail,
  /// the servos go limp. False (no effect) for DeviceFault::none.
  bool inject_fault(DeviceFault fault) noexcept;

  // --- the seam's lifecycle face ------------------------------------------
  /// Fault -> Inactive (activate again to move); ok, no effect, in other
  /// states. A simulated bus has nothing to probe: it always succeeds.
  Status clear_fault() noexcept override;
  /// The simulated link is always there: Fault (whatever was injected,
  /// link_lost included) -> Inactive; ok, no effect, while Inactive;
  /// invalid_state while Active (as a driver: deactivate first).
  Status reconnect() override;
  /// "simulated servo bus", its state and fault; counters.transactions
  /// counts the target writes taken or refused (it has no link to count).
  [[nodiscard]] DeviceStatus status() const override;
  /// Brings the physics up to the clock's now (every accessor does this;
  /// call it to pay the integration cost at a chosen moment).
  void sync() const noexcept;

  /// Writes refused by write_targets since the bus was made.
  [[nodiscard]] std::uint64_t rejected_writes() const noexcept { return rejected_writes_; }
  /// Writes accepted by write_targets since the bus was made.
  [[nodiscard]] std::uint64_t accepted_writes() const noexcept { return accepted_writes_; }
  /// A joint's rated speed in servo units per second (joint index 0..2).
  [[nodiscard]] double rated_speed_units_s(std::size_t joint) const noexcept {
    return rated_speed_units_s_[joint];
  }
  [[nodiscard]] double substep_s() const noexcept { return substep_s_; }
  [[nodiscard]] double history_s() const noexcept { return config_.history_s; }
  [[nodiscard]] const SimServoBusConfig& config() const noexcept { return config_; }
  [[nodiscard]] const RigDescription& rig() const noexcept { return rig_; }
  [[nodiscard]] const Clock& clock() const noexcept { return clock_; }

 private:
  struct Input {
    Units target_units{};
    bool driving = false;  ///< pulses or torque on
  };
  struct HistoryEntry {
    Units position_units{};
    Input input;  ///< in effect over the substep that starts here
  };

  SimServoBus(const RigDescription& rig, const Clock& clock, const SimServoBusConfig& config,
              const Units& initial_units);

  [[nodiscard]] std::int64_t index_floor(double t_s) const noexcept;
  [[nodiscard]] double grid_time_s(std::int64_t index) const noexcept;
  void sync_to(double t_s) const noexcept;
  [[nodiscard]] Input input_for_step(std::int64_t index) const noexcept;
  [[nodiscard]] Units step(const Units& from, const Input& input, double duration_s) const noexcept;
  [[nodiscard]] Units full_step(const Units& from, const Input& input) const noexcept;
  void record(std::int64_t index, const Units& position, const Input& input) const noexcept;
  void apply(const Input& input) noexcept;
  [[nodiscard]] const Input& latest_input() const noexcept;
  [[nodiscard]] bool within_range(const Units& units) const noexcept;

  RigDescription rig_;
  const Clock& clock_;
  SimServoBusConfig config_;
  double t0_s_;
  double substep_s_;
  std::array<double, 3> rated_speed_units_s_{};
  std::array<double, 3> full_step_alpha_{};  ///< 1 - exp(-h / tau)
  std::array<double, 3> full_step_limit_units_{};
  bool feedback_ = false;

  DeviceState state_ = DeviceState::inactive;
  DeviceFault fault_ = DeviceFault::none;
  bool has_command_ = false;
  std::uint64_t rejected_writes_ = 0;
  std::uint64_t accepted_writes_ = 0;

  // The physics, brought up to date lazily (hence mutable: reading does
  // not change what any later reading gives).
  mutable std::int64_t index_ = 0;  ///< grid point of position_units_
  mutable Units position_units_{};
  mutable Input current_;
  mutable Input pending_;
  mutable std::int64_t pending_index_ = 0;
  mutable bool has_pending_ = false;
  mutable std::vector<HistoryEntry> history_;  ///< ring, by grid index
};

}  // namespace swingspin::sim
