// A Bosch BNO055 on a serial port (drivers/bno055.hpp) as a sample source:
// a real one, or the simulated one `swingspin sim` serves on a
// pseudo-terminal; its fusion mode, axis remap (placement) and calibration
// profile come from DeviceSourceOptions.
//
// Axis remap. A BNO055 with a placement other than the chip's default
// reports in the remapped axes; this source turns every sample back into
// the chip's own axes (q_world_chip = q_world_remapped * q_chip_remapped^-1),
// so the rig's [sensor] mounting is always that of the chip's own axes and a
// calibration stays valid when the placement changes.
#pragma once

#include <memory>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// A BNO055 on `port` (a path, a `swingspin sim` link or usb:VID:PID).
/// Errors name the port once ("BNO055 on PORT: CHIP_ID read 0x00 ..."), as
/// the serial port's and the driver's; out_of_range naming the option for a
/// bad mode or placement; the profile file's own (naming it and the line).
Result<std::unique_ptr<SampleSource>> open_bno055_source(const std::string& port,
                                                         const DeviceSourceOptions& options);

}  // namespace swingspin::rig
