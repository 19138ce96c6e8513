// The BNO055 driver end to end over the wire: the real Bno055Sensor, through
// libserialport (the test-only pty interposer lets it open the pty), against
// the simulated BNO055 (sim/wire, written from the datasheet) behind a real
// pseudo-terminal served by a WireServer at real time, the device fusing the
// simulated shoulder's humerus IMU. Setup and streaming as the humerus moves,
// an axis remap read back from the chip's registers and seen in the output,
// injected bus over-runs retried, a calibration profile saved from the chip
// and restored into it and into a fresh one, and an unplug that latches
// link_lost until reconnect() brings the stream back. (The in-memory loop of
// tests/sensor_drivers/bno055_loop_test.cpp checks the same on a simulated
// clock; here the bytes cross a pty with the line's wire time.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../sensor_drivers/bno055_earth.hpp"
#include "support/pty_interposer.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "wire_rig.hpp"

namespace swingspin::test {
namespace {

using drivers::Bno055Options;
using drivers::Bno055Sensor;
using ::testing::HasSubstr;
using namespace drivers::bno055;  // NOLINT(google-build-using-namespace): the protocol's names

constexpr double kDeg = std::numbers::pi / 180.0;
/// A still sensor's output against the true orientation: the device's
/// flicker (Bno055DeviceConfig::rest_jitter_deg_rms, 0.02 deg rms on each of
/// three axes: the error angle is 0.02 deg times a chi variable of 3 degrees
/// of freedom) and the 2^-14 rounding of the quaternion (under 0.01 deg).
/// 0.15 deg is 7.5 standard deviations of one axis (7.1 with the rounding):
/// P(exceeded) < 1e-10 a sample.
constexpr double kStillTolerance_rad = 0.15 * kDeg;
/// Hobby servos rest within their 5 us deadband (0.5 deg) of the command,
/// each of the three joints.
constexpr double kDeadbandTolerance_rad = 1.5 * kDeg;

Rotation about(const Eigen::Vector3d& axis, double angle_rad) {
  return Rotation::from_unit_axis_angle(axis, angle_rad);
}

/// The chip reports in the earth frame (datasheet 3.6.5, Table 3-13: Z up,
/// Y north), not the simulator's Y-up world: the world as the chip's earth
/// sees it (its +X east, the simulated chip's default).
const Rotation kEarthWorld = bno055_test::q_earth_world_east();

/// A sample in the simulator's world again.
Rotation in_world(const OrientationSample& s) {
  return kEarthWorld.inverse() * s.q_world_imu;
}

/// The angle of a rotation about +Y (the rotation assumed to be about Y).
double angle_about_y(const Rotation& q) {
  return std::remainder(2.0 * std::atan2(q.y(), q.w()), 2.0 * std::numbers::pi);
}

/// Polls `done` every 2 ms until it holds or `timeout_s` has passed (the
/// generous timeout only matters when something is wrong).
template <class F>
bool eventually(F&& done, double timeout_s = 3.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (done()) {
      return true;
    }
    if (std::chrono::steady_clock::now() > end) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

/// The simulated rig (gimbal_yxy) with a simulated BNO055 on its humerus
/// IMU behind a pty with a stable link, the server running at real time,
/// and the driver opened on it through libserialport.
class BnoOnWire {
 public:
  BnoOnWire() = default;
  BnoOnWire(const BnoOnWire&) = delete;
  BnoOnWire& operator=(const BnoOnWire&) = delete;
  BnoOnWire(BnoOnWire&&) = delete;
  BnoOnWire& operator=(BnoOnWire&&) = delete;
  ~BnoOnWire() { sensor.reset(); }  // the reader stops before the server goes

  /// Call through ASSERT_NO_FATAL_FAILURE.
  void start(const sim::SimConfig& sim_config = {},
             const sim::wire::Bno055DeviceConfig& device_config = {}) {
    auto sim_rig = sim::SimRig::create(load_rig("rigs/gimbal_yxy.toml"), sim_config);
    ASSERT_TRUE(sim_rig) << sim_rig.error().message;
    auto s = sim::wire::WireServer::create(std::move(sim_rig).value());
    ASSERT_TRUE(s) << s.error().message;
    server = std::move(s).value();
    auto d = std::make_unique<sim::wire::Bno055Device>(server->rig().imu(), device_config);
    device_ = d.get();
    link_ = dir_.file("bno055");
    auto added = server->add_device(std::move(d), link_);
    ASSERT_TRUE(added) << added.error().message;
    id = *added;
    ASSERT_TRUE(server->start());
  }

  /// Opens the sensor as an application would (the port through
  /// libserialport, the same opener for reconnect()), checking that the
  /// port is libserialport's and that libserialport went through the
  /// interposer. Call through ASSERT_NO_FATAL_FAILURE.
  void open(const Bno055Options& options = {}) {
    const int before = pty_interposer_emulated_calls();
    auto stream = opener()();
    ASSERT_TRUE(stream) << stream.error().message;
    ASSERT_EQ(backends->size(), 1U);
    EXPECT_EQ(backends->back(), "libserialport");
    EXPECT_GT(pty_interposer_emulated_calls(), before) << "libserialport opened the pty itself?";
    auto s = Bno055Sensor::open(std::move(stream).value(), opener(), clock, options);
    ASSERT_TRUE(s) << s.error().message;
    sensor = std::move(s).value();
  }

  /// Opens the stable link with the libserialport backend, recording each
  /// port's backend.
  [[nodiscard]] drivers::ByteStreamOpener opener() const {
    return [port = link_, log = backends]() -> Result<std::unique_ptr<drivers::ByteStream>> {
      drivers::SerialOptions so;
      so.port = port;
      so.baud = 115200;
      so.backend = drivers::SerialBackend::libserialport;
      auto p = drivers::open_serial(so);
      if (!p) {
        return p.error();
      }
      log->emplace_back((*p)->backend());
      return std::unique_ptr<drivers::ByteStream>(std::move(p).value());
    };
  }

  /// f(SimRig&, Bno055Device&) between two steps of the server.
  template <class F>
  decltype(auto) with_device(F&& f) {
    return server->with_rig([&](sim::SimRig& rig) { return f(rig, *device_); });
  }

  /// The first good sample that arrived after `t_s` (the sensor's clock),
  /// nullopt if none comes within the timeout.
  std::optional<OrientationSample> sample_after(double t_s, double timeout_s = 2.0) const {
    std::optional<OrientationSample> s;
    eventually(
        [&] {
          s = sensor->read();
          return s && s->t_s > t_s;
        },
        timeout_s);
    return s && s->t_s > t_s ? s : std::nullopt;
  }

  /// Waits until the humerus has stood still for 60 ms of rig time (a
  /// servo at rest in its deadband does not move at all; rig time, so that
  /// a server starved of the CPU does not look like a still arm) and
  /// returns its pose.
  std::optional<Rotation> pose_once_still(double timeout_s = 3.0) const {
    std::optional<std::pair<double, Rotation>> since;  // rig time, pose
    std::optional<Rotation> still;
    eventually(
        [&] {
          const auto [t, pose] = server->with_rig([](sim::SimRig& r) {
            return std::pair{r.clock().now_s(), r.model().q_thorax_humerus()};
          });
          if (!since || pose.angular_distance_rad(since->second) > 1e-9) {
            since = {t, pose};
          } else if (t - since->first >= 0.060) {
            still = pose;
            return true;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          return false;
        },
        timeout_s);
    return still;
  }

  /// Waits until `n` new samples in a row show `pose` to within the chip's
  /// flicker (the first may still show the arm before it came to rest).
  ::testing::AssertionResult reports(const Rotation& pose, int n = 5,
                                     double timeout_s = 2.0) const {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    double t_s = clock.now_s();
    int in_a_row = 0;
    double last_deg = -1.0;
    while (in_a_row < n) {
      const std::optional<OrientationSample> s = sample_after(t_s);
      if (!s) {
        return ::testing::AssertionFailure() << "the stream stopped";
      }
      t_s = s->t_s;
      last_deg = in_world(*s).angular_distance_rad(pose) / kDeg;
      in_a_row = last_deg * kDeg < kStillTolerance_rad ? in_a_row + 1 : 0;
      if (in_a_row < n && std::chrono::steady_clock::now() > end) {
        return ::testing::AssertionFailure()
               << "the sensor did not settle on the pose: the last sample " << last_deg
               << " deg from it";
      }
    }
    return ::testing::AssertionSuccess();
  }

  /// Commands the servos to `angles` (joint angles, the rig's order).
  void command(const JointAngles& angles) const {
    server->with_rig([&](sim::SimRig& r) {
      ServoBus::Units units{};
      for (std::size_t i = 0; i < 3; ++i) {
        units[i] = r.rig().joints[i].servo.to_units(angles[i]);
      }
      if (r.bus().state() != DeviceState::active) {
        EXPECT_TRUE(r.bus().activate(r.bus().actual_units()));
      }
      EXPECT_TRUE(r.bus().write_targets(units));
    });
  }

  // In order of construction: the folder of the link outlives the server,
  // the clock the sensor (which the destructor resets first anyway).
 private:
  LinkDir dir_;
  std::string link_;

 public:
  std::unique_ptr<sim::wire::WireServer> server;
  sim::wire::DeviceId id = 0;
  std::shared_ptr<std::vector<std::string>> backends = std::make_shared<std::vector<std::string>>();
  drivers::SystemClock clock;
  std::unique_ptr<Bno055Sensor> sensor;

 private:
  sim::wire::Bno055Device* device_ = nullptr;  // owned by the server
};

TEST(Bno055Wire, SetupAndStreamingFollowTheHumerusImuAsTheArmMoves) {
  BnoOnWire w;
  sim::SimConfig sim_config;
  // A quarter of the rated speed: the humerus turns at most 100 deg/s, so
  // the latency bound below is some degrees.
  sim_config.speed_factor = 0.25;
  ASSERT_NO_FATAL_FAILURE(w.start(sim_config));
  ASSERT_NO_FATAL_FAILURE(w.open());
  // Setup configured the chip: NDOF, SI units, the identity remap.
  w.with_device([](sim::SimRig&, sim::wire::Bno055Device& d) {
    EXPECT_EQ(d.operating_mode(), 0x0C) << "NDOF";
    EXPECT_EQ(d.register_value(0, reg::unit_sel), 0x06) << "m/s^2, rad/s, rad, Celsius, Windows";
    EXPECT_EQ(d.register_value(0, reg::pwr_mode), 0x00) << "normal power";
    EXPECT_EQ(d.register_value(0, reg::axis_map_config), 0x24);
    EXPECT_EQ(d.register_value(0, reg::axis_map_sign), 0x00);
  });

  // At rest at the zero pose: the world's identity as the earth frame sees
  // it, to within the chip's flicker.
  std::optional<OrientationSample> s = w.sample_after(w.clock.now_s());
  ASSERT_TRUE(s.has_value()) << "no sample";
  EXPECT_LT(s->q_world_imu.angular_distance_rad(kEarthWorld), kStillTolerance_rad)
      << s->q_world_imu.angular_distance_rad(kEarthWorld) / kDeg << " deg";
  EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
  // The first polls after the switch to fusion may find the output still
  // zero (the chip's first fusion output comes 10 ms into the mode): bad
  // samples, skipped. Once it streams, there are no more.
  const std::uint64_t bad_at_start = w.sensor->counters().bad_samples;
  EXPECT_LE(bad_at_start, 2U);

  // The plane of elevation turns 0 -> 60 deg (the arm hanging: a turn about
  // thorax Y, monotonic). While it moves, the newest sample (read in one
  // step of the server with the humerus's pose) never leads the humerus,
  // and lags it by at most what the arm turns in the sample's latency: the
  // SimImu's 10 ms grid and the fusion's 10 ms grid (the pose the chip
  // reports is up to 20 ms older than the poll that reads it), the poll's
  // 33 bytes on the wire (2.9 ms), the sample's age since it arrived, and
  // 150 ms for the server and the driver's reader to be scheduled on a busy
  // machine. (On a quiet one the worst lag is about 1.5 deg, 15 ms; with
  // two CPU hogs on two cores up to 8 deg was seen.)
  constexpr double kSpeed_rad_s = 100.0 * kDeg;
  constexpr double kLatency_s = 0.010 + 0.010 + 0.003 + 0.150;
  const double target = 60.0 * kDeg;
  w.command({target, 0.0, 0.0});
  int checks = 0;
  int mid_motion = 0;
  std::vector<double> sample_times;
  double worst_lag_deg = 0.0;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  for (;;) {
    struct Seen {
      Rotation pose = Rotation::identity();
      std::optional<OrientationSample> sample;
      double age_s = 0.0;
    };
    const Seen seen = w.server->with_rig([&](sim::SimRig& r) {
      const std::optional<OrientationSample> newest = w.sensor->newest();
      return Seen{r.model().q_thorax_humerus(), newest,
                  newest ? w.clock.now_s() - newest->t_s : 0.0};
    });
    const double now_rad = angle_about_y(seen.pose);
    if (now_rad > target - 1.0 * kDeg || std::chrono::steady_clock::now() > give_up) {
      break;
    }
    ASSERT_TRUE(seen.sample.has_value());
    const Rotation got = in_world(*seen.sample);
    const double got_rad = angle_about_y(got);
    EXPECT_LT(got.angular_distance_rad(about(Eigen::Vector3d::UnitY(), got_rad)),
              kStillTolerance_rad)
        << "a turn about the vertical only";
    const double lag_rad = now_rad - got_rad;
    const double allowed_rad = kSpeed_rad_s * (seen.age_s + kLatency_s) + kStillTolerance_rad;
    EXPECT_GT(lag_rad, -kStillTolerance_rad)
        << "the sensor leads the arm by " << -lag_rad / kDeg << " deg";
    EXPECT_LT(lag_rad, allowed_rad)
        << "the sensor lags the arm by " << lag_rad / kDeg << " deg (allowed " << allowed_rad / kDeg
        << " for a sample " << seen.age_s * 1000 << " ms old)";
    worst_lag_deg = std::max(worst_lag_deg, lag_rad / kDeg);
    if (sample_times.empty() || sample_times.back() != seen.sample->t_s) {
      sample_times.push_back(seen.sample->t_s);
    }
    ++checks;
    if (now_rad > 5.0 * kDeg && now_rad < target - 5.0 * kDeg) {
      ++mid_motion;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(mid_motion, 10) << "checked while the arm moved (" << checks << " checks)";
  EXPECT_GE(sample_times.size(), 10U) << "new samples kept coming during the motion";
  RecordProperty("worst_lag_deg", std::to_string(worst_lag_deg));

  // At rest again, at 60 deg and then at a pose of all three joints: the
  // sensor reports the humerus's pose to within the chip's flicker, and the
  // pose is the commanded one to within the servos' deadband.
  const std::vector<std::pair<JointAngles, Rotation>> poses{
      {{target, 0.0, 0.0}, about(Eigen::Vector3d::UnitY(), target)},
      {{30.0 * kDeg, -60.0 * kDeg, 20.0 * kDeg},
       about(Eigen::Vector3d::UnitY(), 30.0 * kDeg) *
           about(Eigen::Vector3d::UnitX(), -60.0 * kDeg) *
           about(Eigen::Vector3d::UnitY(), 20.0 * kDeg)}};
  for (const auto& [angles, commanded] : poses) {
    w.command(angles);
    const std::optional<Rotation> pose = w.pose_once_still();
    ASSERT_TRUE(pose.has_value()) << "the arm never came to rest";
    EXPECT_LT(pose->angular_distance_rad(commanded), kDeadbandTolerance_rad);
    EXPECT_TRUE(w.reports(*pose));
  }
  const drivers::Bno055Counters k = w.sensor->counters();
  EXPECT_GT(k.samples, 100U);
  EXPECT_EQ(k.overruns, 0U);
  EXPECT_EQ(k.bad_samples, bad_at_start);
  EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
  EXPECT_EQ(w.server->thread_error(), std::nullopt);
}

TEST(Bno055Wire, AnAxisRemapIsWrittenToTheChipAndTheOutputIsInTheRemappedFrame) {
  BnoOnWire w;
  sim::SimConfig sim_config;
  const JointAngles pose_angles{30.0 * kDeg, -45.0 * kDeg, 20.0 * kDeg};
  sim_config.initial_angles_rad = pose_angles;  // still, at a pose with no symmetry
  ASSERT_NO_FATAL_FAILURE(w.start(sim_config));
  Bno055Options o;
  o.axis_remap = placement_remap(Placement::p6);
  o.mode = drivers::Bno055FusionMode::imu;
  ASSERT_NO_FATAL_FAILURE(w.open(o));
  // Datasheet Table 3-8, P6: AXIS_MAP_CONFIG 0x21 (X' <- y, Y' <- x,
  // Z' <- z), AXIS_MAP_SIGN 0x07 (all three negative).
  const Rotation pose = w.with_device([](sim::SimRig& r, sim::wire::Bno055Device& d) {
    EXPECT_EQ(d.register_value(0, reg::axis_map_config), 0x21);
    EXPECT_EQ(d.register_value(0, reg::axis_map_sign), 0x07);
    EXPECT_EQ(d.operating_mode(), 0x08) << "IMU";
    return r.model().q_thorax_humerus();
  });
  const Rotation expected_pose = about(Eigen::Vector3d::UnitY(), pose_angles[0]) *
                                 about(Eigen::Vector3d::UnitX(), pose_angles[1]) *
                                 about(Eigen::Vector3d::UnitY(), pose_angles[2]);
  EXPECT_LT(pose.angular_distance_rad(expected_pose), 1e-9);
  // X' = -y, Y' = -x, Z' = -z: the remapped axes in chip coordinates are
  // the columns.
  Eigen::Matrix3d p6;
  p6 << 0, -1, 0,  //
      -1, 0, 0,    //
      0, 0, -1;
  const Result<Rotation> q_chip_remapped = Rotation::from_matrix(p6);
  ASSERT_TRUE(q_chip_remapped) << q_chip_remapped.error().message;
  const Rotation expected = kEarthWorld * pose * *q_chip_remapped;
  const std::optional<OrientationSample> s = w.sample_after(w.clock.now_s());
  ASSERT_TRUE(s.has_value()) << "no sample";
  EXPECT_LT(s->q_world_imu.angular_distance_rad(expected), kStillTolerance_rad)
      << s->q_world_imu.angular_distance_rad(expected) / kDeg << " deg from the remapped pose";
  EXPECT_GT(s->q_world_imu.angular_distance_rad(kEarthWorld * pose), 170.0 * kDeg)
      << "P6 turns the frame half round: not the chip's own frame";
  EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
}

TEST(Bno055Wire, InTheChipsOwnAxesTheOutputIsTheSameWhateverThePlacement) {
  // The chip strapped the same way, configured with the identity remap
  // (P1) on one run and with P6 and another remap on the next: read in the
  // chip's own axes (Bno055OutputAxes::chip), all three report the same
  // orientation, the remapped ones are turned back by the driver; read as
  // the chip reports them, they differ by the remap.
  const JointAngles pose_angles{30.0 * kDeg, -45.0 * kDeg, 20.0 * kDeg};
  std::vector<Rotation> chip_axes;
  std::vector<Rotation> as_reported;
  for (const AxisRemap remap : {placement_remap(Placement::p1), placement_remap(Placement::p6),
                                *drivers::bno055::parse_axis_remap("y,z,x")}) {
    for (const drivers::Bno055OutputAxes axes :
         {drivers::Bno055OutputAxes::chip, drivers::Bno055OutputAxes::remapped}) {
      BnoOnWire w;
      sim::SimConfig sim_config;
      sim_config.initial_angles_rad = pose_angles;  // still
      ASSERT_NO_FATAL_FAILURE(w.start(sim_config));
      Bno055Options o;
      o.axis_remap = remap;
      o.output_axes = axes;
      o.mode = drivers::Bno055FusionMode::imu;
      ASSERT_NO_FATAL_FAILURE(w.open(o));
      const std::optional<OrientationSample> s = w.sample_after(w.clock.now_s());
      ASSERT_TRUE(s.has_value()) << "no sample";
      (axes == drivers::Bno055OutputAxes::chip ? chip_axes : as_reported).push_back(s->q_world_imu);
    }
  }
  ASSERT_EQ(chip_axes.size(), 3U);
  for (std::size_t k = 1; k < 3; ++k) {
    // Two still samples, each within the flicker tolerance of the truth.
    EXPECT_LT(chip_axes[k].angular_distance_rad(chip_axes[0]), 2.0 * kStillTolerance_rad)
        << "remap " << k << ": " << chip_axes[k].angular_distance_rad(chip_axes[0]) / kDeg
        << " deg from the chip read with the identity remap";
    EXPECT_GT(as_reported[k].angular_distance_rad(as_reported[0]), 90.0 * kDeg)
        << "remap " << k << " as reported is another frame";
  }
  EXPECT_LT(as_reported[0].angular_distance_rad(chip_axes[0]), 2.0 * kStillTolerance_rad)
      << "with the identity remap both are the chip's axes";
}

TEST(Bno055Wire, BusOverRunsAreRetriedAndCountedAndTheSamplesKeepComing) {
  BnoOnWire w;
  sim::wire::Bno055DeviceConfig c;
  c.faults.overrun_every_nth_read = 3;  // setup's reads too
  ASSERT_NO_FATAL_FAILURE(w.start({}, c));
  ASSERT_NO_FATAL_FAILURE(w.open());
  ASSERT_TRUE(w.sample_after(w.clock.now_s()).has_value()) << "no sample";
  const drivers::Bno055Counters at_start = w.sensor->counters();
  EXPECT_GE(at_start.overruns, 1U) << "setup met over-runs and retried them";
  // Streaming until the device has over-run 15 reads (some 45 polls, every
  // third read over-run): a count to reach, not a time to wait.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (w.with_device([](sim::SimRig&, sim::wire::Bno055Device& d) {
    return d.counters().overruns_injected;
  }) < 15 &&
         std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::optional<OrientationSample> s = w.sample_after(w.clock.now_s());
  ASSERT_TRUE(s.has_value()) << "the stream stopped";
  EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
  // Both sides' counts in one step of the server: the driver has counted
  // every EE 07 the device sent but at most the one it is reading now.
  struct Counts {
    drivers::Bno055Counters driver;
    sim::wire::Bno055Device::Counters device;
  };
  const Counts n = w.with_device([&](sim::SimRig&, sim::wire::Bno055Device& d) {
    return Counts{w.sensor->counters(), d.counters()};
  });
  EXPECT_GE(n.device.overruns_injected, 15U) << "a third of some 45 polls";
  EXPECT_EQ(n.device.status_replies[0x07], n.device.overruns_injected)
      << "no over-run of a mode switch: setup waits the datasheet's switching times";
  EXPECT_LE(n.driver.overruns, n.device.overruns_injected);
  EXPECT_GE(n.driver.overruns + 1, n.device.overruns_injected) << "every over-run counted";
  // Each over-run retried (the one being read now perhaps not yet), and
  // nothing else needed a retry.
  EXPECT_GE(n.driver.retries + 1, n.driver.overruns);
  EXPECT_LE(n.driver.retries, n.driver.overruns + n.driver.timeouts + n.driver.bad_replies);
  // The retries recover each poll: a sample for nearly every poll of the
  // some 45 (25 is little more than half).
  EXPECT_GE(n.driver.samples - at_start.samples, 25U);
  EXPECT_EQ(n.driver.bad_samples, at_start.bad_samples) << "none once streaming";
}

TEST(Bno055Wire, ACalibrationSavedFromTheChipIsRestoredIntoItAndIntoAFreshChip) {
  LinkDir files;
  const std::string saved = files.file("calibration.txt");
  const std::string other = files.file("other.txt");
  // The learned profile of Bno055DeviceConfig, decoded by hand (little
  // endian, signed): what the chip holds once it has calibrated itself.
  CalibrationProfile learned;
  learned.acc_offset = {-10, 28, -30};
  learned.mag_offset = {331, -100, 560};
  learned.gyr_offset = {-2, 1, 0};
  learned.acc_radius = 1000;
  learned.mag_radius = 812;
  {
    BnoOnWire w;
    sim::wire::Bno055DeviceConfig c;
    // A chip that calibrates itself in 0.3 s rather than 5 s.
    c.gyr_calibrated_after_s = 0.1;
    c.acc_calibrated_after_s = 0.2;
    c.mag_calibrated_after_s = 0.3;
    ASSERT_NO_FATAL_FAILURE(w.start({}, c));
    ASSERT_NO_FATAL_FAILURE(w.open());
    ASSERT_TRUE(eventually([&] {
      return w.sensor->calibration() == std::optional<CalibrationStatus>({3, 3, 3, 3});
    })) << "CALIB_STAT never reached 3 3 3 3";
    ASSERT_TRUE(w.with_device([&](sim::SimRig&, sim::wire::Bno055Device& d) {
      return d.profile() == c.learned_profile;
    })) << "the chip holds its learned profile";
    // Save: the profile read from the chip's registers, in the file.
    const Status save = w.sensor->save_calibration(saved);
    ASSERT_TRUE(save) << save.error().message;
    const Result<CalibrationProfile> in_file = load_calibration_file(saved);
    ASSERT_TRUE(in_file) << in_file.error().message;
    EXPECT_EQ(*in_file, learned);
    std::ifstream file(saved);
    std::stringstream text;
    text << file.rdbuf();
    EXPECT_THAT(text.str(), HasSubstr("CALIB_STAT at save: sys 3 gyr 3 acc 3 mag 3"));
    // Back to fusion, streaming.
    EXPECT_TRUE(w.sample_after(w.clock.now_s()).has_value()) << "the stream did not resume";
    EXPECT_EQ(
        w.with_device([](sim::SimRig&, sim::wire::Bno055Device& d) { return d.operating_mode(); }),
        0x0C);

    // Load another profile into the running chip, then the saved one back.
    CalibrationProfile changed = learned;
    changed.acc_offset = {1, -2, 3};
    changed.mag_radius = 700;
    ASSERT_TRUE(save_calibration_file(other, changed, std::nullopt));
    for (const auto& [path, profile] : {std::pair{other, changed}, std::pair{saved, learned}}) {
      const Status load = w.sensor->load_calibration(path);
      ASSERT_TRUE(load) << load.error().message;
      const std::array<std::uint8_t, kProfileBytes> bytes = encode_profile(profile);
      EXPECT_TRUE(w.with_device([&bytes](sim::SimRig&, sim::wire::Bno055Device& d) {
        return d.profile() == bytes;
      })) << path;
      // A new sample: the chip is back in fusion (SYS_STATUS 5), in NDOF.
      EXPECT_TRUE(w.sample_after(w.clock.now_s()).has_value()) << "the stream did not resume";
      EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
      EXPECT_EQ(w.with_device(
                    [](sim::SimRig&, sim::wire::Bno055Device& d) { return d.operating_mode(); }),
                0x0C);
    }
  }
  // A fresh chip (all-zero profile, 5 s to calibrate by itself) gets the
  // saved profile at setup and is calibrated within its
  // restored_calibrated_after_s (0.2 s).
  BnoOnWire fresh;
  ASSERT_NO_FATAL_FAILURE(fresh.start());
  ASSERT_TRUE(fresh.with_device([](sim::SimRig&, sim::wire::Bno055Device& d) {
    return d.profile() == std::array<std::uint8_t, kProfileBytes>{};
  }));
  Bno055Options o;
  o.calibration_file = saved;
  ASSERT_NO_FATAL_FAILURE(fresh.open(o));
  fresh.with_device([](sim::SimRig&, sim::wire::Bno055Device& d) {
    EXPECT_EQ(d.profile(), sim::wire::Bno055DeviceConfig{}.learned_profile);
  });
  // (Within the 3 s wait, short of the 5 s it would take by itself.)
  ASSERT_TRUE(eventually([&] {
    const std::optional<OrientationSample> s = fresh.sensor->read();
    return s && s->calibration == std::optional<std::uint8_t>(3);
  })) << "a restored chip calibrates in 0.2 s";
}

TEST(Bno055Wire, AnUnplugLatchesLinkLostAndReconnectBringsTheStreamBack) {
  BnoOnWire w;
  ASSERT_NO_FATAL_FAILURE(w.start());
  ASSERT_NO_FATAL_FAILURE(w.open());
  ASSERT_TRUE(w.sample_after(w.clock.now_s()).has_value());
  // The cable goes 50 ms from now, mid-stream.
  ASSERT_TRUE(w.server->disconnect_at(w.id, w.server->now_s() + 0.05));
  ASSERT_TRUE(eventually([&] { return w.sensor->state() == DeviceState::fault; }))
      << "the unplug went unnoticed";
  EXPECT_FALSE(w.server->connected(w.id));
  EXPECT_EQ(w.sensor->fault(), DeviceFault::link_lost);
  EXPECT_THAT(w.sensor->fault_message(), HasSubstr("link lost"));
  EXPECT_FALSE(w.sensor->read().has_value()) << "no sample while the link is lost";
  // Latched: it stays so, and the chip, still powered, keeps its mode.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(w.sensor->fault(), DeviceFault::link_lost);
  w.with_device(
      [](sim::SimRig&, sim::wire::Bno055Device& d) { EXPECT_EQ(d.operating_mode(), 0x0C); });
  // While it is away, reconnect() fails and says why; still link_lost.
  const Status away = w.sensor->reconnect();
  ASSERT_FALSE(away);
  EXPECT_THAT(away.error().message, HasSubstr("reopen failed"));
  EXPECT_EQ(w.sensor->fault(), DeviceFault::link_lost);
  // Plugged back in: reconnect() opens the port again (through
  // libserialport), sets the chip up again, and the samples come back.
  ASSERT_TRUE(w.server->reconnect_now(w.id));
  const int before = pty_interposer_emulated_calls();
  const double reconnect_at = w.clock.now_s();
  const Status back = w.sensor->reconnect();
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_GT(pty_interposer_emulated_calls(), before);
  EXPECT_THAT(*w.backends, ::testing::ElementsAre("libserialport", "libserialport"));
  // The sample from before the unplug is never handed out as current.
  const std::optional<OrientationSample> first = w.sensor->read();
  EXPECT_TRUE(!first || first->t_s > reconnect_at) << "a sample from before the unplug";
  const std::optional<OrientationSample> s = w.sample_after(w.clock.now_s());
  ASSERT_TRUE(s.has_value()) << "no samples after the reconnect";
  EXPECT_EQ(w.sensor->fault(), DeviceFault::none);
  EXPECT_LT(s->q_world_imu.angular_distance_rad(kEarthWorld), kStillTolerance_rad);
  EXPECT_EQ(w.sensor->state(), DeviceState::inactive) << "streaming";
  w.with_device(
      [](sim::SimRig&, sim::wire::Bno055Device& d) { EXPECT_EQ(d.operating_mode(), 0x0C); });
}

}  // namespace
}  // namespace swingspin::test
