#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "reach_detail.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/rig.hpp"

namespace swingspin {
using namespace reach_detail;
namespace {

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
    const double d = descend_to_nearest(rig, m, q_thorax_humerus, a, 0.2, 3000);
    if (d < best.distance_rad) {
      best = {a, forward_kinematics(m, a), d};
    }
  }
  return best;
}

Result<JointAngles> solve_ik_within_limits(const RigDescription& rig,
                                           const Rotation& q_thorax_humerus,
                                           const JointAngles& current_rad) {
  if (std::optional<JointAngles> a = fit_within_limits(rig, q_thorax_humerus, current_rad)) {
    return *a;
  }
  // No solution fits: what stops it, for the message (the success path
  // above formats nothing and allocates nothing).
  const IkSolutions ik = inverse_kinematics(mechanism_of(rig), q_thorax_humerus);
  std::string stopped_by;
  if (ik.singular) {
    stopped_by = "the limits of joints 1 and 3 (" + rig.joints[0].name + ", " + rig.joints[2].name +
                 ") at this singular pose";
  }
  for (std::size_t k = 0; k < ik.count && stopped_by.empty(); ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      const JointSpec& j = rig.joints[i];
      if (!fit_to_limits(ik.solutions[k][i], j.min_rad, j.max_rad, current_rad[i])) {
        stopped_by = "joint " + std::to_string(i + 1) + " (" + j.name + ") would need " +
                     format_deg(ik.solutions[k][i]) + " deg, outside " + format_deg(j.min_rad) +
                     ".." + format_deg(j.max_rad) + " deg";
        break;
      }
    }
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
