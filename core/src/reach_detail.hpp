// Helpers of the reach computations shared by reach.cpp (the planner's IK
// within limits) and tracking.cpp (the mirror's continuous IK): fitting an
// angle into a joint's range modulo 2 pi, the joint-space cost, the best
// member of a singular family, and the bounded projected descent towards
// the nearest reachable orientation. All noexcept and allocation-free.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"

namespace swingspin::reach_detail {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The representative of angle (mod 2 pi) within [lo, hi] nearest to
/// `near`, or nullopt when none lies within.
inline std::optional<double> fit_to_limits(double angle, double lo, double hi,
                                           double near) noexcept {
  std::optional<double> best;
  for (int k = -3; k <= 3; ++k) {
    const double a = angle + kTwoPi * k;
    // A target on a limit may compute a rounding beyond it: within 1e-7 rad
    // it is taken as on the limit (and clamped there).
    if (a >= lo - 1e-7 && a <= hi + 1e-7) {
      if (!best || std::abs(a - near) < std::abs(*best - near)) {
        best = std::clamp(a, lo, hi);
      }
    }
  }
  return best;
}

inline double cost(const JointAngles& a, const JointAngles& b) noexcept {
  double c = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    c += (a[i] - b[i]) * (a[i] - b[i]);
  }
  return c;
}

struct Candidate {
  JointAngles angles{};
  double cost = kInf;
};

/// Best member of a singular family within the limits.
inline Candidate best_in_family(const RigDescription& rig, const SingularFamily& f,
                                const JointAngles& current) noexcept {
  Candidate best;
  const JointSpec& j1 = rig.joints[0];
  const JointSpec& j3 = rig.joints[2];
  const std::optional<double> t2 =
      fit_to_limits(f.theta2_rad, rig.joints[1].min_rad, rig.joints[1].max_rad, current[1]);
  if (!t2) {
    return best;
  }
  for (int k = -3; k <= 3; ++k) {
    // t3 = c - s t1 with c shifted by 2 pi k.
    const double c = f.theta3_at_theta1_zero_rad + kTwoPi * k;
    const double s = f.sign;
    // t1 range that keeps t3 in [min3, max3].
    double lo = s > 0 ? c - j3.max_rad : j3.min_rad - c;
    double hi = s > 0 ? c - j3.min_rad : j3.max_rad - c;
    lo = std::max(lo, j1.min_rad);
    hi = std::min(hi, j1.max_rad);
    if (lo > hi) {
      continue;
    }
    // Minimise (t1 - a)^2 + (c - s t1 - b)^2.
    const double t1 = std::clamp(0.5 * (current[0] + s * (c - current[2])), lo, hi);
    const JointAngles a{t1, *t2, c - s * t1};
    const double cst = cost(a, current);
    if (cst < best.cost) {
      best = {a, cst};
    }
  }
  return best;
}

/// The IK solution within the limits nearest `current` (the singular
/// family's best member at a singular pose), or nullopt when none fits.
/// Unlike solve_ik_within_limits it never searches the nearest reachable
/// pose (a search of about 1 ms, there only to word a refusal), so a caller
/// that has a fallback of its own (the planner's exact samples) stays cheap.
inline std::optional<JointAngles> fit_within_limits(const RigDescription& rig,
                                                    const Rotation& q_thorax_humerus,
                                                    const JointAngles& current) {
  const IkSolutions ik = inverse_kinematics(mechanism_of(rig), q_thorax_humerus);
  Candidate best;
  if (ik.singular) {
    best = best_in_family(rig, *ik.singular, current);
  }
  for (std::size_t k = 0; k < ik.count; ++k) {
    JointAngles a{};
    bool ok = true;
    for (std::size_t i = 0; i < 3 && ok; ++i) {
      const JointSpec& j = rig.joints[i];
      const std::optional<double> t =
          fit_to_limits(ik.solutions[k][i], j.min_rad, j.max_rad, current[i]);
      ok = t.has_value();
      if (ok) {
        a[i] = *t;
      }
    }
    if (ok && cost(a, current) < best.cost) {
      best = {a, cost(a, current)};
    }
  }
  if (best.cost < kInf) {
    return best.angles;
  }
  return std::nullopt;
}

/// Projected coordinate descent from `a` (within the limits) towards the
/// orientation nearest `target`, with a step halving from `step0_rad`,
/// bounded to `budget` passes; `a` is updated, the distance returned.
inline double descend_to_nearest(const RigDescription& rig, const Mechanism& m,
                                 const Rotation& target, JointAngles& a, double step0_rad,
                                 int budget) noexcept {
  auto distance = [&](const JointAngles& x) {
    return forward_kinematics(m, x).angular_distance_rad(target);
  };
  double d = distance(a);
  // Bounded in work: along the valley of a singular family it would
  // otherwise zig-zag for a long time for little gain.
  for (double step = step0_rad; step > 1e-9 && budget > 0; step *= 0.5) {
    bool improved = true;
    while (improved && budget-- > 0) {
      improved = false;
      for (std::size_t i = 0; i < 3; ++i) {
        for (const double dir : {1.0, -1.0}) {
          JointAngles t = a;
          t[i] = std::clamp(t[i] + dir * step, rig.joints[i].min_rad, rig.joints[i].max_rad);
          const double dt = distance(t);
          if (dt < d - 1e-15) {
            a = t;
            d = dt;
            improved = true;
          }
        }
      }
    }
  }
  return d;
}

}  // namespace swingspin::reach_detail
