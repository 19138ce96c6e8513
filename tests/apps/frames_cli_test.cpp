// `swingspin frames` in process (shared/contracts/frames-cli.md), driven
// through frames_line and run_frames with string streams.
//
// Every answer is checked against references computed here, independently
// of the core: rotation matrices from Rodrigues' formula, the matrix of a
// unit quaternion written out by hand, the Hamilton product written out as
// in the essay, and the vector algebra of the ratio
//   beta * alpha^-1 = (alpha . beta + alpha x beta) / |alpha|^2.
// Quaternions are [w, x, y, z] everywhere, as on the wire.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <istream>
#include <numbers>
#include <ostream>
#include <random>
#include <sstream>
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

// apps/ is on the include path (apps/CMakeLists.txt); accept either layout.
#if __has_include("frames_cmd.hpp")
#include "frames_cmd.hpp"
#else
#include "swingspin/frames_cmd.hpp"
#endif

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using nlohmann::json;
using swingspin::cli::FramesOp;
using swingspin::cli::FramesOptions;
using testing::HasSubstr;

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;
const double kRoot2 = std::sqrt(2.0);
constexpr std::array<const char*, 3> kAxisNames = {"F1", "F2", "F3"};

double to_rad(double angle_deg) {
  return angle_deg * kPi / 180.0;
}
double to_deg(double angle_rad) {
  return angle_rad * 180.0 / kPi;
}

// ---------------------------------------------------------------------------
// Independent references

// R = I + sin(theta) K + (1 - cos(theta)) K^2, K the cross-product matrix of
// the unit axis: a right-handed turn through theta.
Matrix3d rodrigues(const Vector3d& axis, double angle_rad) {
  const Vector3d n = axis / axis.norm();
  Matrix3d k;
  k << 0.0, -n.z(), n.y(), n.z(), 0.0, -n.x(), -n.y(), n.x(), 0.0;
  return Matrix3d::Identity() + std::sin(angle_rad) * k + (1.0 - std::cos(angle_rad)) * k * k;
}

// The matrix of S -> q S q^-1 for q = w + x i + y j + z k (normalised here).
Matrix3d matrix_of_wxyz(std::array<double, 4> q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double w = q[0] / n;
  const double x = q[1] / n;
  const double y = q[2] / n;
  const double z = q[3] / n;
  Matrix3d m;
  m << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return m;
}

struct Quat {
  double w;
  Vector3d v;
};

// The essay's product rule: (a1 + v1)(a2 + v2) = a1 a2 - v1.v2 + a1 v2 + a2 v1 + v1 x v2.
Quat hamilton(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.v.dot(b.v), a.w * b.v + b.w * a.v + a.v.cross(b.v)};
}

// The signed angle of a rotation matrix about a unit axis it fixes, from its
// action on a vector perpendicular to the axis.
double angle_about_rad(const Matrix3d& m, const Vector3d& unit_axis) {
  Vector3d p = unit_axis.cross(Vector3d::UnitX());
  if (p.norm() < 0.5) {
    p = unit_axis.cross(Vector3d::UnitY());
  }
  p.normalize();
  const Vector3d mp = m * p;
  return std::atan2(unit_axis.dot(p.cross(mp)), p.dot(mp));
}

double angle_between_rad(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

double sum_squared_residual(const Matrix3d& r, const Matrix3d& from, const Matrix3d& to) {
  return (r * from - to).squaredNorm();
}

// ---------------------------------------------------------------------------
// Seeded random inputs

class Random {
 public:
  explicit Random(unsigned seed) : engine_(seed) {}
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  Vector3d unit() {
    std::normal_distribution<double> g(0.0, 1.0);
    Vector3d v;
    do {
      v = Vector3d(g(engine_), g(engine_), g(engine_));
    } while (v.norm() < 1e-3);
    return v.normalized();
  }
  Vector3d vector(double max_length) { return uniform(0.0, max_length) * unit(); }
  // Three vectors of lengths in [0.3, 3], well away from coplanar, right-handed,
  // generally neither unit nor perpendicular (columns F1, F2, F3).
  Matrix3d frame() {
    Matrix3d f;
    do {
      for (int c = 0; c < 3; ++c) {
        f.col(c) = uniform(0.3, 3.0) * unit();
      }
    } while (std::abs(f.determinant()) < 0.2 * f.col(0).norm() * f.col(1).norm() * f.col(2).norm());
    if (f.determinant() < 0.0) {
      f.col(2) = -f.col(2);
    }
    return f;
  }
  std::array<double, 4> quaternion() {
    std::normal_distribution<double> g(0.0, 1.0);
    const double scale = uniform(0.1, 10.0);
    return {scale * g(engine_), scale * g(engine_), scale * g(engine_), scale * g(engine_)};
  }

 private:
  std::mt19937 engine_;
};

// ---------------------------------------------------------------------------
// JSON in and out

json arr(const Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

json axis_angle(const Vector3d& axis, double angle_deg) {
  return json{{"axis", arr(axis)}, {"angle_deg", angle_deg}};
}

json quaternion_rotation(std::array<double, 4> q) {
  return json{{"quaternion", json::array({q[0], q[1], q[2], q[3]})}};
}

json frame_json(const Matrix3d& f) {
  return json{{"F1", arr(f.col(0))}, {"F2", arr(f.col(1))}, {"F3", arr(f.col(2))}};
}

const json kStandardFrame = json{{"F1", {1, 0, 0}}, {"F2", {0, 1, 0}}, {"F3", {0, 0, 1}}};

Vector3d vec3(const json& j) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() ||
      !j[2].is_number()) {
    ADD_FAILURE() << "not a vector [x, y, z]: " << j.dump();
    return Vector3d::Constant(std::nan(""));
  }
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

std::array<double, 4> wxyz(const json& j) {
  if (!j.is_array() || j.size() != 4) {
    ADD_FAILURE() << "not a quaternion [w, x, y, z]: " << j.dump();
    return {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
  }
  std::array<double, 4> q{};
  for (std::size_t i = 0; i < 4; ++i) {
    if (!j[i].is_number()) {
      ADD_FAILURE() << "not a number in " << j.dump();
      return {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
    }
    q[i] = j[i].get<double>();
  }
  return q;
}

double num(const json& j, std::string_view key) {
  if (!j.is_object() || !j.contains(key) || !j[std::string(key)].is_number()) {
    ADD_FAILURE() << "no number \"" << key << "\" in " << j.dump();
    return std::nan("");
  }
  return j[std::string(key)].get<double>();
}

// Members read without json::value(), whose inlining trips GCC 12's
// -Wnull-dereference. A missing or mistyped member fails the test.
std::string text(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_string()) {
    ADD_FAILURE() << "no string \"" << key << "\" in " << j.dump();
    return "<missing>";
  }
  return j.at(key).get_ref<const std::string&>();
}

// Returns 0 for false, 1 for true, -1 (and a failure) when absent.
int flag(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_boolean()) {
    ADD_FAILURE() << "no boolean \"" << key << "\" in " << j.dump();
    return -1;
  }
  return j.at(key).get_ref<const json::boolean_t&>() ? 1 : 0;
}

long integer(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number_integer()) {
    ADD_FAILURE() << "no integer \"" << key << "\" in " << j.dump();
    return -1;
  }
  return j.at(key).get_ref<const json::number_integer_t&>();
}

// One request through frames_line; the answer must not be an error.
json answer(FramesOp op, const json& request, const FramesOptions& options = {}) {
  bool ok = false;
  json out = swingspin::cli::frames_line(op, request.dump(), options, 1, &ok);
  EXPECT_TRUE(ok) << request.dump() << " -> " << out.dump();
  EXPECT_FALSE(out.contains("error")) << request.dump() << " -> " << out.dump();
  // nlohmann writes NaN and infinities as null: a success must have none.
  EXPECT_EQ(out.dump().find("null"), std::string::npos) << request.dump() << " -> " << out.dump();
  return out;
}

struct RunResult {
  int exit_code;
  std::vector<std::string> lines;
  std::string text;
};

RunResult run(FramesOp op, const std::string& input) {
  std::istringstream in(input);
  std::ostringstream out;
  RunResult r{swingspin::cli::run_frames(op, in, out, {}), {}, out.str()};
  std::istringstream lines(r.text);
  for (std::string line; std::getline(lines, line);) {
    r.lines.push_back(line);
  }
  return r;
}

// ---------------------------------------------------------------------------
// Expectations

void expect_vec_near(const Vector3d& got, const Vector3d& want, double tol, std::string_view what) {
  EXPECT_LE((got - want).norm(), tol)
      << what << ": got [" << got.transpose() << "], want [" << want.transpose() << "]";
}

void expect_matrix_near(const Matrix3d& got, const Matrix3d& want, double tol,
                        std::string_view what) {
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), tol) << what << ":\ngot\n"
                                                     << got << "\nwant\n"
                                                     << want;
}

// Unit, w >= 0, and when w == 0 the first non-zero of x, y, z positive.
void expect_canonical(const json& j, std::string_view what) {
  const std::array<double, 4> q = wxyz(j);
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  EXPECT_NEAR(n, 1.0, 1e-12) << what << " is not unit: " << j.dump();
  EXPECT_GE(q[0], 0.0) << what << " has w < 0: " << j.dump();
  EXPECT_FALSE(std::signbit(q[0])) << what << " has w = -0.0: " << j.dump();
  if (q[0] == 0.0) {
    for (std::size_t i = 1; i < 4; ++i) {
      if (q[i] != 0.0) {
        EXPECT_GT(q[i], 0.0) << what << " breaks the w == 0 tie rule: " << j.dump();
        break;
      }
    }
  }
}

void expect_quaternion_near(const json& j, std::array<double, 4> want, double tol,
                            std::string_view what) {
  const std::array<double, 4> q = wxyz(j);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(q[i], want[i], tol) << what << " component " << i << " of " << j.dump();
  }
}

void expect_unit_and_perpendicular(const Vector3d& axis, const Vector3d& a, const Vector3d& b,
                                   std::string_view what) {
  EXPECT_NEAR(axis.norm(), 1.0, 1e-12) << what;
  EXPECT_NEAR(axis.dot(a.normalized()), 0.0, 1e-9) << what;
  EXPECT_NEAR(axis.dot(b.normalized()), 0.0, 1e-9) << what;
}

// The checks every swing/spin split must pass, for a rotation matrix `m`
// seen by the vector `a` (decompose's "axis", or solve's chosen frame axis).
void expect_swing_then_spin(const json& out, const Matrix3d& m, const Vector3d& a, double tol) {
  const Vector3d a_hat = a.normalized();
  const Vector3d b_hat = (m * a).normalized();
  const json& swing = out.at("swing");
  const json& spin = out.at("spin");
  expect_canonical(swing.at("quaternion"), "swing quaternion");
  expect_canonical(spin.at("quaternion"), "spin quaternion");
  const Matrix3d m_swing = matrix_of_wxyz(wxyz(swing.at("quaternion")));
  const Matrix3d m_spin = matrix_of_wxyz(wxyz(spin.at("quaternion")));

  // rotation = spin * swing: the swing acts first.
  expect_matrix_near(m_spin * m_swing, m, tol, "spin * swing");

  // The swing carries a to R a, through the angle between them, in [0, 180].
  const double swing_deg = num(swing, "angle_deg");
  EXPECT_GE(swing_deg, 0.0);
  EXPECT_LE(swing_deg, 180.0);
  EXPECT_NEAR(swing_deg, to_deg(angle_between_rad(a_hat, b_hat)), 1e-6);
  expect_vec_near(m_swing * a_hat, b_hat, tol, "swing a");
  if (swing.contains("axis")) {
    const Vector3d swing_axis = vec3(swing.at("axis"));
    expect_unit_and_perpendicular(swing_axis, a_hat, b_hat, "swing axis");
    expect_matrix_near(rodrigues(swing_axis, to_rad(swing_deg)), m_swing, tol,
                       "swing quaternion vs its axis and angle");
  } else {
    EXPECT_NEAR(swing_deg, 0.0, 1e-9) << "swing axis omitted for a non-zero swing";
  }

  // The spin turns about R a (normalised), angle in (-180, 180], right-handed.
  const Vector3d spin_axis = vec3(spin.at("axis"));
  expect_vec_near(spin_axis, b_hat, 1e-12, "spin axis");
  const double spin_deg = num(spin, "angle_deg");
  EXPECT_GT(spin_deg, -180.0);
  EXPECT_LE(spin_deg, 180.0);
  expect_matrix_near(rodrigues(spin_axis, to_rad(spin_deg)), m_spin, tol,
                     "spin quaternion vs its axis and angle");
  const double want_spin_deg = to_deg(angle_about_rad(m * m_swing.transpose(), b_hat));
  if (std::abs(std::abs(want_spin_deg) - 180.0) > 1e-6) {
    EXPECT_NEAR(spin_deg, want_spin_deg, 1e-6);
  }
}

// ===========================================================================
// rotate

json cylinder(double length) {
  return json{{"L", {0, 0, 0}},
              {"E", {length, 0, 0}},
              {"F1", {1, 0, 0}},
              {"F2", {0, 1, 0}},
              {"F3", {0, 0, 1}}};
}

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

// ===========================================================================
// ratio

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

// ===========================================================================
// decompose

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

// ===========================================================================
// solve

const json kCycledFrame = json{{"F1", {0, 1, 0}}, {"F2", {0, 0, 1}}, {"F3", {1, 0, 0}}};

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

// ===========================================================================
// Output conventions

json decomposed_rotation(std::array<double, 4> q) {
  return answer(FramesOp::decompose, {{"rotation", quaternion_rotation(q)}, {"axis", {1, 0, 0}}})
      .at("rotation");
}

TEST(FramesConventions, QuaternionInputIsNormalised) {
  expect_quaternion_near(decomposed_rotation({2, 0, 0, 0}), {1, 0, 0, 0}, 0.0, "[2,0,0,0]");
  expect_quaternion_near(decomposed_rotation({0, 0, 0, 5}), {0, 0, 0, 1}, 0.0, "[0,0,0,5]");
  expect_quaternion_near(decomposed_rotation({3, 4, 0, 0}), {0.6, 0.8, 0, 0}, 1e-15, "[3,4,0,0]");
  expect_quaternion_near(decomposed_rotation({1e-200, 0, 1e-200, 0}),
                         {1 / kRoot2, 0, 1 / kRoot2, 0}, 1e-15, "tiny");
  expect_quaternion_near(decomposed_rotation({1e300, 0, 1e300, 0}), {1 / kRoot2, 0, 1 / kRoot2, 0},
                         1e-15, "huge");
  // A non-unit quaternion turns vectors as its unit form does (no scaling).
  const json out = answer(FramesOp::rotate, {{"rotation", quaternion_rotation({2, 0, 0, 0})},
                                             {"framed_vector", cylinder(5.0)}});
  expect_vec_near(vec3(out.at("framed_vector").at("E")), {5, 0, 0}, 0.0, "E");
  expect_vec_near(vec3(out.at("framed_vector").at("F2")), {0, 1, 0}, 0.0, "F2");
}

TEST(FramesConventions, NegativeWInputGivesTheCanonicalOutput) {
  expect_quaternion_near(decomposed_rotation({-0.5, -0.5, -0.5, -0.5}), {0.5, 0.5, 0.5, 0.5}, 1e-15,
                         "-(1+i+j+k)/2");
  expect_quaternion_near(decomposed_rotation({-1, 0, 0, 0}), {1, 0, 0, 0}, 0.0, "-1");
  expect_quaternion_near(decomposed_rotation({-3, 0, 4, 0}), {0.6, 0, -0.8, 0}, 1e-15, "-3 + 4j");
  // And -q turns vectors exactly as q does.
  const json out = answer(FramesOp::rotate, {{"rotation", quaternion_rotation({-1, -1, -1, -1})},
                                             {"framed_vector", kStandardFrame}});
  expect_vec_near(vec3(out.at("framed_vector").at("F1")), {0, 1, 0}, kTol, "F1");
  expect_vec_near(vec3(out.at("framed_vector").at("F2")), {0, 0, 1}, kTol, "F2");
}

TEST(FramesConventions, ZeroWUsesTheFirstNonZeroComponentTieRule) {
  expect_quaternion_near(decomposed_rotation({0, -1, 0, 0}), {0, 1, 0, 0}, 0.0, "-i");
  expect_quaternion_near(decomposed_rotation({0, 0, -3, 4}), {0, 0, 0.6, -0.8}, 1e-15, "-3j+4k");
  expect_quaternion_near(decomposed_rotation({0, 0, 3, -4}), {0, 0, 0.6, -0.8}, 1e-15, "3j-4k");
  expect_quaternion_near(decomposed_rotation({0, 0, 0, -2}), {0, 0, 0, 1}, 0.0, "-2k");
  expect_quaternion_near(decomposed_rotation({0, -1, 1, 0}), {0, 1 / kRoot2, -1 / kRoot2, 0}, 1e-15,
                         "-i+j");
  for (const std::array<double, 4>& q :
       {std::array<double, 4>{0, -1, 0, 0}, {-0.0, 0, -3, 4}, {-0.0, -0.0, -0.0, -2}}) {
    expect_canonical(decomposed_rotation(q), "tie");
  }
}

// Walks every key of an answer: every angle is in degrees under a _deg name.
void expect_angles_named_deg(const json& j, const std::string& path) {
  if (j.is_object()) {
    for (const auto& item : j.items()) {
      const std::string& key = item.key();
      if (key.find("angle") != std::string::npos) {
        EXPECT_THAT(key, testing::EndsWith("_deg")) << path << "." << key;
      }
      EXPECT_EQ(key.find("_rad"), std::string::npos) << path << "." << key;
      expect_angles_named_deg(item.value(), path + "." + key);
    }
  } else if (j.is_array()) {
    for (const json& e : j) {
      expect_angles_named_deg(e, path);
    }
  }
}

TEST(FramesConventions, EveryAngleIsInDegreesUnderADegName) {
  const json ratio = answer(FramesOp::ratio, {{"beta", {0, 1, 0}}, {"alpha", {1, 0, 0}}});
  const json decomposed =
      answer(FramesOp::decompose, {{"rotation", axis_angle({1, 1, 0}, 90.0)}, {"axis", {1, 0, 0}}});
  const json solved = answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", kCycledFrame}});
  for (const json* out : {&ratio, &decomposed, &solved}) {
    expect_angles_named_deg(*out, "");
  }
  EXPECT_NEAR(num(ratio, "angle_deg"), 90.0, 1e-12);
  EXPECT_NEAR(num(solved, "angle_deg"), 120.0, 1e-12);
}

// ===========================================================================
// Bad input

struct ErrorCase {
  const char* name;
  FramesOp op;
  const char* line;
  const char* code;
  const char* mention;  ///< a field name the message must contain ("" for none)
};

const ErrorCase kErrorCases[] = {
    // parse
    {"NotJson", FramesOp::ratio, "beta alpha", "parse", ""},
    {"TruncatedJson", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0)", "parse", ""},
    {"ArrayInsteadOfObject", FramesOp::ratio, "[[0,1,0],[1,0,0]]", "parse", ""},
    {"NumberInsteadOfObject", FramesOp::decompose, "42", "parse", ""},
    {"VectorOfTwoNumbers", FramesOp::ratio, R"({"beta": [0,1], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"VectorOfFourNumbers", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0,0,0]})", "parse",
     "alpha"},
    {"StringInsteadOfNumber", FramesOp::ratio, R"({"beta": [0,"1",0], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"NullInsteadOfNumber", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [null,0,0]})", "parse",
     "alpha"},
    {"BoolInsteadOfNumber", FramesOp::ratio, R"({"beta": [true,1,0], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"ObjectInsteadOfVector", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "axis": {"x": 1}})", "parse", "axis"},
    {"MissingAlpha", FramesOp::ratio, R"({"beta": [0,1,0]})", "parse", "alpha"},
    {"MissingFramedVector", FramesOp::rotate, R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}})",
     "parse", "framed_vector"},
    {"MissingFrameVector", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0]}})",
     "parse", "F3"},
    {"MissingAngle", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0]}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "angle_deg"},
    {"MissingTo", FramesOp::solve, R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "to"},
    {"MissingDecomposeAxis", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}})", "parse", "axis"},
    {"UnknownTopLevelField", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0,0], "gamma": 1})",
     "parse", "gamma"},
    {"UnknownFramedVectorField", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1], "F4": [1,1,1]}})",
     "parse", "F4"},
    {"AngleInRadiansName", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_rad": 1}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "angle_rad"},
    {"QuaternionAndAxisBoth", FramesOp::rotate,
     R"({"rotation": {"quaternion": [1,0,0,0], "axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "quaternion"},
    {"QuaternionOfThreeNumbers", FramesOp::decompose,
     R"({"rotation": {"quaternion": [1,0,0]}, "axis": [1,0,0]})", "parse", "quaternion"},
    {"AngleAsString", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": "90"}, "axis": [1,0,0]})", "parse",
     "angle_deg"},
    {"CenterOfTwoNumbers", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "center": [1,2], "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "center"},
    {"FrameVectorAsString", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": "j", "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "F2"},
    // non_finite
    {"NumberBeyondDoubleInText", FramesOp::ratio, R"({"beta": [1e400,0,0], "alpha": [1,0,0]})",
     "non_finite", ""},
    {"AngleBeyondDoubleInText", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": -1e999}, "axis": [1,0,0]})", "non_finite", ""},
    {"RatioOverflows", FramesOp::ratio, R"({"beta": [1e308,1e308,0], "alpha": [0.5,0,0]})",
     "non_finite", ""},
    {"RotationAboutFarCenterOverflows", FramesOp::rotate,
     R"({"rotation": {"axis": [0,0,1], "angle_deg": 180}, "center": [-1e308,0,0], "framed_vector": {"L": [1e308,0,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "non_finite", ""},
    // zero_length
    {"ZeroQuaternion", FramesOp::rotate,
     R"({"rotation": {"quaternion": [0,0,0,0]}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "quaternion"},
    {"ZeroRotationAxis", FramesOp::rotate,
     R"({"rotation": {"axis": [0,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "axis"},
    {"ZeroAlpha", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [0,0,0]})", "zero_length",
     "alpha"},
    {"ZeroBeta", FramesOp::ratio, R"({"beta": [0,0,0], "alpha": [1,0,0]})", "zero_length", "beta"},
    {"ZeroDecomposeAxis", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "axis": [0,0,0]})", "zero_length", "axis"},
    {"ZeroFrameVectorInSolve", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,0,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "F2"},
    {"ZeroFrameVectorInRotate", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [0,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "F1"},
    // coplanar_frame
    {"CoplanarToFrame", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [1,1,0]}})",
     "coplanar_frame", "to"},
    {"CoplanarFramedVector", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,2,3], "F2": [0,1,0], "F3": [2,3,6]}})",
     "coplanar_frame", ""},
    // reflection
    {"RightHandedToLeftHanded", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,-1]}})",
     "reflection", ""},
    {"SwappedAxesAreAMirrorImage", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [1,0,0], "F3": [0,0,1]}})",
     "reflection", ""},
    {"LeftHandedToRightHanded", FramesOp::solve,
     R"({"from": {"F1": [2,0,0], "F2": [0,0,1], "F3": [0,1,0]}, "to": {"F1": [2,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "reflection", ""},
    // unknown_axis
    {"AxisF4", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": "F4"})",
     "unknown_axis", "F4"},
    {"AxisAsNumber", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": 2})",
     "unknown_axis", "axis"},
    {"AxisLowerCase", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": "f1"})",
     "unknown_axis", "f1"},
};

// gtest names a failing case by this rather than by its bytes.
void PrintTo(const ErrorCase& c, std::ostream* os) {
  *os << c.name << ": " << c.line;
}

class FramesBadInput : public testing::TestWithParam<ErrorCase> {};

TEST_P(FramesBadInput, AnswersAnErrorObjectWithCodeMessageAndLine) {
  const ErrorCase& c = GetParam();
  bool ok = true;
  const json out = swingspin::cli::frames_line(c.op, c.line, {}, 7, &ok);
  EXPECT_FALSE(ok);
  ASSERT_TRUE(out.is_object()) << out.dump();
  EXPECT_EQ(out.size(), 1U) << "an error answer carries only \"error\": " << out.dump();
  ASSERT_TRUE(out.contains("error")) << out.dump();
  const json& e = out.at("error");
  EXPECT_EQ(text(e, "code"), c.code) << out.dump();
  const std::string message = text(e, "message");
  EXPECT_FALSE(message.empty());
  EXPECT_THAT(message, HasSubstr(c.mention));
  EXPECT_EQ(integer(e, "line"), 7);
}

INSTANTIATE_TEST_SUITE_P(Cases, FramesBadInput, testing::ValuesIn(kErrorCases),
                         [](const testing::TestParamInfo<ErrorCase>& param_info) {
                           return std::string(param_info.param.name);
                         });

TEST(FramesBadInput, NearOverflowGivesTheRightAnswerOrNonFiniteButNeverGarbage) {
  // The true results here are finite; double arithmetic may overflow on the
  // way. Either answer is acceptable, an infinity (null) or NaN is not.
  const std::string rotate_line =
      R"({"rotation": {"axis": [0,0,1], "angle_deg": 90}, "framed_vector": {"E": [1e308,1e308,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})";
  bool ok = false;
  const json rotated = swingspin::cli::frames_line(FramesOp::rotate, rotate_line, {}, 1, &ok);
  if (ok) {
    const Vector3d e = vec3(rotated.at("framed_vector").at("E"));
    EXPECT_NEAR(e.x() / 1e308, -1.0, 1e-12);
    EXPECT_NEAR(e.y() / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(e.z(), 0.0, 1e292);
  } else {
    EXPECT_EQ(text(rotated.at("error"), "code"), "non_finite") << rotated.dump();
  }
  const std::string ratio_line = R"({"beta": [1e308,1e308,0], "alpha": [1,0,0]})";
  const json ratio = swingspin::cli::frames_line(FramesOp::ratio, ratio_line, {}, 1, &ok);
  if (ok) {
    const std::array<double, 4> q = wxyz(ratio.at("quaternion"));
    EXPECT_NEAR(q[0] / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(q[3] / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(num(ratio, "tensor") / 1e308, kRoot2, 1e-12);
    EXPECT_NEAR(num(ratio, "angle_deg"), 45.0, 1e-9);
  } else {
    EXPECT_EQ(text(ratio.at("error"), "code"), "non_finite") << ratio.dump();
  }
}

// ===========================================================================
// Streams: one output line per non-blank input line, in order

const std::string kGoodRatio1 = R"({"beta": [0,1,0], "alpha": [1,0,0]})";
const std::string kGoodRatio2 = R"({"beta": [0,2,0], "alpha": [1,0,0]})";
const std::string kBadRatio = R"({"beta": [0,1], "alpha": [1,0,0]})";

json parse_line(const std::string& line) {
  try {
    return json::parse(line);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "output line is not JSON: " << line << " (" << e.what() << ")";
    return json();
  }
}

TEST(FramesStream, GoodBadGoodGivesThreeAnswersInOrderAndExitOne) {
  const RunResult r =
      run(FramesOp::ratio, kGoodRatio1 + "\n" + kBadRatio + "\n" + kGoodRatio2 + "\n");
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  const json first = parse_line(r.lines[0]);
  const json second = parse_line(r.lines[1]);
  const json third = parse_line(r.lines[2]);
  EXPECT_NEAR(num(first, "tensor"), 1.0, kTol);
  ASSERT_TRUE(second.contains("error")) << r.lines[1];
  EXPECT_EQ(text(second.at("error"), "code"), "parse");
  EXPECT_EQ(integer(second.at("error"), "line"), 2);
  EXPECT_NEAR(num(third, "tensor"), 2.0, kTol);
  EXPECT_FALSE(third.contains("error"));
}

TEST(FramesStream, BlankLinesAreSkippedButCountInLineNumbers) {
  const RunResult r = run(FramesOp::ratio, "\n   \n" + kGoodRatio1 + "\n\t\n" + kBadRatio + "\n\n" +
                                               kGoodRatio2 + "\n\n");
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  EXPECT_NEAR(num(parse_line(r.lines[0]), "tensor"), 1.0, kTol);
  EXPECT_EQ(integer(parse_line(r.lines[1]).at("error"), "line"), 5);
  EXPECT_NEAR(num(parse_line(r.lines[2]), "tensor"), 2.0, kTol);
}

TEST(FramesStream, AllGoodLinesExitZero) {
  const RunResult r =
      run(FramesOp::ratio, kGoodRatio1 + "\n" + kGoodRatio2 + "\n" + kGoodRatio1 + "\n");
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  for (const std::string& line : r.lines) {
    EXPECT_FALSE(parse_line(line).contains("error")) << line;
  }
}

TEST(FramesStream, EmptyAndBlankOnlyInputExitZeroWithNoOutput) {
  for (const std::string input : {"", "\n", "  \n\t\n\r\n"}) {
    const RunResult r = run(FramesOp::solve, input);
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_EQ(r.text, "");
  }
}

TEST(FramesStream, OneBadLineAmongManyFailsTheRunButNotTheOthers) {
  std::string input;
  for (int i = 0; i < 20; ++i) {
    input +=
        (i == 13 ? std::string("{\"beta\": [0,0,0], \"alpha\": [1,0,0]}") : kGoodRatio2) + "\n";
  }
  const RunResult r = run(FramesOp::ratio, input);
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 20U);
  for (std::size_t i = 0; i < r.lines.size(); ++i) {
    const json out = parse_line(r.lines[i]);
    if (i == 13) {
      EXPECT_EQ(text(out.at("error"), "code"), "zero_length");
      EXPECT_EQ(integer(out.at("error"), "line"), 14);
    } else {
      EXPECT_NEAR(num(out, "tensor"), 2.0, kTol) << "line " << i + 1;
    }
  }
}

TEST(FramesStream, LastLineWithoutNewlineIsAnswered) {
  const RunResult r = run(FramesOp::ratio, kGoodRatio1 + "\n" + kGoodRatio2);
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 2U);
  EXPECT_NEAR(num(parse_line(r.lines[1]), "tensor"), 2.0, kTol);
  EXPECT_EQ(r.text.back(), '\n');
}

TEST(FramesStream, CrLfLineEndingsAreAccepted) {
  const RunResult r = run(FramesOp::ratio, kGoodRatio1 + "\r\n\r\n" + kGoodRatio2 + "\r\n");
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 2U) << r.text;
  EXPECT_NEAR(num(parse_line(r.lines[1]), "tensor"), 2.0, kTol);
}

TEST(FramesStream, EverySubcommandAnswersEachLineOnOneLine) {
  const std::string rotate_line =
      json{{"rotation", axis_angle({1, 1, 1}, 120.0)}, {"framed_vector", kStandardFrame}}.dump(
          2);  // pretty-printed input would span lines
  const struct {
    FramesOp op;
    std::string good;
  } cases[] = {
      {FramesOp::rotate,
       json{{"rotation", axis_angle({1, 1, 1}, 120.0)}, {"framed_vector", kStandardFrame}}.dump()},
      {FramesOp::ratio, kGoodRatio1},
      {FramesOp::decompose,
       json{{"rotation", axis_angle({1, 1, 0}, 90.0)}, {"axis", {1, 0, 0}}}.dump()},
      {FramesOp::solve, json{{"from", kStandardFrame}, {"to", kCycledFrame}}.dump()},
  };
  for (const auto& c : cases) {
    const RunResult r = run(c.op, c.good + "\n{oops\n" + c.good + "\n");
    EXPECT_EQ(r.exit_code, 1);
    ASSERT_EQ(r.lines.size(), 3U) << r.text;
    EXPECT_FALSE(parse_line(r.lines[0]).contains("error")) << r.lines[0];
    EXPECT_EQ(text(parse_line(r.lines[1]).at("error"), "code"), "parse");
    EXPECT_EQ(r.lines[0], r.lines[2]);
  }
  // JSON lines means one object per line: a pretty-printed object is not one.
  const RunResult pretty = run(FramesOp::rotate, rotate_line + "\n");
  EXPECT_EQ(pretty.exit_code, 1);
}

// An output buffer that records how many complete lines it held at each flush.
class FlushRecorder : public std::stringbuf {
 public:
  [[nodiscard]] std::size_t lines_flushed() const { return lines_flushed_; }

 protected:
  int sync() override {
    const std::string s = str();
    lines_flushed_ = static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
    return 0;
  }

 private:
  std::size_t lines_flushed_ = 0;
};

// An input buffer that hands out one line per refill and records, at each
// refill, how many answers had been flushed by then.
class LineFeeder : public std::streambuf {
 public:
  LineFeeder(std::vector<std::string> lines, const FlushRecorder& out)
      : lines_(std::move(lines)), out_(out) {}
  [[nodiscard]] const std::vector<std::size_t>& flushed_before_line() const {
    return flushed_before_line_;
  }

 protected:
  int_type underflow() override {
    if (next_ == lines_.size()) {
      return traits_type::eof();
    }
    flushed_before_line_.push_back(out_.lines_flushed());
    current_ = lines_[next_++] + "\n";
    setg(current_.data(), current_.data(), current_.data() + current_.size());
    return traits_type::to_int_type(current_[0]);
  }

 private:
  std::vector<std::string> lines_;
  const FlushRecorder& out_;
  std::size_t next_ = 0;
  std::string current_;
  std::vector<std::size_t> flushed_before_line_;
};

TEST(FramesStream, EachAnswerIsFlushedBeforeTheNextLineIsRead) {
  FlushRecorder out_buf;
  LineFeeder in_buf({kGoodRatio1, kBadRatio, kGoodRatio2}, out_buf);
  std::istream in(&in_buf);
  std::ostream out(&out_buf);
  const int rc = swingspin::cli::run_frames(FramesOp::ratio, in, out, {});
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(in_buf.flushed_before_line(), testing::ElementsAre(0U, 1U, 2U));
  EXPECT_EQ(out_buf.lines_flushed(), 3U);
}

}  // namespace
