#include "swingspin/core/planner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "reach_detail.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"

namespace swingspin {

std::string_view to_string(PlanMode mode) noexcept {
  switch (mode) {
    case PlanMode::swing_then_spin:
      return "swing_then_spin";
    case PlanMode::direct:
      return "direct";
    case PlanMode::joint:
      return "joint";
  }
  return "unknown";
}

Result<PlanMode> parse_plan_mode(std::string_view name) {
  for (const PlanMode m : {PlanMode::swing_then_spin, PlanMode::direct, PlanMode::joint}) {
    if (name == to_string(m)) {
      return m;
    }
  }
  return Error{ErrorCode::parse, "unknown mode \"" + std::string(name) +
                                     "\" (expected swing_then_spin, direct or joint)"};
}

std::string_view to_string(PlanPhase phase) noexcept {
  switch (phase) {
    case PlanPhase::reconfigure:
      return "reconfigure";
    case PlanPhase::swing:
      return "swing";
    case PlanPhase::spin:
      return "spin";
    case PlanPhase::direct:
      return "direct";
    case PlanPhase::joint:
      return "joint";
    case PlanPhase::hold:
      return "hold";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Largest joint move between two waypoints before the interval is split.
constexpr double kJointStepRad = 0.01;
/// An s-interval this short that still needs a bigger joint move is a jump.
constexpr double kMinRefineInterval = 1e-9;
constexpr std::size_t kMaxWaypoints = 400000;
/// |R2 w3 x w1| below this: the pose is on a singular family, for the
/// purpose of turning the aligned joints together (the orientation then
/// changes by at most this times the turn).
constexpr double kNearSingular = 1e-6;
/// A turn of the aligned joints below this (rad) is not worth a
/// reconfiguration phase of its own.
constexpr double kMinReconfigureRad = 1e-9;

/// A geometric phase: orientations q(s), s in [0, 1].
struct OrientationPhase {
  PlanPhase kind;
  Rotation start;
  Eigen::Vector3d axis;  // swing / spin axis (thorax), unused for direct
  double angle_rad;      // swing / spin angle, or the direct angle
  Rotation end;          // for direct

  [[nodiscard]] Rotation at(double s) const noexcept {
    if (kind == PlanPhase::direct) {
      return start.slerp(s, end);
    }
    return Rotation::from_unit_axis_angle(axis, s * angle_rad) * start;
  }
};

/// One waypoint of the joint-space polyline. The segment that ends here is
/// either on an orientation phase (phase >= 0, s the phase parameter) or a
/// straight joint-space move (phase < 0).
struct Waypoint {
  JointAngles angles{};
  int phase = -1;
  double s = 0.0;
  PlanPhase kind = PlanPhase::hold;
};

double max_joint_move(const JointAngles& a, const JointAngles& b) noexcept {
  double m = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    m = std::max(m, std::abs(a[i] - b[i]));
  }
  return m;
}

std::string percent(double s) {
  std::array<char, 16> buf{};
  std::snprintf(buf.data(), buf.size(), "%.0f%%", 100.0 * s);
  return buf.data();
}

class Builder {
 public:
  Builder(const RigDescription& rig, const JointAngles& start)
      : rig_(rig), mechanism_(mechanism_of(rig)) {
    Waypoint w;
    w.angles = start;
    points_.push_back(w);
  }

  [[nodiscard]] const std::vector<Waypoint>& points() const noexcept { return points_; }

  /// Straight joint-space move to `target` (reconfiguration or joint mode).
  void add_joint_move(const JointAngles& target, PlanPhase kind) {
    const JointAngles from = points_.back().angles;
    const double move = max_joint_move(from, target);
    const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(move / kJointStepRad)));
    for (std::size_t k = 1; k <= n; ++k) {
      const double f = static_cast<double>(k) / static_cast<double>(n);
      Waypoint w;
      for (std::size_t i = 0; i < 3; ++i) {
        w.angles[i] = from[i] + f * (target[i] - from[i]);
      }
      w.kind = kind;
      points_.push_back(w);
    }
  }

  Status add_orientation_phase(const OrientationPhase& phase, int index, double path_step_rad) {
    phases_.push_back(phase);
    const auto n = static_cast<std::size_t>(
        std::max(1.0, std::ceil(std::abs(phase.angle_rad) / path_step_rad)));
    double s_prev = 0.0;
    for (std::size_t k = 1; k <= n; ++k) {
      const double s = static_cast<double>(k) / static_cast<double>(n);
      if (auto st = refine(phase, index, s_prev, s); !st) {
        return st;
      }
      s_prev = s;
    }
    return {};
  }

  [[nodiscard]] const std::vector<OrientationPhase>& phases() const noexcept { return phases_; }

 private:
  Result<JointAngles> solve(const OrientationPhase& phase, double s, const JointAngles& near) {
    return solve_ik_within_limits(rig_, phase.at(s), near);
  }

  /// Adds the waypoint at s (after the one at s_a, the current last),
  /// splitting the interval while the joints would move more than
  /// kJointStepRad, and turning the aligned joints first where the interval
  /// starts on a singular pose.
  Status refine(const OrientationPhase& phase, int index, double s_a, double s_b) {
    Waypoint last = points_.back();
    auto next = solve(phase, s_b, last.angles);
    if (!next) {
      return Error{ErrorCode::out_of_range, std::string(to_string(phase.kind)) +
                                                " phase leaves the rig's limits at " +
                                                percent(s_b) + " of it: " + next.error().message};
    }
    // Leaving a singular pose (the arm hanging on a gimbal, where the first
    // and third axes line up) for one that is not, the path fixes the first joint at once,
    // however short the step: the aligned joints turn together first, in a
    // phase of their own. Taken as a part of the step instead, the turn
    // would be a corner the time law never sees (the sampled path's exact
    // IK takes the leaving configuration from the first sample on), a jump
    // of the two joints within one tick.
    if (const std::optional<JointAngles> member = aligned_member(last.angles, *next);
        member && !aligned_member(*next, *next) &&
        max_joint_move(*member, last.angles) > kMinReconfigureRad && within_limits(rig_, *member) &&
        max_joint_move(*member, *next) <= kJointStepRad) {
      add_joint_move(*member, PlanPhase::reconfigure);
      last = points_.back();
    }
    if (max_joint_move(last.angles, *next) <= kJointStepRad) {
      push(*next, phase, index, s_b);
      return {};
    }
    if (s_b - s_a > kMinRefineInterval) {
      const double mid = 0.5 * (s_a + s_b);
      if (auto st = refine(phase, index, s_a, mid); !st) {
        return st;
      }
      return refine(phase, index, mid, s_b);
    }
    // The joints must jump: possible only along a singular family at the
    // last waypoint (the moved third axis along the first), where t1 and t3
    // turn together and leave the orientation alone.
    if (const std::optional<JointAngles> member = aligned_member(last.angles, *next)) {
      if (within_limits(rig_, *member) && max_joint_move(*member, *next) <= 10.0 * kJointStepRad) {
        add_joint_move(*member, PlanPhase::reconfigure);
        push(*next, phase, index, s_b);
        return {};
      }
      return Error{ErrorCode::out_of_range,
                   std::string(to_string(phase.kind)) + " phase: at " + percent(s_a) +
                       " of it the aligned joints (" + rig_.joints[0].name + ", " +
                       rig_.joints[2].name + ") would have to turn together beyond their limits"};
    }
    return Error{ErrorCode::out_of_range,
                 std::string(to_string(phase.kind)) + " phase: at " + percent(s_a) +
                     " of it the joints would have to jump to another solution of the "
                     "inverse kinematics (a joint limit or a singular pose cuts the path); "
                     "try mode joint, or split the move"};
  }

  /// When `at` is on a singular family (the moved third axis along the
  /// first), the member of it whose first joint is that of `next`: the
  /// first and third joints turned together, the orientation unchanged.
  [[nodiscard]] std::optional<JointAngles> aligned_member(const JointAngles& at,
                                                          const JointAngles& next) const noexcept {
    const Eigen::Vector3d& w1 = mechanism_.axes_thorax[0];
    const Eigen::Vector3d moved_w3 =
        Rotation::from_unit_axis_angle(mechanism_.axes_thorax[1], at[1])
            .apply(mechanism_.axes_thorax[2]);
    if (moved_w3.cross(w1).norm() > kNearSingular) {
      return std::nullopt;
    }
    const double sign = moved_w3.dot(w1) > 0.0 ? 1.0 : -1.0;
    const double d1 = next[0] - at[0];
    return JointAngles{next[0], at[1], at[2] - sign * d1};
  }

  void push(const JointAngles& angles, const OrientationPhase& phase, int index, double s) {
    Waypoint w;
    w.angles = angles;
    w.phase = index;
    w.s = s;
    w.kind = phase.kind;
    points_.push_back(w);
    if (points_.size() > kMaxWaypoints) {
      points_.pop_back();  // bounded; the timing then refuses the plan
    }
  }

  const RigDescription& rig_;
  Mechanism mechanism_;
  std::vector<Waypoint> points_;
  std::vector<OrientationPhase> phases_;
};

/// Phase-plane limits along the polyline: x = (d lambda / dt)^2 at every
/// vertex, lambda the joint-space arc length.
struct TimeLaw {
  std::vector<double> lambda;  // cumulative length at each vertex
  std::vector<double> x;
  std::vector<double> t;  // time at each vertex
};

struct Limits {
  JointAngles speed{};
  JointAngles accel{};
};

/// The feasible path accelerations u = d2 lambda / dt2 at a vertex with
/// direction d where turning the corner takes the joint accelerations
/// `normal`: [lo, hi] (lo > hi: none).
std::pair<double, double> accel_interval(const Eigen::Vector3d& d, const Eigen::Vector3d& normal,
                                         const Limits& lim) noexcept {
  double lo = -kInf;
  double hi = kInf;
  for (Eigen::Index i = 0; i < 3; ++i) {
    const double a = lim.accel[static_cast<std::size_t>(i)];
    if (std::abs(d(i)) < 1e-12) {
      if (std::abs(normal(i)) > a) {
        return {1.0, -1.0};
      }
      continue;
    }
    double l = (-a - normal(i)) / d(i);
    double h = (a - normal(i)) / d(i);
    if (l > h) {
      std::swap(l, h);
    }
    lo = std::max(lo, l);
    hi = std::min(hi, h);
  }
  return {lo, hi};
}

/// `stops`: vertices where the motion comes to rest (the corners between
/// phases, which no finite acceleration turns at speed). `period_s`: the
/// samples' spacing in time. `speed_cap`: a bound on x at each vertex (kInf:
/// none) where the samples of an earlier timing exceeded a limit.
Result<TimeLaw> time_law(const std::vector<Eigen::Vector3d>& pts, const std::vector<bool>& stops,
                         const Limits& lim, double period_s, const std::vector<double>& speed_cap) {
  const std::size_t n = pts.size();
  TimeLaw law;
  law.lambda.assign(n, 0.0);
  std::vector<Eigen::Vector3d> dir(n - 1);
  std::vector<double> len(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Eigen::Vector3d step = pts[k + 1] - pts[k];
    len[k] = step.norm();
    dir[k] = step / len[k];
    law.lambda[k + 1] = law.lambda[k] + len[k];
  }
  // The turn of direction at each interior vertex, and the path length it
  // is spread over (half of each adjacent segment).
  std::vector<Eigen::Vector3d> turn(n, Eigen::Vector3d::Zero());
  std::vector<double> span(n, 1.0);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (!stops[k]) {
      turn[k] = dir[k] - dir[k - 1];
      span[k] = 0.5 * (len[k - 1] + len[k]);
    }
  }
  // The joint accelerations of turning vertex k at squared speed x: the
  // polyline's curvature (turn / span) times x; but the motion is sampled
  // once a period, and where the span takes longer than a period the samples
  // see the turn within one period (a velocity change of speed * turn
  // between two samples, as at a real corner: where the exact path meets a
  // joint limit, the other joints take over at once), so the larger of the
  // two.
  const auto normal = [&](std::size_t k, double x) -> Eigen::Vector3d {
    return turn[k] * std::max(x / span[k], std::sqrt(x) / period_s);
  };
  // Speed limit at each vertex, from the adjacent segments' directions.
  std::vector<double> cap(n, kInf);
  for (std::size_t k = 0; k < n; ++k) {
    if (stops[k]) {
      cap[k] = 0.0;
      continue;
    }
    for (const std::size_t seg : {k == 0 ? 0 : k - 1, std::min(k, n - 2)}) {
      for (Eigen::Index i = 0; i < 3; ++i) {
        const double di = std::abs(dir[seg](i));
        if (di > 1e-12) {
          const double v = lim.speed[static_cast<std::size_t>(i)] / di;
          cap[k] = std::min(cap[k], v * v);
        }
      }
    }
    // The largest x at which some path acceleration keeps every joint's
    // acceleration within limits (bisection: the feasible x form [0, x*]).
    auto feasible = [&](double x) {
      for (const std::size_t seg : {k == 0 ? 0 : k - 1, std::min(k, n - 2)}) {
        const auto [lo, hi] = accel_interval(dir[seg], normal(k, x), lim);
        if (lo > hi) {
          return false;
        }
      }
      return true;
    };
    if (!feasible(cap[k])) {
      double lo = 0.0;
      double hi = cap[k];
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (feasible(mid) ? lo : hi) = mid;
      }
      cap[k] = lo;
    }
    cap[k] = std::min(cap[k], speed_cap[k]);
  }
  // Forward: accelerate as hard as allowed; backward: brake as hard as
  // allowed into the end at rest.
  law.x.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const auto [lo, hi] = accel_interval(dir[k], normal(k, law.x[k]), lim);
    (void)lo;
    law.x[k + 1] = std::clamp(law.x[k] + 2.0 * len[k] * hi, 0.0, cap[k + 1]);
  }
  law.x[n - 1] = 0.0;
  for (std::size_t k = n - 1; k-- > 0;) {
    const auto [lo, hi] = accel_interval(dir[k], normal(k + 1, law.x[k + 1]), lim);
    (void)hi;
    law.x[k] = std::min(law.x[k], std::max(0.0, law.x[k + 1] - 2.0 * len[k] * lo));
  }
  law.t.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double v = std::sqrt(law.x[k]) + std::sqrt(law.x[k + 1]);
    if (!(v > 0.0)) {
      return Error{ErrorCode::out_of_range,
                   "the joints' acceleration limits leave no speed to move along the path"};
    }
    law.t[k + 1] = law.t[k] + 2.0 * len[k] / v;
  }
  return law;
}

/// A sample over a limit: its index, and by how much (the largest ratio of
/// a joint's speed or acceleration to its limit).
struct Excess {
  std::size_t sample = 0;
  double ratio = 1.0;
};

/// The samples over the full limits (speed from the sample before,
/// acceleration from the samples on either side, as check_samples).
std::vector<Excess> find_excess(const RigDescription& rig, const std::vector<PlanSample>& s,
                                double dt) {
  std::vector<Excess> out;
  const std::size_t n = s.size();
  for (std::size_t k = 0; k < n; ++k) {
    const JointAngles& a = s[k].angles_rad;
    const JointAngles& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const JointAngles& next = s[k + 1 < n ? k + 1 : n - 1].angles_rad;
    double worst = 1.0;
    for (std::size_t i = 0; i < 3; ++i) {
      const JointSpec& j = rig.joints[i];
      const double v = std::abs(a[i] - prev[i]) / dt;
      const double acc = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
      worst = std::max({worst, v / j.max_speed_rad_s, acc / j.max_accel_rad_s2});
    }
    if (worst > 1.0 + 1e-9) {
      out.push_back(Excess{k, worst});
    }
  }
  return out;
}

/// Checks every sample against the full limits; empty when all hold.
std::string check_samples(const RigDescription& rig, const std::vector<PlanSample>& s, double dt,
                          JointAngles& peak_speed, JointAngles& peak_accel) {
  peak_speed = {};
  peak_accel = {};
  const std::size_t n = s.size();
  for (std::size_t k = 0; k < n; ++k) {
    const JointAngles& a = s[k].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      if (!std::isfinite(a[i])) {
        return "a sample is not finite";
      }
    }
    if (!within_limits(rig, a)) {
      return "a sample leaves the joint limits";
    }
    const JointAngles& prev = s[k == 0 ? 0 : k - 1].angles_rad;
    const JointAngles& next = s[k + 1 < n ? k + 1 : n - 1].angles_rad;
    for (std::size_t i = 0; i < 3; ++i) {
      const double v = std::abs(a[i] - prev[i]) / dt;
      const double acc = std::abs(next[i] - 2.0 * a[i] + prev[i]) / (dt * dt);
      peak_speed[i] = std::max(peak_speed[i], v);
      peak_accel[i] = std::max(peak_accel[i], acc);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig.joints[i];
    if (peak_speed[i] > j.max_speed_rad_s * (1.0 + 1e-9)) {
      return "joint " + std::to_string(i + 1) + " (" + j.name + ") would reach " +
             std::to_string(rad_to_deg(peak_speed[i])) + " deg/s, above its " +
             std::to_string(rad_to_deg(j.max_speed_rad_s)) + " deg/s";
    }
    if (peak_accel[i] > j.max_accel_rad_s2 * (1.0 + 1e-9)) {
      return "joint " + std::to_string(i + 1) + " (" + j.name + ") would reach " +
             std::to_string(rad_to_deg(peak_accel[i])) + " deg/s^2, above its " +
             std::to_string(rad_to_deg(j.max_accel_rad_s2)) + " deg/s^2";
    }
  }
  return {};
}

}  // namespace

namespace {

Status check_start(const RigDescription& rig, const JointAngles& current_rad,
                   const PlanOptions& options) {
  for (const double a : current_rad) {
    if (!std::isfinite(a)) {
      return Error{ErrorCode::non_finite, "the current joint angles are not finite"};
    }
  }
  if (!within_limits(rig, current_rad)) {
    return Error{ErrorCode::out_of_range, "the current joint angles are outside the limits"};
  }
  // Each bounds the planner's work: the samples (duration / period) and the
  // waypoints (angle / path step) it makes.
  const auto outside = [](double v, double lo, double hi) { return !(v >= lo && v <= hi); };
  if (outside(options.period_s, kMinPeriod_s, kMaxPeriod_s)) {
    return Error{ErrorCode::out_of_range,
                 "planner option period_s must lie within " + std::to_string(kMinPeriod_s) + ".." +
                     std::to_string(kMaxPeriod_s) + " s, got " + std::to_string(options.period_s)};
  }
  if (!(options.limit_fraction > 0.0) || !(options.limit_fraction <= 1.0)) {
    return Error{ErrorCode::out_of_range, "planner option limit_fraction must lie in (0, 1], got " +
                                              std::to_string(options.limit_fraction)};
  }
  if (outside(options.path_step_rad, kMinPathStep_rad, kMaxPathStep_rad)) {
    return Error{ErrorCode::out_of_range, "planner option path_step_rad must lie within " +
                                              std::to_string(kMinPathStep_rad) + ".." +
                                              std::to_string(kMaxPathStep_rad) + " rad, got " +
                                              std::to_string(options.path_step_rad)};
  }
  if (!(options.max_duration_s > 0.0) || !(options.max_duration_s <= kMaxDuration_s)) {
    return Error{ErrorCode::out_of_range, "planner option max_duration_s must lie in (0, " +
                                              std::to_string(kMaxDuration_s) + "] s, got " +
                                              std::to_string(options.max_duration_s)};
  }
  return {};
}

Result<Plan> time_plan(const RigDescription& rig, const Builder& b, const Rotation& q_target,
                       const SwingSpin& split, const PlanOptions& options);

}  // namespace

Result<Plan> plan_motion(const RigDescription& rig, const JointAngles& current_rad,
                         const Rotation& q_target, const PlanOptions& options) {
  if (auto st = check_start(rig, current_rad, options); !st) {
    return st.error();
  }
  const Mechanism mech = mechanism_of(rig);
  const Rotation q_start = forward_kinematics(mech, current_rad);
  // The target must be reachable before anything else.
  auto final_angles = solve_ik_within_limits(rig, q_target, current_rad);
  if (!final_angles) {
    return final_angles.error();
  }
  // The rotation between the humerus frames, as the essay derives it,
  // relative to the long axis (F2 = ISB Y).
  const Eigen::Matrix3d m0 = q_start.matrix();
  const Eigen::Matrix3d m1 = q_target.matrix();
  auto solved = solve_frames({m0.col(0), m0.col(1), m0.col(2)}, {m1.col(0), m1.col(1), m1.col(2)},
                             {.axis = FrameAxis::F2});
  if (!solved) {
    return solved.error();
  }
  const SwingSpin& split = solved->swing_spin;

  Builder b(rig, current_rad);
  switch (options.mode) {
    case PlanMode::swing_then_spin: {
      int index = 0;
      if (split.swing_axis && split.swing_angle_rad > 0.0) {
        OrientationPhase swing{PlanPhase::swing, q_start, *split.swing_axis, split.swing_angle_rad,
                               q_start};
        if (auto st = b.add_orientation_phase(swing, index++, options.path_step_rad); !st) {
          return st.error();
        }
      }
      if (split.spin_angle_rad != 0.0) {
        const Rotation after_swing = split.swing * q_start;
        OrientationPhase spin{PlanPhase::spin, after_swing, split.axis_to, split.spin_angle_rad,
                              after_swing};
        if (auto st = b.add_orientation_phase(spin, index, options.path_step_rad); !st) {
          return st.error();
        }
      }
      break;
    }
    case PlanMode::direct: {
      OrientationPhase direct{PlanPhase::direct, q_start, Eigen::Vector3d::UnitY(),
                              q_start.angular_distance_rad(q_target), q_target};
      if (auto st = b.add_orientation_phase(direct, 0, options.path_step_rad); !st) {
        return st.error();
      }
      break;
    }
    case PlanMode::joint:
      b.add_joint_move(*final_angles, PlanPhase::joint);
      break;
  }
  return time_plan(rig, b, q_target, split, options);
}

Result<Plan> plan_joint_move(const RigDescription& rig, const JointAngles& current_rad,
                             const JointAngles& target_rad, const PlanOptions& options) {
  if (auto st = check_start(rig, current_rad, options); !st) {
    return st.error();
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const JointSpec& j = rig.joints[i];
    if (!std::isfinite(target_rad[i])) {
      return Error{ErrorCode::non_finite, "joint " + std::to_string(i + 1) + " (" + j.name +
                                              "): the target is not finite"};
    }
    if (target_rad[i] < j.min_rad - 1e-12 || target_rad[i] > j.max_rad + 1e-12) {
      return Error{ErrorCode::out_of_range,
                   "joint " + std::to_string(i + 1) + " (" + j.name + "): the target " +
                       std::to_string(target_rad[i] * 180.0 / std::numbers::pi) +
                       " deg is outside the limits " +
                       std::to_string(j.min_rad * 180.0 / std::numbers::pi) + ".." +
                       std::to_string(j.max_rad * 180.0 / std::numbers::pi) + " deg"};
    }
  }
  const Mechanism mech = mechanism_of(rig);
  const Rotation q_start = forward_kinematics(mech, current_rad);
  const Rotation q_target = forward_kinematics(mech, target_rad);
  auto split = decompose(q_target * q_start.inverse(), q_start * humerus_long_axis());
  if (!split) {
    return split.error();
  }
  Builder b(rig, current_rad);
  b.add_joint_move(target_rad, PlanPhase::joint);
  PlanOptions o = options;
  o.mode = PlanMode::joint;
  return time_plan(rig, b, q_target, *split, o);
}

struct PlanAccess {
  static Plan make(std::vector<PlanSample> samples, double period_s, const Rotation& target,
                   const SwingSpin& split, PlanMode mode, const JointAngles& peak_speed,
                   const JointAngles& peak_accel) {
    Plan plan(std::move(samples), period_s, target, split, mode);
    plan.peak_speed_ = peak_speed;
    plan.peak_accel_ = peak_accel;
    return plan;
  }
};

namespace {

/// The point of an orientation phase between the waypoints wa (at s_a) and
/// wb (at s_b) that the samples take where the timed polyline is at
/// fraction f of the chord from wa to wb: the one whose joint angles (IK
/// near `near`) project onto the chord at f. Taking s_a + f (s_b - s_a)
/// instead would move the joints along the exact path at a rate that jumps
/// from one segment to the next wherever the joints' rate of change along
/// the path varies (close to a singular pose), an acceleration the time law
/// never sees. nullopt when the IK fails.
std::optional<JointAngles> exact_sample(const RigDescription& rig, const OrientationPhase& phase,
                                        double s_a, double s_b, const JointAngles& wa,
                                        const JointAngles& wb, double f, const JointAngles& near) {
  const Eigen::Vector3d a(wa[0], wa[1], wa[2]);
  const Eigen::Vector3d d = Eigen::Vector3d(wb[0], wb[1], wb[2]) - a;
  const double len2 = d.squaredNorm();
  // Regula falsi (the Illinois variant) on g(s) = progress - f, which is
  // -f at s_a and 1 - f at s_b.
  double lo = s_a;
  double hi = s_b;
  double g_lo = -f;
  double g_hi = 1.0 - f;
  double s = s_a + f * (s_b - s_a);
  std::optional<JointAngles> best;
  int side = 0;
  constexpr int kMaxIterations = 40;
  constexpr double kProgressTolerance_rad = 1e-12;
  for (int it = 0; it < kMaxIterations; ++it) {
    // Without the nearest-reachable search of solve_ik_within_limits: a
    // sample that fails here keeps the chord (the caller), and that search
    // cost about 1 ms a failing sample (fuzz.planner_controller found a
    // 10 s plan at 1 kHz along the limits that took 10 s to plan).
    const std::optional<JointAngles> j = reach_detail::fit_within_limits(rig, phase.at(s), near);
    if (!j) {
      return std::nullopt;
    }
    best = *j;
    const double g = (Eigen::Vector3d((*j)[0], (*j)[1], (*j)[2]) - a).dot(d) / len2 - f;
    if (std::abs(g) * std::sqrt(len2) <= kProgressTolerance_rad || hi - lo <= 1e-15) {
      break;
    }
    if (g < 0.0) {
      lo = s;
      g_lo = g;
      if (side == -1) {
        g_hi *= 0.5;
      }
      side = -1;
    } else {
      hi = s;
      g_hi = g;
      if (side == 1) {
        g_lo *= 0.5;
      }
      side = 1;
    }
    s = lo - g_lo * (hi - lo) / (g_hi - g_lo);
    if (!(s > lo && s < hi)) {
      s = 0.5 * (lo + hi);
    }
  }
  return best;
}

Result<Plan> time_plan(const RigDescription& rig, const Builder& b, const Rotation& q_target,
                       const SwingSpin& split, const PlanOptions& options) {
  // Drop repeated waypoints (a zero-length segment has no direction).
  std::vector<Waypoint> pts;
  for (const Waypoint& w : b.points()) {
    if (pts.empty() || max_joint_move(pts.back().angles, w.angles) > 1e-12) {
      pts.push_back(w);
    }
  }
  std::vector<PlanSample> samples;
  JointAngles peak_speed{};
  JointAngles peak_accel{};
  if (pts.size() < 2) {
    samples.push_back(PlanSample{0.0, pts.front().angles, PlanPhase::hold});
    return PlanAccess::make(std::move(samples), options.period_s, q_target, split, options.mode,
                            peak_speed, peak_accel);
  }
  // A segment with rest at both ends (a whole phase in one segment) gets a
  // midpoint, so that it can speed up and slow down again.
  auto is_stop = [&](std::size_t k) {
    return k == 0 || k + 1 == pts.size() || pts[k].kind != pts[k + 1].kind;
  };
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    if (is_stop(k) && is_stop(k + 1)) {
      const Waypoint& wa = pts[k];
      const Waypoint& wb = pts[k + 1];
      Waypoint mid = wb;
      for (std::size_t i = 0; i < 3; ++i) {
        mid.angles[i] = 0.5 * (wa.angles[i] + wb.angles[i]);
      }
      const double s0 = wa.phase == wb.phase ? wa.s : 0.0;
      mid.s = 0.5 * (s0 + wb.s);
      pts.insert(pts.begin() + static_cast<std::ptrdiff_t>(k + 1), mid);
      ++k;
    }
  }
  std::vector<Eigen::Vector3d> poly;
  poly.reserve(pts.size());
  for (const Waypoint& w : pts) {
    poly.emplace_back(w.angles[0], w.angles[1], w.angles[2]);
  }
  // Rest between phases (reconfigure, swing, spin): their corner in joint
  // space cannot be taken at speed.
  std::vector<bool> stops(pts.size(), false);
  for (std::size_t k = 1; k + 1 < pts.size(); ++k) {
    stops[k] = pts[k].kind != pts[k + 1].kind;
  }

  Limits lim;
  for (std::size_t i = 0; i < 3; ++i) {
    lim.speed[i] = options.limit_fraction * rig.joints[i].max_speed_rad_s;
    lim.accel[i] = options.limit_fraction * rig.joints[i].max_accel_rad_s2;
  }
  // The time law models the path's turns at its waypoints; the samples
  // follow the exact path, which may turn between two of them (where a
  // joint meets its limit on a singular pose and the other aligned joint
  // takes over). Where a sample still exceeds a limit, the squared speed at
  // the waypoints under it is capped in proportion and the plan is timed
  // again: locally, so that the rest of the move keeps its speed.
  std::vector<double> speed_cap(pts.size(), kInf);
  std::vector<double> sample_lambda;
  constexpr int kMaxRetimes = 16;
  const double dt = options.period_s;
  for (int attempt = 0; attempt < kMaxRetimes; ++attempt) {
    auto law = time_law(poly, stops, lim, options.period_s, speed_cap);
    if (!law) {
      return law.error();
    }
    const double duration = law->t.back();
    if (duration > options.max_duration_s) {
      return Error{ErrorCode::out_of_range,
                   "the move would take " + std::to_string(duration) + " s, more than " +
                       std::to_string(options.max_duration_s) +
                       " s (the path runs close to a singular pose, where the joints must turn "
                       "far for little motion)"};
    }
    if (!(duration / dt <= static_cast<double>(kMaxPlanSamples))) {
      return Error{ErrorCode::out_of_range, "the move would take " + std::to_string(duration) +
                                                " s, " + std::to_string(duration / dt) +
                                                " samples at the loop period, more than " +
                                                std::to_string(kMaxPlanSamples)};
    }
    const auto ticks = static_cast<std::size_t>(std::ceil(duration / dt));
    samples.clear();
    samples.reserve(ticks + 1);
    sample_lambda.clear();
    sample_lambda.reserve(ticks + 1);
    std::size_t seg = 0;
    JointAngles prev = pts.front().angles;
    for (std::size_t n = 0; n <= ticks; ++n) {
      const double t = std::min(static_cast<double>(n) * dt, duration);
      while (seg + 2 < pts.size() && law->t[seg + 1] <= t) {
        ++seg;
      }
      const double tau = t - law->t[seg];
      const double len = law->lambda[seg + 1] - law->lambda[seg];
      const double u = (law->x[seg + 1] - law->x[seg]) / (2.0 * len);
      const double along = std::sqrt(law->x[seg]) * tau + 0.5 * u * tau * tau;
      const double f = std::clamp(along / len, 0.0, 1.0);
      const Waypoint& wa = pts[seg];
      const Waypoint& wb = pts[seg + 1];
      JointAngles angles{};
      for (std::size_t i = 0; i < 3; ++i) {
        angles[i] = wa.angles[i] + f * (wb.angles[i] - wa.angles[i]);
      }
      if (wb.phase >= 0) {
        // On an orientation phase: the exact orientation, by IK near the
        // previous sample (continuous), instead of the polyline's chord.
        const OrientationPhase& ph = b.phases()[static_cast<std::size_t>(wb.phase)];
        const double s0 = wa.phase == wb.phase ? wa.s : 0.0;
        const std::optional<JointAngles> exact =
            exact_sample(rig, ph, s0, wb.s, wa.angles, wb.angles, f, prev);
        if (exact && max_joint_move(*exact, angles) <= 2.0 * kJointStepRad) {
          angles = *exact;
        }
      }
      if (n == ticks) {
        angles = pts.back().angles;
      }
      samples.push_back(PlanSample{static_cast<double>(n) * dt, angles, wb.kind});
      sample_lambda.push_back(law->lambda[seg] + f * len);
      prev = angles;
    }
    const std::vector<Excess> excess = find_excess(rig, samples, dt);
    if (excess.empty()) {
      break;
    }
    for (const Excess& e : excess) {
      // The waypoints from the one before the sample before to the one
      // after the sample after.
      const double lo = sample_lambda[e.sample == 0 ? 0 : e.sample - 1];
      const double hi = sample_lambda[std::min(e.sample + 1, sample_lambda.size() - 1)];
      auto first = std::lower_bound(law->lambda.begin(), law->lambda.end(), lo);
      if (first != law->lambda.begin()) {
        --first;
      }
      auto last = std::upper_bound(law->lambda.begin(), law->lambda.end(), hi);
      if (last != law->lambda.end()) {
        ++last;
      }
      const double scale = options.limit_fraction / e.ratio;
      for (auto it = first; it != last; ++it) {
        const auto v = static_cast<std::size_t>(it - law->lambda.begin());
        speed_cap[v] = std::min(speed_cap[v], law->x[v] * scale * scale);
      }
    }
  }
  const std::string failure = check_samples(rig, samples, dt, peak_speed, peak_accel);
  if (failure.empty()) {
    return PlanAccess::make(std::move(samples), dt, q_target, split, options.mode, peak_speed,
                            peak_accel);
  }
  return Error{ErrorCode::out_of_range,
               "the plan cannot be executed within the limits: " + failure};
}

}  // namespace

Result<Plan> plan_from_samples(const RigDescription& rig, std::vector<PlanSample> samples,
                               double period_s, PlanMode mode) {
  if (samples.empty()) {
    return Error{ErrorCode::out_of_range, "a plan needs at least one sample"};
  }
  if (!(period_s >= kMinPeriod_s && period_s <= kMaxPeriod_s)) {
    return Error{ErrorCode::out_of_range, "the period " + std::to_string(period_s) +
                                              " s is outside [" + std::to_string(kMinPeriod_s) +
                                              ", " + std::to_string(kMaxPeriod_s) + "] s"};
  }
  if (samples.size() > kMaxPlanSamples) {
    return Error{ErrorCode::out_of_range, std::to_string(samples.size()) +
                                              " samples, more than a plan may have (" +
                                              std::to_string(kMaxPlanSamples) + ")"};
  }
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t_s = static_cast<double>(k) * period_s;
  }
  JointAngles peak_speed{};
  JointAngles peak_accel{};
  const std::string failure = check_samples(rig, samples, period_s, peak_speed, peak_accel);
  if (!failure.empty()) {
    std::string where;
    for (std::size_t k = 0; k < samples.size() && where.empty(); ++k) {
      if (!within_limits(rig, samples[k].angles_rad)) {
        where = "at t = " + std::to_string(samples[k].t_s) + " s: ";
      }
    }
    if (const std::vector<Excess> excess = find_excess(rig, samples, period_s);
        where.empty() && !excess.empty()) {
      where = "at t = " + std::to_string(samples[excess.front().sample].t_s) + " s: ";
    }
    return Error{ErrorCode::out_of_range, where + failure};
  }
  const Mechanism mech = mechanism_of(rig);
  const Rotation q_start = forward_kinematics(mech, samples.front().angles_rad);
  const Rotation q_target = forward_kinematics(mech, samples.back().angles_rad);
  SwingSpin split;
  if (auto d = decompose(q_target * q_start.inverse(), q_start * humerus_long_axis())) {
    split = *d;
  }
  return PlanAccess::make(std::move(samples), period_s, q_target, split, mode, peak_speed,
                          peak_accel);
}

}  // namespace swingspin
