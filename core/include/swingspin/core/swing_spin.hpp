// Swing and spin of a vector under a rotation (essay, "Types of Rotation",
// and the derivation of a rotation from two frames, where R = R_SP * R_SW).
//
// Relative to a vector a (an anatomical axis, e.g. the humerus' long axis),
// any rotation R is a swing followed by a spin:
//   swing: the smallest rotation carrying a to b = R a, about the unit axis
//          (a x b)/|a x b| perpendicular to both, angle in [0, pi];
//   spin:  a rotation about the moved axis b, signed angle in (-pi, pi]
//          (right-hand rule about b);
//   R = spin * swing.
// This is the swing-twist split R = swing * twist (twist about a) read in
// the essay's order: spin = swing * twist * swing^-1 turns about
// swing(a) = b, by the same angle as the twist.
//
// The 180 degree swing (R a = -a): a rotation that reverses a is always a
// half-turn about some axis n perpendicular to a, so the swing is taken to
// be R itself (axis n, 180 degrees) and the spin is the identity. This
// rule is used when |w|^2 + (v . a)^2 <= kHalfTurnSwingTolerance^2 for
// R = w + v; close to it the spin angle is ill-conditioned (it is not
// continuous at the half-turn swing) though R = spin * swing always holds.
#pragma once

#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

inline constexpr double kHalfTurnSwingTolerance = 1e-12;

/// Default tolerance for classify(): swing or spin angles at or below it
/// count as zero (1e-9 rad = 5.7e-8 degrees, far below any measurement and
/// far above the rounding of double arithmetic on degree inputs).
inline constexpr double kKindToleranceRad = 1e-9;

/// The essay's types of rotation, as seen by a vector.
enum class RotationKind : std::uint8_t {
  identity,    ///< no rotation at all
  pure_spin,   ///< about the vector's own axis: the vector does not move
  pure_swing,  ///< about an axis perpendicular to the vector: no spin
  conical,     ///< about an oblique axis: the vector sweeps a cone (swing and spin)
};
std::string_view to_string(RotationKind kind) noexcept;

struct SwingSpin {
  Rotation swing = Rotation::identity();                 ///< R_SW, canonical (w >= 0)
  Rotation spin = Rotation::identity();                  ///< R_SP, canonical (w >= 0)
  Eigen::Vector3d axis_from = Eigen::Vector3d::UnitY();  ///< a, normalised
  Eigen::Vector3d axis_to = Eigen::Vector3d::UnitY();    ///< b = R a, normalised: the spin's axis
  double swing_angle_rad = 0.0;                          ///< in [0, pi]
  /// Unit axis of the swing (perpendicular to a and b); absent when the
  /// swing angle is zero.
  std::optional<Eigen::Vector3d> swing_axis;
  double spin_angle_rad = 0.0;  ///< in (-pi, pi], right-handed about axis_to
};

/// Splits R relative to `axis` (zero_length, non_finite on bad axis).
Result<SwingSpin> decompose(const Rotation& r, const Eigen::Vector3d& axis);

/// The essay's kind of R as seen by the decomposition's vector: identity
/// if both angles are within tolerance_rad of zero, pure_spin if only the
/// swing is, pure_swing if only the spin is, conical otherwise.
RotationKind classify(const SwingSpin& s, double tolerance_rad = kKindToleranceRad) noexcept;

/// Half-angle of the cone a vector sweeps under a rotation about `axis`:
/// the angle in [0, pi/2] between the rotation's axis line and the vector
/// (0 for pure spin, pi/2 for pure swing). Both arguments non-zero.
double cone_half_angle_rad(const Eigen::Vector3d& rotation_axis,
                           const Eigen::Vector3d& vector) noexcept;

}  // namespace swingspin
