// Where `swingspin readout`, `replay` and `calibrate` get their samples: one
// small interface, SampleSource, over
//  (a) the simulated rig in process (the default): a SimRig whose humerus
//      carries a fused SimImu (and, with two sensors, a second one on the
//      sternum), or raw SimRawImu sensors through the core Ahrs; a built-in
//      scripted motion (a sequence executed by the rig's Controller, plan by
//      plan, tick by tick) moves the model so the readout has something to
//      show, and the rig itself performs the calibration poses;
//  (b) a Bosch BNO055 on a serial port (drivers/bno055.hpp), a real one or
//      the simulated one `swingspin sim` serves on a pseudo-terminal, with
//      its fusion mode, axis remap (placement) and calibration profile;
//  (c) a HID Device Orientation sensor (drivers/hid_sensor.hpp);
//  (d) the firmware bridge's MPU-6050 (drivers/bridge.hpp: an Arduino
//      running firmware_bridge/, or `swingspin sim --firmware`), its raw
//      accelerometer and gyroscope fused by the core Ahrs;
//  (e) a recording (readout_io/recording.hpp), for `swingspin replay`.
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
// The source says which (up_world()); `auto` picks Y for the simulated rig
// and the bridge (swingspin's AHRS), Z for a BNO055 or HID sensor.
//
// The rig file. Which sensor a command opens, and how, comes from the
// command line and the rig file's [devices.sensor] together
// (resolve_source_options): --hardware opens the sensor the rig file names,
// --port / --hid / --bridge name one outright, and a BNO055 takes its baud,
// mode, placement and calibration profile from the rig file unless the
// command line gives them (the command line wins).
//
// Axis remap. A BNO055 with a placement other than the chip's default
// reports in the remapped axes; its source turns every sample back into the
// chip's own axes (q_world_chip = q_world_remapped * q_chip_remapped^-1), so
// the rig's [sensor] mounting is always that of the chip's own axes and a
// calibration stays valid when the placement changes.
//
// Threading: a source is used from one thread (the display loop). Device
// sources own a driver whose reader thread runs in the background; poll()
// only picks up what it published. Execution context: everything here is
// setup- or display-time (allocates, may block briefly); nothing is on a
// control tick. Lifetimes: a source owns all it uses.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::app {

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

enum class SourceKind : std::uint8_t { simulated, bno055, hid, replay, bridge };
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

// --- the simulated rig ----------------------------------------------------------

/// The built-in motions (sequence scripts executed on the rig, repeated):
/// "codman" (Codman's paradox: flexion, horizontal abduction, adduction,
/// then the spin taken out), "circumduction" (the elbow round a cone in
/// front), "flexion" (forward flexion to 90 deg and back), "still" (the arm
/// hangs); anything else is taken as a sequence file's path.
inline constexpr std::string_view kBuiltInMotions = "codman, circumduction, flexion, still";

struct SimSourceOptions {
  std::string motion = "codman";
  bool two_sensors = false;     ///< a second sensor on the sternum
  bool raw = false;             ///< raw accel/gyro/mag sensors through the core AHRS
  bool typical_errors = false;  ///< typical_imu_config / typical_raw_imu_config
  /// A deliberate mis-mounting of the humerus sensor: angle_deg about
  /// mount_error_axis (sensor axes; any non-zero length), applied on top of
  /// the rig's nominal q_humerus_imu (and of the typical error, when on).
  double mount_error_deg = 0.0;
  Eigen::Vector3d mount_error_axis = Eigen::Vector3d(1.0, 2.0, 1.0);
  /// Rig seconds per wall-clock second; 0: as fast as poll() is called.
  double pace = 1.0;
  /// The joints' speed limit for the scripted motion (deg/s, also the
  /// simulated servos' rated speed), so the motion can be followed by eye;
  /// at most the rig's own limit.
  double motion_speed_deg_s = 90.0;
  std::uint64_t seed = 1;
};

/// The rig's fused (100 Hz) or raw (200 Hz) sensor. Errors: out_of_range
/// or not_found for a bad option (naming it), the sequence file's errors,
/// the simulator's.
Result<std::unique_ptr<SampleSource>> open_simulated_source(const RigDescription& rig,
                                                            const SimSourceOptions& options);

// --- devices ---------------------------------------------------------------------

/// "y", "z" or "auto" (see the top of this file); parse otherwise.
Result<std::optional<Eigen::Vector3d>> parse_world_up(std::string_view text);

struct DeviceSourceOptions {
  /// The world's vertical; none: auto.
  std::optional<Eigen::Vector3d> up_world;
  int baud = 0;                      ///< BNO055: 0 = 115200
  std::string bno055_mode = "ndof";  ///< "ndof" or "imu"
  /// BNO055 axis remap written at setup: "P0".."P7" or three signed chip
  /// axes "x,-z,y" (bno055::parse_axis_remap); empty: the chip's default
  /// (P1, no remap). The samples are turned back into the chip's axes.
  std::string bno055_placement;
  /// BNO055 calibration profile file restored at every setup (the
  /// driver's format; save_sensor_profile writes one); empty: none.
  std::string bno055_profile;
};

/// A BNO055 on `port` (a path, a `swingspin sim` link or usb:VID:PID).
/// Errors name the port once ("BNO055 on PORT: CHIP_ID read 0x00 ..."), as
/// the serial port's and the driver's; out_of_range naming the option for a
/// bad mode or placement; the profile file's own (naming it and the line).
Result<std::unique_ptr<SampleSource>> open_bno055_source(const std::string& port,
                                                         const DeviceSourceOptions& options);
/// A HID orientation sensor at `path` (/dev/hidrawN), or the first one
/// found when `path` is empty (not_found when there is none).
Result<std::unique_ptr<SampleSource>> open_hid_source(const std::string& path,
                                                      const DeviceSourceOptions& options);

/// The firmware bridge on `port` (`rig` names its servo channels: every
/// joint on bus bridge_pwm), its MPU-6050 stream fused by the core Ahrs in
/// the Ahrs's world (Y up). There is no magnetometer: the heading is the
/// Ahrs's start-up guess and drifts with the gyroscope's bias, so a
/// calibration's heading reset matters. The servos are left alone (never
/// activated). Errors: the serial port's and the driver's (naming the port).
Result<std::unique_ptr<SampleSource>> open_bridge_source(const RigDescription& rig,
                                                         const std::string& port,
                                                         const DeviceSourceOptions& options);

// --- a recording -------------------------------------------------------------------

/// Plays `recording`'s rows at `speed` times their recorded pace (0: as
/// fast as poll() is called). out_of_range for a negative or non-finite
/// speed or a recording without rows. up_world is the recording's mounting's
/// world (Y up unless the mounting says otherwise; the readout only needs
/// the mounting).
Result<std::unique_ptr<SampleSource>> open_replay_source(readout_io::Recording recording,
                                                         double speed, const std::string& name);

// --- choosing one from the command line --------------------------------------------

struct SourceOptions {
  std::string port;                ///< BNO055 port; empty: not a BNO055
  std::string bridge_port;         ///< the firmware bridge's port; empty: not the bridge
  std::optional<std::string> hid;  ///< HID sensor (empty string: the first found)
  /// --hardware: the sensor the rig file's [devices.sensor] names (filled
  /// into port, hid or bridge_port by resolve_source_options).
  bool hardware = false;
  std::string world_up = "auto";
  int baud = 0;             ///< 0: the rig file's, else the driver's default
  std::string bno055_mode;  ///< "ndof" or "imu"; empty: the rig file's, else ndof
  /// "P0".."P7" or "x,-z,y"; empty: the rig file's placement, else none.
  std::string bno055_placement;
  /// Profile to restore; empty: the rig file's calibration_file, else none.
  std::string bno055_profile;
  /// --save-bno055-profile [FILE]: save the profile at the end (an empty
  /// string: to the rig file's calibration_file, filled in by
  /// resolve_source_options).
  std::optional<std::string> save_bno055_profile;
  SimSourceOptions sim;
  /// A simulated rig's option was given on the command line (refused with
  /// a device source).
  bool sim_options_given = false;
  /// Parse storage of the command line (copied into hid, save_bno055_profile
  /// and sim.mount_error_axis when given).
  std::string hid_arg;
  std::string save_profile_arg;
  std::vector<double> mount_error_axis_arg;
};

/// The command line's sensor options with the rig file's [devices.sensor]
/// filled in.
struct ResolvedSourceOptions {
  SourceOptions options;
  /// For stderr: a calibration_file that does not exist yet (the chip then
  /// calibrates from scratch), settings of the rig file that do not apply
  /// to its driver.
  std::vector<std::string> warnings;
};

/// Reads the rig file at `rig_path`'s [devices] (only when a device is
/// named: --hardware, --port, --bridge, or --save-bno055-profile without a
/// file; the simulated rig never reads it) and combines it with the command
/// line:
///  - --hardware without --port / --hid / --bridge: the sensor of
///    [devices.sensor] by its driver: bno055 -> port, hid -> hid (its port,
///    or the first found), bridge -> bridge_port (its port, else
///    [devices.servos]'s: the bridge is one board);
///  - a BNO055 (either way) with a [devices.sensor] of driver bno055: baud,
///    mode, placement and calibration_file where the command line leaves
///    them empty; the bridge likewise takes the baud of a bridge entry;
///  - calibration_file relative to the rig file's folder; one that does not
///    exist is left out with a warning (the first run, before a profile has
///    been saved), but stays the default target of --save-bno055-profile.
/// Errors: the rig file's [devices] errors (file:line:key); not_found for
/// --hardware when the rig file has no [devices.sensor] (the message names
/// the file and the section) or its bridge entry names no port;
/// out_of_range starting with the option's name (usage: exit status 2) for
/// --bno055-* or --save-bno055-profile without a BNO055, and for
/// --save-bno055-profile without a file when the rig file names none.
Result<ResolvedSourceOptions> resolve_source_options(const SourceOptions& cli,
                                                     const std::string& rig_path);

/// The simulated rig unless --port, --hid or --bridge says otherwise (run
/// resolve_source_options first for --hardware and the rig file's
/// settings). Errors: out_of_range for conflicting options (exit status 2 in
/// the commands), else the source's own.
Result<std::unique_ptr<SampleSource>> open_source(const RigDescription& rig,
                                                  const SourceOptions& options);

/// Options that cannot go together (both a port and a HID sensor, a
/// simulated option with a device or --hardware): the message, or empty
/// when fine.
std::string conflicting_source_options(const SourceOptions& options);

/// A usage error (exit status 2 in the commands): out_of_range with a
/// message that starts with an option's name ("--...").
bool is_usage_error(const Error& e);

/// The rotation that carries thorax Y (up) onto `up_world`, the smallest
/// one: the world as the thorax frame stands in it before any calibration.
Rotation nominal_world_thorax(const Eigen::Vector3d& up_world) noexcept;

}  // namespace swingspin::app
