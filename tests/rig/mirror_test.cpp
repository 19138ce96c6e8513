// Mirror mode (apps/rig mirror.hpp, core tracking.hpp) on the simulated
// hobby-servo gimbal (rigs/gimbal_yxy_maestro.toml: SG90-class servos with
// a 20 ms lag and a 5 us deadband), in simulated time: every test steps the
// rig tick by tick and feeds the student's samples itself, so nothing
// depends on the wall clock.
//
// References, independent of the code under test: the student's motion is
// analytic (a cone swept at a set speed); the model's pose is the simulated
// servos' true positions through forward kinematics; the lag is the time
// shift that best lines the model's path up with the student's; the
// nearest reachable pose is a brute-force search over a joint grid; the
// limits are checked on the commands the simulated servos received.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <random>
#include <vector>

#include "rig_test_support.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/tracking.hpp"
#include "swingspin/rig/mirror.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

RigDescription hobby_gimbal() {
  return load_rig("rigs/gimbal_yxy_maestro.toml");
}

std::unique_ptr<RigSession> simulated_session(const RigDescription& rig, double rate_hz) {
  SessionOptions so;
  so.rate_hz = rate_hz;
  auto s = RigSession::open_simulated(rig, so);
  EXPECT_TRUE(s.has_value()) << s.error().message;
  return s ? std::move(s).value() : nullptr;
}

Rotation isb_deg(double plane, double elevation, double axial) {
  return rotation_from_isb(plane * kDeg, elevation * kDeg, axial * kDeg);
}

/// The student's circumduction: the elbow's direction sweeps a cone of
/// half-angle 30 deg about the thorax's forward axis (between 60 and 120 deg
/// of elevation, as sequences/circumduction.seq), at `speed_deg_s` along
/// the circle; the orientation is the swing from hanging to that direction.
Rotation circumduction(double t_s, double speed_deg_s) {
  const double half = 30.0 * kDeg;
  const double phi = speed_deg_s * kDeg * t_s / std::sin(half);
  const Eigen::Vector3d d(std::cos(half), -std::sin(half) * std::cos(phi),
                          std::sin(half) * std::sin(phi));
  // The elbow's direction as ISB plane and elevation, with no axial
  // rotation (the model's axial joint stops at +-100 deg; a swing from
  // hanging would need -plane there).
  const Rotation swing = Rotation::between(-Eigen::Vector3d::UnitY(), d).value();
  const HumerothoracicAngles a = humerothoracic_angles(swing, 1e-9, std::nullopt);
  return rotation_from_isb(a.plane_rad, a.elevation_rad, 0.0);
}

/// The servos' true pose, in joint angles.
JointAngles actual_joints(RigSession& s) {
  const RigDescription& rig = s.rig();
  const ServoBus::Units u = s.simulated_rig()->bus().actual_units();
  JointAngles a{};
  for (std::size_t i = 0; i < 3; ++i) {
    a[i] = rig.joints[i].servo.to_angle_rad(u[i]);
  }
  return a;
}

/// The commands the simulated servos received, tick by tick, checked
/// against every joint's speed and acceleration limits.
struct LimitCheck {
  const RigDescription& rig;
  double dt;
  std::vector<JointAngles> commands;
  void record(RigSession& s) {
    const auto u = s.simulated_rig()->bus().commanded_units();
    ASSERT_TRUE(u.has_value());
    JointAngles a{};
    for (std::size_t i = 0; i < 3; ++i) {
      a[i] = rig.joints[i].servo.to_angle_rad((*u)[i]);
    }
    commands.push_back(a);
  }
  /// Largest speed and acceleration as a share of the limit, over joints.
  void expect_within() const {
    double speed_share = 0.0;
    double accel_share = 0.0;
    std::size_t worst_k = 0;
    std::size_t worst_joint = 0;
    for (std::size_t k = 1; k < commands.size(); ++k) {
      for (std::size_t i = 0; i < 3; ++i) {
        const double v = (commands[k][i] - commands[k - 1][i]) / dt;
        speed_share = std::max(speed_share, std::abs(v) / rig.joints[i].max_speed_rad_s);
        if (k >= 2) {
          const double a =
              (commands[k][i] - 2.0 * commands[k - 1][i] + commands[k - 2][i]) / (dt * dt);
          if (std::abs(a) / rig.joints[i].max_accel_rad_s2 > accel_share) {
            accel_share = std::abs(a) / rig.joints[i].max_accel_rad_s2;
            worst_k = k;
            worst_joint = i;
          }
        }
      }
    }
    SCOPED_TRACE(::testing::Message()
                 << "largest acceleration at command " << worst_k << " of " << commands.size()
                 << ", joint " << worst_joint + 1 << ": "
                 << commands[worst_k > 1 ? worst_k - 2 : 0][worst_joint] / kDeg << ", "
                 << commands[worst_k > 0 ? worst_k - 1 : 0][worst_joint] / kDeg << ", "
                 << commands[worst_k][worst_joint] / kDeg << " deg");
    // The units' rounding of a pulse (none here: the mapping is exact in
    // doubles) and floating point: 1e-6 of the limit.
    EXPECT_LE(speed_share, 1.0 + 1e-6);
    EXPECT_LE(accel_share, 1.0 + 1e-6);
  }
};

// The figures the issue asks for: 100 Hz, the student doing circumduction
// at 90 deg/s within reach; rms error <= 3 deg and lag <= 100 ms after the
// first second; limits on every sample.
TEST(Mirror, TracksCircumductionAt90DegPerSecondOnTheHobbyServoGimbal) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  MirrorOptions mo;
  Mirror mirror(*session, mo);
  LimitCheck limits{rig, 0.01, {}};
  const double speed = 90.0;
  std::vector<double> times;
  std::vector<Rotation> model;
  const Mechanism m = mechanism_of(rig);
  for (int k = 0; k < 600; ++k) {
    const double t = session->time_s();
    const Rotation q = circumduction(t, speed);
    // Within reach, as the test means it.
    ASSERT_TRUE(solve_ik_within_limits(rig, q, JointAngles{}).has_value()) << "t " << t;
    mirror.on_sample(q, t, false);
    mirror.tick();
    limits.record(*session);
    times.push_back(session->time_s());
    model.push_back(forward_kinematics(m, actual_joints(*session)));
  }
  limits.expect_within();
  // rms error after the first second, against the student at the same time.
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (times[k] >= 1.0) {
      const double e = model[k].angular_distance_rad(circumduction(times[k], speed));
      sum += e * e;
      ++n;
    }
  }
  const double rms_deg = std::sqrt(sum / static_cast<double>(n)) / kDeg;
  // The lag: the shift of the student's path that lines it up best.
  double best_lag = 0.0;
  double best_rms = 1e9;
  for (int lag_ms = 0; lag_ms <= 300; ++lag_ms) {
    double s2 = 0.0;
    for (std::size_t k = 0; k < times.size(); ++k) {
      if (times[k] >= 1.0) {
        const double e =
            model[k].angular_distance_rad(circumduction(times[k] - lag_ms * 1e-3, speed));
        s2 += e * e;
      }
    }
    if (s2 < best_rms) {
      best_rms = s2;
      best_lag = lag_ms * 1e-3;
    }
  }
  figure("mirror_circumduction_rms_error_deg", rms_deg, "deg");
  figure("mirror_circumduction_lag_s", best_lag, "s");
  EXPECT_LE(rms_deg, 3.0);
  EXPECT_LE(best_lag, 0.100);
  // The mirror's own lag estimate agrees with the reference to within a
  // few ticks.
  const MirrorStatus st = mirror.status();
  ASSERT_TRUE(st.lag_s.has_value());
  EXPECT_NEAR(*st.lag_s, best_lag, 0.03);
  EXPECT_EQ(st.state, MirrorState::following);
  EXPECT_FALSE(st.clamped);
}

// The brute-force nearest reachable orientation: a joint grid at `step`,
// refined around its best point.
double brute_nearest_rad(const RigDescription& rig, const Rotation& target) {
  const Mechanism m = mechanism_of(rig);
  double best = 1e9;
  JointAngles at{};
  const double step = 2.0 * kDeg;
  for (double a = rig.joints[0].min_rad; a <= rig.joints[0].max_rad + 1e-12; a += step) {
    for (double b = rig.joints[1].min_rad; b <= rig.joints[1].max_rad + 1e-12; b += step) {
      for (double c = rig.joints[2].min_rad; c <= rig.joints[2].max_rad + 1e-12; c += step) {
        const double d = forward_kinematics(m, {a, b, c}).angular_distance_rad(target);
        if (d < best) {
          best = d;
          at = {a, b, c};
        }
      }
    }
  }
  // A finer grid around it (0.05 deg over +-2 deg).
  const JointAngles centre = at;
  const double fine = 0.05 * kDeg;
  for (int i = -40; i <= 40; ++i) {
    for (int j = -40; j <= 40; ++j) {
      for (int k = -40; k <= 40; ++k) {
        JointAngles x{centre[0] + i * fine, centre[1] + j * fine, centre[2] + k * fine};
        for (std::size_t q = 0; q < 3; ++q) {
          x[q] = std::clamp(x[q], rig.joints[q].min_rad, rig.joints[q].max_rad);
        }
        best = std::min(best, forward_kinematics(m, x).angular_distance_rad(target));
      }
    }
  }
  return best;
}

TEST(TrackIk, OutOfReachGivesTheNearestReachablePoseAndItsDistance) {
  const RigDescription rig = hobby_gimbal();
  const Mechanism m = mechanism_of(rig);
  // Plane of elevation 170 deg (the joint stops at 140), elevation 90.
  const Rotation target = isb_deg(170, 90, 0);
  const TrackIk ik = track_ik(rig, m, target, {120 * kDeg, -90 * kDeg, 0.0});
  EXPECT_FALSE(ik.reachable);
  EXPECT_TRUE(within_limits(rig, ik.angles_rad));
  const double reference = brute_nearest_rad(rig, target);
  EXPECT_GT(reference, 1.0 * kDeg);  // truly out of reach
  EXPECT_NEAR(ik.distance_rad, reference, 0.05 * kDeg);
  EXPECT_NEAR(forward_kinematics(m, ik.angles_rad).angular_distance_rad(target), ik.distance_rad,
              1e-9);
}

TEST(TrackIk, NearTheSingularPoseTheAlignedJointsDoNotSpinForASmallChange) {
  const RigDescription rig = hobby_gimbal();
  const Mechanism m = mechanism_of(rig);
  // The arm nearly hanging, the model's plane of elevation at 40 deg.
  JointAngles previous{40 * kDeg, -1.0 * kDeg, 0.0};
  std::mt19937 gen(7);
  // At the side only plane + axial is defined: the targets keep it at the
  // model's 40 deg (a small change of the arm is a small tilt), in planes
  // the joints reach.
  std::uniform_real_distribution<double> dir(-50.0, 130.0);
  std::uniform_real_distribution<double> tilt(0.0, 0.5);
  double naive_joint1_swing = 0.0;
  double max_error = 0.0;
  const double joint1_start = previous[0];
  double joint1_excursion = 0.0;
  for (int k = 0; k < 200; ++k) {
    // A small change of the student's arm about hanging: up to 0.5 deg in
    // any plane.
    const double plane = dir(gen);
    const Rotation target = isb_deg(plane, tilt(gen), 40.0 - plane);
    const TrackIk ik = track_ik(rig, m, target, previous);
    EXPECT_TRUE(within_limits(rig, ik.angles_rad));
    max_error =
        std::max(max_error, forward_kinematics(m, ik.angles_rad).angular_distance_rad(target));
    joint1_excursion = std::max(joint1_excursion, std::abs(ik.angles_rad[0] - joint1_start));
    // The closed form nearest the same previous joints, for comparison.
    const auto naive = solve_ik_within_limits(rig, target, previous);
    ASSERT_TRUE(naive.has_value());
    naive_joint1_swing = std::max(naive_joint1_swing, std::abs((*naive)[0] - previous[0]));
    previous = ik.angles_rad;
  }
  figure("track_ik_near_singular_joint1_excursion_deg", joint1_excursion / kDeg, "deg");
  figure("track_ik_near_singular_max_error_deg", max_error / kDeg, "deg");
  // The test means something: the exact solutions swing joint 1 far.
  EXPECT_GT(naive_joint1_swing, 45 * kDeg);
  // The damped solution keeps the aligned joint within a few degrees and
  // the pose within about a degree of the target.
  EXPECT_LT(joint1_excursion, 10 * kDeg);
  EXPECT_LT(max_error, 1.0 * kDeg);
}

TEST(TrackIk, AwayFromSingularPosesTheSolutionIsExact) {
  const RigDescription rig = hobby_gimbal();
  const Mechanism m = mechanism_of(rig);
  const Rotation target = isb_deg(60, 70, 20);
  const TrackIk ik = track_ik(rig, m, target, {50 * kDeg, -60 * kDeg, 10 * kDeg});
  EXPECT_TRUE(ik.reachable);
  EXPECT_FALSE(ik.damped);
  EXPECT_LT(forward_kinematics(m, ik.angles_rad).angular_distance_rad(target), 1e-9);
}

/// The student's forward flexion from hanging: a pure swing about the
/// thorax's lateral axis, at rest for 0.5 s, then up at 90 deg/s (reached
/// in 0.1 s, a smooth start) to 90 deg. The angle in deg.
double flexion_deg(double t_s) {
  const double t = std::max(t_s - 0.5, 0.0);
  const double ramp = 0.1;
  const double a_deg = t < ramp ? 0.5 * 90.0 * t * t / ramp : 90.0 * (t - 0.5 * ramp);
  return std::min(a_deg, 90.0);
}

Rotation flexion_from_hanging(double t_s) {
  return Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitZ(), flexion_deg(t_s) * kDeg);
}

/// How far a joint has turned `t_s` after it set off from rest towards a
/// turn of `total_rad`, at its speed and acceleration limits (bang-bang).
double bang_bang_rad(double t_s, double total_rad, double vmax, double amax) {
  if (t_s <= 0.0) {
    return 0.0;
  }
  const double t_acc = std::min(vmax / amax, std::sqrt(total_rad / amax));
  const double v_peak = amax * t_acc;
  const double cruise = std::max(total_rad - v_peak * t_acc, 0.0) / vmax;
  const double t_end = 2.0 * t_acc + cruise;
  if (t_s >= t_end) {
    return total_rad;
  }
  if (t_s <= t_acc) {
    return 0.5 * amax * t_s * t_s;
  }
  if (t_s <= t_acc + cruise) {
    return 0.5 * v_peak * t_acc + v_peak * (t_s - t_acc);
  }
  const double left = t_end - t_s;
  return total_rad - 0.5 * amax * left * left;
}

// The gimbal's singular family at hanging (issue 15): from its home (plane
// of elevation 0) a forward flexion needs joint 1 at 90 deg and joint 3 at
// -90 deg. The model must turn them along the family early, while the arm
// is near hanging where the turn costs least, not hold them until the arm
// is 10 deg up and then turn both by 90 deg at once (it then lagged the
// arm by 23 deg). The reference, independent of the IK: the best any model
// with these joint limits can do, turning joint 1 (and 3 with it) at its
// limits from the moment the arm is 2 deg up (before, its direction is
// noise) and elevating exactly as the arm: the angle between the arm's
// swing and the same swing about an axis turned by what is left of joint
// 1's turn. The model may exceed it by the servos' 20 ms lag at 90 deg/s
// and a few ticks (3 deg), never by a late, sudden turn.
TEST(Mirror, AFlexionFromHangingTurnsTheAlignedJointsEarlyAndStaysNearTheArm) {
  const RigDescription rig = hobby_gimbal();
  const Mechanism m = mechanism_of(rig);
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  Mirror mirror(*session, MirrorOptions{});
  LimitCheck limits{rig, 0.01, {}};
  const JointSpec& j1 = rig.joints[0];
  double t_off = -1.0;  // when the arm is 2 deg up
  double max_error = 0.0;
  double max_reference = 0.0;
  double arm_deg_when_joint1_turned = -1.0;
  for (int k = 0; k < 250; ++k) {
    const double t = session->time_s();
    const Rotation q = flexion_from_hanging(t);
    ASSERT_TRUE(solve_ik_within_limits(rig, q, JointAngles{}).has_value()) << "t " << t;
    mirror.on_sample(q, t, false);
    mirror.tick();
    limits.record(*session);
    const double now = session->time_s();
    const Rotation arm = flexion_from_hanging(now);
    const JointAngles joints = actual_joints(*session);
    max_error = std::max(max_error, forward_kinematics(m, joints).angular_distance_rad(arm));
    if (t_off < 0.0 && flexion_deg(now) >= 2.0) {
      t_off = now;
    }
    if (arm_deg_when_joint1_turned < 0.0 && joints[0] > 5.0 * kDeg) {
      arm_deg_when_joint1_turned = flexion_deg(now);
    }
    if (t_off >= 0.0) {
      const double left = 90.0 * kDeg - bang_bang_rad(now - t_off, 90.0 * kDeg, j1.max_speed_rad_s,
                                                      j1.max_accel_rad_s2);
      const Eigen::Vector3d axis =
          Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(), left) * Eigen::Vector3d::UnitZ();
      const Rotation best = Rotation::from_unit_axis_angle(axis, flexion_deg(now) * kDeg);
      max_reference = std::max(max_reference, best.angular_distance_rad(arm));
    }
  }
  figure("mirror_flexion_from_hanging_max_error_deg", max_error / kDeg, "deg");
  figure("mirror_flexion_from_hanging_reference_deg", max_reference / kDeg, "deg");
  figure("mirror_flexion_joint1_turned_5deg_at_arm_deg", arm_deg_when_joint1_turned, "deg");
  limits.expect_within();
  // The reference means something: the ideal turn still lags the arm.
  EXPECT_GT(max_reference, 5.0 * kDeg);
  EXPECT_LE(max_error, max_reference + 3.0 * kDeg);
  // Joint 1 is on its way while the arm is still near hanging: 5 deg of
  // the ideal turn take 50 ms from 2 deg up, the arm is then 6 deg up, and
  // the servos' lag adds 2 deg, the ticks 1 (the late turn: 18 deg).
  EXPECT_GT(arm_deg_when_joint1_turned, 0.0);
  EXPECT_LE(arm_deg_when_joint1_turned, 10.0);
  // And it ends in the flexion's plane, joint 3 against it (no spin).
  const JointAngles end = actual_joints(*session);
  EXPECT_NEAR(end[0], 90.0 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(end[1], -90.0 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(end[2], -90.0 * kDeg, 1.0 * kDeg);
}

/// Runs `ticks` ticks feeding `target(t)` at every tick (nullopt: no sample).
template <class Target>
void run(RigSession& s, Mirror& mirror, LimitCheck& limits, int ticks, Target&& target,
         bool stale = false) {
  for (int k = 0; k < ticks; ++k) {
    const double t = s.time_s();
    const std::optional<Rotation> q = target(t);
    if (q) {
      mirror.on_sample(*q, t, stale);
    }
    mirror.tick();
    limits.record(s);
  }
}

double model_error_rad(RigSession& s, const Rotation& target) {
  return forward_kinematics(mechanism_of(s.rig()), actual_joints(s)).angular_distance_rad(target);
}

TEST(Mirror, OutOfReachItClampsWithTheDistanceAndFollowsAgainWithoutAJump) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  Mirror mirror(*session, MirrorOptions{});
  LimitCheck limits{rig, 0.01, {}};
  // In reach, then the student's plane of elevation sweeps on to 170 deg
  // (the model's stops at 140) and back.
  auto plane_at = [](double t) {
    if (t < 1.0) {
      return 110.0;
    }
    if (t < 2.0) {
      return 110.0 + 60.0 * (t - 1.0);
    }
    if (t < 4.0) {
      return 170.0;
    }
    return std::max(110.0, 170.0 - 60.0 * (t - 4.0));
  };
  run(*session, mirror, limits, 350, [&](double t) { return isb_deg(plane_at(t), 90, 0); });
  MirrorStatus st = mirror.status();
  EXPECT_EQ(st.state, MirrorState::following);
  EXPECT_TRUE(st.clamped);
  const double reference = brute_nearest_rad(rig, isb_deg(170, 90, 0));
  EXPECT_NEAR(st.clamp_distance_rad, reference, 0.05 * kDeg);
  // The model stands at the nearest reachable pose (within the deadband).
  EXPECT_NEAR(model_error_rad(*session, isb_deg(170, 90, 0)), reference, 1.0 * kDeg);
  run(*session, mirror, limits, 300, [&](double t) { return isb_deg(plane_at(t), 90, 0); });
  st = mirror.status();
  EXPECT_FALSE(st.clamped);
  EXPECT_LT(model_error_rad(*session, isb_deg(110, 90, 0)), 1.0 * kDeg);
  limits.expect_within();
}

TEST(Mirror, AStaleSensorHoldsAndItMovesToTheNewTargetWithinLimits) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  Mirror mirror(*session, MirrorOptions{});
  LimitCheck limits{rig, 0.01, {}};
  // Moving, then the driver calls its output stale while it moves on.
  run(*session, mirror, limits, 200, [](double t) { return circumduction(t, 90.0); });
  run(
      *session, mirror, limits, 50, [](double t) { return circumduction(t, 90.0); }, true);
  MirrorStatus st = mirror.status();
  EXPECT_EQ(st.state, MirrorState::holding);
  EXPECT_EQ(st.hold_reason, HoldReason::stale_sensor);
  // At rest: the servos have not moved over the last 20 ticks, and the
  // command creeps by less than 0.01 deg a tick.
  const ServoBus::Units rest = session->simulated_rig()->bus().actual_units();
  const std::size_t n = limits.commands.size();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(limits.commands[n - 1][i] - limits.commands[n - 2][i]), 0.01 * kDeg);
  }
  run(
      *session, mirror, limits, 20, [](double t) { return circumduction(t, 90.0); }, true);
  EXPECT_EQ(session->simulated_rig()->bus().actual_units(), rest);
  // Fresh samples again after 0.5 s (a short gap): it moves on to them.
  const Rotation target = isb_deg(30, 100, 10);
  run(*session, mirror, limits, 200, [&](double) { return target; });
  st = mirror.status();
  EXPECT_EQ(st.state, MirrorState::following);
  EXPECT_LT(model_error_rad(*session, target), 1.0 * kDeg);
  limits.expect_within();
}

TEST(Mirror, ALostLinkHoldsAndALongGapWaitsForTheKey) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  MirrorOptions mo;
  Mirror mirror(*session, mo);
  LimitCheck limits{rig, 0.01, {}};
  run(*session, mirror, limits, 150, [](double t) { return circumduction(t, 90.0); });
  // The link goes: no samples for 1.5 s (longer than long_gap_s).
  mirror.set_link_lost(true);
  auto none = [](double) { return std::optional<Rotation>{}; };
  run(*session, mirror, limits, 150, none);
  EXPECT_EQ(mirror.status().state, MirrorState::holding);
  EXPECT_EQ(mirror.status().hold_reason, HoldReason::link_lost);
  const JointAngles held = limits.commands.back();
  mirror.set_link_lost(false);
  const Rotation target = isb_deg(30, 100, 10);
  run(*session, mirror, limits, 100, [&](double) { return target; });
  // Samples are back, but the gap was long: it waits, still.
  EXPECT_EQ(mirror.status().state, MirrorState::waiting_for_key);
  EXPECT_GT(mirror.status().last_gap_s, mo.long_gap_s);
  EXPECT_EQ(limits.commands.back(), held);
  ASSERT_TRUE(mirror.resume());
  run(*session, mirror, limits, 200, [&](double) { return target; });
  EXPECT_EQ(mirror.status().state, MirrorState::following);
  EXPECT_LT(model_error_rad(*session, target), 1.0 * kDeg);
  limits.expect_within();
}

TEST(Mirror, AShortGapInTheSamplesHoldsAndThenFollowsWithoutAKey) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  Mirror mirror(*session, MirrorOptions{});
  LimitCheck limits{rig, 0.01, {}};
  run(*session, mirror, limits, 150, [](double t) { return circumduction(t, 90.0); });
  run(*session, mirror, limits, 30, [](double) { return std::optional<Rotation>{}; });
  EXPECT_EQ(mirror.status().state, MirrorState::holding);
  EXPECT_EQ(mirror.status().hold_reason, HoldReason::no_samples);
  run(*session, mirror, limits, 200, [](double t) { return circumduction(t, 90.0); });
  EXPECT_EQ(mirror.status().state, MirrorState::following);
  EXPECT_LT(mirror.status().last_gap_s, 1.0);
  limits.expect_within();
}

// A remote station's sample arrives already old (its latency): the age,
// the staleness and the lag count from when it was measured. The rule:
// stale after stale_after_s (50 ms) of age, so a sample 40 ms old on
// arrival is stale 30 ms later, where a fresh one is still followed.
TEST(Mirror, ASampleThatArrivesOldIsStaleSooner) {
  const RigDescription rig = hobby_gimbal();
  for (const double age_s : {0.0, 0.04}) {
    SCOPED_TRACE(age_s);
    auto session = simulated_session(rig, 100.0);
    ASSERT_NE(session, nullptr);
    Mirror mirror(*session, MirrorOptions{});
    const Rotation target = isb_deg(90.0, 30.0, 0.0);
    mirror.on_sample(target, 0.0, false, age_s);
    ASSERT_TRUE(mirror.status().age_s);
    EXPECT_NEAR(*mirror.status().age_s, age_s, 1e-12);
    mirror.tick();  // 0 ms after the arrival: fresh either way
    EXPECT_EQ(mirror.state(), MirrorState::following);
    for (int i = 0; i < 3; ++i) {  // 30 ms later
      mirror.tick();
    }
    if (age_s == 0.0) {
      EXPECT_EQ(mirror.state(), MirrorState::following);
    } else {
      EXPECT_EQ(mirror.state(), MirrorState::holding);
      EXPECT_EQ(mirror.status().hold_reason, HoldReason::no_samples);
    }
  }
}

TEST(Mirror, TheEStopFreezesTheModelWithinATickAndRecoverFollowsAgain) {
  const RigDescription rig = hobby_gimbal();
  auto session = simulated_session(rig, 100.0);
  ASSERT_NE(session, nullptr);
  Mirror mirror(*session, MirrorOptions{});
  LimitCheck limits{rig, 0.01, {}};
  auto student = [](double t) { return circumduction(t, 90.0); };
  run(*session, mirror, limits, 150, student);
  session->controller().request_stop();
  const JointAngles before = limits.commands.back();
  run(*session, mirror, limits, 50, student);
  EXPECT_EQ(mirror.status().state, MirrorState::stopped);
  // Frozen from the tick after the stop: every command since is the last
  // one before it.
  for (std::size_t k = limits.commands.size() - 50; k < limits.commands.size(); ++k) {
    EXPECT_EQ(limits.commands[k], before);
  }
  ASSERT_TRUE(session->recover().ok());
  mirror.restart();
  // The stop broke the command's history: check the limits from here.
  LimitCheck after{rig, 0.01, {}};
  after.commands.push_back(before);
  after.commands.push_back(before);
  run(*session, mirror, after, 300, student);
  EXPECT_EQ(mirror.status().state, MirrorState::following);
  EXPECT_LT(model_error_rad(*session, student(session->time_s())), 5.0 * kDeg);
  after.expect_within();
}

// The mirror's tick allocates nothing: following, clamped, stale, holding
// with no samples, waiting for the key, stopped (extends the session's
// allocation test, session_test.cpp, to the mirror).
TEST(Mirror, EveryTickIsAllocationFree) {
  const RigDescription rig = hobby_gimbal();
  for (const double rate : {100.0, 1000.0}) {
    auto session = simulated_session(rig, rate);
    ASSERT_NE(session, nullptr);
    Mirror mirror(*session, MirrorOptions{});
    const int per_s = static_cast<int>(rate);
    std::vector<Rotation> targets;
    for (int k = 0; k < 9 * per_s; ++k) {
      const double t = k / rate;
      targets.push_back(t < 3.0   ? circumduction(t, 90.0)
                        : t < 5.0 ? isb_deg(170, 90, 0)               // out of reach
                                  : isb_deg(0.2 * (k % 7), 0.3, 0));  // near the singularity
    }
    const std::size_t before = control_test::allocation_count();
    for (int k = 0; k < 9 * per_s; ++k) {
      const bool gap = k >= 6 * per_s && k < 8 * per_s;    // no samples: hold, then the key
      const bool stale = k >= 5 * per_s && k < 6 * per_s;  // stale
      if (!gap) {
        mirror.on_sample(targets[static_cast<std::size_t>(k)], k / rate, stale);
      }
      if (k == 8 * per_s + per_s / 2) {
        (void)mirror.resume();
      }
      mirror.tick();
    }
    session->controller().request_stop();
    for (int k = 0; k < 20; ++k) {
      mirror.on_sample(targets[0], 9.0 + k / rate, false);
      mirror.tick();
    }
    const std::size_t after = control_test::allocation_count();
    EXPECT_EQ(after - before, 0U) << "at " << rate << " Hz";
    EXPECT_EQ(mirror.state(), MirrorState::stopped);
  }
}

}  // namespace
}  // namespace swingspin::rig
