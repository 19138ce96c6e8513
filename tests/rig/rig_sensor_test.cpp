// The rig file's [devices.sensor] reaching the sensor drivers, in process:
// a rig file naming a simulated BNO055 (speaking its UART protocol on a
// pseudo-terminal) with a placement, a calibration profile and a fusion
// mode; `--hardware` opens it, the chip's registers then hold what the rig
// file says, and the readout still shows the rig's pose. Also: the command
// line wins over the rig file, relative profile paths, a missing section,
// BNO055 options without a BNO055, saving the chip's profile, and the
// errors naming the port once. (The command line's options: tests/apps.)
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rig_test_support.hpp"
#include "simulated_chip.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/rig/bno055_source.hpp"
#include "swingspin/rig/device_source.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/source_options.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::rig {
namespace {

namespace fs = std::filesystem;
namespace bno = drivers::bno055;
using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh folder for one test's rig file and profiles (removed at the end).
class TempFolder {
 public:
  explicit TempFolder(const std::string& name)
      : path_(fs::path(::testing::TempDir()) /
              ("swingspin_rig_sensor_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  TempFolder(TempFolder&&) = delete;
  TempFolder& operator=(TempFolder&&) = delete;
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

/// The shipped gimbal rig with `devices` (TOML) appended, written to `path`.
std::string write_rig(const std::string& path, const std::string& devices) {
  std::ofstream(path) << slurp(source_path("rigs/gimbal_yxy.toml")) << "\n" << devices;
  return path;
}

bno::CalibrationProfile distinctive_profile() {
  bno::CalibrationProfile p;
  p.acc_offset = {11, -22, 33};
  p.mag_offset = {-144, 255, -366};
  p.gyr_offset = {4, -5, 6};
  p.acc_radius = 1000;
  p.mag_radius = 777;
  return p;
}

// --- the rig file's sensor reaches the chip ------------------------------------------

// `readout --rig FILE --hardware`: the rig file names the chip's port, the
// placement P0 (not the chip's default P1), a calibration profile beside it
// (a relative path) and IMU mode. After setup the chip holds exactly that:
// AXIS_MAP_CONFIG 0x21 / SIGN 0x04 (datasheet Table 3-8, P0), the profile's
// 22 bytes in 0x55..0x6A, OPR_MODE IMU. The chip's output is then turned by
// the remap (90 deg about Z for P0), and the readout, which turns it back,
// still shows the rig's pose.
TEST(RigSensor, TheRigFilesPlacementProfileAndModeReachTheChip) {
  SimulatedChip chip;
  TempFolder dir("reach");
  ASSERT_TRUE(bno::save_calibration_file(dir.file("bno055.txt"), distinctive_profile(), {}).ok());
  const std::string rig_path = write_rig(dir.file("rig.toml"),
                                         "[devices.sensor]\n"
                                         "driver = \"bno055\"\n"
                                         "port = \"" +
                                             chip.port() +
                                             "\"\n"
                                             "mode = \"imu\"\n"
                                             "placement = \"P0\"\n"
                                             "calibration_file = \"bno055.txt\"\n");
  SourceOptions cli;
  cli.hardware = true;
  auto resolved = resolve_source_options(cli, rig_path);
  ASSERT_TRUE(resolved.has_value()) << resolved.error().message;
  EXPECT_TRUE(resolved->warnings.empty());
  EXPECT_EQ(resolved->options.port, chip.port());
  EXPECT_EQ(resolved->options.bno055_placement, "P0");
  EXPECT_EQ(resolved->options.bno055_mode, "imu");
  EXPECT_EQ(resolved->options.bno055_profile, dir.file("bno055.txt"))
      << "relative to the rig file's folder";

  auto rig = rigfile::load_rig_file(rig_path);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  auto source = open_source(*rig, resolved->options);
  ASSERT_TRUE(source.has_value()) << source.error().message;
  EXPECT_EQ((*source)->kind(), SourceKind::bno055);
  EXPECT_NE((*source)->description().find("placement P0"), std::string::npos)
      << (*source)->description();
  EXPECT_NE((*source)->description().find("restored from " + dir.file("bno055.txt")),
            std::string::npos)
      << (*source)->description();

  ReadoutPipeline pipeline(nominal_mounting(*rig, (*source)->up_world(), false));
  const Collected c = collect(**source, pipeline, 0.6);
  ASSERT_GT(c.samples.size(), 20U);

  struct Chip {
    std::uint8_t axis_map_config, axis_map_sign, opr_mode;
    std::array<std::uint8_t, 22> profile;
    std::array<std::int16_t, 4> q_raw;
  };
  const Chip regs = chip.inspect([](sim::wire::Bno055Device& d) {
    return Chip{d.register_value(0, bno::reg::axis_map_config),
                d.register_value(0, bno::reg::axis_map_sign), d.operating_mode(), d.profile(),
                d.quaternion_raw()};
  });
  EXPECT_EQ(regs.axis_map_config, 0x21);
  EXPECT_EQ(regs.axis_map_sign, 0x04);
  EXPECT_EQ(regs.axis_map_config, bno::placement_registers(bno::Placement::p0).config);
  EXPECT_EQ(regs.axis_map_sign, bno::placement_registers(bno::Placement::p0).sign);
  EXPECT_EQ(regs.opr_mode, 0x08) << "IMU, as the rig file says";
  EXPECT_EQ(regs.profile, bno::encode_profile(distinctive_profile()));

  // The chip really reports in the remapped axes: its own output is a
  // quarter turn (P0: about Z) from the sample the source hands on.
  auto chip_out = Rotation::from_quaternion(Quaternion::from_wxyz(
      regs.q_raw[0] / bno::kQuaternionLsb, regs.q_raw[1] / bno::kQuaternionLsb,
      regs.q_raw[2] / bno::kQuaternionLsb, regs.q_raw[3] / bno::kQuaternionLsb));
  ASSERT_TRUE(chip_out.has_value());
  EXPECT_NEAR(chip_out->angular_distance_rad(c.samples.back().q_world_imu), 90 * kDeg, 1 * kDeg);

  const Rotation truth = chip.truth();
  const AnatomicalReadout& last = c.readouts.back();
  EXPECT_LT(last.q_thorax_humerus.angular_distance_rad(truth), 0.5 * kDeg)
      << last.q_thorax_humerus.angular_distance_rad(truth) / kDeg << " deg";
  EXPECT_NEAR(last.isb.plane_rad, 90 * kDeg, 1.0 * kDeg);
  EXPECT_NEAR(last.isb.elevation_rad, 90 * kDeg, 1.0 * kDeg);
  EXPECT_EQ((*source)->status().sensor_calibration, std::optional<std::uint8_t>(3))
      << "a restored profile: calibrated within 0.2 s";
}

// `--port P --rig FILE`: the port from the command line, the rest of the
// BNO055's settings from the rig file's [devices.sensor]; each option given
// on the command line wins over the rig file.
TEST(RigSensor, TheCommandLineWinsOverTheRigFile) {
  TempFolder dir("wins");
  std::ofstream(dir.file("rig_profile.txt")) << "exists\n";
  const std::string rig_path = write_rig(dir.file("rig.toml"),
                                         "[devices.sensor]\n"
                                         "driver = \"bno055\"\n"
                                         "port = \"/dev/ttyRIG\"\n"
                                         "baud = 57600\n"
                                         "mode = \"imu\"\n"
                                         "placement = \"P5\"\n"
                                         "calibration_file = \"rig_profile.txt\"\n");
  SourceOptions port_only;
  port_only.port = "/dev/ttyCLI";
  auto a = resolve_source_options(port_only, rig_path);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  EXPECT_EQ(a->options.port, "/dev/ttyCLI");
  EXPECT_EQ(a->options.baud, 57600);
  EXPECT_EQ(a->options.bno055_mode, "imu");
  EXPECT_EQ(a->options.bno055_placement, "P5");
  EXPECT_EQ(a->options.bno055_profile, dir.file("rig_profile.txt"));

  SourceOptions all = port_only;
  all.hardware = true;  // with a port given, --hardware changes nothing
  all.baud = 9600;
  all.bno055_mode = "ndof";
  all.bno055_placement = "x,-z,y";
  all.bno055_profile = "cli_profile.txt";
  auto b = resolve_source_options(all, rig_path);
  ASSERT_TRUE(b.has_value()) << b.error().message;
  EXPECT_EQ(b->options.port, "/dev/ttyCLI");
  EXPECT_EQ(b->options.baud, 9600);
  EXPECT_EQ(b->options.bno055_mode, "ndof");
  EXPECT_EQ(b->options.bno055_placement, "x,-z,y");
  EXPECT_EQ(b->options.bno055_profile, "cli_profile.txt") << "the command line's, as given";

  SourceOptions hardware;
  hardware.hardware = true;
  auto c = resolve_source_options(hardware, rig_path);
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_EQ(c->options.port, "/dev/ttyRIG");

  // The simulated rig never reads [devices]: a rig file with a bad one
  // still runs the simulated readout.
  const std::string bad = write_rig(dir.file("bad.toml"), "[devices.sensor]\ndriver = \"x\"\n");
  EXPECT_TRUE(resolve_source_options(SourceOptions{}, bad).has_value());
  auto d = resolve_source_options(port_only, bad);
  ASSERT_FALSE(d.has_value());
  EXPECT_NE(d.error().message.find("bad.toml:"), std::string::npos) << d.error().message;
  EXPECT_NE(d.error().message.find("devices.sensor.driver"), std::string::npos)
      << d.error().message;
}

// A rig file without [devices.sensor] and --hardware: an error naming the
// file and the section (the commands exit with status 1:
// tests/apps/readout_cmd_test.cpp).
TEST(RigSensor, HardwareWithoutASensorSectionNamesTheFileAndTheSection) {
  const std::string rig_path = source_path("rigs/gimbal_yxy_maestro.toml");  // servos only
  SourceOptions cli;
  cli.hardware = true;
  auto r = resolve_source_options(cli, rig_path);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::not_found);
  EXPECT_NE(r.error().message.find(rig_path), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("no [devices.sensor] section"), std::string::npos)
      << r.error().message;
}

// The rig file's other drivers: hid takes its hidraw path (empty: the
// first found), bridge its port or else [devices.servos]'s; the BNO055
// settings do not apply to them (a warning).
TEST(RigSensor, HardwareFollowsTheRigFilesDriver) {
  TempFolder dir("drivers");
  auto hid = resolve_source_options(
      [] {
        SourceOptions o;
        o.hardware = true;
        return o;
      }(),
      write_rig(
          dir.file("hid.toml"),
          "[devices.sensor]\ndriver = \"hid\"\nport = \"/dev/hidraw7\"\nplacement = \"P3\"\n"));
  ASSERT_TRUE(hid.has_value()) << hid.error().message;
  EXPECT_EQ(hid->options.hid.value_or("?"), "/dev/hidraw7");
  EXPECT_TRUE(hid->options.port.empty());
  EXPECT_TRUE(hid->options.bno055_placement.empty());
  ASSERT_EQ(hid->warnings.size(), 1U);
  EXPECT_NE(hid->warnings[0].find("placement apply to a BNO055 only"), std::string::npos)
      << hid->warnings[0];

  SourceOptions hw;
  hw.hardware = true;
  auto bridge = resolve_source_options(
      hw, write_rig(dir.file("bridge.toml"),
                    "[devices.servos]\nport = \"/dev/ttyACM3\"\n\n[devices.sensor]\n"
                    "driver = \"bridge\"\n"));
  ASSERT_TRUE(bridge.has_value()) << bridge.error().message;
  EXPECT_EQ(bridge->options.bridge_port, "/dev/ttyACM3");
  auto portless = resolve_source_options(
      hw, write_rig(dir.file("portless.toml"), "[devices.sensor]\ndriver = \"bridge\"\n"));
  ASSERT_FALSE(portless.has_value());
  EXPECT_NE(portless.error().message.find("portless.toml"), std::string::npos);
}

// A calibration_file that is not there yet (before the first save) is left
// out with a warning; it is still where --save-bno055-profile saves by
// default. An explicit --bno055-profile that is not there fails at open.
TEST(RigSensor, AProfileNotSavedYetIsAWarningAndTheDefaultSaveTarget) {
  TempFolder dir("notyet");
  const std::string rig_path = write_rig(dir.file("rig.toml"),
                                         "[devices.sensor]\n"
                                         "driver = \"bno055\"\n"
                                         "port = \"/dev/ttyRIG\"\n"
                                         "calibration_file = \"profiles/chip.txt\"\n");
  SourceOptions cli;
  cli.hardware = true;
  cli.save_bno055_profile = "";
  auto r = resolve_source_options(cli, rig_path);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_TRUE(r->options.bno055_profile.empty());
  ASSERT_EQ(r->warnings.size(), 1U);
  EXPECT_NE(r->warnings[0].find("does not exist yet"), std::string::npos) << r->warnings[0];
  EXPECT_EQ(r->options.save_bno055_profile.value_or("?"), dir.file("profiles/chip.txt"));

  // Without a calibration_file, a save without a file has nowhere to go.
  SourceOptions port;
  port.port = "/dev/ttyCLI";
  port.save_bno055_profile = "";
  auto none = resolve_source_options(port, source_path("rigs/gimbal_yxy.toml"));
  ASSERT_FALSE(none.has_value());
  EXPECT_TRUE(is_usage_error(none.error())) << none.error().message;
}

// GCC 12 at -O3 takes the empty optionals of a freshly made SourceOptions,
// assigned here, for uninitialised (a known false -Wmaybe-uninitialized of
// std::optional<std::string>); the two tests below only assign them.
#pragma GCC diagnostic push
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// The BNO055's options name a BNO055: with another sensor, or the
// simulated rig, they are usage errors (exit status 2 in the commands).
TEST(RigSensor, Bno055OptionsWithoutABno055AreUsageErrors) {
  SourceOptions hid;
  hid.hid = "";
  hid.bno055_placement = "P0";
  auto r = resolve_source_options(hid, source_path("rigs/gimbal_yxy.toml"));
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(is_usage_error(r.error())) << r.error().message;
  EXPECT_NE(r.error().message.find("--bno055-placement"), std::string::npos);
}

// The simulated rig takes no BNO055 option either, and a simulated rig's
// option goes with no device.
TEST(RigSensor, TheSimulatedRigTakesNoBno055Options) {
  SourceOptions simulated;
  simulated.save_bno055_profile = "x.txt";
  auto sim = resolve_source_options(simulated, source_path("rigs/gimbal_yxy.toml"));
  ASSERT_FALSE(sim.has_value());
  EXPECT_TRUE(is_usage_error(sim.error())) << sim.error().message;
  EXPECT_NE(sim.error().message.find("the simulated rig's"), std::string::npos)
      << sim.error().message;
  // A simulated rig's option with --hardware conflicts.
  SourceOptions hw;
  hw.hardware = true;
  hw.sim_options_given = true;
  EXPECT_NE(conflicting_source_options(hw).find("do not apply"), std::string::npos);
}

#pragma GCC diagnostic pop

// --save-bno055-profile: refused while the chip is still calibrating
// (nothing written); once it reports sys 3, the chip's own profile is
// written in the driver's format.
TEST(RigSensor, TheChipsProfileIsSavedOnceItIsCalibrated) {
  sim::wire::Bno055DeviceConfig config;
  config.gyr_calibrated_after_s = 0.2;
  config.acc_calibrated_after_s = 0.3;
  config.mag_calibrated_after_s = 0.4;
  SimulatedChip chip(config);
  TempFolder dir("save");
  const std::string path = dir.file("saved.txt");
  auto source = open_bno055_source(chip.port(), {});
  ASSERT_TRUE(source.has_value()) << source.error().message;
  const Status early = (*source)->save_sensor_profile(path);
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.error().code, ErrorCode::out_of_range);
  EXPECT_NE(early.error().message.find("not"), std::string::npos) << early.error().message;
  EXPECT_FALSE(fs::exists(path));

  ReadoutPipeline pipeline(nominal_mounting(gimbal(), (*source)->up_world(), false));
  (void)collect(**source, pipeline, 0.8);
  ASSERT_EQ((*source)->status().sensor_calibration, std::optional<std::uint8_t>(3));
  const Status st = (*source)->save_sensor_profile(path);
  ASSERT_TRUE(st.ok()) << st.error().message;
  auto saved = bno::load_calibration_file(path);
  ASSERT_TRUE(saved.has_value()) << saved.error().message;
  EXPECT_EQ(bno::encode_profile(*saved), config.learned_profile);
  // The simulated rig keeps no profile.
  auto sim_source = open_simulated_source(gimbal(), {});
  ASSERT_TRUE(sim_source.has_value());
  EXPECT_FALSE((*sim_source)->save_sensor_profile(path).ok());
}

// --- errors ---------------------------------------------------------------------------

/// A pseudo-terminal with nothing behind it: a chip that never answers.
class SilentPty {
 public:
  SilentPty() : fd_(::posix_openpt(O_RDWR | O_NOCTTY)) {
    EXPECT_GE(fd_, 0);
    EXPECT_EQ(::grantpt(fd_), 0);
    EXPECT_EQ(::unlockpt(fd_), 0);
    std::array<char, 128> name{};
    EXPECT_EQ(::ptsname_r(fd_, name.data(), name.size()), 0);
    slave_ = name.data();
  }
  SilentPty(const SilentPty&) = delete;
  SilentPty& operator=(const SilentPty&) = delete;
  SilentPty(SilentPty&&) = delete;
  SilentPty& operator=(SilentPty&&) = delete;
  ~SilentPty() { ::close(fd_); }
  [[nodiscard]] const std::string& slave() const { return slave_; }

 private:
  int fd_;
  std::string slave_;
};

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// "BNO055 on X: no reply to CHIP_ID read ...", not "BNO055 on X: bno055
// on X: ...": the port is named once, by the source.
TEST(RigSensor, DriverErrorsNameThePortOnce) {
  SilentPty pty;
  auto silent = open_bno055_source(pty.slave(), {});
  ASSERT_FALSE(silent.has_value());
  const std::string& m = silent.error().message;
  EXPECT_TRUE(m.starts_with("BNO055 on " + pty.slave() + ": ")) << m;
  EXPECT_EQ(count(m, pty.slave()), 1U) << m;
  EXPECT_EQ(m.find("bno055 on"), std::string::npos) << m;
  EXPECT_NE(m.find("CHIP_ID"), std::string::npos) << m;

  TempFolder dir("errors");
  std::ofstream(dir.file("bad_profile.txt")) << "format bno055-calibration-1\nacc_offset 1 2\n";
  DeviceSourceOptions o;
  o.bno055_profile = dir.file("bad_profile.txt");
  auto bad = open_bno055_source(pty.slave(), o);
  ASSERT_FALSE(bad.has_value());
  EXPECT_TRUE(bad.error().message.starts_with("BNO055 on " + pty.slave() + ": "))
      << bad.error().message;
  EXPECT_NE(bad.error().message.find("bad_profile.txt"), std::string::npos) << bad.error().message;
  EXPECT_EQ(bad.error().message.find("bno055 on"), std::string::npos) << bad.error().message;

  // A port that cannot be opened: the serial port's message names it.
  const std::string missing = dir.file("no_such_port");
  auto gone = open_bno055_source(missing, {});
  ASSERT_FALSE(gone.has_value());
  EXPECT_TRUE(gone.error().message.starts_with("BNO055: ")) << gone.error().message;
  EXPECT_EQ(count(gone.error().message, missing), 1U) << gone.error().message;
}

}  // namespace
}  // namespace swingspin::rig
