// Forward and inverse kinematics of three intersecting revolute joints
// against the independent matrix references of kinematics_reference.hpp,
// on both test rigs: seeded random round trips, the singular families, the
// Paden-Kahan subproblems on hand-computed cases, and make_mechanism's
// errors.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "kinematics_reference.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"
#include "test_rigs.hpp"

namespace swingspin {
namespace {

using test::angle_between;
using test::deg;
using test::fk_matrix;
using test::kPi;
using test::matrix_of;
using test::max_wrapped_diff;
using test::show;

constexpr int kCases = 10000;
constexpr double kOrientationTol = 1e-9;

Mechanism mechanism(const RigDescription& rig) {
  return make_mechanism(
             {rig.joints[0].axis_thorax, rig.joints[1].axis_thorax, rig.joints[2].axis_thorax},
             rig.q_thorax_humerus_zero)
      .value();
}

/// |R(w2, t2) w3 x w1|: zero exactly at the singular poses.
double singularity_measure(const RigDescription& rig, double t2) {
  const Eigen::Vector3d w1 = rig.joints[0].axis_thorax.normalized();
  const Eigen::Vector3d w2 = rig.joints[1].axis_thorax.normalized();
  const Eigen::Vector3d w3 = rig.joints[2].axis_thorax.normalized();
  return (test::rodrigues(w2, t2) * w3).cross(w1).norm();
}

/// The rig's sign at a singular pose from the reference: +1 when the moved
/// third axis points along +w1.
double reference_sign(const RigDescription& rig, double t2) {
  const Eigen::Vector3d w1 = rig.joints[0].axis_thorax.normalized();
  const Eigen::Vector3d w2 = rig.joints[1].axis_thorax.normalized();
  const Eigen::Vector3d w3 = rig.joints[2].axis_thorax.normalized();
  return (test::rodrigues(w2, t2) * w3).dot(w1) > 0.0 ? 1.0 : -1.0;
}

struct NamedRig {
  RigDescription rig;
  bool third_along_first;  ///< Y-X-Y (true) or Z-X-Y (false)
};

std::array<NamedRig, 2> both_rigs() {
  return {NamedRig{test::gimbal_rig(), true}, NamedRig{test::second_rig(), false}};
}

// --- the fixtures ------------------------------------------------------------

TEST(TestRigs, BothRigsPassTheRigCheck) {
  for (const NamedRig& r : both_rigs()) {
    const Status st = check_rig(r.rig);
    EXPECT_TRUE(st.ok()) << r.rig.name << ": " << (st.ok() ? "" : st.error().message);
  }
}

// --- forward kinematics ------------------------------------------------------

TEST(ForwardKinematics, EqualsTheProductOfRodriguesMatrices) {
  for (const NamedRig& r : both_rigs()) {
    const Mechanism m = mechanism(r.rig);
    test::Random rnd(1);
    for (int i = 0; i < kCases; ++i) {
      const JointAngles t = rnd.angles(-2.0 * kPi, 2.0 * kPi);
      const Eigen::Matrix3d expected = fk_matrix(r.rig, t);
      ASSERT_LE(test::max_abs_diff(matrix_of(forward_kinematics(m, t)), expected), 1e-13)
          << r.rig.name << " case " << i << " angles " << show(t);
    }
  }
}

TEST(ForwardKinematics, ZeroPoseIsTheHumerusZeroFrame) {
  const RigDescription rig = test::second_rig();
  const Rotation q = forward_kinematics(mechanism(rig), {0.0, 0.0, 0.0});
  EXPECT_LE(test::max_abs_diff(matrix_of(q), test::rx(deg(10.0))), 1e-15);
}

TEST(ForwardKinematics, GimbalHandComputedPoses) {
  const Mechanism m = mechanism(test::gimbal_rig());
  const Eigen::Vector3d arm_humerus = -Eigen::Vector3d::UnitY();  // shoulder to elbow
  // Elevation joint at -90 deg: the arm out to the side (+Z, right).
  EXPECT_LE((forward_kinematics(m, {0.0, deg(-90.0), 0.0}) * arm_humerus - Eigen::Vector3d::UnitZ())
                .norm(),
            1e-15);
  // Plane 90, elevation -90: the arm forward (+X).
  EXPECT_LE(
      (forward_kinematics(m, {deg(90.0), deg(-90.0), 0.0}) * arm_humerus - Eigen::Vector3d::UnitX())
          .norm(),
      1e-15);
  // Axial -90 with the arm hanging: the humerus' forward axis X turns to
  // +Z (lateral, external rotation).
  EXPECT_LE((forward_kinematics(m, {0.0, 0.0, deg(-90.0)}) * Eigen::Vector3d::UnitX() -
             Eigen::Vector3d::UnitZ())
                .norm(),
            1e-15);
}

// --- inverse kinematics: round trips -----------------------------------------

TEST(InverseKinematics, RoundTripsOverSeededRandomJointAngles) {
  for (const NamedRig& r : both_rigs()) {
    const Mechanism m = mechanism(r.rig);
    test::Random rnd(2);
    int near_singular = 0;
    for (int i = 0; i < kCases; ++i) {
      const JointAngles t = rnd.angles(-kPi, kPi);
      const Eigen::Matrix3d target = fk_matrix(r.rig, t);
      const IkSolutions ik = inverse_kinematics(m, test::orientation_of(r.rig, t));
      const std::string where = r.rig.name + " case " + std::to_string(i) + " angles " + show(t);
      const double sing = singularity_measure(r.rig, t[1]);
      if (ik.singular) {
        ASSERT_LT(sing, 1e-6) << where << ": reported singular away from a singular pose";
        ++near_singular;
        for (const double t1 : {-2.0, 0.0, 1.0, t[0]}) {
          ASSERT_LE(angle_between(fk_matrix(r.rig, ik.singular->at(t1)), target), kOrientationTol)
              << where;
        }
        continue;
      }
      ASSERT_GE(ik.count, 1U) << where;
      bool found = false;
      for (std::size_t k = 0; k < ik.count; ++k) {
        const JointAngles& s = ik.solutions[k];
        for (const double a : s) {
          ASSERT_TRUE(a > -kPi && a <= kPi) << where << ": angle " << a << " not in (-pi, pi]";
        }
        ASSERT_LE(angle_between(fk_matrix(r.rig, s), target), kOrientationTol)
            << where << " solution " << show(s);
        found = found || max_wrapped_diff(s, t) <= 1e-8;
      }
      if (sing > 1e-4) {
        ASSERT_TRUE(found) << where << ": the original angles are not among the " << ik.count
                           << " solutions";
        ASSERT_EQ(ik.count, 2U) << where;
      } else {
        ++near_singular;
      }
    }
    // Uniform angles hit the neighbourhood of a singular pose rarely.
    EXPECT_LT(near_singular, kCases / 100) << r.rig.name;
  }
}

TEST(InverseKinematics, EverySolutionOfRandomOrientationsReproducesIt) {
  for (const NamedRig& r : both_rigs()) {
    const Mechanism m = mechanism(r.rig);
    test::Random rnd(3);
    for (int i = 0; i < kCases; ++i) {
      const Rotation q = rnd.rotation();
      const Eigen::Matrix3d target = matrix_of(q);
      const IkSolutions ik = inverse_kinematics(m, q);
      const std::string where = r.rig.name + " case " + std::to_string(i);
      // Both arrangements reach every orientation (ignoring limits).
      ASSERT_TRUE(ik.count > 0 || ik.singular) << where;
      if (ik.singular) {
        ASSERT_LE(angle_between(fk_matrix(r.rig, ik.singular->at(0.3)), target), kOrientationTol);
        continue;
      }
      for (std::size_t k = 0; k < ik.count; ++k) {
        ASSERT_LE(angle_between(fk_matrix(r.rig, ik.solutions[k]), target), kOrientationTol)
            << where << " solution " << show(ik.solutions[k]);
      }
    }
  }
}

TEST(InverseKinematics, GenericPosesHaveExactlyTheTwoHalfTurnBranches) {
  for (const NamedRig& r : both_rigs()) {
    const Mechanism m = mechanism(r.rig);
    test::Random rnd(4);
    for (int i = 0; i < 2000; ++i) {
      const JointAngles t = rnd.angles(-kPi, kPi);
      if (singularity_measure(r.rig, t[1]) < 1e-3) {
        continue;
      }
      const IkSolutions ik = inverse_kinematics(m, test::orientation_of(r.rig, t));
      ASSERT_FALSE(ik.singular) << r.rig.name << " case " << i;
      ASSERT_EQ(ik.count, 2U) << r.rig.name << " case " << i << " angles " << show(t);
      const JointAngles other = test::other_branch(t, r.third_along_first);
      const double a0 = max_wrapped_diff(ik.solutions[0], t);
      const double a1 = max_wrapped_diff(ik.solutions[1], t);
      const double b0 = max_wrapped_diff(ik.solutions[0], other);
      const double b1 = max_wrapped_diff(ik.solutions[1], other);
      EXPECT_TRUE((a0 <= 1e-9 && b1 <= 1e-9) || (a1 <= 1e-9 && b0 <= 1e-9))
          << r.rig.name << " case " << i << " angles " << show(t) << " got "
          << show(ik.solutions[0]) << " and " << show(ik.solutions[1]);
    }
  }
}

// --- inverse kinematics: singular poses --------------------------------------

/// At a singular joint-2 angle: IK reports the family, the family's sign is
/// the reference's, every member reproduces the orientation, and every
/// member keeps t1 + sign * t3 of the original.
void expect_singular_family(const RigDescription& rig, double t2, double expected_sign) {
  const Mechanism m = mechanism(rig);
  ASSERT_EQ(reference_sign(rig, t2), expected_sign) << "test set-up";
  test::Random rnd(5);
  for (int i = 0; i < 500; ++i) {
    const JointAngles t{rnd.uniform(-kPi, kPi), t2, rnd.uniform(-kPi, kPi)};
    const Eigen::Matrix3d target = fk_matrix(rig, t);
    const IkSolutions ik = inverse_kinematics(m, test::orientation_of(rig, t));
    const std::string where = rig.name + " case " + std::to_string(i) + " angles " + show(t);
    ASSERT_TRUE(ik.singular.has_value()) << where;
    EXPECT_EQ(ik.count, 0U) << where;
    EXPECT_EQ(ik.singular->sign, expected_sign) << where;
    EXPECT_LE(std::abs(test::angle_diff(ik.singular->theta2_rad, t2)), 1e-9) << where;
    for (const double t1 : {-3.0, -1.0, 0.0, 0.5, 2.5, t[0]}) {
      const JointAngles member = ik.singular->at(t1);
      ASSERT_LE(angle_between(fk_matrix(rig, member), target), kOrientationTol)
          << where << " member " << show(member);
      EXPECT_LE(std::abs(test::angle_diff(member[0] + expected_sign * member[2],
                                          t[0] + expected_sign * t[2])),
                1e-9)
          << where << " member " << show(member);
    }
  }
}

TEST(InverseKinematics, GimbalArmHangingReturnsTheFamilyOfConstantSum) {
  expect_singular_family(test::gimbal_rig(), 0.0, +1.0);
}

TEST(InverseKinematics, GimbalArmOverheadReturnsTheFamilyOfConstantDifference) {
  expect_singular_family(test::gimbal_rig(), -kPi, -1.0);
}

TEST(InverseKinematics, SecondRigSingularAtRightAngleAbduction) {
  expect_singular_family(test::second_rig(), kPi / 2.0, +1.0);
  expect_singular_family(test::second_rig(), -kPi / 2.0, -1.0);
}

TEST(InverseKinematics, PosesNearSingularStillReproduceTheOrientation) {
  // Offsets of joint 2 from the singular poses, from rounding-level to
  // clearly regular; whatever IK returns (family or isolated solutions)
  // must reproduce the orientation.
  for (const NamedRig& r : both_rigs()) {
    const Mechanism m = mechanism(r.rig);
    const double base = r.third_along_first ? 0.0 : kPi / 2.0;
    for (const double offset : {0.0, 1e-14, 1e-12, 1e-10, 1e-9, 2e-9, 1e-8, 3e-8, 1e-7, 3e-7, 1e-6,
                                2e-6, 1e-5, 1e-4, 1e-3}) {
      double worst = 0.0;
      std::string worst_at;
      test::Random rnd(8);
      for (int i = 0; i < 50; ++i) {
        const double around = (i % 2 == 0) ? base : base + kPi;
        const double sgn = (i % 4 < 2) ? 1.0 : -1.0;
        const JointAngles t{rnd.uniform(-kPi, kPi), around + sgn * offset, rnd.uniform(-kPi, kPi)};
        const Eigen::Matrix3d target = fk_matrix(r.rig, t);
        const IkSolutions ik = inverse_kinematics(m, test::orientation_of(r.rig, t));
        ASSERT_TRUE(ik.count > 0 || ik.singular) << r.rig.name << " angles " << show(t);
        auto note = [&](const JointAngles& got, const char* what) {
          const double err = angle_between(fk_matrix(r.rig, got), target);
          if (err > worst) {
            worst = err;
            worst_at = std::string(what) + " " + show(got) + " for angles " + show(t);
          }
        };
        if (ik.singular) {
          for (const double t1 : {-1.0, 0.0, 2.0}) {
            note(ik.singular->at(t1), "family member");
          }
        }
        for (std::size_t k = 0; k < ik.count; ++k) {
          note(ik.solutions[k], "solution");
        }
      }
      EXPECT_LE(worst, kOrientationTol)
          << r.rig.name << ", joint 2 " << offset << " rad from singular: " << worst_at;
    }
  }
}

// --- Paden-Kahan subproblems ---------------------------------------------------

TEST(PadenKahan, Subproblem1HandComputedAngles) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  // A quarter turn about Z carries X to Y.
  EXPECT_NEAR(pk_subproblem1(z, x, y).value(), kPi / 2.0, 1e-15);
  EXPECT_NEAR(pk_subproblem1(z, y, x).value(), -kPi / 2.0, 1e-15);
  // A half turn is +pi, the end of (-pi, pi] that is included.
  EXPECT_NEAR(pk_subproblem1(z, x, -x).value(), kPi, 1e-15);
  EXPECT_NEAR(pk_subproblem1(z, x, x).value(), 0.0, 1e-15);
  // Components along the axis and lengths are ignored (least squares).
  EXPECT_NEAR(
      pk_subproblem1(z, Eigen::Vector3d(2.0, 0.0, 7.0), Eigen::Vector3d(1.0, 1.0, -3.0)).value(),
      kPi / 4.0, 1e-15);
  // A third of a turn about (1, 1, 1) cycles X -> Y -> Z.
  const Eigen::Vector3d diag = Eigen::Vector3d(1.0, 1.0, 1.0).normalized();
  EXPECT_NEAR(pk_subproblem1(diag, x, y).value(), 2.0 * kPi / 3.0, 1e-15);
  EXPECT_NEAR(pk_subproblem1(diag, y, z).value(), 2.0 * kPi / 3.0, 1e-15);
  EXPECT_NEAR(pk_subproblem1(diag, x, z).value(), -2.0 * kPi / 3.0, 1e-15);
}

TEST(PadenKahan, Subproblem1IsUndefinedForVectorsAlongTheAxis) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_FALSE(pk_subproblem1(z, z, Eigen::Vector3d::UnitX()).has_value());
  EXPECT_FALSE(pk_subproblem1(z, Eigen::Vector3d::UnitX(), -3.0 * z).has_value());
  EXPECT_FALSE(pk_subproblem1(z, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()).has_value());
}

TEST(PadenKahan, Subproblem1RecoversRandomAngles) {
  test::Random rnd(6);
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d w = rnd.unit_vector();
    const Eigen::Vector3d u = rnd.unit_vector();
    const double t = rnd.uniform(-kPi, kPi);
    if (u.cross(w).norm() < 1e-3) {
      continue;
    }
    const Eigen::Vector3d v = test::rodrigues(w, t) * u;
    ASSERT_NEAR(pk_subproblem1(w, u, v).value(), t, 1e-12) << "case " << i;
  }
}

TEST(PadenKahan, Subproblem2TwoSolutionsHandCase) {
  // Rz(t1) Rx(t2) Y = X: Rx(t2) Y = (0, cos t2, sin t2), then Rz(t1) gives
  // (-sin t1 cos t2, cos t1 cos t2, sin t2), so t2 = 0, t1 = -pi/2 or
  // t2 = pi, t1 = pi/2.
  std::array<std::array<double, 2>, 2> out{};
  const std::size_t n = pk_subproblem2(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), out);
  ASSERT_EQ(n, 2U);
  const bool first_is_a = std::abs(test::angle_diff(out[0][1], 0.0)) < 1e-12;
  const std::array<double, 2>& a = first_is_a ? out[0] : out[1];
  const std::array<double, 2>& b = first_is_a ? out[1] : out[0];
  EXPECT_NEAR(test::angle_diff(a[0], -kPi / 2.0), 0.0, 1e-12);
  EXPECT_NEAR(test::angle_diff(a[1], 0.0), 0.0, 1e-12);
  EXPECT_NEAR(test::angle_diff(b[0], kPi / 2.0), 0.0, 1e-12);
  EXPECT_NEAR(test::angle_diff(b[1], kPi), 0.0, 1e-12);
}

TEST(PadenKahan, Subproblem2TangentCaseHasOneSolutionWithUndefinedFirstAngle) {
  // Rz(t1) Rx(t2) Y = Z: Rx(90 deg) carries Y to Z, which Rz leaves alone.
  std::array<std::array<double, 2>, 2> out{};
  const std::size_t n = pk_subproblem2(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), out);
  ASSERT_EQ(n, 1U);
  EXPECT_TRUE(std::isnan(out[0][0]));
  EXPECT_NEAR(out[0][1], kPi / 2.0, 1e-12);
}

TEST(PadenKahan, Subproblem2HasNoSolutionWhenTheConesDoNotMeet) {
  // Rx leaves X alone, and Rz keeps the Z component at 0: X never reaches Z.
  std::array<std::array<double, 2>, 2> out{};
  EXPECT_EQ(pk_subproblem2(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                           Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), out),
            0U);
  // p = (0.8, 0.6, 0): Rx keeps its x = 0.8 and puts it on a circle of radius
  // 0.6 in y, z; Rz keeps z. So z never exceeds 0.6, and Z is out of reach.
  EXPECT_EQ(pk_subproblem2(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                           Eigen::Vector3d(0.8, 0.6, 0.0), Eigen::Vector3d::UnitZ(), out),
            0U);
  // Rotations keep lengths: Y cannot become 2 X.
  EXPECT_EQ(pk_subproblem2(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                           Eigen::Vector3d::UnitY(), 2.0 * Eigen::Vector3d::UnitX(), out),
            0U);
}

TEST(PadenKahan, Subproblem2SolvesRandomObliqueAxes) {
  test::Random rnd(7);
  int checked = 0;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d w1 = rnd.unit_vector();
    const Eigen::Vector3d w2 = rnd.unit_vector();
    const Eigen::Vector3d p = rnd.unit_vector();
    if (w1.cross(w2).norm() < 1e-2 || p.cross(w2).norm() < 1e-2) {
      continue;
    }
    const double t1 = rnd.uniform(-kPi, kPi);
    const double t2 = rnd.uniform(-kPi, kPi);
    const Eigen::Vector3d c = test::rodrigues(w2, t2) * p;
    if (c.cross(w1).norm() < 1e-2) {
      continue;
    }
    const Eigen::Vector3d q = test::rodrigues(w1, t1) * c;
    std::array<std::array<double, 2>, 2> out{};
    const std::size_t n = pk_subproblem2(w1, w2, p, q, out);
    ASSERT_GE(n, 1U) << "case " << i;
    bool found = false;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d got =
          test::rodrigues(w1, out[k][0]) * test::rodrigues(w2, out[k][1]) * p;
      ASSERT_LE((got - q).norm(), 1e-9) << "case " << i << " solution " << k;
      found = found || (std::abs(test::angle_diff(out[k][0], t1)) < 1e-7 &&
                        std::abs(test::angle_diff(out[k][1], t2)) < 1e-7);
    }
    // Two distinct solutions unless the cones are (nearly) tangent.
    if (n == 2) {
      ASSERT_TRUE(found) << "case " << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, kCases / 2);
}

// --- make_mechanism ----------------------------------------------------------

TEST(MakeMechanism, AcceptsTheGimbalAndNormalisesItsAxes) {
  auto m = make_mechanism({Eigen::Vector3d(0.0, 2.0, 0.0), Eigen::Vector3d(0.5, 0.0, 0.0),
                           Eigen::Vector3d(0.0, 3.0, 0.0)},
                          Rotation::identity());
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->axes_thorax[0], Eigen::Vector3d::UnitY());
  EXPECT_EQ(m->axes_thorax[1], Eigen::Vector3d::UnitX());
  EXPECT_EQ(m->axes_thorax[2], Eigen::Vector3d::UnitY());
}

TEST(MakeMechanism, RejectsAZeroAxisNamingTheJoint) {
  auto m =
      make_mechanism({Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()},
                     Rotation::identity());
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, ErrorCode::zero_length);
  EXPECT_NE(m.error().message.find("joint 2"), std::string::npos) << m.error().message;
}

TEST(MakeMechanism, RejectsParallelAdjacentAxes) {
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  for (const auto& axes :
       {std::array<Eigen::Vector3d, 3>{y, 2.0 * y, x}, std::array<Eigen::Vector3d, 3>{y, -y, x},
        std::array<Eigen::Vector3d, 3>{y, x, -x},
        std::array<Eigen::Vector3d, 3>{y, Eigen::Vector3d(1e-8, 1.0, 0.0).normalized(), x}}) {
    auto m = make_mechanism(axes, Rotation::identity());
    ASSERT_FALSE(m.has_value());
    EXPECT_NE(m.error().message.find("parallel"), std::string::npos) << m.error().message;
  }
  // Axes 1e-4 rad apart are independent (if badly conditioned).
  auto ok =
      make_mechanism({y, Eigen::Vector3d(1e-4, 1.0, 0.0).normalized(), x}, Rotation::identity());
  EXPECT_TRUE(ok.has_value());
}

TEST(MakeMechanism, RejectsNonFiniteAxesNamingTheJoint) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf}) {
    auto m = make_mechanism(
        {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), Eigen::Vector3d(0.0, bad, 0.0)},
        Rotation::identity());
    ASSERT_FALSE(m.has_value());
    EXPECT_EQ(m.error().code, ErrorCode::non_finite);
    EXPECT_NE(m.error().message.find("joint 3"), std::string::npos) << m.error().message;
  }
}

}  // namespace
}  // namespace swingspin
