// Seeded property tests of quaternions, rotations, ratios and the best-fit
// rotation against the independent matrix references of reference.hpp, and
// the hand-picked hard inputs of rotation code.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/case_helpers.hpp"
#include "core/reference.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/core/quaternion.hpp"
#include "swingspin/core/rotation.hpp"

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

// --- rotations against matrices ---------------------------------------------

TEST(RotationProperty, ApplyMatchesRodriguesMatrix) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d axis = rnd.vector();  // not unit: the factory normalises
    const double angle_rad = rnd.uniform(-2.0 * kPi, 2.0 * kPi);
    const Eigen::Vector3d v = rnd.vector();
    const Rotation r = Rotation::from_axis_angle(axis, angle_rad).value();
    const Eigen::Matrix3d m = ref::rodrigues(axis.normalized(), angle_rad);
    ASSERT_LE((r.apply(v) - m * v).norm(), 1e-14 * v.norm())
        << at(i) << "axis " << describe(axis) << " angle " << angle_rad << " v " << describe(v);
    ASSERT_LE(max_abs_diff(r.matrix(), m), 1e-14) << at(i) << "axis " << describe(axis);
  }
}

TEST(RotationProperty, UnitQuaternionActsAsItsTextbookMatrix) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Eigen::Vector3d v = rnd.vector();
    const Rotation r = rotation_of(q);
    const Eigen::Matrix3d m = ref::quaternion_matrix(q);
    ASSERT_LE((r.apply(v) - m * v).norm(), 1e-14 * v.norm()) << at(i) << "q " << describe(q);
    ASSERT_LE(((r * v) - m * v).norm(), 1e-14 * v.norm()) << at(i) << "q " << describe(q);
  }
}

TEST(RotationProperty, CompositionMatchesMatrixProduct) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz p = rnd.unit_quaternion();
    const Wxyz q = rnd.unit_quaternion();
    const Wxyz s = rnd.unit_quaternion();
    const Eigen::Vector3d v = rnd.vector();
    const Eigen::Matrix3d mp = ref::quaternion_matrix(p);
    const Eigen::Matrix3d mq = ref::quaternion_matrix(q);
    const Eigen::Matrix3d ms = ref::quaternion_matrix(s);
    const Rotation pq = rotation_of(p) * rotation_of(q);
    ASSERT_LE(max_abs_diff(ref::matrix_of(pq), mp * mq), 1e-14)
        << at(i) << "p " << describe(p) << " q " << describe(q);
    // (p * q) applies q first: p (q v).
    ASSERT_LE((pq.apply(v) - mp * (mq * v)).norm(), 1e-14 * v.norm()) << at(i);
    const Rotation chain = rotation_of(p) * rotation_of(q) * rotation_of(s);
    ASSERT_LE(max_abs_diff(ref::matrix_of(chain), mp * mq * ms), 2e-14) << at(i);
    ASSERT_LE(std::abs(ref::tensor(chain.wxyz()) - 1.0), 1e-15) << at(i) << "not renormalised";
  }
}

TEST(RotationProperty, InverseIsTheTransposedMatrix) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Rotation r = rotation_of(q);
    ASSERT_LE(max_abs_diff(ref::matrix_of(r.inverse()), ref::quaternion_matrix(q).transpose()),
              1e-15)
        << at(i) << "q " << describe(q);
  }
}

TEST(RotationProperty, CanonicalIsTheSameRotationWithNonNegativeW) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz q = rnd.unit_quaternion();
    const Rotation r = rotation_of(q);
    const Rotation c = r.canonical();
    const Wxyz cw = c.wxyz();
    const Wxyz rw = r.wxyz();
    ASSERT_GE(cw[0], 0.0) << at(i) << "q " << describe(q);
    // Exactly r or exactly -r: canonical() only chooses the sign.
    ASSERT_TRUE(cw == rw || cw == negated(rw)) << at(i) << "q " << describe(q);
    ASSERT_LE(max_abs_diff(ref::matrix_of(c), ref::quaternion_matrix(q)), 1e-15) << at(i);
    // q and -q are one rotation: one canonical form, bit for bit.
    ASSERT_EQ(rotation_of(negated(q)).canonical().wxyz(), cw) << at(i) << "q " << describe(q);
  }
}

TEST(RotationProperty, AngleAndAxisAreThoseOfTheMatrix) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d n = rnd.unit_vector();
    const double angle_rad = rnd.uniform(-kPi, kPi);
    const Rotation r = Rotation::from_axis_angle(n, angle_rad).value();
    const Eigen::Matrix3d m = ref::rodrigues(n, angle_rad);
    // By construction the angle is |angle| and the axis sign(angle) n...
    ASSERT_LE(std::abs(r.angle_rad() - std::abs(angle_rad)), 1e-14)
        << at(i) << "axis " << describe(n) << " angle " << angle_rad;
    // ...and the matrix says the same.
    ASSERT_LE(std::abs(r.angle_rad() - ref::angle_of(m)), 1e-14) << at(i);
    ASSERT_TRUE(r.axis().has_value()) << at(i);
    const Eigen::Vector3d expected_axis = angle_rad < 0.0 ? Eigen::Vector3d(-n) : n;
    ASSERT_LE((*r.axis() - expected_axis).norm(), 1e-15 / std::abs(std::sin(0.5 * angle_rad)))
        << at(i) << "axis " << describe(n) << " angle " << angle_rad;
    if (std::abs(angle_rad) > 1e-3) {
      ASSERT_LE((*r.axis() - ref::axis_of(m)).norm(), 1e-11) << at(i);
    }
  }
}

TEST(RotationProperty, BetweenCarriesOneDirectionOntoTheOtherByTheSmallestTurn) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d from = rnd.vector();
    const Eigen::Vector3d to = rnd.vector();
    const Rotation r = Rotation::between(from, to).value();
    const Eigen::Matrix3d m = ref::matrix_of(r);
    const Eigen::Vector3d n = from.cross(to).normalized();
    const double angle = ref::angle_between(from, to);
    ASSERT_LE((m * from.normalized() - to.normalized()).norm(), 1e-14)
        << at(i) << "from " << describe(from) << " to " << describe(to);
    ASSERT_LE(std::abs(r.angle_rad() - angle), 1e-14) << at(i);
    ASSERT_LE(max_abs_diff(m, ref::rodrigues(n, angle)), 1e-13)
        << at(i) << "from " << describe(from) << " to " << describe(to);
  }
}

TEST(RotationProperty, SlerpEndsAtItsEndpointsAndHalvesTheAngle) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz p = rnd.unit_quaternion();
    const Wxyz q = rnd.unit_quaternion();
    const Rotation rp = rotation_of(p);
    const Rotation rq = rotation_of(q);
    const Eigen::Matrix3d mp = ref::quaternion_matrix(p);
    const Eigen::Matrix3d mq = ref::quaternion_matrix(q);
    ASSERT_LE(max_abs_diff(ref::matrix_of(rp.slerp(0.0, rq)), mp), 1e-14) << at(i);
    ASSERT_LE(max_abs_diff(ref::matrix_of(rp.slerp(1.0, rq)), mq), 1e-14) << at(i);
    // Halfway along the shorter arc: the same angle from either end, half
    // the whole angle mp^T mq.
    const Eigen::Matrix3d mh = ref::matrix_of(rp.slerp(0.5, rq));
    const double whole = ref::angle_of(mp.transpose() * mq);
    ASSERT_LE(std::abs(ref::angle_of(mp.transpose() * mh) - 0.5 * whole), 1e-12)
        << at(i) << "p " << describe(p) << " q " << describe(q);
    ASSERT_LE(std::abs(ref::angle_of(mh.transpose() * mq) - 0.5 * whole), 1e-12)
        << at(i) << "p " << describe(p) << " q " << describe(q);
  }
}

// --- quaternion algebra -------------------------------------------------------

TEST(QuaternionProperty, ProductFollowsTheEssaysComponentFormula) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz p = rnd.quaternion();
    const Wxyz q = rnd.quaternion();
    const Wxyz got = (Quaternion::from_wxyz(p) * Quaternion::from_wxyz(q)).wxyz();
    ASSERT_LE(max_abs_diff4(got, ref::hamilton_product(p, q)),
              4e-16 * ref::tensor(p) * ref::tensor(q))
        << at(i) << "p " << describe(p) << " q " << describe(q);
  }
}

TEST(QuaternionProperty, ProductIsAssociative) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Quaternion p = Quaternion::from_wxyz(rnd.quaternion());
    const Quaternion q = Quaternion::from_wxyz(rnd.quaternion());
    const Quaternion s = Quaternion::from_wxyz(rnd.quaternion());
    const double scale = ref::tensor(p.wxyz()) * ref::tensor(q.wxyz()) * ref::tensor(s.wxyz());
    ASSERT_LE(max_abs_diff4(((p * q) * s).wxyz(), (p * (q * s)).wxyz()), 1e-15 * scale)
        << at(i) << "p " << describe(p.wxyz()) << " q " << describe(q.wxyz()) << " s "
        << describe(s.wxyz());
  }
}

TEST(QuaternionProperty, TensorOfAProductIsTheProductOfTensors) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz p = rnd.quaternion();
    const Wxyz q = rnd.quaternion();
    const Quaternion qp = Quaternion::from_wxyz(p);
    const Quaternion qq = Quaternion::from_wxyz(q);
    ASSERT_LE(std::abs(qp.tensor() - ref::tensor(p)), 1e-15 * ref::tensor(p)) << at(i);
    const double expected = ref::tensor(p) * ref::tensor(q);
    ASSERT_LE(std::abs((qp * qq).tensor() - expected), 1e-15 * expected)
        << at(i) << "p " << describe(p) << " q " << describe(q);
  }
}

TEST(QuaternionProperty, RatioTimesAlphaIsBeta) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Vector3d alpha = rnd.vector();
    const Eigen::Vector3d beta = rnd.vector();
    const Quaternion q = ratio(beta, alpha).value();
    // Plain product with the pure quaternion alpha, as quaternions and by
    // the essay's component formula.
    const Wxyz beta_wxyz{0.0, beta.x(), beta.y(), beta.z()};
    ASSERT_LE(max_abs_diff4((q * Quaternion::pure(alpha)).wxyz(), beta_wxyz), 1e-15 * beta.norm())
        << at(i) << "beta " << describe(beta) << " alpha " << describe(alpha);
    const Wxyz q_alpha = ref::hamilton_product(q.wxyz(), {0.0, alpha.x(), alpha.y(), alpha.z()});
    ASSERT_LE(max_abs_diff4(q_alpha, beta_wxyz), 1e-15 * beta.norm())
        << at(i) << "beta " << describe(beta) << " alpha " << describe(alpha);
    const double expected_tensor = beta.norm() / alpha.norm();
    ASSERT_LE(std::abs(q.tensor() - expected_tensor), 1e-15 * expected_tensor) << at(i);
    const TrigForm t = q.trig_form();
    ASSERT_LE(std::abs(t.angle_rad - ref::angle_between(alpha, beta)), 1e-15)
        << at(i) << "beta " << describe(beta) << " alpha " << describe(alpha);
    ASSERT_TRUE(t.unit_vector.has_value()) << at(i);
    ASSERT_LE((*t.unit_vector - alpha.cross(beta).normalized()).norm(), 1e-14) << at(i);
  }
}

TEST(QuaternionProperty, EulerFormulaTurnsAVectorAsTheMatrixDoes) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Wxyz r = rnd.quaternion();  // any tensor: it cancels
    const Eigen::Vector3d v = rnd.vector();
    const Quaternion s = euler_formula(Quaternion::from_wxyz(r), Quaternion::pure(v)).value();
    const Eigen::Vector3d expected = ref::quaternion_matrix(r) * v;
    ASSERT_LE(std::abs(s.w()), 1e-15 * v.norm()) << at(i) << "r " << describe(r);
    ASSERT_LE((s.vec() - expected).norm(), 1e-14 * v.norm())
        << at(i) << "r " << describe(r) << " v " << describe(v);
  }
}

// --- best fit over many vectors ---------------------------------------------

TEST(BestFitProperty, RecoversTheRotationOfExactVectors) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Index n = rnd.uniform_int(2, 12);
    const Eigen::Matrix3Xd from = rnd.vectors(n);
    const Eigen::Matrix3d m = ref::quaternion_matrix(rnd.unit_quaternion());
    const Eigen::Matrix3Xd to = m * from;
    const BestFit fit = best_fit_rotation(from, to).value();
    const ref::Fit expected = ref::kabsch(from, to);
    ASSERT_LE(max_abs_diff(ref::matrix_of(fit.rotation), m), 1e-9)
        << at(i) << n << " vectors, reference fit off by " << max_abs_diff(expected.rotation, m);
    ASSERT_LE(fit.residual_rms, 1e-13 * from.norm()) << at(i) << n << " vectors";
  }
}

TEST(BestFitProperty, MatchesKabschOnNoisyVectors) {
  ref::Random rnd;
  for (int i = 0; i < kCases; ++i) {
    const Eigen::Index n = rnd.uniform_int(4, 12);
    const Eigen::Matrix3Xd from = rnd.vectors(n);
    const Eigen::Matrix3d m = ref::quaternion_matrix(rnd.unit_quaternion());
    Eigen::Matrix3Xd to = m * from;
    const double noise = rnd.log_uniform(-4.0, -1.0);
    for (Eigen::Index j = 0; j < n; ++j) {
      to.col(j) += noise * to.col(j).norm() * rnd.unit_vector();
    }
    const BestFit fit = best_fit_rotation(from, to).value();
    const ref::Fit expected = ref::kabsch(from, to);
    ASSERT_LE(max_abs_diff(ref::matrix_of(fit.rotation), expected.rotation), 1e-9)
        << at(i) << n << " vectors, noise " << noise;
    ASSERT_LE(std::abs(fit.residual_rms - expected.residual_rms), 1e-9 * expected.residual_rms)
        << at(i) << n << " vectors, noise " << noise;
  }
}

TEST(BestFitProperty, NoNearbyRotationFitsBetter) {
  // Optimality checked without any SVD: turning the fit a little about any
  // of six directions never lowers the residual.
  ref::Random rnd;
  for (int i = 0; i < kCases / 10; ++i) {
    const Eigen::Index n = rnd.uniform_int(3, 8);
    const Eigen::Matrix3Xd from = rnd.vectors(n);
    Eigen::Matrix3Xd to = ref::quaternion_matrix(rnd.unit_quaternion()) * from;
    for (Eigen::Index j = 0; j < n; ++j) {
      to.col(j) += 0.3 * to.col(j).norm() * rnd.unit_vector();
    }
    const BestFit fit = best_fit_rotation(from, to).value();
    const Eigen::Matrix3d m = ref::matrix_of(fit.rotation);
    const double base = ref::rms(m, from, to);
    ASSERT_LE(std::abs(fit.residual_rms - base), 1e-12 * base) << at(i);
    for (int axis = 0; axis < 3; ++axis) {
      for (const double step : {-1e-4, 1e-4}) {
        const Eigen::Matrix3d turned = ref::rodrigues(Eigen::Vector3d::Unit(axis), step) * m;
        ASSERT_GE(ref::rms(turned, from, to), base) << at(i) << "axis " << axis << " step " << step;
      }
    }
  }
}

// --- hard inputs --------------------------------------------------------------

class HardRotationTest : public ::testing::TestWithParam<ref::HardRotation> {};

TEST_P(HardRotationTest, ActsAsItsTextbookMatrixWithMatchingAngleAndCanonicalForm) {
  const ref::HardRotation& h = GetParam();
  const Rotation r = rotation_of(h.wxyz);
  const Eigen::Matrix3d m = ref::quaternion_matrix(h.wxyz);
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 1.0, 0.0),
                                   Eigen::Vector3d(0.0, 0.0, 1.0), Eigen::Vector3d(ref::kOblique),
                                   Eigen::Vector3d(-3e-7, 2e5, 1.0)}) {
    EXPECT_LE((r.apply(v) - m * v).norm(), 1e-15 * v.norm()) << describe(v);
  }
  EXPECT_LE(std::abs(r.angle_rad() - ref::angle_of(m)), 1e-15);
  const Rotation c = r.canonical();
  EXPECT_GE(c.w(), 0.0);
  EXPECT_FALSE(std::signbit(c.w())) << "w = -0.0 left in a canonical rotation";
  if (c.w() == 0.0) {
    // The tie rule: the first non-zero of x, y, z is positive.
    const Wxyz cw = c.wxyz();
    const auto first = std::find_if(cw.begin() + 1, cw.end(), [](double x) { return x != 0.0; });
    ASSERT_NE(first, cw.end());
    EXPECT_GT(*first, 0.0);
  }
  EXPECT_LE(max_abs_diff(ref::matrix_of(c), m), 1e-15);
  EXPECT_EQ(rotation_of(negated(h.wxyz)).canonical().wxyz(), c.wxyz());
}

INSTANTIATE_TEST_SUITE_P(HardInputs, HardRotationTest, ::testing::ValuesIn(ref::kHardRotations),
                         [](const ::testing::TestParamInfo<ref::HardRotation>& p) {
                           return std::string(p.param.name);
                         });

TEST(RotationHardInput, IdentityMovesNothingAndHasNoAxis) {
  const Rotation r = Rotation::identity();
  EXPECT_EQ(r.wxyz(), (Wxyz{1.0, 0.0, 0.0, 0.0}));
  EXPECT_EQ(r.apply(Eigen::Vector3d(1.5, -2.0, 7.0)), Eigen::Vector3d(1.5, -2.0, 7.0));
  EXPECT_EQ(r.angle_rad(), 0.0);
  EXPECT_FALSE(r.axis().has_value());
  EXPECT_FALSE(rotation_of({-1.0, 0.0, 0.0, 0.0}).axis().has_value());
  EXPECT_EQ(rotation_of({-1.0, 0.0, 0.0, 0.0}).canonical().wxyz(), (Wxyz{1.0, 0.0, 0.0, 0.0}));
}

TEST(RotationHardInput, TinyAngleKeepsItsDigits) {
  const Eigen::Vector3d n = ref::kOblique;
  const Rotation r = Rotation::from_axis_angle(n, 1e-8).value();
  // Relative accuracy: 1 - cos(1e-8) is below the rounding of 1.
  EXPECT_LE(std::abs(r.angle_rad() - 1e-8), 1e-8 * 1e-14);
  ASSERT_TRUE(r.axis().has_value());
  EXPECT_LE((*r.axis() - n).norm(), 1e-15);
  const Eigen::Vector3d v(0.3, 0.4, -1.2);
  // The displacement R v - v = 1e-8 n x v, to relative 1e-7 (next term is t^2/2).
  const Eigen::Vector3d moved = r.apply(v) - v;
  EXPECT_LE((moved - 1e-8 * n.cross(v)).norm(), 1e-7 * 1e-8 * v.norm());
  const Rotation back = Rotation::from_axis_angle(n, -1e-8).value();
  EXPECT_LE(std::abs(back.angle_rad() - 1e-8), 1e-22);
  EXPECT_LE((*back.axis() + n).norm(), 1e-15);
}

TEST(RotationHardInput, AngleWithinANanoradianOfPiKeepsItsAxis) {
  const Eigen::Vector3d n = ref::kOblique;
  for (const double angle_rad : {kPi - 1e-9, kPi + 1e-9, -(kPi - 1e-9)}) {
    const Rotation r = Rotation::from_axis_angle(n, angle_rad).value();
    const Eigen::Matrix3d m = ref::rodrigues(n, angle_rad);
    EXPECT_LE(max_abs_diff(ref::matrix_of(r), m), 1e-15) << angle_rad;
    EXPECT_LE(std::abs(r.angle_rad() - (kPi - 1e-9)), 1e-15) << angle_rad;
    EXPECT_LE(std::abs(ref::angle_of(m) - (kPi - 1e-9)), 1e-15) << angle_rad;
    ASSERT_TRUE(r.axis().has_value());
    // Past pi the same turn is the short way round the other axis.
    const Eigen::Vector3d expected = angle_rad > 0.0 && angle_rad < kPi ? n : Eigen::Vector3d(-n);
    EXPECT_LE((*r.axis() - expected).norm(), 1e-15) << angle_rad;
    EXPECT_LE((*r.axis() - ref::axis_of(m)).norm(), 1e-8) << angle_rad;
    EXPECT_GT(r.canonical().w(), 0.0) << angle_rad;
  }
}

TEST(RotationHardInput, NegativeZeroWIsCanonicalisedToPositiveZero) {
  // w = -0.0 with the first non-zero component positive: only the zero's
  // sign changes.
  const Rotation a = rotation_of({-0.0, 0.0, 0.6, 0.8});
  const Wxyz ca = a.canonical().wxyz();
  EXPECT_FALSE(std::signbit(ca[0]));
  EXPECT_EQ(ca[0], 0.0);
  EXPECT_GT(ca[2], 0.0);
  EXPECT_GT(ca[3], 0.0);
  EXPECT_LE(
      max_abs_diff(ref::matrix_of(a.canonical()), ref::quaternion_matrix({0.0, 0.0, 0.6, 0.8})),
      1e-15);
  // w = -0.0 with the first non-zero negative: the whole quaternion flips.
  const Rotation b = rotation_of({-0.0, 0.0, -0.6, 0.8});
  const Wxyz cb = b.canonical().wxyz();
  EXPECT_FALSE(std::signbit(cb[0]));
  EXPECT_EQ(cb[0], 0.0);
  EXPECT_GT(cb[2], 0.0);
  EXPECT_LT(cb[3], 0.0);
  // +0.0 and -0.0 are one rotation with one canonical form.
  EXPECT_EQ(rotation_of({0.0, 0.0, -0.6, 0.8}).canonical().wxyz(), cb);
  EXPECT_EQ(rotation_of({0.0, 0.0, 0.6, -0.8}).canonical().wxyz(), cb);
  // A half-turn's axis is that of the canonical form.
  ASSERT_TRUE(b.axis().has_value());
  EXPECT_LE((*b.axis() - Eigen::Vector3d(cb[1], cb[2], cb[3])).norm(), 1e-15);
  EXPECT_LE(std::abs(b.angle_rad() - kPi), 1e-15);
}

TEST(RotationHardInput, NegativeWIsTheSameRotationAsItsNegation) {
  const Wxyz q{-0.5, 0.5, -0.5, 0.5};
  const Rotation r = rotation_of(q);
  const Rotation minus = rotation_of(negated(q));
  EXPECT_LE(max_abs_diff(ref::matrix_of(r), ref::matrix_of(minus)), 1e-16);
  EXPECT_EQ(r.canonical().wxyz(), minus.canonical().wxyz());
  EXPECT_EQ(r.canonical().wxyz(), (Wxyz{0.5, -0.5, 0.5, -0.5}));
  // 120 degrees: |w| = cos 60 degrees, and the angle ignores w's sign.
  EXPECT_LE(std::abs(r.angle_rad() - 2.0 * kPi / 3.0), 1e-15);
  EXPECT_LE(std::abs(minus.angle_rad() - 2.0 * kPi / 3.0), 1e-15);
  EXPECT_LE(r.angular_distance_rad(minus), 1e-7);
  EXPECT_TRUE(r.is_near(minus, 1e-7));
}

TEST(RatioHardInput, ParallelVectorsGiveARealRatio) {
  const Eigen::Vector3d alpha(0.0, 2.0, -1.0);
  const Quaternion q = ratio(3.0 * alpha, alpha).value();
  // beta alpha^-1 = 3 alpha (-alpha / |alpha|^2) = -3 alpha^2 / |alpha|^2 = 3.
  EXPECT_LE(max_abs_diff4(q.wxyz(), {3.0, 0.0, 0.0, 0.0}), 1e-15);
  const TrigForm t = q.trig_form();
  EXPECT_EQ(t.angle_rad, 0.0);
  EXPECT_FALSE(t.unit_vector.has_value());
  EXPECT_LE(std::abs(t.tensor - 3.0), 1e-15);
}

TEST(RatioHardInput, AntiparallelVectorsGiveANegativeRealRatio) {
  const Eigen::Vector3d alpha(1.0, -4.0, 8.0);
  const Quaternion q = ratio(-0.5 * alpha, alpha).value();
  // -0.5 alpha (-alpha / |alpha|^2) = -0.5: tensor 0.5, angle pi.
  EXPECT_LE(max_abs_diff4(q.wxyz(), {-0.5, 0.0, 0.0, 0.0}), 1e-16);
  const TrigForm t = q.trig_form();
  EXPECT_EQ(t.angle_rad, kPi);
  EXPECT_FALSE(t.unit_vector.has_value());
  // q * alpha is still beta.
  const Wxyz q_alpha = ref::hamilton_product(q.wxyz(), {0.0, alpha.x(), alpha.y(), alpha.z()});
  EXPECT_LE(max_abs_diff4(q_alpha, {0.0, -0.5, 2.0, -4.0}), 1e-15);
}

TEST(RatioHardInput, NearlyAntiparallelVectorsKeepTheirAngle) {
  const Eigen::Vector3d alpha(1.0, 0.0, 0.0);
  const Eigen::Vector3d beta(-1.0, 1e-9, 0.0);
  const TrigForm t = ratio(beta, alpha).value().trig_form();
  EXPECT_LE(std::abs(t.angle_rad - (kPi - 1e-9)), 1e-15);
  ASSERT_TRUE(t.unit_vector.has_value());
  EXPECT_LE((*t.unit_vector - Eigen::Vector3d::UnitZ()).norm(), 1e-7);
}

TEST(RotationHardInput, TinyAxesAreDirectionsLikeAnyOther) {
  // An axis whose squared length underflows is still a direction: the
  // rotation must stay unit and turn about it.
  const Eigen::Vector3d n = ref::kOblique;
  for (const double length : {1e-160, 1e-170, 1e-200}) {
    const auto r = Rotation::from_axis_angle(length * n, 1.0);
    ASSERT_TRUE(r.has_value()) << length << ": " << r.error().message;
    EXPECT_LE(std::abs(ref::tensor(r->wxyz()) - 1.0), 1e-15) << length;
    EXPECT_LE(max_abs_diff(ref::matrix_of(*r), ref::rodrigues(n, 1.0)), 1e-15) << length;
  }
}

TEST(BetweenHardInput, TinyVectorsAreDirectionsLikeAnyOther) {
  const Eigen::Vector3d from = ref::kOblique;
  const Eigen::Vector3d to(0.0, 1.0, 0.0);
  for (const double length : {1e-160, 1e-170, 1e-200}) {
    const auto r = Rotation::between(length * from, to);
    ASSERT_TRUE(r.has_value()) << length << ": " << r.error().message;
    EXPECT_LE((ref::matrix_of(*r) * from - to).norm(), 1e-15) << length;
    const auto back = Rotation::between(to, length * from);
    ASSERT_TRUE(back.has_value()) << length << ": " << back.error().message;
    EXPECT_LE((ref::matrix_of(*back) * to - from).norm(), 1e-15) << length;
  }
}

TEST(BetweenHardInput, NearlyAntiparallelVectorsOfAnyDirectionAreCarriedExactly) {
  // Directions off the coordinate axes, so that a x b carries rounding: the
  // turn must still land on `to` and keep its axis perpendicular to both.
  ref::Random rnd;
  for (const double gap : {1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13}) {
    // The worst of 200 directions for each gap, reported with its input.
    double worst_miss = 0.0;
    double worst_tilt = 0.0;
    double worst_angle = 0.0;
    std::string worst_input;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d a = rnd.unit_vector();
      const Eigen::Vector3d n = rnd.unit_perpendicular(a);
      const Eigen::Vector3d b = ref::rodrigues(n, kPi - gap) * a;
      const Rotation r = Rotation::between(a, b).value();
      const double miss = (ref::matrix_of(r) * a - b).norm();
      if (miss > worst_miss) {
        worst_miss = miss;
        worst_input = at(i) + "from " + describe(a) + " to " + describe(b);
      }
      ASSERT_TRUE(r.axis().has_value()) << at(i);
      worst_tilt = std::max(worst_tilt, std::abs(r.axis()->dot(a)));
      worst_angle = std::max(worst_angle, std::abs(r.angle_rad() - ref::angle_between(a, b)));
    }
    EXPECT_LE(worst_miss, 1e-14) << "gap " << gap << ": |R from - to| worst at " << worst_input;
    EXPECT_LE(worst_tilt, 1e-14) << "gap " << gap << ": |axis . from|";
    EXPECT_LE(worst_angle, 1e-15) << "gap " << gap << ": angle error";
  }
}

TEST(BetweenHardInput, ParallelVectorsGiveTheIdentity) {
  const Eigen::Vector3d from(0.0, 2.0, -1.0);
  const Rotation r = Rotation::between(from, 7.0 * from).value();
  EXPECT_EQ(r.angle_rad(), 0.0);
  EXPECT_FALSE(r.axis().has_value());
  EXPECT_LE(max_abs_diff(ref::matrix_of(r), Eigen::Matrix3d::Identity()), 1e-16);
}

TEST(BetweenHardInput, AntiparallelVectorsGiveAHalfTurnAboutTheDocumentedPerpendicular) {
  for (const Eigen::Vector3d& from :
       {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, -3.0, 0.0),
        Eigen::Vector3d(0.0, 0.0, 2.0), Eigen::Vector3d(1.0, -2.0, 2.0),
        Eigen::Vector3d(-5.0, 1e-3, 4.0)}) {
    const Rotation r = Rotation::between(from, -2.0 * from).value();
    const Eigen::Matrix3d m = ref::matrix_of(r);
    const Eigen::Vector3d a = from.normalized();
    EXPECT_LE((m * a + a).norm(), 1e-15) << describe(from);
    EXPECT_LE(std::abs(r.angle_rad() - kPi), 1e-15) << describe(from);
    ASSERT_TRUE(r.axis().has_value());
    // The documented axis: perpendicular to `from`, from its cross product
    // with the coordinate axis least aligned with it.
    Eigen::Index least = 0;
    from.cwiseAbs().minCoeff(&least);
    const Eigen::Vector3d n = from.cross(Eigen::Vector3d::Unit(least)).normalized();
    EXPECT_LE(std::abs(r.axis()->dot(a)), 1e-15) << describe(from);
    EXPECT_LE(r.axis()->cross(n).norm(), 1e-15) << describe(from);
    EXPECT_LE(max_abs_diff(m, ref::rodrigues(n, kPi)), 1e-15) << describe(from);
  }
}

TEST(BetweenHardInput, NearlyAntiparallelVectorsTurnByTheTrueAngle) {
  const Eigen::Vector3d from(0.0, 0.0, 1.0);
  for (const double gap : {1e-4, 1e-8, 1e-12}) {
    const Eigen::Vector3d to(std::sin(gap), 0.0, -std::cos(gap));
    const Rotation r = Rotation::between(from, to).value();
    EXPECT_LE((ref::matrix_of(r) * from - to).norm(), 1e-15) << gap;
    EXPECT_LE(std::abs(r.angle_rad() - (kPi - gap)), 1e-15) << gap;
    ASSERT_TRUE(r.axis().has_value());
    EXPECT_LE((*r.axis() - Eigen::Vector3d::UnitY()).norm(), 1e-15) << gap;
  }
}

}  // namespace
}  // namespace swingspin
