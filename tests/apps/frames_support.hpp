// What the `swingspin frames` tests share (tests/apps/frames_*_test.cpp):
// references computed independently of the core (rotation matrices from
// Rodrigues' formula, the matrix of a unit quaternion written out by hand,
// the Hamilton product written out as in the essay), a seeded random
// source, the JSON the requests are made of, and the expectations on
// answers. Quaternions are [w, x, y, z] everywhere, as on the wire.
#pragma once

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

#include "frames_cmd.hpp"

namespace swingspin::cli::frames_test {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using nlohmann::json;
using swingspin::cli::FramesOp;
using swingspin::cli::FramesOptions;

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTol = 1e-12;
inline const double kRoot2 = std::sqrt(2.0);
inline constexpr std::array<const char*, 3> kAxisNames = {"F1", "F2", "F3"};

inline double to_rad(double angle_deg) {
  return angle_deg * kPi / 180.0;
}
inline double to_deg(double angle_rad) {
  return angle_rad * 180.0 / kPi;
}

// ---------------------------------------------------------------------------
// Independent references

// R = I + sin(theta) K + (1 - cos(theta)) K^2, K the cross-product matrix of
// the unit axis: a right-handed turn through theta.
inline Matrix3d rodrigues(const Vector3d& axis, double angle_rad) {
  const Vector3d n = axis / axis.norm();
  Matrix3d k;
  k << 0.0, -n.z(), n.y(), n.z(), 0.0, -n.x(), -n.y(), n.x(), 0.0;
  return Matrix3d::Identity() + std::sin(angle_rad) * k + (1.0 - std::cos(angle_rad)) * k * k;
}

// The matrix of S -> q S q^-1 for q = w + x i + y j + z k (normalised here).
inline Matrix3d matrix_of_wxyz(std::array<double, 4> q) {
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
inline Quat hamilton(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.v.dot(b.v), a.w * b.v + b.w * a.v + a.v.cross(b.v)};
}

// The signed angle of a rotation matrix about a unit axis it fixes, from its
// action on a vector perpendicular to the axis.
inline double angle_about_rad(const Matrix3d& m, const Vector3d& unit_axis) {
  Vector3d p = unit_axis.cross(Vector3d::UnitX());
  if (p.norm() < 0.5) {
    p = unit_axis.cross(Vector3d::UnitY());
  }
  p.normalize();
  const Vector3d mp = m * p;
  return std::atan2(unit_axis.dot(p.cross(mp)), p.dot(mp));
}

inline double angle_between_rad(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

inline double sum_squared_residual(const Matrix3d& r, const Matrix3d& from, const Matrix3d& to) {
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

inline json arr(const Vector3d& v) {
  return json::array({v.x(), v.y(), v.z()});
}

inline json axis_angle(const Vector3d& axis, double angle_deg) {
  return json{{"axis", arr(axis)}, {"angle_deg", angle_deg}};
}

inline json quaternion_rotation(std::array<double, 4> q) {
  return json{{"quaternion", json::array({q[0], q[1], q[2], q[3]})}};
}

inline json frame_json(const Matrix3d& f) {
  return json{{"F1", arr(f.col(0))}, {"F2", arr(f.col(1))}, {"F3", arr(f.col(2))}};
}

inline const json kStandardFrame = json{{"F1", {1, 0, 0}}, {"F2", {0, 1, 0}}, {"F3", {0, 0, 1}}};

inline Vector3d vec3(const json& j) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() ||
      !j[2].is_number()) {
    ADD_FAILURE() << "not a vector [x, y, z]: " << j.dump();
    return Vector3d::Constant(std::nan(""));
  }
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

inline std::array<double, 4> wxyz(const json& j) {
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

inline double num(const json& j, std::string_view key) {
  if (!j.is_object() || !j.contains(key) || !j[std::string(key)].is_number()) {
    ADD_FAILURE() << "no number \"" << key << "\" in " << j.dump();
    return std::nan("");
  }
  return j[std::string(key)].get<double>();
}

// Members read without json::value(), whose inlining trips GCC 12's
// -Wnull-dereference. A missing or mistyped member fails the test.
inline std::string text(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_string()) {
    ADD_FAILURE() << "no string \"" << key << "\" in " << j.dump();
    return "<missing>";
  }
  return j.at(key).get_ref<const std::string&>();
}

// Returns 0 for false, 1 for true, -1 (and a failure) when absent.
inline int flag(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_boolean()) {
    ADD_FAILURE() << "no boolean \"" << key << "\" in " << j.dump();
    return -1;
  }
  return j.at(key).get_ref<const json::boolean_t&>() ? 1 : 0;
}

inline long integer(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j.at(key).is_number_integer()) {
    ADD_FAILURE() << "no integer \"" << key << "\" in " << j.dump();
    return -1;
  }
  return j.at(key).get_ref<const json::number_integer_t&>();
}

// One request through frames_line; the answer must not be an error.
inline json answer(FramesOp op, const json& request, const FramesOptions& options = {}) {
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

inline RunResult run(FramesOp op, const std::string& input) {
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

inline void expect_vec_near(const Vector3d& got, const Vector3d& want, double tol,
                            std::string_view what) {
  EXPECT_LE((got - want).norm(), tol)
      << what << ": got [" << got.transpose() << "], want [" << want.transpose() << "]";
}

inline void expect_matrix_near(const Matrix3d& got, const Matrix3d& want, double tol,
                               std::string_view what) {
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), tol) << what << ":\ngot\n"
                                                     << got << "\nwant\n"
                                                     << want;
}

// Unit, w >= 0, and when w == 0 the first non-zero of x, y, z positive.
inline void expect_canonical(const json& j, std::string_view what) {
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

inline void expect_quaternion_near(const json& j, std::array<double, 4> want, double tol,
                                   std::string_view what) {
  const std::array<double, 4> q = wxyz(j);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(q[i], want[i], tol) << what << " component " << i << " of " << j.dump();
  }
}

inline void expect_unit_and_perpendicular(const Vector3d& axis, const Vector3d& a,
                                          const Vector3d& b, std::string_view what) {
  EXPECT_NEAR(axis.norm(), 1.0, 1e-12) << what;
  EXPECT_NEAR(axis.dot(a.normalized()), 0.0, 1e-9) << what;
  EXPECT_NEAR(axis.dot(b.normalized()), 0.0, 1e-9) << what;
}

// The checks every swing/spin split must pass, for a rotation matrix `m`
// seen by the vector `a` (decompose's "axis", or solve's chosen frame axis).
inline void expect_swing_then_spin(const json& out, const Matrix3d& m, const Vector3d& a,
                                   double tol) {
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

/// A cylinder of `length` along F1 at the origin (the essay's peg).
inline json cylinder(double length) {
  return json{{"L", {0, 0, 0}},
              {"E", {length, 0, 0}},
              {"F1", {1, 0, 0}},
              {"F2", {0, 1, 0}},
              {"F3", {0, 0, 1}}};
}

/// The standard frame with its axes cycled: F1 -> Y, F2 -> Z, F3 -> X.
inline const json kCycledFrame = json{{"F1", {0, 1, 0}}, {"F2", {0, 0, 1}}, {"F3", {1, 0, 0}}};

}  // namespace swingspin::cli::frames_test
