#include "swingspin/rig/data.hpp"

#include <filesystem>
#include <optional>
#include <system_error>

namespace swingspin::rig {
namespace {

// <prefix>/share/swingspin seen from the running executable (the relative
// path from the install's bin folder to its data folder, GNUInstallDirs);
// nullopt when /proc/self/exe cannot be read.
std::optional<std::filesystem::path> installed_data_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) {
    return std::nullopt;
  }
  return (exe.parent_path() / SWINGSPIN_DATA_FROM_BIN).lexically_normal();
}

}  // namespace

std::string data_path(const std::string& name) {
  if (const auto dir = installed_data_dir()) {
    std::error_code ec;
    const auto installed = *dir / name;
    if (std::filesystem::is_directory(installed, ec)) {
      return installed.string();
    }
  }
  return (std::filesystem::path(SWINGSPIN_SOURCE_DIR) / name).string();
}

std::string firmware_image_path(const std::string& file) {
  if (const auto dir = installed_data_dir()) {
    std::error_code ec;
    const auto installed = *dir / "firmware" / file;
    if (std::filesystem::is_regular_file(installed, ec)) {
      return installed.string();
    }
  }
  return (std::filesystem::path(SWINGSPIN_FIRMWARE_BUILD_DIR) / file).string();
}

}  // namespace swingspin::rig
