// ISB humerothoracic angles (Y-X'-Y'', Wu et al. 2005) against matrix
// products and hand-computed poses of the right arm: abduction, forward
// flexion, Codman's end pose; the extraction's round trip and its singular
// poses (arm at the side, arm straight up).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "kinematics_reference.hpp"
#include "swingspin/core/isb.hpp"

namespace swingspin {
namespace {

using test::angle_between;
using test::angle_diff;
using test::deg;
using test::kPi;
using test::matrix_of;
using test::rx;
using test::ry;

constexpr int kCases = 10000;

/// From the shoulder to the elbow: -Y of the humerus.
const Eigen::Vector3d kArmHumerus = -Eigen::Vector3d::UnitY();

std::string angles_text(double a, double e, double c) {
  return test::show_deg(a, e, c);
}

TEST(IsbAngles, RotationIsRyTimesRxOfMinusElevationTimesRy) {
  test::Random rnd(11);
  for (int i = 0; i < kCases; ++i) {
    const double a = rnd.uniform(-kPi, kPi);
    const double e = rnd.uniform(-0.5, kPi + 0.5);
    const double c = rnd.uniform(-kPi, kPi);
    const Eigen::Matrix3d expected = ry(a) * rx(-e) * ry(c);
    ASSERT_LE(test::max_abs_diff(matrix_of(rotation_from_isb(a, e, c)), expected), 1e-14)
        << "case " << i << " " << angles_text(a, e, c);
  }
}

TEST(IsbAngles, NinetyDegreesOfAbductionPointsTheArmToTheRight) {
  // Plane 0, elevation 90: Rx(-90 deg) = [1 0 0; 0 0 1; 0 -1 0].
  Eigen::Matrix3d expected;
  expected << 1.0, 0.0, 0.0,  //
      0.0, 0.0, 1.0,          //
      0.0, -1.0, 0.0;
  const Rotation q = rotation_from_isb(0.0, deg(90.0), 0.0);
  EXPECT_LE(test::max_abs_diff(matrix_of(q), expected), 1e-15);
  EXPECT_LE((q * kArmHumerus - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  // The humerus' forward axis still points forward.
  EXPECT_LE((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
}

TEST(IsbAngles, NinetyDegreesOfForwardFlexionPointsTheArmForward) {
  // Plane 90, elevation 90: the arm along thorax +X. By hand: Rx(-90 deg)
  // keeps X and takes Z to +Y, then Ry(90 deg) takes X to -Z and keeps Y.
  const Rotation q = rotation_from_isb(deg(90.0), deg(90.0), 0.0);
  EXPECT_LE((q * kArmHumerus - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LE((q * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LE((q * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(IsbAngles, CodmansEndPoseIsTheHangingArmTurnedNinetyDegreesExternally) {
  // The arm hangs, turned -90 deg about its long axis: the humerus'
  // forward axis now points laterally (+Z for the right arm).
  const Rotation q = rotation_from_isb(0.0, 0.0, deg(-90.0));
  EXPECT_LE((q * kArmHumerus - kArmHumerus).norm(), 1e-15);
  EXPECT_LE((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  const IsbAngles back = isb_from_rotation(q);
  EXPECT_TRUE(back.singular);
  EXPECT_NEAR(back.elevation_rad, 0.0, 1e-12);
  EXPECT_NEAR(back.plane_rad, 0.0, 1e-15);
  EXPECT_NEAR(back.axial_rad, deg(-90.0), 1e-12);
}

TEST(IsbAngles, InternalRotationIsPositive) {
  // +90 axial with the arm hanging turns the forward axis medially (-Z).
  const Rotation q = rotation_from_isb(0.0, 0.0, deg(90.0));
  EXPECT_LE((q * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(IsbAngles, ExtractionRoundTripsAwayFromTheSingularPoses) {
  test::Random rnd(12);
  for (int i = 0; i < kCases; ++i) {
    const double a = rnd.uniform(-kPi, kPi);
    const double e = rnd.uniform(1e-3, kPi - 1e-3);
    const double c = rnd.uniform(-kPi, kPi);
    const IsbAngles got = isb_from_rotation(Rotation::from_matrix(ry(a) * rx(-e) * ry(c)).value());
    const std::string where = "case " + std::to_string(i) + " " + angles_text(a, e, c);
    ASSERT_FALSE(got.singular) << where;
    // Near elevation 0 or pi, plane and axial are conditioned by 1 / sin e.
    const double tol = 1e-13 / std::sin(e);
    ASSERT_NEAR(got.elevation_rad, e, 1e-12) << where;
    ASSERT_NEAR(angle_diff(got.plane_rad, a), 0.0, tol) << where;
    ASSERT_NEAR(angle_diff(got.axial_rad, c), 0.0, tol) << where;
    ASSERT_TRUE(got.plane_rad > -kPi && got.plane_rad <= kPi) << where;
    ASSERT_TRUE(got.axial_rad > -kPi && got.axial_rad <= kPi) << where;
  }
}

TEST(IsbAngles, EveryRotationHasAnglesThatReproduceIt) {
  test::Random rnd(13);
  for (int i = 0; i < kCases; ++i) {
    const Rotation q = rnd.rotation();
    const IsbAngles got = isb_from_rotation(q);
    ASSERT_GE(got.elevation_rad, 0.0) << "case " << i;
    ASSERT_LE(got.elevation_rad, kPi) << "case " << i;
    ASSERT_LE(
        angle_between(ry(got.plane_rad) * rx(-got.elevation_rad) * ry(got.axial_rad), matrix_of(q)),
        1e-12)
        << "case " << i;
  }
}

TEST(IsbAngles, ArmAtTheSideIsSingularWithTheSumInAxial) {
  test::Random rnd(14);
  for (int i = 0; i < 1000; ++i) {
    const double a = rnd.uniform(-kPi, kPi);
    const double c = rnd.uniform(-kPi, kPi);
    const Eigen::Matrix3d m = ry(a) * ry(c);
    const IsbAngles got = isb_from_rotation(Rotation::from_matrix(m).value());
    ASSERT_TRUE(got.singular) << "case " << i;
    EXPECT_EQ(got.plane_rad, 0.0);
    EXPECT_NEAR(got.elevation_rad, 0.0, 1e-12);
    EXPECT_NEAR(angle_diff(got.axial_rad, a + c), 0.0, 1e-12) << "case " << i;
    EXPECT_LE(angle_between(ry(got.plane_rad) * rx(-got.elevation_rad) * ry(got.axial_rad), m),
              1e-12);
  }
}

TEST(IsbAngles, ArmStraightUpIsSingularWithTheDifferenceInAxial) {
  test::Random rnd(15);
  for (int i = 0; i < 1000; ++i) {
    const double a = rnd.uniform(-kPi, kPi);
    const double c = rnd.uniform(-kPi, kPi);
    const Eigen::Matrix3d m = ry(a) * rx(-kPi) * ry(c);
    const IsbAngles got = isb_from_rotation(Rotation::from_matrix(m).value());
    ASSERT_TRUE(got.singular) << "case " << i;
    EXPECT_EQ(got.plane_rad, 0.0);
    EXPECT_NEAR(got.elevation_rad, kPi, 1e-12);
    // Ry(a) Rx(pi) Ry(c) = Rx(pi) Ry(c - a).
    EXPECT_NEAR(angle_diff(got.axial_rad, c - a), 0.0, 1e-12) << "case " << i;
    EXPECT_LE(angle_between(ry(got.plane_rad) * rx(-got.elevation_rad) * ry(got.axial_rad), m),
              1e-12);
  }
}

TEST(IsbAngles, PosesWithinTheToleranceOfSingularAreFlaggedAndStillReproduce) {
  for (const double e : {1e-12, 1e-9, 1e-7, 5e-7, kPi - 1e-9, kPi - 5e-7}) {
    const Eigen::Matrix3d m = ry(0.4) * rx(-e) * ry(-1.1);
    const IsbAngles got = isb_from_rotation(Rotation::from_matrix(m).value());
    EXPECT_TRUE(got.singular) << "elevation " << e;
    // The plane is reported as 0 there, so the small tilt off the singular
    // pose may point the wrong way: the error is at most twice the tilt.
    const double tilt = std::min(e, kPi - e);
    EXPECT_LE(angle_between(ry(got.plane_rad) * rx(-got.elevation_rad) * ry(got.axial_rad), m),
              2.0 * tilt + 1e-12)
        << "elevation " << e;
  }
  // Just outside the tolerance: not singular, and exact.
  const double e = 2e-6;
  const IsbAngles got =
      isb_from_rotation(Rotation::from_matrix(ry(0.4) * rx(-e) * ry(-1.1)).value());
  EXPECT_FALSE(got.singular);
  EXPECT_NEAR(got.elevation_rad, e, 1e-15);
}

// The one check of a target in ISB degrees: the ranges are the ISB
// convention's (elevation 0..180) and a full turn either way for the
// others; NaN and infinities are non_finite, and every message names the
// angle as a person gave it.
TEST(IsbAngles, TargetsOutsideTheirRangesAreRefusedNamingTheAngle) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(check_isb_deg(0.0, 0.0, 0.0).ok());
  EXPECT_TRUE(check_isb_deg(-360.0, 180.0, 360.0).ok());
  EXPECT_TRUE(check_isb_deg(90.0, 90.0, -90.0).ok());
  const struct {
    double plane, elevation, axial;
    ErrorCode code;
    const char* says;
  } bad[] = {
      {0.0, 180.001, 0.0, ErrorCode::out_of_range, "ISB elevation 180.001 deg is outside 0..180"},
      {0.0, -0.5, 0.0, ErrorCode::out_of_range, "ISB elevation -0.5 deg is outside 0..180"},
      {0.0, 1e308, 0.0, ErrorCode::out_of_range, "ISB elevation 1e+308 deg"},
      {360.5, 10.0, 0.0, ErrorCode::out_of_range, "ISB plane of elevation 360.5 deg is beyond"},
      {0.0, 10.0, -1e308, ErrorCode::out_of_range, "ISB axial rotation -1e+308 deg is beyond"},
      {nan, 10.0, 0.0, ErrorCode::non_finite, "ISB plane of elevation nan deg is not a finite"},
      {0.0, inf, 0.0, ErrorCode::non_finite, "ISB elevation inf deg is not a finite"},
      {0.0, 10.0, -inf, ErrorCode::non_finite, "ISB axial rotation -inf deg is not a finite"},
  };
  for (const auto& b : bad) {
    const Status s = check_isb_deg(b.plane, b.elevation, b.axial);
    ASSERT_FALSE(s.ok()) << b.says;
    EXPECT_EQ(s.error().code, b.code) << s.error().message;
    EXPECT_NE(s.error().message.find(b.says), std::string::npos) << s.error().message;
  }
  EXPECT_TRUE(check_rotation_angle_deg(-360.0, "--axis-angle").ok());
  const Status far = check_rotation_angle_deg(400.0, "--axis-angle");
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.error().code, ErrorCode::out_of_range);
  EXPECT_NE(far.error().message.find("--axis-angle: the angle 400 deg"), std::string::npos);
  EXPECT_EQ(check_rotation_angle_deg(nan, "x").error().code, ErrorCode::non_finite);
}

}  // namespace
}  // namespace swingspin
