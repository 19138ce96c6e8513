#include "swingspin/rig/text.hpp"

#include <cstdarg>
#include <cstdio>

namespace swingspin::rig {

// va_list is an array type on x86-64; its decay into the v*printf calls is
// how the C interface is meant to be used.
// NOLINTBEGIN(cppcoreguidelines-pro-bounds-array-to-pointer-decay)
std::string format(const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  std::va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, copy);
  va_end(copy);
  std::string out(static_cast<std::size_t>(n > 0 ? n : 0), '\0');
  std::vsnprintf(out.data(), out.size() + 1, fmt, args);
  va_end(args);
  return out;
}
// NOLINTEND(cppcoreguidelines-pro-bounds-array-to-pointer-decay)

}  // namespace swingspin::rig
