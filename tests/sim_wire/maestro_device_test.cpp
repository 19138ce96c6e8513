// The simulated Maestro driven directly on simulated time (no pty): the
// byte vectors are those of the Pololu Maestro guide (0J40) section 5, the
// ramp figures hand-computed from the guide's units.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "swingspin/core/angles.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#include "wire_test_support.hpp"

namespace swingspin::sim::wire {
namespace {

using wire_test::Bytes;
using wire_test::CaptureSink;
using wire_test::feed;
using wire_test::maestro_gimbal_rig;
using wire_test::make_rig;
using wire_test::reference_crc7;
using wire_test::run_for;
using wire_test::with_crc7;

class MaestroDeviceTest : public ::testing::Test {
 protected:
  void make(const MaestroDeviceConfig& config) {
    device_ = MaestroDevice::create(rig_->bus(), config).value();
  }
  void SetUp() override { make(maestro_config_for(rig_->rig())); }
  void send(const Bytes& bytes) { feed(*device_, *rig_, bytes, sink_); }
  void run(double dt_s) { run_for(*device_, *rig_, dt_s, sink_); }
  std::uint16_t get_position(std::uint8_t channel) {
    send({0x90, channel});
    const Bytes r = sink_.take();
    EXPECT_EQ(r.size(), 2U);
    return r.size() == 2 ? static_cast<std::uint16_t>(r[0] | (r[1] << 8U)) : 0;
  }
  std::uint16_t get_errors() {
    send({0xA1});
    const Bytes r = sink_.take();
    EXPECT_EQ(r.size(), 2U);
    return r.size() == 2 ? static_cast<std::uint16_t>(r[0] | (r[1] << 8U)) : 0xFFFF;
  }

  std::unique_ptr<SimRig> rig_ = make_rig(maestro_gimbal_rig());
  std::unique_ptr<MaestroDevice> device_;
  CaptureSink sink_;
};

TEST(MaestroCrc7, MatchesTheGuidesCheckValueAndPolynomialDivision) {
  const std::uint8_t check[] = {0xAA, 0x01, 0x10, 0x00};
  EXPECT_EQ(maestro_crc7(check), 0x6B);
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    Bytes m(static_cast<std::size_t>(rng() % 12 + 1));
    for (auto& b : m) {
      b = static_cast<std::uint8_t>(rng());
    }
    EXPECT_EQ(maestro_crc7(m), reference_crc7(m));
  }
}

TEST_F(MaestroDeviceTest, StartsWithPulsesOffAndNoErrors) {
  EXPECT_EQ(get_position(0), 0);
  EXPECT_EQ(get_errors(), 0);
  EXPECT_EQ(rig_->bus().state(), DeviceState::inactive);
}

TEST_F(MaestroDeviceTest, CompactSetTargetOfTheGuideSetsChannelTwoTo1500Us) {
  send({0x84, 0x02, 0x70, 0x2E});  // 0J40 5.e: 1500 us = 6000 quarter-us
  EXPECT_EQ(device_->target_qus(2), 6000);
  EXPECT_EQ(get_position(2), 6000);  // from pulses off: no ramp
  EXPECT_EQ(device_->log().counters().applied, 2U);
  run(0.2);
  EXPECT_NEAR(rig_->bus().actual_units()[2], 1500.0, 5.0);
}

TEST_F(MaestroDeviceTest, PololuProtocolForThisDeviceNumberIsObeyedAndOthersIgnored) {
  send({0xAA, 0x0C, 0x04, 0x00, 0x70, 0x2E});  // 0J40 5.c, device 12
  EXPECT_EQ(device_->target_qus(0), 6000);
  send({0xAA, 0x0D, 0x04, 0x01, 0x70, 0x2E});  // device 13: not ours
  EXPECT_EQ(device_->target_qus(1), 0);
  EXPECT_EQ(device_->log().counters().ignored, 1U);
  EXPECT_EQ(get_errors(), 0);  // an ignored packet is no error
}

TEST_F(MaestroDeviceTest, MiniSscMapsTheByteOntoNeutralPlusMinusRange) {
  send({0xFF, 0x00, 0x7F});  // 0J40 5.c: servo 0 to neutral
  EXPECT_EQ(device_->target_qus(0), 6000);
  send({0xFF, 0x01, 0x00});  // 1500 - 476.25 us
  EXPECT_EQ(device_->target_qus(1), 4095);
  send({0xFF, 0x02, 0xFE});  // 1500 + 476.25 us
  EXPECT_EQ(device_->target_qus(2), 7905);
}

TEST_F(MaestroDeviceTest, TargetsAreClampedToTheChannelLimits) {
  // The rig's channels take its 500..2500 us servo range.
  send({0x84, 0x00, 0x10, 0x0F});  // 1936 qus = 484 us
  EXPECT_EQ(device_->target_qus(0), 2000);
  send({0x84, 0x00, 0x7F, 0x7F});  // 16383 qus
  EXPECT_EQ(device_->target_qus(0), 10000);
  // A channel outside the rig: the factory 992..2000 us.
  send({0x84, 0x05, 0x00, 0x7F});  // 16256 qus
  EXPECT_EQ(device_->target_qus(5), 8000);
}

TEST_F(MaestroDeviceTest, SpeedLimitRampsTheReportedPulseEveryTenMilliseconds) {
  send({0x84, 0x00, 0x30, 0x22});  // 4400 qus = 1100 us (joint 1 at zero)
  send({0x87, 0x00, 0x28, 0x00});  // speed 40: 40 qus per 10 ms = 1000 us/s
  send({0x84, 0x00, 0x60, 0x28});  // 5216 qus
  EXPECT_EQ(get_position(0), 4400);
  run(0.0305);  // three updates
  EXPECT_EQ(get_position(0), 4520);
  run(0.2);  // 816 qus need 20.4 updates
  EXPECT_EQ(get_position(0), 5216);
  // The servo follows the ramped pulse.
  run(0.1);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 1304.0, 5.0);
}

TEST_F(MaestroDeviceTest, WithoutSpeedOrAccelerationLimitsANewTargetIsThePositionAtOnce) {
  // Guide 5.e, Set Speed: with speed 0 and acceleration 0 setting a target
  // affects the channel's position immediately, so Get Position shows it
  // at once, not at the next 10 ms update.
  send({0x84, 0x00, 0x30, 0x22});  // 4400 qus: pulses on
  run(0.0203);                     // mid-way between two updates
  send({0x84, 0x00, 0x60, 0x28});  // 5216 qus
  EXPECT_EQ(get_position(0), 5216);
  // The servo is commanded the new pulse at once too.
  send({0x84, 0x00, 0x30, 0x22});
  EXPECT_EQ(get_position(0), 4400);
  // With a speed limit the position still waits for the ramp.
  send({0x87, 0x00, 0x28, 0x00});
  send({0x84, 0x00, 0x60, 0x28});
  EXPECT_EQ(get_position(0), 4400);
  // So it does with an acceleration limit alone.
  send({0x87, 0x00, 0x00, 0x00});
  send({0x89, 0x00, 0x05, 0x00});
  send({0x84, 0x00, 0x70, 0x2E});  // 6000 qus
  EXPECT_EQ(device_->target_qus(0), 6000);
  EXPECT_EQ(get_position(0), 4400);
}

TEST_F(MaestroDeviceTest, TheHumerusTurnsAsTheRampedPulseDrivesTheServo) {
  const Rotation q0 = rig_->model().q_thorax_humerus();
  send({0x84, 0x00, 0x30, 0x22});  // 1100 us: joint 1 at 0 deg
  send({0x87, 0x00, 0x50, 0x00});  // speed 80 = 2000 us/s
  send({0x84, 0x00, 0x60, 0x28});  // 1304 us: +20.4 deg of plane of elevation
  run(0.05);
  const double mid_deg = rad_to_deg(q0.angular_distance_rad(rig_->model().q_thorax_humerus()));
  EXPECT_GT(mid_deg, 3.0);
  EXPECT_LT(mid_deg, 12.0);  // 100 us of the 204 us at most by 50 ms
  run(0.3);
  EXPECT_NEAR(rad_to_deg(q0.angular_distance_rad(rig_->model().q_thorax_humerus())), 20.4, 0.6);
}

TEST_F(MaestroDeviceTest, AccelerationOneTakesAboutThreeSecondsFromOneToTwoMilliseconds) {
  // 0J40 5.e: "At the minimum acceleration setting of 1, the servo output
  // takes about 3 seconds to move smoothly from a target of 1 ms to a
  // target of 2 ms."
  send({0x84, 0x05, 0x20, 0x1F});  // 4000 qus (a channel outside the rig)
  send({0x89, 0x05, 0x01, 0x00});
  send({0x84, 0x05, 0x40, 0x3E});  // 8000 qus
  double t = 0.0;
  std::uint16_t previous = 4000;
  double max_step = 0.0;
  while (get_position(5) != 8000 && t < 6.0) {
    run(0.01);
    t += 0.01;
    const std::uint16_t p = get_position(5);
    max_step = std::max(max_step, static_cast<double>(p - previous));
    previous = p;
  }
  EXPECT_GT(t, 2.5);
  EXPECT_LT(t, 4.0);
  // A triangle: the fastest step is in the middle, sqrt(a d) = sqrt(4000/8)
  // qus per update.
  EXPECT_NEAR(max_step, std::sqrt(4000.0 / 8.0), 2.0);
}

TEST_F(MaestroDeviceTest, GetMovingStateIsOneWhileAChannelRampsToItsTarget) {
  send({0x93});
  EXPECT_EQ(sink_.take(), Bytes{0x00});
  send({0x84, 0x00, 0x30, 0x22});
  send({0x87, 0x00, 0x04, 0x00});
  send({0x84, 0x00, 0x40, 0x22});  // +16 qus at 4 qus / 10 ms
  send({0x93});
  EXPECT_EQ(sink_.take(), Bytes{0x01});
  run(0.045);
  send({0x93});
  EXPECT_EQ(sink_.take(), Bytes{0x00});
}

TEST_F(MaestroDeviceTest, GarbageSetsTheProtocolErrorSendsHomeAndGetErrorsClearsIt) {
  send({0x84, 0x00, 0x70, 0x2E});
  ASSERT_EQ(device_->target_qus(0), 6000);
  send({0x12, 0x34});  // data bytes where a command byte belongs
  EXPECT_EQ(get_errors(), maestro_error::kSerialProtocol);
  EXPECT_EQ(get_errors(), 0);     // reading cleared it
  EXPECT_EQ(get_position(0), 0);  // the error sent the channel home: off
  EXPECT_EQ(device_->log().counters().discarded_bytes, 2U);
}

TEST_F(MaestroDeviceTest, APacketCutShortByACommandByteIsAProtocolErrorAndNotApplied) {
  send({0x84, 0x00, 0x70});  // one byte short
  send({0x90, 0x00});        // interrupts it
  const Bytes r = sink_.take();
  EXPECT_EQ(r, (Bytes{0x00, 0x00}));
  EXPECT_EQ(device_->target_qus(0), 0);
  EXPECT_EQ(get_errors(), maestro_error::kSerialProtocol);
  EXPECT_EQ(device_->log().counters().rejected_malformed, 1U);
}

TEST_F(MaestroDeviceTest, UnknownCommandAndMissingChannelAreProtocolErrors) {
  send({0x85, 0x01, 0x02});
  EXPECT_EQ(get_errors(), maestro_error::kSerialProtocol);
  send({0x84, 0x20, 0x70, 0x2E});  // channel 32 on a 6-channel Maestro
  EXPECT_EQ(get_errors(), maestro_error::kSerialProtocol);
  EXPECT_EQ(device_->log().counters().rejected_invalid, 1U);
}

TEST_F(MaestroDeviceTest, SetMultipleTargetsExistsOnTheMiniMaestroOnly) {
  MaestroDeviceConfig config = maestro_config_for(rig_->rig());
  EXPECT_EQ(config.channel_count, 6);
  send({0x9F, 0x02, 0x00, 0x70, 0x2E, 0x30, 0x22});
  EXPECT_EQ(device_->target_qus(0), 0);
  EXPECT_EQ(get_errors(), maestro_error::kSerialProtocol);
  config.channel_count = 12;
  config.channels.resize(12);
  make(config);
  send({0x9F, 0x02, 0x00, 0x70, 0x2E, 0x30, 0x22});  // 0J40 5.e
  EXPECT_EQ(device_->target_qus(0), 6000);
  EXPECT_EQ(device_->target_qus(1), 4400);
  EXPECT_EQ(get_errors(), 0);
}

TEST_F(MaestroDeviceTest, GoHomeTurnsPulsesOffOrMovesToTheHomePulse) {
  MaestroDeviceConfig config = maestro_config_for(rig_->rig());
  config.channels[1].home = MaestroHome{MaestroHome::Mode::pulse, 2000.0};
  config.channels[2].home = MaestroHome{MaestroHome::Mode::ignore, 0.0};
  make(config);
  send({0x84, 0x00, 0x70, 0x2E});
  send({0x84, 0x01, 0x70, 0x2E});
  send({0x84, 0x02, 0x70, 0x2E});
  send({0xA2});
  EXPECT_EQ(device_->target_qus(0), 0);
  EXPECT_EQ(device_->target_qus(1), 8000);
  EXPECT_EQ(device_->target_qus(2), 6000);
}

TEST_F(MaestroDeviceTest, AllPulsesOffTurnsTheBusOffAndTheServosHold) {
  send({0x84, 0x00, 0x30, 0x22});
  EXPECT_EQ(rig_->bus().state(), DeviceState::active);
  send({0x84, 0x00, 0x00, 0x00});  // 0 = pulses off
  EXPECT_EQ(rig_->bus().state(), DeviceState::inactive);
  EXPECT_EQ(get_position(0), 0);
}

TEST_F(MaestroDeviceTest, InCrcModeAGoodCrcIsObeyedAndABadOneRejectedWithTheCrcError) {
  MaestroDeviceConfig config = maestro_config_for(rig_->rig());
  config.crc = true;
  make(config);
  send(with_crc7({0x84, 0x00, 0x70, 0x2E}));
  EXPECT_EQ(device_->target_qus(0), 6000);
  Bytes bad = with_crc7({0x84, 0x01, 0x70, 0x2E});
  bad.back() ^= 0x01;
  send(bad);
  EXPECT_EQ(device_->target_qus(1), 0);
  EXPECT_EQ(device_->log().counters().rejected_checksum, 1U);
  send(with_crc7({0xA1}));
  EXPECT_EQ(sink_.take(), (Bytes{maestro_error::kSerialCrc, 0x00}));
  // Pololu protocol packets carry the CRC over all their bytes.
  send(with_crc7({0xAA, 0x0C, 0x04, 0x02, 0x70, 0x2E}));
  EXPECT_EQ(device_->target_qus(2), 6000);
}

TEST_F(MaestroDeviceTest, RepliesGoOutAfterTheConfiguredDelay) {
  send({0x90, 0x00});
  ASSERT_EQ(sink_.sent.size(), 1U);
  EXPECT_DOUBLE_EQ(sink_.sent[0].delay_s, device_->config().reply_delay_s);
}

TEST_F(MaestroDeviceTest, AStalledJointStopsWhileTheMaestroReportsTheRampAsUsual) {
  send({0x84, 0x00, 0x30, 0x22});  // 1100 us
  run(0.05);
  ASSERT_TRUE(device_->set_stalled(0, true));
  send({0x84, 0x00, 0x60, 0x28});  // 1304 us
  run(0.2);
  EXPECT_EQ(get_position(0), 5216);  // it cannot know
  EXPECT_NEAR(rig_->bus().actual_units()[0], 1100.0, 0.5);
  EXPECT_EQ(get_errors(), 0);
}

TEST_F(MaestroDeviceTest, SerialTimeoutRaisesItsErrorWhenTheHostGoesQuiet) {
  MaestroDeviceConfig config = maestro_config_for(rig_->rig());
  config.serial_timeout_s = 0.05;
  make(config);
  send({0x84, 0x00, 0x70, 0x2E});
  run(0.04);
  EXPECT_EQ(device_->errors(), 0);
  run(0.02);
  EXPECT_EQ(device_->errors(), maestro_error::kSerialTimeout);
  EXPECT_EQ(device_->target_qus(0), 0);  // home: off
}

TEST(MaestroConfig, RejectsAJointChannelBeyondTheBoardAndBadLimits) {
  auto rig = make_rig(maestro_gimbal_rig());
  MaestroDeviceConfig config = maestro_config_for(rig->rig());
  config.channels[0].min_us = 2100.0;
  config.channels[0].max_us = 2000.0;
  auto bad = MaestroDevice::create(rig->bus(), config);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("channel 0"), std::string::npos);
  RigDescription r = maestro_gimbal_rig();
  r.joints[2].servo.channel = 30;
  auto rig2 = make_rig(r);
  config = maestro_config_for(rig2->rig());
  config.channel_count = 24;
  config.channels.resize(24);
  auto bad2 = MaestroDevice::create(rig2->bus(), config);
  ASSERT_FALSE(bad2.has_value());
  EXPECT_NE(bad2.error().message.find("channel 30"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::sim::wire
