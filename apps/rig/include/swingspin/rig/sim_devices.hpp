// The simulated devices of a rig on pseudo-terminals (`swingspin sim`), for
// trying the real drivers without hardware: one physical shoulder model (a
// SimRig from the rig file) behind a WireServer, with the rig's servo
// controller (a Maestro for hobby servos, a Dynamixel bus for Dynamixel
// joints) and a BNO055 strapped on the humerus. Each device gets a stable
// link in the link folder (e.g. FOLDER/maestro, FOLDER/dynamixel,
// FOLDER/bno055), which a driver opens like a serial port. The servo line is
// set up as the rig file's [devices.servos] says (its baud, the Maestro's
// CRC), so that `drive --hardware` on the same file finds the simulated
// controller configured as the real one; the options win.
//
// Or, instead of a servo controller, the firmware bridge's own image
// (firmware_bridge/) on a simulated AVR board with an MPU-6050
// (serve_firmware), for a bridge_pwm rig.
//
// Threading: SimDevices runs the devices on the server's own thread (at
// SCHED_FIFO when permitted); its accessors may be called from any one
// other thread. serve_firmware runs the board on the calling thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/sim/wire/faults.hpp"
#include "swingspin/sim/wire/wire_server.hpp"

namespace swingspin::rig {

struct SimDevicesOptions {
  /// "maestro" or "dynamixel"; empty: by the rig's bus kind (hobby servos,
  /// bus maestro or bridge_pwm: a Maestro; dynamixel: a Dynamixel bus).
  std::string servos;
  /// "bno055" or "none"; empty: bno055.
  std::string sensor;
  /// The folder of the links (made when missing, and then removed with the
  /// devices). Required.
  std::string link_dir;
  double pace = 1.0;          ///< rig seconds per wall second
  double corrupt_rate = 0.0;  ///< per byte, both directions, every device
  double drop_rate = 0.0;     ///< per byte, both directions, every device
  double latency_ms = 0.0;    ///< added to every reply
  double jitter_ms = 0.0;     ///< uniform extra delay per reply
  std::uint64_t seed = 1;     ///< fault draws and the sensor's noise
  bool maestro_crc = false;   ///< the Maestro expects CRC-7 on every packet
  /// 6 (Micro Maestro), 12, 18, 24 (Mini); 0: the smallest that has the
  /// rig's channels.
  int maestro_channels = 0;
  /// The servo line's baud; 0: the rig file's, else the device's default
  /// (Maestro 115200, Dynamixel 57600). Dynamixel: one of its eight rates.
  int baud = 0;
  bool typical_imu = false;  ///< the sensor with typical errors (sim_imu.hpp)
  /// A second BNO055, on the sternum (link FOLDER/sternum_bno055, device
  /// name "bno055_sternum"), for two-sensor readouts.
  bool sternum_sensor = false;
  /// The student's trunk in the world: leaning forward by this much
  /// (about the thorax's lateral axis), then turned about the vertical;
  /// both sensors see it (the humerothoracic angles do not change).
  double trunk_lean_deg = 0.0;
  double trunk_turn_deg = 0.0;
  /// SCHED_FIFO priority of the device thread (tried; refused is no
  /// error); 0: normal scheduling.
  int realtime_priority = 30;
};

/// One device served.
struct ServedDevice {
  sim::wire::DeviceId id = 0;
  std::string name;    ///< "maestro", "dynamixel", "bno055"
  std::string detail;  ///< for a person: "Pololu Maestro, 6 channels, 115200 baud, ..."
};

/// What went wrong starting the devices: `usage` when it is the options'
/// fault (exit status 2 in the command), else the system's (1).
struct SimDevicesError {
  Error error;
  bool usage = false;
};

class SimDevices {
 public:
  /// Starts the devices of `rig` (its file at `rig_path`, for
  /// [devices.servos]). On error nothing is left running and the links
  /// and a folder made for them are removed.
  static std::unique_ptr<SimDevices> start(const RigDescription& rig, const std::string& rig_path,
                                           const SimDevicesOptions& options,
                                           std::optional<SimDevicesError>& error);

  SimDevices(const SimDevices&) = delete;
  SimDevices& operator=(const SimDevices&) = delete;
  SimDevices(SimDevices&&) = delete;
  SimDevices& operator=(SimDevices&&) = delete;
  /// Stops the devices, removes their links and a folder made for them.
  ~SimDevices();

  /// The options in force (with the rig file's baud and CRC filled in).
  [[nodiscard]] const SimDevicesOptions& options() const noexcept { return options_; }
  /// The servo controller first, then the sensor (when served).
  [[nodiscard]] const std::vector<ServedDevice>& devices() const noexcept { return devices_; }
  /// The path a driver opens (the stable link), and the pseudo-terminal
  /// it points to.
  [[nodiscard]] std::string path(sim::wire::DeviceId id) const;
  [[nodiscard]] std::string slave_path(sim::wire::DeviceId id) const;
  [[nodiscard]] bool connected(sim::wire::DeviceId id) const;
  [[nodiscard]] sim::wire::FaultCounters fault_counters(sim::wire::DeviceId id) const;
  /// The device thread's scheduling, once it has reported it (the call
  /// waits up to 0.1 s for it; empty if it has not by then).
  [[nodiscard]] std::string realtime_report();
  /// The model's clock and joint angles now.
  [[nodiscard]] std::pair<double, JointAngles> rig_state();
  /// An error that stopped the device thread, if one did.
  [[nodiscard]] std::optional<Error> thread_error();
  /// Stops the device thread (idempotent); the counters stay readable.
  void stop();

 private:
  SimDevices() = default;
  struct LinkDir;

  SimDevicesOptions options_;
  std::unique_ptr<LinkDir> dir_;  ///< before the server: the folder goes after the links in it
  std::unique_ptr<sim::wire::WireServer> server_;
  std::vector<ServedDevice> devices_;
};

/// The firmware bridge on a simulated board (`swingspin sim --firmware`).
struct FirmwareBoardOptions {
  std::string mcu = "atmega328p";  ///< or "atmega2560"
  std::string elf_path;            ///< empty: the image this build made
  std::string link_dir;            ///< the link is LINK_DIR/bridge (required)
  double pace = 1.0;               ///< at most 100
  double status_period_s = 0.0;    ///< a status line this often; 0: none
  double duration_s = 0.0;         ///< stop after this long (wall); 0: at `stop`
};

/// Whether this build has the firmware simulator (libsimavr) and images.
bool firmware_board_available() noexcept;

/// Serves the board until `stop` is set (or the duration passed), printing
/// where it is and its status lines to `out` and errors to `err`; returns
/// the exit status (0; 1 when it could not start; 2 for bad options, with
/// the message on `err`).
int serve_firmware(const RigDescription& rig, const FirmwareBoardOptions& options,
                   const std::atomic<bool>& stop, std::ostream& out, std::ostream& err);

}  // namespace swingspin::rig
