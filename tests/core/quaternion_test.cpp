// Unit tests of Quaternion (quaternion.hpp): the essay's algebra ("The
// Definition of Quaternions", "The Trigonometric Form of a Quaternion",
// "Rotations and Quaternions"), its error paths and its extreme magnitudes.
// Expected values are worked out by hand in the comments.
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "swingspin/core/quaternion.hpp"

namespace swingspin {
namespace {

using Eigen::Vector3d;

constexpr double kTol = 1e-12;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

testing::AssertionResult WxyzNear(const Quaternion& q, double w, double x, double y, double z,
                                  double tol = kTol) {
  if (q.is_near(Quaternion::from_wxyz(w, x, y, z), tol)) {
    return testing::AssertionSuccess();
  }
  return testing::AssertionFailure()
         << "actual [w x y z] = [" << q.w() << " " << q.x() << " " << q.y() << " " << q.z()
         << "], expected [" << w << " " << x << " " << y << " " << z << "]";
}

Quaternion sample_p() {
  return Quaternion::from_wxyz(1.0, 2.0, -3.0, 0.5);
}
Quaternion sample_q() {
  return Quaternion::from_wxyz(-2.0, 0.5, 4.0, 1.0);
}

TEST(QuaternionAlgebra, FactoriesAndAccessorsAreWFirst) {
  const Quaternion q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
  EXPECT_EQ(q.w(), 1.0);
  EXPECT_EQ(q.x(), 2.0);
  EXPECT_EQ(q.y(), 3.0);
  EXPECT_EQ(q.z(), 4.0);
  EXPECT_EQ(q.real_part(), 1.0);
  EXPECT_EQ(q.vec(), Vector3d(2.0, 3.0, 4.0));
  EXPECT_EQ(q.wxyz(), (std::array<double, 4>{1.0, 2.0, 3.0, 4.0}));
  EXPECT_TRUE(WxyzNear(Quaternion::from_wxyz(std::array<double, 4>{5.0, 6.0, 7.0, 8.0}), 5.0, 6.0,
                       7.0, 8.0, 0.0));
  EXPECT_TRUE(WxyzNear(Quaternion::real(-2.5), -2.5, 0.0, 0.0, 0.0, 0.0));
  // Eigen keeps x, y, z, w in memory: the wrapper must not leak that order.
  EXPECT_EQ(q.eigen().w(), 1.0);
  EXPECT_EQ(q.eigen().x(), 2.0);
}

TEST(QuaternionAlgebra, PureQuaternionOfAVectorHasZeroRealPart) {
  const Quaternion v = Quaternion::pure(Vector3d(1.0, -2.0, 3.0));
  EXPECT_TRUE(v.is_pure());
  EXPECT_TRUE(WxyzNear(v, 0.0, 1.0, -2.0, 3.0, 0.0));
  EXPECT_FALSE(Quaternion::from_wxyz(1e-300, 1.0, 0.0, 0.0).is_pure());
}

TEST(QuaternionAlgebra, SumDifferenceAndNegationActOnLikeComponents) {
  EXPECT_TRUE(WxyzNear(sample_p() + sample_q(), -1.0, 2.5, 1.0, 1.5, 0.0));
  EXPECT_TRUE(WxyzNear(sample_p() - sample_q(), 3.0, 1.5, -7.0, -0.5, 0.0));
  EXPECT_TRUE(WxyzNear(-sample_p(), -1.0, -2.0, 3.0, -0.5, 0.0));
  EXPECT_TRUE(WxyzNear(sample_p() + (-sample_p()), 0.0, 0.0, 0.0, 0.0, 0.0));
}

TEST(QuaternionAlgebra, ScalarProductScalesEveryComponentOnEitherSide) {
  EXPECT_TRUE(WxyzNear(2.0 * sample_p(), 2.0, 4.0, -6.0, 1.0, 0.0));
  EXPECT_TRUE(WxyzNear(sample_p() * -0.5, -0.5, -1.0, 1.5, -0.25, 0.0));
  // A real number as a quaternion multiplies the same way.
  EXPECT_TRUE(WxyzNear(Quaternion::real(2.0) * sample_p(), 2.0, 4.0, -6.0, 1.0, 0.0));
}

// p * q by hand with p = 1 + 2i - 3j + 0.5k, q = -2 + 0.5i + 4j + k:
//   w = 1(-2) - 2(0.5) - (-3)(4) - 0.5(1)          = 8.5
//   x = 1(0.5) + 2(-2) + (-3)(1) - 0.5(4)          = -8.5
//   y = 1(4) + (-3)(-2) - 2(1) + 0.5(0.5)          = 8.25
//   z = 1(1) + 0.5(-2) + 2(4) - (-3)(0.5)          = 9.5
TEST(QuaternionAlgebra, HamiltonProductOfTwoSampleQuaternions) {
  EXPECT_TRUE(WxyzNear(sample_p() * sample_q(), 8.5, -8.5, 8.25, 9.5));
}

// p q - q p = 2 (0, v_p x v_q): the products differ exactly by twice the
// cross product of the vector parts.
TEST(QuaternionAlgebra, ProductIsNotCommutative) {
  const Quaternion pq = sample_p() * sample_q();
  const Quaternion qp = sample_q() * sample_p();
  EXPECT_FALSE(pq.is_near(qp, 1.0));
  const Vector3d cross = sample_p().vec().cross(sample_q().vec());
  EXPECT_TRUE(WxyzNear(pq - qp, 0.0, 2.0 * cross.x(), 2.0 * cross.y(), 2.0 * cross.z()));
}

TEST(QuaternionAlgebra, ProductIsAssociative) {
  const Quaternion r = Quaternion::from_wxyz(0.3, -1.0, 2.0, 0.7);
  const Quaternion left = (sample_p() * sample_q()) * r;
  const Quaternion right = sample_p() * (sample_q() * r);
  EXPECT_TRUE(left.is_near(right, 1e-12));
}

TEST(QuaternionAlgebra, ConjugateNegatesTheVectorPart) {
  EXPECT_TRUE(WxyzNear(sample_p().conjugate(), 1.0, -2.0, 3.0, -0.5, 0.0));
  // Q conj(Q) = T^2, a real number: 1 + 4 + 9 + 0.25.
  EXPECT_TRUE(WxyzNear(sample_p() * sample_p().conjugate(), 14.25, 0.0, 0.0, 0.0));
}

TEST(QuaternionAlgebra, ConjugateOfProductIsProductOfConjugatesReversed) {
  const Quaternion lhs = (sample_p() * sample_q()).conjugate();
  const Quaternion rhs = sample_q().conjugate() * sample_p().conjugate();
  EXPECT_TRUE(lhs.is_near(rhs, kTol));
  EXPECT_FALSE(lhs.is_near(sample_p().conjugate() * sample_q().conjugate(), 1.0));
}

TEST(QuaternionTensor, TensorIsSquareRootOfSumOfSquares) {
  EXPECT_DOUBLE_EQ(Quaternion::from_wxyz(1.0, 2.0, 2.0, 4.0).tensor(), 5.0);
  EXPECT_DOUBLE_EQ(Quaternion::from_wxyz(0.0, -3.0, 0.0, 4.0).tensor(), 5.0);
  EXPECT_EQ(Quaternion::from_wxyz(0.0, 0.0, 0.0, 0.0).tensor(), 0.0);
}

TEST(QuaternionTensor, TensorOfProductIsProductOfTensors) {
  EXPECT_NEAR((sample_p() * sample_q()).tensor(), sample_p().tensor() * sample_q().tensor(), 1e-12);
}

// 3e200 and 4e200: their squares overflow a double, the tensor 5e200 does not.
TEST(QuaternionTensor, HugeComponentsDoNotOverflow) {
  const Quaternion q = Quaternion::from_wxyz(3e200, 0.0, -4e200, 0.0);
  EXPECT_NEAR(q.tensor() / 5e200, 1.0, 1e-15);
  EXPECT_NEAR(Quaternion::from_wxyz(1e200, 1e200, 1e200, 1e200).tensor() / 2e200, 1.0, 1e-15);
}

// 3e-200 and 4e-200: their squares underflow to zero, the tensor does not.
TEST(QuaternionTensor, TinyComponentsDoNotUnderflow) {
  const Quaternion q = Quaternion::from_wxyz(0.0, 3e-200, 0.0, 4e-200);
  EXPECT_NEAR(q.tensor() / 5e-200, 1.0, 1e-15);
  EXPECT_NEAR(Quaternion::from_wxyz(-1e-200, 1e-200, -1e-200, 1e-200).tensor() / 2e-200, 1.0,
              1e-15);
}

TEST(QuaternionVersor, VersorHasUnitTensorAndTheSameDirection) {
  auto u = Quaternion::from_wxyz(1.0, 2.0, 2.0, 4.0).versor();
  ASSERT_TRUE(u.has_value());
  EXPECT_TRUE(WxyzNear(*u, 0.2, 0.4, 0.4, 0.8));
}

TEST(QuaternionVersor, VersorOfExtremeMagnitudesIsFinite) {
  auto huge = Quaternion::from_wxyz(3e200, 4e200, 0.0, 0.0).versor();
  ASSERT_TRUE(huge.has_value());
  EXPECT_TRUE(WxyzNear(*huge, 0.6, 0.8, 0.0, 0.0));
  auto tiny = Quaternion::from_wxyz(0.0, 0.0, 3e-200, -4e-200).versor();
  ASSERT_TRUE(tiny.has_value());
  EXPECT_TRUE(WxyzNear(*tiny, 0.0, 0.0, 0.6, -0.8));
}

// A subnormal but non-zero quaternion still has a versor: 1e-310 / 1e-310 = 1.
TEST(QuaternionVersor, VersorOfSubnormalQuaternionIsUnit) {
  auto u = Quaternion::from_wxyz(1e-310, 0.0, 0.0, 0.0).versor();
  ASSERT_TRUE(u.has_value());
  EXPECT_TRUE(u->is_finite());
  EXPECT_TRUE(WxyzNear(*u, 1.0, 0.0, 0.0, 0.0));
}

TEST(QuaternionVersor, VersorOfZeroIsZeroLength) {
  auto u = Quaternion::real(0.0).versor();
  ASSERT_FALSE(u.has_value());
  EXPECT_EQ(u.error().code, ErrorCode::zero_length);
}

TEST(QuaternionVersor, VersorOfNonFiniteIsNonFinite) {
  for (const double bad : {kNaN, kInf, -kInf}) {
    auto u = Quaternion::from_wxyz(1.0, bad, 0.0, 0.0).versor();
    ASSERT_FALSE(u.has_value());
    EXPECT_EQ(u.error().code, ErrorCode::non_finite);
  }
}

TEST(QuaternionInverse, InverseMultipliesToOneOnBothSides) {
  auto inv = sample_p().inverse();
  ASSERT_TRUE(inv.has_value());
  EXPECT_TRUE(WxyzNear(sample_p() * *inv, 1.0, 0.0, 0.0, 0.0));
  EXPECT_TRUE(WxyzNear(*inv * sample_p(), 1.0, 0.0, 0.0, 0.0));
  // conj / T^2 with T^2 = 14.25.
  EXPECT_TRUE(WxyzNear(*inv, 1.0 / 14.25, -2.0 / 14.25, 3.0 / 14.25, -0.5 / 14.25));
}

TEST(QuaternionInverse, InverseOfAUnitVectorIsItsNegative) {
  auto inv = Quaternion::pure(Vector3d(0.0, 0.6, 0.8)).inverse();
  ASSERT_TRUE(inv.has_value());
  EXPECT_TRUE(WxyzNear(*inv, 0.0, 0.0, -0.6, -0.8));
}

TEST(QuaternionInverse, InverseOfExtremeMagnitudesMultipliesToOne) {
  for (const double scale : {1e200, 1e-200}) {
    SCOPED_TRACE(scale);
    const Quaternion q = scale * Quaternion::from_wxyz(1.0, 2.0, 2.0, 4.0);
    auto inv = q.inverse();
    ASSERT_TRUE(inv.has_value());
    ASSERT_TRUE(inv->is_finite());
    EXPECT_TRUE(WxyzNear(q * *inv, 1.0, 0.0, 0.0, 0.0));
    EXPECT_TRUE(WxyzNear(*inv * q, 1.0, 0.0, 0.0, 0.0));
  }
}

// 1 / 1e-310 exceeds the largest double: the inverse does not exist in
// double arithmetic and must be reported, not returned as infinity.
TEST(QuaternionInverse, InverseThatOverflowsIsNonFinite) {
  auto inv = Quaternion::from_wxyz(1e-310, 0.0, 0.0, 0.0).inverse();
  ASSERT_FALSE(inv.has_value());
  EXPECT_EQ(inv.error().code, ErrorCode::non_finite);
}

TEST(QuaternionInverse, ZeroHasNoInverse) {
  auto inv = Quaternion::from_wxyz(0.0, 0.0, 0.0, 0.0).inverse();
  ASSERT_FALSE(inv.has_value());
  EXPECT_EQ(inv.error().code, ErrorCode::zero_length);
}

TEST(QuaternionInverse, NaNHasNoInverse) {
  auto inv = Quaternion::from_wxyz(1.0, 0.0, kNaN, 0.0).inverse();
  ASSERT_FALSE(inv.has_value());
  EXPECT_EQ(inv.error().code, ErrorCode::non_finite);
}

// divide_right(b, a) = b a^-1 and divide_left(a, b) = a^-1 b: the two
// quotients differ, and each undoes its own multiplication.
TEST(QuaternionDivision, RightAndLeftDivisionDifferAndEachUndoesItsProduct) {
  const Quaternion a = sample_p();
  const Quaternion b = sample_q();
  auto right = divide_right(b, a);
  auto left = divide_left(a, b);
  ASSERT_TRUE(right.has_value());
  ASSERT_TRUE(left.has_value());
  EXPECT_FALSE(right->is_near(*left, 0.1));
  EXPECT_TRUE((*right * a).is_near(b, kTol));
  EXPECT_TRUE((a * *left).is_near(b, kTol));
  EXPECT_FALSE((*left * a).is_near(b, 0.1));
}

TEST(QuaternionDivision, DivisionByZeroIsZeroLength) {
  const Quaternion zero = Quaternion::real(0.0);
  auto right = divide_right(sample_q(), zero);
  auto left = divide_left(zero, sample_q());
  ASSERT_FALSE(right.has_value());
  ASSERT_FALSE(left.has_value());
  EXPECT_EQ(right.error().code, ErrorCode::zero_length);
  EXPECT_EQ(left.error().code, ErrorCode::zero_length);
}

// ratio(beta, alpha) for beta = (0, 0, 2), alpha = (1, 0, 0): tensor 2,
// angle 90 degrees, unit vector alpha x beta / |..| = -j; as a quaternion
// beta * alpha^-1 = 2k * -i = -2 (k i) = -2j.
TEST(QuaternionRatio, RatioHasLengthRatioAngleBetweenAndNormalAxis) {
  auto q = ratio(Vector3d(0.0, 0.0, 2.0), Vector3d(1.0, 0.0, 0.0));
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(WxyzNear(*q, 0.0, 0.0, -2.0, 0.0));
  const TrigForm form = q->trig_form();
  EXPECT_NEAR(form.tensor, 2.0, kTol);
  EXPECT_NEAR(form.angle_rad, std::numbers::pi / 2.0, kTol);
}

TEST(QuaternionRatio, RatioOfParallelVectorsIsRealAndOfAntiparallelNegativeReal) {
  auto parallel = ratio(Vector3d(3.0, 6.0, 9.0), Vector3d(1.0, 2.0, 3.0));
  ASSERT_TRUE(parallel.has_value());
  EXPECT_TRUE(WxyzNear(*parallel, 3.0, 0.0, 0.0, 0.0));
  auto antiparallel = ratio(Vector3d(-2.0, -4.0, -6.0), Vector3d(1.0, 2.0, 3.0));
  ASSERT_TRUE(antiparallel.has_value());
  EXPECT_TRUE(WxyzNear(*antiparallel, -2.0, 0.0, 0.0, 0.0));
  EXPECT_NEAR(antiparallel->trig_form().angle_rad, std::numbers::pi, kTol);
}

TEST(QuaternionRatio, RatioTimesAlphaIsBetaForRandomVectors) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(-5.0, 5.0);
  for (int n = 0; n < 200; ++n) {
    const Vector3d alpha(d(rng), d(rng), d(rng));
    const Vector3d beta(d(rng), d(rng), d(rng));
    auto q = ratio(beta, alpha);
    ASSERT_TRUE(q.has_value());
    const Quaternion image = *q * Quaternion::pure(alpha);
    ASSERT_NEAR(image.real_part(), 0.0, 1e-12) << "case " << n;
    ASSERT_LT((image.vec() - beta).norm(), 1e-12) << "case " << n;
    // The vector of the ratio is perpendicular to both.
    ASSERT_NEAR(q->vec().dot(alpha), 0.0, 1e-12);
    ASSERT_NEAR(q->vec().dot(beta), 0.0, 1e-12);
  }
}

TEST(QuaternionRatio, RatioOfExtremelyLargeOrSmallVectorsIsExact) {
  auto huge = ratio(Vector3d(0.0, 1e300, 0.0), Vector3d(1e300, 0.0, 0.0));
  ASSERT_TRUE(huge.has_value());
  EXPECT_TRUE(WxyzNear(*huge, 0.0, 0.0, 0.0, 1.0));
  auto tiny = ratio(Vector3d(0.0, 1e-300, 0.0), Vector3d(1e-300, 0.0, 0.0));
  ASSERT_TRUE(tiny.has_value());
  EXPECT_TRUE(WxyzNear(*tiny, 0.0, 0.0, 0.0, 1.0));
}

TEST(QuaternionRatio, ZeroOrNonFiniteVectorHasNoRatio) {
  auto zero_alpha = ratio(Vector3d(1.0, 0.0, 0.0), Vector3d::Zero());
  ASSERT_FALSE(zero_alpha.has_value());
  EXPECT_EQ(zero_alpha.error().code, ErrorCode::zero_length);
  auto zero_beta = ratio(Vector3d::Zero(), Vector3d(1.0, 0.0, 0.0));
  ASSERT_FALSE(zero_beta.has_value());
  EXPECT_EQ(zero_beta.error().code, ErrorCode::zero_length);
  auto nan = ratio(Vector3d(kNaN, 0.0, 0.0), Vector3d(1.0, 0.0, 0.0));
  ASSERT_FALSE(nan.has_value());
  EXPECT_EQ(nan.error().code, ErrorCode::non_finite);
}

TEST(QuaternionTrigForm, RealQuaternionHasNoUnitVector) {
  const TrigForm positive = Quaternion::real(3.0).trig_form();
  EXPECT_DOUBLE_EQ(positive.tensor, 3.0);
  EXPECT_EQ(positive.angle_rad, 0.0);
  EXPECT_FALSE(positive.unit_vector.has_value());
  const TrigForm negative = Quaternion::real(-3.0).trig_form();
  EXPECT_DOUBLE_EQ(negative.tensor, 3.0);
  EXPECT_DOUBLE_EQ(negative.angle_rad, std::numbers::pi);
  EXPECT_FALSE(negative.unit_vector.has_value());
}

TEST(QuaternionTrigForm, PureQuaternionHasRightAngle) {
  const TrigForm form = Quaternion::pure(Vector3d(0.0, -2.0, 0.0)).trig_form();
  EXPECT_DOUBLE_EQ(form.tensor, 2.0);
  EXPECT_DOUBLE_EQ(form.angle_rad, std::numbers::pi / 2.0);
  ASSERT_TRUE(form.unit_vector.has_value());
  EXPECT_EQ(*form.unit_vector, Vector3d(0.0, -1.0, 0.0));
}

// T (cos phi + sin phi v) with T = 2, phi = 60 degrees, v = (0.6, 0, 0.8):
// 1 + sqrt3 (0.6 i + 0.8 k).
TEST(QuaternionTrigForm, FromTrigBuildsTensorTimesCosPlusSinV) {
  const Quaternion q = Quaternion::from_trig(2.0, std::numbers::pi / 3.0, Vector3d(0.6, 0.0, 0.8));
  const double s3 = std::numbers::sqrt3;
  EXPECT_TRUE(WxyzNear(q, 1.0, 0.6 * s3, 0.0, 0.8 * s3));
}

TEST(QuaternionEulerFormula, ZeroRotationQuaternionIsZeroLength) {
  auto s = euler_formula(Quaternion::real(0.0), Quaternion::pure(Vector3d(1.0, 0.0, 0.0)));
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::zero_length);
}

// R = cos 45 + sin 45 k turns i through 90 degrees to j; a scaled R = 3 R
// gives the same result because its tensor cancels.
TEST(QuaternionEulerFormula, EulerFormulaTurnsIToJAboutK) {
  const double h = 1.0 / std::numbers::sqrt2;
  for (const double t : {1.0, 3.0, 1e-100}) {
    SCOPED_TRACE(t);
    auto s = euler_formula(t * Quaternion::from_wxyz(h, 0.0, 0.0, h),
                           Quaternion::pure(Vector3d(1.0, 0.0, 0.0)));
    ASSERT_TRUE(s.has_value());
    EXPECT_TRUE(WxyzNear(*s, 0.0, 0.0, 1.0, 0.0));
  }
}

}  // namespace
}  // namespace swingspin
