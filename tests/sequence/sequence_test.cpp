// Sequence scripts: the teacher's example files checked against rotation
// matrices built from cosines and sines (tests/support, never from the code
// under test), the relative steps, modes, waits and labels, and every error with
// its code, line and quoted word.
//
// Reference conventions (ISB, right arm): thorax X forward, Y up, Z right;
// the arm (shoulder to elbow) is -Y of the humerus; rot_x/rot_y/rot_z are
// right-handed rotations about the thorax axes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "support/rotation_reference.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::sequence {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kTol = 1e-9;

double rad(double deg) {
  return deg * std::numbers::pi / 180.0;
}

// The reference rotations of tests/support, in degrees.
Matrix3d rot_x(double deg) {
  return ref::rot_x(rad(deg));
}

Matrix3d rot_y(double deg) {
  return ref::rot_y(rad(deg));
}

Matrix3d rot_z(double deg) {
  return ref::rot_z(rad(deg));
}

/// Rodrigues' matrix about any non-zero axis.
Matrix3d rodrigues(const Vector3d& axis, double deg) {
  return ref::rodrigues(axis.normalized(), rad(deg));
}

// The smallest rotation matrix carrying direction a to direction b (not
// antiparallel): about a x b through the angle between them.
Matrix3d swing_matrix(const Vector3d& a, const Vector3d& b) {
  const Vector3d axis = a.cross(b);
  const double angle_deg =
      std::atan2(std::sqrt(axis.dot(axis)), a.dot(b)) * 180.0 / std::numbers::pi;
  if (angle_deg < 1e-12) {
    return Matrix3d::Identity();
  }
  return rodrigues(axis, angle_deg);
}

const Vector3d kDown(0.0, -1.0, 0.0);  // the arm hanging
const Vector3d kUp(0.0, 1.0, 0.0);     // humerus long axis Y, hanging

Vector3d arm_direction(const Matrix3d& m) {
  return m * kDown;
}

double max_abs_diff(const Matrix3d& a, const Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

void expect_rotation(const Rotation& r, const Matrix3d& expected, double tol = kTol) {
  EXPECT_LE(max_abs_diff(r.matrix(), expected), tol) << "got\n"
                                                     << r.matrix() << "\nexpected\n"
                                                     << expected;
}

// The rotation from one thorax pose to the next (new = rel * old) has its
// axis perpendicular to the old long axis: the move adds no spin.
void expect_pure_swing(const Matrix3d& before, const Matrix3d& after) {
  const Matrix3d rel = after * before.transpose();
  const Vector3d axis_sin(rel(2, 1) - rel(1, 2), rel(0, 2) - rel(2, 0), rel(1, 0) - rel(0, 1));
  const Vector3d long_axis = before * kUp;
  EXPECT_NEAR(axis_sin.dot(long_axis), 0.0, 1e-9);
}

std::vector<Step> moves_of(const Sequence& s) {
  std::vector<Step> out;
  for (const Step& step : s.steps) {
    if (step.kind == StepKind::move) {
      out.push_back(step);
    }
  }
  return out;
}

Sequence load_example(const std::string& file, const Rotation& start = Rotation::identity()) {
  auto s = load_sequence_file(std::string(SWINGSPIN_SEQUENCES_DIR) + "/" + file, start);
  if (!s) {
    ADD_FAILURE() << s.error().message;
    return {};
  }
  return *s;
}

Sequence parse_ok(const std::string& text, const Rotation& start = Rotation::identity()) {
  auto s = parse_sequence(text, "test.seq", start);
  if (!s) {
    ADD_FAILURE() << s.error().message;
    return {};
  }
  return *s;
}

Rotation rotation_of(const Matrix3d& m) {
  auto r = Rotation::from_matrix(m);
  EXPECT_TRUE(r.has_value());
  return r ? *r : Rotation::identity();
}

// ---------------------------------------------------------------- examples

TEST(ExampleSequences, CodmanThreeSwingsLeaveTheArmDownAndTurned90DegExternally) {
  const Sequence s = load_example("codman.seq");
  EXPECT_EQ(s.name, "Codman's paradox");
  const std::vector<Step> m = moves_of(s);
  ASSERT_EQ(m.size(), 4U);

  const Matrix3d flexed = rot_z(90);              // arm from down to forwards
  const Matrix3d abducted = rot_y(-90) * flexed;  // forwards to the side
  const Matrix3d lowered = rot_x(90) * abducted;  // the side back down
  expect_rotation(m[0].target, Matrix3d::Identity());
  expect_rotation(m[1].target, flexed);
  expect_rotation(m[2].target, abducted);
  expect_rotation(m[3].target, lowered);

  EXPECT_LE((arm_direction(flexed) - Vector3d::UnitX()).norm(), kTol);
  EXPECT_LE((arm_direction(abducted) - Vector3d::UnitZ()).norm(), kTol);
  EXPECT_LE((arm_direction(lowered) - kDown).norm(), kTol);
  // The paradox: back down, yet 90 deg about the long axis from home.
  expect_rotation(m[3].target, rot_y(-90));
  // In ISB terms: elevation 0 (singular: plane 0, the turn all in axial),
  // axial -90 deg, an external rotation.
  const IsbAngles isb = isb_from_rotation(m[3].target);
  EXPECT_NEAR(isb.elevation_rad, 0.0, 1e-9);
  EXPECT_TRUE(isb.singular);
  EXPECT_NEAR(isb.plane_rad, 0.0, 1e-12);
  EXPECT_NEAR(isb.axial_rad, rad(-90), 1e-9);

  for (std::size_t i = 1; i < m.size(); ++i) {
    expect_pure_swing(m[i - 1].target.matrix(), m[i].target.matrix());
    EXPECT_EQ(m[i].mode, PlanMode::swing_then_spin);
  }
  EXPECT_EQ(m[1].label, "90 deg forward flexion");
  EXPECT_EQ(m[2].label, "90 deg horizontal abduction");
}

// The signed solid angle of the spherical polygon v0..vn (closed, v0 = vn)
// seen from `centre`, as a fan of triangles (A. Van Oosterom, J.
// Strackee, IEEE Trans. Biomed. Eng. 30(2), 1983): positive when the
// polygon runs anticlockwise seen from outside along `centre`.
double signed_solid_angle(const Vector3d& centre, const std::vector<Vector3d>& polygon) {
  double total = 0.0;
  const Vector3d c = centre.normalized();
  for (std::size_t i = 0; i + 1 < polygon.size(); ++i) {
    const Vector3d a = polygon[i].normalized();
    const Vector3d b = polygon[i + 1].normalized();
    total += 2.0 * std::atan2(c.dot(a.cross(b)), 1.0 + c.dot(a) + a.dot(b) + b.dot(c));
  }
  return total;
}

TEST(ExampleSequences, CircumductionSweepsAConeAndLeavesAConjunctRotationEqualToItsArea) {
  const Sequence s = load_example("circumduction.seq");
  const std::vector<Step> m = moves_of(s);
  // home, the bottom of the circle, 8 steps round, lowered, home.
  ASSERT_EQ(m.size(), 12U);

  // The circle: 30 deg from the forward axis, starting at the bottom and
  // going out to the right side first, in 45 deg steps.
  std::vector<Vector3d> circle;
  for (int k = 0; k <= 8; ++k) {
    const double t = rad(45.0 * k);
    circle.emplace_back(std::cos(rad(30)), -std::sin(rad(30)) * std::cos(t),
                        std::sin(rad(30)) * std::sin(t));
  }
  Matrix3d pose = Matrix3d::Identity();
  for (std::size_t k = 0; k < circle.size(); ++k) {
    const Matrix3d next = swing_matrix(arm_direction(pose), circle[k].normalized()) * pose;
    expect_rotation(m[k + 1].target, next, 1e-7);
    const Vector3d arm = arm_direction(m[k + 1].target.matrix());
    EXPECT_NEAR(std::acos(arm.dot(Vector3d::UnitX())), rad(30), 1e-7) << "cone point " << k;
    expect_pure_swing(m[k].target.matrix(), m[k + 1].target.matrix());
    pose = next;
  }
  // Lowered to the side: only a rotation about the long axis remains, by
  // the area the circuit enclosed (conjunct about +Y = -signed area seen
  // along the arm's outward direction).
  const double area = signed_solid_angle(Vector3d::UnitX(), circle);
  const double conjunct_deg = -area * 180.0 / std::numbers::pi;
  EXPECT_NEAR(conjunct_deg, 44.3, 0.05);  // the number the file's comment states
  expect_rotation(m[10].target, rot_y(conjunct_deg), 1e-7);
  expect_pure_swing(m[9].target.matrix(), m[10].target.matrix());
  expect_rotation(m[11].target, Matrix3d::Identity());
}

TEST(ExampleSequences, PureSpinTurns60DegAndBackWithTheLongAxisFixed) {
  const Sequence s = load_example("pure_spin.seq");
  const std::vector<Step> m = moves_of(s);
  ASSERT_EQ(m.size(), 5U);
  expect_rotation(m[0].target, Matrix3d::Identity());
  expect_rotation(m[1].target, rot_x(-90));  // abduction: the arm to the side
  expect_rotation(m[2].target, rot_x(-90) * rot_y(60));
  expect_rotation(m[3].target, rot_x(-90));
  expect_rotation(m[4].target, Matrix3d::Identity());
  for (std::size_t i = 1; i <= 3; ++i) {
    EXPECT_LE((arm_direction(m[i].target.matrix()) - Vector3d::UnitZ()).norm(), kTol);
  }
  const IsbAngles isb = isb_from_rotation(m[2].target);
  EXPECT_NEAR(isb.plane_rad, 0.0, 1e-9);
  EXPECT_NEAR(isb.elevation_rad, rad(90), 1e-9);
  EXPECT_NEAR(isb.axial_rad, rad(60), 1e-9);  // internal
}

// Forward flexion (the simulated rig's `--motion flexion`): one pure swing
// about thorax Z to the horizontal and back, the arm pointing forwards in
// between, ISB plane 90 and elevation 90.
TEST(ExampleSequences, FlexionSwingsTheArmForwardsToTheHorizontalAndBack) {
  const Sequence s = load_example("flexion.seq");
  EXPECT_EQ(s.name, "Forward flexion");
  const std::vector<Step> m = moves_of(s);
  ASSERT_EQ(m.size(), 3U);
  expect_rotation(m[0].target, Matrix3d::Identity());
  expect_rotation(m[1].target, rot_z(90));
  expect_rotation(m[2].target, Matrix3d::Identity());
  EXPECT_LE((arm_direction(m[1].target.matrix()) - Vector3d::UnitX()).norm(), kTol);
  expect_pure_swing(m[0].target.matrix(), m[1].target.matrix());
  expect_pure_swing(m[1].target.matrix(), m[2].target.matrix());
  const IsbAngles isb = isb_from_rotation(m[1].target);
  EXPECT_NEAR(isb.plane_rad, rad(90), 1e-9);
  EXPECT_NEAR(isb.elevation_rad, rad(90), 1e-9);
  double waited = 0.0;
  for (const Step& step : s.steps) {
    waited += step.kind == StepKind::wait ? step.wait_s : 0.0;
  }
  EXPECT_DOUBLE_EQ(waited, 3.0);
}

TEST(ExampleSequences, DiadochalTwoSwingsEqualOneSwingAndA45DegConjunctRotation) {
  const Sequence s = load_example("diadochal.seq");
  const std::vector<Step> m = moves_of(s);
  ASSERT_EQ(m.size(), 7U);
  const Matrix3d two_swings = rot_y(-45) * rot_z(90);
  expect_rotation(m[2].target, two_swings);
  const Vector3d out45 = Vector3d(1.0, 0.0, 1.0).normalized();
  EXPECT_LE((arm_direction(two_swings) - out45).norm(), kTol);
  // Lowered by one swing: 45 deg external rotation remains.
  expect_rotation(m[3].target, rot_y(-45));
  expect_pure_swing(two_swings, m[3].target.matrix());
  // One swing from hanging to the same direction: the two poses differ by
  // 45 deg about the long axis (in humerus coordinates, on the right).
  const Matrix3d one_swing = swing_matrix(kDown, out45);
  expect_rotation(m[5].target, one_swing);
  EXPECT_LE(max_abs_diff(one_swing.transpose() * two_swings, rot_y(-45)), kTol);
}

TEST(ExampleSequences, TwoPathsReachTheSamePoseFourWays) {
  const Sequence s = load_example("two_paths.seq");
  const std::vector<Step> m = moves_of(s);
  ASSERT_EQ(m.size(), 11U);  // four paths, each followed by home, after a first home
  const Matrix3d pose = rot_y(90) * rot_x(-90);  // abduct, then adduct horizontally
  EXPECT_LE((arm_direction(pose) - Vector3d::UnitX()).norm(), kTol);
  // (a) two swings, (b) a swing and a spin, (c) isb, (d) quaternion.
  for (const std::size_t i : {2U, 5U, 7U, 9U}) {
    expect_rotation(m[i].target, pose);
  }
  expect_rotation(m[1].target, rot_x(-90));
  expect_rotation(m[4].target, rot_z(90));  // one swing forwards: 90 deg external of (a)
  EXPECT_LE(max_abs_diff(rot_z(90).transpose() * pose, rot_y(90)), kTol);
  EXPECT_TRUE(m[7].target.is_near(m[2].target, 1e-12));
  EXPECT_TRUE(m[9].target.is_near(m[2].target, 1e-12));
  EXPECT_EQ(m[2].mode, PlanMode::swing_then_spin);
  EXPECT_EQ(m[7].mode, PlanMode::direct);
  EXPECT_EQ(m[8].mode, PlanMode::swing_then_spin);
  EXPECT_EQ(m[9].mode, PlanMode::joint);
}

TEST(ExampleSequences, EveryExampleHasANameADescriptionLabelledMovesAndStartsAtHome) {
  const Rotation elsewhere = rotation_of(rot_y(30) * rot_x(-50) * rot_y(20));
  for (const char* file : {"codman.seq", "circumduction.seq", "pure_spin.seq", "diadochal.seq",
                           "two_paths.seq", "flexion.seq"}) {
    SCOPED_TRACE(file);
    const Sequence s = load_example(file);
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.description.empty());
    const std::vector<Step> m = moves_of(s);
    ASSERT_FALSE(m.empty());
    EXPECT_EQ(m.front().text, "home");
    for (const Step& step : m) {
      EXPECT_FALSE(step.label.empty()) << "line " << step.line << ": " << step.text;
    }
    // Starting from home first, the targets do not depend on where the rig was.
    const Sequence t = load_example(file, elsewhere);
    ASSERT_EQ(t.steps.size(), s.steps.size());
    for (std::size_t i = 0; i < s.steps.size(); ++i) {
      if (s.steps[i].kind == StepKind::move) {
        EXPECT_TRUE(t.steps[i].target.is_near(s.steps[i].target, 1e-12)) << "step " << i;
      }
    }
  }
}

// ------------------------------------------------------------ the format

TEST(SequenceParse, IsbTargetIsTheYXYProductWithElevationRaisingTheArm) {
  const Sequence s = parse_ok("isb 30 40 10\n");
  ASSERT_EQ(s.steps.size(), 1U);
  expect_rotation(s.steps[0].target, rot_y(30) * rot_x(-40) * rot_y(10));
  const Vector3d arm = arm_direction(s.steps[0].target.matrix());
  EXPECT_NEAR(arm.y(), -std::cos(rad(40)), 1e-12);  // raised 40 deg from hanging
  expect_rotation(parse_ok("isb 90 90 0").steps[0].target, rot_y(90) * rot_x(-90));
}

TEST(SequenceParse, QuaternionIsNormalisedAndWFirst) {
  expect_rotation(parse_ok("quaternion 2 0 0 0").steps[0].target, Matrix3d::Identity());
  expect_rotation(parse_ok("quaternion 0 0 0 3").steps[0].target, rot_z(180));
  expect_rotation(parse_ok("quaternion 1 1 0 0").steps[0].target, rot_x(90));
}

TEST(SequenceParse, HomeIsTheIdentityWhateverCameBefore) {
  const Sequence s = parse_ok("isb 10 20 30\nhome\n");
  expect_rotation(s.steps[1].target, Matrix3d::Identity());
}

TEST(SequenceParse, RelativeStepsBeforeAnyAbsoluteOneAreRelativeToTheStart) {
  const Matrix3d start = rot_y(30) * rot_x(-40) * rot_y(10);
  const Sequence s = parse_ok("rotate 0 1 0 30\n", rotation_of(start));
  expect_rotation(s.steps[0].target, rot_y(30) * start);
}

TEST(SequenceParse, RotateTurnsAboutAThoraxAxisAppliedOnTheLeft) {
  const Matrix3d start = rot_z(20) * rot_x(35);
  const Sequence s = parse_ok("rotate 1 2 2 50\nrotate 0 0 -5 -30\n", rotation_of(start));
  const Matrix3d first = rodrigues(Vector3d(1, 2, 2), 50) * start;
  expect_rotation(s.steps[0].target, first);
  expect_rotation(s.steps[1].target, rot_z(30) * first);
}

TEST(SequenceParse, SpinTurnsAboutTheCurrentLongAxisAndLeavesItFixed) {
  const Matrix3d start = rot_y(40) * rot_x(-70) * rot_y(-15);
  const Sequence s = parse_ok("spin 25\nspin -180\n", rotation_of(start));
  expect_rotation(s.steps[0].target, start * rot_y(25));
  expect_rotation(s.steps[1].target, start * rot_y(25) * rot_y(-180));
  EXPECT_LE((s.steps[1].target.matrix() * kUp - start * kUp).norm(), kTol);
}

TEST(SequenceParse, PointSwingsTheArmToTheDirectionWithoutSpin) {
  const Matrix3d start = rot_y(-20) * rot_x(-60) * rot_y(45);
  const Vector3d d(0.3, 0.2, -0.9);
  const Sequence s = parse_ok("point 0.3 0.2 -0.9\n", rotation_of(start));
  const Matrix3d expected = swing_matrix(arm_direction(start), d.normalized()) * start;
  expect_rotation(s.steps[0].target, expected);
  EXPECT_LE((arm_direction(s.steps[0].target.matrix()) - d.normalized()).norm(), kTol);
  expect_pure_swing(start, s.steps[0].target.matrix());
  // Pointing where the arm already points changes nothing.
  const Sequence same = parse_ok("point 1 0 0\npoint 2 0 0\n", rotation_of(rot_z(90)));
  expect_rotation(same.steps[1].target, rot_z(90));
}

std::string swing_line(const Vector3d& axis, double angle_deg) {
  std::array<char, 160> buf{};
  std::snprintf(buf.data(), buf.size(), "swing %.17g %.17g %.17g %.17g\n", axis.x(), axis.y(),
                axis.z(), angle_deg);
  return buf.data();
}

TEST(SequenceParse, SwingTurnsAboutAnAxisPerpendicularToTheLongAxis) {
  const Matrix3d start = rot_x(-90);  // arm to the side, long axis along -Z
  const Sequence s = parse_ok("swing 0 1 0 40\nswing 0 -2 0 40\n", rotation_of(start));
  expect_rotation(s.steps[0].target, rot_y(40) * start);
  expect_rotation(s.steps[1].target, start);
}

TEST(SequenceParse, SwingAxisWithin1e6RadOfPerpendicularIsAcceptedBeyondIsNot) {
  const Matrix3d start = rot_y(40) * rot_x(-70) * rot_y(15);
  const Vector3d y = start * kUp;
  const Vector3d perp = y.cross(Vector3d(0.3, 0.5, 0.8)).normalized();
  // Tilted towards the long axis by about 0.9e-6 rad and 1.1e-6 rad.
  const Vector3d inside = (perp + 0.9e-6 * y).normalized();
  const Vector3d outside = (perp + 1.1e-6 * y).normalized();
  const Sequence s = parse_ok(swing_line(inside, 30), rotation_of(start));
  expect_rotation(s.steps[0].target, rodrigues(inside, 30) * start);
  auto bad = parse_sequence(swing_line(outside, 30), "test.seq", rotation_of(start));
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, ErrorCode::out_of_range);
}

TEST(SequenceParse, ChainOfRelativeStepsComposesStepByStep) {
  const Sequence s = parse_ok(
      "isb 0 90 0\n"       // arm to the side
      "swing 0 1 0 90\n"   // horizontal adduction to the front
      "spin -30\n"         // external rotation
      "rotate 0 0 1 20\n"  // thorax Z: raise the arm further
      "point 0 -1 1\n");   // down and to the side, 45 deg
  std::vector<Matrix3d> expected;
  expected.push_back(rot_x(-90));
  expected.push_back(rot_y(90) * expected.back());
  expected.push_back(expected.back() * rot_y(-30));
  expected.push_back(rot_z(20) * expected.back());
  expected.push_back(swing_matrix(arm_direction(expected.back()), Vector3d(0, -1, 1).normalized()) *
                     expected.back());
  ASSERT_EQ(s.steps.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE(i);
    expect_rotation(s.steps[i].target, expected[i]);
  }
}

std::string format_line(const char* keyword, const std::vector<double>& values) {
  std::string line = keyword;
  for (const double v : values) {
    std::array<char, 40> buf{};
    std::snprintf(buf.data(), buf.size(), " %.17g", v);
    line += buf.data();
  }
  return line + "\n";
}

TEST(SequenceParse, SeededRandomRelativeChainsMatchMatrixProducts) {
  std::mt19937 rng(20240603U);
  std::uniform_real_distribution<double> angle_deg(-180.0, 180.0);
  std::normal_distribution<double> component(0.0, 1.0);
  const auto random_vector = [&] {
    return Vector3d(component(rng), component(rng), component(rng));
  };
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE(trial);
    const Matrix3d start = rodrigues(random_vector(), angle_deg(rng));
    std::string text;
    std::vector<Matrix3d> expected;
    Matrix3d pose = start;
    for (int k = 0; k < 10; ++k) {
      const int kind = static_cast<int>(rng() % 4U);
      const double a = angle_deg(rng);
      if (kind == 0) {
        const Vector3d axis = random_vector();
        text += format_line("rotate", {axis.x(), axis.y(), axis.z(), a});
        pose = rodrigues(axis, a) * pose;
      } else if (kind == 1) {
        text += format_line("spin", {a});
        pose = pose * rot_y(a);
      } else if (kind == 2) {
        const Vector3d axis = (pose * kUp).cross(random_vector()).normalized();
        text += format_line("swing", {axis.x(), axis.y(), axis.z(), a});
        pose = rodrigues(axis, a) * pose;
      } else {
        Vector3d d = random_vector();
        while (d.normalized().dot(arm_direction(pose)) < -0.999) {
          d = random_vector();
        }
        text += format_line("point", {d.x(), d.y(), d.z()});
        pose = swing_matrix(arm_direction(pose), d.normalized()) * pose;
      }
      expected.push_back(pose);
    }
    const Sequence s = parse_ok(text, rotation_of(start));
    ASSERT_EQ(s.steps.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      expect_rotation(s.steps[i].target, expected[i], 1e-9);
    }
  }
}

TEST(SequenceParse, AnglesOfExactly180DegAreAccepted) {
  const Sequence s = parse_ok("swing 0 0 1 180\nspin -180\nrotate 1 0 0 180\n");
  expect_rotation(s.steps[0].target, rot_z(180));
  expect_rotation(s.steps[1].target, rot_z(180) * rot_y(-180));
  expect_rotation(s.steps[2].target, rot_x(180) * rot_z(180) * rot_y(-180));
}

TEST(SequenceParse, ModeLinesApplyToTheMovesAfterThem) {
  const Sequence s = parse_ok(
      "home\n"
      "mode direct\n"
      "spin 10\n"
      "wait 1\n"
      "spin 10\n"
      "mode joint\n"
      "spin 10\n"
      "mode swing_then_spin\n"
      "spin 10\n");
  ASSERT_EQ(s.steps.size(), 6U);
  EXPECT_EQ(s.steps[0].mode, PlanMode::swing_then_spin);  // the default
  EXPECT_EQ(s.steps[1].mode, PlanMode::direct);
  EXPECT_EQ(s.steps[2].mode, PlanMode::direct);
  EXPECT_EQ(s.steps[3].mode, PlanMode::direct);
  EXPECT_EQ(s.steps[4].mode, PlanMode::joint);
  EXPECT_EQ(s.steps[5].mode, PlanMode::swing_then_spin);
}

TEST(SequenceParse, WaitsHoldThePreviousTargetOrTheStart) {
  const Matrix3d start = rot_z(33);
  const Sequence s =
      parse_ok("wait 0.5\nisb 0 90 0\nwait 2\nwait 0\nspin 45\nwait 1.25\n", rotation_of(start));
  ASSERT_EQ(s.steps.size(), 6U);
  EXPECT_EQ(s.steps[0].kind, StepKind::wait);
  EXPECT_DOUBLE_EQ(s.steps[0].wait_s, 0.5);
  expect_rotation(s.steps[0].target, start);
  EXPECT_EQ(s.steps[1].kind, StepKind::move);
  EXPECT_DOUBLE_EQ(s.steps[1].wait_s, 0.0);
  expect_rotation(s.steps[2].target, rot_x(-90));
  EXPECT_DOUBLE_EQ(s.steps[2].wait_s, 2.0);
  expect_rotation(s.steps[3].target, rot_x(-90));
  EXPECT_DOUBLE_EQ(s.steps[3].wait_s, 0.0);
  expect_rotation(s.steps[5].target, rot_x(-90) * rot_y(45));
  EXPECT_DOUBLE_EQ(s.steps[5].wait_s, 1.25);
  // A wait changes nothing for the relative step after it.
  expect_rotation(s.steps[4].target, rot_x(-90) * rot_y(45));
}

TEST(SequenceParse, LabelsAttachToTheNextStepOnly) {
  const Sequence s = parse_ok(
      "label  90 deg forward flexion  \n"
      "mode direct\n"
      "swing 0 0 1 90\n"
      "spin 10\n"
      "label hold still\n"
      "wait 1\n");
  ASSERT_EQ(s.steps.size(), 3U);
  EXPECT_EQ(s.steps[0].label, "90 deg forward flexion");
  EXPECT_EQ(s.steps[0].line, 3U);
  EXPECT_EQ(s.steps[1].label, "");
  EXPECT_EQ(s.steps[2].label, "hold still");
  EXPECT_EQ(s.steps[2].kind, StepKind::wait);
}

TEST(SequenceParse, HeaderLinesSetNameAndDescription) {
  const Sequence s = parse_ok(
      "name  My lesson \n"
      "description First line.\n"
      "home\n"
      "description Second line.\n");
  EXPECT_EQ(s.name, "My lesson");
  EXPECT_EQ(s.description, "First line.\nSecond line.");
}

TEST(SequenceParse, NameDefaultsToTheSourceFileStem) {
  auto s = parse_sequence("home\n", "/some/dir/lesson_one.seq");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->name, "lesson_one");
  EXPECT_EQ(s->description, "");
}

TEST(SequenceParse, CommentsBlankLinesTabsCrlfAndByteOrderMarkAreIgnored) {
  const Sequence s = parse_ok(
      "\xEF\xBB\xBF# a lesson\r\n"
      "\r\n"
      "   \t  \n"
      "\tswing\t0 0   1\t90   # forward flexion\r\n"
      "home# no space before the comment\n"
      "wait 1");  // no final newline
  ASSERT_EQ(s.steps.size(), 3U);
  EXPECT_EQ(s.steps[0].line, 4U);
  EXPECT_EQ(s.steps[0].text, "swing\t0 0   1\t90");
  expect_rotation(s.steps[0].target, rot_z(90));
  EXPECT_EQ(s.steps[1].line, 5U);
  EXPECT_EQ(s.steps[1].text, "home");
  EXPECT_EQ(s.steps[2].line, 6U);
  EXPECT_DOUBLE_EQ(s.steps[2].wait_s, 1.0);
}

TEST(SequenceParse, NumbersTakeSignsDecimalsAndExponents) {
  const Sequence s = parse_ok("spin +9e1\nspin -0\nwait .5\nwait 5.\nwait 2.5E-1\nwait -0\n");
  expect_rotation(s.steps[0].target, rot_y(90));
  expect_rotation(s.steps[1].target, rot_y(90));
  EXPECT_DOUBLE_EQ(s.steps[2].wait_s, 0.5);
  EXPECT_DOUBLE_EQ(s.steps[3].wait_s, 5.0);
  EXPECT_DOUBLE_EQ(s.steps[4].wait_s, 0.25);
  EXPECT_FALSE(std::signbit(s.steps[5].wait_s));
}

TEST(SequenceParse, StepKindsHaveNames) {
  EXPECT_EQ(to_string(StepKind::move), "move");
  EXPECT_EQ(to_string(StepKind::wait), "wait");
}

// ----------------------------------------------------------------- errors

struct ErrorCase {
  const char* name;
  const char* text;
  ErrorCode code;
  std::size_t line;    // 0: the error names the source but no line
  const char* quoted;  // the word the message must quote; "" for none
};

void PrintTo(const ErrorCase& c, std::ostream* os) {
  *os << c.name;
}

class SequenceErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(SequenceErrors, NameTheSourceLineAndTheOffendingWord) {
  const ErrorCase& c = GetParam();
  auto s = parse_sequence(c.text, "test.seq");
  ASSERT_FALSE(s.has_value());
  const Error& e = s.error();
  EXPECT_EQ(e.code, c.code) << e.message;
  const std::string where =
      c.line == 0 ? std::string("test.seq: ") : "test.seq:" + std::to_string(c.line) + ": ";
  EXPECT_EQ(e.message.rfind(where, 0), 0U) << e.message;
  if (*c.quoted != '\0') {
    EXPECT_NE(e.message.find(std::string("\"") + c.quoted + "\""), std::string::npos) << e.message;
  }
}

const ErrorCase kErrorCases[] = {
    {"UnknownKeyword", "home\nswnig 0 0 1 90\n", ErrorCode::parse, 2, "swnig"},
    {"UpperCaseKeywordSuggestsLowerCase", "Swing 0 0 1 90\n", ErrorCode::parse, 1, "swing"},
    {"NumberWhereAKeywordShouldBe", "90 0 0\n", ErrorCode::parse, 1, "90"},
    {"TooFewNumbers", "home\n\nswing 0 0 1\n", ErrorCode::parse, 3, "swing"},
    {"TooManyNumbers", "spin 10 20\n", ErrorCode::parse, 1, "20"},
    {"HomeTakesNothing", "home now\n", ErrorCode::parse, 1, "now"},
    {"IsbNeedsThreeAngles", "isb 90 45\n", ErrorCode::parse, 1, "isb"},
    {"QuaternionNeedsFour", "quaternion 1 0 0\n", ErrorCode::parse, 1, "quaternion"},
    {"PointNeedsThree", "point 1 0 0 0\n", ErrorCode::parse, 1, "0"},
    {"WaitNeedsASeconds", "home\nwait\n", ErrorCode::parse, 2, "wait"},
    {"NotANumber", "spin 9O\n", ErrorCode::parse, 1, "9O"},
    {"TrailingJunkAfterANumber", "spin 90deg\n", ErrorCode::parse, 1, "90deg"},
    {"CommaSeparatedNumbers", "isb 90, 45, 0\n", ErrorCode::parse, 1, "90,"},
    {"DoubleSign", "spin ++5\n", ErrorCode::parse, 1, "++5"},
    {"SignAlone", "spin -\n", ErrorCode::parse, 1, "-"},
    {"HexIsNotANumberHere", "wait 0x10\n", ErrorCode::parse, 1, "0x10"},
    {"NanIsNotFinite", "spin nan\n", ErrorCode::non_finite, 1, "nan"},
    {"InfIsNotFinite", "home\nwait inf\n", ErrorCode::non_finite, 2, "inf"},
    {"NegativeInfinityIsNotFinite", "isb 0 -infinity 0\n", ErrorCode::non_finite, 1, "-infinity"},
    {"NumberTooLarge", "spin 1e999\n", ErrorCode::out_of_range, 1, "1e999"},
    {"ZeroRotateAxis", "rotate 0 0 0 10\n", ErrorCode::zero_length, 1, "0 0 0"},
    {"ZeroSwingAxis", "swing 0 -0 0 10\n", ErrorCode::zero_length, 1, "0 -0 0"},
    {"ZeroPointDirection", "point 0 0 0\n", ErrorCode::zero_length, 1, "0 0 0"},
    {"ZeroQuaternion", "quaternion 0 0 0 0\n", ErrorCode::zero_length, 1, "0 0 0 0"},
    {"NegativeWait", "home\nwait -1\n", ErrorCode::out_of_range, 2, "-1"},
    {"SwingAxisAlongTheLongAxis", "swing 0 1 0 30\n", ErrorCode::out_of_range, 1, "0 1 0"},
    {"SwingAxisTiltedTowardsTheLongAxis", "isb 0 90 0\nswing 0 1 1 30\n", ErrorCode::out_of_range,
     2, "0 1 1"},
    {"SpinBeyond180", "spin 270\n", ErrorCode::out_of_range, 1, "270"},
    {"RotateBeyond180", "rotate 0 0 1 -190\n", ErrorCode::out_of_range, 1, "-190"},
    {"ElevationBelowZero", "isb 0 -10 0\n", ErrorCode::out_of_range, 1, "-10"},
    {"ElevationAbove180", "isb 0 181 0\n", ErrorCode::out_of_range, 1, "181"},
    {"PointStraightBackAlongTheArm", "point 0 1 0\n", ErrorCode::out_of_range, 1, "0 1 0"},
    {"UnknownMode", "mode slerp\nhome\n", ErrorCode::parse, 1, "slerp"},
    {"ModeWithoutValue", "mode\nhome\n", ErrorCode::parse, 1, "mode"},
    {"LabelWithoutText", "label   \nhome\n", ErrorCode::parse, 1, "label"},
    {"NameWithoutText", "name\nhome\n", ErrorCode::parse, 1, "name"},
    {"TwoLabelsBeforeOneStep", "label one\nlabel two\nhome\n", ErrorCode::parse, 2, "one"},
    {"LabelAtTheEnd", "home\nlabel dangling\n# nothing after\n", ErrorCode::parse, 2, "dangling"},
    {"SecondName", "name A\nhome\nname B\n", ErrorCode::parse, 3, "name"},
    {"EmptyText", "", ErrorCode::parse, 0, ""},
    {"OnlyComments", "# nothing\n\n   # here\n", ErrorCode::parse, 0, ""},
    {"OnlyHeadersAndWaits", "name Idle\nwait 1\nwait 2\n", ErrorCode::parse, 0, ""},
};

INSTANTIATE_TEST_SUITE_P(Cases, SequenceErrors, ::testing::ValuesIn(kErrorCases),
                         [](const ::testing::TestParamInfo<ErrorCase>& param_info) {
                           return std::string(param_info.param.name);
                         });

TEST(SequenceErrorMessages, ExplainWhatToDoInstead) {
  auto swing = parse_sequence("isb 0 90 0\nswing 0 1 1 30\n", "a.seq");
  ASSERT_FALSE(swing.has_value());
  EXPECT_NE(swing.error().message.find("45 deg from perpendicular"), std::string::npos)
      << swing.error().message;
  EXPECT_NE(swing.error().message.find("rotate"), std::string::npos);

  auto spin = parse_sequence("spin 270\n", "a.seq");
  ASSERT_FALSE(spin.has_value());
  EXPECT_NE(spin.error().message.find("-90 deg"), std::string::npos) << spin.error().message;

  auto typo = parse_sequence("home\nwiat 1\n", "a.seq");
  ASSERT_FALSE(typo.has_value());
  EXPECT_NE(typo.error().message.find("did you mean \"wait\""), std::string::npos)
      << typo.error().message;

  auto units = parse_sequence("spin 90deg\n", "a.seq");
  ASSERT_FALSE(units.has_value());
  EXPECT_NE(units.error().message.find("write the number alone"), std::string::npos)
      << units.error().message;
  EXPECT_NE(units.error().message.find("spin <angle_deg>"), std::string::npos);
}

// ------------------------------------------------------------------ files

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

TEST(SequenceFile, MissingFileIsNotFoundAndNamesThePath) {
  const std::string path = temp_path("no_such_sequence.seq");
  std::filesystem::remove(path);
  auto s = load_sequence_file(path);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::not_found);
  EXPECT_NE(s.error().message.find(path), std::string::npos);
}

TEST(SequenceFile, DirectoryIsRefused) {
  auto s = load_sequence_file(::testing::TempDir());
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::not_found);
}

TEST(SequenceFile, ErrorsNameTheFilePathAndLine) {
  const std::string path = temp_path("bad_line.seq");
  {
    std::ofstream out(path);
    out << "home\nwait 1\nspin x\n";
  }
  auto s = load_sequence_file(path);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().message.rfind(path + ":3: ", 0), 0U) << s.error().message;
  std::filesystem::remove(path);
}

TEST(SequenceFile, BinaryAndOversizedFilesAreRefused) {
  const std::string binary = temp_path("binary.seq");
  {
    std::ofstream out(binary, std::ios::binary);
    out << "home\n" << '\0' << "junk\n";
  }
  auto b = load_sequence_file(binary);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().code, ErrorCode::parse);
  std::filesystem::remove(binary);

  const std::string big = temp_path("big.seq");
  {
    std::ofstream out(big, std::ios::binary);
    const std::string line = "wait 1 # padding padding padding padding padding padding\n";
    out << "home\n";
    for (std::size_t written = 5; written <= kMaxSequenceFileBytes; written += line.size()) {
      out << line;
    }
  }
  auto g = load_sequence_file(big);
  ASSERT_FALSE(g.has_value());
  EXPECT_EQ(g.error().code, ErrorCode::out_of_range);
  std::filesystem::remove(big);
}

}  // namespace
}  // namespace swingspin::sequence
