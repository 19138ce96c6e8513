// The firmware image on the simulated board against firmware_bridge/
// PROTOCOL.md's rules for commands it must not act on: "Framing" (a
// payload of the wrong length: not acted on, Ack bad_length, counted;
// stop commands acted on whatever their length, Ack stopped_bad_length),
// "Messages" (the result codes of each case the spec names), and
// "ImuSample" (the stated t_us jitter).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "firmware_fixture.hpp"

namespace swingspin::firmware_test {
namespace {

std::uint16_t diff(std::uint16_t a, std::uint16_t b) {
  return static_cast<std::uint16_t>(a - b);
}

class ProtocolRules : public ::testing::TestWithParam<sim::AvrMcu> {
 protected:
  void SetUp() override {
    rig_ = make_rig(GetParam());
    ASSERT_NE(rig_, nullptr);
    host_ = std::make_unique<Host>(*rig_);
    ASSERT_TRUE(host_->run_with_heartbeat(0.05));
  }
  /// The bad_messages counter now.
  std::uint16_t bad_messages() {
    const auto st = host_->status();
    EXPECT_TRUE(st.has_value());
    return st ? st->bad_messages : 0;
  }
  std::unique_ptr<sim::FirmwareRig> rig_;
  std::unique_ptr<Host> host_;
};

TEST_P(ProtocolRules, AWrongLengthIsNotActedOnAnsweredBadLengthAndCounted) {
  Host& h = *host_;
  ASSERT_EQ(h.set_pulses_us(0, {1500.0})->result, bp::result::kOk);
  ASSERT_TRUE(h.run_with_heartbeat(0.05));
  const std::uint16_t before = bad_messages();
  // HelloRequest and GetStatus with a payload: no Hello, no Status.
  const double t0 = rig_->time_s();
  EXPECT_EQ(h.command(bp::msg::kHelloRequest, {1})->result, bp::result::kBadLength);
  EXPECT_FALSE(h.hello_since(t0).has_value()) << "answered a HelloRequest with a payload";
  const std::size_t statuses = h.of_type(bp::msg::kStatus).size();
  EXPECT_EQ(h.command(bp::msg::kGetStatus, {1, 2})->result, bp::result::kBadLength);
  // (A periodic Status may still come; GetStatus would answer at once.)
  EXPECT_LE(h.of_type(bp::msg::kStatus).size(), statuses + 1);
  // SetPulses one byte short, SetLimits and SetConfig long, Clear empty,
  // Heartbeat and WatchdogSelftest with the wrong lengths.
  EXPECT_EQ(h.command(bp::msg::kSetPulses, {0, 1, 0xB8})->result, bp::result::kBadLength);
  EXPECT_EQ(h.command(bp::msg::kSetLimits, {0, 0xD0, 0x07, 0xA0, 0x0F, 0})->result,
            bp::result::kBadLength);
  EXPECT_EQ(h.command(bp::msg::kSetConfig, {0x20, 0x4E, 0xFA, 0, 1, 1, 10, 0})->result,
            bp::result::kBadLength);
  EXPECT_EQ(h.command(bp::msg::kClear, {})->result, bp::result::kBadLength);
  EXPECT_EQ(h.command(bp::msg::kHeartbeat, {0})->result, bp::result::kBadLength);
  EXPECT_EQ(h.command(bp::msg::kWatchdogSelftest, {0x57, 0x44, 0x4F})->result,
            bp::result::kBadLength);
  // Eight of them, each counted once.
  EXPECT_EQ(diff(bad_messages(), before), 8);
  // None acted: the pulse still goes out as commanded, no reset happened.
  ASSERT_TRUE(h.run_with_heartbeat(0.05));
  const auto p = rig_->pulses(0).last();
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(sim::PulseMeter::us(p->width_cycles), 1500.0, 1.0);
  EXPECT_FALSE(h.hello_since(t0).has_value());
}

TEST_P(ProtocolRules, StopCommandsWithAPayloadActAndSaySo) {
  Host& h = *host_;
  ASSERT_EQ(h.set_pulses_us(0, {1500.0, 1600.0})->result, bp::result::kOk);
  ASSERT_TRUE(h.run_with_heartbeat(0.05));
  std::uint16_t before = bad_messages();
  // OutputsOff with a payload: the outputs go off, the Ack says it acted
  // despite the length, and it is counted.
  EXPECT_EQ(h.command(bp::msg::kOutputsOff, {9})->result, bp::result::kStoppedBadLength);
  ASSERT_TRUE(h.run_with_heartbeat(0.06));
  auto st = h.status();
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->channels_on, 0);
  EXPECT_EQ(diff(st->bad_messages, before), 1);
  // Estop with a payload: latched, Ack stopped_bad_length, counted.
  ASSERT_EQ(h.set_pulses_us(0, {1500.0})->result, bp::result::kOk);
  before = st->bad_messages;
  EXPECT_EQ(h.command(bp::msg::kEstop, {1})->result, bp::result::kStoppedBadLength);
  ASSERT_TRUE(h.run_with_heartbeat(0.06));
  st = h.status();
  ASSERT_TRUE(st.has_value());
  EXPECT_NE(st->flags & bp::flag::kEstopLatched, 0);
  EXPECT_EQ(st->channels_on, 0);
  EXPECT_EQ(diff(st->bad_messages, before), 1);
  EXPECT_EQ(h.set_pulses_us(0, {1500.0})->result, bp::result::kRefusedEstop);
}

TEST_P(ProtocolRules, TheResultCodesOfTheCasesTheSpecNames) {
  Host& h = *host_;
  const std::uint16_t before = bad_messages();
  // Clear with a `what` that names nothing valid: bad_value, nothing
  // cleared, not counted (the length is right).
  EXPECT_EQ(h.command(bp::msg::kClear, {0})->result, bp::result::kBadValue);
  EXPECT_EQ(h.command(bp::msg::kClear, {0x04})->result, bp::result::kBadValue);
  EXPECT_EQ(h.command(bp::msg::kClear, {0x83})->result, bp::result::kBadValue);
  // SetLimits on a channel the board lacks: bad_channel.
  const std::uint8_t channels = GetParam() == sim::AvrMcu::atmega328p ? 8 : 12;
  EXPECT_EQ(h.set_limits_us(channels, 1000.0, 2000.0)->result, bp::result::kBadChannel);
  // SetPulses with count 0 (its length, 2, fits the count): bad_value; and
  // a count beyond 16 with a matching length likewise.
  EXPECT_EQ(h.command(bp::msg::kSetPulses, {0, 0})->result, bp::result::kBadValue);
  std::vector<std::uint8_t> seventeen = {0, 17};
  seventeen.resize(2 + 2 * 17, 0);
  EXPECT_EQ(h.command(bp::msg::kSetPulses, seventeen)->result, bp::result::kBadValue);
  EXPECT_EQ(diff(bad_messages(), before), 0) << "values out of range are not bad messages";
  // A host sending a board-to-host type: unknown_type, counted.
  for (const std::uint8_t type : {bp::msg::kHello, bp::msg::kAck, bp::msg::kStatus,
                                  bp::msg::kImuSample, std::uint8_t{0xFF}}) {
    EXPECT_EQ(h.command(type, {})->result, bp::result::kUnknownType) << int{type};
  }
  EXPECT_EQ(diff(bad_messages(), before), 5);
}

TEST_P(ProtocolRules, ImuTimeStampsStepByThePeriodWithinTheStatedJitter) {
  // PROTOCOL.md, ImuSample: t_us steps by the period within +-50 us (the
  // 1 kHz tick that starts a burst can wait behind a servo-edge interrupt),
  // and the mean step is the period (a drift-free grid). Servos pulsing,
  // heartbeats streaming.
  Host& h = *host_;
  ASSERT_EQ(h.set_pulses_us(0, {1500.0, 1200.0, 1800.0})->result, bp::result::kOk);
  ASSERT_TRUE(h.run_with_heartbeat(0.2, 0.02));  // the IMU probed and configured
  const double t0 = rig_->time_s();
  ASSERT_TRUE(h.run_with_heartbeat(1.0, 0.02));
  std::vector<bp::ImuSample> s;
  for (const Received& r : h.of_type(bp::msg::kImuSample)) {
    bp::ImuSample x{};
    if (r.t_s >= t0 && bp::parse_imu_sample(r.frame, &x)) {
      s.push_back(x);
    }
  }
  ASSERT_GE(s.size(), 95U);
  double worst_us = 0.0;
  for (std::size_t i = 1; i < s.size(); ++i) {
    ASSERT_EQ(static_cast<std::uint16_t>(s[i].index - s[i - 1].index), 1);
    const double dt_us = static_cast<double>(s[i].t_us - s[i - 1].t_us);
    worst_us = std::max(worst_us, std::abs(dt_us - 10000.0));
  }
  EXPECT_LE(worst_us, 50.0);
  EXPECT_NEAR(
      static_cast<double>(s.back().t_us - s.front().t_us) / static_cast<double>(s.size() - 1),
      10000.0, 1.0);
  RecordProperty("imu_t_us_worst_step_error_us", std::to_string(worst_us));
}

INSTANTIATE_TEST_SUITE_P(BothBoards, ProtocolRules,
                         ::testing::Values(sim::AvrMcu::atmega328p, sim::AvrMcu::atmega2560),
                         [](const auto& p) { return std::string(sim::to_string(p.param)); });

}  // namespace
}  // namespace swingspin::firmware_test
