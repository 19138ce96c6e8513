// `swingspin frames solve` in process (docs/FRAMES_CLI.md), driven
// through frames_request and run_frames with string streams; every answer
// checked against references computed independently of the core
// (frames_support.hpp).
// The rotation carrying one frame onto another, exact and best fit.
#include <gtest/gtest.h>

#include "frames_support.hpp"

namespace swingspin::cli::frames_test {
namespace {

TEST(FramesSolve, EssayStandardToCycledFrameIsAThirdTurnAboutTheDiagonal) {
  // Essay: R_SW = F1'/F1 = k (a 90 degree swing (1 + k)/sqrt 2), R_SP = j
  // (a 90 degree spin (1 + j)/sqrt 2 about F1' = j), R = (1 + i + j + k)/2,
  // 120 degrees about (i + j + k)/sqrt 3.
  const json out = answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", kCycledFrame}});
  expect_quaternion_near(out.at("rotation"), {0.5, 0.5, 0.5, 0.5}, kTol, "rotation");
  EXPECT_NEAR(num(out, "angle_deg"), 120.0, 1e-12);
  const double r3 = 1 / std::sqrt(3.0);
  expect_vec_near(vec3(out.at("axis")), {r3, r3, r3}, kTol, "axis");
  EXPECT_EQ(flag(out, "exact"), 1);
  EXPECT_LT(num(out, "residual_rms"), 1e-12);
  const json& swing = out.at("swing");
  expect_quaternion_near(swing.at("quaternion"), {1 / kRoot2, 0, 0, 1 / kRoot2}, kTol, "swing");
  EXPECT_NEAR(num(swing, "angle_deg"), 90.0, 1e-12);
  expect_vec_near(vec3(swing.at("axis")), {0, 0, 1}, kTol, "swing axis");
  const json& spin = out.at("spin");
  expect_quaternion_near(spin.at("quaternion"), {1 / kRoot2, 0, 1 / kRoot2, 0}, kTol, "spin");
  EXPECT_NEAR(num(spin, "angle_deg"), 90.0, 1e-12);
  expect_vec_near(vec3(spin.at("axis")), {0, 1, 0}, kTol, "spin axis");
}

TEST(FramesSolve, AxisF2SwingsF2ThenSpinsAboutItsImage) {
  // F2 = j goes to k: a 90 degree swing about i, then 90 about k.
  const json out =
      answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", kCycledFrame}, {"axis", "F2"}});
  expect_quaternion_near(out.at("rotation"), {0.5, 0.5, 0.5, 0.5}, kTol, "rotation");
  expect_quaternion_near(out.at("swing").at("quaternion"), {1 / kRoot2, 1 / kRoot2, 0, 0}, kTol,
                         "swing");
  expect_quaternion_near(out.at("spin").at("quaternion"), {1 / kRoot2, 0, 0, 1 / kRoot2}, kTol,
                         "spin");
  expect_vec_near(vec3(out.at("spin").at("axis")), {0, 0, 1}, kTol, "spin axis");
  EXPECT_EQ(flag(out, "exact"), 1);
}

TEST(FramesSolve, AxisF3SwingsF3ThenSpinsAboutItsImage) {
  // F3 = k goes to i: a 90 degree swing about j, then 90 about i.
  const json out =
      answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", kCycledFrame}, {"axis", "F3"}});
  expect_quaternion_near(out.at("rotation"), {0.5, 0.5, 0.5, 0.5}, kTol, "rotation");
  expect_quaternion_near(out.at("swing").at("quaternion"), {1 / kRoot2, 0, 1 / kRoot2, 0}, kTol,
                         "swing");
  expect_quaternion_near(out.at("spin").at("quaternion"), {1 / kRoot2, 1 / kRoot2, 0, 0}, kTol,
                         "spin");
  expect_vec_near(vec3(out.at("spin").at("axis")), {1, 0, 0}, kTol, "spin axis");
}

TEST(FramesSolve, SameFrameIsTheIdentityWithNoAxis) {
  const json skew{{"F1", {1, 0, 0}}, {"F2", {1, 1, 0}}, {"F3", {0.3, 0.2, 2}}};
  for (const json& f : {kStandardFrame, skew}) {
    const json out = answer(FramesOp::solve, {{"from", f}, {"to", f}});
    expect_quaternion_near(out.at("rotation"), {1, 0, 0, 0}, 1e-15, "rotation");
    EXPECT_NEAR(num(out, "angle_deg"), 0.0, 1e-12);
    EXPECT_FALSE(out.contains("axis")) << out.dump();
    EXPECT_EQ(flag(out, "exact"), 1);
    EXPECT_EQ(text(out, "kind"), "identity");
  }
}

TEST(FramesSolve, HalfTurnAboutF1GivesCanonicalQuaternionI) {
  const json to{{"F1", {1, 0, 0}}, {"F2", {0, -1, 0}}, {"F3", {0, 0, -1}}};
  const json out = answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", to}});
  expect_canonical(out.at("rotation"), "rotation");
  expect_quaternion_near(out.at("rotation"), {0, 1, 0, 0}, 1e-12, "rotation");
  EXPECT_NEAR(num(out, "angle_deg"), 180.0, 1e-9);
  expect_vec_near(vec3(out.at("axis")), {1, 0, 0}, 1e-12, "axis");
  EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 180.0, 1e-9);
}

TEST(FramesSolve, HalfTurnSwingOfTheChosenAxisStillSolves) {
  // F1 = i goes to -i: 180 degrees about k, swing of 180.
  const json to{{"F1", {-1, 0, 0}}, {"F2", {0, -1, 0}}, {"F3", {0, 0, 1}}};
  const json out = answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", to}});
  expect_quaternion_near(out.at("rotation"), {0, 0, 0, 1}, 1e-12, "rotation");
  EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 180.0, 1e-9);
  EXPECT_EQ(flag(out, "exact"), 1);
  expect_swing_then_spin(out, rodrigues({0, 0, 1}, kPi), {1, 0, 0}, 1e-12);
}

class FramesSolveAxis : public testing::TestWithParam<int> {};

TEST_P(FramesSolveAxis, RandomCongruentFramesAreSolvedExactly) {
  const int k = GetParam();
  const std::string name = kAxisNames.at(static_cast<std::size_t>(k));
  Random rng(1000U + static_cast<unsigned>(k));
  for (int n = 0; n < 300; ++n) {
    SCOPED_TRACE(n);
    const Vector3d axis = rng.unit();
    const double angle_deg = rng.uniform(0.5, 179.5);
    const Matrix3d m = rodrigues(axis, to_rad(angle_deg));
    const Matrix3d from = rng.frame();
    const Matrix3d to = m * from;
    const json out = answer(FramesOp::solve,
                            {{"from", frame_json(from)}, {"to", frame_json(to)}, {"axis", name}});
    EXPECT_EQ(flag(out, "exact"), 1) << out.dump();
    EXPECT_LT(num(out, "residual_rms"), 1e-12);
    expect_canonical(out.at("rotation"), "rotation");
    expect_matrix_near(matrix_of_wxyz(wxyz(out.at("rotation"))), m, 1e-12, "rotation");
    EXPECT_NEAR(num(out, "angle_deg"), angle_deg, 1e-9);
    expect_vec_near(vec3(out.at("axis")), axis, 1e-9, "axis");
    expect_swing_then_spin(out, m, from.col(k), 1e-11);
    // The project's extra field: the frame after the swing alone.
    if (out.contains("intermediate")) {
      const Matrix3d m_swing = matrix_of_wxyz(wxyz(out.at("swing").at("quaternion")));
      for (std::size_t c = 0; c < 3; ++c) {
        expect_vec_near(vec3(out.at("intermediate").at(kAxisNames.at(c))),
                        m_swing * from.col(static_cast<Eigen::Index>(c)), 1e-11, "intermediate");
      }
    }
  }
}

TEST_P(FramesSolveAxis, ChosenAxisReversedByAHalfTurnStillSolvesExactly) {
  // The swing of the chosen axis is 180 degrees: its axis is not unique, yet
  // the rotation is, and spin * swing must still give it.
  const int k = GetParam();
  const std::string name = kAxisNames.at(static_cast<std::size_t>(k));
  Random rng(2000U + static_cast<unsigned>(k));
  for (int n = 0; n < 200; ++n) {
    SCOPED_TRACE(n);
    const Matrix3d from = rng.frame();
    const Vector3d fk = from.col(k);
    const Vector3d axis = fk.cross(rng.unit()).normalized();
    const Matrix3d m = rodrigues(axis, kPi);
    const Matrix3d to = m * from;
    const json out = answer(FramesOp::solve,
                            {{"from", frame_json(from)}, {"to", frame_json(to)}, {"axis", name}});
    EXPECT_EQ(flag(out, "exact"), 1) << out.dump();
    expect_canonical(out.at("rotation"), "rotation");
    expect_matrix_near(matrix_of_wxyz(wxyz(out.at("rotation"))), m, 1e-12, "rotation");
    EXPECT_NEAR(num(out, "angle_deg"), 180.0, 1e-9);
    EXPECT_NEAR(std::abs(vec3(out.at("axis")).dot(axis)), 1.0, 1e-12);
    EXPECT_NEAR(num(out.at("swing"), "angle_deg"), 180.0, 1e-6);
    expect_swing_then_spin(out, m, fk, 1e-11);
  }
}

INSTANTIATE_TEST_SUITE_P(ChosenAxis, FramesSolveAxis, testing::Values(0, 1, 2),
                         [](const testing::TestParamInfo<int>& param_info) {
                           return std::string(
                               kAxisNames.at(static_cast<std::size_t>(param_info.param)));
                         });

TEST(FramesSolve, AxisDefaultsToF1) {
  Random rng(17);
  const Matrix3d from = rng.frame();
  const Matrix3d to = rodrigues(rng.unit(), 1.1) * from;
  const json out = answer(FramesOp::solve, {{"from", frame_json(from)}, {"to", frame_json(to)}});
  // The swing carries F1 onto its image, so the spin turns about to.F1.
  expect_vec_near(vec3(out.at("spin").at("axis")), to.col(0).normalized(), 1e-12, "spin axis");
}

TEST(FramesSolve, NoisyFramesGiveTheLeastSquaresRotation) {
  Random rng(2718);
  for (const double noise : {0.02, 0.5}) {
    for (int n = 0; n < 200; ++n) {
      SCOPED_TRACE(testing::Message() << "noise " << noise << " case " << n);
      const Matrix3d m = rodrigues(rng.unit(), to_rad(rng.uniform(0.0, 180.0)));
      const Matrix3d from = rng.frame();
      Matrix3d to = m * from;
      for (int c = 0; c < 3; ++c) {
        to.col(c) += rng.vector(noise);
      }
      if (to.determinant() < 0.1 * to.col(0).norm() * to.col(1).norm() * to.col(2).norm()) {
        continue;  // the noise made it (nearly) coplanar or a mirror image
      }
      const json out =
          answer(FramesOp::solve, {{"from", frame_json(from)}, {"to", frame_json(to)}});
      EXPECT_EQ(flag(out, "exact"), 0) << out.dump();
      expect_canonical(out.at("rotation"), "rotation");
      const Matrix3d r = matrix_of_wxyz(wxyz(out.at("rotation")));
      const double cost = sum_squared_residual(r, from, to);
      EXPECT_NEAR(num(out, "residual_rms"), std::sqrt(cost / 3.0), 1e-12);
      // No worse than the rotation the noise was added to, and a local
      // minimum (Wahba's cost has no other local minimum on SO(3)).
      EXPECT_LE(cost, sum_squared_residual(m, from, to) + 1e-14);
      for (int p = 0; p < 12; ++p) {
        const Matrix3d nudged = rodrigues(rng.unit(), 1e-4) * r;
        EXPECT_GE(sum_squared_residual(nudged, from, to), cost - 1e-14);
      }
      // The reported swing/spin split is still that of the reported rotation.
      expect_swing_then_spin(out, r, from.col(0), 1e-11);
    }
  }
}

TEST(FramesSolve, FramesOfExtremeLengthAreSolvedCorrectlyOrRejected) {
  // The essay's example with every vector scaled by s: the rotation does not
  // depend on s. Squared lengths under- or overflow a double beyond about
  // 1e+-154, so the tool may refuse such frames, but it must not answer
  // with a wrong rotation or with NaN.
  for (const double scale : {1e-250, 1e-200, 1e-160, 1e-150, 1e150, 1e155, 1e200, 1e300}) {
    SCOPED_TRACE(scale);
    const Matrix3d from = scale * Matrix3d::Identity();
    Matrix3d to;
    to.col(0) = scale * Vector3d::UnitY();
    to.col(1) = scale * Vector3d::UnitZ();
    to.col(2) = scale * Vector3d::UnitX();
    const std::string line = json{{"from", frame_json(from)}, {"to", frame_json(to)}}.dump();
    bool ok = false;
    const json out = swingspin::cli::frames_line(FramesOp::solve, line, {}, 1, &ok);
    if (!ok) {
      EXPECT_TRUE(out.contains("error")) << out.dump();
      continue;
    }
    if (out.dump().find("null") != std::string::npos) {
      ADD_FAILURE() << "NaN or infinity (null) in a successful answer: " << out.dump();
      continue;
    }
    expect_quaternion_near(out.at("rotation"), {0.5, 0.5, 0.5, 0.5}, 1e-12, "rotation");
    EXPECT_NEAR(num(out, "angle_deg"), 120.0, 1e-9);
    expect_vec_near(vec3(out.at("spin").at("axis")), {0, 1, 0}, 1e-12, "spin axis");
    EXPECT_NEAR(num(out.at("spin"), "angle_deg"), 90.0, 1e-9);
    EXPECT_NEAR(num(out, "residual_rms") / scale, 0.0, 1e-12);
  }
}

TEST(FramesSolve, UniformlyScaledFrameIsNotExactButFindsTheRotation) {
  // to = 2 R from: not congruent; the best fit is still R, and the residual
  // is |R a - 2 R a| = |a| per axis.
  Random rng(8);
  for (int n = 0; n < 50; ++n) {
    SCOPED_TRACE(n);
    const Matrix3d m = rodrigues(rng.unit(), to_rad(rng.uniform(1.0, 179.0)));
    const Matrix3d from = rng.frame();
    const Matrix3d to = 2.0 * m * from;
    const json out = answer(FramesOp::solve, {{"from", frame_json(from)}, {"to", frame_json(to)}});
    EXPECT_EQ(flag(out, "exact"), 0);
    expect_matrix_near(matrix_of_wxyz(wxyz(out.at("rotation"))), m, 1e-9, "rotation");
    EXPECT_NEAR(num(out, "residual_rms"), std::sqrt(from.squaredNorm() / 3.0), 1e-9);
  }
}

}  // namespace
}  // namespace swingspin::cli::frames_test
