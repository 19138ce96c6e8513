// Internal to core: assembling a SwingSpin from its parts.
#pragma once

#include "swingspin/core/swing_spin.hpp"

namespace swingspin::detail {

/// swing carries unit a to unit b; the spin turns spin_angle_rad about b.
/// Canonicalises both and wraps the angle into (-pi, pi].
SwingSpin make_swing_spin(const Rotation& swing, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          double spin_angle_rad) noexcept;

}  // namespace swingspin::detail
