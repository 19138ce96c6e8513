// Internal to core: assembling a SwingSpin from its parts.
#pragma once

#include "swingspin/core/swing_spin.hpp"

namespace swingspin::detail {

/// Rotation::between for unit, finite a and b (no checks).
Rotation between_unit(const Eigen::Vector3d& a, const Eigen::Vector3d& b) noexcept;

/// swing carries unit a to unit b; the spin is the rotation about b with
/// half-angle cosine `spin_w` and sine `spin_p` (a unit pair). Canonicalises
/// both and gives the spin angle in (-pi, pi].
SwingSpin make_swing_spin(const Rotation& swing, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          double spin_w, double spin_p) noexcept;

}  // namespace swingspin::detail
