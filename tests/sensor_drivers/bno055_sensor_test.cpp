// Bno055Sensor against a scripted chip on a MemoryStream: the exact bytes
// of the setup (datasheet BST-BNO055-DS000 sections 3.3, 3.4, 4.7) and its
// delays (Table 3-6), retries on over-run and timeout, clear errors,
// streaming, staleness, faults, reconnection and the calibration profile.
// Time is a GatedClock, so the reader thread runs in lockstep with the test.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include <unistd.h>
#include <Eigen/Geometry>

#include "gated_clock.hpp"
#include "scripted_chip.hpp"
#include "support/allocation_counter.hpp"
#include "support/memory_stream.hpp"
#include "swingspin/drivers/bno055.hpp"

namespace swingspin::sensor_test {
namespace {

using drivers::Bno055Options;
using drivers::Bno055Sensor;
using test::MemoryStream;

constexpr double kPeriod = 0.01;

struct Harness {
  GatedClock clock;
  ScriptedChip chip{clock};
  MemoryStream* stream = nullptr;  // owned by the sensor
  int opens = 0;
  std::unique_ptr<Bno055Sensor> sensor;

  Harness() = default;
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;
  Harness(Harness&&) = delete;
  Harness& operator=(Harness&&) = delete;
  ~Harness() {
    clock.release();
    sensor.reset();
  }

  std::unique_ptr<drivers::ByteStream> make_stream() {
    auto s = std::make_unique<MemoryStream>(chip.responder());
    stream = s.get();
    ++opens;
    return s;
  }

  Result<std::unique_ptr<Bno055Sensor>> try_open(const Bno055Options& options = {}) {
    return Bno055Sensor::open(
        make_stream(),
        [this]() -> Result<std::unique_ptr<drivers::ByteStream>> { return make_stream(); }, clock,
        options);
  }

  /// For run_until: the reader has stopped on a latched fault.
  std::function<bool()> faulted() {
    return [this] { return sensor->state() == DeviceState::fault; };
  }

  void open(const Bno055Options& options = {}) {
    auto r = try_open(options);
    ASSERT_TRUE(r.has_value()) << r.error().message;
    sensor = std::move(r).value();
    // The reader has made its first poll and sleeps: the test may touch the
    // scripted chip.
    ASSERT_TRUE(clock.settle());
  }
};

TEST(Bno055Sensor, SetupSendsTheDatasheetSequenceWithItsModeSwitchDelays) {
  Harness h;
  h.open();
  // Requests before the first poll, written out by hand from section 4.7
  // and Table 4-2.
  const std::vector<Bytes> expected{
      {0xAA, 0x01, 0x00, 0x01},              // read CHIP_ID
      {0xAA, 0x00, 0x3D, 0x01, 0x00},        // OPR_MODE = CONFIG
      {0xAA, 0x00, 0x07, 0x01, 0x00},        // PAGE_ID = 0
      {0xAA, 0x00, 0x3B, 0x01, 0x06},        // UNIT_SEL: m/s^2, rad/s, rad, Celsius, Windows
      {0xAA, 0x00, 0x3E, 0x01, 0x00},        // PWR_MODE normal
      {0xAA, 0x00, 0x41, 0x02, 0x24, 0x00},  // AXIS_MAP_CONFIG/SIGN: P1 (identity)
      {0xAA, 0x01, 0x41, 0x02},              // read them back
      {0xAA, 0x00, 0x3D, 0x01, 0x0C},        // OPR_MODE = NDOF
      {0xAA, 0x01, 0x3D, 0x01},              // read OPR_MODE back
  };
  ASSERT_TRUE(h.clock.settle()) << "the reader has made its first poll";
  ASSERT_GE(h.chip.log.size(), expected.size() + 1);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(h.chip.log[i].second, expected[i]) << "request " << i;
  }
  // The first poll: QUA_Data_w_LSB .. SYS_ERR, 27 bytes.
  EXPECT_EQ(h.chip.log[expected.size()].second, (Bytes{0xAA, 0x01, 0x20, 0x1B}));
  // Table 3-6: nothing is sent for 19 ms after entering CONFIG from an
  // unknown (possibly fusion) mode, nor for 7 ms after entering NDOF.
  EXPECT_GE(h.chip.log[2].first - h.chip.log[1].first, 0.019 - 1e-12);
  EXPECT_GE(h.chip.log[8].first - h.chip.log[7].first, 0.007 - 1e-12);
  EXPECT_EQ(h.chip.opr_mode, 0x0C);
}

TEST(Bno055Sensor, ImuModeAndARemapAreWrittenAsConfigured) {
  Harness h;
  Bno055Options o;
  o.mode = drivers::Bno055FusionMode::imu;
  o.axis_remap = drivers::bno055::placement_remap(drivers::bno055::Placement::p0);
  h.open(o);
  const std::vector<Bytes> r = h.chip.requests();
  EXPECT_EQ(r[5], (Bytes{0xAA, 0x00, 0x41, 0x02, 0x21, 0x04}));  // Table 3-8, P0
  EXPECT_EQ(r[7], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x08}));        // IMU
}

TEST(Bno055Sensor, ChipAxesTurnTheRemappedOutputBackIntoTheChipsOwnAxes) {
  // Remap "y,z,x": the reported X' is the chip's y, Y' its z, Z' its x
  // (section 3.4). The scripted chip reports a fused orientation Q of the
  // remapped frame: 60 deg about Z'.
  const auto remap = drivers::bno055::parse_axis_remap("y,z,x");
  ASSERT_TRUE(remap.has_value()) << remap.error().message;
  const std::array<std::int16_t, 4> raw = {14189, 0, 0, 8192};
  const Eigen::Quaterniond q_raw(14189.0 / 16384.0, 0.0, 0.0, 8192.0 / 16384.0);
  const Rotation q_world_remapped = Rotation::from_unit(q_raw.normalized());
  std::optional<OrientationSample> as_reported;
  std::optional<OrientationSample> in_chip_axes;
  for (const drivers::Bno055OutputAxes axes :
       {drivers::Bno055OutputAxes::remapped, drivers::Bno055OutputAxes::chip}) {
    Harness h;
    h.chip.poll = poll_block(raw);
    Bno055Options o;
    o.axis_remap = *remap;
    o.output_axes = axes;
    h.open(o);
    ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
    (axes == drivers::Bno055OutputAxes::chip ? in_chip_axes : as_reported) = h.sensor->read();
  }
  ASSERT_TRUE(as_reported.has_value());
  ASSERT_TRUE(in_chip_axes.has_value());
  EXPECT_LT(as_reported->q_world_imu.angular_distance_rad(q_world_remapped), 1e-3)
      << "the default is what the chip reports";
  // From first principles: a chip axis seen in the world is the same
  // vector whichever frame carries it. The chip's x is Z' = (0, 0, 1) in
  // remapped coordinates, its y is X', its z is Y'.
  const std::array<std::pair<Eigen::Vector3d, Eigen::Vector3d>, 3> chip_axis_in_remapped = {{
      {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()},
      {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()},
      {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY()},
  }};
  for (const auto& [in_chip, in_remapped] : chip_axis_in_remapped) {
    EXPECT_LT((in_chip_axes->q_world_imu * in_chip - q_world_remapped * in_remapped).norm(), 1e-3)
        << in_chip.transpose();
  }
  // And as the matrix whose columns are the remapped axes in chip
  // coordinates: q_world_chip = q_world_remapped * M^-1.
  Eigen::Matrix3d m;
  m << 0, 0, 1,  //
      1, 0, 0,   //
      0, 1, 0;
  const Result<Rotation> q_chip_remapped = Rotation::from_matrix(m);
  ASSERT_TRUE(q_chip_remapped.has_value()) << q_chip_remapped.error().message;
  EXPECT_LT(
      in_chip_axes->q_world_imu.angular_distance_rad(q_world_remapped * q_chip_remapped->inverse()),
      1e-3);
}

TEST(Bno055Sensor, ChipAxesWithTheIdentityRemapChangeNothing) {
  Harness h;
  h.chip.poll = poll_block({14189, 0, 0, 8192});
  Bno055Options o;
  o.output_axes = drivers::Bno055OutputAxes::chip;
  h.open(o);
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  const std::optional<OrientationSample> s = h.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->q_world_imu.w(), std::cos(M_PI / 6.0), 1e-4);
  EXPECT_NEAR(s->q_world_imu.z(), std::sin(M_PI / 6.0), 1e-4);
}

TEST(Bno055Sensor, AWrongChipIdIsAClearError) {
  Harness h;
  h.chip.chip_id = 0x00;
  auto r = h.try_open();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::device);
  EXPECT_NE(r.error().message.find("bno055 on memory: CHIP_ID read 0x00 (expected 0xA0)"),
            std::string::npos)
      << r.error().message;
}

TEST(Bno055Sensor, ASilentChipTimesOutAfterTheRetries) {
  Harness h;
  h.chip.override_reply = [](const Bytes&) -> std::optional<Bytes> { return Bytes{}; };
  Bno055Options o;
  o.retries = 5;
  auto r = h.try_open(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::timeout);
  EXPECT_NE(r.error().message.find("no reply to CHIP_ID read"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("6 attempts"), std::string::npos) << r.error().message;
  EXPECT_EQ(h.chip.log.size(), 6U) << "one request and five retries (the Linux driver's count)";
}

TEST(Bno055Sensor, BusOverRunIsRetriedAndCounted) {
  Harness h;
  int overruns_left = 2;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w == Bytes{0xAA, 0x01, 0x00, 0x01} && overruns_left > 0) {
      --overruns_left;
      return Bytes{0xEE, 0x07};
    }
    return std::nullopt;
  };
  h.open();
  EXPECT_EQ(h.chip.log[0].second, h.chip.log[1].second);
  EXPECT_EQ(h.chip.log[1].second, h.chip.log[2].second);
  // The retry waits for the fusion to finish (a pause of a few ms).
  EXPECT_GT(h.chip.log[1].first, h.chip.log[0].first);
  const drivers::Bno055Counters c = h.sensor->counters();
  EXPECT_EQ(c.overruns, 2U);
  EXPECT_EQ(c.retries, 2U);
}

TEST(Bno055Sensor, OverRunsBeyondTheRetriesAreAnError) {
  Harness h;
  h.chip.override_reply = [](const Bytes&) -> std::optional<Bytes> { return Bytes{0xEE, 0x07}; };
  Bno055Options o;
  o.retries = 2;
  auto r = h.try_open(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::device);
  EXPECT_NE(r.error().message.find("CHIP_ID read answered EE 0x07 (bus_over_run) (3 attempts)"),
            std::string::npos)
      << r.error().message;
}

TEST(Bno055Sensor, ARefusedWriteFailsAtOnceNamingTheStatus) {
  Harness h;
  h.chip.override_reply = [](const Bytes& w) -> std::optional<Bytes> {
    if (w.size() == 5 && w[2] == 0x3B) {
      return Bytes{0xEE, 0x03};
    }
    return std::nullopt;
  };
  auto r = h.try_open();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::device);
  EXPECT_NE(r.error().message.find("UNIT_SEL write answered EE 0x03 (write_fail) (1 attempt)"),
            std::string::npos)
      << r.error().message;
}

TEST(Bno055Sensor, GarbageRepliesAreCountedAndRetried) {
  Harness h;
  bool garbled = false;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w[2] == 0x00 && !garbled) {
      garbled = true;
      return Bytes{0x55, 0x13, 0x37};
    }
    return std::nullopt;
  };
  h.open();
  EXPECT_EQ(h.sensor->counters().bad_replies, 1U);
  EXPECT_EQ(h.sensor->counters().retries, 1U);
}

TEST(Bno055Sensor, AReplyOfTheWrongLengthIsABadReply) {
  Harness h;
  bool once = false;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w[2] == 0x00 && !once) {
      once = true;
      return Bytes{0xBB, 0x02, 0xA0, 0x00};
    }
    return std::nullopt;
  };
  h.open();
  EXPECT_EQ(h.sensor->counters().bad_replies, 1U);
}

TEST(Bno055Sensor, PageOneSelectedIsSwitchedBackToPageZero) {
  Harness h;
  bool page1 = true;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w == Bytes{0xAA, 0x00, 0x07, 0x01, 0x00}) {
      page1 = false;
    }
    if (page1 && w == Bytes{0xAA, 0x01, 0x00, 0x01}) {
      return Bytes{0xEE, 0x04};  // 0x00 is reserved on page 1
    }
    return std::nullopt;
  };
  h.open();
  const std::vector<Bytes> r = h.chip.requests();
  EXPECT_EQ(r[0], (Bytes{0xAA, 0x01, 0x00, 0x01}));
  EXPECT_EQ(r[1], (Bytes{0xAA, 0x00, 0x07, 0x01, 0x00}));
  EXPECT_EQ(r[2], (Bytes{0xAA, 0x01, 0x00, 0x01}));
}

TEST(Bno055Sensor, ResetOnOpenTriggersAResetAndWaitsForTheBoot) {
  Harness h;
  Bno055Options o;
  o.reset_on_open = true;
  h.open(o);
  const auto& log = h.chip.log;
  EXPECT_EQ(log[1].second, (Bytes{0xAA, 0x00, 0x3F, 0x01, 0x20}));  // SYS_TRIGGER RST_SYS
  EXPECT_EQ(log[2].second, (Bytes{0xAA, 0x01, 0x00, 0x01}));        // probe again
  EXPECT_GE(log[2].first - log[1].first, 0.650 - 1e-12);
}

TEST(Bno055Sensor, ARemapTheChipIgnoredIsAnError) {
  Harness h;
  h.chip.echo_axis_map = false;
  Bno055Options o;
  o.axis_remap = drivers::bno055::placement_remap(drivers::bno055::Placement::p2);
  auto r = h.try_open(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::device);
  EXPECT_NE(r.error().message.find("written as 0x24 0x06 reads back 0x24 0x00"), std::string::npos)
      << r.error().message;
}

TEST(Bno055Sensor, OptionsOutOfRangeAreRejectedBeforeAnyTraffic) {
  Harness h;
  Bno055Options o;
  o.sample_rate_hz = 0.0;
  auto r = h.try_open(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  EXPECT_NE(r.error().message.find("sample_rate_hz"), std::string::npos);
  Bno055Options bad_remap;
  bad_remap.axis_remap.y = {drivers::bno055::Axis::x, false};
  r = h.try_open(bad_remap);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  EXPECT_TRUE(h.chip.log.empty());
}

TEST(Bno055Sensor, StreamsTheChipsQuaternionStampedOnTheClock) {
  Harness h;
  // 60 deg about z: w = cos 30 deg, z = sin 30 deg; raw = round(v * 2^14).
  h.chip.poll = poll_block({14189, 0, 0, 8192}, /*calib_stat=*/0b10'11'01'00);
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  const std::optional<OrientationSample> s = h.sensor->read();
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->q_world_imu.w(), std::cos(M_PI / 6.0), 1e-4);
  EXPECT_NEAR(s->q_world_imu.z(), std::sin(M_PI / 6.0), 1e-4);
  EXPECT_NEAR(s->q_world_imu.x(), 0.0, 1e-4) << "the scripted chip flickers in the last bit";
  EXPECT_NEAR(s->q_world_imu.eigen().norm(), 1.0, 1e-12) << "normalised";
  ASSERT_TRUE(s->calibration.has_value());
  EXPECT_EQ(*s->calibration, 2) << "the sys part of CALIB_STAT";
  const auto calib = h.sensor->calibration();
  ASSERT_TRUE(calib.has_value());
  EXPECT_EQ(*calib, (drivers::bno055::CalibrationStatus{2, 3, 1, 0}));
  EXPECT_LE(h.clock.now_s() - s->t_s, kPeriod + 1e-9) << "the newest poll's time";
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
  EXPECT_FALSE(h.sensor->stale());
  EXPECT_GE(h.sensor->counters().samples, 5U);
}

TEST(Bno055Sensor, PollsAtTheConfiguredRate) {
  Harness h;
  Bno055Options o;
  o.sample_rate_hz = 50.0;
  h.open(o);
  const std::size_t before = h.chip.log.size();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 1.0));
  const std::size_t polls = h.chip.log.size() - before;
  EXPECT_GE(polls, 49U);
  EXPECT_LE(polls, 51U);
}

TEST(Bno055Sensor, CallerPollingSendsOnlyWhenPolledAndPublishesEachReply) {
  Harness h;
  h.chip.poll = poll_block({14189, 0, 0, 8192});
  Bno055Options o;
  o.polling = drivers::Bno055Polling::caller;
  auto r = h.try_open(o);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  h.sensor = std::move(r).value();
  EXPECT_EQ(h.sensor->state(), DeviceState::inactive);
  const std::size_t setup_requests = h.chip.log.size();
  // No thread: time passing sends nothing, and no sample appears.
  h.clock.advance_to(h.clock.now_s() + 0.2);
  EXPECT_EQ(h.chip.log.size(), setup_requests);
  EXPECT_FALSE(h.sensor->read().has_value());
  EXPECT_EQ(h.sensor->fault(), DeviceFault::timeout) << "no sample for three periods: stale";
  for (int i = 1; i <= 5; ++i) {
    h.clock.advance_to(h.clock.now_s() + kPeriod);
    ASSERT_TRUE(h.sensor->poll_once()) << "poll " << i;
    EXPECT_EQ(h.chip.log.size(), setup_requests + static_cast<std::size_t>(i)) << "one request";
    const std::optional<OrientationSample> s = h.sensor->read();
    ASSERT_TRUE(s.has_value());
    EXPECT_DOUBLE_EQ(s->t_s, h.clock.now_s()) << "stamped when the reply came";
    EXPECT_NEAR(s->q_world_imu.z(), std::sin(M_PI / 6.0), 1e-4);
  }
  EXPECT_EQ(h.sensor->counters().samples, 5U);
  EXPECT_FALSE(h.sensor->stale());
}

TEST(Bno055Sensor, PollOnceDoesNothingBesideTheReaderThread) {
  Harness h;
  h.open();
  const std::uint64_t transactions = h.sensor->counters().transactions;
  EXPECT_FALSE(h.sensor->poll_once());
  EXPECT_EQ(h.sensor->counters().transactions, transactions) << "the reader alone polls";
}

TEST(Bno055Sensor, AZeroQuaternionIsABadSampleAndNeverPublished) {
  Harness h;
  h.chip.poll = poll_block({0, 0, 0, 0});
  h.chip.flicker = false;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.1));
  EXPECT_FALSE(h.sensor->read().has_value());
  EXPECT_FALSE(h.sensor->newest().has_value());
  EXPECT_GE(h.sensor->counters().bad_samples, 9U);
  EXPECT_TRUE(h.sensor->stale()) << "no good sample for three periods";
  EXPECT_EQ(h.sensor->fault(), DeviceFault::timeout);
}

TEST(Bno055Sensor, StaleThreePeriodsAfterTheLastReply) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.1));
  // Changing values, so the frozen rule stays quiet.
  std::int16_t x = 0;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w == Bytes{0xAA, 0x01, 0x20, 0x1B}) {
      x = static_cast<std::int16_t>(x + 10);
      return poll_reply(poll_block({16384, x, 0, 0}));
    }
    return std::nullopt;
  };
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.1));
  ASSERT_TRUE(h.sensor->read().has_value());
  const double last_s = h.sensor->newest()->t_s;
  h.chip.answer_polls = false;
  h.chip.override_reply = nullptr;
  ASSERT_TRUE(h.clock.run_until(last_s + 0.029));
  EXPECT_FALSE(h.sensor->stale());
  EXPECT_TRUE(h.sensor->read().has_value());
  ASSERT_TRUE(h.clock.run_until(last_s + 0.031));
  EXPECT_TRUE(h.sensor->stale());
  EXPECT_EQ(h.sensor->fault(), DeviceFault::timeout);
  EXPECT_FALSE(h.sensor->read().has_value()) << "a stale sample is not handed out as current";
  EXPECT_TRUE(h.sensor->newest().has_value());
  EXPECT_NEAR(*h.sensor->age_s(), 0.031, 1e-9);
  EXPECT_GT(h.sensor->counters().timeouts, 0U);
  // Replies again: fresh at once.
  h.chip.answer_polls = true;
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.02));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
}

TEST(Bno055Sensor, AFrozenQuaternionIsStaleAfterThreePeriods) {
  Harness h;
  std::int16_t x = 0;
  bool frozen = false;
  h.chip.override_reply = [&](const Bytes& w) -> std::optional<Bytes> {
    if (w == Bytes{0xAA, 0x01, 0x20, 0x1B}) {
      if (!frozen) {
        x = static_cast<std::int16_t>(x + 7);
      }
      return poll_reply(poll_block({16384, x, 0, 0}));
    }
    return std::nullopt;
  };
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.2));
  EXPECT_FALSE(h.sensor->stale());
  frozen = true;
  // The last new value arrived at the last poll before the freeze.
  const double changed_s = h.sensor->newest()->t_s;
  ASSERT_TRUE(h.clock.run_until(changed_s + 0.0295));
  EXPECT_FALSE(h.sensor->stale());
  EXPECT_LT(*h.sensor->age_s(), kPeriod) << "samples keep arriving";
  ASSERT_TRUE(h.clock.run_until(changed_s + 0.0305));
  EXPECT_TRUE(h.sensor->stale()) << "bit-identical for more than three periods";
  EXPECT_EQ(h.sensor->fault(), DeviceFault::timeout);
  frozen = false;
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.011));
  EXPECT_FALSE(h.sensor->stale());
}

TEST(Bno055Sensor, FrozenDetectionCanBeTurnedOff) {
  Harness h;
  h.chip.flicker = false;  // one quaternion, bit-identical, over and over
  Bno055Options o;
  o.detect_frozen = false;
  h.open(o);
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.2));
  EXPECT_FALSE(h.sensor->stale());
  EXPECT_TRUE(h.sensor->read().has_value());
}

TEST(Bno055Sensor, ASystemErrorLatchesADeviceFaultNamingSysErr) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  h.chip.poll = poll_block({16384, 0, 0, 0}, 0xFF, /*sys_status=*/1, /*sys_err=*/0x0A);
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.02, 0.001, h.faulted()));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::device_error);
  EXPECT_EQ(h.sensor->state(), DeviceState::fault);
  EXPECT_FALSE(h.sensor->read().has_value());
  EXPECT_NE(h.sensor->fault_message().find("SYS_ERR 0x0A (sensor configuration error)"),
            std::string::npos)
      << h.sensor->fault_message();
}

TEST(Bno055Sensor, AChipThatLeftFusionIsFlaggedAfterThreePolls) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  h.chip.poll = poll_block({0, 0, 0, 0}, 0x00, /*sys_status=*/0);  // reset: CONFIG, idle
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.015));
  EXPECT_NE(h.sensor->fault(), DeviceFault::device_error) << "one or two polls are tolerated";
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.03, 0.001, h.faulted()));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::device_error);
  EXPECT_NE(h.sensor->fault_message().find("left its fusion mode (SYS_STATUS 0, idle)"),
            std::string::npos)
      << h.sensor->fault_message();
  // reconnect() configures it again.
  h.chip.poll = poll_block({16384, 0, 0, 0});
  ASSERT_TRUE(h.clock.released([&] { return h.sensor->reconnect(); }).ok());
  EXPECT_EQ(h.opens, 2);
  EXPECT_NE(h.sensor->fault(), DeviceFault::device_error);
}

TEST(Bno055Sensor, ClearFaultSetsAResetChipUpAgainOnTheSameStream) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  h.chip.poll = poll_block({0, 0, 0, 0}, 0x00, /*sys_status=*/0);  // reset: CONFIG, idle
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.05, 0.001, h.faulted()));
  ASSERT_EQ(h.sensor->fault(), DeviceFault::device_error);
  const DeviceStatus faulted = h.sensor->status();
  EXPECT_EQ(faulted.state, DeviceState::fault);
  EXPECT_NE(faulted.last_error.find("left its fusion mode"), std::string::npos)
      << faulted.last_error;
  EXPECT_NE(faulted.name.find("bno055 on memory"), std::string::npos) << faulted.name;
  h.chip.poll = poll_block({16384, 0, 0, 0});
  const std::size_t before = h.chip.log.size();
  ASSERT_TRUE(h.sensor->clear_fault().ok());  // the reader has stopped: nothing to release
  EXPECT_EQ(h.opens, 1) << "the same stream";
  EXPECT_EQ(h.chip.log[before].second, (Bytes{0xAA, 0x01, 0x00, 0x01})) << "setup runs again";
  ASSERT_TRUE(h.clock.settle());
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
  EXPECT_TRUE(h.sensor->read().has_value());
  const DeviceStatus st = h.sensor->status();
  EXPECT_EQ(st.state, DeviceState::inactive);
  EXPECT_TRUE(st.last_error.empty()) << st.last_error;
  EXPECT_GT(st.counters.samples, 0U);
  EXPECT_EQ(st.counters.samples, h.sensor->counters().samples);
  // Nothing latched: nothing to do.
  EXPECT_TRUE(h.sensor->clear_fault().ok());
}

TEST(Bno055Sensor, ClearFaultOnALostLinkSaysReconnectAndRecoverReconnects) {
  Harness h;
  h.open();
  h.stream->link_lost = true;
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.02, 0.001, h.faulted()));
  const Status cleared = h.sensor->clear_fault();
  ASSERT_FALSE(cleared.ok());
  EXPECT_EQ(cleared.error().code, ErrorCode::invalid_state);
  EXPECT_NE(cleared.error().message.find("reconnect()"), std::string::npos);
  EXPECT_EQ(h.opens, 1);
  OrientationSensor& seam = *h.sensor;
  ASSERT_TRUE(seam.recover().ok());
  EXPECT_EQ(h.opens, 2);
  EXPECT_EQ(seam.state(), DeviceState::inactive);
  EXPECT_EQ(seam.status().counters.reconnects, 1U);
}

TEST(Bno055Sensor, ALostLinkLatchesLinkLostAndReconnectRecovers) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  ASSERT_TRUE(h.sensor->read().has_value());
  h.stream->link_lost = true;
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.02, 0.001, h.faulted()));  // the reader stops
  EXPECT_EQ(h.sensor->fault(), DeviceFault::link_lost);
  EXPECT_EQ(h.sensor->state(), DeviceState::fault);
  EXPECT_FALSE(h.sensor->read().has_value());
  EXPECT_NE(h.sensor->fault_message().find("link lost"), std::string::npos);

  const std::size_t before = h.chip.log.size();
  ASSERT_TRUE(h.sensor->reconnect().ok());
  EXPECT_EQ(h.opens, 2);
  EXPECT_EQ(h.chip.log[before].second, (Bytes{0xAA, 0x01, 0x00, 0x01})) << "setup runs again";
  EXPECT_EQ(h.sensor->state(), DeviceState::inactive);
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  EXPECT_EQ(h.sensor->fault(), DeviceFault::none);
  EXPECT_TRUE(h.sensor->read().has_value());
}

TEST(Bno055Sensor, AFailedReconnectStaysFaultedAndCanBeRetried) {
  Harness h;
  h.open();
  h.stream->link_lost = true;
  EXPECT_FALSE(h.clock.run_until(h.clock.now_s() + 0.02, 0.001, h.faulted()));
  h.chip.chip_id = 0x55;
  const Status s = h.sensor->reconnect();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("CHIP_ID read 0x55"), std::string::npos) << s.error().message;
  EXPECT_EQ(h.sensor->fault(), DeviceFault::link_lost);
  h.chip.chip_id = 0xA0;
  EXPECT_TRUE(h.sensor->reconnect().ok());
  EXPECT_EQ(h.sensor->state(), DeviceState::inactive);
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("swingspin_bno055_" + name + "_" + std::to_string(::getpid()) + ".txt");
}

TEST(Bno055Sensor, SaveCalibrationReadsTheProfileInConfigModeAndWritesTheFile) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  // acc (-10, 28, -30), mag (331, -100, 560), gyr (-2, 1, 0), radii 1000, 812.
  h.chip.profile = {0xF6, 0xFF, 0x1C, 0x00, 0xE2, 0xFF, 0x4B, 0x01, 0x9C, 0xFF, 0x30,
                    0x02, 0xFE, 0xFF, 0x01, 0x00, 0x00, 0x00, 0xE8, 0x03, 0x2C, 0x03};
  const std::size_t before = h.chip.log.size();
  const auto path = temp_file("save");
  ASSERT_TRUE(h.clock.released([&] { return h.sensor->save_calibration(path); }).ok());
  const std::vector<Bytes> r = h.chip.requests(before);
  ASSERT_GE(r.size(), 3U);
  EXPECT_EQ(r[0], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x00}));  // CONFIG
  EXPECT_EQ(r[1], (Bytes{0xAA, 0x01, 0x55, 0x16}));        // 22 bytes from ACC_OFFSET_X_LSB
  EXPECT_EQ(r[2], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x0C}));  // back to NDOF
  auto p = drivers::bno055::load_calibration_file(path);
  ASSERT_TRUE(p.has_value()) << p.error().message;
  EXPECT_EQ(p->acc_offset, (std::array<std::int16_t, 3>{-10, 28, -30}));
  EXPECT_EQ(p->mag_offset, (std::array<std::int16_t, 3>{331, -100, 560}));
  EXPECT_EQ(p->gyr_offset, (std::array<std::int16_t, 3>{-2, 1, 0}));
  EXPECT_EQ(p->acc_radius, 1000);
  EXPECT_EQ(p->mag_radius, 812);
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  EXPECT_NE(text.find("# CALIB_STAT at save: sys 3 gyr 3 acc 3 mag 3"), std::string::npos) << text;
  std::filesystem::remove(path);
}

TEST(Bno055Sensor, LoadCalibrationWritesThe22BytesInConfigMode) {
  Harness h;
  h.open();
  const auto path = temp_file("load");
  {
    std::ofstream out(path);
    out << "format bno055-calibration-1\n"
           "acc_offset -10 28 -30\nmag_offset 331 -100 560\ngyr_offset -2 1 0\n"
           "acc_radius 1000\nmag_radius 812\n";
  }
  const std::size_t before = h.chip.log.size();
  ASSERT_TRUE(h.clock.released([&] { return h.sensor->load_calibration(path); }).ok());
  const std::vector<Bytes> r = h.chip.requests(before);
  ASSERT_GE(r.size(), 3U);
  EXPECT_EQ(r[0], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x00}));
  EXPECT_EQ(r[1],
            (Bytes{0xAA, 0x00, 0x55, 0x16, 0xF6, 0xFF, 0x1C, 0x00, 0xE2, 0xFF, 0x4B, 0x01, 0x9C,
                   0xFF, 0x30, 0x02, 0xFE, 0xFF, 0x01, 0x00, 0x00, 0x00, 0xE8, 0x03, 0x2C, 0x03}));
  EXPECT_EQ(r[2], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x0C}));
  std::filesystem::remove(path);
}

TEST(Bno055Sensor, AMalformedCalibrationFileIsRejectedBeforeTouchingTheChip) {
  Harness h;
  const auto path = temp_file("bad");
  {
    std::ofstream out(path);
    out << "format bno055-calibration-1\nacc_offset 1 2\n";
  }
  Bno055Options o;
  o.calibration_file = path;
  auto r = h.try_open(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::parse);
  EXPECT_NE(r.error().message.find("line 2: acc_offset needs 3 integer(s), got 2"),
            std::string::npos)
      << r.error().message;
  EXPECT_TRUE(h.chip.log.empty());
  std::filesystem::remove(path);
}

TEST(Bno055Sensor, ACalibrationFileInTheOptionsIsRestoredAtSetup) {
  Harness h;
  const auto path = temp_file("restore");
  ASSERT_TRUE(drivers::bno055::save_calibration_file(
                  path, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, 10, 11}, std::nullopt)
                  .ok());
  Bno055Options o;
  o.calibration_file = path;
  h.open(o);
  const std::vector<Bytes> r = h.chip.requests();
  EXPECT_EQ(r[7], (Bytes{0xAA, 0x00, 0x55, 0x16, 1, 0, 2, 0, 3, 0,  4, 0,  5,
                         0,    6,    0,    7,    0, 8, 0, 9, 0, 10, 0, 11, 0}));
  EXPECT_EQ(r[8], (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x0C}));
  std::filesystem::remove(path);
}

TEST(Bno055Sensor, LongRequestsGoOutInChunks) {
  Harness h;
  Bno055Options o;
  o.write_chunk_bytes = 2;
  h.open(o);
  // MemoryStream records each write: the 5-byte CONFIG write arrives as 2+2+1.
  ASSERT_GE(h.stream->writes.size(), 4U);
  EXPECT_EQ(h.stream->writes[0], (Bytes{0xAA, 0x01}));
  EXPECT_EQ(h.stream->writes[1], (Bytes{0x00, 0x01}));
}

TEST(Bno055Sensor, ReadIsAllocationFree) {
  Harness h;
  h.open();
  ASSERT_TRUE(h.clock.run_until(h.clock.now_s() + 0.05));
  const std::size_t before = control_test::allocation_count();
  int good = 0;
  for (int i = 0; i < 1000; ++i) {
    good += h.sensor->read().has_value() ? 1 : 0;
    static_cast<void>(h.sensor->fault());
    static_cast<void>(h.sensor->stale());
  }
  EXPECT_EQ(control_test::allocation_count(), before);
  EXPECT_EQ(good, 1000);
}

}  // namespace
}  // namespace swingspin::sensor_test
