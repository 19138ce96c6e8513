#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/rig.hpp"

namespace swingspin {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The representative of angle (mod 2 pi) within [lo, hi] nearest to
/// `near`, or nullopt when none lies within.
std::optional<double> fit_to_limits(double angle, double lo, double hi, double near) noexcept {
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

double cost(const JointAngles& a, const JointAngles& b) noexcept {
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
Candidate best_in_family(const RigDescription& rig, const SingularFamily& f,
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

std::string format_deg(double angle_rad) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.2f", rad_to_deg(angle_rad));
  return buf.data();
}

}  // namespace

NearestReachable nearest_reachable(const RigDescription& rig, const Rotation& q_thorax_humerus,
                                   const JointAngles& seed_rad) noexcept {
  const Mechanism m = mechanism_of(rig);
  auto clamp_all = [&](JointAngles a) {
    for (std::size_t i = 0; i < 3; ++i) {
      a[i] = std::clamp(a[i], rig.joints[i].min_rad, rig.joints[i].max_rad);
    }
    return a;
  };
  auto distance = [&](const JointAngles& a) {
    return forward_kinematics(m, a).angular_distance_rad(q_thorax_humerus);
  };
  // Starting points: the seed and every IK solution, clamped.
  std::array<JointAngles, 4> starts{};
  std::size_t n = 0;
  starts[n++] = clamp_all(seed_rad);
  const IkSolutions ik = inverse_kinematics(m, q_thorax_humerus);
  for (std::size_t k = 0; k < ik.count; ++k) {
    JointAngles a = ik.solutions[k];
    for (std::size_t i = 0; i < 3; ++i) {
      // The wrap nearest the middle of the range.
      const double mid = 0.5 * (rig.joints[i].min_rad + rig.joints[i].max_rad);
      a[i] += kTwoPi * std::round((mid - a[i]) / kTwoPi);
    }
    starts[n++] = clamp_all(a);
  }
  if (ik.singular) {
    starts[n++] = clamp_all(ik.singular->at(seed_rad[0]));
  }
  NearestReachable best;
  best.distance_rad = kInf;
  for (std::size_t s = 0; s < n; ++s) {
    JointAngles a = starts[s];
    double d = distance(a);
    // Projected coordinate descent with a shrinking step, bounded in work:
    // along the valley of a singular family it would otherwise zig-zag for
    // a long time for little gain.
    int budget = 3000;
    for (double step = 0.2; step > 1e-9 && budget > 0; step *= 0.5) {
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
    if (d < best.distance_rad) {
      best = {a, forward_kinematics(m, a), d};
    }
  }
  return best;
}

Result<JointAngles> solve_ik_within_limits(const RigDescription& rig,
                                           const Rotation& q_thorax_humerus,
                                           const JointAngles& current_rad) {
  const Mechanism m = mechanism_of(rig);
  const IkSolutions ik = inverse_kinematics(m, q_thorax_humerus);
  Candidate best;
  std::string stopped_by;
  if (ik.singular) {
    best = best_in_family(rig, *ik.singular, current_rad);
    if (best.cost == kInf) {
      stopped_by = "the limits of joints 1 and 3 (" + rig.joints[0].name + ", " +
                   rig.joints[2].name + ") at this singular pose";
    }
  }
  // The first joint that stops a solution, for the message; the message
  // itself is built only when no solution fits (the success path formats
  // nothing and allocates nothing).
  std::optional<std::pair<std::size_t, std::size_t>> first_stop;  // solution, joint
  for (std::size_t k = 0; k < ik.count; ++k) {
    JointAngles a{};
    bool ok = true;
    for (std::size_t i = 0; i < 3 && ok; ++i) {
      const JointSpec& j = rig.joints[i];
      const std::optional<double> t =
          fit_to_limits(ik.solutions[k][i], j.min_rad, j.max_rad, current_rad[i]);
      if (!t) {
        ok = false;
        if (!first_stop) {
          first_stop = std::make_pair(k, i);
        }
      } else {
        a[i] = *t;
      }
    }
    if (ok && cost(a, current_rad) < best.cost) {
      best = {a, cost(a, current_rad)};
    }
  }
  if (best.cost < kInf) {
    return best.angles;
  }
  if (stopped_by.empty() && first_stop) {
    const auto [k, i] = *first_stop;
    const JointSpec& j = rig.joints[i];
    stopped_by = "joint " + std::to_string(i + 1) + " (" + j.name + ") would need " +
                 format_deg(ik.solutions[k][i]) + " deg, outside " + format_deg(j.min_rad) + ".." +
                 format_deg(j.max_rad) + " deg";
  }
  if (stopped_by.empty()) {
    stopped_by = "the axes of the mechanism (no joint angles give this orientation)";
  }
  const NearestReachable near = nearest_reachable(rig, q_thorax_humerus, current_rad);
  // A target on a limit (or at a singular pose beside one) can compute a
  // hair beyond it: what the limits allow within kReachTolerance is taken.
  if (near.distance_rad <= kReachTolerance) {
    return near.angles_rad;
  }
  const Eigen::Vector4d q(
      near.q_thorax_humerus.canonical().w(), near.q_thorax_humerus.canonical().x(),
      near.q_thorax_humerus.canonical().y(), near.q_thorax_humerus.canonical().z());
  std::array<char, 160> buf{};
  std::snprintf(buf.data(), buf.size(),
                "; the nearest reachable orientation is [%.6f, %.6f, %.6f, %.6f] (w first), "
                "%.3g deg away",
                q[0], q[1], q[2], q[3], rad_to_deg(near.distance_rad));
  return Error{ErrorCode::unreachable, "target unreachable: " + stopped_by + buf.data()};
}

}  // namespace swingspin
