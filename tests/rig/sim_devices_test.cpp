// `swingspin sim`'s devices as a library (swingspin/rig/sim_devices.hpp):
// the servo controller and the BNO055 behind stable links, set up as the
// rig file says, driven through the real drivers by a rig session opened on
// the link (the model the devices move is the reference); options that do
// not fit are usage errors; the links and the folder go with the devices.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/bno055_source.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/sim_devices.hpp"
#include "swingspin/rig/source_options.hpp"

namespace swingspin::rig {
namespace {

namespace fs = std::filesystem;
using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

std::string fresh_link_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) /
                     ("swingspin_sim_devices_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

SimDevicesOptions quick_options(const std::string& dir) {
  SimDevicesOptions o;
  o.link_dir = dir;
  o.realtime_priority = 0;
  return o;
}

// The Maestro gimbal: a Maestro and a BNO055 behind links in a folder made
// for them; a session on the Maestro's link moves the simulated model, and
// the BNO055 on its link reports it. Afterwards nothing is left.
TEST(SimDevices, TheRigsDevicesServeTheRealDriversBehindStableLinks) {
  const std::string rig_path = source_path("rigs/gimbal_yxy_maestro.toml");
  const RigDescription rig = load_rig("rigs/gimbal_yxy_maestro.toml");
  const std::string dir = fresh_link_dir("maestro");
  std::optional<SimDevicesError> error;
  auto devices = SimDevices::start(rig, rig_path, quick_options(dir), error);
  ASSERT_NE(devices, nullptr) << error->error.message;
  ASSERT_EQ(devices->devices().size(), 2U);
  EXPECT_EQ(devices->devices()[0].name, "maestro");
  EXPECT_EQ(devices->devices()[1].name, "bno055");
  EXPECT_NE(devices->devices()[0].detail.find("Pololu Maestro"), std::string::npos);
  for (const ServedDevice& d : devices->devices()) {
    EXPECT_EQ(devices->path(d.id), dir + "/" + d.name);
    EXPECT_TRUE(fs::is_symlink(devices->path(d.id)));
    EXPECT_EQ(fs::read_symlink(devices->path(d.id)).string(), devices->slave_path(d.id));
    EXPECT_TRUE(devices->connected(d.id));
  }

  {
    BackendOptions backend;
    backend.port = devices->path(devices->devices()[0].id);
    auto session = open_session(rig, rig_path, backend, {});
    ASSERT_TRUE(session.has_value()) << session.error().message;
    const Rotation target = rotation_from_isb(0.0, 60 * kDeg, 0.0);
    auto moved = (*session)->move_to(target, PlanMode::swing_then_spin);
    ASSERT_TRUE(moved.has_value()) << moved.error().message;
    const JointAngles model = devices->rig_state().second;
    const Rotation reached = forward_kinematics(mechanism_of(rig), model);
    EXPECT_LT(reached.angular_distance_rad(target), 1.5 * kDeg);
    EXPECT_GT(devices->fault_counters(devices->devices()[0].id).bytes_to_device, 0U);
  }

  auto sensor = open_bno055_source(devices->path(devices->devices()[1].id), {});
  ASSERT_TRUE(sensor.has_value()) << sensor.error().message;
  EXPECT_NE((*sensor)->description().find(dir + "/bno055"), std::string::npos);
  sensor->reset();

  EXPECT_FALSE(devices->thread_error().has_value());
  devices.reset();
  EXPECT_FALSE(fs::exists(dir)) << "the folder made for the links goes with them";
}

/// `count` samples' q_thorax_humerus read through the readout pipeline
/// (the nominal mounting, as an uncalibrated readout); `thorax_sensor`:
/// whether the source had one.
std::vector<Rotation> read_through_pipeline(const RigDescription& rig, const SourceOptions& options,
                                            std::size_t count, bool& thorax_sensor) {
  std::vector<Rotation> out;
  auto source = open_source(rig, options);
  EXPECT_TRUE(source.has_value()) << source.error().message;
  if (!source) {
    return out;
  }
  SampleSource& src = **source;
  thorax_sensor = src.has_thorax_sensor();
  ReadoutSetup setup = readout_setup(rig, src, std::nullopt, "");
  std::vector<SourceSample> batch;
  // Until `count` samples (the bound only ends a test that fails: 20 s).
  for (int polls = 0; polls < 4000 && out.size() < count; ++polls) {
    batch.clear();
    EXPECT_TRUE(src.poll(batch).ok());
    for (const SourceSample& s : batch) {
      out.push_back(
          setup.pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu}).q_thorax_humerus);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return out;
}

double max_error_rad(const std::vector<Rotation>& read, const Rotation& truth) {
  double e = 0.0;
  for (const Rotation& q : read) {
    e = std::max(e, q.angular_distance_rad(truth));
  }
  return e;
}

// Two real sensors over two ptys (issue 15): the sim's BNO055 on the
// humerus and a second on the sternum, the trunk leaning forward 30 deg
// and turned 40 deg in the world. Read as `readout --port H --sternum-port
// S` reads them, the humerothoracic orientation is the model's true one
// (its servos' pose through forward kinematics, the reference), the trunk's
// lean and turn cancelling; the humerus sensor alone reads it against the
// world's vertical, off by about the lean.
TEST(SimDevices, TwoBno055sOnHumerusAndSternumKeepTheAnglesWhenTheTrunkLeans) {
  const std::string rig_path = source_path("rigs/gimbal_yxy_maestro.toml");
  const RigDescription rig = load_rig("rigs/gimbal_yxy_maestro.toml");
  const std::string dir = fresh_link_dir("sternum");
  SimDevicesOptions o = quick_options(dir);
  o.sternum_sensor = true;
  o.trunk_lean_deg = 30.0;
  o.trunk_turn_deg = 40.0;
  std::optional<SimDevicesError> error;
  auto devices = SimDevices::start(rig, rig_path, o, error);
  ASSERT_NE(devices, nullptr) << error->error.message;
  ASSERT_EQ(devices->devices().size(), 3U);
  EXPECT_EQ(devices->devices()[2].name, "bno055_sternum");
  const std::string humerus = devices->path(devices->devices()[1].id);
  const std::string sternum = devices->path(devices->devices()[2].id);
  EXPECT_EQ(sternum, dir + "/sternum_bno055");
  {
    BackendOptions backend;
    backend.port = devices->path(devices->devices()[0].id);
    auto session = open_session(rig, rig_path, backend, {});
    ASSERT_TRUE(session.has_value()) << session.error().message;
    auto moved = (*session)->move_to(rotation_from_isb(40 * kDeg, 60 * kDeg, 20 * kDeg),
                                     PlanMode::swing_then_spin);
    ASSERT_TRUE(moved.has_value()) << moved.error().message;
  }
  // The humerus sensor alone first (while the servos settle after the
  // move), then the pair.
  SourceOptions one;
  one.port = humerus;
  bool thorax_alone = true;
  const std::vector<Rotation> alone = read_through_pipeline(rig, one, 10, thorax_alone);
  SourceOptions two;
  two.port = humerus;
  two.sternum_port = sternum;
  bool thorax_both = false;
  const std::vector<Rotation> both = read_through_pipeline(rig, two, 30, thorax_both);
  // The model has stood since (nothing drives it any more): its true pose.
  const Rotation truth = forward_kinematics(mechanism_of(rig), devices->rig_state().second);
  EXPECT_GT(truth.angular_distance_rad(Rotation::identity()), 50 * kDeg);
  EXPECT_TRUE(thorax_both);
  ASSERT_GE(both.size(), 30U);
  // The chip's quaternion steps (1/16384): within 0.2 deg.
  EXPECT_LT(max_error_rad({both.end() - 20, both.end()}, truth), 0.2 * kDeg);
  EXPECT_FALSE(thorax_alone);
  ASSERT_GE(alone.size(), 10U);
  EXPECT_GT(max_error_rad({alone.end() - 5, alone.end()}, truth), 20.0 * kDeg);
  EXPECT_FALSE(devices->thread_error().has_value());
}

// The sternum options: only beside a humerus sensor on a device, one of
// them, not the humerus's own port (usage errors).
TEST(SimDevices, TheSternumSensorsOptionsThatDoNotGo) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_maestro.toml");
  auto refused = [&](const SourceOptions& o, const std::string& words) {
    auto s = open_source(rig, o);
    ASSERT_FALSE(s.has_value());
    EXPECT_TRUE(is_usage_error(s.error())) << s.error().message;
    EXPECT_NE(s.error().message.find(words), std::string::npos) << s.error().message;
  };
  SourceOptions sim_only;
  sim_only.sternum_port = "/dev/null";
  refused(sim_only, "--two-sensors");
  SourceOptions both;
  both.port = "/dev/ttyUSB0";
  both.sternum_port = "/dev/ttyUSB1";
  both.sternum_hid = "";
  refused(both, "two sternum sensors");
  SourceOptions same;
  same.port = "/dev/ttyUSB0";
  same.sternum_port = "/dev/ttyUSB0";
  refused(same, "humerus sensor's --port too");
  SourceOptions hids;
  hids.hid = "";
  hids.sternum_hid = "";
  refused(hids, "same HID sensor");
  SourceOptions bridge;
  bridge.bridge_port = "/dev/ttyACM0";
  bridge.sternum_port = "/dev/ttyUSB1";
  refused(bridge, "bridge");
}

// Options that do not fit the rig are usage errors (nothing is left
// behind); the shipped Dynamixel rig gets a Dynamixel bus.
TEST(SimDevices, TheRigFilesServoLineAndTheOptionsThatDoNotFit) {
  const RigDescription hobby = gimbal();
  const std::string hobby_path = source_path("rigs/gimbal_yxy.toml");
  std::optional<SimDevicesError> error;
  SimDevicesOptions wrong = quick_options(fresh_link_dir("wrong"));
  wrong.servos = "dynamixel";
  EXPECT_EQ(SimDevices::start(hobby, hobby_path, wrong, error), nullptr);
  ASSERT_TRUE(error.has_value());
  EXPECT_TRUE(error->usage);
  EXPECT_NE(error->error.message.find("--servos dynamixel does not fit"), std::string::npos)
      << error->error.message;
  EXPECT_FALSE(fs::exists(wrong.link_dir));

  error.reset();
  SimDevicesOptions no_dir;
  EXPECT_EQ(SimDevices::start(hobby, hobby_path, no_dir, error), nullptr);
  ASSERT_TRUE(error.has_value());
  EXPECT_TRUE(error->usage);

  const std::string dx_path = source_path("rigs/gimbal_yxy_dynamixel.toml");
  const RigDescription dx = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  error.reset();
  SimDevicesOptions bad_baud = quick_options(fresh_link_dir("baud"));
  bad_baud.baud = 12345;
  EXPECT_EQ(SimDevices::start(dx, dx_path, bad_baud, error), nullptr);
  ASSERT_TRUE(error.has_value());
  EXPECT_TRUE(error->usage);
  EXPECT_NE(error->error.message.find("is no Dynamixel rate"), std::string::npos);
  EXPECT_FALSE(fs::exists(bad_baud.link_dir));

  error.reset();
  auto devices = SimDevices::start(dx, dx_path, quick_options(fresh_link_dir("dx")), error);
  ASSERT_NE(devices, nullptr) << error->error.message;
  EXPECT_EQ(devices->devices()[0].name, "dynamixel");
  EXPECT_NE(devices->devices()[0].detail.find("Dynamixel Protocol 2.0"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::rig
