// Rig files: the shipped rigs load with the values their files state, every
// joint limit maps inside its servo's range, the unit mapping round-trips,
// and bad files fail with the right code and a message naming the file, the
// line and the key.
//
// References are independent of the parser: expected radians are written
// as deg * pi / 180, rotations as hand-written elementary matrices, and the
// line of a bad value is counted in the test's own text.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Core>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::rigfile {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kPi = std::numbers::pi;
constexpr double kTight = 1e-12;

const std::string kRigsDir = SWINGSPIN_RIGS_DIR;
const std::string kGimbalPath = kRigsDir + "/gimbal_yxy.toml";
const std::string kFlexionPath = kRigsDir + "/flexion_abduction_zxy.toml";

double rad(double deg) {
  return deg * kPi / 180.0;
}

Eigen::Matrix3d rot_x(double t) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t);
  return m;
}
Eigen::Matrix3d rot_y(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), 0, std::sin(t), 0, 1, 0, -std::sin(t), 0, std::cos(t);
  return m;
}
Eigen::Matrix3d rot_z(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t), 0, 0, 0, 1;
  return m;
}

RigDescription load_or_fail(const std::string& path) {
  auto rig = load_rig_file(path);
  EXPECT_TRUE(rig.has_value()) << rig.error().message;
  return rig ? *rig : RigDescription{};
}

void expect_vector(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol = kTight) {
  EXPECT_LT((got - want).norm(), tol) << "got " << got.transpose() << ", want " << want.transpose();
}

void expect_matrix(const Eigen::Matrix3d& got, const Eigen::Matrix3d& want, double tol = 1e-12) {
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), tol) << "got\n" << got << "\nwant\n" << want;
}

// ---------------------------------------------------------------------------
// The shipped rigs

TEST(ShippedGimbal, LoadsAndPassesCheckRig) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  EXPECT_EQ(rig.name, "gimbal_yxy");
  const Status status = check_rig(rig);
  EXPECT_TRUE(status.ok()) << (status ? "" : status.error().message);
  EXPECT_DOUBLE_EQ(rig.humerus_length_m, 0.30);
}

TEST(ShippedGimbal, AxesAreIsbYThenXThenY) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  expect_vector(rig.joints[0].axis_thorax, Eigen::Vector3d::UnitY());
  expect_vector(rig.joints[1].axis_thorax, Eigen::Vector3d::UnitX());
  expect_vector(rig.joints[2].axis_thorax, Eigen::Vector3d::UnitY());
  EXPECT_EQ(rig.joints[0].name, "plane_of_elevation");
  EXPECT_EQ(rig.joints[1].name, "elevation");
  EXPECT_EQ(rig.joints[2].name, "axial_rotation");
}

TEST(ShippedGimbal, LimitsSpeedsAndAccelerationsAreInRadians) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  const std::array<std::array<double, 2>, 3> limits_deg{{{-60, 140}, {-180, 20}, {-100, 100}}};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(rig.joints[i].min_rad, rad(limits_deg[i][0]), kTight);
    EXPECT_NEAR(rig.joints[i].max_rad, rad(limits_deg[i][1]), kTight);
    EXPECT_NEAR(rig.joints[i].max_speed_rad_s, rad(400.0), kTight);
    EXPECT_NEAR(rig.joints[i].max_accel_rad_s2, rad(4000.0), 1e-10);
  }
}

TEST(ShippedGimbal, ServosAreHobbyPwmOnBridgeChannelsZeroToTwo) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  const std::array<double, 3> zero_us{1100.0, 700.0, 1500.0};
  const std::array<int, 3> direction{1, -1, 1};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const ServoMapping& s = rig.joints[i].servo;
    EXPECT_EQ(s.bus, BusKind::bridge_pwm);
    EXPECT_EQ(s.channel, static_cast<int>(i));
    EXPECT_NEAR(s.units_per_rad, 10.0 * 180.0 / kPi, 1e-9);
    EXPECT_DOUBLE_EQ(s.zero_units, zero_us[i]);
    EXPECT_EQ(s.direction, direction[i]);
    EXPECT_DOUBLE_EQ(s.min_units, 500.0);
    EXPECT_DOUBLE_EQ(s.max_units, 2500.0);
  }
}

TEST(ShippedGimbal, HumerusAtZeroIsTheThoraxFrameAndSensorIsOnTheLateralArm) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  expect_matrix(rig.q_thorax_humerus_zero.matrix(), Eigen::Matrix3d::Identity());
  expect_matrix(rig.q_humerus_imu.matrix(), Eigen::Matrix3d::Identity());
  expect_vector(rig.p_humerus_imu_m, Eigen::Vector3d(0.0, -0.15, 0.04));
}

TEST(ShippedGimbal, ForwardKinematicsIsIsbRyRxRy) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  const Mechanism m = mechanism_of(rig);
  const std::array<JointAngles, 4> cases{{{rad(30), rad(-45), rad(10)},
                                          {rad(90), rad(-90), rad(0)},
                                          {rad(-60), rad(-180), rad(100)},
                                          {rad(140), rad(20), rad(-100)}}};
  for (const JointAngles& t : cases) {
    expect_matrix(forward_kinematics(m, t).matrix(), rot_y(t[0]) * rot_x(t[1]) * rot_y(t[2]));
  }
}

TEST(ShippedGimbal, NegativeJointTwoInTheFlexionPlaneRaisesTheElbowForward) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  // Elevation 90 in the plane of forward flexion: joint 2 = -90 deg.
  const Rotation q = forward_kinematics(mechanism_of(rig), {rad(90), rad(-90), 0.0});
  const Eigen::Vector3d elbow_thorax = q * Eigen::Vector3d(0.0, -1.0, 0.0);
  expect_vector(elbow_thorax, Eigen::Vector3d::UnitX(), 1e-12);
}

TEST(ShippedFlexionAbduction, LoadsAndPassesCheckRig) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  EXPECT_EQ(rig.name, "flexion_abduction_zxy");
  const Status status = check_rig(rig);
  EXPECT_TRUE(status.ok()) << (status ? "" : status.error().message);
}

TEST(ShippedFlexionAbduction, AxesAreZThenMinusXThenY) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  expect_vector(rig.joints[0].axis_thorax, Eigen::Vector3d::UnitZ());
  expect_vector(rig.joints[1].axis_thorax, -Eigen::Vector3d::UnitX());
  expect_vector(rig.joints[2].axis_thorax, Eigen::Vector3d::UnitY());
}

TEST(ShippedFlexionAbduction, LimitsAndRatesAreInRadians) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  const std::array<std::array<double, 2>, 3> limits_deg{{{-50, 170}, {-30, 150}, {-90, 90}}};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(rig.joints[i].min_rad, rad(limits_deg[i][0]), kTight);
    EXPECT_NEAR(rig.joints[i].max_rad, rad(limits_deg[i][1]), kTight);
    EXPECT_NEAR(rig.joints[i].max_speed_rad_s, rad(300.0), kTight);
    EXPECT_NEAR(rig.joints[i].max_accel_rad_s2, rad(2000.0), 1e-10);
  }
}

TEST(ShippedFlexionAbduction, ServosAreDynamixelIdsOneToThreeAt4096CountsPerTurn) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  const std::array<int, 3> direction{1, -1, 1};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const ServoMapping& s = rig.joints[i].servo;
    EXPECT_EQ(s.bus, BusKind::dynamixel);
    EXPECT_EQ(s.channel, static_cast<int>(i) + 1);
    EXPECT_NEAR(s.units_per_rad, 4096.0 / (2.0 * kPi), 1e-9);
    EXPECT_DOUBLE_EQ(s.zero_units, 2048.0);
    EXPECT_EQ(s.direction, direction[i]);
    EXPECT_DOUBLE_EQ(s.min_units, 0.0);
    EXPECT_DOUBLE_EQ(s.max_units, 4095.0);
  }
}

TEST(ShippedFlexionAbduction, SensorIsTurnedAQuarterTurnAboutTheLongAxis) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  expect_matrix(rig.q_thorax_humerus_zero.matrix(), Eigen::Matrix3d::Identity());
  Eigen::Matrix3d ry90;
  ry90 << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  expect_matrix(rig.q_humerus_imu.matrix(), ry90);
  // The sensor's z axis (out of its face) points forward, out of the front of the arm.
  expect_vector(rig.q_humerus_imu * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX());
  expect_vector(rig.p_humerus_imu_m, Eigen::Vector3d(0.045, -0.12, 0.0));
}

TEST(ShippedFlexionAbduction, ForwardKinematicsIsRzRminusxRy) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  const Mechanism m = mechanism_of(rig);
  const JointAngles t{rad(40), rad(25), rad(-15)};
  expect_matrix(forward_kinematics(m, t).matrix(), rot_z(t[0]) * rot_x(-t[1]) * rot_y(t[2]));
  // Flexion puts the elbow forward; abduction puts it out to the right.
  const Eigen::Vector3d elbow_humerus(0.0, -1.0, 0.0);
  expect_vector(forward_kinematics(m, {rad(90), 0.0, 0.0}) * elbow_humerus,
                Eigen::Vector3d::UnitX());
  expect_vector(forward_kinematics(m, {0.0, rad(90), 0.0}) * elbow_humerus,
                Eigen::Vector3d::UnitZ());
}

class EveryShippedRig : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryShippedRig, EveryJointLimitMapsInsideItsServoRange) {
  const RigDescription rig = load_or_fail(GetParam());
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const JointSpec& j = rig.joints[i];
    for (const double angle : {j.min_rad, j.max_rad, 0.5 * (j.min_rad + j.max_rad)}) {
      const double units = j.servo.to_units(angle);
      EXPECT_GE(units, j.servo.min_units - 1e-9) << "angle " << angle;
      EXPECT_LE(units, j.servo.max_units + 1e-9) << "angle " << angle;
    }
  }
}

TEST_P(EveryShippedRig, UnitMappingRoundTripsOverTheJointRange) {
  const RigDescription rig = load_or_fail(GetParam());
  for (const JointSpec& j : rig.joints) {
    for (int k = 0; k <= 100; ++k) {
      const double angle = j.min_rad + (j.max_rad - j.min_rad) * k / 100.0;
      EXPECT_NEAR(j.servo.to_angle_rad(j.servo.to_units(angle)), angle, 1e-12);
    }
  }
}

TEST_P(EveryShippedRig, DefaultPoseIsWithinLimits) {
  const RigDescription rig = load_or_fail(GetParam());
  EXPECT_TRUE(within_limits(rig, {0.0, 0.0, 0.0}));
}

INSTANTIATE_TEST_SUITE_P(Rigs, EveryShippedRig, ::testing::Values(kGimbalPath, kFlexionPath),
                         [](const auto& param_info) {
                           return param_info.index == 0 ? std::string("gimbal_yxy")
                                                        : std::string("flexion_abduction_zxy");
                         });

TEST(UnitMapping, GimbalPulsesMatchHandComputedValues) {
  const RigDescription rig = load_or_fail(kGimbalPath);
  // Joint 1: 1100 us + 10 us/deg.
  EXPECT_NEAR(rig.joints[0].servo.to_units(0.0), 1100.0, 1e-9);
  EXPECT_NEAR(rig.joints[0].servo.to_units(rad(90)), 2000.0, 1e-9);
  EXPECT_NEAR(rig.joints[0].servo.to_units(rad(-60)), 500.0, 1e-9);
  // Joint 2 is reversed: 700 us - 10 us/deg; the arm horizontal is 1600 us.
  EXPECT_NEAR(rig.joints[1].servo.to_units(rad(-90)), 1600.0, 1e-9);
  EXPECT_NEAR(rig.joints[1].servo.to_units(rad(-180)), 2500.0, 1e-9);
  EXPECT_NEAR(rig.joints[1].servo.to_angle_rad(1200.0), rad(-50), 1e-12);
  // Joint 3: neutral at 1500 us.
  EXPECT_NEAR(rig.joints[2].servo.to_units(rad(-100)), 500.0, 1e-9);
  EXPECT_NEAR(rig.joints[2].servo.to_angle_rad(1750.0), rad(25), 1e-12);
}

TEST(UnitMapping, DynamixelCountsMatchHandComputedValues) {
  const RigDescription rig = load_or_fail(kFlexionPath);
  // A quarter turn is 1024 counts from the 2048 centre.
  EXPECT_NEAR(rig.joints[0].servo.to_units(rad(90)), 3072.0, 1e-9);
  EXPECT_NEAR(rig.joints[1].servo.to_units(rad(90)), 1024.0, 1e-9);
  EXPECT_NEAR(rig.joints[2].servo.to_units(rad(-45)), 1536.0, 1e-9);
  EXPECT_NEAR(rig.joints[0].servo.to_angle_rad(2048.0 + 512.0), rad(45), 1e-12);
}

// ---------------------------------------------------------------------------
// default_rig_path

class DefaultRigPath : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* v = std::getenv("SWINGSPIN_RIG"); v != nullptr) {
      saved_ = v;
    }
  }
  void TearDown() override {
    if (saved_) {
      setenv("SWINGSPIN_RIG", saved_->c_str(), 1);
    } else {
      unsetenv("SWINGSPIN_RIG");
    }
  }

 private:
  std::optional<std::string> saved_;
};

TEST_F(DefaultRigPath, EnvironmentVariableWins) {
  setenv("SWINGSPIN_RIG", "/somewhere/my_rig.toml", 1);
  EXPECT_EQ(default_rig_path(), "/somewhere/my_rig.toml");
}

TEST_F(DefaultRigPath, WithoutTheVariableItIsTheShippedGimbalAndLoads) {
  unsetenv("SWINGSPIN_RIG");
  const std::string path = default_rig_path();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  EXPECT_TRUE(std::filesystem::equivalent(path, kGimbalPath)) << path;
  EXPECT_EQ(load_or_fail(path).name, "gimbal_yxy");
}

TEST_F(DefaultRigPath, EmptyVariableIsIgnored) {
  setenv("SWINGSPIN_RIG", "", 1);
  EXPECT_THAT(default_rig_path(), HasSubstr("gimbal_yxy.toml"));
}

// ---------------------------------------------------------------------------
// Bad files. A valid inline rig, edited one line at a time.

const std::string kHeader = R"([rig]
name = "test_rig"
humerus_length_m = 0.3

[humerus]
F1 = [1.0, 0.0, 0.0]
F2 = [0.0, 1.0, 0.0]
F3 = [0.0, 0.0, 1.0]

[sensor]
quaternion = [1.0, 0.0, 0.0, 0.0]
location_m = [0.0, -0.15, 0.04]
)";

const std::array<std::string, 3> kJoints{R"(
[[joint]]
name = "plane"
axis = [0.0, 1.0, 0.0]
min_deg = -60.0
max_deg = 140.0
max_speed_deg_s = 400.0
max_accel_deg_s2 = 4000.0

[joint.servo]
bus = "bridge_pwm"
channel = 0
unit = "us"
zero = 1100
per_deg = 10
direction = 1
min = 500
max = 2500
)",
                                         R"(
[[joint]]
name = "elevation"
axis = [1.0, 0.0, 0.0]
min_deg = -180
max_deg = 20
max_speed_deg_s = 400.0
max_accel_deg_s2 = 4000.0

[joint.servo]
bus = "bridge_pwm"
channel = 1
unit = "us"
zero = 700.0
per_deg = 10.0
direction = -1
min = 500.0
max = 2500.0
)",
                                         R"(
[[joint]]
name = "axial"
axis = [0.0, 1.0, 0.0]
min_deg = -100.0
max_deg = 100.0
max_speed_deg_s = 400.0
max_accel_deg_s2 = 4000.0

[joint.servo]
bus = "bridge_pwm"
channel = 2
unit = "us"
zero = 1500.0
per_deg = 10.0
direction = 1
min = 500.0
max = 2500.0
)"};

const std::string kValid = kHeader + kJoints[0] + kJoints[1] + kJoints[2];
const std::string kFile = "rigs/test_rig.toml";

// The 1-based line of a character offset, counted in the text itself.
int line_at(const std::string& text, std::size_t offset) {
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
}

// The 1-based line of the n-th (1-based) occurrence of `needle`.
int line_of(const std::string& text, const std::string& needle, int n = 1) {
  std::size_t at = std::string::npos;
  std::size_t from = 0;
  for (int k = 0; k < n; ++k) {
    at = text.find(needle, from);
    if (at == std::string::npos) {
      ADD_FAILURE() << "'" << needle << "' occurs fewer than " << n << " times";
      return -1;
    }
    from = at + 1;
  }
  return line_at(text, at);
}

struct Edited {
  std::string text;
  int line = 0;  // where the replacement is
};

// Replaces the first `old_text` after the joint_number-th [[joint]] (0: from
// the start of the file), and says on which line.
Edited edit(const std::string& base, int joint_number, const std::string& old_text,
            const std::string& new_text) {
  std::size_t from = 0;
  for (int k = 0; k < joint_number; ++k) {
    from = base.find("[[joint]]", from);
    if (from == std::string::npos) {
      ADD_FAILURE() << "no [[joint]] number " << joint_number;
      return {base, -1};
    }
    ++from;
  }
  const std::size_t at = base.find(old_text, from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "'" << old_text << "' not found after joint " << joint_number;
    return {base, -1};
  }
  std::string text = base;
  text.replace(at, old_text.size(), new_text);
  return {text, line_at(text, at)};
}

// The text unchanged, and the line of `needle` after the joint_number-th [[joint]].
Edited find_in(const std::string& base, int joint_number, const std::string& needle) {
  return edit(base, joint_number, needle, needle);
}

void expect_located_error(const Result<RigDescription>& result, ErrorCode code,
                          const std::string& file, int line, const std::string& key) {
  ASSERT_FALSE(result.has_value()) << "parsed, expected an error at line " << line;
  const std::string& message = result.error().message;
  EXPECT_EQ(result.error().code, code) << message;
  EXPECT_THAT(message, StartsWith(file + ":" + std::to_string(line) + ": ")) << message;
  EXPECT_THAT(message, HasSubstr(key)) << message;
}

void expect_error(const Edited& e, ErrorCode code, const std::string& key) {
  expect_located_error(parse_rig(e.text, kFile), code, kFile, e.line, key);
}

TEST(InlineRig, TheReferenceTextParsesAndAcceptsIntegersForNumbers) {
  auto rig = parse_rig(kValid, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  EXPECT_EQ(rig->name, "test_rig");
  EXPECT_DOUBLE_EQ(rig->joints[0].servo.zero_units, 1100.0);
  EXPECT_NEAR(rig->joints[1].min_rad, rad(-180), kTight);
}

TEST(InlineRig, DirectionDefaultsToPlusOne) {
  const Edited e = edit(kValid, 3, "direction = 1\n", "");
  auto rig = parse_rig(e.text, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  EXPECT_EQ(rig->joints[2].servo.direction, 1);
}

TEST(InlineRig, HumerusAndSensorDefaultToIdentityAtTheCentre) {
  const std::string text = R"([rig]
name = "minimal"
humerus_length_m = 0.3
)" + kJoints[0] + kJoints[1] +
                           kJoints[2];
  auto rig = parse_rig(text, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  expect_matrix(rig->q_thorax_humerus_zero.matrix(), Eigen::Matrix3d::Identity());
  expect_matrix(rig->q_humerus_imu.matrix(), Eigen::Matrix3d::Identity());
  expect_vector(rig->p_humerus_imu_m, Eigen::Vector3d::Zero());
}

TEST(InlineRig, RotatedHumerusFrameBecomesItsRotationFromTheStandardFrame) {
  // The humerus turned a quarter turn about the long axis: F1 = -Z, F3 = +X.
  Edited e = edit(kValid, 0, "F1 = [1.0, 0.0, 0.0]", "F1 = [0.0, 0.0, -1.0]");
  e = edit(e.text, 0, "F3 = [0.0, 0.0, 1.0]", "F3 = [1.0, 0.0, 0.0]");
  auto rig = parse_rig(e.text, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  expect_matrix(rig->q_thorax_humerus_zero.matrix(), rot_y(kPi / 2.0));
}

TEST(InlineRig, SensorMountingAsAxisAndAngle) {
  const Edited e = edit(kValid, 0, "quaternion = [1.0, 0.0, 0.0, 0.0]",
                        "axis = [1.0, 0.0, 0.0]\nangle_deg = -30.0");
  auto rig = parse_rig(e.text, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  expect_matrix(rig->q_humerus_imu.matrix(), rot_x(rad(-30)));
}

TEST(InlineRig, SensorQuaternionIsWFirst) {
  // [w, x, y, z] = [cos 45, 0, 0, sin 45]: a quarter turn about Z.
  const Edited e = edit(kValid, 0, "quaternion = [1.0, 0.0, 0.0, 0.0]",
                        "quaternion = [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]");
  auto rig = parse_rig(e.text, kFile);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  expect_matrix(rig->q_humerus_imu.matrix(), rot_z(kPi / 2.0));
}

TEST(BadRigFile, SyntaxErrorNamesTheLineAndShowsIt) {
  const Edited e = edit(kValid, 2, "min_deg = -180", "min_deg = ");
  expect_error(e, ErrorCode::parse, "min_deg");
  EXPECT_THAT(parse_rig(e.text, kFile).error().message, HasSubstr("syntax"));
}

TEST(BadRigFile, NoJointTables) {
  expect_located_error(parse_rig(kHeader, kFile), ErrorCode::parse, kFile, 1, "joint");
  EXPECT_THAT(parse_rig(kHeader, kFile).error().message, HasSubstr("exactly three"));
}

TEST(BadRigFile, TwoJointsIsAnErrorAtTheLastJoint) {
  const std::string text = kHeader + kJoints[0] + kJoints[1];
  expect_located_error(parse_rig(text, kFile), ErrorCode::parse, kFile,
                       line_of(text, "[[joint]]", 2), "joint[2]");
  EXPECT_THAT(parse_rig(text, kFile).error().message, HasSubstr("exactly three"));
}

TEST(BadRigFile, FourJointsIsAnErrorAtTheFourth) {
  const Edited fourth =
      edit(edit(kJoints[2], 0, "\"axial\"", "\"extra\"").text, 0, "channel = 2", "channel = 3");
  const std::string text = kValid + fourth.text;
  expect_located_error(parse_rig(text, kFile), ErrorCode::parse, kFile,
                       line_of(text, "[[joint]]", 4), "joint[4]");
}

TEST(BadRigFile, JointAsAPlainTableIsTheWrongShape) {
  const std::string text = kHeader + "\n[joint]\nname = \"one\"\n";
  expect_located_error(parse_rig(text, kFile), ErrorCode::parse, kFile, line_of(text, "[joint]"),
                       "joint");
}

TEST(BadRigFile, UnknownKeyIsATypoNotSilentlyIgnored) {
  expect_error(edit(kValid, 2, "channel = 1", "chanel = 1"), ErrorCode::parse,
               "joint[2].servo.chanel");
  expect_error(edit(kValid, 1, "max_speed_deg_s", "max_speed_deg"), ErrorCode::parse,
               "joint[1].max_speed_deg");
  expect_error(edit(kValid, 0, "[sensor]", "[sensors]"), ErrorCode::parse, "sensors");
  expect_error(edit(kValid, 0, "humerus_length_m", "humerus_length"), ErrorCode::parse,
               "rig.humerus_length");
}

TEST(BadRigFile, MissingRequiredKeyIsAnErrorAtItsTable) {
  const Edited e = edit(kValid, 2, "max_accel_deg_s2 = 4000.0\n", "");
  const int joint_line = line_of(e.text, "[[joint]]", 2);
  expect_located_error(parse_rig(e.text, kFile), ErrorCode::parse, kFile, joint_line,
                       "joint[2].max_accel_deg_s2");
  EXPECT_THAT(parse_rig(e.text, kFile).error().message, HasSubstr("missing"));

  const Edited no_servo_max = edit(kValid, 3, "max = 2500.0\n", "");
  expect_located_error(parse_rig(no_servo_max.text, kFile), ErrorCode::parse, kFile,
                       line_of(no_servo_max.text, "[joint.servo]", 3), "joint[3].servo.max");
}

TEST(BadRigFile, StringWhereANumberBelongs) {
  const Edited e = edit(kValid, 1, "max_speed_deg_s = 400.0", "max_speed_deg_s = \"fast\"");
  expect_error(e, ErrorCode::parse, "joint[1].max_speed_deg_s");
  EXPECT_THAT(parse_rig(e.text, kFile).error().message, HasSubstr("a string"));
}

TEST(BadRigFile, FloatWhereAnIntegerBelongs) {
  expect_error(edit(kValid, 2, "channel = 1", "channel = 1.0"), ErrorCode::parse,
               "joint[2].servo.channel");
}

TEST(BadRigFile, WrongVectorLengthAndWrongElementType) {
  expect_error(edit(kValid, 1, "axis = [0.0, 1.0, 0.0]", "axis = [0.0, 1.0]"), ErrorCode::parse,
               "joint[1].axis");
  expect_error(edit(kValid, 3, "axis = [0.0, 1.0, 0.0]", "axis = [0.0, \"up\", 0.0]"),
               ErrorCode::parse, "joint[3].axis");
}

TEST(BadRigFile, NanIsNotANumberHere) {
  expect_error(edit(kValid, 3, "max_deg = 100.0", "max_deg = nan"), ErrorCode::non_finite,
               "joint[3].max_deg");
  expect_error(edit(kValid, 0, "humerus_length_m = 0.3", "humerus_length_m = inf"),
               ErrorCode::non_finite, "rig.humerus_length_m");
  expect_error(edit(kValid, 0, "location_m = [0.0, -0.15, 0.04]", "location_m = [0.0, -inf, 0.0]"),
               ErrorCode::non_finite, "sensor.location_m");
}

TEST(BadRigFile, MinDegNotBelowMaxDeg) {
  expect_error(edit(kValid, 1, "max_deg = 140.0", "max_deg = -60.0"), ErrorCode::out_of_range,
               "joint[1].max_deg");
  expect_error(edit(kValid, 3, "max_deg = 100.0", "max_deg = -120.0"), ErrorCode::out_of_range,
               "joint[3].max_deg");
}

TEST(BadRigFile, LimitsBeyondAFullTurn) {
  expect_error(edit(kValid, 3, "min_deg = -100.0", "min_deg = -400.0"), ErrorCode::out_of_range,
               "joint[3].min_deg");
}

TEST(BadRigFile, NonPositiveSpeedOrAcceleration) {
  expect_error(edit(kValid, 2, "max_speed_deg_s = 400.0", "max_speed_deg_s = 0"),
               ErrorCode::out_of_range, "joint[2].max_speed_deg_s");
  expect_error(edit(kValid, 3, "max_accel_deg_s2 = 4000.0", "max_accel_deg_s2 = -1.0"),
               ErrorCode::out_of_range, "joint[3].max_accel_deg_s2");
}

TEST(BadRigFile, ZeroAxis) {
  expect_error(edit(kValid, 2, "axis = [1.0, 0.0, 0.0]", "axis = [0.0, 0.0, 0.0]"),
               ErrorCode::zero_length, "joint[2].axis");
}

TEST(BadRigFile, ParallelAdjacentAxesAreAnErrorAtTheSecond) {
  // Joint 2 along joint 1's Y (scaled: direction is what counts).
  expect_error(edit(kValid, 2, "axis = [1.0, 0.0, 0.0]", "axis = [0.0, 2.0, 0.0]"),
               ErrorCode::coplanar_frame, "joint[2].axis");
  // Joint 3 antiparallel to joint 2's X.
  expect_error(edit(kValid, 3, "axis = [0.0, 1.0, 0.0]", "axis = [-1.0, 0.0, 0.0]"),
               ErrorCode::coplanar_frame, "joint[3].axis");
}

TEST(BadRigFile, ServoRangeTooNarrowForTheJointLimits) {
  // Joint 1's 140 deg needs 2500 us.
  const Edited e = edit(kValid, 1, "max = 2500", "max = 2400");
  expect_error(e, ErrorCode::out_of_range, "joint[1].servo.max");
  EXPECT_THAT(parse_rig(e.text, kFile).error().message, HasSubstr("2500"));
  // Joint 3's -100 deg needs 500 us.
  expect_error(edit(kValid, 3, "min = 500.0", "min = 600.0"), ErrorCode::out_of_range,
               "joint[3].servo.min");
  // Joint 2 is reversed: its -180 deg needs 2500 us, its 20 deg 500 us.
  expect_error(edit(kValid, 2, "max = 2500.0", "max = 2499.0"), ErrorCode::out_of_range,
               "joint[2].servo.max");
}

TEST(BadRigFile, ServoMaxNotAboveMin) {
  expect_error(edit(kValid, 2, "max = 2500.0", "max = 500.0"), ErrorCode::out_of_range,
               "joint[2].servo.max");
}

TEST(BadRigFile, PulseRangeThatNoServoAccepts) {
  expect_error(edit(kValid, 3, "max = 2500.0", "max = 25000.0"), ErrorCode::out_of_range,
               "joint[3].servo.max");
}

TEST(BadRigFile, UnknownBusName) {
  expect_error(edit(kValid, 1, "bus = \"bridge_pwm\"", "bus = \"pwm\""), ErrorCode::out_of_range,
               "joint[1].servo.bus");
}

TEST(BadRigFile, DynamixelIsAddressedByIdAndCountsNotChannelAndMicroseconds) {
  const Edited dxl = edit(kValid, 1, "bus = \"bridge_pwm\"", "bus = \"dynamixel\"");
  expect_error(find_in(dxl.text, 1, "channel = 0"), ErrorCode::parse, "joint[1].servo.channel");
  const Edited with_id = edit(dxl.text, 1, "channel = 0", "id = 1");
  expect_error(find_in(with_id.text, 1, "unit = \"us\""), ErrorCode::out_of_range,
               "joint[1].servo.unit");
}

TEST(BadRigFile, ChannelOutOfRange) {
  expect_error(edit(kValid, 2, "channel = 1", "channel = 99"), ErrorCode::out_of_range,
               "joint[2].servo.channel");
}

TEST(BadRigFile, TwoJointsOnOneChannel) {
  expect_error(edit(kValid, 3, "channel = 2", "channel = 0"), ErrorCode::duplicate_name,
               "joint[3].servo.channel");
}

TEST(BadRigFile, TwoJointsWithOneName) {
  expect_error(edit(kValid, 2, "name = \"elevation\"", "name = \"plane\""),
               ErrorCode::duplicate_name, "joint[2].name");
}

TEST(BadRigFile, DirectionZero) {
  expect_error(edit(kValid, 2, "direction = -1", "direction = 0"), ErrorCode::out_of_range,
               "joint[2].servo.direction");
}

TEST(BadRigFile, NonPositivePerDeg) {
  expect_error(edit(kValid, 1, "per_deg = 10", "per_deg = -10"), ErrorCode::out_of_range,
               "joint[1].servo.per_deg");
}

TEST(BadRigFile, ServoUnitsPerDegreeOutsidePhysicalRange) {
  // 1e-300 us/deg: the joint could never move (the issue's drive exited 0
  // with a 90 deg error); 1e-300 maps every limit onto the zero.
  const Edited tiny = edit(kValid, 1, "per_deg = 10", "per_deg = 1e-300");
  expect_error(tiny, ErrorCode::out_of_range, "joint[1].servo.per_deg");
  EXPECT_THAT(parse_rig(tiny.text, kFile).error().message,
              HasSubstr("0.1..1000 us per joint degree"));
  expect_error(edit(kValid, 2, "per_deg = 10.0", "per_deg = 0.099"), ErrorCode::out_of_range,
               "joint[2].servo.per_deg");
  expect_error(edit(kValid, 3, "per_deg = 10.0", "per_deg = 1000.5"), ErrorCode::out_of_range,
               "joint[3].servo.per_deg");
}

TEST(BadRigFile, SpeedAndAccelerationOutsidePhysicalRange) {
  const Edited fast = edit(kValid, 2, "max_speed_deg_s = 400.0", "max_speed_deg_s = 1e308");
  expect_error(fast, ErrorCode::out_of_range, "joint[2].max_speed_deg_s");
  EXPECT_THAT(parse_rig(fast.text, kFile).error().message, HasSubstr("0.1..3600 deg/s"));
  expect_error(edit(kValid, 1, "max_speed_deg_s = 400.0", "max_speed_deg_s = 0.05"),
               ErrorCode::out_of_range, "joint[1].max_speed_deg_s");
  const Edited hard = edit(kValid, 3, "max_accel_deg_s2 = 4000.0", "max_accel_deg_s2 = 1e308");
  expect_error(hard, ErrorCode::out_of_range, "joint[3].max_accel_deg_s2");
  EXPECT_THAT(parse_rig(hard.text, kFile).error().message, HasSubstr("1..1000000 deg/s^2"));
  expect_error(edit(kValid, 1, "max_accel_deg_s2 = 4000.0", "max_accel_deg_s2 = 0.5"),
               ErrorCode::out_of_range, "joint[1].max_accel_deg_s2");
}

TEST(RigFileRanges, TheEndsOfThePhysicalRangesAreAccepted) {
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"max_speed_deg_s = 400.0", "max_speed_deg_s = 0.1"},
        {"max_speed_deg_s = 400.0", "max_speed_deg_s = 3600"},
        {"max_accel_deg_s2 = 4000.0", "max_accel_deg_s2 = 1"},
        {"max_accel_deg_s2 = 4000.0", "max_accel_deg_s2 = 1e6"}}) {
    auto rig = parse_rig(edit(kValid, 2, from, to).text, kFile);
    EXPECT_TRUE(rig) << to << ": " << rig.error().message;
  }
  // 0.1 us/deg over the joint's 200 deg is 20 us: inside the servo's range.
  auto slow = parse_rig(edit(kValid, 1, "per_deg = 10", "per_deg = 0.1").text, kFile);
  EXPECT_TRUE(slow) << slow.error().message;
}

TEST(BadRigFile, HumerusFrameThatIsNotOrthonormal) {
  // Unit vectors, but F2 leans 37 deg towards F1.
  expect_error(edit(kValid, 0, "F2 = [0.0, 1.0, 0.0]", "F2 = [0.6, 0.8, 0.0]"),
               ErrorCode::not_rotation, "humerus.F2");
  // Perpendicular, but F3 is twice too long.
  expect_error(edit(kValid, 0, "F3 = [0.0, 0.0, 1.0]", "F3 = [0.0, 0.0, 2.0]"),
               ErrorCode::not_rotation, "humerus.F3");
}

TEST(BadRigFile, LeftHandedHumerusFrame) {
  expect_error(edit(kValid, 0, "F3 = [0.0, 0.0, 1.0]", "F3 = [0.0, 0.0, -1.0]"),
               ErrorCode::reflection, "humerus.F3");
}

TEST(BadRigFile, SensorQuaternionThatIsNotUnit) {
  expect_error(
      edit(kValid, 0, "quaternion = [1.0, 0.0, 0.0, 0.0]", "quaternion = [1.0, 0.0, 0.1, 0.0]"),
      ErrorCode::not_unit, "sensor.quaternion");
}

TEST(BadRigFile, SensorMountingGivenTwice) {
  expect_error(edit(kValid, 0, "location_m", "axis = [0.0, 1.0, 0.0]\nlocation_m"),
               ErrorCode::parse, "sensor.axis");
}

TEST(BadRigFile, HumerusLengthInCentimetres) {
  expect_error(edit(kValid, 0, "humerus_length_m = 0.3", "humerus_length_m = 30"),
               ErrorCode::out_of_range, "rig.humerus_length_m");
}

TEST(LoadRigFile, NonexistentFileNamesThePath) {
  const std::string path = "/nonexistent/swingspin/no_such_rig.toml";
  auto rig = load_rig_file(path);
  ASSERT_FALSE(rig.has_value());
  EXPECT_EQ(rig.error().code, ErrorCode::not_found);
  EXPECT_THAT(rig.error().message, HasSubstr(path));
  EXPECT_THAT(rig.error().message, HasSubstr("not found"));
}

TEST(LoadRigFile, DirectoryIsNotARigFile) {
  auto rig = load_rig_file(kRigsDir);
  ASSERT_FALSE(rig.has_value());
  EXPECT_EQ(rig.error().code, ErrorCode::not_found);
  EXPECT_THAT(rig.error().message, HasSubstr(kRigsDir));
}

TEST(LoadRigFile, ErrorsInAFileNameItsPath) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("swingspin_rigfile_test_" +
       std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       std::to_string(static_cast<long>(getpid())) + ".toml");
  const Edited e = edit(kValid, 3, "direction = 1", "direction = 2");
  {
    std::ofstream out(path);
    out << e.text;
  }
  auto rig = load_rig_file(path.string());
  std::filesystem::remove(path);
  expect_located_error(rig, ErrorCode::out_of_range, path.string(), e.line,
                       "joint[3].servo.direction");
}

}  // namespace
}  // namespace swingspin::rigfile
