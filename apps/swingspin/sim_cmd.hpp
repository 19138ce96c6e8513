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

#include <string>

#include "mqtt_options.hpp"
#include "swingspin/rig/sim_devices.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct SimCmdOptions {
  std::string rig_path;  ///< empty: the default rig
  /// The devices (link_dir empty: /tmp/swingspin-sim-<pid>).
  rig::SimDevicesOptions devices;
  double status_period_s = 0;  ///< a status line this often; 0: none
  double duration_s = 0;       ///< stop after this long (wall); 0: until a signal
  /// --firmware: instead of a servo controller, the firmware bridge's own
  /// image (firmware_bridge/) on a simulated AVR board (simavr) with an
  /// MPU-6050, on one pty (link "bridge"), for `drive --port` with a
  /// bridge_pwm rig.
  bool firmware = false;
  std::string mcu = "atmega328p";  ///< or "atmega2560"
  std::string elf_path;            ///< empty: the image this build made
  /// --student-arm MOTION: a second simulated arm (the same rig), with its
  /// own Maestro and BNO055 on their own pseudo-terminals (links under
  /// LINK_DIR/student), moving by itself through MOTION (a built-in
  /// motion's name or a sequence file, repeated), for `swingspin mirror`.
  std::string student_arm;
  /// The student arm's joint speed limit (deg/s, at most the rig's).
  double student_speed_deg_s = 90.0;
  /// --mqtt URL --station NAME: publish what is simulated, the true poses
  /// (the model's and, with --student-arm, the student's arm's: the
  /// reference a mirror's tracking is judged against), from the devices'
  /// own models, never through a driver (docs/MQTT.md).
  MqttOptions mqtt;
  /// --track-report FILE (with --student-arm): the tracking figures from
  /// both arms' true poses (track_report.hpp), written to FILE as one JSON
  /// object on SIGUSR1 and at the end.
  std::string track_report_path;
};

/// Registers the `sim` subcommand on `app`, filling `options` when parsed;
/// returns it (the caller checks ->parsed() and calls run_sim).
CLI::App* add_sim_command(CLI::App& app, SimCmdOptions& options);

/// Serves the simulated devices; returns the exit status (0 after a clean
/// stop, 1 when a device or pty could not be set up, 2 for bad options).
int run_sim(const SimCmdOptions& given);

}  // namespace swingspin::app
