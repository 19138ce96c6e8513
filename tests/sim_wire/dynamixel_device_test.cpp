// The simulated Dynamixel bus driven directly on simulated time (no pty).
// Byte vectors are the ROBOTIS e-Manual's Protocol 2.0 examples where it
// gives them (their CRCs also checked with the polynomial-division
// reference), else built by the e-Manual's rules with that reference.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "dynamixel_test_support.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "wire_test_support.hpp"

namespace swingspin::sim::wire {
namespace {

// The helpers, and the names dynamixel_test_support.hpp takes from
// wire_test_support.hpp.
using namespace dxl_test;  // NOLINT(google-build-using-namespace): the tests' helpers
using wire_test::reference_crc16;

TEST(DynamixelCrc16, MatchesTheCheckValueTheEManualsExamplesAndPolynomialDivision) {
  const Bytes check = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(dynamixel_crc16(check), 0xFEE8);
  EXPECT_EQ(reference_crc16(check), 0xFEE8);
  // e-Manual: the status "FF FF FD 00 01 04 00 55 00 A1 0C".
  EXPECT_EQ(dynamixel_crc16(hex("FFFFFD0001040055 00")), 0x0CA1);
  std::mt19937 rng(5);
  for (int i = 0; i < 300; ++i) {
    Bytes m(static_cast<std::size_t>(rng() % 40 + 1));
    for (auto& b : m) {
      b = static_cast<std::uint8_t>(rng());
    }
    EXPECT_EQ(dynamixel_crc16(m), reference_crc16(m));
  }
}

TEST(DynamixelStuffing, InsertsFdAfterEveryHeaderPatternAndUnstuffingUndoesIt) {
  EXPECT_EQ(dynamixel_stuff(hex("FFFFFD")), hex("FFFFFDFD"));
  EXPECT_EQ(dynamixel_stuff(hex("FFFFFDFD")), hex("FFFFFDFDFD"));
  EXPECT_EQ(dynamixel_stuff(hex("FFFFFFFDFFFFFD")), hex("FFFFFFFDFDFFFFFDFD"));
  EXPECT_EQ(dynamixel_unstuff(hex("FFFFFDFDFD")), hex("FFFFFDFD"));
  std::mt19937 rng(11);
  for (int i = 0; i < 500; ++i) {
    Bytes m(static_cast<std::size_t>(rng() % 20));
    for (auto& b : m) {
      const unsigned r = rng() % 4;
      b = r == 0 ? 0xFF : r == 1 ? 0xFD : static_cast<std::uint8_t>(rng());
    }
    EXPECT_EQ(dynamixel_unstuff(dynamixel_stuff(m)), m);
  }
}

TEST_F(DynamixelDeviceTest, PingOfTheEManualGetsItsStatusAfterTheReturnDelay) {
  DynamixelDeviceConfig config;
  config.model_number = 1030;  // the e-Manual's example servo (XM430-W210)
  config.firmware_version = 0x26;
  make(config);
  const Bytes ping = hex("FFFFFD00010300011 94E");
  EXPECT_EQ(ping, with_crc16(hex("FFFFFD0001030001")));
  send(ping);
  ASSERT_EQ(sink_.sent.size(), 1U);
  EXPECT_EQ(sink_.sent[0].bytes, hex("FFFFFD000107005500060426655D"));
  EXPECT_DOUBLE_EQ(sink_.sent[0].delay_s, 250 * 2e-6);
}

TEST_F(DynamixelDeviceTest, ReadPresentPositionOfTheEManual) {
  sim::SimConfig sim;
  sim.initial_angles_rad = {(166.0 - 2048.0) / kCountsPerRad, 0.0, 0.0};  // 166 counts
  make({}, sim);
  const Bytes read = hex("FFFFFD000107000284000400 1D15");
  EXPECT_EQ(read, read_instruction(1, dxa::kPresentPosition, 4));
  EXPECT_EQ(exchange(read), hex("FFFFFD0001080055 00A60000008CC0"));
}

TEST_F(DynamixelDeviceTest, WriteGoalPositionOfTheEManualIsAppliedAndAcknowledged) {
  const Bytes write = hex("FFFFFD0001090003 7400000200 00CA89");
  EXPECT_EQ(write, write_instruction(1, dxa::kGoalPosition, le(512, 4)));
  EXPECT_EQ(exchange(write), hex("FFFFFD0001040055 00A10C"));
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 512U);
  EXPECT_EQ(device_->log().counters().applied, 1U);
}

TEST_F(DynamixelDeviceTest, SyncWriteOfTheEManualSetsBothGoalsWithoutAnswering) {
  const Bytes sync = hex("FFFFFD00FE110083 74000400 0196000000 02AA000000 8287");
  EXPECT_EQ(sync,
            dxl_instruction(0xFE, 0x83,
                            cat({le(116, 2), le(4, 2), {0x01}, le(150, 4), {0x02}, le(170, 4)})));
  EXPECT_TRUE(exchange(sync).empty());
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 150U);
  EXPECT_EQ(device_->item(1, dxa::kGoalPosition, 4), 170U);
  EXPECT_EQ(device_->item(2, dxa::kGoalPosition, 4), 2048U);  // not addressed
}

TEST_F(DynamixelDeviceTest, SyncReadOfTheEManualAnswersInListedOrderEachAfterItsDelay) {
  const Bytes sync = hex("FFFFFD00FE090082 84000400 0102 CEFA");
  EXPECT_EQ(sync, dxl_instruction(0xFE, 0x82, cat({le(132, 2), le(4, 2), {0x01, 0x02}})));
  send(sync);
  ASSERT_EQ(sink_.sent.size(), 2U);
  EXPECT_EQ(sink_.sent[0].bytes, expected_status(1, 0x00, le(2048, 4)));
  EXPECT_EQ(sink_.sent[1].bytes, expected_status(2, 0x00, le(2048, 4)));
  // The second servo answers its return delay after the first's 15 bytes.
  const double byte_s = 10.0 / 57600.0;
  EXPECT_DOUBLE_EQ(sink_.sent[0].delay_s, 500e-6);
  EXPECT_NEAR(sink_.sent[1].delay_s, 500e-6 + 15 * byte_s + 500e-6, 1e-12);
  // Listed the other way round, they answer the other way round.
  sink_.sent.clear();
  send(dxl_instruction(0xFE, 0x82, cat({le(132, 2), le(4, 2), {0x03, 0x01}})));
  ASSERT_EQ(sink_.sent.size(), 2U);
  EXPECT_EQ(sink_.sent[0].bytes[4], 3);
  EXPECT_EQ(sink_.sent[1].bytes[4], 1);
}

TEST_F(DynamixelDeviceTest, BroadcastPingAnswersFromEveryServoInIdOrder) {
  send(hex("FFFFFD00FE0300013142"));
  ASSERT_EQ(sink_.sent.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(sink_.sent[k].bytes,
              expected_status(static_cast<std::uint8_t>(k + 1), 0, cat({le(1060, 2), {46}})));
  }
  EXPECT_LT(sink_.sent[0].delay_s, sink_.sent[1].delay_s);
  EXPECT_LT(sink_.sent[1].delay_s, sink_.sent[2].delay_s);
}

TEST_F(DynamixelDeviceTest, TorqueOnDrivesTheServoToItsGoalAndPresentPositionFollows) {
  send(write_instruction(1, dxa::kGoalPosition, le(2548, 4)));
  run(0.1);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 2048.0, 1e-9);  // torque off: limp
  send(write_instruction(1, dxa::kTorqueEnable, {1}));
  sink_.take();
  run(0.05);
  // 300 deg/s = 3413 counts/s: about 170 counts in 50 ms (less the lag).
  const Bytes mid = exchange(read_instruction(1, dxa::kPresentPosition, 4));
  ASSERT_EQ(mid.size(), 15U);
  const auto p = static_cast<std::uint32_t>(mid[9] | (mid[10] << 8U));
  EXPECT_GT(p, 2048U + 100U);
  EXPECT_LT(p, 2048U + 180U);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kMoving, 1))[9], 1);
  run(0.3);
  const Bytes end = exchange(read_instruction(1, dxa::kPresentPosition, 4));
  EXPECT_NEAR(static_cast<double>(end[9] | (end[10] << 8U)), 2548.0, 1.0);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kMoving, 1))[9], 0);
}

TEST_F(DynamixelDeviceTest, EepromWriteWithTorqueOnIsAnAccessErrorAndNotApplied) {
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kReturnDelayTime, {10}))), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kReturnDelayTime, 1), 10U);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kTorqueEnable, {1}))), 0x00);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kReturnDelayTime, {20}))),
            dynamixel_error::kAccess);
  EXPECT_EQ(device_->item(0, dxa::kReturnDelayTime, 1), 10U);
  EXPECT_EQ(device_->log().counters().rejected_invalid, 1U);
}

TEST_F(DynamixelDeviceTest, WritesAreCheckedItemByItemWithTheEManualsErrors) {
  // Read-only: Present Position.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kPresentPosition, le(5, 4)))),
            dynamixel_error::kAccess);
  // Half of Goal Position.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPosition, le(5, 2)))),
            dynamixel_error::kDataLength);
  // Starting inside Goal Position.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPosition + 1, le(5, 3)))),
            dynamixel_error::kDataLength);
  // LED takes 0 or 1.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kLed, {2}))), dynamixel_error::kDataRange);
  // Operating mode 2 does not exist.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kOperatingMode, {2}))),
            dynamixel_error::kDataRange);
  // A gap in the table.
  EXPECT_EQ(error_of(exchange(write_instruction(1, 14, {0}))), dynamixel_error::kAccess);
  // Beyond the Max Position Limit (the rig's 4095).
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPosition, le(5000, 4)))),
            dynamixel_error::kDataLimit);
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 2048U);
  // Reading beyond the table's last address, Indirect Data 56 (661):
  // "Read (0x02)", an Access error with no parameters.
  const Bytes beyond = exchange(read_instruction(1, 655, 10));
  EXPECT_EQ(error_of(beyond), dynamixel_error::kAccess);
  EXPECT_EQ(beyond, expected_status(1, dynamixel_error::kAccess, {}));
  // An instruction Protocol 2.0 does not define.
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x07, {}))), dynamixel_error::kInstruction);
  EXPECT_EQ(device_->log().counters().applied, 0U);
}

TEST_F(DynamixelDeviceTest, AWriteSpanningSeveralItemsIsAllOrNothing) {
  // Profile Acceleration, Profile Velocity and Goal Position in one write.
  const Bytes good = cat({le(10, 4), le(20, 4), le(1000, 4)});
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kProfileAcceleration, good))), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kProfileVelocity, 4), 20U);
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 1000U);
  const Bytes bad = cat({le(11, 4), le(21, 4), le(9000, 4)});  // goal beyond the limit
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kProfileAcceleration, bad))),
            dynamixel_error::kDataLimit);
  EXPECT_EQ(device_->item(0, dxa::kProfileAcceleration, 4), 10U);
  EXPECT_EQ(device_->item(0, dxa::kProfileVelocity, 4), 20U);
}

TEST_F(DynamixelDeviceTest, ABadCrcGetsTheCrcErrorAndIsNeverApplied) {
  Bytes write = write_instruction(1, dxa::kGoalPosition, le(512, 4));
  write[write.size() - 1] ^= 0x40;
  const Bytes reply = exchange(write);
  EXPECT_EQ(reply, expected_status(1, dynamixel_error::kCrc, {}));
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 2048U);
  EXPECT_EQ(device_->log().counters().rejected_checksum, 1U);
  // An id not on this bus: silence.
  Bytes other = write_instruction(9, dxa::kGoalPosition, le(512, 4));
  other[other.size() - 2] ^= 0x01;
  EXPECT_TRUE(exchange(other).empty());
}

TEST_F(DynamixelDeviceTest, GarbageBeforeAHeaderIsDiscarded) {
  const Bytes garbage = {0x00, 0xFF, 0x13, 0xFF, 0xFF, 0x00, 0xFD};
  EXPECT_EQ(exchange(cat({garbage, write_instruction(2, dxa::kLed, {1})})),
            expected_status(2, 0, {}));
  EXPECT_EQ(device_->item(1, dxa::kLed, 1), 1U);
  EXPECT_EQ(device_->log().counters().discarded_bytes, garbage.size());
}

TEST_F(DynamixelDeviceTest, AGoodPacketBehindACorruptedLengthIsFoundOnceTheLineGoesQuiet) {
  // A header whose length (0x0100) promises far more bytes than come.
  const Bytes broken = hex("FFFFFD0001 0001 03");
  send(cat({broken, write_instruction(1, dxa::kLed, {1})}));
  EXPECT_TRUE(sink_.take().empty());  // still waiting for 256 bytes
  run(0.02);
  EXPECT_EQ(sink_.take(), expected_status(1, 0, {}));
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 1U);
}

TEST_F(DynamixelDeviceTest, StuffedParametersAreUnstuffedAndStuffedStatusesCountTheirLength) {
  // Homing Offset -131073 is FF FF FD FF little-endian: the host stuffs it.
  const Bytes write = write_instruction(1, dxa::kHomingOffset, hex("FFFFFDFF"));
  EXPECT_EQ(write[5], 0x0A);  // 1 + 2 + 5 stuffed + 2: the length counts the FD
  EXPECT_EQ(error_of(exchange(write)), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kHomingOffset, 4), 0xFFFDFFFFU);
  const Bytes status = exchange(read_instruction(1, dxa::kHomingOffset, 4));
  EXPECT_EQ(status,
            with_crc16(hex("FFFFFD00010900 5500 FFFFFDFDFF")));  // stuffed, length 9
}

TEST_F(DynamixelDeviceTest, RegWriteWaitsForAction) {
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x04, cat({le(dxa::kLed, 2), {1}})))), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 0U);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kRegisteredInstruction, 1))[9], 1);
  EXPECT_TRUE(exchange(dxl_instruction(0xFE, 0x05, {})).empty());  // broadcast Action
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 1U);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x05, {}))), dynamixel_error::kInstruction);
}

TEST_F(DynamixelDeviceTest, StatusReturnLevelOneAnswersOnlyPingAndReads) {
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kStatusReturnLevel, {1}))), 0x00);
  EXPECT_TRUE(exchange(write_instruction(1, dxa::kLed, {1})).empty());
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 1U);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kLed, 1)).size(), 12U);
  EXPECT_EQ(exchange(dxl_instruction(1, 0x01, {})).size(), 14U);
}

TEST_F(DynamixelDeviceTest, AStalledServoRaisesOverloadWithTheAlertBitAndShutsDown) {
  DynamixelDeviceConfig config;
  config.overload_delay_s = 0.05;
  make(config);
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  ASSERT_TRUE(device_->set_stalled(0, true));
  exchange(write_instruction(1, dxa::kGoalPosition, le(3000, 4)));
  run(0.03);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x01, {}))), 0x00);
  run(0.05);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 2048.0, 1e-9);  // never moved
  const Bytes ping = exchange(dxl_instruction(1, 0x01, {}));
  EXPECT_EQ(error_of(ping), dynamixel_error::kAlert);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kHardwareErrorStatus, 1))[9],
            dynamixel_hardware_error::kOverload);
  EXPECT_EQ(device_->item(0, dxa::kTorqueEnable, 1), 0U);  // shutdown
  // Torque cannot come back until Reboot.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kTorqueEnable, {1}))),
            dynamixel_error::kAlert | dynamixel_error::kResultFail);
  // Reboot: its status still carries the alert; once booted the error is
  // gone.
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x08, {}))), dynamixel_error::kAlert);
  run(device_->config().boot_time_s + 0.01);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x01, {}))), 0x00);
}

TEST_F(DynamixelDeviceTest, RebootTurnsTorqueOffAndKeepsTheEeprom) {
  exchange(write_instruction(1, dxa::kReturnDelayTime, {0}));
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  EXPECT_EQ(exchange(dxl_instruction(1, 0x08, {})), expected_status(1, 0, {}));
  EXPECT_EQ(device_->item(0, dxa::kTorqueEnable, 1), 0U);
  EXPECT_EQ(device_->item(0, dxa::kReturnDelayTime, 1), 0U);
}

TEST_F(DynamixelDeviceTest, BusWatchdogStopsTheServoWhenTheHostGoesQuiet) {
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  exchange(write_instruction(1, dxa::kBusWatchdog, {2}));  // 40 ms
  exchange(write_instruction(1, dxa::kGoalPosition, le(3500, 4)));
  run(0.06);
  const double stopped = rig_->bus().actual_units()[0];
  EXPECT_GT(stopped, 2100.0);
  EXPECT_LT(stopped, 3400.0);
  run(0.2);
  EXPECT_NEAR(rig_->bus().actual_units()[0], stopped, 40.0);  // it stopped short of 3500
  // XL430-W250, "Bus Watchdog(98)": once tripped the item reads -1 and the
  // goal values are read-only (a Data Range error) until 0 is written.
  EXPECT_EQ(exchange(read_instruction(1, dxa::kBusWatchdog, 1)), expected_status(1, 0, {0xFF}));
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPosition, le(3500, 4)))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalVelocity, le(10, 4)))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPwm, le(100, 2)))),
            dynamixel_error::kDataRange);
  // Only 0 clears it (the model's reading: another value is refused).
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kBusWatchdog, {5}))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(device_->item(0, dxa::kBusWatchdog, 1), 0xFFU);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kBusWatchdog, {0}))), 0x00);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kBusWatchdog, 1)), expected_status(1, 0, {0x00}));
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPosition, le(3500, 4)))), 0x00);
}

TEST_F(DynamixelDeviceTest, ATrippedBusWatchdogHasClearedTheProfiles) {
  // "Bus Watchdog(98)" example step 4: when it stops, Profile Acceleration
  // and Profile Velocity are 0.
  exchange(write_instruction(1, dxa::kProfileVelocity, le(200, 4)));
  exchange(write_instruction(1, dxa::kProfileAcceleration, le(50, 4)));
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  exchange(write_instruction(1, dxa::kBusWatchdog, {1}));  // 20 ms
  run(0.03);
  EXPECT_EQ(device_->item(0, dxa::kBusWatchdog, 1), 0xFFU);
  EXPECT_EQ(device_->item(0, dxa::kProfileVelocity, 4), 0U);
  EXPECT_EQ(device_->item(0, dxa::kProfileAcceleration, 4), 0U);
  // A servo with torque off is not watched.
  exchange(write_instruction(2, dxa::kBusWatchdog, {1}));
  run(0.1);
  EXPECT_EQ(device_->item(1, dxa::kBusWatchdog, 1), 1U);
}

TEST_F(DynamixelDeviceTest, TheLineFollowsANewBaudOnceEveryServoHasIt) {
  EXPECT_EQ(device_->baud(), 57600);
  exchange(write_instruction(1, dxa::kBaudRate, {3}));
  EXPECT_EQ(device_->baud(), 57600);                            // servos 2 and 3 still at 57600
  EXPECT_TRUE(exchange(dxl_instruction(1, 0x01, {})).empty());  // id 1 hears 1M now
  EXPECT_TRUE(exchange(write_instruction(0xFE, dxa::kBaudRate, {3})).empty());
  EXPECT_EQ(device_->baud(), 1000000);
  EXPECT_EQ(exchange(dxl_instruction(1, 0x01, {})).size(), 14U);
}

TEST_F(DynamixelDeviceTest, ANewIdIsAcknowledgedFromTheOldOneThenTheServoAnswersToIt) {
  EXPECT_EQ(exchange(write_instruction(1, dxa::kId, {7})), expected_status(1, 0, {}));
  EXPECT_TRUE(exchange(dxl_instruction(1, 0x01, {})).empty());
  EXPECT_EQ(exchange(dxl_instruction(7, 0x01, {})),
            expected_status(7, 0, cat({le(1060, 2), {46}})));
  EXPECT_EQ(device_->item(0, dxa::kId, 1), 7U);  // the same servo, on the same joint
}

TEST_F(DynamixelDeviceTest, FactoryResetKeepingIdAndBaudRestoresTheOtherDefaults) {
  exchange(write_instruction(2, dxa::kReturnDelayTime, {3}));
  exchange(write_instruction(2, dxa::kMaxPositionLimit, le(3000, 4)));
  EXPECT_EQ(exchange(dxl_instruction(2, 0x06, {0x02})), expected_status(2, 0, {}));
  EXPECT_EQ(device_->item(1, dxa::kReturnDelayTime, 1), 250U);
  EXPECT_EQ(device_->item(1, dxa::kMaxPositionLimit, 4), 4095U);
  EXPECT_EQ(device_->item(1, dxa::kId, 1), 2U);
  // The servo reboots after a Factory Reset ("the device is rebooted").
  EXPECT_TRUE(device_->booting(1));
  run(device_->config().boot_time_s + 0.01);
  EXPECT_EQ(error_of(exchange(dxl_instruction(2, 0x06, {0x05}))), dynamixel_error::kDataRange);
}

TEST(DynamixelConfig, RefusesARigWithoutDynamixelJointsAndBadIds) {
  auto hobby = make_rig(wire_test::maestro_gimbal_rig());
  EXPECT_FALSE(DynamixelDevice::create(hobby->bus()).has_value());
  RigDescription r = dynamixel_rig();
  r.joints[1].servo.channel = 253;
  auto rig = make_rig(r);
  auto bad = DynamixelDevice::create(rig->bus());
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("253"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::sim::wire
