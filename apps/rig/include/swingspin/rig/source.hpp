// Where the readout, replay, calibration (and later mirror mode) get their
// samples: one small interface, SampleSource, over
//  (a) the simulated rig in process (simulated_source.hpp): a rig session on
//      the simulated backend whose humerus carries a fused SimImu (and, with
//      two sensors, a second one on the sternum), or raw SimRawImu sensors
//      through the core Ahrs; a scripted motion (a sequence, run by the
//      session's controller move by move) moves the model so the readout
//      has something to show, and the rig itself performs the calibration
//      poses;
//  (b) a Bosch BNO055 on a serial port (bno055_source.hpp), a real one or
//      the simulated one `swingspin sim` serves on a pseudo-terminal;
//  (c) a HID Device Orientation sensor (hid_source.hpp);
//  (d) the firmware bridge's MPU-6050 (bridge_source.hpp), fused by the
//      core Ahrs;
//  (e) a recording (replay_source.hpp), for `swingspin replay`.
// source_options.hpp chooses one from the command line and the rig file.
//
// Time. Every source has a clock (SourceStatus::now_s): the rig's simulated
// clock, the system clock for devices, the recording's own time stamps for a
// replay. Sample time stamps t_s are on that clock. A simulated source and a
// replay are paced against the wall clock (pace / speed: source seconds per
// wall second), or run as fast as poll() is called (pace 0).
//
// Staleness comes from the drivers (Bno055Sensor / HidOrientationSensor:
// no new sample for 3 periods, or a frozen output; the bridge source: no
// IMU sample for 3 periods); a simulated source and a replay are never
// stale.
//
// World frames. A sample's q_world_imu maps sensor coordinates into the
// sensor's world. The in-process simulated sensors report in the
// simulator's world, Y up; a BNO055 (real, or `swingspin sim`'s, which
// reports the earth frame as the chip does) or a HID sensor reports Z up.
// The source says which (up_world()).
//
// Threading: a source is used from one thread (the sample loop). Device
// sources own a driver whose reader thread runs in the background; poll()
// only picks up what it published. Execution context: everything here is
// setup- or display-time (allocates, may block briefly); nothing is on a
// control tick (the simulated rig's own ticks run inside poll(), through
// the session). Lifetimes: a source owns all it uses.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::rig {

/// One sample as the readout consumes it.
struct SourceSample {
  double t_s = 0.0;  ///< on the source's clock (see SourceStatus::now_s)
  /// The humerus sensor: its coordinates -> the sensor's world.
  Rotation q_world_imu = Rotation::identity();
  /// The sternum sensor, when the source has one.
  std::optional<Rotation> q_world_thorax_imu;
  /// The raw humerus sample the orientation was fused from (AHRS path).
  std::optional<RawImuSample> raw;
  /// The sensor's own calibration status, 0 (none) .. 3 (full), where it
  /// reports one (BNO055: CALIB_STAT's sys field).
  std::optional<std::uint8_t> sensor_calibration;
  /// The driver called its output stale when this sample was taken.
  bool stale = false;
  /// How old the sample already was when the source delivered it, in
  /// seconds: a remote station's age when it sent it plus the transit over
  /// the network (swingspin::mqtt); 0 for a local device.
  double age_s = 0.0;
  /// Simulated rig only: the model's true q_thorax_humerus when the sample
  /// was measured (ground truth, for tests and the display).
  std::optional<Rotation> truth_q_thorax_humerus;
  /// Replay only: the angles as they were recorded.
  std::optional<readout_io::RecordedAngles> recorded_angles;
};

/// The source between samples (for the age and staleness display).
struct SourceStatus {
  double now_s = 0.0;           ///< the source's clock now
  std::optional<double> age_s;  ///< since the newest sample; none before one
  bool stale = false;
  DeviceFault fault = DeviceFault::none;
  std::string fault_message;  ///< for a person; empty when none
  std::optional<std::uint8_t> sensor_calibration;
  /// The calibration status in full, e.g. "sys 3 gyr 3 acc 2 mag 1".
  std::string calibration_detail;
  bool finished = false;  ///< a replay has delivered its last row
};

/// remote: another station's samples over an MQTT broker (swingspin::mqtt).
enum class SourceKind : std::uint8_t { simulated, bno055, hid, replay, bridge, remote };
std::string_view to_string(SourceKind kind) noexcept;

/// What the simulated rig performs for `swingspin calibrate` (a person
/// performs it on a real sensor).
enum class RigAction : std::uint8_t {
  hold_reference,  ///< go to the reference pose (arm hanging, palm in) and hold
  flexion,         ///< forward flexion in the sagittal plane to 90 deg and back
};

class SampleSource {
 public:
  SampleSource() = default;
  SampleSource(const SampleSource&) = delete;
  SampleSource& operator=(const SampleSource&) = delete;
  SampleSource(SampleSource&&) = delete;
  SampleSource& operator=(SampleSource&&) = delete;
  virtual ~SampleSource() = default;

  /// Appends the samples that became available since the last call, oldest
  /// first (a simulated source first moves its rig on by its pace; a device
  /// source gives its newest sample when it is new). Errors end the
  /// readout (a simulated motion the planner refuses, a device that fails
  /// to reconnect is not one: it shows in status()).
  virtual Status poll(std::vector<SourceSample>& out) = 0;
  [[nodiscard]] virtual SourceStatus status() const = 0;
  /// For the user: "simulated rig (in process): fused sensor on the humerus, ...".
  [[nodiscard]] virtual const std::string& description() const noexcept = 0;
  [[nodiscard]] virtual SourceKind kind() const noexcept = 0;
  /// The rate the sensor is meant to deliver (Hz).
  [[nodiscard]] virtual double nominal_rate_hz() const noexcept = 0;
  /// False when poll() should be called as fast as it can (pace 0 / speed 0).
  [[nodiscard]] virtual bool paced() const noexcept = 0;
  /// The vertical of the sensors' world (unit).
  [[nodiscard]] virtual Eigen::Vector3d up_world() const noexcept = 0;
  [[nodiscard]] virtual bool has_thorax_sensor() const noexcept = 0;

  /// True when the source moves the limb itself (the simulated rig).
  [[nodiscard]] virtual bool performs_actions() const noexcept { return false; }
  /// Starts an action (replacing the scripted motion); ok and no effect on
  /// a source that does not perform actions.
  virtual Status perform(RigAction /*action*/) { return {}; }
  /// The action started last has finished (the rig holds still at its end).
  [[nodiscard]] virtual bool action_done() const noexcept { return true; }
  /// Simulated rig: the humerus sensor's true mounting (the rig's nominal
  /// one composed with the injected error), for checking a calibration.
  [[nodiscard]] virtual std::optional<Rotation> true_q_humerus_imu() const noexcept {
    return std::nullopt;
  }
  /// BNO055: writes the chip's calibration profile to `path` (the driver's
  /// text file, bno055::save_calibration_file), refused (out_of_range,
  /// nothing written) unless the chip reports itself fully calibrated
  /// (CALIB_STAT sys 3). Other sources keep no profile: out_of_range.
  /// Setup-time: the sensor pauses for about 30 ms.
  virtual Status save_sensor_profile(const std::string& /*path*/) {
    return Error{ErrorCode::out_of_range,
                 "this sensor keeps no calibration profile (only a BNO055 does)"};
  }
};

/// The rotation that carries thorax Y (up) onto `up_world`, the smallest
/// one: the world as the thorax frame stands in it before any calibration.
Rotation nominal_world_thorax(const Eigen::Vector3d& up_world) noexcept;

}  // namespace swingspin::rig
