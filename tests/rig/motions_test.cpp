// The simulated rig's scripted motions (swingspin/rig/motions.hpp): the
// built-in names are the shipped sequence files, step for step; "still"
// and the calibration's movements, checked against rotation matrices
// written here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <Eigen/Core>

#include "rig_test_support.hpp"
#include "swingspin/rig/data.hpp"
#include "swingspin/rig/motions.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

void expect_same_steps(const sequence::Sequence& a, const sequence::Sequence& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    SCOPED_TRACE("step " + std::to_string(i));
    EXPECT_EQ(a.steps[i].kind, b.steps[i].kind);
    EXPECT_EQ(a.steps[i].mode, b.steps[i].mode);
    EXPECT_EQ(a.steps[i].wait_s, b.steps[i].wait_s);
    EXPECT_EQ(a.steps[i].line, b.steps[i].line);
    EXPECT_EQ(a.steps[i].text, b.steps[i].text);
    EXPECT_TRUE(a.steps[i].target.is_near(b.steps[i].target, 0.0));
  }
}

/// Rz(angle) written out: the forward flexion of the right arm.
Eigen::Matrix3d rot_z(double angle_deg) {
  const double c = std::cos(angle_deg * kDeg);
  const double s = std::sin(angle_deg * kDeg);
  Eigen::Matrix3d m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

void expect_matrix(const Rotation& r, const Eigen::Matrix3d& m) {
  EXPECT_LT((r.matrix() - m).cwiseAbs().maxCoeff(), 1e-12) << r.matrix() << "\nvs\n" << m;
}

TEST(Motions, TheBuiltInNamesAreTheShippedSequencesStepForStep) {
  const Rotation start = Rotation::from_axis_angle(Eigen::Vector3d(1, 2, 3), 0.4).value();
  for (const char* name : {"codman", "circumduction", "flexion"}) {
    SCOPED_TRACE(name);
    auto motion = load_motion(name, start);
    ASSERT_TRUE(motion.has_value()) << motion.error().message;
    auto file = sequence::load_sequence_file(source_path("sequences/") + name + ".seq", start);
    ASSERT_TRUE(file.has_value()) << file.error().message;
    expect_same_steps(*motion, *file);
  }
  // Not installed here: the shipped folder is the source tree's.
  EXPECT_TRUE(std::filesystem::equivalent(data_path("sequences"), source_path("sequences")));
}

TEST(Motions, AnyOtherNameIsASequenceFile) {
  const std::string path = ::testing::TempDir() + "swingspin_motion_test.seq";
  std::ofstream(path) << "name Up and down\nisb 0 60 0\nwait 0.5\nhome\n";
  auto motion = load_motion(path, Rotation::identity());
  ASSERT_TRUE(motion.has_value()) << motion.error().message;
  EXPECT_EQ(motion->name, "Up and down");
  ASSERT_EQ(motion->steps.size(), 3U);
  EXPECT_EQ(motion->steps[0].line, 2U);
  std::remove(path.c_str());
  auto missing = load_motion(path, Rotation::identity());
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::not_found);
  EXPECT_NE(missing.error().message.find("--motion " + path), std::string::npos);
  EXPECT_NE(missing.error().message.find(kBuiltInMotions), std::string::npos);
}

TEST(Motions, StillHoldsTheArmHangingForASecond) {
  const Rotation start = Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), 1.0).value();
  auto still = load_motion("still", start);
  ASSERT_TRUE(still.has_value());
  ASSERT_EQ(still->steps.size(), 2U);
  EXPECT_EQ(still->steps[0].kind, sequence::StepKind::move);
  expect_matrix(still->steps[0].target, Eigen::Matrix3d::Identity());
  EXPECT_EQ(still->steps[1].kind, sequence::StepKind::wait);
  EXPECT_DOUBLE_EQ(still->steps[1].wait_s, 1.0);
  expect_matrix(still->steps[1].target, Eigen::Matrix3d::Identity());
}

// The reference pose is the arm hanging, held 0.3 s; the functional
// flexion swings the commanded pose 90 deg about thorax Z (a left product:
// a turn about a fixed thorax axis), holds 0.2 s, and comes home, held
// 0.3 s.
TEST(Motions, TheCalibrationMovementsAreTheReferencePoseAndAForwardFlexion) {
  const sequence::Sequence pose =
      calibration_motion(RigAction::hold_reference, Rotation::identity());
  ASSERT_EQ(pose.steps.size(), 2U);
  expect_matrix(pose.steps[0].target, Eigen::Matrix3d::Identity());
  EXPECT_DOUBLE_EQ(pose.steps[1].wait_s, 0.3);

  const Rotation start = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), 0.1).value();
  const sequence::Sequence flexion = calibration_motion(RigAction::flexion, start);
  ASSERT_EQ(flexion.steps.size(), 4U);
  EXPECT_EQ(flexion.steps[0].kind, sequence::StepKind::move);
  expect_matrix(flexion.steps[0].target, rot_z(90) * start.matrix());
  EXPECT_EQ(flexion.steps[1].kind, sequence::StepKind::wait);
  EXPECT_DOUBLE_EQ(flexion.steps[1].wait_s, 0.2);
  expect_matrix(flexion.steps[2].target, Eigen::Matrix3d::Identity());
  EXPECT_DOUBLE_EQ(flexion.steps[3].wait_s, 0.3);
  for (std::size_t i = 0; i < flexion.steps.size(); ++i) {
    EXPECT_EQ(flexion.steps[i].line, i + 1);
    EXPECT_EQ(flexion.steps[i].mode, PlanMode::swing_then_spin);
  }
}

}  // namespace
}  // namespace swingspin::rig
