// Where the shipped data folders are ("sequences", "rigs"): installed beside
// the executable (../share/swingspin/NAME from the running program), or else
// the source tree the program was built from.
#pragma once

#include <string>

namespace swingspin::rig {

/// The folder `name` ("sequences", "rigs"), as a path.
std::string data_path(const std::string& name);

}  // namespace swingspin::rig
