// The firmware bridge's MPU-6050 (drivers/bridge.hpp: an Arduino running
// firmware_bridge/, or `swingspin sim --firmware`) as a sample source: its
// raw accelerometer and gyroscope fused by the core Ahrs.
#pragma once

#include <memory>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// The firmware bridge on `port` (`rig` names its servo channels: every
/// joint on bus bridge_pwm), its MPU-6050 stream fused by the core Ahrs in
/// the Ahrs's world (Y up). There is no magnetometer: the heading is the
/// Ahrs's start-up guess and drifts with the gyroscope's bias, so a
/// calibration's heading reset matters. The servos are left alone (never
/// activated). Errors: the serial port's and the driver's (naming the port).
Result<std::unique_ptr<SampleSource>> open_bridge_source(const RigDescription& rig,
                                                         const std::string& port,
                                                         const DeviceSourceOptions& options);

}  // namespace swingspin::rig
