// The hardware seams (docs/ARCHITECTURE.md): the narrow interfaces the control core is
// generic over. Real drivers (drivers/) and the simulated rig (sim/) both
// implement them in full; neither is a mock.
//
// Execution context: every member marked noexcept here is called from the
// control tick and must be real-time safe in implementations: no
// allocation, no locks, no exceptions, bounded time. Everything else
// (construction, open, the lifecycle face: reconnect, clear_fault,
// recover, status) is setup-time: it may allocate and block, and is never
// called from the tick.
//
// The lifecycle face (after ros2_control's hardware components, whose
// lifecycle is unconfigured / inactive / active / finalized with an error
// transition): a device assembly opens a driver through the driver's own
// factory, and from then on needs nothing driver-specific. After a fault or
// a lost link it calls recover() (which is reconnect() or clear_fault() as
// the state says), and it reads status() for the log and the user.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

/// Monotonic time, injectable so the simulator can run deterministically
/// and faster than real time.
class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  virtual ~Clock() = default;
  [[nodiscard]] virtual double now_s() const noexcept = 0;
  /// Blocks until now_s() >= t_s (a simulated clock simply advances).
  virtual void sleep_until(double t_s) noexcept = 0;
  /// How late the last sleep_until(deadline_s) woke, in seconds of the
  /// clock that slept: now_s() - deadline_s for a clock that sleeps on its
  /// own time. A simulated clock paced to the wall clock reports the wall
  /// clock's lateness (its own time is exact by construction).
  [[nodiscard]] virtual double wake_lateness_s(double deadline_s) const noexcept {
    return now_s() - deadline_s;
  }
};

/// Device lifecycle (docs/ARCHITECTURE.md): Unconfigured -> Inactive -> Active ->
/// Fault (latched); lost link -> Reconnecting -> Inactive.
enum class DeviceState : std::uint8_t { unconfigured, inactive, active, fault, reconnecting };

/// Fault numbers are stable (they go on the wire and into logs).
enum class DeviceFault : std::uint8_t {
  none = 0,
  link_lost = 1,
  timeout = 2,
  bad_reply = 3,
  device_error = 4,  ///< the device reported an error (status byte, alert bit)
  rejected_command = 5,
};

/// Names for logs and messages ("link_lost", "reconnecting").
std::string_view to_string(DeviceState state) noexcept;
std::string_view to_string(DeviceFault fault) noexcept;

/// A device's diagnostics counts, monotonic since its driver was made (a
/// driver fills what its link can tell; the rest stay 0).
struct DeviceCounters {
  std::uint64_t transactions = 0;  ///< exchanges started (a request and its reply)
  std::uint64_t retries = 0;       ///< attempts after the first
  std::uint64_t timeouts = 0;      ///< attempts with no complete reply in time
  /// Replies whose checksum failed, and requests the device reported it
  /// received with a bad checksum: the line corrupted bytes.
  std::uint64_t crc_errors = 0;
  std::uint64_t bad_replies = 0;          ///< malformed or unexpected replies (CRC errors included)
  std::uint64_t io_errors = 0;            ///< attempts failed by an operating-system I/O error
  std::uint64_t discarded_bytes = 0;      ///< input dropped: stale, or garbage between replies
  std::uint64_t failed_transactions = 0;  ///< exchanges that failed every attempt
  std::uint64_t device_errors = 0;        ///< errors the device itself reported
  std::uint64_t link_losses = 0;          ///< times the link was lost
  std::uint64_t reconnects = 0;           ///< successful reconnect() calls
  std::uint64_t samples = 0;              ///< sensors: good samples delivered
};

/// What a device is doing and has been through, for logs and a person.
struct DeviceStatus {
  std::string name;  ///< what and where: "Dynamixel bus on /dev/ttyUSB0"
  DeviceState state = DeviceState::unconfigured;
  DeviceFault fault = DeviceFault::none;
  DeviceCounters counters;
  std::string last_error;  ///< the latest problem in words; empty when there was none
};

/// The servos of the mechanism's three joints, in servo units (pulse
/// microseconds for hobby servos, position counts for Dynamixel).
class ServoBus {
 public:
  using Units = std::array<double, 3>;
  ServoBus() = default;
  ServoBus(const ServoBus&) = delete;
  ServoBus& operator=(const ServoBus&) = delete;
  ServoBus(ServoBus&&) = delete;
  ServoBus& operator=(ServoBus&&) = delete;
  virtual ~ServoBus() = default;

  /// Inactive -> Active: torque or pulses on, commands seeded from
  /// `hold_units` (normally the measured position) so nothing jumps.
  virtual bool activate(const Units& hold_units) noexcept = 0;
  /// Torque or pulses off (Active -> Inactive).
  virtual void deactivate() noexcept = 0;
  /// Sends targets (already checked against the rig's limits by core).
  /// False when the bus is not active or the write failed.
  virtual bool write_targets(const Units& units) noexcept = 0;
  /// Where the servos are, where the device can tell (hobby servos have no
  /// feedback: their driver reports the last command, and says so).
  [[nodiscard]] virtual std::optional<Units> read_positions() noexcept = 0;
  [[nodiscard]] virtual bool has_position_feedback() const noexcept = 0;
  [[nodiscard]] virtual DeviceState state() const noexcept = 0;
  [[nodiscard]] virtual DeviceFault fault() const noexcept = 0;

  // --- the lifecycle face: setup-time, NOT real-time safe ---------------
  /// Reconnecting (or Unconfigured) -> Inactive: opens the device's link
  /// again and probes the device as its driver's open did. Never lands in
  /// Active. Errors: invalid_state while Active (deactivate first); the
  /// probe's errors otherwise (the bus stays where it was: call again).
  /// The default, for a bus without a link to reopen: ok while Inactive or
  /// Active, else unsupported.
  [[nodiscard]] virtual Status reconnect();
  /// Fault -> Inactive, after checking the device again (a probe). ok with
  /// nothing done while Inactive or Active; invalid_state while the link
  /// is lost (reconnect() instead). The default: ok unless in Fault, then
  /// unsupported.
  [[nodiscard]] virtual Status clear_fault();
  /// The state, the fault, the counts and the last error. The default
  /// names the bus "servo bus" and has no counts.
  [[nodiscard]] virtual DeviceStatus status() const;
  /// What a device assembly calls after a stop, a fault or a lost link:
  /// reconnect() while Reconnecting or Unconfigured, clear_fault() in
  /// Fault, nothing (ok) while Inactive or Active.
  [[nodiscard]] Status recover();
};

/// One orientation sample of a sensor.
struct OrientationSample {
  double t_s = 0.0;                             ///< sensor time on the rig's clock
  Rotation q_world_imu = Rotation::identity();  ///< sensor coordinates -> world
  /// Calibration status 0 (none) .. 3 (full), where the sensor reports it.
  std::optional<std::uint8_t> calibration;
};

class OrientationSensor {
 public:
  OrientationSensor() = default;
  OrientationSensor(const OrientationSensor&) = delete;
  OrientationSensor& operator=(const OrientationSensor&) = delete;
  OrientationSensor(OrientationSensor&&) = delete;
  OrientationSensor& operator=(OrientationSensor&&) = delete;
  virtual ~OrientationSensor() = default;
  /// The newest sample, or nullopt when there is none yet.
  [[nodiscard]] virtual std::optional<OrientationSample> read() noexcept = 0;
  [[nodiscard]] virtual DeviceFault fault() const noexcept = 0;
  /// A streaming sensor is Inactive (it has no Active: it commands
  /// nothing); Fault while a fault is latched; Reconnecting while its link
  /// is reopened. The default: Inactive, or Fault while fault() is not
  /// none. Real-time safe.
  [[nodiscard]] virtual DeviceState state() const noexcept;

  // --- the lifecycle face: setup-time, NOT real-time safe ---------------
  /// Opens the sensor's link again, sets the sensor up as its driver's
  /// open did and restarts its samples; the latched fault clears on
  /// success. On failure the sensor stays in Fault (call again). The
  /// default, for a sensor without a link: clear_fault().
  [[nodiscard]] virtual Status reconnect();
  /// Clears a latched device fault by setting the sensor up again on the
  /// link it has; ok with nothing done when no fault is latched (staleness
  /// is no latched fault: it ends when samples come). invalid_state when
  /// the link is lost (reconnect() instead). The default: ok unless a
  /// fault is latched, then unsupported.
  [[nodiscard]] virtual Status clear_fault();
  /// The state, the fault, the counts and the last error (the default:
  /// "orientation sensor", no counts).
  [[nodiscard]] virtual DeviceStatus status() const;
  /// reconnect() after a lost link, clear_fault() after another latched
  /// fault, nothing (ok) otherwise.
  [[nodiscard]] Status recover();
};

/// E-stop input and power-enable output.
class DigitalInput {
 public:
  DigitalInput() = default;
  DigitalInput(const DigitalInput&) = delete;
  DigitalInput& operator=(const DigitalInput&) = delete;
  DigitalInput(DigitalInput&&) = delete;
  DigitalInput& operator=(DigitalInput&&) = delete;
  virtual ~DigitalInput() = default;
  /// True when asserted (for an e-stop: pressed), after debouncing.
  [[nodiscard]] virtual bool asserted() noexcept = 0;
};

class DigitalOutput {
 public:
  DigitalOutput() = default;
  DigitalOutput(const DigitalOutput&) = delete;
  DigitalOutput& operator=(const DigitalOutput&) = delete;
  DigitalOutput(DigitalOutput&&) = delete;
  DigitalOutput& operator=(DigitalOutput&&) = delete;
  virtual ~DigitalOutput() = default;
  virtual void set(bool on) noexcept = 0;
};

}  // namespace swingspin
