// The real BNO055 driver against the simulated BNO055, connected in memory:
// a ByteStream that hands the driver's bytes to the device and its replies
// back (no wire time here: the pty tests in tests/integration model that).
// Both run on one GatedClock, so the driver's reader thread and the device
// see the same simulated time. The expected orientations are built from the
// SimImu's definition (drift about the vertical) and hand-written remap
// matrices, not read back from the simulator.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

#include "bno055_earth.hpp"
#include "gated_clock.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/sim/sim_imu.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"

namespace swingspin::sensor_test {
namespace {

using drivers::Bno055Options;
using drivers::Bno055Sensor;
using drivers::IoResult;
using drivers::IoStatus;
using sim::wire::Bno055Device;
using sim::wire::Bno055DeviceConfig;

/// The driver's side of an in-memory line to a WireDevice.
class DeviceStream final : public drivers::ByteStream, private sim::wire::ReplySink {
 public:
  DeviceStream(sim::wire::WireDevice& device, const Clock& clock, std::atomic<bool>& unplugged)
      : device_(device), clock_(clock), unplugged_(unplugged) {}

  IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    static_cast<void>(timeout_s);
    if (unplugged_.load()) {
      return {IoStatus::link_lost, 0, 0};
    }
    device_.tick(clock_.now_s(), *this);
    const std::size_t n = std::min(buf.size(), input_.size());
    for (std::size_t i = 0; i < n; ++i) {
      buf[i] = input_.front();
      input_.pop_front();
    }
    return {n == buf.size() ? IoStatus::ok : IoStatus::timeout, n, 0};
  }
  IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    static_cast<void>(timeout_s);
    if (unplugged_.load()) {
      return {IoStatus::link_lost, 0, 0};
    }
    const double t = clock_.now_s();
    device_.tick(t, *this);
    for (const std::uint8_t b : bytes) {
      device_.receive(b, t, *this);
    }
    return {IoStatus::ok, bytes.size(), 0};
  }
  IoResult drain() noexcept override { return {}; }
  void flush_input() noexcept override { input_.clear(); }
  [[nodiscard]] int input_waiting() noexcept override {
    return unplugged_.load() ? -1 : static_cast<int>(input_.size());
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }

 private:
  void send(std::span<const std::uint8_t> bytes, double delay_s) override {
    static_cast<void>(delay_s);
    input_.insert(input_.end(), bytes.begin(), bytes.end());
  }
  sim::wire::WireDevice& device_;
  const Clock& clock_;
  std::atomic<bool>& unplugged_;
  std::deque<std::uint8_t> input_;
  std::string name_ = "sim-bno055";
};

constexpr double kDrift_deg_s = 10.0;

struct Loop {
  explicit Loop(const Rotation& q_thorax_imu, const Bno055DeviceConfig& config = {}) {
    sim::SimImuConfig imu_config;
    imu_config.drift_rate_deg_s = kDrift_deg_s;  // the world turns about +Y: the output moves
    auto i = sim::SimImu::on_thorax(clock, q_thorax_imu, imu_config);
    EXPECT_TRUE(i.has_value());
    imu = std::move(i).value();
    device = std::make_unique<Bno055Device>(*imu, config);
  }
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;
  Loop(Loop&&) = delete;
  Loop& operator=(Loop&&) = delete;
  ~Loop() {
    clock.release();
    sensor.reset();
  }

  std::unique_ptr<drivers::ByteStream> stream() {
    ++opens;
    return std::make_unique<DeviceStream>(*device, clock, unplugged);
  }
  void open(const Bno055Options& options = {}) {
    auto s = Bno055Sensor::open(
        stream(), [this]() -> Result<std::unique_ptr<drivers::ByteStream>> { return stream(); },
        clock, options);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    sensor = std::move(s).value();
  }
  /// What the chip reports at time t: the SimImu's q_world_imu (drift
  /// about the world's +Y since 0, then the mounting) in the chip's earth
  /// frame (Z up, Y north: bno055_earth.hpp).
  [[nodiscard]] Rotation truth(double t_s, const Rotation& q_thorax_imu) const {
    return bno055_test::q_earth_world_east() *
           Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitY(),
                                          deg_to_rad(kDrift_deg_s) * t_s) *
           q_thorax_imu;
  }

  GatedClock clock;
  std::unique_ptr<sim::SimImu> imu;
  std::unique_ptr<Bno055Device> device;
  std::atomic<bool> unplugged{false};
  int opens = 0;
  std::unique_ptr<Bno055Sensor> sensor;
};

const Rotation kMount =
    Rotation::from_unit_axis_angle(Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0, deg_to_rad(50.0));

// A fusion update reads the SimImu at most one output period (10 ms) before
// the poll that reports it, and the SimImu sample it takes is up to another
// period old: the drift (10 deg/s) moves at most 0.2 deg in that time.
constexpr double kTolerance_rad = deg_to_rad(0.3);

TEST(Bno055Loop, TheDriverReportsTheSimulatedSensorsOrientation) {
  Loop l(kMount);
  l.open();
  ASSERT_TRUE(l.clock.run_until(1.0));
  const std::optional<OrientationSample> s = l.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_LE(l.clock.now_s() - s->t_s, 0.0101);
  EXPECT_LT(s->q_world_imu.angular_distance_rad(l.truth(s->t_s, kMount)), kTolerance_rad)
      << rad_to_deg(s->q_world_imu.angular_distance_rad(l.truth(s->t_s, kMount))) << " deg";
  EXPECT_EQ(l.device->operating_mode(), 0x0C);
  EXPECT_EQ(l.sensor->fault(), DeviceFault::none);
  // About 100 samples a second, none bad once the fusion has output.
  EXPECT_GE(l.sensor->counters().samples, 90U);
  EXPECT_EQ(l.sensor->counters().bad_replies, 0U);
}

TEST(Bno055Loop, TheRemapFromTheOptionsReachesTheOutput) {
  Loop l(kMount);
  Bno055Options o;
  o.axis_remap = drivers::bno055::placement_remap(drivers::bno055::Placement::p0);
  o.mode = drivers::Bno055FusionMode::imu;
  l.open(o);
  ASSERT_TRUE(l.clock.run_until(0.5));
  EXPECT_EQ(l.device->register_value(0, 0x41), 0x21);
  EXPECT_EQ(l.device->register_value(0, 0x42), 0x04);
  EXPECT_EQ(l.device->operating_mode(), 0x08);
  const std::optional<OrientationSample> s = l.sensor->read();
  ASSERT_TRUE(s.has_value());
  // P0: X' = -y, Y' = x, Z' = z.
  Eigen::Matrix3d p0;
  p0 << 0, 1, 0,  //
      -1, 0, 0,   //
      0, 0, 1;
  const Eigen::Matrix3d expected = l.truth(s->t_s, kMount).matrix() * p0;
  const Eigen::Matrix3d got = s->q_world_imu.matrix();
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 2.0 * kTolerance_rad);
}

TEST(Bno055Loop, CalibrationRisesAndAProfileSavedIsRestoredIntoAFreshChip) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("swingspin_bno055_loop_" + std::to_string(::getpid()) + ".txt");
  {
    Loop l(kMount);
    l.open();
    ASSERT_TRUE(l.clock.run_until(1.0, 0.005));
    EXPECT_LT(l.sensor->read()->calibration.value_or(3), 3);
    ASSERT_TRUE(l.clock.run_until(5.5, 0.005));
    ASSERT_TRUE(l.sensor->read().has_value());
    EXPECT_EQ(l.sensor->read()->calibration, std::optional<std::uint8_t>(3));
    EXPECT_EQ(*l.sensor->calibration(), (drivers::bno055::CalibrationStatus{3, 3, 3, 3}));
    ASSERT_TRUE(l.clock.released([&] { return l.sensor->save_calibration(path); }).ok());
    const auto saved = drivers::bno055::load_calibration_file(path);
    ASSERT_TRUE(saved.has_value()) << saved.error().message;
    EXPECT_EQ(drivers::bno055::encode_profile(*saved), l.device->profile())
        << "the chip's learned profile";
    ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.05));
    EXPECT_EQ(l.sensor->fault(), DeviceFault::none) << "back to fusion after the save";
  }
  Loop fresh(kMount);
  EXPECT_EQ(fresh.device->profile(), (std::array<std::uint8_t, 22>{}));
  Bno055Options o;
  o.calibration_file = path;
  fresh.open(o);
  EXPECT_EQ(fresh.device->profile(), Bno055DeviceConfig{}.learned_profile);
  ASSERT_TRUE(fresh.clock.run_until(fresh.clock.now_s() + 0.3));
  EXPECT_EQ(fresh.sensor->read()->calibration, std::optional<std::uint8_t>(3))
      << "a restored profile calibrates within restored_calibrated_after_s";
  std::filesystem::remove(path);
}

TEST(Bno055Loop, OverRunsAreRetriedWithoutLosingTheStream) {
  Bno055DeviceConfig c;
  c.faults.overrun_every_nth_read = 2;
  Loop l(kMount, c);
  l.open();
  ASSERT_TRUE(l.clock.run_until(0.1));
  bool ever_stale = false;
  while (l.clock.now_s() < 1.0) {
    ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.001));
    ever_stale = ever_stale || l.sensor->stale();
  }
  EXPECT_FALSE(ever_stale);
  const drivers::Bno055Counters k = l.sensor->counters();
  EXPECT_GE(k.overruns, 80U);
  EXPECT_EQ(k.overruns, l.device->counters().overruns_injected);
  EXPECT_GE(k.samples, 80U);
}

TEST(Bno055Loop, AFrozenChipIsFlaggedStaleThreePeriodsAfterItsLastNewSample) {
  Loop l(kMount);
  l.open();
  ASSERT_TRUE(l.clock.run_until(0.5));
  ASSERT_EQ(l.sensor->fault(), DeviceFault::none);
  sim::wire::Bno055DeviceFaults f;
  f.frozen = true;
  l.device->set_faults(f);
  const double frozen_at = l.clock.now_s();
  // The last value the driver sees new arrives at its next poll at the latest.
  double flagged_at = -1.0;
  while (l.clock.now_s() < frozen_at + 0.1 && flagged_at < 0.0) {
    ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.0005, 0.0005));
    if (l.sensor->stale()) {
      flagged_at = l.clock.now_s();
    }
  }
  ASSERT_GT(flagged_at, 0.0) << "never flagged";
  const double last_new_s = l.sensor->newest()->t_s;
  EXPECT_LE(last_new_s, flagged_at);
  EXPECT_GT(flagged_at - frozen_at, 0.020) << "not before three periods of identical output";
  EXPECT_LE(flagged_at - frozen_at, 0.040 + 0.0005)
      << "within three periods of the last change the driver saw (one poll after the freeze)";
  EXPECT_EQ(l.sensor->fault(), DeviceFault::timeout);
  EXPECT_FALSE(l.sensor->read().has_value());
  l.device->set_faults({});
  ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.03));
  EXPECT_EQ(l.sensor->fault(), DeviceFault::none);
}

TEST(Bno055Loop, AnUnpluggedChipIsLinkLostAndReconnectRecoversIt) {
  Loop l(kMount);
  l.open();
  ASSERT_TRUE(l.clock.run_until(0.3));
  l.unplugged = true;
  EXPECT_FALSE(
      l.clock.run_until(0.4, 0.001, [&] { return l.sensor->state() == DeviceState::fault; }));
  EXPECT_EQ(l.sensor->fault(), DeviceFault::link_lost);
  l.unplugged = false;
  // Meanwhile the chip kept its fusion mode; setup puts it through CONFIG again.
  ASSERT_TRUE(l.sensor->reconnect().ok());
  EXPECT_EQ(l.opens, 2);
  ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.1));
  const std::optional<OrientationSample> s = l.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_LT(s->q_world_imu.angular_distance_rad(l.truth(s->t_s, kMount)), kTolerance_rad);
}

TEST(Bno055Loop, AChipThatResetsMidStreamIsDetectedAndReconfigured) {
  Loop l(kMount);
  l.open();
  ASSERT_TRUE(l.clock.run_until(0.3));
  // A brown-out: the chip resets by itself (as if SYS_TRIGGER RST_SYS). The
  // reader is asleep, so the device is the test's to touch.
  struct Drop final : sim::wire::ReplySink {
    void send(std::span<const std::uint8_t>, double) override {}
  } drop;
  for (const std::uint8_t b : std::array<std::uint8_t, 5>{0xAA, 0x00, 0x3F, 0x01, 0x20}) {
    l.device->receive(b, l.clock.now_s(), drop);
  }
  EXPECT_FALSE(
      l.clock.run_until(2.0, 0.002, [&] { return l.sensor->state() == DeviceState::fault; }));
  EXPECT_EQ(l.sensor->fault(), DeviceFault::device_error);
  EXPECT_NE(l.sensor->fault_message().find("left its fusion mode"), std::string::npos)
      << l.sensor->fault_message();
  ASSERT_TRUE(l.sensor->reconnect().ok());
  ASSERT_TRUE(l.clock.run_until(l.clock.now_s() + 0.1));
  EXPECT_TRUE(l.sensor->read().has_value());
  EXPECT_EQ(l.device->operating_mode(), 0x0C);
}

}  // namespace
}  // namespace swingspin::sensor_test
