// What the device sources share (not public): the vertical of a device's
// world, the serial port opener, and message helpers.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/rig/device_source.hpp"

namespace swingspin::rig::detail {

/// The world's vertical: the one given, else Y up for a simulated device
/// (one on a pseudo-terminal), Z up otherwise.
Eigen::Vector3d device_up(const DeviceSourceOptions& o, bool simulated_device);

/// Opens the serial port (at open, and again at every reconnect).
std::function<Result<std::unique_ptr<drivers::ByteStream>>()> serial_opener(
    const drivers::SerialOptions& options);

/// "Z up" or "Y up", for a description.
std::string up_name(const Eigen::Vector3d& up);

/// The driver's message without its own prefix `driver_name` ("bno055 on
/// NAME"; the source's own names the port: one "BNO055 on PORT: ..." in the
/// end).
std::string driver_detail(const std::string& message, const std::string& driver_name);

}  // namespace swingspin::rig::detail
