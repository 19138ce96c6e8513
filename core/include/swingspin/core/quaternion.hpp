// Quaternions as the essay defines them ("Introduction to Quaternion
// Analysis", section "The Definition of Quaternions"): Q = a + b i + c j + d k,
// not necessarily of unit tensor. Unit quaternions used as rotations are a
// separate type, Rotation (rotation.hpp), whose invariant is checked.
//
// Storage is Eigen::Quaterniond (which keeps x, y, z, w in memory); every
// factory and accessor here is w first, and that order never leaks.
//
// Threading: value type, no shared state. All operations are noexcept and
// allocation-free.
#pragma once

#include <array>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "swingspin/core/result.hpp"

namespace swingspin {

/// The trigonometric form Q = T (cos phi + sin phi v) (essay, "The
/// Trigonometric Form of a Quaternion").
struct TrigForm {
  double tensor = 0.0;     ///< T = |Q| >= 0
  double angle_rad = 0.0;  ///< phi in [0, pi]; the angle of the quaternion
  /// v, the unit vector of the quaternion; absent when the vector part is
  /// zero (Q real), where it is undefined.
  std::optional<Eigen::Vector3d> unit_vector;
};

class Quaternion {
 public:
  /// a + b i + c j + d k, written w first.
  static Quaternion from_wxyz(double w, double x, double y, double z) noexcept {
    return Quaternion(Eigen::Quaterniond(w, x, y, z));
  }
  static Quaternion from_wxyz(const std::array<double, 4>& wxyz) noexcept {
    return from_wxyz(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  }
  /// A real number a (a + 0i + 0j + 0k).
  static Quaternion real(double a) noexcept { return from_wxyz(a, 0.0, 0.0, 0.0); }
  /// A vector as a pure quaternion: x i + y j + z k (essay: vectors are
  /// quaternions with a zero real part).
  static Quaternion pure(const Eigen::Vector3d& v) noexcept {
    return from_wxyz(0.0, v.x(), v.y(), v.z());
  }
  /// T (cos phi + sin phi v). `unit_vector` is used as given (pass a unit
  /// vector to get a quaternion of tensor T).
  static Quaternion from_trig(double tensor, double angle_rad,
                              const Eigen::Vector3d& unit_vector) noexcept;
  static Quaternion from_eigen(const Eigen::Quaterniond& q) noexcept { return Quaternion(q); }

  [[nodiscard]] double w() const noexcept { return q_.w(); }
  [[nodiscard]] double x() const noexcept { return q_.x(); }
  [[nodiscard]] double y() const noexcept { return q_.y(); }
  [[nodiscard]] double z() const noexcept { return q_.z(); }
  /// The real (scalar) part a.
  [[nodiscard]] double real_part() const noexcept { return q_.w(); }
  /// The vector of the quaternion, b i + c j + d k.
  [[nodiscard]] Eigen::Vector3d vec() const noexcept { return q_.vec(); }
  [[nodiscard]] std::array<double, 4> wxyz() const noexcept {
    return {q_.w(), q_.x(), q_.y(), q_.z()};
  }
  [[nodiscard]] const Eigen::Quaterniond& eigen() const noexcept { return q_; }

  [[nodiscard]] bool is_finite() const noexcept { return q_.coeffs().allFinite(); }
  /// True when the real part is exactly zero (a vector).
  [[nodiscard]] bool is_pure() const noexcept { return q_.w() == 0.0; }

  /// Sum and difference: like components added (essay, "Definition").
  friend Quaternion operator+(const Quaternion& a, const Quaternion& b) noexcept {
    return Quaternion(Eigen::Quaterniond(a.q_.coeffs() + b.q_.coeffs()));
  }
  friend Quaternion operator-(const Quaternion& a, const Quaternion& b) noexcept {
    return Quaternion(Eigen::Quaterniond(a.q_.coeffs() - b.q_.coeffs()));
  }
  friend Quaternion operator-(const Quaternion& a) noexcept {
    return Quaternion(Eigen::Quaterniond(-a.q_.coeffs()));
  }
  /// The Hamilton product; not commutative (i * j = k, j * i = -k).
  friend Quaternion operator*(const Quaternion& a, const Quaternion& b) noexcept {
    return Quaternion(a.q_ * b.q_);
  }
  friend Quaternion operator*(double s, const Quaternion& a) noexcept {
    return Quaternion(Eigen::Quaterniond(s * a.q_.coeffs()));
  }
  friend Quaternion operator*(const Quaternion& a, double s) noexcept { return s * a; }

  /// a - b i - c j - d k.
  [[nodiscard]] Quaternion conjugate() const noexcept { return Quaternion(q_.conjugate()); }
  /// The tensor T = sqrt(a^2 + b^2 + c^2 + d^2) (the essay's name for the norm).
  /// Free of intermediate over- and underflow.
  [[nodiscard]] double tensor() const noexcept;
  /// The versor Q / T (the unit quaternion of Q). zero_length for Q = 0,
  /// non_finite for a non-finite Q.
  [[nodiscard]] Result<Quaternion> versor() const;
  /// Q^-1 = conj(Q) / T^2, so that Q * Q^-1 = Q^-1 * Q = 1. zero_length for
  /// Q = 0, non_finite for a non-finite Q.
  [[nodiscard]] Result<Quaternion> inverse() const;
  /// T, phi and v of Q = T (cos phi + sin phi v).
  [[nodiscard]] TrigForm trig_form() const noexcept;

  /// Component-wise comparison within an absolute tolerance (q and -q differ).
  [[nodiscard]] bool is_near(const Quaternion& other, double tolerance) const noexcept {
    return (q_.coeffs() - other.q_.coeffs()).cwiseAbs().maxCoeff() <= tolerance;
  }

 private:
  explicit Quaternion(const Eigen::Quaterniond& q) noexcept : q_(q) {}
  Eigen::Quaterniond q_;
};

/// Right division b / a = b * a^-1 (the essay's preferred form of a ratio).
Result<Quaternion> divide_right(const Quaternion& b, const Quaternion& a);
/// Left division a^-1 * b (the essay's q', with a * q' = b).
Result<Quaternion> divide_left(const Quaternion& a, const Quaternion& b);

/// The ratio of two vectors, q = beta / alpha = beta * alpha^-1 (essay,
/// "Rotations and Quaternions"): its tensor is |beta| / |alpha|, its angle
/// the angle from alpha to beta in [0, pi], its unit vector perpendicular to
/// both (alpha x beta, right-handed), so that q * alpha = beta (plain
/// multiplication: alpha lies in the plane perpendicular to the vector of q).
/// zero_length if either vector is zero; non_finite for non-finite input.
Result<Quaternion> ratio(const Eigen::Vector3d& beta, const Eigen::Vector3d& alpha);

/// Euler's formula S' = R S R^-1 in full quaternion arithmetic, for any
/// non-zero R (its tensor cancels). Returns the full quaternion result; for a
/// pure S it is pure. This is the slow literal form; Rotation::apply is the
/// fast one for unit R.
Result<Quaternion> euler_formula(const Quaternion& r, const Quaternion& s);

}  // namespace swingspin
