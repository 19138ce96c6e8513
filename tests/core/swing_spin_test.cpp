// Swing and spin (decompose, classify) against matrices: seeded sweeps over
// random rotations and axes, the essay's kinds of rotation built on purpose,
// and the hard inputs, above all the half-turn swing and its neighbourhood.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/case_helpers.hpp"
#include "core/reference.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin {
namespace {

using ref::describe;
using ref::kCases;
using ref::kPi;
using ref::max_abs_diff;
using ref::Wxyz;

using test::at;
using test::max_abs_diff4;
using test::negated;
using test::rotation_of;

/// The rotation through angle_rad about unit_axis, from the textbook half-angle form.
Rotation turn(const Eigen::Vector3d& unit_axis, double angle_rad) {
  return rotation_of(ref::axis_angle_wxyz(unit_axis, angle_rad));
}

const Wxyz kIdentityWxyz{1.0, 0.0, 0.0, 0.0};

// --- random sweeps ------------------------------------------------------------

TEST(DecomposeProperty, EveryRotationIsASwingOfTheAxisThenASpinAboutItsImage) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Eigen::Vector3d axis = rnd.vector();  // any length
    const SwingSpin s = decompose(rotation_of(q), axis).value();
    const std::string defects = ref::swing_spin_defects(q, axis, s, 1e-12);
    ASSERT_EQ(defects, "") << at(i) << "R " << describe(q) << " axis " << describe(axis);
  }
}

TEST(DecomposeProperty, SpinAngleIsTheTwistAboutTheOriginalAxis) {
  // The swing-twist reading: swing^-1 R turns about a itself, by the spin angle.
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Eigen::Vector3d a = rnd.unit_vector();
    const SwingSpin s = decompose(rotation_of(q), a).value();
    const Eigen::Matrix3d twist = ref::matrix_of(s.swing).transpose() * ref::quaternion_matrix(q);
    ASSERT_LE((twist * a - a).norm(), 1e-12)
        << at(i) << "R " << describe(q) << " a " << describe(a);
    ASSERT_LE(std::abs(ref::angle_difference(s.spin_angle_rad, ref::signed_angle_about(twist, a))),
              1e-12)
        << at(i) << "R " << describe(q) << " a " << describe(a);
  }
}

TEST(DecomposeProperty, QAndMinusQDecomposeAlike) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Eigen::Vector3d a = rnd.unit_vector();
    const SwingSpin s = decompose(rotation_of(q), a).value();
    const SwingSpin m = decompose(rotation_of(negated(q)), a).value();
    ASSERT_LE(max_abs_diff4(s.swing.wxyz(), m.swing.wxyz()), 1e-15) << at(i) << describe(q);
    ASSERT_LE(max_abs_diff4(s.spin.wxyz(), m.spin.wxyz()), 1e-15) << at(i) << describe(q);
    ASSERT_LE(std::abs(s.swing_angle_rad - m.swing_angle_rad), 1e-15) << at(i) << describe(q);
    ASSERT_LE(std::abs(ref::angle_difference(s.spin_angle_rad, m.spin_angle_rad)), 1e-15)
        << at(i) << describe(q);
  }
}

TEST(DecomposeProperty, OnlyTheAxisDirectionMatters) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Rotation r = rotation_of(rnd.unit_quaternion());
    const Eigen::Vector3d a = rnd.unit_vector();
    const SwingSpin unit = decompose(r, a).value();
    for (const double scale : {1e-6, 1e6}) {
      const SwingSpin scaled = decompose(r, scale * a).value();
      // Rounding of a / |a| moves the split by about eps / cos(swing / 2).
      const double bound = 1e-15 / std::cos(0.5 * unit.swing_angle_rad);
      ASSERT_LE(max_abs_diff4(unit.swing.wxyz(), scaled.swing.wxyz()), bound) << at(i) << scale;
      ASSERT_LE(std::abs(ref::angle_difference(unit.spin_angle_rad, scaled.spin_angle_rad)),
                4.0 * bound)
          << at(i) << scale;
      ASSERT_LE((scaled.axis_from - a).norm(), 1e-15) << at(i) << scale;
    }
  }
}

TEST(DecomposeProperty, TheMatrixChecksRejectWrongSplits) {
  // The checks above can fail: a split in the other order, a spin turned
  // the wrong way, or a swing about the wrong axis are each caught.
  const Wxyz q = ref::axis_angle_wxyz(ref::kOblique, 2.0);
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  const SwingSpin good = decompose(rotation_of(q), a).value();
  ASSERT_EQ(ref::swing_spin_defects(q, a, good, 1e-12), "");
  SwingSpin swapped = good;
  std::swap(swapped.swing, swapped.spin);
  EXPECT_NE(ref::swing_spin_defects(q, a, swapped, 1e-12), "");
  SwingSpin backwards = good;
  backwards.spin_angle_rad = -good.spin_angle_rad;
  backwards.spin = good.spin.inverse();
  EXPECT_NE(ref::swing_spin_defects(q, a, backwards, 1e-12), "");
  SwingSpin tilted = good;
  tilted.swing_axis = (*good.swing_axis + Eigen::Vector3d(0.0, 0.0, 1e-9)).normalized();
  EXPECT_NE(ref::swing_spin_defects(q, a, tilted, 1e-12), "");
}

// --- the kinds of rotation, built on purpose ----------------------------------

TEST(ClassifyProperty, TurnAboutTheVectorItselfIsPureSpin) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d a = rnd.unit_vector();
    const double angle_rad = (rnd.coin() ? 1.0 : -1.0) * rnd.uniform(1e-6, kPi);
    const Eigen::Vector3d axis = rnd.coin() ? a : Eigen::Vector3d(-a);  // -a turns the other way
    const double about_a = axis.dot(a) > 0.0 ? angle_rad : -angle_rad;
    const SwingSpin s = decompose(turn(axis, angle_rad), 3.0 * a).value();
    ASSERT_EQ(classify(s), RotationKind::pure_spin) << at(i) << "a " << describe(a);
    ASSERT_LE(s.swing_angle_rad, 1e-15) << at(i);
    ASSERT_LE((s.axis_to - a).norm(), 1e-15) << at(i);
    ASSERT_LE(std::abs(ref::angle_difference(s.spin_angle_rad, about_a)), 1e-14)
        << at(i) << "a " << describe(a) << " angle " << angle_rad;
  }
}

TEST(ClassifyProperty, TurnAboutAPerpendicularIsPureSwing) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d a = rnd.unit_vector();
    const Eigen::Vector3d n = rnd.unit_perpendicular(a);
    const double angle_rad = (rnd.coin() ? 1.0 : -1.0) * rnd.uniform(1e-6, 3.0);
    const SwingSpin s = decompose(turn(n, angle_rad), a).value();
    ASSERT_EQ(classify(s), RotationKind::pure_swing)
        << at(i) << "a " << describe(a) << " n " << describe(n) << " angle " << angle_rad
        << " spin " << s.spin_angle_rad;
    ASSERT_LE(std::abs(s.swing_angle_rad - std::abs(angle_rad)), 1e-14) << at(i);
    ASSERT_TRUE(s.swing_axis.has_value()) << at(i);
    const Eigen::Vector3d expected_axis = angle_rad > 0.0 ? n : Eigen::Vector3d(-n);
    ASSERT_LE((*s.swing_axis - expected_axis).norm(), 1e-9) << at(i);
    // A spin that is only rounding: it grows like eps / cos(angle / 2).
    ASSERT_LE(std::abs(s.spin_angle_rad), 1e-14 / std::cos(0.5 * angle_rad)) << at(i);
  }
}

TEST(ClassifyProperty, TurnAboutAnObliqueAxisIsConicalWithTheConesHalfAngle) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d a = rnd.unit_vector();
    const Eigen::Vector3d p = rnd.unit_perpendicular(a);
    // The rotation axis at beta from a, beta away from 0, pi/2 and pi.
    const double beta = rnd.uniform(0.05, kPi / 2.0 - 0.05) + (rnd.coin() ? 0.0 : kPi / 2.0);
    const Eigen::Vector3d n = std::cos(beta) * a + std::sin(beta) * p;
    const double angle_rad = rnd.uniform(0.05, kPi);
    const SwingSpin s = decompose(turn(n, angle_rad), a).value();
    ASSERT_EQ(classify(s), RotationKind::conical)
        << at(i) << "a " << describe(a) << " n " << describe(n) << " angle " << angle_rad;
    ASSERT_EQ(ref::swing_spin_defects(ref::axis_angle_wxyz(n, angle_rad), a, s, 1e-12), "")
        << at(i);
    const double half_angle = std::min(beta, kPi - beta);
    ASSERT_LE(std::abs(cone_half_angle_rad(n, a) - half_angle), 1e-14) << at(i);
    ASSERT_LE(std::abs(cone_half_angle_rad(5.0 * n, 0.1 * a) - half_angle), 1e-14) << at(i);
  }
}

TEST(Classify, IdentityIsIdentityForAnyVector) {
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, -2.0, 0.0),
                                   Eigen::Vector3d(ref::kOblique)}) {
    EXPECT_EQ(classify(decompose(Rotation::identity(), a).value()), RotationKind::identity);
    EXPECT_EQ(classify(decompose(rotation_of({-1.0, 0.0, 0.0, 0.0}), a).value()),
              RotationKind::identity);
  }
}

TEST(Classify, AnglesAtTheToleranceCountAsZeroAndAboveItDoNot) {
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  const auto made = [&a](double swing_rad, double spin_rad) {
    return SwingSpin{
        Rotation::identity(), Rotation::identity(), a, a, swing_rad, std::nullopt, spin_rad};
  };
  EXPECT_EQ(classify(made(kKindToleranceRad, -kKindToleranceRad)), RotationKind::identity);
  EXPECT_EQ(classify(made(2e-9, 0.0)), RotationKind::pure_swing);
  EXPECT_EQ(classify(made(0.0, -2e-9)), RotationKind::pure_spin);
  EXPECT_EQ(classify(made(2e-9, 2e-9)), RotationKind::conical);
  EXPECT_EQ(classify(made(0.1, 0.1), 0.2), RotationKind::identity);
  EXPECT_EQ(classify(made(0.3, kPi), 0.2), RotationKind::conical);
  // Built through decompose: 1e-10 rad is below the default tolerance.
  const Eigen::Vector3d n = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  EXPECT_EQ(classify(decompose(turn(n, 1e-10), a).value()), RotationKind::identity);
  EXPECT_EQ(classify(decompose(turn(n, 1e-7), a).value()), RotationKind::conical);
}

TEST(Classify, KindsHaveTheContractsNames) {
  EXPECT_EQ(to_string(RotationKind::identity), "identity");
  EXPECT_EQ(to_string(RotationKind::pure_spin), "pure_spin");
  EXPECT_EQ(to_string(RotationKind::pure_swing), "pure_swing");
  EXPECT_EQ(to_string(RotationKind::conical), "conical");
}

// --- hard inputs --------------------------------------------------------------

class HardDecomposeTest : public ::testing::TestWithParam<ref::HardRotation> {};

TEST_P(HardDecomposeTest, SplitHoldsForEveryAxis) {
  const ref::HardRotation& h = GetParam();
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 1.0, 0.0),
        Eigen::Vector3d(0.0, 0.0, -1.0), Eigen::Vector3d(ref::kOblique),
        Eigen::Vector3d(2.0, 1.0, 2.0), Eigen::Vector3d(-1.0, 1e-9, 0.0),
        Eigen::Vector3d(1e-7, 0.6, -0.8)}) {
    const SwingSpin s = decompose(rotation_of(h.wxyz), axis).value();
    EXPECT_EQ(ref::swing_spin_defects(h.wxyz, axis, s, 1e-12), "") << "axis " << describe(axis);
    const SwingSpin m = decompose(rotation_of(negated(h.wxyz)), axis).value();
    EXPECT_LE(max_abs_diff4(s.swing.wxyz(), m.swing.wxyz()), 1e-15) << "axis " << describe(axis);
    EXPECT_LE(max_abs_diff4(s.spin.wxyz(), m.spin.wxyz()), 1e-15) << "axis " << describe(axis);
  }
}

INSTANTIATE_TEST_SUITE_P(HardInputs, HardDecomposeTest, ::testing::ValuesIn(ref::kHardRotations),
                         [](const ::testing::TestParamInfo<ref::HardRotation>& p) {
                           return std::string(p.param.name);
                         });

TEST(DecomposeHardInput, IdentityHasNoSwingAndNoSpin) {
  for (const Wxyz& q : {kIdentityWxyz, Wxyz{-1.0, 0.0, 0.0, 0.0}}) {
    const Eigen::Vector3d axis(2.0, -1.0, 2.0);
    const SwingSpin s = decompose(rotation_of(q), axis).value();
    EXPECT_EQ(s.swing.wxyz(), kIdentityWxyz);
    EXPECT_EQ(s.spin.wxyz(), kIdentityWxyz);
    EXPECT_EQ(s.swing_angle_rad, 0.0);
    EXPECT_EQ(s.spin_angle_rad, 0.0);
    EXPECT_FALSE(s.swing_axis.has_value());
    EXPECT_LE((s.axis_to - axis / 3.0).norm(), 1e-16);
    EXPECT_EQ(classify(s), RotationKind::identity);
  }
}

TEST(DecomposeHardInput, TinyAnglesSplitWithRelativeAccuracy) {
  // 1e-8 rad about an axis at 60 degrees from a: to first order the swing
  // is 1e-8 sin 60 and the spin 1e-8 cos 60 (the errors are O(1e-16) rad).
  const Eigen::Vector3d a = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n(std::sin(kPi / 3.0), 0.0, std::cos(kPi / 3.0));
  const Wxyz q = ref::axis_angle_wxyz(n, 1e-8);
  const SwingSpin s = decompose(rotation_of(q), a).value();
  EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "");
  EXPECT_LE(std::abs(s.swing_angle_rad - 1e-8 * std::sin(kPi / 3.0)), 1e-20);
  EXPECT_LE(std::abs(s.spin_angle_rad - 1e-8 * std::cos(kPi / 3.0)), 1e-20);
  EXPECT_EQ(classify(s), RotationKind::conical);
  ASSERT_TRUE(s.swing_axis.has_value());
  EXPECT_LE((*s.swing_axis - Eigen::Vector3d::UnitX()).norm(), 1e-8);

  const SwingSpin spin_only = decompose(turn(a, -1e-8), a).value();
  EXPECT_LE(std::abs(spin_only.spin_angle_rad + 1e-8), 1e-22);
  EXPECT_EQ(classify(spin_only), RotationKind::pure_spin);
  const SwingSpin swing_only = decompose(turn(Eigen::Vector3d::UnitX(), 1e-8), a).value();
  EXPECT_LE(std::abs(swing_only.swing_angle_rad - 1e-8), 1e-22);
  EXPECT_EQ(swing_only.spin_angle_rad, 0.0);
  EXPECT_EQ(classify(swing_only), RotationKind::pure_swing);
}

TEST(DecomposeHardInput, AnglesWithinANanoradianOfPi) {
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  // A spin of nearly pi about a: no swing.
  {
    const Wxyz q = ref::axis_angle_wxyz(a, kPi - 1e-9);
    const SwingSpin s = decompose(rotation_of(q), a).value();
    EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "");
    EXPECT_LE(std::abs(s.spin_angle_rad - (kPi - 1e-9)), 1e-15);
    EXPECT_EQ(classify(s), RotationKind::pure_spin);
  }
  // A spin of nearly -pi: the angle stays on its side of the cut at pi.
  {
    const Wxyz q = ref::axis_angle_wxyz(a, -(kPi - 1e-9));
    const SwingSpin s = decompose(rotation_of(q), a).value();
    EXPECT_LE(std::abs(s.spin_angle_rad + (kPi - 1e-9)), 1e-15);
  }
  // Exactly pi of spin comes out as +pi, never -pi.
  {
    const SwingSpin s = decompose(rotation_of({0.0, -1.0, 0.0, 0.0}), a).value();
    EXPECT_EQ(s.spin_angle_rad, kPi);
    EXPECT_EQ(classify(s), RotationKind::pure_spin);
  }
  // A swing of nearly pi about the exactly perpendicular z: no spin at all.
  {
    const Wxyz q = ref::axis_angle_wxyz(Eigen::Vector3d::UnitZ(), kPi - 1e-9);
    const SwingSpin s = decompose(rotation_of(q), a).value();
    EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "");
    EXPECT_LE(std::abs(s.swing_angle_rad - (kPi - 1e-9)), 1e-15);
    EXPECT_EQ(s.spin_angle_rad, 0.0);
    EXPECT_EQ(classify(s), RotationKind::pure_swing);
  }
  // Nearly pi about an oblique axis: both.
  {
    const Wxyz q = ref::axis_angle_wxyz(ref::kOblique, kPi - 1e-9);
    const SwingSpin s = decompose(rotation_of(q), a).value();
    EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "");
    EXPECT_EQ(classify(s), RotationKind::conical);
  }
}

TEST(DecomposeHardInput, NegativeZeroWDecomposesAsPositiveZero) {
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 1.0),
        Eigen::Vector3d(ref::kOblique)}) {
    const Wxyz minus_zero{-0.0, 0.6, 0.0, -0.8};
    const Wxyz plus_zero{0.0, 0.6, 0.0, -0.8};
    const SwingSpin s = decompose(rotation_of(minus_zero), axis).value();
    const SwingSpin p = decompose(rotation_of(plus_zero), axis).value();
    EXPECT_EQ(ref::swing_spin_defects(minus_zero, axis, s, 1e-15), "") << describe(axis);
    EXPECT_EQ(s.swing.wxyz(), p.swing.wxyz()) << describe(axis);
    EXPECT_EQ(s.spin.wxyz(), p.spin.wxyz()) << describe(axis);
    EXPECT_EQ(s.spin_angle_rad, p.spin_angle_rad) << describe(axis);
    EXPECT_FALSE(std::signbit(s.swing.w())) << describe(axis);
    EXPECT_FALSE(std::signbit(s.spin.w())) << describe(axis);
  }
}

TEST(DecomposeHardInput, NegativeWGivesTheSameSplitAsItsNegation) {
  const Wxyz q{-0.5, 0.5, 0.5, 0.5};  // -(120 degrees about (1,1,1)) = 120 about -(1,1,1)
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  const SwingSpin s = decompose(rotation_of(q), a).value();
  const SwingSpin m = decompose(rotation_of(negated(q)), a).value();
  EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "");
  EXPECT_LE(max_abs_diff4(s.swing.wxyz(), m.swing.wxyz()), 1e-16);
  EXPECT_LE(max_abs_diff4(s.spin.wxyz(), m.spin.wxyz()), 1e-16);
  EXPECT_EQ(s.swing.canonical().wxyz(), s.swing.wxyz());
  // By hand: R is the inverse of the essay's cyclic permutation, x -> z,
  // y -> x, z -> y. The swing carries x to z: 90 degrees about x cross z =
  // -y, which sends y to y and z to -x; the spin about z must then carry y
  // to x and -x to y: -90 degrees.
  EXPECT_LE((s.axis_to - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LE(std::abs(s.swing_angle_rad - kPi / 2.0), 1e-15);
  ASSERT_TRUE(s.swing_axis.has_value());
  EXPECT_LE((*s.swing_axis + Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_LE(std::abs(s.spin_angle_rad + kPi / 2.0), 1e-15);
}

TEST(DecomposeHardInput, ExactHalfTurnSwingIsTheRotationItselfWithoutSpin) {
  // R a = -a exactly: the documented rule takes swing = R, spin = identity.
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  for (const Wxyz& q : {Wxyz{0.0, 0.0, 1.0, 0.0}, Wxyz{0.0, 0.0, 0.6, 0.8},
                        Wxyz{-0.0, 0.0, -0.6, 0.8}, Wxyz{0.0, 0.0, 0.0, -1.0}}) {
    const Rotation r = rotation_of(q);
    ASSERT_LE((ref::quaternion_matrix(q) * a + a).norm(), 1e-15);
    const SwingSpin s = decompose(r, a).value();
    EXPECT_EQ(ref::swing_spin_defects(q, a, s, 1e-15), "") << describe(q);
    EXPECT_EQ(s.swing.wxyz(), r.canonical().wxyz()) << describe(q);
    EXPECT_EQ(s.spin.wxyz(), kIdentityWxyz) << describe(q);
    EXPECT_EQ(s.spin_angle_rad, 0.0) << describe(q);
    EXPECT_LE(std::abs(s.swing_angle_rad - kPi), 1e-15) << describe(q);
    EXPECT_EQ(s.axis_to, Eigen::Vector3d(-a)) << describe(q);
    EXPECT_EQ(classify(s), RotationKind::pure_swing) << describe(q);
  }
}

TEST(DecomposeHardInput, RandomHalfTurnSwingsFollowTheDocumentedRule) {
  ref::Random rnd;
  for (int i = 0; i < kCases / 10; ++i) {
    const Eigen::Vector3d a = rnd.unit_vector();
    const Eigen::Vector3d n = rnd.unit_perpendicular(a);
    const Wxyz q = ref::axis_angle_wxyz(n, kPi);
    const Rotation r = rotation_of(q);
    const SwingSpin s = decompose(r, 0.5 * a).value();
    ASSERT_EQ(ref::swing_spin_defects(q, a, s, 1e-14), "") << at(i) << "n " << describe(n);
    ASSERT_EQ(s.swing.wxyz(), r.canonical().wxyz()) << at(i);
    ASSERT_EQ(s.spin.wxyz(), kIdentityWxyz) << at(i);
    ASSERT_TRUE(s.swing_axis.has_value()) << at(i);
    ASSERT_LE(s.swing_axis->cross(n).norm(), 1e-15) << at(i);
  }
}

TEST(DecomposeHardInput, NearHalfTurnSwingsStillSplitExactly) {
  // 1e-7 short of a half-turn swing, followed by a spin: the split is
  // ill-conditioned in the spin angle (about eps / 1e-7 rad) but the
  // identity R = spin * swing and the swing itself stay exact.
  ref::Random rnd;
  for (int i = 0; i < kCases / 10; ++i) {
    const Eigen::Vector3d a = rnd.unit_vector();
    const Eigen::Vector3d n = rnd.unit_perpendicular(a);
    const Eigen::Matrix3d m_swing = ref::rodrigues(n, kPi - 1e-7);
    const Eigen::Vector3d b = m_swing * a;
    const double spin_rad = rnd.uniform(-kPi, kPi);
    const Eigen::Matrix3d m = ref::rodrigues(b, spin_rad) * m_swing;
    const Rotation r = Rotation::from_matrix(m).value();
    const SwingSpin s = decompose(r, a).value();
    ASSERT_EQ(ref::swing_spin_defects(r.wxyz(), a, s, 1e-12), "")
        << at(i) << "a " << describe(a) << " n " << describe(n) << " spin " << spin_rad;
    ASSERT_LE(std::abs(s.swing_angle_rad - (kPi - 1e-7)), 1e-12) << at(i);
    // The swing is fixed by a and R a, 1e-7 from antiparallel: to eps / 1e-7.
    ASSERT_LE(max_abs_diff(ref::matrix_of(s.swing), m_swing), 1e-7) << at(i);
    ASSERT_LE(std::abs(ref::angle_difference(s.spin_angle_rad, spin_rad)), 1e-7) << at(i);
  }
}

TEST(DecomposeHardInput, BothSidesOfTheHalfTurnToleranceSatisfyTheSplit) {
  // R = w + v with |w|^2 + (v.a)^2 just above and just below
  // kHalfTurnSwingTolerance^2: the swing-twist path and the half-turn rule.
  const Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d n = Eigen::Vector3d(0.0, 0.6, 0.8);
  for (const double gap : {1e-9, 1e-11, 3e-12, 1e-12, 3e-13, 1e-14}) {
    for (const double spin_rad : {0.0, 0.7, -2.5}) {
      const Eigen::Matrix3d m_swing = ref::rodrigues(n, kPi - gap);
      const Eigen::Vector3d b = m_swing * a;
      const Eigen::Matrix3d m = ref::rodrigues(b, spin_rad) * m_swing;
      const Rotation r = Rotation::from_matrix(m).value();
      const SwingSpin s = decompose(r, a).value();
      // Under the half-turn rule axis_to is -a, which is R a only to about
      // twice the tolerance: hence 3e-12 here.
      EXPECT_EQ(ref::swing_spin_defects(r.wxyz(), a, s, 3.0 * kHalfTurnSwingTolerance), "")
          << "gap " << gap << " spin " << spin_rad;
      EXPECT_LE(std::abs(s.swing_angle_rad - (kPi - gap)), 1e-12)
          << "gap " << gap << " spin " << spin_rad;
    }
  }
}

TEST(DecomposeHardInput, TinyOrHugeAxisIsADirectionLikeAnyOther) {
  // Only the axis' direction matters, also when its squared length
  // under- or overflows (below about 1e-154, above about 1e154).
  const Wxyz q = ref::axis_angle_wxyz(ref::kOblique, 1.0);
  const Eigen::Vector3d a = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0;
  for (const double length : {1e-160, 1e-170, 1e-200, 1e200, 1e308}) {
    const auto s = decompose(rotation_of(q), length * a);
    ASSERT_TRUE(s.has_value()) << length << ": " << s.error().message;
    EXPECT_EQ(ref::swing_spin_defects(q, a, *s, 1e-12), "") << length;
  }
}

// --- bad input ------------------------------------------------------------------

TEST(DecomposeError, ZeroAxisIsZeroLength) {
  const auto s = decompose(Rotation::identity(), Eigen::Vector3d::Zero());
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::zero_length);
  EXPECT_NE(s.error().message.find("axis"), std::string::npos) << s.error().message;
}

TEST(DecomposeError, NaNOrInfiniteAxisIsNonFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(nan, 0.0, 1.0), Eigen::Vector3d(0.0, inf, 0.0),
        Eigen::Vector3d(1.0, 1.0, -inf)}) {
    const auto s = decompose(Rotation::identity(), axis);
    ASSERT_FALSE(s.has_value()) << describe(axis);
    EXPECT_EQ(s.error().code, ErrorCode::non_finite) << describe(axis);
    EXPECT_NE(s.error().message.find("axis"), std::string::npos) << s.error().message;
  }
}

}  // namespace
}  // namespace swingspin
