// `swingspin frames decompose` in process (docs/FRAMES_CLI.md), driven
// through frames_request and run_frames with string streams; every answer
// checked against references computed independently of the core
// (frames_support.hpp).
// A rotation split into a swing of an axis and a spin about its image.
#include <gtest/gtest.h>

#include "frames_support.hpp"

namespace swingspin::cli::frames_test {
namespace {

TEST(FramesDecompose, EssayTurnAboutTheVectorsOwnAxisIsPureSpin) {
  const json out =
      answer(FramesOp::decompose, {{"rotation", axis_angle({1, 0, 0}, 90.0)}, {"axis", {1, 0, 0}}});
  EXPECT_EQ(text(out, "kind"), "pure_spin");
  EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 0.0, 1e-12);
  EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 90.0, 1e-12);
  expect_vec_near(vec3(out.at("spin").at("axis")), {1, 0, 0}, kTol, "spin axis");
  expect_quaternion_near(out.at("spin").at("quaternion"), {1 / kRoot2, 1 / kRoot2, 0, 0}, kTol,
                         "spin");
  expect_quaternion_near(out.at("swing").at("quaternion"), {1, 0, 0, 0}, kTol, "swing");
  expect_swing_then_spin(out, rodrigues({1, 0, 0}, kPi / 2), {1, 0, 0}, kTol);
}

TEST(FramesDecompose, EssayTurnAboutAPerpendicularAxisIsPureSwing) {
  const json out =
      answer(FramesOp::decompose, {{"rotation", axis_angle({0, 0, 1}, 90.0)}, {"axis", {1, 0, 0}}});
  EXPECT_EQ(text(out, "kind"), "pure_swing");
  EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 90.0, 1e-12);
  expect_vec_near(vec3(out.at("swing").at("axis")), {0, 0, 1}, kTol, "swing axis");
  expect_quaternion_near(out.at("swing").at("quaternion"), {1 / kRoot2, 0, 0, 1 / kRoot2}, kTol,
                         "swing");
  EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 0.0, 1e-12);
  expect_vec_near(vec3(out.at("spin").at("axis")), {0, 1, 0}, 1e-12, "spin axis = R i = j");
  expect_swing_then_spin(out, rodrigues({0, 0, 1}, kPi / 2), {1, 0, 0}, kTol);
}

TEST(FramesDecompose, EssayObliqueAxisIsConical) {
  // 90 degrees about (i + j)/sqrt 2 carries i to (1/2, 1/2, -1/sqrt 2): a
  // 60 degree swing, then a spin of acos(1/3) about the new direction.
  const json out =
      answer(FramesOp::decompose, {{"rotation", axis_angle({1, 1, 0}, 90.0)}, {"axis", {1, 0, 0}}});
  EXPECT_EQ(text(out, "kind"), "conical");
  EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 60.0, 1e-12);
  expect_vec_near(vec3(out.at("spin").at("axis")), {0.5, 0.5, -1 / kRoot2}, kTol, "spin axis");
  EXPECT_NEAR(num(out.at("spin"), "angle_deg"), to_deg(std::acos(1.0 / 3.0)), 1e-9);
  expect_swing_then_spin(out, rodrigues({1, 1, 0}, kPi / 2), {1, 0, 0}, kTol);
}

TEST(FramesDecompose, NoRotationIsIdentityKind) {
  for (const std::array<double, 4>& q :
       {std::array<double, 4>{1, 0, 0, 0}, {2, 0, 0, 0}, {-7, 0, 0, 0}}) {
    const json out = answer(FramesOp::decompose,
                            {{"rotation", quaternion_rotation(q)}, {"axis", {0.2, 0.3, -1}}});
    EXPECT_EQ(text(out, "kind"), "identity") << out.dump();
    expect_quaternion_near(out.at("rotation"), {1, 0, 0, 0}, 0.0, "rotation");
    EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 0.0, 0.0);
    EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 0.0, 0.0);
  }
}

TEST(FramesDecompose, SpinAngleFollowsTheRightHandRuleAboutTheImage) {
  const json minus = answer(FramesOp::decompose,
                            {{"rotation", axis_angle({1, 0, 0}, -90.0)}, {"axis", {1, 0, 0}}});
  EXPECT_NEAR(num(minus.at("spin"), "angle_deg"), -90.0, 1e-12);
  const json about_minus_i = answer(
      FramesOp::decompose, {{"rotation", axis_angle({-1, 0, 0}, 90.0)}, {"axis", {1, 0, 0}}});
  EXPECT_NEAR(num(about_minus_i.at("spin"), "angle_deg"), -90.0, 1e-12);
  const json three_quarters = answer(
      FramesOp::decompose, {{"rotation", axis_angle({0, 0, 2}, 270.0)}, {"axis", {0, 0, 5}}});
  EXPECT_NEAR(num(three_quarters.at("spin"), "angle_deg"), -90.0, 1e-12);
}

TEST(FramesDecompose, HalfTurnSpinIsPlus180NeverMinus180) {
  for (const double angle_deg : {180.0, -180.0, 540.0}) {
    SCOPED_TRACE(angle_deg);
    const json out = answer(FramesOp::decompose,
                            {{"rotation", axis_angle({0, 1, 0}, angle_deg)}, {"axis", {0, 3, 0}}});
    EXPECT_EQ(text(out, "kind"), "pure_spin");
    EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 180.0, 1e-9);
  }
}

TEST(FramesDecompose, HalfTurnSwingStillComposesToTheRotation) {
  // R a = -a: the swing axis is not unique, but it must be perpendicular to
  // a and spin * swing must still be R.
  Random rng(99);
  for (int n = 0; n < 200; ++n) {
    SCOPED_TRACE(n);
    const Vector3d a = rng.uniform(0.1, 5.0) * rng.unit();
    const Vector3d perp = a.cross(rng.unit()).normalized();
    const json out =
        answer(FramesOp::decompose, {{"rotation", axis_angle(perp, 180.0)}, {"axis", arr(a)}});
    EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 180.0, 1e-6);
    const Matrix3d m = rodrigues(perp, kPi);
    const Matrix3d m_swing = matrix_of_wxyz(wxyz(out.at("swing").at("quaternion")));
    const Matrix3d m_spin = matrix_of_wxyz(wxyz(out.at("spin").at("quaternion")));
    expect_matrix_near(m_spin * m_swing, m, 1e-12, "spin * swing");
    expect_vec_near(m_swing * a.normalized(), -a.normalized(), 1e-9, "swing reverses a");
    ASSERT_TRUE(out.at("swing").contains("axis"));
    EXPECT_NEAR(vec3(out.at("swing").at("axis")).dot(a.normalized()), 0.0, 1e-9);
    expect_vec_near(vec3(out.at("spin").at("axis")), -a.normalized(), 1e-9, "spin axis");
  }
}

TEST(FramesDecompose, NearlyHalfTurnSwingStillComposesToTheRotation) {
  // A half-turn about an axis just off perpendicular to a: R a is within
  // 2 eps of -a, where the spin angle is ill-conditioned but spin * swing = R
  // must hold and the swing must still carry a to R a.
  Random rng(123);
  for (const double eps : {1e-3, 1e-6, 1e-9, 1e-12, 1e-14}) {
    for (int n = 0; n < 40; ++n) {
      SCOPED_TRACE(testing::Message() << "eps " << eps << " case " << n);
      const Vector3d a = rng.unit();
      const Vector3d perp = a.cross(rng.unit()).normalized();
      const Vector3d axis = perp + eps * a;
      const json out =
          answer(FramesOp::decompose, {{"rotation", axis_angle(axis, 180.0)}, {"axis", arr(a)}});
      const Matrix3d m = rodrigues(axis, kPi);
      const Matrix3d m_swing = matrix_of_wxyz(wxyz(out.at("swing").at("quaternion")));
      const Matrix3d m_spin = matrix_of_wxyz(wxyz(out.at("spin").at("quaternion")));
      expect_matrix_near(m_spin * m_swing, m, 1e-12, "spin * swing");
      expect_vec_near(m_swing * a, m * a, 1e-9, "swing a");
      expect_vec_near(vec3(out.at("spin").at("axis")), m * a, 1e-9, "spin axis");
      const double swing_deg = num(out.at("swing"), "angle_deg");
      EXPECT_GE(swing_deg, 0.0);
      EXPECT_LE(swing_deg, 180.0);
      const double spin_deg = num(out.at("spin"), "angle_deg");
      EXPECT_GT(spin_deg, -180.0);
      EXPECT_LE(spin_deg, 180.0);
    }
  }
}

TEST(FramesDecompose, RandomRotationsSplitIntoSwingThenSpin) {
  Random rng(4242);
  for (int n = 0; n < 1000; ++n) {
    SCOPED_TRACE(n);
    const Vector3d axis = rng.uniform(0.01, 10.0) * rng.unit();
    const double angle_deg = rng.uniform(-360.0, 360.0);
    const Vector3d a = rng.uniform(0.01, 10.0) * rng.unit();
    const json out =
        answer(FramesOp::decompose, {{"rotation", axis_angle(axis, angle_deg)}, {"axis", arr(a)}});
    const Matrix3d m = rodrigues(axis, to_rad(angle_deg));
    expect_canonical(out.at("rotation"), "rotation");
    expect_matrix_near(matrix_of_wxyz(wxyz(out.at("rotation"))), m, 1e-12, "rotation");
    expect_swing_then_spin(out, m, a, 1e-11);
    EXPECT_EQ(text(out, "kind"), "conical");
  }
}

TEST(FramesDecompose, RandomQuaternionInputsSplitIntoSwingThenSpin) {
  Random rng(5);
  for (int n = 0; n < 500; ++n) {
    SCOPED_TRACE(n);
    const std::array<double, 4> q = rng.quaternion();
    const Vector3d a = rng.unit();
    const json out =
        answer(FramesOp::decompose, {{"rotation", quaternion_rotation(q)}, {"axis", arr(a)}});
    const Matrix3d m = matrix_of_wxyz(q);
    expect_canonical(out.at("rotation"), "rotation");
    expect_matrix_near(matrix_of_wxyz(wxyz(out.at("rotation"))), m, 1e-12, "rotation");
    expect_swing_then_spin(out, m, a, 1e-11);
  }
}

TEST(FramesDecompose, KindToleranceOptionDecidesWhatCountsAsZero) {
  // 90 degrees about an axis 1e-6 rad off i swings i by about 1.4e-6 rad.
  const json request{{"rotation", axis_angle({1, 1e-6, 0}, 90.0)}, {"axis", {1, 0, 0}}};
  EXPECT_EQ(text(answer(FramesOp::decompose, request), "kind"), "conical");
  FramesOptions loose;
  loose.kind_tolerance_rad = 1e-3;
  EXPECT_EQ(text(answer(FramesOp::decompose, request, loose), "kind"), "pure_spin");
  // 90 degrees about an axis 1e-6 rad off perpendicular to i: a tiny spin.
  const json swing_request{{"rotation", axis_angle({1e-6, 0, 1}, 90.0)}, {"axis", {1, 0, 0}}};
  EXPECT_EQ(text(answer(FramesOp::decompose, swing_request), "kind"), "conical");
  EXPECT_EQ(text(answer(FramesOp::decompose, swing_request, loose), "kind"), "pure_swing");
}

}  // namespace
}  // namespace swingspin::cli::frames_test
