// What the device sources share (bno055_source.hpp, hid_source.hpp,
// bridge_source.hpp): their options, and the vertical of the sensor's world.
//
// World frames. A BNO055 reports in the earth's frame, Z up, on any port
// (`swingspin sim`'s simulated chip on a pseudo-terminal too, as a real one
// does); so does a HID sensor. The in-process simulated sensors and the
// bridge's AHRS report in a Y-up world. DeviceSourceOptions::up_world says
// it outright; without it (`--world-up auto`) a BNO055 or HID device is
// taken as Z up.
//
// Reconnection. A device whose link is lost is re-opened from poll() at
// most once a second (setup-time: the display pauses for the driver's
// reply timeouts); the attempt's error shows in status().fault_message.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"

namespace swingspin::rig {

/// "y", "z" or "auto" (auto: none, the rule above); parse otherwise.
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

}  // namespace swingspin::rig
