// `swingspin frames rotate` in process (docs/FRAMES_CLI.md), driven
// through frames_request and run_frames with string streams; every answer
// checked against references computed independently of the core
// (frames_support.hpp).
// Euler's formula S' = R S R^-1 on framed vectors, about the origin and
// about an axis through a centre.
#include <gtest/gtest.h>

#include "frames_support.hpp"

namespace swingspin::cli::frames_test {
namespace {

// ===========================================================================
// rotate

TEST(FramesRotate, EssaySpinAboutCylinderAxisTurnsPegTowardK) {
  // Essay, "An Example": R1 = cos(theta/2) + i sin(theta/2), theta = 90.
  const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({1, 0, 0}, 90.0)},
                                             {"framed_vector", cylinder(2.0)}});
  const json& fv = out.at("framed_vector");
  expect_vec_near(vec3(fv.at("L")), {0, 0, 0}, kTol, "L");
  expect_vec_near(vec3(fv.at("E")), {2, 0, 0}, kTol, "E");
  expect_vec_near(vec3(fv.at("F1")), {1, 0, 0}, kTol, "F1");
  expect_vec_near(vec3(fv.at("F2")), {0, 0, 1}, kTol, "F2");
  expect_vec_near(vec3(fv.at("F3")), {0, -1, 0}, kTol, "F3");
}

TEST(FramesRotate, EssayObliqueAxisFollowsTheEssaysFormulaAtEveryAngle) {
  // Essay, "A More Difficult Example": axis (i + j)/sqrt 2, excursion theta:
  //   E'  = l F1',
  //   F1' = i (1 + cos)/2 + j (1 - cos)/2 - k sin/sqrt 2,
  //   F2' = i (1 - cos)/2 + j (1 + cos)/2 + k sin/sqrt 2,
  //   F3' = (i - j) sin/sqrt 2 + k cos
  // (the essay prints the F3' row without the 1/sqrt 2; F3' = F1' x F2' has it).
  const double l = 3.0;
  for (double theta_deg = -180.0; theta_deg <= 360.0; theta_deg += 15.0) {
    SCOPED_TRACE(theta_deg);
    const double c = std::cos(to_rad(theta_deg));
    const double s = std::sin(to_rad(theta_deg));
    const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({1, 1, 0}, theta_deg)},
                                               {"framed_vector", cylinder(l)}});
    const json& fv = out.at("framed_vector");
    const Vector3d f1((1 + c) / 2, (1 - c) / 2, -s / kRoot2);
    expect_vec_near(vec3(fv.at("F1")), f1, kTol, "F1");
    expect_vec_near(vec3(fv.at("F2")), {(1 - c) / 2, (1 + c) / 2, s / kRoot2}, kTol, "F2");
    expect_vec_near(vec3(fv.at("F3")), {s / kRoot2, -s / kRoot2, c}, kTol, "F3");
    expect_vec_near(vec3(fv.at("E")), l * f1, 1e-11, "E");
    expect_vec_near(vec3(fv.at("L")), {0, 0, 0}, kTol, "L");
  }
}

TEST(FramesRotate, EssayObliqueHalfTurnSwapsF1AndF2AndReversesF3) {
  const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({1, 1, 0}, 180.0)},
                                             {"framed_vector", cylinder(2.0)}});
  const json& fv = out.at("framed_vector");
  expect_vec_near(vec3(fv.at("E")), {0, 2, 0}, 1e-12, "E");
  expect_vec_near(vec3(fv.at("F1")), {0, 1, 0}, kTol, "F1");
  expect_vec_near(vec3(fv.at("F2")), {1, 0, 0}, kTol, "F2");
  expect_vec_near(vec3(fv.at("F3")), {0, 0, -1}, kTol, "F3");
}

TEST(FramesRotate, EssayThirdOfATurnAboutTheDiagonalCyclesTheAxes) {
  // Essay, derivation of a rotation from two frames: 120 degrees about
  // (i + j + k)/sqrt 3 takes i, j, k to j, k, i.
  const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({1, 1, 1}, 120.0)},
                                             {"framed_vector", kStandardFrame}});
  const json& fv = out.at("framed_vector");
  expect_vec_near(vec3(fv.at("F1")), {0, 1, 0}, kTol, "F1");
  expect_vec_near(vec3(fv.at("F2")), {0, 0, 1}, kTol, "F2");
  expect_vec_near(vec3(fv.at("F3")), {1, 0, 0}, kTol, "F3");
}

TEST(FramesRotate, MissingLocationAndExtensionDefaultToZero) {
  const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({0.3, -1, 2}, 77.0)},
                                             {"framed_vector", kStandardFrame}});
  const json& fv = out.at("framed_vector");
  ASSERT_TRUE(fv.contains("L"));
  ASSERT_TRUE(fv.contains("E"));
  expect_vec_near(vec3(fv.at("L")), {0, 0, 0}, 0.0, "L");
  expect_vec_near(vec3(fv.at("E")), {0, 0, 0}, 0.0, "E");
}

TEST(FramesRotate, CenterTurnsLocationAboutTheAxisThroughIt) {
  // A quarter turn about k through (1, 0, 0): L = (2, 0, 0) goes to (1, 1, 0);
  // E and the frame turn as free vectors, as if about the origin.
  const json out = answer(FramesOp::rotate, {{"rotation", axis_angle({0, 0, 1}, 90.0)},
                                             {"center", {1, 0, 0}},
                                             {"framed_vector",
                                              {{"L", {2, 0, 0}},
                                               {"E", {1, 0, 0}},
                                               {"F1", {1, 0, 0}},
                                               {"F2", {0, 1, 0}},
                                               {"F3", {0, 0, 1}}}}});
  const json& fv = out.at("framed_vector");
  expect_vec_near(vec3(fv.at("L")), {1, 1, 0}, kTol, "L");
  expect_vec_near(vec3(fv.at("E")), {0, 1, 0}, kTol, "E");
  expect_vec_near(vec3(fv.at("F1")), {0, 1, 0}, kTol, "F1");
  expect_vec_near(vec3(fv.at("F2")), {-1, 0, 0}, kTol, "F2");
  expect_vec_near(vec3(fv.at("F3")), {0, 0, 1}, kTol, "F3");
}

TEST(FramesRotate, LocationAtTheCenterStaysPut) {
  // Essay: the location "would stay the same if the rotation occurred about
  // the head of the location vector".
  Random rng(11);
  for (int n = 0; n < 50; ++n) {
    const Vector3d l = rng.vector(10.0);
    json fv = frame_json(rng.frame());
    fv["L"] = arr(l);
    fv["E"] = arr(rng.vector(5.0));
    const json out =
        answer(FramesOp::rotate, {{"rotation", axis_angle(rng.unit(), rng.uniform(-360, 360))},
                                  {"center", arr(l)},
                                  {"framed_vector", fv}});
    expect_vec_near(vec3(out.at("framed_vector").at("L")), l, 1e-13, "L");
  }
}

TEST(FramesRotate, RandomAxisAngleMatchesRodriguesMatrix) {
  Random rng(20240601);
  for (int n = 0; n < 500; ++n) {
    SCOPED_TRACE(n);
    const Vector3d axis = rng.uniform(0.01, 10.0) * rng.unit();
    const double angle_deg = rng.uniform(-400.0, 400.0);
    const Matrix3d f = rng.frame();
    const Vector3d l = rng.vector(10.0);
    const Vector3d e = rng.vector(10.0);
    const Vector3d c = rng.vector(10.0);
    json fv = frame_json(f);
    fv["L"] = arr(l);
    fv["E"] = arr(e);
    json request{{"rotation", axis_angle(axis, angle_deg)}, {"framed_vector", fv}};
    const bool with_center = n % 2 == 1;
    if (with_center) {
      request["center"] = arr(c);
    }
    const json out = answer(FramesOp::rotate, request);
    const Matrix3d m = rodrigues(axis, to_rad(angle_deg));
    const json& got = out.at("framed_vector");
    const Vector3d want_l = with_center ? Vector3d(c + m * (l - c)) : Vector3d(m * l);
    expect_vec_near(vec3(got.at("L")), want_l, 1e-11, "L");
    expect_vec_near(vec3(got.at("E")), m * e, 1e-11, "E");
    expect_vec_near(vec3(got.at("F1")), m * f.col(0), 1e-12, "F1");
    expect_vec_near(vec3(got.at("F2")), m * f.col(1), 1e-12, "F2");
    expect_vec_near(vec3(got.at("F3")), m * f.col(2), 1e-12, "F3");
  }
}

TEST(FramesRotate, RandomQuaternionInputIsNormalisedAndMatchesItsMatrix) {
  Random rng(7);
  for (int n = 0; n < 500; ++n) {
    SCOPED_TRACE(n);
    const std::array<double, 4> q = rng.quaternion();  // any length, either sign of w
    const Matrix3d f = rng.frame();
    json fv = frame_json(f);
    const Vector3d e = rng.vector(4.0);
    fv["E"] = arr(e);
    const json out =
        answer(FramesOp::rotate, {{"rotation", quaternion_rotation(q)}, {"framed_vector", fv}});
    const Matrix3d m = matrix_of_wxyz(q);
    const json& got = out.at("framed_vector");
    expect_vec_near(vec3(got.at("E")), m * e, 1e-12, "E");
    for (int c = 0; c < 3; ++c) {
      expect_vec_near(vec3(got.at(kAxisNames.at(static_cast<std::size_t>(c)))), m * f.col(c), 1e-12,
                      "frame");
    }
  }
}

}  // namespace
}  // namespace swingspin::cli::frames_test
