// Writing a joint's servo zero and direction back into a rig file: only
// those two values change, comments and layout stay, the result parses to
// the new mapping, and an edit that would break the rig is refused with
// the file untouched.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::rigfile {
namespace {

using ::testing::HasSubstr;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    out.push_back(line);
  }
  return out;
}

const std::string kGimbal = std::string(SWINGSPIN_RIGS_DIR) + "/gimbal_yxy.toml";

// The gimbal with joint 3 limited to +-90 deg, so its servo zero may move
// by up to 100 us (the shipped limits use the whole 500..2500 us range).
std::string narrowed_gimbal() {
  std::string text = read_text(kGimbal);
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"min_deg = -100.0", "min_deg = -90.0"},
        {"max_deg = 100.0", "max_deg = 90.0"}}) {
    const std::size_t at = text.find(from);
    if (at != std::string::npos) {
      text.replace(at, from.size(), to);
    }
  }
  return text;
}

TEST(RigEdit, ChangesOnlyTheZeroAndDirectionLinesOfThatJoint) {
  const std::string before = narrowed_gimbal();
  auto after = edit_servo_calibration(before, "g.toml", 2, ServoCalibration{1480.0, -1});
  ASSERT_TRUE(after) << after.error().message;
  const auto a = split_lines(before);
  const auto b = split_lines(*after);
  ASSERT_EQ(a.size(), b.size());
  std::vector<std::size_t> changed;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) {
      changed.push_back(i);
    }
  }
  ASSERT_EQ(changed.size(), 2U);
  EXPECT_THAT(b[changed[0]], HasSubstr("zero = 1480.0"));
  EXPECT_THAT(b[changed[0]], HasSubstr("# neutral")) << "the trailing comment stays";
  EXPECT_EQ(b[changed[1]], "direction = -1");
  // Both changed lines belong to the third joint's servo table.
  std::size_t servo_headers_before = 0;
  for (std::size_t i = 0; i < changed[0]; ++i) {
    servo_headers_before += a[i] == "[joint.servo]" ? 1U : 0U;
  }
  EXPECT_EQ(servo_headers_before, 3U);
}

TEST(RigEdit, TheEditedFileParsesToTheNewMapping) {
  auto after = edit_servo_calibration(narrowed_gimbal(), "g.toml", 2, ServoCalibration{1480.0, -1});
  ASSERT_TRUE(after) << after.error().message;
  auto rig = parse_rig(*after, "g.toml");
  ASSERT_TRUE(rig) << rig.error().message;
  EXPECT_DOUBLE_EQ(rig->joints[2].servo.zero_units, 1480.0);
  EXPECT_EQ(rig->joints[2].servo.direction, -1);
  // 10 us/deg: +10 deg is 100 us below the zero now.
  EXPECT_NEAR(rig->joints[2].servo.to_units(10.0 * 3.141592653589793 / 180.0), 1380.0, 1e-9);
  EXPECT_DOUBLE_EQ(rig->joints[0].servo.zero_units, 1100.0) << "other joints unchanged";
}

TEST(RigEdit, RefusesAZeroThatPushesTheLimitsOutOfTheServoRange) {
  // Joint 1 spans -60..140 deg = 2000 us exactly; any shift leaves the range.
  auto after = edit_servo_calibration(read_text(kGimbal), "g.toml", 0, ServoCalibration{1200.0, 1});
  ASSERT_FALSE(after);
  EXPECT_EQ(after.error().code, ErrorCode::out_of_range) << after.error().message;
  EXPECT_THAT(after.error().message, HasSubstr("invalid"));
}

TEST(RigEdit, RefusesNonFiniteAndBadDirection) {
  const std::string text = read_text(kGimbal);
  EXPECT_EQ(edit_servo_calibration(text, "g", 2, ServoCalibration{std::nan(""), 1}).error().code,
            ErrorCode::non_finite);
  EXPECT_EQ(edit_servo_calibration(text, "g", 2, ServoCalibration{1500.0, 2}).error().code,
            ErrorCode::out_of_range);
}

TEST(RigEdit, SaysWhenTheJointHasNoZeroKey) {
  auto after = edit_servo_calibration("[[joint]]\n[joint.servo]\ndirection = 1\n", "x.toml", 0,
                                      ServoCalibration{1500.0, 1});
  ASSERT_FALSE(after);
  EXPECT_THAT(after.error().message, HasSubstr("joint[1].servo: no zero key"));
}

TEST(RigEdit, WriteReplacesTheFileAndAFailedEditLeavesItUntouched) {
  const std::string dir = ::testing::TempDir() + "rig_edit_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/rig.toml";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << narrowed_gimbal();
  }
  ASSERT_TRUE(write_servo_calibration(path, 2, ServoCalibration{1490.0, 1}));
  auto rig = load_rig_file(path);
  ASSERT_TRUE(rig) << rig.error().message;
  EXPECT_DOUBLE_EQ(rig->joints[2].servo.zero_units, 1490.0);
  const std::string good = read_text(path);
  EXPECT_FALSE(write_servo_calibration(path, 0, ServoCalibration{1300.0, 1}));
  EXPECT_EQ(read_text(path), good);
  EXPECT_FALSE(std::filesystem::exists(path + ".swingspin-new"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swingspin::rigfile

namespace swingspin::rigfile {
namespace {

// A new zero the servo's range no longer covers the shipped limits for
// (joint 2 at 620 us: its 500 us end is 12 deg, the limit 20): refused
// alone, accepted with the limit brought in, which changes that one line
// too and reads back.
TEST(RigEditLimits, ANewZeroWithTheLimitBroughtInChangesThoseLinesOnly) {
  const std::string before = read_text(kGimbal);
  auto alone = edit_servo_calibration(before, "g.toml", 1, ServoCalibration{620.0, -1});
  ASSERT_FALSE(alone);
  auto after = edit_servo_calibration(before, "g.toml", 1, ServoCalibration{620.0, -1},
                                      JointLimitsEdit{std::nullopt, 12.0});
  ASSERT_TRUE(after) << after.error().message;
  const auto a = split_lines(before);
  const auto b = split_lines(*after);
  ASSERT_EQ(a.size(), b.size());
  std::vector<std::string> changed;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) {
      changed.push_back(b[i]);
    }
  }
  ASSERT_EQ(changed.size(), 2U);
  EXPECT_EQ(changed[0], "max_deg = 12.0");
  EXPECT_THAT(changed[1], HasSubstr("zero = 620.0 "));
  auto rig = parse_rig(*after, "g.toml");
  ASSERT_TRUE(rig) << rig.error().message;
  EXPECT_NEAR(rig->joints[1].max_rad, 12.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(rig->joints[1].servo.zero_units, 620.0);
}

TEST(RigEditLimits, ALimitThatIsNoNumberOrBreaksTheRigIsRefused) {
  const std::string before = read_text(kGimbal);
  auto nan = edit_servo_calibration(before, "g.toml", 1, ServoCalibration{700.0, -1},
                                    JointLimitsEdit{std::nan(""), std::nullopt});
  ASSERT_FALSE(nan);
  EXPECT_THAT(nan.error().message, HasSubstr("min_deg is not finite"));
  // A min above the max: the edited file would not be a rig.
  auto crossed = edit_servo_calibration(before, "g.toml", 1, ServoCalibration{700.0, -1},
                                        JointLimitsEdit{15.0, 10.0});
  ASSERT_FALSE(crossed);
  EXPECT_THAT(crossed.error().message, HasSubstr("would make the rig file invalid"));
}

}  // namespace
}  // namespace swingspin::rigfile
