// The readout, replay and calibrate commands' command lines and exit
// statuses (readout_cmd.hpp, calibrate_cmd.hpp), in process: options as
// CLI11 parses them, conflicting options (2), files and rig files that fail
// (1).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "calibrate_cmd.hpp"
#include "parse_readout.hpp"
#include "readout_cmd.hpp"
#include "rig/rig_test_support.hpp"

namespace swingspin::app {
namespace {

using rig::test::source_path;

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "swingspin_readout_cmd_" + name;
}

using test::parse_readout;
using test::Parsed;

TEST(ReadoutCommandLine, HidTakesAnOptionalPath) {
  Parsed none = parse_readout({});
  ASSERT_TRUE(none.ok);
  EXPECT_FALSE(none.options.source.hid.has_value());
  EXPECT_FALSE(none.options.source.sim_options_given);
  Parsed first = parse_readout({"--hid"});
  ASSERT_TRUE(first.ok);
  ASSERT_TRUE(first.options.source.hid.has_value());
  EXPECT_EQ(*first.options.source.hid, "");
  Parsed path = parse_readout({"--hid", "/dev/hidraw3", "--json"});
  ASSERT_TRUE(path.ok);
  EXPECT_EQ(path.options.source.hid.value_or("?"), "/dev/hidraw3");
  EXPECT_TRUE(path.options.json);
}

TEST(ReadoutCommandLine, SimulatedOptionsAreNotedAndRangesChecked) {
  Parsed p = parse_readout({"--motion", "still", "--mount-error-deg", "10", "--mount-error-axis",
                            "0", "1", "0", "--pace", "0"});
  ASSERT_TRUE(p.ok);
  EXPECT_TRUE(p.options.source.sim_options_given);
  EXPECT_EQ(p.options.source.sim.mount_error_axis, Eigen::Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(p.options.source.sim.pace, 0.0);
  EXPECT_FALSE(parse_readout({"--rate-hz", "10"}).ok);
  EXPECT_FALSE(parse_readout({"--rate-hz", "150"}).ok);
  EXPECT_FALSE(parse_readout({"--world-up", "x"}).ok);
  EXPECT_FALSE(parse_readout({"--no-such-option"}).ok);
}

TEST(ReadoutCommand, ConflictingOptionsExitWithStatusTwo) {
  ReadoutOptions o;
  o.source.port = "/dev/ttyUSB0";
  o.source.hid = "";
  EXPECT_EQ(run_readout(o), 2);
}

TEST(ReadoutCommand, AMissingOrBadCalibrationFileExitsWithStatusOne) {
  ReadoutOptions o;
  o.calibration_path = temp_path("no-such-calibration.toml");
  EXPECT_EQ(run_readout(o), 1);
  const std::string bad = temp_path("bad-calibration.toml");
  std::ofstream(bad) << "[calibration]\nformat = 7\n";
  o.calibration_path = bad;
  EXPECT_EQ(run_readout(o), 1);
  std::remove(bad.c_str());
}

TEST(ReplayCommand, AMissingFileExitsWithStatusOne) {
  ReplayOptions o;
  o.path = temp_path("no-such-recording.csv");
  EXPECT_EQ(run_replay(o), 1);
}

// A rig file without [devices.sensor] and --hardware: both commands exit
// with status 1 (the message: tests/rig/rig_sensor_test.cpp).
TEST(ReadoutCommand, HardwareWithoutASensorSectionExitsWithStatusOne) {
  const std::string rig_path = source_path("rigs/gimbal_yxy_maestro.toml");  // servos only
  ReadoutOptions ro;
  ro.rig_path = rig_path;
  ro.source.hardware = true;
  EXPECT_EQ(run_readout(ro), 1);
  CalibrateOptions co;
  co.rig_path = rig_path;
  co.source.hardware = true;
  EXPECT_EQ(run_calibrate(co), 1);
}

// The BNO055's options without a BNO055, and a simulated rig's option with
// --hardware: usage errors, exit status 2.
TEST(ReadoutCommand, Bno055OptionsWithoutABno055ExitWithStatusTwo) {
  ReadoutOptions ro;
  ro.source.save_bno055_profile = "x.txt";  // the simulated rig
  EXPECT_EQ(run_readout(ro), 2);
  ReadoutOptions hw;
  hw.source.hardware = true;
  hw.source.sim_options_given = true;
  EXPECT_EQ(run_readout(hw), 2) << "a simulated rig's option with --hardware";
}

TEST(RigSensorCommandLine, HardwarePlacementProfileAndSave) {
  Parsed none = parse_readout({});
  ASSERT_TRUE(none.ok);
  EXPECT_FALSE(none.options.source.hardware);
  EXPECT_TRUE(none.options.source.bno055_mode.empty()) << "empty: the rig file's, else ndof";
  EXPECT_FALSE(none.options.source.save_bno055_profile.has_value());
  Parsed p = parse_readout({"--rig", "r.toml", "--hardware", "--bno055-placement", "P0",
                            "--bno055-profile", "in.txt", "--save-bno055-profile", "out.txt"});
  ASSERT_TRUE(p.ok);
  EXPECT_TRUE(p.options.source.hardware);
  EXPECT_EQ(p.options.source.bno055_placement, "P0");
  EXPECT_EQ(p.options.source.bno055_profile, "in.txt");
  EXPECT_EQ(p.options.source.save_bno055_profile.value_or("?"), "out.txt");
  Parsed rig_file = parse_readout({"--hardware", "--save-bno055-profile", "--json"});
  ASSERT_TRUE(rig_file.ok);
  EXPECT_EQ(rig_file.options.source.save_bno055_profile.value_or("?"), "")
      << "without a file: the rig file's calibration_file";
  EXPECT_TRUE(rig_file.options.json);
  EXPECT_TRUE(parse_readout({"--bno055-placement", "-y,x,z"}).ok);
  EXPECT_FALSE(parse_readout({"--bno055-placement", "P8"}).ok);
  EXPECT_FALSE(parse_readout({"--bno055-placement", "x,x,z"}).ok);
}

}  // namespace
}  // namespace swingspin::app
