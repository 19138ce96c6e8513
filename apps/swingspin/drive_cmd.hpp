// `swingspin drive`: move the rig to a target, or run a sequence file.
#pragma once

#include <string>
#include <vector>

#include "mqtt_options.hpp"
#include "swingspin/rig/backend.hpp"

namespace swingspin::app {

struct DriveOptions {
  std::string rig_path;            ///< empty: the default rig
  std::vector<double> isb_deg;     ///< plane, elevation, axial
  std::vector<double> quaternion;  ///< w, x, y, z
  std::vector<double> axis_angle;  ///< x, y, z, angle_deg (from the zero pose)
  std::vector<double> frame;       ///< F1, F2, F3 (9 numbers, thorax coordinates)
  std::string sequence_path;       ///< "-": standard input
  /// Play a recorded movement (a `readout --record` file): playback_cmd.hpp.
  std::string recording_path;
  double speed = 1.0;  ///< with recording_path: times the recorded pace
  /// Plan and check every move, print what each would do, move nothing.
  bool check = false;
  /// A new run after a stop: a fault the servo bus latched is acknowledged
  /// (cleared) at open, the pose is measured first and reported, and the
  /// command is planned from there.
  bool resume = false;
  std::string mode = "swing_then_spin";
  bool json = false;
  bool realtime = false;
  double rate_hz = 100.0;
  rig::BackendOptions backend;  ///< the simulated rig unless hardware is asked for
  /// --mqtt URL --station NAME: publish the model's pose and the moves,
  /// stops and faults as a station (docs/MQTT.md).
  MqttOptions mqtt;
};

/// Moves the rig and prints the moves (or, with --json, one report per
/// move and a summary: swingspin/json/report_json.hpp); returns the exit
/// status (0; 1 when the rig file, the backend, the sequence or a move
/// fails; 2 for bad options).
int run_drive(const DriveOptions& options);

}  // namespace swingspin::app
