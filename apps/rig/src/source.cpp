#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

std::string_view to_string(SourceKind kind) noexcept {
  switch (kind) {
    case SourceKind::simulated:
      return "simulated";
    case SourceKind::bno055:
      return "bno055";
    case SourceKind::hid:
      return "hid";
    case SourceKind::replay:
      return "replay";
    case SourceKind::bridge:
      return "bridge";
    case SourceKind::remote:
      return "mqtt";
  }
  return "unknown";
}

Rotation nominal_world_thorax(const Eigen::Vector3d& up_world) noexcept {
  // between() fails only for a zero or non-finite vector; the callers'
  // up_world is a unit axis.
  Result<Rotation> r = Rotation::between(Eigen::Vector3d::UnitY(), up_world);
  return r ? *r : Rotation::identity();
}
}  // namespace swingspin::rig
