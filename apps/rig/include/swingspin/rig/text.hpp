// printf-style formatting into a std::string, for the messages and
// descriptions the rig layer and the command line write (the C++20 of
// Debian 12's GCC has no std::format).
#pragma once

#include <string>

namespace swingspin::rig {

/// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace swingspin::rig
