// `swingspin sim`'s devices as a library (swingspin/rig/sim_devices.hpp):
// the servo controller and the BNO055 behind stable links, set up as the
// rig file says, driven through the real drivers by a rig session opened on
// the link (the model the devices move is the reference); options that do
// not fit are usage errors; the links and the folder go with the devices.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "rig_test_support.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/bno055_source.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/sim_devices.hpp"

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
