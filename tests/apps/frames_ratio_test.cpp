// `swingspin frames ratio` in process (docs/FRAMES_CLI.md), driven
// through frames_request and run_frames with string streams; every answer
// checked against references computed independently of the core
// (frames_support.hpp).
// The ratio of two vectors, q = beta * alpha^-1 = (alpha . beta + alpha x
// beta) / |alpha|^2.
#include <gtest/gtest.h>

#include "frames_support.hpp"

namespace swingspin::cli::frames_test {
namespace {

// The ratio's reference: q = beta * alpha^-1 = (a . b + a x b) / |a|^2.
void expect_ratio(const json& out, const Vector3d& beta, const Vector3d& alpha, double tol) {
  const double a2 = alpha.squaredNorm();
  const Vector3d cross = alpha.cross(beta);
  const std::array<double, 4> q = wxyz(out.at("quaternion"));
  const double scale = beta.norm() / alpha.norm();
  EXPECT_NEAR(q[0], alpha.dot(beta) / a2, tol * scale);
  expect_vec_near({q[1], q[2], q[3]}, cross / a2, tol * scale, "vector of q");
  // q * alpha = beta (plain product: alpha is perpendicular to the vector of q).
  const Quat qa = hamilton({q[0], {q[1], q[2], q[3]}}, {0.0, alpha});
  EXPECT_NEAR(qa.w, 0.0, tol * beta.norm());
  expect_vec_near(qa.v, beta, tol * beta.norm(), "q * alpha");
  EXPECT_NEAR(num(out, "tensor"), scale, tol * scale);
  const double angle_deg = num(out, "angle_deg");
  EXPECT_GE(angle_deg, 0.0);
  EXPECT_LE(angle_deg, 180.0);
  EXPECT_NEAR(angle_deg, to_deg(angle_between_rad(alpha, beta)), 1e-9);
}

TEST(FramesRatio, EssayJOverIIsK) {
  // Essay, "A Simple Example": alpha = i, beta = j, q = j * -i = k.
  const json out = answer(FramesOp::ratio, {{"beta", {0, 1, 0}}, {"alpha", {1, 0, 0}}});
  expect_quaternion_near(out.at("quaternion"), {0, 0, 0, 1}, kTol, "q");
  EXPECT_NEAR(num(out, "tensor"), 1.0, kTol);
  EXPECT_NEAR(num(out, "angle_deg"), 90.0, 1e-12);
  expect_vec_near(vec3(out.at("axis")), {0, 0, 1}, kTol, "axis");
}

TEST(FramesRatio, SwappingAlphaAndBetaGivesMinusKNotACanonicalForm) {
  // i / j = i * -j = -k; the ratio is not a rotation and keeps its sign, so
  // that q * alpha = beta: (-k) j = i.
  const json out = answer(FramesOp::ratio, {{"beta", {1, 0, 0}}, {"alpha", {0, 1, 0}}});
  expect_quaternion_near(out.at("quaternion"), {0, 0, 0, -1}, kTol, "q");
  expect_vec_near(vec3(out.at("axis")), {0, 0, -1}, kTol, "axis");
  EXPECT_NEAR(num(out, "angle_deg"), 90.0, 1e-12);
}

TEST(FramesRatio, TensorIsTheRatioOfLengths) {
  const json out = answer(FramesOp::ratio, {{"beta", {0, 2, 0}}, {"alpha", {1, 0, 0}}});
  expect_quaternion_near(out.at("quaternion"), {0, 0, 0, 2}, kTol, "q");
  EXPECT_NEAR(num(out, "tensor"), 2.0, kTol);
  const json half = answer(FramesOp::ratio, {{"beta", {0, 0, 3}}, {"alpha", {0, 6, 0}}});
  expect_quaternion_near(half.at("quaternion"), {0, 0.5, 0, 0}, kTol, "q");
  EXPECT_NEAR(num(half, "tensor"), 0.5, kTol);
}

TEST(FramesRatio, ObtuseAngleKeepsNegativeRealPart) {
  // alpha = i, beta = -i + j: q = (-1 + k), tensor sqrt 2, angle 135.
  const json out = answer(FramesOp::ratio, {{"beta", {-1, 1, 0}}, {"alpha", {1, 0, 0}}});
  expect_quaternion_near(out.at("quaternion"), {-1, 0, 0, 1}, kTol, "q");
  EXPECT_NEAR(num(out, "tensor"), kRoot2, kTol);
  EXPECT_NEAR(num(out, "angle_deg"), 135.0, 1e-12);
  expect_vec_near(vec3(out.at("axis")), {0, 0, 1}, kTol, "axis");
}

TEST(FramesRatio, ParallelVectorsHaveZeroAngleAndNoAxis) {
  const json out = answer(FramesOp::ratio, {{"beta", {2, 4, 6}}, {"alpha", {1, 2, 3}}});
  expect_quaternion_near(out.at("quaternion"), {2, 0, 0, 0}, kTol, "q");
  EXPECT_NEAR(num(out, "tensor"), 2.0, kTol);
  EXPECT_NEAR(num(out, "angle_deg"), 0.0, 1e-12);
  EXPECT_FALSE(out.contains("axis")) << out.dump();
}

TEST(FramesRatio, AntiparallelVectorsHave180DegreesAndNoAxis) {
  const json out = answer(FramesOp::ratio, {{"beta", {-3, -6, -9}}, {"alpha", {1, 2, 3}}});
  expect_quaternion_near(out.at("quaternion"), {-3, 0, 0, 0}, kTol, "q");
  EXPECT_NEAR(num(out, "tensor"), 3.0, kTol);
  EXPECT_NEAR(num(out, "angle_deg"), 180.0, 1e-12);
  EXPECT_FALSE(out.contains("axis")) << out.dump();
}

TEST(FramesRatio, RandomPairsMatchTheVectorAlgebra) {
  Random rng(314159);
  for (int n = 0; n < 1000; ++n) {
    SCOPED_TRACE(n);
    const Vector3d alpha = rng.uniform(0.01, 100.0) * rng.unit();
    const Vector3d beta = rng.uniform(0.01, 100.0) * rng.unit();
    const json out = answer(FramesOp::ratio, {{"beta", arr(beta)}, {"alpha", arr(alpha)}});
    expect_ratio(out, beta, alpha, 1e-12);
    ASSERT_TRUE(out.contains("axis")) << out.dump();
    const Vector3d axis = vec3(out.at("axis"));
    expect_unit_and_perpendicular(axis, alpha, beta, "axis");
    expect_vec_near(axis, alpha.cross(beta).normalized(), 1e-9, "axis is alpha x beta");
  }
}

}  // namespace
}  // namespace swingspin::cli::frames_test
