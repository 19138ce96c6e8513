#include "swingspin/core/quaternion.hpp"

#include <cmath>

namespace swingspin {

Quaternion Quaternion::from_trig(double tensor, double angle_rad,
                                 const Eigen::Vector3d& unit_vector) noexcept {
  const Eigen::Vector3d v = tensor * std::sin(angle_rad) * unit_vector;
  return from_wxyz(tensor * std::cos(angle_rad), v.x(), v.y(), v.z());
}

Result<Quaternion> Quaternion::versor() const {
  if (!is_finite()) {
    return Error{ErrorCode::non_finite, "versor of a non-finite quaternion"};
  }
  const double t = tensor();
  if (t == 0.0) {
    return Error{ErrorCode::zero_length, "versor of the zero quaternion is undefined"};
  }
  if (!std::isfinite(t)) {
    return Error{ErrorCode::non_finite, "the tensor of the quaternion overflows"};
  }
  return Quaternion(Eigen::Quaterniond(q_.coeffs() / t));
}

Result<Quaternion> Quaternion::inverse() const {
  if (!is_finite()) {
    return Error{ErrorCode::non_finite, "inverse of a non-finite quaternion"};
  }
  const double t = tensor();
  if (t == 0.0) {
    return Error{ErrorCode::zero_length, "the zero quaternion has no inverse"};
  }
  if (!std::isfinite(t)) {
    return Error{ErrorCode::non_finite, "the tensor of the quaternion overflows"};
  }
  // conj(Q) / T^2, divided twice so that T^2 cannot overflow.
  const Quaternion inv = (1.0 / t) * ((1.0 / t) * conjugate());
  if (!inv.is_finite()) {
    return Error{ErrorCode::non_finite, "the inverse overflows"};
  }
  return inv;
}

double Quaternion::tensor() const noexcept {
  const double n = q_.norm();
  // The plain sum of squares over- or underflows outside about 1e-150..1e150.
  if (n > 1e-150 && n < 1e150) {
    return n;
  }
  return q_.coeffs().stableNorm();
}

TrigForm Quaternion::trig_form() const noexcept {
  const double vector_norm = Quaternion::pure(q_.vec()).tensor();
  TrigForm form{tensor(), std::atan2(vector_norm, q_.w()), std::nullopt};
  if (vector_norm > 0.0) {
    form.unit_vector = q_.vec() / vector_norm;
  }
  return form;
}

Result<Quaternion> divide_right(const Quaternion& b, const Quaternion& a) {
  auto a_inv = a.inverse();
  if (!a_inv) {
    return a_inv.error();
  }
  return b * *a_inv;
}

Result<Quaternion> divide_left(const Quaternion& a, const Quaternion& b) {
  auto a_inv = a.inverse();
  if (!a_inv) {
    return a_inv.error();
  }
  return *a_inv * b;
}

Result<Quaternion> ratio(const Eigen::Vector3d& beta, const Eigen::Vector3d& alpha) {
  if (!beta.allFinite() || !alpha.allFinite()) {
    return Error{ErrorCode::non_finite,
                 !alpha.allFinite() ? "alpha is not finite" : "beta is not finite"};
  }
  if (alpha.isZero(0.0)) {
    return Error{ErrorCode::zero_length, "alpha is the zero vector: it has no inverse"};
  }
  if (beta.isZero(0.0)) {
    return Error{ErrorCode::zero_length, "beta is the zero vector: the ratio has no angle"};
  }
  // The ratio is unchanged by scaling both vectors alike; scaling by alpha's
  // largest component keeps |alpha|^2 from under- or overflowing.
  const double scale = alpha.cwiseAbs().maxCoeff();
  auto q = divide_right(Quaternion::pure(beta / scale), Quaternion::pure(alpha / scale));
  if (q && !q->is_finite()) {
    return Error{ErrorCode::non_finite, "the ratio overflows"};
  }
  return q;
}

Result<Quaternion> euler_formula(const Quaternion& r, const Quaternion& s) {
  auto r_inv = r.inverse();
  if (!r_inv) {
    return r_inv.error();
  }
  return r * s * *r_inv;
}

}  // namespace swingspin
