#include "swingspin/core/frame_solve.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "numeric.hpp"
#include "swingspin/core/swing_spin_detail.hpp"

namespace swingspin {
namespace {

/// The frame axis whose image is least reversed (the largest cosine
/// between an axis and its image; `first` when none beats -2): the axis a
/// half-turn swing of another is derived through.
FrameAxis least_reversed_axis(const Frame& from, const Frame& to, FrameAxis first) noexcept {
  FrameAxis best = first;
  double best_dot = -2.0;
  for (const FrameAxis j : {FrameAxis::F1, FrameAxis::F2, FrameAxis::F3}) {
    const double d = from.axis(j).normalized().dot(to.axis(j).normalized());
    if (d > best_dot) {
      best_dot = d;
      best = j;
    }
  }
  return best;
}

/// 1 + a.b below this (a swing within about 0.08 deg of a half-turn) takes
/// the half-turn route.
constexpr double kNearHalfTurnSwing = 1e-6;

FrameAxis next_axis(FrameAxis k) noexcept {
  switch (k) {
    case FrameAxis::F1:
      return FrameAxis::F2;
    case FrameAxis::F2:
      return FrameAxis::F3;
    case FrameAxis::F3:
      break;
  }
  return FrameAxis::F1;
}

double residual_rms(const Rotation& r, const Eigen::Ref<const Eigen::Matrix3Xd>& from,
                    const Eigen::Ref<const Eigen::Matrix3Xd>& to) noexcept {
  const Eigen::Matrix3d m = r.matrix();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < from.cols(); ++i) {
    sum += (m * from.col(i) - to.col(i)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(from.cols()));
}

/// The essay's derivation with swing axis k: the swing of Fk onto Fk', then
/// the spin about Fk' that brings the next axis home.
struct Derivation {
  Rotation swing;
  Eigen::Vector3d b;  // unit Fk'
  double spin_w;      // half-angle cosine and sine of the spin about b
  double spin_p;
  Rotation rotation;  // spin * swing
};

Derivation derive(const Frame& from, const Frame& to, FrameAxis k) noexcept {
  const Eigen::Vector3d a = from.axis(k).normalized();
  const Eigen::Vector3d b = to.axis(k).normalized();
  const Rotation swing = detail::between_unit(a, b);
  const FrameAxis m = next_axis(k);
  const Eigen::Vector3d intermediate_m = swing.apply(from.axis(m));
  const Eigen::Vector3d p_i = intermediate_m - intermediate_m.dot(b) * b;
  const Eigen::Vector3d p_t = to.axis(m) - to.axis(m).dot(b) * b;
  // The half-angle of the spin from c = |p_i||p_t| cos and s = |p_i||p_t| sin
  // of its angle, without trigonometry: (n + c, s) or (|s|, sign(s)(n - c)).
  const double c = p_i.dot(p_t);
  const double s = b.dot(p_i.cross(p_t));
  const double n = std::sqrt(p_i.squaredNorm() * p_t.squaredNorm());
  double w = c >= 0.0 ? n + c : std::abs(s);
  double p = c >= 0.0 ? s : std::copysign(n - c, s);
  const double len = std::sqrt(w * w + p * p);
  w /= len;
  p /= len;
  const Rotation spin = Rotation::from_unit(Eigen::Quaterniond(w, p * b.x(), p * b.y(), p * b.z()));
  return {swing, b, w, p, spin * swing};
}

Eigen::Matrix3d polar_factor_newton(const Eigen::Matrix3d& b) noexcept {
  // Higham (1986), eq. (3.1) with the Frobenius-norm scaling of sec. 3.
  // Quadratic convergence; the scaling is dropped once the iterate is
  // close, as Higham advises.
  Eigen::Matrix3d x = b;
  bool scale = true;
  for (int iter = 0; iter < 40; ++iter) {
    const Eigen::Matrix3d x_inv_t = x.inverse().transpose();
    double gamma = 1.0;
    if (scale) {
      gamma = std::sqrt(std::sqrt(x_inv_t.squaredNorm() / x.squaredNorm()));
    }
    const Eigen::Matrix3d next = 0.5 * (gamma * x + x_inv_t / gamma);
    const double delta = (next - x).norm();
    x = next;
    if (delta < 1e-2) {
      scale = false;
    }
    if (delta <= 1e-15) {
      break;
    }
  }
  return x;
}

}  // namespace

Result<BestFit> best_fit_rotation(const Eigen::Ref<const Eigen::Matrix3Xd>& from,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& to) {
  const Eigen::Matrix3d b = to * from.transpose();
  if (!b.allFinite()) {
    return Error{ErrorCode::non_finite, "best fit: vectors overflow"};
  }
  const double b_norm = b.norm();
  const double det = b.determinant();
  Eigen::Matrix3d r;
  // A positive, well-conditioned det B: the polar factor is the answer.
  if (det > 1e-9 * b_norm * b_norm * b_norm) {
    r = polar_factor_newton(b);
  } else {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Vector3d& sigma = svd.singularValues();
    if (!(sigma(1) > 1e-12 * sigma(0))) {
      return Error{ErrorCode::zero_length,
                   "best fit: the vectors are (nearly) collinear and do not fix a rotation"};
    }
    const double d = (svd.matrixU() * svd.matrixV().transpose()).determinant() > 0.0 ? 1.0 : -1.0;
    r = svd.matrixU() * Eigen::Vector3d(1.0, 1.0, d).asDiagonal() * svd.matrixV().transpose();
  }
  const Rotation rotation = Rotation::from_unit(Eigen::Quaterniond(r).normalized()).canonical();
  return BestFit{rotation, residual_rms(rotation, from, to)};
}

bool congruent(const Frame& a, const Frame& b, double tolerance) noexcept {
  // Each length agrees relatively, and each angle's cosine absolutely, so
  // that one long axis does not hide the errors of the short ones.
  const Eigen::Matrix3d ma = a.matrix();
  const Eigen::Matrix3d mb = b.matrix();
  Eigen::Vector3d na;
  Eigen::Vector3d nb;
  for (Eigen::Index i = 0; i < 3; ++i) {
    na(i) = detail::safe_norm(ma.col(i));
    nb(i) = detail::safe_norm(mb.col(i));
    if (!(std::abs(na(i) - nb(i)) <= tolerance * std::max(na(i), nb(i)))) {
      return false;
    }
  }
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index j = i + 1; j < 3; ++j) {
      const double ca = (ma.col(i) / na(i)).dot(ma.col(j) / na(j));
      const double cb = (mb.col(i) / nb(i)).dot(mb.col(j) / nb(j));
      if (!(std::abs(ca - cb) <= tolerance)) {
        return false;
      }
    }
  }
  return true;
}

namespace {

/// solve_frames on frames already checked and scaled to unit size.
Result<FrameSolution> solve_scaled(const Frame& from, const Frame& to,
                                   const SolveOptions& options) {
  const FrameAxis k = options.axis;
  const Eigen::Vector3d a = from.axis(k).normalized();
  const Eigen::Matrix3d m_from = from.matrix();
  const Eigen::Matrix3d m_to = to.matrix();

  if (!congruent(from, to, options.congruence_tolerance)) {
    auto fit = best_fit_rotation(m_from, m_to);
    if (!fit) {
      return fit.error();
    }
    auto split = decompose(fit->rotation, a);
    if (!split) {
      return split.error();
    }
    return FrameSolution{fit->rotation, *split, from.rotated(split->swing), false,
                         fit->residual_rms};
  }

  const Eigen::Vector3d b = to.axis(k).normalized();
  if (a.dot(b) < -1.0 + kNearHalfTurnSwing) {
    // A half-turn swing of Fk: its axis is not fixed by Fk alone, and near
    // it the swing's axis loses digits. Derive R through the axis that is
    // least reversed, then split it by decompose (and its half-turn rule).
    const FrameAxis best = least_reversed_axis(from, to, k);
    const Rotation r = derive(from, to, best).rotation.canonical();
    auto split = decompose(r, a);
    if (!split) {
      return split.error();
    }
    return FrameSolution{r, *split, from.rotated(split->swing), true,
                         residual_rms(r, m_from, m_to)};
  }
  const Derivation d = derive(from, to, k);
  const Rotation r = d.rotation.canonical();
  return FrameSolution{r, detail::make_swing_spin(d.swing, a, d.b, d.spin_w, d.spin_p),
                       from.rotated(d.swing), true, residual_rms(r, m_from, m_to)};
}

}  // namespace

namespace {

/// What one pass over a frame measures: its vectors as columns, their
/// squared lengths, lengths and inverse lengths, and its triple product.
struct FrameMeasure {
  Eigen::Matrix3d m;
  Eigen::Vector3d length2;
  Eigen::Vector3d length;
  Eigen::Vector3d inv_length;
  double triple = 0.0;
};

/// Measures a frame whose every vector's length lies within 1e-50..1e50
/// (then no product below, up to the sixth power of a length, can over- or
/// underflow); false otherwise (including non-finite components and zero
/// vectors).
bool measure(const Frame& f, FrameMeasure* out) noexcept {
  out->m = f.matrix();
  out->length2 = out->m.colwise().squaredNorm().transpose();
  // x * 0 is 0 for finite x and NaN otherwise; a NaN fails the range test.
  const double zero = (out->m.array() * 0.0).sum();
  if (!(out->length2.minCoeff() + zero >= 1e-100 && out->length2.maxCoeff() <= 1e100)) {
    return false;
  }
  out->length = out->length2.cwiseSqrt();
  out->inv_length = out->length.cwiseInverse();
  out->triple = f.F1.dot(f.F2.cross(f.F3));
  return true;
}

/// The swing, the spin (its half-angle cosine w and sine p about b) and
/// R = spin * swing of the essay's derivation, for unit a = Fk / |Fk| and
/// b = Fk' / |Fk'| away from the half-turn; also the intermediate frame.
struct Steps {
  Rotation swing;
  double spin_w;
  double spin_p;
  Rotation spin;
  Rotation rotation;
  Eigen::Matrix3d intermediate;
};

Steps two_steps(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Matrix3d& m_from,
                const Eigen::Vector3d& to_m, Eigen::Index m) noexcept {
  const Rotation swing = detail::between_unit(a, b);
  const Eigen::Matrix3d intermediate = swing.matrix() * m_from;
  const Eigen::Vector3d p_i = intermediate.col(m) - intermediate.col(m).dot(b) * b;
  const Eigen::Vector3d p_t = to_m - to_m.dot(b) * b;
  // As derive(): the spin's half-angle from c and s without trigonometry.
  const double c = p_i.dot(p_t);
  const double s = b.dot(p_i.cross(p_t));
  const double n = std::sqrt(p_i.squaredNorm() * p_t.squaredNorm());
  double w = c >= 0.0 ? n + c : std::abs(s);
  double p = c >= 0.0 ? s : std::copysign(n - c, s);
  const double inv = 1.0 / std::sqrt(w * w + p * p);
  w *= inv;
  p *= inv;
  const Rotation spin = Rotation::from_unit(Eigen::Quaterniond(w, p * b.x(), p * b.y(), p * b.z()));
  return {swing, w, p, spin, spin * swing, intermediate};
}

/// solve_frames for congruent frames of ordinary size away from the
/// half-turn swing, in one pass: the checks, the congruence test and the
/// derivation share the frames' lengths. nullopt sends every other case
/// (errors included) down the general route, which decides them alike.
std::optional<FrameSolution> solve_common(const Frame& from, const Frame& to,
                                          const SolveOptions& options) noexcept {
  FrameMeasure f;
  FrameMeasure t;
  if (!measure(from, &f) || !measure(to, &t)) {
    return std::nullopt;
  }
  // check_frame's non-coplanarity and handedness.
  const double non_coplanar_from = std::abs(f.triple) * f.inv_length.prod();
  const double non_coplanar_to = std::abs(t.triple) * t.inv_length.prod();
  if (!(non_coplanar_from > kCoplanarTolerance && non_coplanar_to > kCoplanarTolerance) ||
      (f.triple > 0.0) != (t.triple > 0.0)) {
    return std::nullopt;
  }
  // congruent(): each length relatively, each angle's cosine absolutely.
  const double tol = options.congruence_tolerance;
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (!(std::abs(f.length(i) - t.length(i)) <= tol * std::max(f.length(i), t.length(i)))) {
      return std::nullopt;
    }
  }
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index j = i + 1; j < 3; ++j) {
      const double cf = f.m.col(i).dot(f.m.col(j)) * (f.inv_length(i) * f.inv_length(j));
      const double ct = t.m.col(i).dot(t.m.col(j)) * (t.inv_length(i) * t.inv_length(j));
      if (!(std::abs(cf - ct) <= tol)) {
        return std::nullopt;
      }
    }
  }
  const auto k = static_cast<Eigen::Index>(options.axis);
  const Eigen::Vector3d a = f.m.col(k) * f.inv_length(k);
  const Eigen::Vector3d b = t.m.col(k) * t.inv_length(k);
  if (a.dot(b) < -1.0 + kNearHalfTurnSwing) {
    return std::nullopt;
  }
  const Eigen::Index m = static_cast<Eigen::Index>(next_axis(options.axis));
  const Steps steps = two_steps(a, b, f.m, t.m.col(m), m);
  const Rotation r = steps.rotation.canonical();
  return FrameSolution{
      r, detail::make_swing_spin(steps.swing, a, b, steps.spin_w, steps.spin_p),
      Frame{steps.intermediate.col(0), steps.intermediate.col(1), steps.intermediate.col(2)}, true,
      residual_rms(r, f.m, t.m)};
}

}  // namespace

ValidatedSolution solve_validated_frames(const Frame& from, const Frame& to,
                                         FrameAxis axis) noexcept {
  const Eigen::Vector3d a = from.axis(axis).normalized();
  const Eigen::Vector3d b = to.axis(axis).normalized();
  if (a.dot(b) < -1.0 + kNearHalfTurnSwing) {
    // solve_frames' half-turn route: R through the least reversed axis,
    // split by decompose's rule (a valid axis: decompose cannot fail).
    const FrameAxis best = least_reversed_axis(from, to, axis);
    const Rotation r = derive(from, to, best).rotation.canonical();
    const auto split = decompose(r, a);
    if (!split) {
      return {r, r, Rotation::identity()};
    }
    return {r, split->swing, split->spin};
  }
  const FrameAxis next = next_axis(axis);
  const Eigen::Vector3d& f_m = from.axis(next);
  const Eigen::Vector3d& t_m = to.axis(next);
  const double c = a.dot(b);
  const Eigen::Vector3d u = a.cross(b);
  // The swing, the smallest turn from a to b: (1 + c, a x b) / sqrt(2 (1 + c)),
  // whose matrix is c I + [u]x + u u^T / (1 + c) with u = a x b (below
  // c = -0.9 the general formula of Rotation::between keeps the digits).
  const double k_sw = c > -0.9 ? 1.0 / std::sqrt(2.0 * (1.0 + c)) : 0.0;
  const Rotation swing = c > -0.9 ? Rotation::from_unit(Eigen::Quaterniond(
                                        k_sw * (1.0 + c), k_sw * u.x(), k_sw * u.y(), k_sw * u.z()))
                                  : detail::between_unit(a, b);
  const Eigen::Vector3d moved =
      c > -0.9 ? Eigen::Vector3d(c * f_m + u.cross(f_m) + (u.dot(f_m) / (1.0 + c)) * u)
               : swing.apply(f_m);
  // The spin about b that brings the next axis home, from c_s = p_i . p_t
  // and s_s = b . (p_i x p_t) for p_i, p_t the moved and the final next axis
  // across b. Since p_t is across b, c_s = moved . p_t and
  // s_s = moved . (p_t x b); and since the swing carries a to b,
  // moved . b = f_m . a, so |p_i|^2 = |f_m|^2 - (f_m . a)^2 is known before
  // the swing (unless f_m is within about half a degree of a, where that
  // difference loses digits and p_i is formed).
  const Eigen::Vector3d p_t = t_m - t_m.dot(b) * b;
  const double fa = f_m.dot(a);
  const double f2 = f_m.squaredNorm();
  double p_i2 = f2 - fa * fa;
  if (p_i2 < 1e-4 * f2) {
    p_i2 = (moved - moved.dot(b) * b).squaredNorm();
  }
  const double cs = moved.dot(p_t);
  const double ss = moved.dot(p_t.cross(b));
  const double n = std::sqrt(p_i2 * p_t.squaredNorm());
  double w = cs >= 0.0 ? n + cs : std::abs(ss);
  double p = cs >= 0.0 ? ss : std::copysign(n - cs, ss);
  // R = spin * swing, the spin's normalisation applied to the product (it
  // is computed beside it). A product of unit quaternions is unit to
  // rounding: no further normalisation.
  const double inv = 1.0 / std::sqrt(w * w + p * p);
  const Eigen::Quaterniond r =
      Eigen::Quaterniond(w, p * b.x(), p * b.y(), p * b.z()) * swing.eigen();
  w *= inv;
  p *= inv;
  // w >= 0 here; a half-turn spin (w = 0) is taken as +pi, as solve_frames'.
  if (w <= 1e-15 && p < 0.0) {
    w = 0.0;
    p = -p;
  }
  const Rotation spin = Rotation::from_unit(Eigen::Quaterniond(w, p * b.x(), p * b.y(), p * b.z()));
  return {Rotation::from_unit(Eigen::Quaterniond(r.coeffs() * inv)).canonical(), swing.canonical(),
          spin.canonical()};
}

Result<FrameSolution> solve_frames(const Frame& from, const Frame& to,
                                   const SolveOptions& options) {
  if (auto solution = solve_common(from, to, options)) {
    return *std::move(solution);
  }
  auto check_from = check_frame(from, "from");
  if (!check_from) {
    return check_from.error();
  }
  auto check_to = check_frame(to, "to");
  if (!check_to) {
    return check_to.error();
  }
  if (check_from->right_handed != check_to->right_handed) {
    return Error{ErrorCode::reflection, std::string("frames differ in handedness (from is ") +
                                            (check_from->right_handed ? "right" : "left") +
                                            "-handed, to is " +
                                            (check_to->right_handed ? "right" : "left") +
                                            "-handed): only a reflection maps one onto the other"};
  }
  // The rotation does not change when both frames are scaled alike; unit
  // scale keeps every product below in range whatever units the frames
  // are in (the residual is scaled back).
  const double scale =
      std::max(from.matrix().cwiseAbs().maxCoeff(), to.matrix().cwiseAbs().maxCoeff());
  const Frame from_s{from.F1 / scale, from.F2 / scale, from.F3 / scale};
  const Frame to_s{to.F1 / scale, to.F2 / scale, to.F3 / scale};
  auto solution = solve_scaled(from_s, to_s, options);
  if (!solution) {
    return solution;
  }
  solution->residual_rms *= scale;
  solution->intermediate = from.rotated(solution->swing_spin.swing);
  const Eigen::Vector4d q = solution->rotation.eigen().coeffs();
  if (!q.allFinite() || !std::isfinite(solution->residual_rms) ||
      !solution->intermediate.matrix().allFinite()) {
    return Error{ErrorCode::non_finite, "the frames are too far apart in size to be solved"};
  }
  return solution;
}

}  // namespace swingspin
