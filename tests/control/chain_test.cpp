// The whole chain on the simulated rig: rig file -> sequence -> planner ->
// controller -> loop -> simulated servos, measured on the sim's own forward
// kinematics (ShoulderModel), never from the planner's numbers, and read
// with rotation matrices written out here.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "control_fixtures.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::control_test {
namespace {

constexpr double kPeriod = 0.01;  // 100 Hz, the hobby servos' rate

const std::array<const char*, 6> kSequences = {
    "sequences/codman.seq",    "sequences/circumduction.seq", "sequences/diadochal.seq",
    "sequences/pure_spin.seq", "sequences/two_paths.seq",     "sequences/flexion.seq"};

Eigen::Vector3d long_axis(const Eigen::Matrix3d& q_thorax_humerus) {
  return q_thorax_humerus.col(1);  // humerus Y in thorax coordinates
}

Rotation rotation_of(const Eigen::Matrix3d& m) {
  auto r = Rotation::from_matrix(m);
  EXPECT_TRUE(r.has_value());
  return r ? *r : Rotation::identity();
}

std::unique_ptr<swingspin::rig::RigSession> open_session(const RigDescription& rig) {
  swingspin::rig::SessionOptions so;
  so.rate_hz = 100.0;
  auto s = swingspin::rig::RigSession::open_simulated(rig, so);
  if (!s) {
    ADD_FAILURE() << "open_simulated: " << s.error().message;
    return nullptr;
  }
  return std::move(s).value();
}

TEST(Chain, CodmansParadoxLeavesTheArmHangingTurnedMinus90DegAboutItsLongAxis) {
  const RigDescription rig = load_rig(kGimbalRig);
  auto session = open_session(rig);
  ASSERT_NE(session, nullptr);
  swingspin::rig::RigSession& s = *session;
  const Eigen::Matrix3d start = s.measured_orientation().matrix();
  auto seq =
      sequence::load_sequence_file(source_path("sequences/codman.seq"), s.measured_orientation());
  ASSERT_TRUE(seq.has_value()) << seq.error().message;
  int moves = 0;
  for (const sequence::Step& step : seq->steps) {
    if (step.kind == sequence::StepKind::wait) {
      s.hold(step.wait_s);
      continue;
    }
    auto m = s.move_to(step.target, step.mode);
    ASSERT_TRUE(m.has_value()) << "line " << step.line << ": " << m.error().message;
    ++moves;
  }
  EXPECT_EQ(moves, 4);  // home and the three swings
  const Eigen::Matrix3d end = s.measured_orientation().matrix();

  // The long axis is back where it started ...
  EXPECT_LE(angle_between(long_axis(start), long_axis(end)), 1.0 * kDeg);
  // ... and the rotation from the start is about it, by -90 deg (external
  // rotation): what faced forwards now faces out to the side (+Z).
  const Eigen::Matrix3d from_start = end * start.transpose();
  EXPECT_NEAR(signed_angle_about(from_start, long_axis(start)), -90.0 * kDeg, 1.5 * kDeg);
  EXPECT_NEAR(rotation_angle(from_start), 90.0 * kDeg, 1.5 * kDeg);
  EXPECT_LE(angle_between(end.col(0), Eigen::Vector3d::UnitZ()), 1.5 * kDeg);

  // The simulated rig runs far faster than real time; recorded, not
  // asserted (the machine is shared; the benchmark measures it).
  const double speedup = s.wall_s() > 0.0 ? s.time_s() / s.wall_s() : 0.0;
  RecordProperty("rig_time_s", std::to_string(s.time_s()));
  RecordProperty("wall_time_s", std::to_string(s.wall_s()));
  RecordProperty("speedup_over_real_time", std::to_string(speedup));
  const drivers::LoopStats st = s.loop_stats();
  // The first tick runs at time 0, and time moves only between ticks.
  EXPECT_EQ(st.ticks, static_cast<std::uint64_t>(std::llround(s.time_s() / kPeriod)) + 1);
  EXPECT_EQ(st.overruns, 0U);
}

struct SwingSpinCase {
  const char* rig;
  std::array<double, 3> from_isb_deg;
  std::array<double, 3> to_isb_deg;
};

TEST(Chain, ASwingThenSpinMoveSwingsWithoutSpinThenSpinsAboutTheTargetLongAxis) {
  for (const SwingSpinCase& tc : {SwingSpinCase{kGimbalRig, {30, 50, 10}, {100, 80, -60}},
                                  SwingSpinCase{kGimbalRig, {0, 90, 0}, {90, 120, 60}},
                                  SwingSpinCase{kZxyRig, {90, 30, -45}, {0, 60, 70}}}) {
    SCOPED_TRACE(tc.rig);
    SimDriver d(load_rig(tc.rig), kPeriod);
    ASSERT_TRUE(d.ok());
    const auto& f = tc.from_isb_deg;
    const auto& t = tc.to_isb_deg;
    auto pre = d.move_to(rotation_of(isb_matrix(f[0], f[1], f[2])), PlanMode::joint, 60);
    ASSERT_TRUE(pre.has_value()) << pre.error().message;
    const Eigen::Matrix3d start = d.measured_matrix();
    const Eigen::Vector3d a0 = long_axis(start);
    const Eigen::Matrix3d target = isb_matrix(t[0], t[1], t[2]);
    const Eigen::Vector3d a1 = long_axis(target);
    // The move has a real swing and a real spin.
    ASSERT_GT(angle_between(a0, a1), 20.0 * kDeg);
    ASSERT_GT(std::abs(spin_relative_to(target * start.transpose(), a0)), 20.0 * kDeg);

    PlanOptions po;
    po.period_s = kPeriod;
    auto plan = plan_motion(d.rig(), d.controller().command_rad(), rotation_of(target), po);
    ASSERT_TRUE(plan.has_value()) << plan.error().message;
    // The commanded path, through forward kinematics written out here.
    const Eigen::Matrix3d cmd_start = fk_matrix(d.rig(), d.controller().command_rad());
    ASSERT_TRUE(d.controller().load_plan(&*plan));
    double swing_spin = 0.0;  // the rig's spin during the swing phase
    double spin_axis = 0.0;   // the rig's long axis off the target during the spin phase
    double cmd_swing_spin = 0.0;
    double cmd_spin_axis = 0.0;
    std::size_t swing_ticks = 0;
    std::size_t spin_ticks = 0;
    while (!d.controller().plan_done()) {
      const TickReport r = d.tick();
      const Eigen::Matrix3d now = d.measured_matrix();
      const Eigen::Matrix3d cmd = fk_matrix(d.rig(), r.command_rad);
      if (r.phase == PlanPhase::swing) {
        ++swing_ticks;
        swing_spin = std::max(swing_spin, std::abs(spin_relative_to(now * start.transpose(), a0)));
        cmd_swing_spin =
            std::max(cmd_swing_spin,
                     std::abs(spin_relative_to(cmd * cmd_start.transpose(), long_axis(cmd_start))));
      } else if (r.phase == PlanPhase::spin) {
        ++spin_ticks;
        spin_axis = std::max(spin_axis, angle_between(long_axis(now), a1));
        cmd_spin_axis = std::max(cmd_spin_axis, angle_between(long_axis(cmd), a1));
      }
    }
    d.hold(0.5);
    EXPECT_GT(swing_ticks, 5U);
    EXPECT_GT(spin_ticks, 5U);
    // What the controller commands is an exact swing, then an exact spin.
    EXPECT_LE(cmd_swing_spin, 1e-6) << "commanded spin during the swing phase";
    EXPECT_LE(cmd_spin_axis, 1e-6) << "commanded long axis off the target during the spin phase";
    // What the rig does trails the command through the servos' lag and
    // deadband. With Dynamixel servos (1 count = 0.09 deg) that stays within
    // 1 deg. Hobby servos rest up to 5 us = 0.5 deg from their commands, at
    // the start already (up to 1.1 deg of orientation near the hanging pose)
    // and each joint sets off only once its command leaves the band, so the
    // measured spin reaches about 1.3 deg: 1.5 deg is allowed there.
    const bool hobby = d.rig().joints[0].servo.bus != BusKind::dynamixel;
    const double tolerance = (hobby ? 1.5 : 1.0) * kDeg;
    EXPECT_LE(swing_spin, tolerance) << "spin during the swing phase";
    EXPECT_LE(spin_axis, tolerance) << "long axis off the target during the spin phase";
    EXPECT_LE(rotation_angle(target.transpose() * d.measured_matrix()), 1.0 * kDeg);
    RecordProperty(
        std::string("swing_phase_spin_deg_") + d.rig().name + "_" + std::to_string(swing_ticks),
        std::to_string(swing_spin / kDeg));
    RecordProperty(
        std::string("spin_phase_axis_deg_") + d.rig().name + "_" + std::to_string(spin_ticks),
        std::to_string(spin_axis / kDeg));
  }
}

/// Runs every step of a sequence on `d`; moves the planner refuses are
/// skipped (and checked to be errors that left the rig still). Returns the
/// number of refused moves.
std::size_t run_sequence(SimDriver& d, const std::string& path, std::ostream& log) {
  auto seq = sequence::load_sequence_file(source_path(path), rotation_of(d.measured_matrix()));
  if (!seq) {
    ADD_FAILURE() << path << ": " << seq.error().message;
    return 0;
  }
  std::size_t refused = 0;
  for (const sequence::Step& step : seq->steps) {
    if (step.kind == sequence::StepKind::wait) {
      d.hold(step.wait_s);
      continue;
    }
    const JointAngles before = d.model().joint_angles_rad();
    const std::uint64_t writes = d.recorder().attempts();
    auto moved = d.move_to(step.target, step.mode, 20);
    if (!moved) {
      ++refused;
      log << path << ":" << step.line << " (" << step.text << "): " << moved.error().message
          << "\n";
      EXPECT_TRUE(moved.error().code == ErrorCode::unreachable ||
                  moved.error().code == ErrorCode::out_of_range)
          << moved.error().message;
      EXPECT_FALSE(moved.error().message.empty());
      EXPECT_EQ(d.recorder().attempts(), writes);
      EXPECT_EQ(d.model().joint_angles_rad(), before);
      EXPECT_EQ(d.controller().state(), ControllerState::idle);
    }
  }
  return refused;
}

TEST(Chain, EveryExampleSequenceKeepsMeasuredJointSpeedsWithinTheRigsLimits) {
  // Servos rated three times the rig's speed limit, so that the sim's own
  // speed clamp cannot hide a command that asks for too much: what the
  // servos do then follows the commands.
  sim::SimConfig fast;
  fast.speed_factor = 3.0;
  for (const char* rig_path : {kGimbalRig, kZxyRig}) {
    const RigDescription rig = load_rig(rig_path);
    for (const char* seq_path : kSequences) {
      SCOPED_TRACE(std::string(rig_path) + " " + seq_path);
      SimDriver d(rig, kPeriod, fast);
      ASSERT_TRUE(d.ok());
      std::ostringstream log;
      const std::size_t refused = run_sequence(d, seq_path, log);
      if (std::string(rig_path) == kGimbalRig) {
        EXPECT_EQ(refused, 0U) << log.str();
      }
      if (refused > 0) {
        RecordProperty(std::string("refused_") + rig.name + "_" + seq_path, log.str());
      }
      for (std::size_t i = 0; i < 3; ++i) {
        const double limit = rig.joints[i].max_speed_rad_s;
        EXPECT_LE(d.peak_measured_speed()[i], limit * 1.02)
            << "joint " << i + 1 << " measured " << d.peak_measured_speed()[i] / kDeg
            << " deg/s, limit " << limit / kDeg;
        EXPECT_LE(d.peak_command_speed()[i], limit * (1.0 + 1e-9))
            << "joint " << i + 1 << " commanded " << d.peak_command_speed()[i] / kDeg
            << " deg/s, limit " << limit / kDeg;
      }
      EXPECT_EQ(d.controller().fault(), ControlFault::none);
      EXPECT_EQ(d.sim().bus().rejected_writes(), 0U);
    }
  }
}

TEST(Chain, AMoveTheRigCannotMakeIsAnErrorAndTheRigDoesNotMove) {
  struct Case {
    const char* rig;
    std::array<double, 3> isb_deg;
  };
  // Gimbal: plane -90 (extension) needs joint 1 at -90 (limit -60) or
  // elevation joint +90 (limit +20). ZXY: 170 deg of abduction needs the
  // abduction joint at 170 (limit 150).
  for (const Case& c : {Case{kGimbalRig, {-90, 90, 0}}, Case{kZxyRig, {0, 170, 0}}}) {
    SCOPED_TRACE(c.rig);
    const RigDescription rig = load_rig(c.rig);
    auto session = open_session(rig);
    ASSERT_NE(session, nullptr);
    swingspin::rig::RigSession& s = *session;
    auto pre = s.move_to(rotation_of(isb_matrix(45, 45, 0)), PlanMode::swing_then_spin);
    ASSERT_TRUE(pre.has_value()) << pre.error().message;
    const JointAngles before = s.measured_angles_rad();
    const double t_before = s.time_s();
    const std::uint64_t ticks_before = s.loop_stats().ticks;
    auto refused = s.move_to(rotation_of(isb_matrix(c.isb_deg[0], c.isb_deg[1], c.isb_deg[2])),
                             PlanMode::swing_then_spin);
    ASSERT_FALSE(refused.has_value());
    EXPECT_EQ(to_string(refused.error().code), "unreachable") << refused.error().message;
    EXPECT_NE(refused.error().message.find("joint"), std::string::npos) << refused.error().message;
    EXPECT_EQ(s.measured_angles_rad(), before);
    EXPECT_EQ(s.time_s(), t_before);
    EXPECT_EQ(s.loop_stats().ticks, ticks_before);
    EXPECT_EQ(s.controller().state(), ControllerState::idle);
    EXPECT_EQ(s.controller().fault(), ControlFault::none);
    // The session goes on from where it was.
    auto after = s.move_to(rotation_of(isb_matrix(0, 30, 0)), PlanMode::swing_then_spin);
    EXPECT_TRUE(after.has_value()) << (after ? "" : after.error().message);
  }
}

TEST(Chain, APathThatLeavesTheLimitsToAReachableTargetIsOutOfRangeNotUnreachable) {
  // From the arm hanging, a pure swing towards plane of elevation 120 deg
  // passes orientations that need axial rotation -120 deg (limit -100):
  // the swing cannot be made, though the target itself can be reached (in
  // joint mode). planner.hpp: unreachable is for a target outside the
  // limits, out_of_range for a path that leaves them.
  SimDriver d(load_rig(kGimbalRig), kPeriod);
  ASSERT_TRUE(d.ok());
  const Rotation target = rotation_of(isb_matrix(120, 60, 20));
  PlanOptions po;
  po.period_s = kPeriod;
  po.mode = PlanMode::joint;
  ASSERT_TRUE(plan_motion(d.rig(), d.controller().command_rad(), target, po).has_value());
  po.mode = PlanMode::swing_then_spin;
  auto swing = plan_motion(d.rig(), d.controller().command_rad(), target, po);
  ASSERT_FALSE(swing.has_value());
  EXPECT_EQ(to_string(swing.error().code), "out_of_range") << swing.error().message;
  EXPECT_NE(swing.error().message.find("swing"), std::string::npos) << swing.error().message;
}

TEST(Chain, AMoveWhileTheStopIsLatchedIsAnErrorThatSaysSoAndNothingMoves) {
  const RigDescription rig = load_rig(kGimbalRig);
  auto session = open_session(rig);
  ASSERT_NE(session, nullptr);
  swingspin::rig::RigSession& s = *session;
  auto pre = s.move_to(rotation_of(isb_matrix(90, 45, 0)), PlanMode::swing_then_spin);
  ASSERT_TRUE(pre.has_value()) << pre.error().message;
  s.controller().request_stop();
  s.hold(0.1);
  const JointAngles before = s.measured_angles_rad();
  auto refused = s.move_to(rotation_of(isb_matrix(0, 60, 0)), PlanMode::swing_then_spin);
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("stop"), std::string::npos)
      << "the message should say the e-stop is latched: " << refused.error().message;
  EXPECT_EQ(s.measured_angles_rad(), before);
  EXPECT_EQ(to_string(s.controller().state()), "stopped");
}

TEST(Chain, RefusedSequenceMovesOnTheSecondRigLeaveTheSessionsRigStill) {
  const RigDescription rig = load_rig(kZxyRig);
  std::size_t refused = 0;
  std::size_t moves = 0;
  for (const char* seq_path : kSequences) {
    SCOPED_TRACE(seq_path);
    auto session = open_session(rig);
    ASSERT_NE(session, nullptr);
    swingspin::rig::RigSession& s = *session;
    auto seq = sequence::load_sequence_file(source_path(seq_path), s.measured_orientation());
    ASSERT_TRUE(seq.has_value()) << seq.error().message;
    for (const sequence::Step& step : seq->steps) {
      if (step.kind == sequence::StepKind::wait) {
        s.hold(step.wait_s);
        continue;
      }
      ++moves;
      const JointAngles before = s.measured_angles_rad();
      const double t_before = s.time_s();
      auto m = s.move_to(step.target, step.mode);
      if (m) {
        EXPECT_LE(m->error_rad, 1.0 * kDeg) << "line " << step.line;
        continue;
      }
      ++refused;
      EXPECT_TRUE(m.error().code == ErrorCode::unreachable ||
                  m.error().code == ErrorCode::out_of_range)
          << m.error().message;
      EXPECT_EQ(s.measured_angles_rad(), before) << "line " << step.line;
      EXPECT_EQ(s.time_s(), t_before) << "line " << step.line;
      EXPECT_EQ(s.controller().state(), ControllerState::idle);
    }
  }
  RecordProperty("zxy_sequence_moves", std::to_string(moves));
  RecordProperty("zxy_sequence_moves_refused", std::to_string(refused));
  EXPECT_GT(moves, 20U);
}

/// The largest orientation error that joint errors within the servos'
/// deadband can leave at a pose of the gimbal with the given elevation:
/// joints 1 and 3 turn about axes `elevation` apart, joint 2 about an axis
/// perpendicular to both, so |d1 w1 + d2 w2 + d3 w3| <= b sqrt(3 + 2
/// |cos elevation|) for |d_i| <= b. (Near the hanging pose this exceeds
/// 1 deg for hobby servos' 5 us = 0.5 deg deadband.)
double gimbal_deadband_bound_rad(double elevation_deg) {
  const double b = 0.5 * kDeg;  // 5 us at 10 us/deg
  return b * std::sqrt(3.0 + 2.0 * std::abs(std::cos(elevation_deg * kDeg)));
}

TEST(Chain, BothRigsReachIsbTargetsWithinOneDegree) {
  struct Case {
    const char* rig;
    std::vector<std::array<double, 3>> isb_deg;
  };
  // Elevations of 60..120 deg, where the deadband bound is within 1 deg.
  const std::vector<Case> cases = {
      {kGimbalRig, {{90, 90, 0}, {0, 90, 0}, {45, 120, 30}, {30, 60, -60}, {80, 100, 0}}},
      {kZxyRig, {{90, 90, -45}, {0, 60, 0}, {90, 60, -120}, {30, 70, -10}, {0, 100, 20}}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.rig);
    auto session = open_session(load_rig(c.rig));
    ASSERT_NE(session, nullptr);
    swingspin::rig::RigSession& s = *session;
    for (const auto& a : c.isb_deg) {
      const Eigen::Matrix3d target = isb_matrix(a[0], a[1], a[2]);
      for (const PlanMode mode : {PlanMode::swing_then_spin, PlanMode::joint}) {
        auto m = s.move_to(rotation_of(target), mode);
        ASSERT_TRUE(m.has_value()) << "isb " << a[0] << " " << a[1] << " " << a[2] << " mode "
                                   << to_string(mode) << ": " << m.error().message;
        const Eigen::Matrix3d reached = s.measured_orientation().matrix();
        EXPECT_LE(rotation_angle(target.transpose() * reached), 1.0 * kDeg)
            << "isb " << a[0] << " " << a[1] << " " << a[2] << " mode " << to_string(mode);
        // And home again in between, so that each move is a real one. The
        // arm hanging is the gimbal's singular pose, where joints 1 and 3
        // turn about one axis: the deadband bound there is 1.12 deg.
        auto home = s.move_to(Rotation::identity(), PlanMode::joint);
        ASSERT_TRUE(home.has_value()) << home.error().message;
        const double home_bound =
            std::string(c.rig) == kGimbalRig ? gimbal_deadband_bound_rad(0.0) : 1.0 * kDeg;
        EXPECT_LE(rotation_angle(s.measured_orientation().matrix()), home_bound + 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace swingspin::control_test
