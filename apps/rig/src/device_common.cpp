#include "device_common.hpp"

#include <utility>

namespace swingspin::rig {

Result<std::optional<Eigen::Vector3d>> parse_world_up(std::string_view text) {
  if (text == "auto") {
    return std::optional<Eigen::Vector3d>();
  }
  if (text == "y" || text == "Y") {
    return std::optional<Eigen::Vector3d>(Eigen::Vector3d::UnitY());
  }
  if (text == "z" || text == "Z") {
    return std::optional<Eigen::Vector3d>(Eigen::Vector3d::UnitZ());
  }
  return Error{ErrorCode::parse, "--world-up " + std::string(text) +
                                     ": must be y, z or auto (the axis of the "
                                     "sensor's world that points up)"};
}

namespace detail {

Eigen::Vector3d device_up(const DeviceSourceOptions& o) {
  // A fused sensor's world is the earth's, Z up, whatever port it is on: a
  // simulated BNO055 on a pseudo-terminal reports it as a real one does.
  return o.up_world ? *o.up_world : Eigen::Vector3d::UnitZ();
}

std::function<Result<std::unique_ptr<drivers::ByteStream>>()> serial_opener(
    const drivers::SerialOptions& options) {
  return [options]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    auto p = drivers::open_serial(options);
    if (!p) {
      return p.error();
    }
    return std::unique_ptr<drivers::ByteStream>(std::move(p).value());
  };
}

std::string up_name(const Eigen::Vector3d& up) {
  return up.isApprox(Eigen::Vector3d::UnitZ()) ? "Z up" : "Y up";
}

std::string driver_detail(const std::string& message, const std::string& driver_name) {
  const std::string own = driver_name + ": ";
  return message.starts_with(own) ? message.substr(own.size()) : message;
}

}  // namespace detail
}  // namespace swingspin::rig
