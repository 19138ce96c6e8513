// Playback of a recorded movement (rig/playback.hpp, `drive --recording`).
//
// References, independent of the code under test: the recordings are made
// from analytic joint motions (1 - cos profiles) through rotation matrices
// about the rig's axes; the speed a joint may keep is its limit times the
// planning fraction, so where the asked pace would exceed it the pace the
// playback may keep is that over the analytic joint speed, and the
// playback's duration is the integral of the recorded time over it (a fine
// quadrature here); the nearest reachable pose of an out-of-reach row is a
// brute-force search over a joint grid; the limits are checked on the
// commands the simulated servos received, tick by tick.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/playback.hpp"
#include "swingspin/rig/session.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

/// The humerus orientation for joint angles: rotation matrices about the
/// rig's axes at the zero pose, composed (product of exponentials).
Eigen::Matrix3d fk_matrix(const RigDescription& rig, const JointAngles& a) {
  const Mechanism m = mechanism_of(rig);
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i < 3; ++i) {
    r = r * Eigen::AngleAxisd(a[i], m.axes_thorax[i]).toRotationMatrix();
  }
  return r * m.q_thorax_humerus_zero.matrix();
}

Rotation fk(const RigDescription& rig, const JointAngles& a) {
  return Rotation::from_unit(Eigen::Quaterniond(fk_matrix(rig, a)).normalized());
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

using JointMotion = std::function<JointAngles(double)>;

/// Rows every `dt_s` over [0, duration_s] of `motion`.
std::vector<PlaybackPose> record(const RigDescription& rig, const JointMotion& motion,
                                 double duration_s, double dt_s = 0.01) {
  std::vector<PlaybackPose> poses;
  const auto n = static_cast<std::size_t>(std::lround(duration_s / dt_s));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    poses.push_back(PlaybackPose{t, fk(rig, motion(t)), k + 12});
  }
  return poses;
}

/// Joint 2 (elevation, negative raised on the gimbal) from -40 to -120 deg
/// and back over period_s, joint 1 from 30 to 70 deg: rest at both ends,
/// away from the singular poses (elevation 0 and 180).
JointMotion raise_and_lower(double period_s) {
  const double w = 2.0 * kPi / period_s;
  return [w](double t) {
    const double c = 1.0 - std::cos(w * t);
    return JointAngles{(30.0 + 20.0 * c) * kDeg, (-40.0 - 40.0 * c) * kDeg, 10.0 * kDeg};
  };
}

TEST(Playback, AnAnalyticMotionWithinTheLimitsIsPlayedAtItsPaceExactly) {
  const RigDescription rig = gimbal();
  const JointMotion motion = raise_and_lower(4.0);  // peak 63 deg/s, 99 deg/s^2 (joint 2)
  const std::vector<PlaybackPose> poses = record(rig, motion, 4.0);
  auto pp = plan_playback(rig, motion(0.0), poses, {}, "analytic.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  EXPECT_TRUE(pp->slowed.empty()) << slowed_text(pp->slowed.front());
  EXPECT_TRUE(pp->clamped.empty());
  EXPECT_EQ(pp->damped_rows, 0U);
  EXPECT_NEAR(pp->recorded_s, 4.0, 1e-12);
  // The rows' joints are the analytic ones (the same IK branch, from the
  // start).
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const JointAngles want = motion(poses[k].t_s);
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_NEAR(pp->row_angles_rad[k][i], want[i], 1e-9) << "row " << k << " joint " << i;
    }
  }
  // Played at the recorded pace: the model is where the motion was, the
  // start from rest costing at most one row's time.
  const Plan& plan = pp->playback;
  // (The first and the last row are at rest: one row's time more each.)
  EXPECT_GE(plan.duration_s(), 4.0);
  EXPECT_LE(plan.duration_s(), 4.0 + 2 * 0.01 + 0.01);
  double worst = 0.0;
  for (const PlanSample& s : plan.samples()) {
    double best = kPi;
    for (const double lag : {0.0, 0.005, 0.01}) {
      best = std::min(best, angle_between(fk_matrix(rig, s.angles_rad),
                                          fk_matrix(rig, motion(std::max(0.0, s.t_s - lag)))));
    }
    worst = std::max(worst, best);
  }
  figure("playback_analytic_worst_error_deg", worst / kDeg, "deg");
  EXPECT_LT(worst, 0.05 * kDeg);
}

TEST(Playback, FasterThanAJointMaySpinIsSlowedToWhatTheLimitAllowsAndReported) {
  // Accelerations high enough that only the speed limit binds: the pace
  // the playback may keep is then 0.9 * 400 deg/s over the joint's
  // analytic speed, everywhere the asked pace exceeds that.
  RigDescription rig = gimbal();
  for (JointSpec& j : rig.joints) {
    j.max_accel_rad_s2 = 400'000.0 * kDeg;
  }
  const double period = 2.0;
  const double w = 2.0 * kPi / period;
  const JointMotion motion = raise_and_lower(period);  // joint 2 peak 126 deg/s at 1x
  const double speed = 4.0;
  const std::vector<PlaybackPose> poses = record(rig, motion, period, 0.005);
  PlaybackOptions o;
  o.speed = speed;
  auto pp = plan_playback(rig, motion(0.0), poses, o, "fast.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  // Joint 2 moves at 40 w sin(w s) deg per recorded second (the fastest).
  const double vmax = 0.9 * 400.0;
  const auto allowed = [&](double s) {
    const double v = 40.0 * w * std::abs(std::sin(w * s));
    return v * speed > vmax ? vmax / v : speed;
  };
  // Slowed where the asked pace is over the limit (below 0.95 x 4): two
  // lobes around the speed peaks at T/4 and 3T/4.
  const double edge = std::asin(vmax / (40.0 * w * 0.95 * speed)) / w;
  ASSERT_EQ(pp->slowed.size(), 2U);
  const double expected_pace = vmax / (40.0 * w);
  for (std::size_t k = 0; k < 2; ++k) {
    const SlowedSpan& sp = pp->slowed[k];
    SCOPED_TRACE(slowed_text(sp));
    const double centre = period / 4.0 + static_cast<double>(k) * period / 2.0;
    EXPECT_NEAR(sp.from_s, centre - (period / 4.0 - edge), 0.02);
    EXPECT_NEAR(sp.to_s, centre + (period / 4.0 - edge), 0.02);
    EXPECT_NEAR(sp.pace, expected_pace, 0.01 * expected_pace);
    EXPECT_FALSE(sp.from_rest);
    EXPECT_FALSE(sp.to_rest);
  }
  // The duration: the integral of ds / pace (fine midpoint quadrature).
  double expected_s = 0.0;
  const int steps = 400'000;
  for (int k = 0; k < steps; ++k) {
    const double s = (k + 0.5) * period / steps;
    expected_s += period / steps / allowed(s);
  }
  figure("playback_slowed_duration_s", pp->playback.duration_s(), "s");
  // (Within a control period, to which the end is rounded up, and the
  // rest at the first and last rows, a quarter row each at 4x.)
  EXPECT_NEAR(pp->playback.duration_s(), expected_s, 0.01 + 2 * 0.005 / 4 + 1e-3 * expected_s);
  // And the samples keep the limit, at most touching it.
  EXPECT_LE(pp->playback.peak_speed_rad_s()[1], 400.0 * kDeg * (1.0 + 1e-9));
  EXPECT_GT(pp->playback.peak_speed_rad_s()[1], 0.85 * 400.0 * kDeg);
}

TEST(Playback, AnOutOfReachStretchIsClampedToTheNearestPoseAndReported) {
  const RigDescription rig = gimbal();
  // Axial rotation (joint 3, limits +-100 deg) from 60 to 130 deg and back.
  const double period = 3.0;
  const double w = 2.0 * kPi / period;
  const JointMotion motion = [w](double t) {
    return JointAngles{40.0 * kDeg, -60.0 * kDeg, (60.0 + 35.0 * (1.0 - std::cos(w * t))) * kDeg};
  };
  const std::vector<PlaybackPose> poses = record(rig, motion, period);
  auto pp = plan_playback(rig, motion(0.0), poses, {}, "reach.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  ASSERT_EQ(pp->clamped.size(), 1U);
  const ClampedSpan& c = pp->clamped.front();
  SCOPED_TRACE(clamped_text(c));
  // Out of reach where 60 + 35 (1 - cos) > 100 (the row times, 10 ms).
  const double from = std::acos(1.0 - 40.0 / 35.0) / w;
  EXPECT_NEAR(c.from_s, from, 0.011);
  EXPECT_NEAR(c.to_s, period - from, 0.011);
  EXPECT_EQ(c.first_line, static_cast<std::size_t>(std::ceil(from / 0.01)) + 12);
  // The largest distance: at the 130 deg row, against a brute-force search
  // of the reachable poses: a 2 deg joint grid, then a 0.1 deg grid around
  // its best point (a grid point can only be farther than the true
  // nearest, by at most the fine grid's half-diagonal).
  const Eigen::Matrix3d peak = fk_matrix(rig, motion(period / 2.0));
  double grid_best = kPi;
  JointAngles centre{};
  const auto search = [&](const JointAngles& lo, const JointAngles& hi, double step) {
    JointAngles best_at = centre;
    for (double a = lo[0]; a <= hi[0] + 1e-9; a += step) {
      for (double b = lo[1]; b <= hi[1] + 1e-9; b += step) {
        for (double g = lo[2]; g <= hi[2] + 1e-9; g += step) {
          const double d = angle_between(fk_matrix(rig, {a, b, g}), peak);
          if (d < grid_best) {
            grid_best = d;
            best_at = {a, b, g};
          }
        }
      }
    }
    centre = best_at;
  };
  JointAngles lo{};
  JointAngles hi{};
  for (std::size_t i = 0; i < 3; ++i) {
    lo[i] = rig.joints[i].min_rad;
    hi[i] = rig.joints[i].max_rad;
  }
  search(lo, hi, 2.0 * kDeg);
  for (std::size_t i = 0; i < 3; ++i) {
    lo[i] = std::max(rig.joints[i].min_rad, centre[i] - 2.0 * kDeg);
    hi[i] = std::min(rig.joints[i].max_rad, centre[i] + 2.0 * kDeg);
  }
  search(lo, hi, 0.1 * kDeg);
  figure("playback_clamp_distance_deg", c.max_distance_rad / kDeg, "deg");
  EXPECT_LE(c.max_distance_rad, grid_best + 1e-6);
  EXPECT_GE(c.max_distance_rad, grid_best - 0.09 * kDeg);
  // The clamped rows' joints stay within the limits and their pose is as
  // far from the recorded one as the span says at most.
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const JointAngles& a = pp->row_angles_rad[k];
    ASSERT_TRUE(within_limits(rig, a)) << "row " << k;
    ASSERT_LE(angle_between(fk_matrix(rig, a), poses[k].q_thorax_humerus.matrix()),
              c.max_distance_rad + 1e-9)
        << "row " << k;
  }
}

TEST(Playback, RunOnTheSimulatedServosEveryCommandKeepsTheLimits) {
  // The hobby-servo gimbal, a motion its joints cannot follow at 2x (joint
  // 2 would accelerate at 6300 deg/s^2, over its 4000): slowed, and every
  // command the servos receive within the speed and acceleration limits.
  const RigDescription rig = load_rig("rigs/gimbal_yxy_maestro.toml");
  const JointMotion motion = raise_and_lower(1.0);  // joint 2 peak 251 deg/s at 1x
  const std::vector<PlaybackPose> poses = record(rig, motion, 1.0);
  SessionOptions so;
  so.rate_hz = 100.0;
  so.progress_hz = 100.0;  // the progress callback at every tick
  auto session = RigSession::open_simulated(rig, so);
  ASSERT_TRUE(session) << session.error().message;
  RigSession& s = **session;
  PlaybackOptions o;
  o.speed = 2.0;
  auto pp = plan_playback(rig, s.controller().command_rad(), poses, o, "servos.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  EXPECT_FALSE(pp->slowed.empty());
  ASSERT_TRUE(s.run_plan(pp->approach));
  std::vector<JointAngles> commands;
  auto on_tick = [&](const MoveProgress& /*after every tick*/) {
    const auto u = s.simulated_rig()->bus().commanded_units();
    ASSERT_TRUE(u.has_value());
    JointAngles a{};
    for (std::size_t i = 0; i < 3; ++i) {
      a[i] = rig.joints[i].servo.to_angle_rad((*u)[i]);
    }
    commands.push_back(a);
  };
  on_tick({});  // the command the playback starts from
  auto played = s.run_plan(pp->playback, on_tick);
  ASSERT_TRUE(played) << played.error().message;
  ASSERT_GE(commands.size(), pp->playback.ticks());
  const double dt = 0.01;
  // The servo units' resolution adds a rounding step to each difference.
  double speed_share = 0.0;
  double accel_share = 0.0;
  for (std::size_t k = 1; k < commands.size(); ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      const double v = std::abs(commands[k][i] - commands[k - 1][i]) / dt;
      speed_share = std::max(speed_share, v / rig.joints[i].max_speed_rad_s);
      if (k >= 2) {
        const double a =
            std::abs(commands[k][i] - 2.0 * commands[k - 1][i] + commands[k - 2][i]) / (dt * dt);
        accel_share = std::max(accel_share, a / rig.joints[i].max_accel_rad_s2);
      }
    }
  }
  figure("playback_servo_speed_share", speed_share, "");
  figure("playback_servo_accel_share", accel_share, "");
  EXPECT_LE(speed_share, 1.0 + 1e-3);
  EXPECT_LE(accel_share, 1.0 + 0.02);
  // It ends where the recording ends, within the servos' deadbands.
  EXPECT_LE(angle_between(fk_matrix(rig, played->final_angles_rad),
                          poses.back().q_thorax_humerus.matrix()),
            s.settle_tolerance_rad());
}

/// Rows every 10 ms of ISB angles (deg) given as a function of time.
std::vector<PlaybackPose> record_isb(const std::function<std::array<double, 3>(double)>& isb,
                                     double duration_s) {
  std::vector<PlaybackPose> poses;
  for (std::size_t k = 0; k * 10 <= static_cast<std::size_t>(duration_s * 1000.0); ++k) {
    const double t = 0.01 * static_cast<double>(k);
    const std::array<double, 3> a = isb(t);
    poses.push_back(
        PlaybackPose{t, rotation_from_isb(a[0] * kDeg, a[1] * kDeg, a[2] * kDeg), k + 12});
  }
  return poses;
}

/// Where the model stands at the start: the first row's pose, by the
/// closed-form IK within the limits nearest the zero pose.
JointAngles pp_start_for(const RigDescription& rig, const PlaybackPose& first) {
  auto j = solve_ik_within_limits(rig, first.q_thorax_humerus, {0.0, 0.0, 0.0});
  EXPECT_TRUE(j.has_value());
  return j ? *j : JointAngles{};
}

/// Every row's joints reach its pose exactly (no damped compromise).
void expect_rows_exact(const RigDescription& rig, const PlaybackPlan& pp,
                       const std::vector<PlaybackPose>& poses) {
  for (std::size_t k = 0; k < poses.size(); ++k) {
    ASSERT_LT(
        angle_between(fk_matrix(rig, pp.row_angles_rad[k]), poses[k].q_thorax_humerus.matrix()),
        1e-6)
        << "row " << k << " at " << poses[k].t_s << " s";
  }
}

/// The ISB axial angle (deg) that makes plane 90, elevation 0 the zero
/// pose (the arm hanging, not turned): the first and third ISB angles are
/// about the same axis there, so one of +-90 cancels the plane.
double axial_cancelling_plane_90() {
  for (const double a : {90.0, -90.0}) {
    if (rotation_from_isb(90.0 * kDeg, 0.0, a * kDeg).angular_distance_rad(Rotation::identity()) <
        1e-9) {
      return a;
    }
  }
  ADD_FAILURE() << "no axial angle cancels the plane at elevation 0";
  return 0.0;
}

TEST(Playback, LeavingTheHangingPoseTheApproachTurnsTheAlignedJointsAndEveryRowIsExact) {
  // Hanging still (the zero pose) for half a second, then raised in the
  // plane of flexion (90 deg): the model starts at its zero pose, and the
  // aligned joints turn into the configuration the rising arm needs during
  // the move to the first row, the arm not moving, not once the arm rises
  // (track_ik alone, causal, would keep the joints and lag behind the arm
  // until 10 deg from the singular pose, then turn them at once).
  const RigDescription rig = gimbal();
  const double axial = axial_cancelling_plane_90();
  const auto isb = [axial](double t) {
    const double e = t < 0.5 ? 0.0 : 60.0 * (1.0 - std::cos(kPi * (t - 0.5) / 1.5)) / 2.0;
    return std::array<double, 3>{90.0, e, axial};
  };
  const std::vector<PlaybackPose> poses = record_isb(isb, 2.0);
  ASSERT_LT(poses.front().q_thorax_humerus.angular_distance_rad(Rotation::identity()), 1e-9);
  auto pp = plan_playback(rig, {0.0, 0.0, 0.0}, poses, {}, "flexion.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  expect_rows_exact(rig, *pp, poses);
  EXPECT_EQ(pp->damped_rows, 0U);
  EXPECT_TRUE(pp->slowed.empty()) << slowed_text(pp->slowed.front());
  // The approach turns joint 1 (and 3 against it) by about 90 deg, the arm
  // hanging all the while; it ends with joint 1 where the rising arm has it.
  EXPECT_GT(std::abs(pp->approach.final_angles_rad()[0]), 80.0 * kDeg);
  EXPECT_NEAR(pp->approach.final_angles_rad()[0], pp->row_angles_rad[60][0], 1e-6);
  for (const PlanSample& sm : pp->approach.samples()) {
    ASSERT_LT(angle_between(fk_matrix(rig, sm.angles_rad), Eigen::Matrix3d::Identity()), 1e-6);
  }
  // And the playback's joints never jump: no step is larger than the
  // rising arm's own (at most 63 deg/s, 0.63 deg a tick).
  const std::vector<PlanSample>& smp = pp->playback.samples();
  for (std::size_t k = 1; k < smp.size(); ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_LT(std::abs(smp[k].angles_rad[i] - smp[k - 1].angles_rad[i]), 0.7 * kDeg)
          << "tick " << k << " joint " << i + 1;
    }
  }
}

TEST(Playback, APassThroughTheHangingPoseTurnsTheAlignedJointsThereAndIsReportedAsSlowed) {
  // Lowered from 40 deg of abduction (plane 0) to hanging at 1 s, then
  // raised in the plane of flexion (90, with the axial angle that keeps the
  // orientation continuous through the hanging pose): the joints must turn
  // about 90 deg together at the hanging pose, which the recorded pace
  // leaves no time for.
  const RigDescription rig = gimbal();
  const double axial = axial_cancelling_plane_90();
  const auto isb = [axial](double t) {
    const double e = 40.0 * (1.0 + std::cos(kPi * t)) / 2.0;  // 40 -> 0 -> 40 over 2 s
    return t < 1.0 ? std::array<double, 3>{0.0, e, 0.0} : std::array<double, 3>{90.0, e, axial};
  };
  const std::vector<PlaybackPose> poses = record_isb(isb, 2.0);
  for (std::size_t k = 1; k < poses.size(); ++k) {
    ASSERT_LT(poses[k].q_thorax_humerus.angular_distance_rad(poses[k - 1].q_thorax_humerus),
              1.0 * kDeg)
        << "the recording itself is continuous";
  }
  const JointAngles start = pp_start_for(rig, poses.front());
  auto pp = plan_playback(rig, start, poses, {}, "through.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  expect_rows_exact(rig, *pp, poses);
  ASSERT_EQ(pp->slowed.size(), 1U);
  EXPECT_NEAR(pp->slowed.front().from_s, 1.0, 0.1);
  EXPECT_NEAR(pp->slowed.front().to_s, 1.0, 0.1);
  EXPECT_LT(pp->slowed.front().pace, 0.1);
  // The turn takes at least what joint 1's speed limit allows for it.
  EXPECT_GT(pp->playback.duration_s(), 2.0 + 80.0 / 400.0);
}

TEST(Playback, ARecordingThatTurnsBackInTimeOrHasOneRowIsRefusedNamingTheLine) {
  const RigDescription rig = gimbal();
  std::vector<PlaybackPose> poses = record(rig, raise_and_lower(4.0), 0.1);
  poses[5].t_s = poses[3].t_s;
  auto pp = plan_playback(rig, {}, poses, {}, "rec.csv");
  ASSERT_FALSE(pp);
  EXPECT_NE(pp.error().message.find("rec.csv:17:"), std::string::npos) << pp.error().message;
  // Two rows are enough: from rest to rest between them.
  poses.resize(2);
  poses[1].t_s = 0.5;
  pp = plan_playback(rig, raise_and_lower(4.0)(0.0), poses, {}, "rec.csv");
  ASSERT_TRUE(pp) << pp.error().message;
  EXPECT_TRUE(std::isfinite(pp->playback.duration_s()));
  EXPECT_GE(pp->playback.duration_s(), 0.5);
  EXPECT_LE(pp->playback.duration_s(), 1.0 + 0.01);
  poses.resize(1);
  pp = plan_playback(rig, {}, poses, {}, "rec.csv");
  ASSERT_FALSE(pp);
  EXPECT_NE(pp.error().message.find("at least two rows"), std::string::npos);
  PlaybackOptions o;
  o.speed = 0.0;
  pp = plan_playback(rig, {}, record(rig, raise_and_lower(4.0), 0.1), o, "rec.csv");
  ASSERT_FALSE(pp);
  EXPECT_NE(pp.error().message.find("--speed"), std::string::npos);
}

TEST(Playback, ARecordingIsReadCalibratedAsRecorded) {
  // The header's mounting: q_world_imu = q_world_thorax q_thorax_humerus
  // q_humerus_imu, so the poses are the thorax-humerus orientations the
  // rows were made from.
  const RigDescription rig = gimbal();
  readout_io::Recording rec;
  SensorMounting m;
  m.q_humerus_imu = Rotation::from_unit_axis_angle(Eigen::Vector3d(1, 2, 3).normalized(), 0.7);
  m.q_world_thorax = Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(), 1.1);
  rec.header.mounting = m;
  const JointMotion motion = raise_and_lower(2.0);
  for (std::size_t k = 0; k < 50; ++k) {
    readout_io::RecordingRow row;
    row.t_s = 0.02 * static_cast<double>(k);
    row.q_world_imu = m.q_world_thorax * fk(rig, motion(row.t_s)) * m.q_humerus_imu;
    row.line = k + 12;
    rec.rows.push_back(row);
  }
  const std::vector<PlaybackPose> poses = recording_poses(rec, rig);
  ASSERT_EQ(poses.size(), rec.rows.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_NEAR(poses[k].t_s, rec.rows[k].t_s, 1e-12);
    EXPECT_EQ(poses[k].line, k + 12);
    EXPECT_LT(
        angle_between(poses[k].q_thorax_humerus.matrix(), fk_matrix(rig, motion(rec.rows[k].t_s))),
        1e-6)
        << "row " << k;
  }
}

}  // namespace
}  // namespace swingspin::rig
