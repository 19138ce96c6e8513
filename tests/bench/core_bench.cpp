// Rotating a framed vector, and splitting a rotation into swing and spin:
// swingspin's core next to the obvious Eigen code for the same result, in
// the same binary, on the same inputs. docs/PERFORMANCE.md says what each
// side computes and holds the measured table.
//
// Before its first timed loop every benchmark checks, on all its inputs,
// that the code it times agrees with the other side of the comparison and
// with an independent rotation-matrix reference; a disagreement skips the
// benchmark with an error instead of timing a different computation.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "bench_harness.hpp"
#include "bench_inputs.hpp"
#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::bench {
namespace {

// ---------------------------------------------------------------------------
// 1. Rotate a framed vector: L, E, F1, F2, F3 each turned by S' = R S R^-1.

/// The five vectors of a framed vector as plain Eigen vectors (the
/// Eigen-only side does not use swingspin's types).
struct FiveVectors {
  Eigen::Vector3d L;
  Eigen::Vector3d E;
  Eigen::Vector3d F1;
  Eigen::Vector3d F2;
  Eigen::Vector3d F3;
};

struct RotateCase {
  Rotation r;
  Eigen::Quaterniond q;  // the same rotation
  FramedVector fv;
  FiveVectors v;  // the same five vectors
};

const std::vector<RotateCase>& rotate_cases() {
  static const std::vector<RotateCase> cases = [] {
    std::mt19937_64 rng(kSeed);
    std::vector<RotateCase> out;
    out.reserve(kInputCount);
    for (std::size_t i = 0; i < kInputCount; ++i) {
      const Eigen::Quaterniond q = random_unit_quaternion(rng);
      const Eigen::Matrix3d f = random_frame(rng);
      FramedVector fv;
      fv.L = random_vector(rng, 2.0);
      fv.E = random_vector(rng, 2.0);
      fv.F = {f.col(0), f.col(1), f.col(2)};
      out.push_back({Rotation::from_wxyz(q.w(), q.x(), q.y(), q.z()).value(), q, fv,
                     FiveVectors{fv.L, fv.E, fv.F.F1, fv.F.F2, fv.F.F3}});
    }
    return out;
  }();
  return cases;
}

FiveVectors rotate_eigen_matrix(const Eigen::Quaterniond& q, const FiveVectors& v) {
  const Eigen::Matrix3d m = q.toRotationMatrix();
  return {m * v.L, m * v.E, m * v.F1, m * v.F2, m * v.F3};
}

FiveVectors rotate_eigen_quaternion(const Eigen::Quaterniond& q, const FiveVectors& v) {
  return {q * v.L, q * v.E, q * v.F1, q * v.F2, q * v.F3};
}

double max_difference(const FiveVectors& a, const FiveVectors& b) {
  return std::max({(a.L - b.L).cwiseAbs().maxCoeff(), (a.E - b.E).cwiseAbs().maxCoeff(),
                   (a.F1 - b.F1).cwiseAbs().maxCoeff(), (a.F2 - b.F2).cwiseAbs().maxCoeff(),
                   (a.F3 - b.F3).cwiseAbs().maxCoeff()});
}

/// All three sides against the rotation matrix built here from the
/// quaternion's components (Rodrigues' form, not Eigen's conversion).
bool rotate_sides_agree() {
  static const bool agree = [] {
    for (const RotateCase& c : rotate_cases()) {
      const double w = c.q.w();
      const Eigen::Vector3d u = c.q.vec();
      const Eigen::Matrix3d ux{{0.0, -u.z(), u.y()}, {u.z(), 0.0, -u.x()}, {-u.y(), u.x(), 0.0}};
      const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() + 2.0 * w * ux + 2.0 * ux * ux;
      const FiveVectors reference{m * c.v.L, m * c.v.E, m * c.v.F1, m * c.v.F2, m * c.v.F3};
      const FramedVector s = c.fv.rotated(c.r);
      const FiveVectors swingspin{s.L, s.E, s.F.F1, s.F.F2, s.F.F3};
      if (max_difference(swingspin, reference) > 1e-12 ||
          max_difference(rotate_eigen_matrix(c.q, c.v), reference) > 1e-12 ||
          max_difference(rotate_eigen_quaternion(c.q, c.v), reference) > 1e-12) {
        return false;
      }
    }
    return true;
  }();
  return agree;
}

void bm_rotate_swingspin(benchmark::State& state) {
  time_over_cases(state, rotate_cases(), rotate_sides_agree(),
                  [](const RotateCase& c) { return c.fv.rotated(c.r); });
}

void bm_rotate_eigen_matrix(benchmark::State& state) {
  time_over_cases(state, rotate_cases(), rotate_sides_agree(),
                  [](const RotateCase& c) { return rotate_eigen_matrix(c.q, c.v); });
}

void bm_rotate_eigen_quaternion(benchmark::State& state) {
  time_over_cases(state, rotate_cases(), rotate_sides_agree(),
                  [](const RotateCase& c) { return rotate_eigen_quaternion(c.q, c.v); });
}

BENCHMARK(bm_rotate_swingspin)->Name("rotate_framed_vector/swingspin")->Apply(apply_bench_options);
BENCHMARK(bm_rotate_eigen_matrix)
    ->Name("rotate_framed_vector/eigen_matrix")
    ->Apply(apply_bench_options);
BENCHMARK(bm_rotate_eigen_quaternion)
    ->Name("rotate_framed_vector/eigen_quaternion")
    ->Apply(apply_bench_options);

// ---------------------------------------------------------------------------
// 2. Decompose R relative to an axis a: swing carrying a to b = R a, then a
//    spin about b, R = spin * swing.

struct DecomposeCase {
  Rotation r;
  Eigen::Quaterniond q;  // the same rotation
  Eigen::Vector3d axis;  // not unit: both sides normalise it
};

const std::vector<DecomposeCase>& decompose_cases() {
  static const std::vector<DecomposeCase> cases = [] {
    std::mt19937_64 rng(kSeed + 1);
    std::vector<DecomposeCase> out;
    out.reserve(kInputCount);
    while (out.size() < kInputCount) {
      const Eigen::Quaterniond q = random_unit_quaternion(rng);
      const Eigen::Vector3d axis = random_vector(rng, 2.0);
      const Eigen::Vector3d a = axis.normalized();
      // Keep away from the half-turn swing (R a = -a), where the swing
      // axis is not unique and the two sides may rightly differ.
      if (axis.norm() < 0.1 || (q * a).dot(a) < -0.99) {
        continue;
      }
      out.push_back({Rotation::from_wxyz(q.w(), q.x(), q.y(), q.z()).value(), q, axis});
    }
    return out;
  }();
  return cases;
}

/// The obvious Eigen code: the swing by FromTwoVectors, the spin as what
/// is left of R. No angles.
struct EigenSwingSpin {
  Eigen::Quaterniond swing;
  Eigen::Quaterniond spin;
  Eigen::Vector3d b;
};

EigenSwingSpin decompose_eigen(const Eigen::Quaterniond& q, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d b = q * a;
  const Eigen::Quaterniond swing = Eigen::Quaterniond::FromTwoVectors(a, b);
  const Eigen::Quaterniond spin = q * swing.inverse();
  return {swing, spin, b};
}

/// The same plus the angles swingspin's SwingSpin also reports: the swing
/// angle and axis, and the spin angle signed about b, through AngleAxisd.
struct EigenSwingSpinAngles {
  EigenSwingSpin parts;
  double swing_angle_rad;
  Eigen::Vector3d swing_axis;
  double spin_angle_rad;
};

EigenSwingSpinAngles decompose_eigen_with_angles(const Eigen::Quaterniond& q,
                                                 const Eigen::Vector3d& axis) {
  const EigenSwingSpin parts = decompose_eigen(q, axis);
  const Eigen::AngleAxisd swing(parts.swing);
  const Eigen::AngleAxisd spin(parts.spin);
  const double spin_angle = spin.axis().dot(parts.b) < 0.0 ? -spin.angle() : spin.angle();
  return {parts, swing.angle(), swing.axis(), spin_angle};
}

bool decompose_sides_agree() {
  static const bool agree = [] {
    for (const DecomposeCase& c : decompose_cases()) {
      const auto s = decompose(c.r, c.axis);
      if (!s) {
        return false;
      }
      const EigenSwingSpinAngles e = decompose_eigen_with_angles(c.q, c.axis);
      const Eigen::Vector3d a = c.axis.normalized();
      const Eigen::Vector3d b = c.q.toRotationMatrix() * a;  // reference image of a
      // The swing carries a to b about an axis perpendicular to both, the
      // spin turns about b, and together they give R back.
      const bool swing_ok = (e.parts.swing * a - b).norm() < 1e-12 &&
                            angle_between_rad(s->swing.eigen(), e.parts.swing) < 1e-9;
      const bool spin_ok = angle_between_rad(s->spin.eigen(), e.parts.spin) < 1e-9 &&
                           (e.parts.spin * b - b).norm() < 1e-12;
      const bool product_ok = angle_between_rad(e.parts.spin * e.parts.swing, c.q) < 1e-9 &&
                              angle_between_rad((s->spin * s->swing).eigen(), c.q) < 1e-9;
      const bool angles_ok = std::abs(s->swing_angle_rad - e.swing_angle_rad) < 1e-9 &&
                             std::abs(s->spin_angle_rad - e.spin_angle_rad) < 1e-9;
      if (!(swing_ok && spin_ok && product_ok && angles_ok)) {
        return false;
      }
    }
    return true;
  }();
  return agree;
}

void bm_decompose_swingspin(benchmark::State& state) {
  time_over_cases(state, decompose_cases(), decompose_sides_agree(),
                  [](const DecomposeCase& c) { return decompose(c.r, c.axis); });
}

void bm_decompose_eigen(benchmark::State& state) {
  time_over_cases(state, decompose_cases(), decompose_sides_agree(),
                  [](const DecomposeCase& c) { return decompose_eigen(c.q, c.axis); });
}

void bm_decompose_eigen_with_angles(benchmark::State& state) {
  time_over_cases(state, decompose_cases(), decompose_sides_agree(),
                  [](const DecomposeCase& c) { return decompose_eigen_with_angles(c.q, c.axis); });
}

BENCHMARK(bm_decompose_swingspin)->Name("decompose/swingspin")->Apply(apply_bench_options);
BENCHMARK(bm_decompose_eigen)->Name("decompose/eigen_fromtwovectors")->Apply(apply_bench_options);
BENCHMARK(bm_decompose_eigen_with_angles)
    ->Name("decompose/eigen_fromtwovectors_angles")
    ->Apply(apply_bench_options);

}  // namespace
}  // namespace swingspin::bench
