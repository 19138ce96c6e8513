#include "swingspin/rig/lesson.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// sin of the angle between the first axis and the third as the second
/// joint has carried it: 0 at a singular pose (the two aligned).
double singularity_sin(const Mechanism& m, const JointAngles& a) noexcept {
  const Eigen::Vector3d moved_w3 =
      Rotation::from_unit_axis_angle(m.axes_thorax[1], a[1]).apply(m.axes_thorax[2]);
  return moved_w3.cross(m.axes_thorax[0]).norm();
}

/// How far `angle` lies outside [lo, hi] (0 inside), over its wraps by a
/// full turn; the wrap that needs the least widening is `fitted`.
double excess_rad(double angle, double lo, double hi, double& fitted) noexcept {
  double best = std::numeric_limits<double>::infinity();
  for (int k = -2; k <= 2; ++k) {
    const double a = angle + kTwoPi * k;
    const double e = a < lo ? lo - a : (a > hi ? a - hi : 0.0);
    if (e < best) {
      best = e;
      fitted = a;
    }
  }
  return best;
}

/// The rig-file keys to widen so that `target` becomes reachable: the IK
/// solution that needs the least widening, one clause per joint. Empty when
/// no isolated solution exists (a singular target, or none at all).
std::string widen_text(const RigDescription& rig, const std::string& rig_path,
                       const Rotation& target) {
  const IkSolutions ik = inverse_kinematics(mechanism_of(rig), target);
  double best_total = std::numeric_limits<double>::infinity();
  std::string best;
  for (std::size_t k = 0; k < ik.count; ++k) {
    double total = 0.0;
    std::string text;
    for (std::size_t i = 0; i < 3; ++i) {
      const JointSpec& j = rig.joints[i];
      double fitted = 0.0;
      const double e = excess_rad(ik.solutions[k][i], j.min_rad, j.max_rad, fitted);
      if (e <= 1e-9) {
        continue;
      }
      total += e;
      const bool above = fitted > j.max_rad;
      text += format("%s%s of the [[joint]] named \"%s\" from %.1f to %.1f",
                     text.empty() ? "" : "; ", above ? "max_deg" : "min_deg", j.name.c_str(),
                     rad_to_deg(above ? j.max_rad : j.min_rad),
                     above ? std::ceil(rad_to_deg(fitted) * 10.0) / 10.0
                           : std::floor(rad_to_deg(fitted) * 10.0) / 10.0);
    }
    if (!text.empty() && total < best_total) {
      best_total = total;
      best = text;
    }
  }
  if (best.empty()) {
    return {};
  }
  return "to reach it, the rig file " + rig_path + " would need " + best +
         " (only if the model's mechanics and the servo's min/max allow it)";
}

}  // namespace

std::string isb_text(const Rotation& q_thorax_humerus) {
  const IsbAngles a = isb_from_rotation(q_thorax_humerus);
  // + 0.0: no "-0.0" for a person.
  return format("plane %.1f, elevation %.1f, axial %.1f deg (ISB)", rad_to_deg(a.plane_rad) + 0.0,
                rad_to_deg(a.elevation_rad) + 0.0, rad_to_deg(a.axial_rad) + 0.0);
}

MoveFacts move_facts(const RigDescription& rig, const Plan& plan) {
  MoveFacts f;
  f.duration_s = plan.duration_s();
  f.peak_speed_rad_s = plan.peak_speed_rad_s();
  f.peak_accel_rad_s2 = plan.peak_accel_rad_s2();
  const Mechanism m = mechanism_of(rig);
  const double near = std::sin(deg_to_rad(kNearSingular_deg));
  const std::vector<PlanSample>& s = plan.samples();
  bool in_reconfigure = false;
  bool in_singular = false;
  Rotation prev_q = forward_kinematics(m, s.front().angles_rad);
  for (std::size_t k = 0; k < s.size(); ++k) {
    const bool reconf = s[k].phase == PlanPhase::reconfigure;
    if (reconf && !in_reconfigure) {
      ++f.reconfigurations;
    }
    in_reconfigure = reconf;
    const bool singular = singularity_sin(m, s[k].angles_rad) < near;
    if (singular && !in_singular) {
      ++f.singular_passes;
    }
    in_singular = singular;
    if (k > 0) {
      for (std::size_t i = 0; i < 3; ++i) {
        f.travel_rad[i] += std::abs(s[k].angles_rad[i] - s[k - 1].angles_rad[i]);
      }
      const Rotation q = forward_kinematics(m, s[k].angles_rad);
      f.turn_rad += q.angular_distance_rad(prev_q);
      prev_q = q;
    }
  }
  const double most = *std::max_element(f.travel_rad.begin(), f.travel_rad.end());
  f.large_joint_travel =
      most >= deg_to_rad(kLargeTravelMin_deg) && most > kLargeTravelRatio * f.turn_rad;
  return f;
}

std::string large_travel_text(const RigDescription& rig, const MoveFacts& facts) {
  if (!facts.large_joint_travel) {
    return {};
  }
  std::string joints;
  const double most = *std::max_element(facts.travel_rad.begin(), facts.travel_rad.end());
  for (std::size_t i = 0; i < 3; ++i) {
    // The joints that travel comparably far (a third of the most or more).
    if (facts.travel_rad[i] >= most / 3.0) {
      joints += format("%sjoint %zu (%s) %.0f deg", joints.empty() ? "" : ", ", i + 1,
                       rig.joints[i].name.c_str(), rad_to_deg(facts.travel_rad[i]));
    }
  }
  return format(
      "the joints turn far for a small move: %s, while the arm turns %.1f deg "
      "(near a singular pose, such as the arm hanging, the joints must turn far to change the "
      "orientation a little); keep clear of the model",
      joints.c_str(), rad_to_deg(facts.turn_rad));
}

std::string explain_refusal(const RigDescription& rig, const std::string& rig_path,
                            const JointAngles& start_rad, const LessonMove& move,
                            const Error& error, const PlanOptions& options) {
  const Mechanism m = mechanism_of(rig);
  std::string text = error.message;
  // The core names the nearest pose as a quaternion: it is given below in
  // ISB degrees instead.
  if (const std::size_t q = text.find("; the nearest reachable orientation is ");
      q != std::string::npos) {
    text.erase(q);
  }
  text += format("\n  the target: %s, in mode %s, from %s", isb_text(move.target).c_str(),
                 std::string(to_string(move.mode)).c_str(),
                 isb_text(forward_kinematics(m, start_rad)).c_str());
  if (error.code == ErrorCode::unreachable) {
    const NearestReachable near = nearest_reachable(rig, move.target, start_rad);
    text += format("\n  the nearest pose this rig can reach: %s, %.1f deg away",
                   isb_text(near.q_thorax_humerus).c_str(), rad_to_deg(near.distance_rad));
    if (std::string w = widen_text(rig, rig_path, move.target); !w.empty()) {
      text += "\n  " + w;
    }
    return text;
  }
  if (error.code == ErrorCode::out_of_range) {
    // The path, not the target: another mode may travel it within limits.
    std::string modes;
    for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
      if (mode == move.mode) {
        continue;
      }
      PlanOptions o = options;
      o.mode = mode;
      if (plan_motion(rig, start_rad, move.target, o)) {
        modes += (modes.empty() ? "" : " or ") + std::string("`mode ") +
                 std::string(to_string(mode)) + "`";
      }
    }
    if (!modes.empty()) {
      text += "\n  the same target can be reached with " + modes +
              " (a line before this one in a sequence, or --mode)";
    } else {
      text +=
          "\n  no other mode reaches it from there either: split the move into smaller "
          "steps, or move elsewhere first";
    }
  }
  return text;
}

std::optional<std::string> short_of_target(const RigDescription& rig, const std::string& rig_path,
                                           const PlannedMove& move, const MoveResult& result,
                                           double tolerance_rad) {
  if (!(result.error_rad > tolerance_rad)) {
    return std::nullopt;
  }
  const JointAngles& want = move.plan.final_angles_rad();
  std::string joints;
  for (std::size_t i = 0; i < 3; ++i) {
    const double off = result.final_angles_rad[i] - want[i];
    if (std::abs(off) > tolerance_rad / 3.0) {
      joints += format("; joint %zu (%s) stands at %.1f deg, commanded %.1f deg", i + 1,
                       rig.joints[i].name.c_str(), rad_to_deg(result.final_angles_rad[i]),
                       rad_to_deg(want[i]));
    }
  }
  return format(
      "the move ended %.2f deg from its target, beyond the %.2f deg the servos' deadbands "
      "allow%s: the servo did not get there; check that joint's servo mapping (zero, per_deg, "
      "direction, min, max) in %s against the servo, and that nothing blocks the joint",
      rad_to_deg(result.error_rad), rad_to_deg(tolerance_rad), joints.c_str(), rig_path.c_str());
}

Result<std::vector<PlannedMove>> plan_lesson(const RigDescription& rig, const std::string& rig_path,
                                             const JointAngles& start_rad,
                                             const std::vector<LessonMove>& moves,
                                             const PlanOptions& options) {
  std::vector<PlannedMove> planned;
  planned.reserve(moves.size());
  JointAngles from = start_rad;
  for (const LessonMove& mv : moves) {
    PlanOptions o = options;
    o.mode = mv.mode;
    auto plan = plan_motion(rig, from, mv.target, o);
    if (!plan) {
      std::string head = mv.where.empty() ? mv.label : mv.where + ": " + mv.label;
      return Error{plan.error().code,
                   head + ": nothing has moved: " +
                       explain_refusal(rig, rig_path, from, mv, plan.error(), o)};
    }
    from = plan->final_angles_rad();
    MoveFacts facts = move_facts(rig, *plan);
    planned.push_back(PlannedMove{mv, std::move(plan).value(), facts});
  }
  return planned;
}

}  // namespace swingspin::rig
