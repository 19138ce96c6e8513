// Where the shipped data are: the folders "sequences" and "rigs", and the
// firmware bridge's images. An installed program finds them beside itself
// (<prefix>/share/swingspin/..., reached from the running executable's own
// folder, <prefix>/bin); a program run from its build tree finds the
// source tree's folders and the build tree's images.
#pragma once

#include <string>

namespace swingspin::rig {

/// The folder `name` ("sequences", "rigs"), as a path.
std::string data_path(const std::string& name);

/// The firmware image `file` ("bridge_328p.elf", "bridge_2560.elf"): the
/// installed share/swingspin/firmware/FILE when it is there, else the build
/// tree's firmware_bridge/FILE. The file is not opened here.
std::string firmware_image_path(const std::string& file);

}  // namespace swingspin::rig
