// Frames of reference and framed vectors (essay, "Orientation" and "Framed
// Vectors"): a frame is three non-coplanar vectors F1, F2, F3 fixed to an
// anatomical object (not necessarily unit nor perpendicular); a framed
// vector adds its location L and its extension E. The three kinds of
// movement are translation, rotation and rescaling (essay, "Changes in the
// Components of Framed Vectors with Movements").
//
// Member names follow the essay (L, E, F1, F2, F3). Value types; all
// movements are noexcept and allocation-free.
#pragma once

#include <string_view>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin {

enum class FrameAxis : std::uint8_t { F1 = 0, F2 = 1, F3 = 2 };

/// "F1", "F2" or "F3" -> FrameAxis; unknown_axis otherwise.
Result<FrameAxis> parse_frame_axis(std::string_view name);
std::string_view to_string(FrameAxis axis) noexcept;

struct Frame {
  Eigen::Vector3d F1;
  Eigen::Vector3d F2;
  Eigen::Vector3d F3;

  /// The frame whose vectors are i, j, k.
  static Frame standard() noexcept {
    return {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  }

  [[nodiscard]] const Eigen::Vector3d& axis(FrameAxis a) const noexcept;
  [[nodiscard]] Eigen::Vector3d& axis(FrameAxis a) noexcept;
  /// The frame vectors as the columns of a matrix [F1 F2 F3].
  [[nodiscard]] Eigen::Matrix3d matrix() const noexcept;
  /// Every vector turned by Euler's formula.
  [[nodiscard]] Frame rotated(const Rotation& r) const noexcept;
  /// The triple product F1 . (F2 x F3): > 0 right-handed, < 0 left-handed.
  [[nodiscard]] double triple_product() const noexcept;
};

/// What check_frame measured of a valid frame.
struct FrameCheck {
  /// |F1 . (F2 x F3)| / (|F1| |F2| |F3|), in (0, 1]: 1 for perpendicular
  /// vectors, 0 for coplanar ones.
  double non_coplanarity;
  bool right_handed;
};

/// Frames whose non-coplanarity is at or below this are coplanar_frame.
inline constexpr double kCoplanarTolerance = 1e-9;

/// Validates a frame: finite (non_finite), no zero vector (zero_length),
/// not coplanar (coplanar_frame). `where` names the frame in messages
/// (e.g. "from").
Result<FrameCheck> check_frame(const Frame& frame, std::string_view where);

struct FramedVector {
  Eigen::Vector3d L = Eigen::Vector3d::Zero();  ///< location
  Eigen::Vector3d E = Eigen::Vector3d::Zero();  ///< extension
  Frame F = Frame::standard();                  ///< frame of reference

  /// Rotation about the origin: S' = R S R^-1 on L, E and the frame.
  [[nodiscard]] FramedVector rotated(const Rotation& r) const noexcept;
  /// Rotation about the axis through `center`: L' = c + R (L - c) R^-1;
  /// E and the frame turn as free vectors.
  [[nodiscard]] FramedVector rotated_about(const Rotation& r,
                                           const Eigen::Vector3d& center) const noexcept;
  /// Translation moves L only.
  [[nodiscard]] FramedVector translated(const Eigen::Vector3d& offset) const noexcept;
  /// Uniform rescaling: E grows by `factor`; L and the frame are unchanged
  /// (the essay: rescaling always changes the extension, usually not the
  /// location, never the frame).
  [[nodiscard]] FramedVector rescaled(double factor) const noexcept;
  /// Rescaling along the object's own frame: writing E = a F1 + b F2 + c F3,
  /// each component is scaled by its factor. Precondition: a valid frame.
  [[nodiscard]] FramedVector rescaled_along_frame(const Eigen::Vector3d& factors) const noexcept;
  /// Location of the tip of the extension, L + E.
  [[nodiscard]] Eigen::Vector3d tip() const noexcept { return L + E; }
};

/// Validates a framed vector (the frame as check_frame, and L and E finite).
Result<FrameCheck> check_framed_vector(const FramedVector& fv, std::string_view where);

}  // namespace swingspin
