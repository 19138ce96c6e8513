#include "swingspin/core/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "reach_detail.hpp"

namespace swingspin {
namespace {

using reach_detail::Candidate;

constexpr double kInf = std::numeric_limits<double>::infinity();
/// The damping at the singular pose itself (rad): the joint move that
/// costs as much as an orientation error of the same size there.
constexpr double kMaxDamping = 0.3;
/// Damped steps only for a target this close to the previous solution's
/// orientation (rad): a larger jump takes the closed form (the aligned
/// joints must turn for it anyway).
constexpr double kDampedReach_rad = 0.35;
/// Damped steps per sample (from the previous solution).
constexpr int kDampedIterations = 2;
/// The target's distance from the singular pose (sine of the angle
/// between the moved third axis and the first) below which its direction
/// is taken as noise: the aligned joints keep their place (sin 2 deg).
constexpr double kFamilyStartSin = 0.03489949670250097;
/// Descent from the previous clamped pose: first step and work bound.
constexpr double kClampStep_rad = 0.05;
constexpr int kClampBudget = 60;

JointAngles clamp_all(const RigDescription& rig, JointAngles a) noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    a[i] = std::clamp(a[i], rig.joints[i].min_rad, rig.joints[i].max_rad);
  }
  return a;
}

/// The joint axes in thorax coordinates at `a` (the spatial Jacobian's
/// columns for the angular velocity).
Eigen::Matrix3d jacobian(const Mechanism& m, const JointAngles& a) noexcept {
  const Rotation r1 = Rotation::from_unit_axis_angle(m.axes_thorax[0], a[0]);
  const Rotation r2 = Rotation::from_unit_axis_angle(m.axes_thorax[1], a[1]);
  Eigen::Matrix3d j;
  j.col(0) = m.axes_thorax[0];
  j.col(1) = r1 * m.axes_thorax[1];
  j.col(2) = (r1 * r2) * m.axes_thorax[2];
  return j;
}

double singular_measure(const Eigen::Matrix3d& j) noexcept {
  return j.col(2).cross(j.col(0)).norm();
}

/// The rotation vector of `target * current^-1` (thorax coordinates).
Eigen::Vector3d orientation_error(const Rotation& target, const Rotation& current) noexcept {
  const Rotation d = (target * current.inverse()).canonical();
  const Eigen::Vector3d v(d.x(), d.y(), d.z());
  const double s = v.norm();
  if (s < 1e-15) {
    return Eigen::Vector3d::Zero();
  }
  const double angle = 2.0 * std::atan2(s, d.w());
  return v * (angle / s);
}

/// Damped least-squares steps from `start`, within the limits.
JointAngles damped_steps(const RigDescription& rig, const Mechanism& m, const Rotation& target,
                         JointAngles a) noexcept {
  for (int it = 0; it < kDampedIterations; ++it) {
    const Eigen::Matrix3d j = jacobian(m, a);
    const double sigma = singular_measure(j);
    const double ratio = std::min(sigma / kNearSingularSin, 1.0);
    const double lambda2 = kMaxDamping * kMaxDamping * (1.0 - ratio * ratio);
    const Eigen::Vector3d e = orientation_error(target, forward_kinematics(m, a));
    const Eigen::Matrix3d jjt = j * j.transpose() + lambda2 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d dq = j.transpose() * jjt.inverse() * e;
    for (std::size_t i = 0; i < 3; ++i) {
      a[i] += dq[static_cast<Eigen::Index>(i)];
    }
    a = clamp_all(rig, a);
  }
  return a;
}

/// The share of the way to the closed form's aligned joints a near-singular
/// sample turns them along the singular family: 0 while the target is
/// within kFamilyStartSin of the singular pose (its direction there is
/// noise), 1 at kNearSingularSin (where the closed form takes over).
double family_share(double sigma) noexcept {
  return std::clamp((sigma - kFamilyStartSin) / (kNearSingularSin - kFamilyStartSin), 0.0, 1.0);
}

/// Turns joints 1 and 3 of `a` together along the singular family (the
/// motion that leaves the pose at the singular pose itself unchanged: the
/// third joint against the first when their axes are parallel there, with
/// it when antiparallel) by family_share(sigma) of the way from `a`'s
/// first joint to `closed`'s, within both joints' limits.
void turn_along_family(const RigDescription& rig, const JointAngles& closed, double sigma,
                       bool parallel, JointAngles& a) noexcept {
  const double k3 = parallel ? -1.0 : 1.0;
  double turn = family_share(sigma) * (closed[0] - a[0]);
  // Within joint 1's limits (closed[0] is) and joint 3's.
  const double lo3 = (rig.joints[2].min_rad - a[2]) * k3;
  const double hi3 = (rig.joints[2].max_rad - a[2]) * k3;
  turn = std::clamp(turn, std::min(lo3, hi3), std::max(lo3, hi3));
  a[0] += turn;
  a[2] += k3 * turn;
  a = clamp_all(rig, a);
}

}  // namespace

TrackIk track_ik(const RigDescription& rig, const Mechanism& m, const Rotation& target,
                 const JointAngles& previous_rad) noexcept {
  const IkSolutions ik = inverse_kinematics(m, target);
  Candidate best;
  if (ik.singular) {
    best = reach_detail::best_in_family(rig, *ik.singular, previous_rad);
  }
  for (std::size_t k = 0; k < ik.count; ++k) {
    JointAngles a{};
    bool ok = true;
    for (std::size_t i = 0; i < 3 && ok; ++i) {
      const JointSpec& jt = rig.joints[i];
      const std::optional<double> t =
          reach_detail::fit_to_limits(ik.solutions[k][i], jt.min_rad, jt.max_rad, previous_rad[i]);
      ok = t.has_value();
      a[i] = t.value_or(0.0);
    }
    if (ok) {
      const double c = reach_detail::cost(a, previous_rad);
      if (c < best.cost) {
        best = {a, c};
      }
    }
  }
  TrackIk out;
  if (best.cost < kInf) {
    // A target near a singular pose, a small step from the previous one:
    // the damped step instead of the closed form's turn of the aligned
    // joints.
    const Eigen::Matrix3d j_solution = jacobian(m, best.angles);
    const double sigma_solution = singular_measure(j_solution);
    JointAngles from = clamp_all(rig, previous_rad);
    if (sigma_solution < kNearSingularSin &&
        forward_kinematics(m, from).angular_distance_rad(target) < kDampedReach_rad) {
      turn_along_family(rig, best.angles, sigma_solution,
                        j_solution.col(2).dot(j_solution.col(0)) >= 0.0, from);
      const JointAngles a = damped_steps(rig, m, target, from);
      out.angles_rad = a;
      out.damped = true;
      out.distance_rad = forward_kinematics(m, a).angular_distance_rad(target);
      return out;
    }
    out.angles_rad = best.angles;
    return out;
  }
  // Out of reach: from the previous pose (continuity), and from the clamped
  // closed-form solutions (a better basin when the target jumped).
  JointAngles a = clamp_all(rig, previous_rad);
  double d = reach_detail::descend_to_nearest(rig, m, target, a, kClampStep_rad, kClampBudget);
  for (std::size_t k = 0; k < ik.count; ++k) {
    JointAngles s = ik.solutions[k];
    for (std::size_t i = 0; i < 3; ++i) {
      const double mid = 0.5 * (rig.joints[i].min_rad + rig.joints[i].max_rad);
      constexpr double kTwoPi = 2.0 * std::numbers::pi;
      s[i] += kTwoPi * std::round((mid - s[i]) / kTwoPi);
    }
    s = clamp_all(rig, s);
    const double ds =
        reach_detail::descend_to_nearest(rig, m, target, s, kClampStep_rad, kClampBudget);
    // Another basin only when clearly nearer (1 mrad): else stay continuous.
    if (ds < d - 1e-3) {
      a = s;
      d = ds;
    }
  }
  out.angles_rad = a;
  out.distance_rad = d;
  out.reachable = d <= kReachTolerance;
  return out;
}

OrientationTracker::OrientationTracker(const RigDescription& rig,
                                       const TrackingOptions& options) noexcept
    : rig_(rig), mechanism_(mechanism_of(rig)), options_(options) {
  options_.settle_time_s = std::max(options_.settle_time_s, 2.0 * options_.period_s);
  reset(clamp_all(rig_, JointAngles{}));
}

void OrientationTracker::reset(const JointAngles& at_rad) noexcept {
  x_ = clamp_all(rig_, at_rad);
  v_ = {};
  r_ = x_;
  rv_ = {};
  ik_ = TrackIk{};
  ik_.angles_rad = x_;
  has_target_ = false;
  has_speed_ = false;
  extrapolated_s_ = 0.0;
}

const TrackIk& OrientationTracker::set_target(const Rotation& target,
                                              double dt_since_last_s) noexcept {
  const JointAngles previous = has_target_ ? ik_.angles_rad : x_;
  const TrackIk next = track_ik(rig_, mechanism_, target, previous);
  const bool speed_ok = has_target_ && dt_since_last_s > 0.0 && dt_since_last_s <= 0.2;
  for (std::size_t i = 0; i < 3; ++i) {
    const double vmax = rig_.joints[i].max_speed_rad_s;
    if (speed_ok) {
      const double raw =
          std::clamp((next.angles_rad[i] - previous[i]) / dt_since_last_s, -vmax, vmax);
      if (has_speed_) {
        const double alpha = dt_since_last_s / (options_.velocity_filter_s + dt_since_last_s);
        rv_[i] += alpha * (raw - rv_[i]);
      } else {
        rv_[i] = raw;
      }
    } else {
      rv_[i] = 0.0;
    }
    r_[i] = std::clamp(next.angles_rad[i] + rv_[i] * options_.lead_s, rig_.joints[i].min_rad,
                       rig_.joints[i].max_rad);
  }
  has_speed_ = speed_ok;
  has_target_ = true;
  extrapolated_s_ = 0.0;
  ik_ = next;
  return ik_;
}

void OrientationTracker::hold() noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    const double ab = options_.brake_fraction * rig_.joints[i].max_accel_rad_s2;
    r_[i] = std::clamp(x_[i] + v_[i] * std::abs(v_[i]) / (2.0 * ab), rig_.joints[i].min_rad,
                       rig_.joints[i].max_rad);
    rv_[i] = 0.0;
  }
  has_speed_ = false;
  // The next sample starts from here (no speed estimate across the gap).
  has_target_ = false;
  ik_.angles_rad = r_;
}

const JointAngles& OrientationTracker::step() noexcept {
  const double dt = options_.period_s;
  // Holding, or past the extrapolation horizon: no speed fed forward (the
  // target stands, the joint comes to rest on it).
  const bool extrapolating = has_target_ && extrapolated_s_ < options_.max_extrapolation_s;
  if (extrapolating) {
    for (std::size_t i = 0; i < 3; ++i) {
      r_[i] = std::clamp(r_[i] + rv_[i] * dt, rig_.joints[i].min_rad, rig_.joints[i].max_rad);
    }
    extrapolated_s_ += dt;
  }
  // The correction speed for a distance `e` >= 0 to go: linear (time
  // constant T) near the target, then the braking parabola of `ab`, joined
  // with the same slope at e = ab T^2, so the deceleration it asks for is at
  // most `ab` everywhere (e / T^2 on the line, ab on the parabola).
  const double tc = options_.settle_time_s;
  auto correction_speed = [tc](double ab, double e) noexcept {
    const double e1 = ab * tc * tc;
    if (e <= e1) {
      return std::max(e, 0.0) / tc;
    }
    return std::sqrt(2.0 * ab * (e - 0.5 * e1));
  };
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig_.joints[i];
    const double amax = j.max_accel_rad_s2;
    const double ab = options_.brake_fraction * amax;
    const double vmax = j.max_speed_rad_s;
    const double feed = extrapolating ? rv_[i] : 0.0;
    // What is left after the feed-forward's own step: the correction
    // closes only that (else it would push by the extrapolated step twice).
    const double e = r_[i] - x_[i] - feed * dt;
    double v_des = feed + std::copysign(correction_speed(ab, std::abs(e)), e);
    // Within the speed limit, and able to brake before the range ends.
    v_des = std::clamp(v_des, -vmax, vmax);
    v_des = std::min(v_des, correction_speed(ab, j.max_rad - x_[i]));
    v_des = std::max(v_des, -correction_speed(ab, x_[i] - j.min_rad));
    const double a = std::clamp((v_des - v_[i]) / dt, -amax, amax);
    const double v_new = v_[i] + a * dt;
    double x_new = x_[i] + 0.5 * (v_[i] + v_new) * dt;
    double v_kept = v_new;
    if (x_new > j.max_rad || x_new < j.min_rad) {
      // Only reachable through rounding (the braking bound above keeps
      // the joint inside): stop on the limit.
      x_new = std::clamp(x_new, j.min_rad, j.max_rad);
      v_kept = 0.0;
    }
    x_[i] = x_new;
    v_[i] = v_kept;
  }
  return x_;
}

}  // namespace swingspin
