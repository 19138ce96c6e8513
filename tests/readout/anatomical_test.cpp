// Anatomical readouts against independent references: a Y-X-Y Euler
// extraction from the matrix written here, hand-derived poses (90 deg of
// abduction, of forward flexion, Codman's end pose, the arm overhead),
// seeded random poses; and the pipeline from sensors (one, two, turning).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "readout/readout_fixtures.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/core/readout.hpp"

namespace swingspin::readout_test {
namespace {

double wrap(double a) {
  return std::remainder(a, 2.0 * kPi);
}

// For R = Ry(a) Rx(b) Ry(c) (multiplying out the three matrices):
//   R11 = cos b, R01 = sin a sin b, R21 = cos a sin b,
//   R10 = sin b sin c, R12 = -sin b cos c.
// The branch with b in [-pi, 0] (b negative raises a right arm).
struct Yxy {
  double a, b, c;
};
Yxy yxy_of(const Eigen::Matrix3d& r) {
  const double b = -std::acos(std::clamp(r(1, 1), -1.0, 1.0));
  const double sb = std::sin(b);
  return {std::atan2(r(0, 1) / sb, r(2, 1) / sb), b, std::atan2(r(1, 0) / sb, -r(1, 2) / sb)};
}

void expect_angles_deg(const HumerothoracicAngles& h, double plane, double elevation, double axial,
                       double tol = 1e-9) {
  EXPECT_NEAR(wrap(h.plane_rad - plane * kDeg), 0.0, tol) << "plane " << h.plane_rad / kDeg;
  EXPECT_NEAR(h.elevation_rad, elevation * kDeg, tol) << "elevation " << h.elevation_rad / kDeg;
  EXPECT_NEAR(wrap(h.axial_rad - axial * kDeg), 0.0, tol) << "axial " << h.axial_rad / kDeg;
  EXPECT_NEAR(h.raw_b_rad, -h.elevation_rad, 0.0);
}

// The elbow goes from straight down (-Y) out to the right (+Z): about the
// forward X axis, Rx(t)(-Y) = (0, -cos t, -sin t) = +Z for t = -90 deg.
TEST(AnatomicalReadout, NinetyDegreesOfAbduction) {
  const AnatomicalReadout r = anatomical_readout(rotation_of(rot_x(-90 * kDeg)));
  expect_angles_deg(r.isb, 0.0, 90.0, 0.0);
  EXPECT_EQ(r.isb.singularity, IsbSingularity::none);
  EXPECT_NEAR(r.globe.plane_rad, 0.0, 1e-12);
  EXPECT_NEAR(r.globe.elevation_rad, 90 * kDeg, 1e-12);
  EXPECT_TRUE(r.globe.plane_defined);
  EXPECT_TRUE(r.globe.long_axis_thorax.isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  // Swing: Y onto -Z about Y x (-Z) = -X; no spin.
  EXPECT_NEAR(r.swing_spin.swing_rad, 90 * kDeg, 1e-12);
  ASSERT_TRUE(r.swing_spin.swing_axis_thorax.has_value());
  EXPECT_TRUE(r.swing_spin.swing_axis_thorax->isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
  EXPECT_NEAR(r.swing_spin.spin_rad, 0.0, 1e-12);
  EXPECT_EQ(r.swing_spin.kind, RotationKind::pure_swing);
  EXPECT_NEAR(r.helical.angle_rad, 90 * kDeg, 1e-12);
  ASSERT_TRUE(r.helical.axis_thorax.has_value());
  EXPECT_TRUE(r.helical.axis_thorax->isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
  EXPECT_TRUE(r.axes_thorax.isApprox(rot_x(-90 * kDeg), 1e-12));
}

// The elbow goes forward (+X): about the Z axis, Rz(t)(-Y) = (sin t,
// -cos t, 0). In Y-X-Y this is Ry(90) Rx(-90) Ry(-90) (conjugating Rx(-90)
// by Ry(90) turns it about Ry(90) X = -Z by -90): plane 90, elevation 90,
// and axial -90, the sequence's bookkeeping; the arm itself has not spun.
TEST(AnatomicalReadout, NinetyDegreesOfForwardFlexion) {
  const AnatomicalReadout r = anatomical_readout(rotation_of(rot_z(90 * kDeg)));
  expect_angles_deg(r.isb, 90.0, 90.0, -90.0);
  EXPECT_NEAR(r.globe.plane_rad, 90 * kDeg, 1e-12);
  EXPECT_NEAR(r.swing_spin.spin_rad, 0.0, 1e-12);
  EXPECT_EQ(r.swing_spin.kind, RotationKind::pure_swing);
}

// Codman: from hanging, 90 deg forward flexion Rz(90); 90 deg horizontal
// abduction, the elbow from forward (+X) to the side (+Z) about the
// vertical: Ry(t) X = (cos t, 0, -sin t) = +Z for t = -90; 90 deg adduction
// back down, the elbow from +Z to -Y about X: Rx(t) Z = (0, -sin t, cos t)
// = -Y for t = +90. The product is Ry(-90): the arm hangs, turned -90 deg
// about its long axis, which for the right arm (internal positive) is
// 90 deg of external rotation.
TEST(AnatomicalReadout, CodmansEndPoseIsTheArmAtTheSideNinetyDegreesExternallyRotated) {
  const Eigen::Matrix3d end = rot_x(90 * kDeg) * rot_y(-90 * kDeg) * rot_z(90 * kDeg);
  ASSERT_TRUE(end.isApprox(rot_y(-90 * kDeg), 1e-12));
  const AnatomicalReadout r = anatomical_readout(rotation_of(end));
  EXPECT_EQ(r.isb.singularity, IsbSingularity::arm_at_side);
  EXPECT_NEAR(r.isb.elevation_rad, 0.0, 1e-7);
  EXPECT_NEAR(r.isb.defined_rad, -90 * kDeg, 1e-12);  // plane + axial
  EXPECT_NEAR(r.isb.plane_rad, 0.0, 0.0);             // no hint: the plane is 0
  EXPECT_NEAR(r.isb.axial_rad, -90 * kDeg, 1e-12);
  EXPECT_FALSE(r.globe.plane_defined);
  EXPECT_NEAR(r.swing_spin.swing_rad, 0.0, 1e-7);
  EXPECT_NEAR(r.swing_spin.spin_rad, -90 * kDeg, 1e-12);
  EXPECT_EQ(r.swing_spin.kind, RotationKind::pure_spin);
}

// Overhead Ry(a) Rx(-180) Ry(c) = Rx(180) Ry(c - a): only c - a is
// defined. Through abduction, Rx(-180): a = c = 0. Through flexion,
// Rz(180) = Ry(90) Rx(-180) Ry(-90): c - a = -180 deg.
TEST(AnatomicalReadout, ArmOverheadIsSingularAndReportsAxialMinusPlane) {
  const AnatomicalReadout up_side = anatomical_readout(rotation_of(rot_x(-kPi)));
  EXPECT_EQ(up_side.isb.singularity, IsbSingularity::arm_overhead);
  EXPECT_NEAR(up_side.isb.elevation_rad, kPi, 1e-7);
  EXPECT_NEAR(wrap(up_side.isb.defined_rad), 0.0, 1e-12);
  EXPECT_NEAR(up_side.globe.elevation_rad, kPi, 1e-7);
  EXPECT_FALSE(up_side.globe.plane_defined);
  EXPECT_FALSE(up_side.swing_spin.spin_defined);
  EXPECT_NEAR(up_side.swing_spin.swing_rad, kPi, 1e-7);

  const AnatomicalReadout up_front = anatomical_readout(rotation_of(rot_z(kPi)));
  EXPECT_EQ(up_front.isb.singularity, IsbSingularity::arm_overhead);
  EXPECT_NEAR(std::abs(wrap(up_front.isb.defined_rad)), kPi, 1e-12);
  EXPECT_NEAR(std::abs(wrap(up_front.isb.axial_rad - up_front.isb.plane_rad)), kPi, 1e-12);
}

TEST(AnatomicalReadout, NearTheSingularPoseThePlaneHintSplitsTheDefinedSum) {
  const Rotation q = rotation_of(rot_y(30 * kDeg) * rot_x(-0.5 * kDeg) * rot_y(20 * kDeg));
  const HumerothoracicAngles hinted = humerothoracic_angles(q, 1.0 * kDeg, 30 * kDeg);
  EXPECT_EQ(hinted.singularity, IsbSingularity::arm_at_side);
  EXPECT_NEAR(hinted.defined_rad, 50 * kDeg, 1e-12);
  expect_angles_deg(hinted, 30.0, 0.5, 20.0, 1e-12);
  const HumerothoracicAngles bare = humerothoracic_angles(q, 1.0 * kDeg, std::nullopt);
  expect_angles_deg(bare, 0.0, 0.5, 50.0, 1e-12);
  // Outside the tolerance the angles are the sequence's own.
  const HumerothoracicAngles regular = humerothoracic_angles(q, 0.1 * kDeg, std::nullopt);
  EXPECT_EQ(regular.singularity, IsbSingularity::none);
  expect_angles_deg(regular, 30.0, 0.5, 20.0, 1e-9);
}

TEST(AnatomicalReadout, RandomPosesAgreeWithTheMatrixExtraction) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Quaterniond e(n(rng), n(rng), n(rng), n(rng));
    const Rotation q = Rotation::from_unit(e.normalized());
    const Eigen::Matrix3d m = q.matrix();
    const Yxy ref = yxy_of(m);
    if (std::abs(std::sin(ref.b)) < 0.02) {
      continue;  // the reference itself is ill-conditioned there
    }
    ++checked;
    const AnatomicalReadout r = anatomical_readout(q);
    ASSERT_EQ(r.isb.singularity, IsbSingularity::none);
    EXPECT_NEAR(wrap(r.isb.plane_rad - ref.a), 0.0, 1e-8);
    EXPECT_NEAR(r.isb.elevation_rad, -ref.b, 1e-8);
    EXPECT_NEAR(wrap(r.isb.axial_rad - ref.c), 0.0, 1e-8);
    // The reference angles rebuild the matrix.
    ASSERT_TRUE((rot_y(ref.a) * rot_x(ref.b) * rot_y(ref.c)).isApprox(m, 1e-9));
    // Globe = the direction's plane and elevation; spin = plane + axial.
    EXPECT_NEAR(wrap(r.globe.plane_rad - ref.a), 0.0, 1e-8);
    EXPECT_NEAR(r.globe.elevation_rad, -ref.b, 1e-8);
    if (-ref.b < 170 * kDeg) {
      EXPECT_NEAR(wrap(r.swing_spin.spin_rad - (ref.a + ref.c)), 0.0, 1e-7);
    }
    EXPECT_NEAR(r.swing_spin.swing_rad, -ref.b, 1e-8);
    const Eigen::AngleAxisd aa(m);
    EXPECT_NEAR(r.helical.angle_rad, aa.angle(), 1e-8);
    EXPECT_TRUE(r.axes_thorax.isApprox(m, 1e-12));
    EXPECT_GE(r.q_thorax_humerus.w(), 0.0);
  }
  EXPECT_GT(checked, 2900);
}

TEST(AnatomicalReadout, SwingAndSpinAreRelativeToTheReferencePose) {
  AnatomicalOptions options;
  options.q_thorax_humerus_reference = rotation_of(rot_x(-30 * kDeg));
  // 20 deg more abduction from a 30 deg abducted reference, then 15 deg of
  // spin about the moved long axis.
  const Eigen::Matrix3d swing = rot_x(-20 * kDeg);
  const Eigen::Vector3d moved = swing * rot_x(-30 * kDeg) * Eigen::Vector3d::UnitY();
  const Eigen::Matrix3d spin = Eigen::AngleAxisd(15 * kDeg, moved).toRotationMatrix();
  const Rotation q = rotation_of(spin * swing * rot_x(-30 * kDeg));
  const AnatomicalReadout r = anatomical_readout(q, options);
  EXPECT_NEAR(r.swing_spin.swing_rad, 20 * kDeg, 1e-12);
  EXPECT_NEAR(r.swing_spin.spin_rad, 15 * kDeg, 1e-12);
  EXPECT_EQ(r.swing_spin.kind, RotationKind::conical);
}

// Near overhead (the swing within the 1 deg singular tolerance of a half
// turn, from random reference poses, with random spins): the swing is the
// angle the long axis moved from its reference, computed here from the
// matrices (atan2 of the cross and dot products of the two long axes);
// only the spin and the swing's axis are undefined. The same swing as the
// split itself gives (`frames decompose`), never the whole rotation's angle.
TEST(AnatomicalReadout, NearOverheadTheSwingIsTheLongAxisAngle) {
  std::mt19937 rng(1405);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&] {
    Eigen::Vector3d v(u(rng), u(rng), u(rng));
    while (v.norm() < 0.1) {
      v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    }
    return v.normalized();
  };
  double largest_whole_minus_swing_deg = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Matrix3d ref = Eigen::AngleAxisd(kPi * u(rng), unit()).toRotationMatrix();
    const Eigen::Vector3d a = ref.col(1);
    const Eigen::Vector3d n = a.cross(unit()).normalized();
    const double theta = kPi - 1.0 * kDeg * (0.5 + 0.5 * u(rng)) * (i % 10 == 0 ? 0.0 : 1.0);
    const Eigen::Matrix3d swing = Eigen::AngleAxisd(theta, n).toRotationMatrix();
    const Eigen::Matrix3d spin =
        Eigen::AngleAxisd(170.0 * kDeg * u(rng), swing * a).toRotationMatrix();
    const Eigen::Matrix3d m = spin * swing * ref;
    AnatomicalOptions options;
    options.q_thorax_humerus_reference = rotation_of(ref);
    const AnatomicalReadout r = anatomical_readout(rotation_of(m), options);
    const Eigen::Vector3d b = m.col(1);
    const double expected = std::atan2(a.cross(b).norm(), a.dot(b));
    ASSERT_GE(expected, kPi - 1.0 * kDeg - 1e-9);
    EXPECT_FALSE(r.swing_spin.spin_defined) << i;
    EXPECT_FALSE(r.swing_spin.swing_axis_thorax.has_value()) << i;
    EXPECT_NEAR(r.swing_spin.swing_rad, expected, 1e-9) << i;
    auto split = decompose(rotation_of(m) * rotation_of(ref).inverse(), a);
    ASSERT_TRUE(split.has_value());
    EXPECT_NEAR(r.swing_spin.swing_rad, split->swing_angle_rad, 1e-12) << i;
    const double whole = Eigen::AngleAxisd(m * ref.transpose()).angle();
    largest_whole_minus_swing_deg =
        std::max(largest_whole_minus_swing_deg, std::abs(whole - expected) / kDeg);
  }
  // The whole rotation's angle is not the swing there (the fault fixed).
  EXPECT_GT(largest_whole_minus_swing_deg, 0.1);
}

// --- the pipeline ----------------------------------------------------------

SensorMounting some_mounting(bool with_thorax) {
  SensorMounting m;
  m.q_humerus_imu = axis_angle_deg(Eigen::Vector3d(1, 2, 3), 40.0);
  m.q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), 70.0);
  if (with_thorax) {
    m.q_thorax_thorax_imu = axis_angle_deg(Eigen::Vector3d(-1, 0, 2), 100.0);
  }
  return m;
}

TEST(ReadoutPipeline, OneSensorUndoesTheMountingAndTheStandingHeading) {
  const SensorMounting m = some_mounting(false);
  ReadoutPipeline p;
  const Rotation q_thorax_humerus =
      rotation_of(rot_y(40 * kDeg) * rot_x(-60 * kDeg) * rot_y(10 * kDeg));
  const Rotation q_world_imu = m.q_world_thorax * q_thorax_humerus * m.q_humerus_imu;
  const AnatomicalReadout uncalibrated = p.update({1.0, q_world_imu, std::nullopt});
  EXPECT_FALSE(uncalibrated.calibrated);
  p.set_mounting(m);
  const AnatomicalReadout r = p.update({1.5, q_world_imu, std::nullopt});
  EXPECT_TRUE(r.calibrated);
  EXPECT_EQ(r.thorax_source, ThoraxSource::calibration);
  EXPECT_DOUBLE_EQ(r.t_s, 1.5);
  EXPECT_LT(r.q_thorax_humerus.angular_distance_rad(q_thorax_humerus), 1e-12);
  expect_angles_deg(r.isb, 40.0, 60.0, 10.0, 1e-9);
  EXPECT_LT(thorax_humerus(q_world_imu, std::nullopt, m).angular_distance_rad(q_thorax_humerus),
            1e-12);
  p.clear_calibration();
  EXPECT_FALSE(p.update({2.0, q_world_imu, std::nullopt}).calibrated);
}

TEST(ReadoutPipeline, TwoSensorsLetThePersonTurnAndLean) {
  const SensorMounting m = some_mounting(true);
  ReadoutPipeline p;
  p.set_mounting(m);
  const Rotation q_thorax_humerus =
      rotation_of(rot_y(80 * kDeg) * rot_x(-45 * kDeg) * rot_y(-20 * kDeg));
  for (double turn_deg : {0.0, 35.0, 170.0, -120.0}) {
    for (double lean_deg : {0.0, 15.0, -25.0}) {
      const Rotation q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), turn_deg) *
                                      axis_angle_deg(Eigen::Vector3d::UnitZ(), lean_deg);
      const Rotation q_world_imu = q_world_thorax * q_thorax_humerus * m.q_humerus_imu;
      const Rotation q_world_thorax_imu = q_world_thorax * *m.q_thorax_thorax_imu;
      const AnatomicalReadout r = p.update({0.0, q_world_imu, q_world_thorax_imu});
      EXPECT_EQ(r.thorax_source, ThoraxSource::thorax_sensor);
      EXPECT_LT(r.q_thorax_humerus.angular_distance_rad(q_thorax_humerus), 1e-12)
          << "turn " << turn_deg << " lean " << lean_deg;
    }
  }
  // A sample without the sternum: its last orientation is held.
  const Rotation q_world_thorax = axis_angle_deg(Eigen::Vector3d::UnitY(), -120.0) *
                                  axis_angle_deg(Eigen::Vector3d::UnitZ(), -25.0);
  const AnatomicalReadout held =
      p.update({0.1, q_world_thorax * q_thorax_humerus * m.q_humerus_imu, std::nullopt});
  EXPECT_EQ(held.thorax_source, ThoraxSource::held_thorax);
  EXPECT_LT(held.q_thorax_humerus.angular_distance_rad(q_thorax_humerus), 1e-12);
}

TEST(ReadoutPipeline, HoldsThePlaneThroughTheSingularHangingPose) {
  ReadoutPipeline p;
  p.set_mounting(SensorMounting{});
  (void)p.update({0.0, rotation_of(rot_y(40 * kDeg) * rot_x(-30 * kDeg) * rot_y(5 * kDeg)), {}});
  const AnatomicalReadout r =
      p.update({0.1, rotation_of(rot_y(40 * kDeg) * rot_x(-0.2 * kDeg) * rot_y(5 * kDeg)), {}});
  EXPECT_EQ(r.isb.singularity, IsbSingularity::arm_at_side);
  EXPECT_NEAR(r.isb.plane_rad, 40 * kDeg, 1e-12);
  EXPECT_NEAR(r.isb.axial_rad, 5 * kDeg, 1e-9);
}

TEST(ReadoutPipeline, UpdateDoesNotAllocate) {
  ReadoutPipeline p;
  p.set_mounting(some_mounting(true));
  const std::size_t before = control_test::allocation_count();
  double sink = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Rotation q = axis_angle_deg(Eigen::Vector3d(1, 1, 0), 0.3 * i);
    sink += p.update({0.01 * i, q, q}).isb.elevation_rad;
    sink += p.update({0.01 * i, q, std::nullopt}).swing_spin.spin_rad;
  }
  EXPECT_EQ(control_test::allocation_count(), before);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace swingspin::readout_test
