// `swingspin sim`: the simulated devices of a rig on pseudo-terminals, for
// trying the real drivers without hardware (the devices are the rig
// layer's, swingspin/rig/sim_devices.hpp): the rig's servo controller (a
// Maestro for hobby servos, a Dynamixel bus for Dynamixel joints) and a
// BNO055 strapped on the humerus, each with a stable link in the link
// folder (default /tmp/swingspin-sim-<pid>/maestro, .../dynamixel,
// .../bno055). The command prints them with the `swingspin drive --port
// ...` line to use in another terminal, then serves until Ctrl-C (SIGINT)
// or SIGTERM and exits 0, removing its links. With --firmware it serves the
// firmware bridge instead: the real firmware image running on a simulated
// board.
#pragma once

#include <cstdint>
#include <string>

namespace CLI {
class App;
}

namespace swingspin::app {

struct SimCmdOptions {
  std::string rig_path;  ///< empty: the default rig
  /// "maestro" or "dynamixel"; empty: by the rig's bus kind (hobby servos,
  /// bus maestro or bridge_pwm: a Maestro; dynamixel: a Dynamixel bus).
  std::string servos;
  /// "bno055" or "none"; empty: bno055.
  std::string sensor;
  std::string link_dir;       ///< empty: /tmp/swingspin-sim-<pid>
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
  /// The servo line's baud; 0: the device's default (Maestro 115200,
  /// Dynamixel 57600). Dynamixel: one of its eight rates.
  int baud = 0;
  bool typical_imu = false;  ///< the sensor with typical errors (sim_imu.hpp)
  /// SCHED_FIFO priority of the device thread (tried; refused is no
  /// error); 0: normal scheduling.
  int realtime_priority = 30;
  double status_period_s = 0;  ///< a status line this often; 0: none
  double duration_s = 0;       ///< stop after this long (wall); 0: until a signal
  /// --firmware: instead of a servo controller, the firmware bridge's own
  /// image (firmware_bridge/) on a simulated AVR board (simavr) with an
  /// MPU-6050, on one pty (link "bridge"), for `drive --port` with a
  /// bridge_pwm rig.
  bool firmware = false;
  std::string mcu = "atmega328p";  ///< or "atmega2560"
  std::string elf_path;            ///< empty: the image this build made
};

/// Registers the `sim` subcommand on `app`, filling `options` when parsed;
/// returns it (the caller checks ->parsed() and calls run_sim).
CLI::App* add_sim_command(CLI::App& app, SimCmdOptions& options);

/// Serves the simulated devices; returns the exit status (0 after a clean
/// stop, 1 when a device or pty could not be set up, 2 for bad options).
int run_sim(const SimCmdOptions& given);

}  // namespace swingspin::app
