#include "swingspin/rig/data.hpp"

#include <filesystem>
#include <system_error>

namespace swingspin::rig {

std::string data_path(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed =
        (exe.parent_path() / ".." / "share" / "swingspin" / name).lexically_normal();
    if (std::filesystem::is_directory(installed, ec)) {
      return installed.string();
    }
  }
  return (std::filesystem::path(SWINGSPIN_SOURCE_DIR) / name).string();
}

}  // namespace swingspin::rig
