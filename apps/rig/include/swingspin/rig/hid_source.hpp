// A HID Device Orientation sensor (drivers/hid_sensor.hpp) as a sample
// source: a Z-up world unless DeviceSourceOptions::up_world says otherwise.
#pragma once

#include <memory>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// A HID orientation sensor at `path` (/dev/hidrawN), or the first one
/// found when `path` is empty (not_found when there is none).
Result<std::unique_ptr<SampleSource>> open_hid_source(const std::string& path,
                                                      const DeviceSourceOptions& options);

}  // namespace swingspin::rig
