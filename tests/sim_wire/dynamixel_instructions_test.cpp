// The simulated Dynamixel against the e-Manual's firmware-dependent rules
// and the XL430-W250 control table past address 146: each test names the
// e-Manual section ("DYNAMIXEL Protocol 2.0" or "XL430-W250") it checks.
// Byte vectors are the e-Manual's examples where it gives them, else built
// by its layout with the tests' own CRC reference.
#include <gtest/gtest.h>

#include "dynamixel_test_support.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "wire_test_support.hpp"

namespace swingspin::sim::wire {
namespace {

using namespace dxl_test;  // NOLINT(google-build-using-namespace): the tests' helpers

constexpr std::uint8_t kBroadcast = 0xFE;
const Bytes kClearMultiTurn = {0x01, 0x44, 0x58, 0x4C, 0x22};
const Bytes kBackupStore = {0x01, 0x43, 0x54, 0x52, 0x4C};
const Bytes kBackupRestore = {0x02, 0x43, 0x54, 0x52, 0x4C};

// --- Protocol 2.0, "Factory Reset (0x06)" ------------------------------------

TEST_F(DynamixelDeviceTest, ABroadcastResetAllIsNotExecutedOnFirmware42AndLater) {
  // The WARNING of "Factory Reset (0x06)": broadcast id with option 0xFF is
  // not executed on X-series firmware 42 and later (the model is 46).
  exchange(write_instruction(kBroadcast, dxa::kReturnDelayTime, {4}));
  EXPECT_TRUE(exchange(dxl_instruction(kBroadcast, 0x06, {0xFF})).empty());
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(device_->item(j, dxa::kId, 1), j + 1) << "joint " << j;
    EXPECT_EQ(device_->item(j, dxa::kReturnDelayTime, 1), 4U);
    EXPECT_FALSE(device_->booting(j));
  }
  // Every servo still answers at its own id.
  EXPECT_EQ(exchange(dxl_instruction(3, 0x01, {})).size(), 14U);
  // A broadcast that keeps the IDs is executed (nothing answers a broadcast).
  EXPECT_TRUE(exchange(dxl_instruction(kBroadcast, 0x06, {0x02})).empty());
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(device_->item(j, dxa::kReturnDelayTime, 1), 250U);
    EXPECT_EQ(device_->item(j, dxa::kId, 1), j + 1);
  }
}

TEST_F(DynamixelDeviceTest, AUnicastResetAllMakesTheServoId1At57600) {
  exchange(write_instruction(kBroadcast, dxa::kBaudRate, {3}));  // every servo at 1M
  ASSERT_EQ(device_->baud(), 1000000);
  // The e-Manual's example packet is option 0x01 to id 1; option 0xFF to
  // id 3 is the same layout.
  EXPECT_EQ(hex("FFFFFD0001040006 01 A1E6"), dxl_instruction(1, 0x06, {0x01}));
  EXPECT_EQ(exchange(dxl_instruction(3, 0x06, {0xFF})), expected_status(3, 0, {}));
  EXPECT_EQ(device_->item(2, dxa::kId, 1), 1U);
  EXPECT_EQ(device_->item(2, dxa::kBaudRate, 1), 1U);
}

TEST(DynamixelFirmware, BeforeFirmware42ABroadcastResetAllIsCarriedOutAndClearIsUnknown) {
  auto rig = make_rig(dynamixel_rig());
  DynamixelDeviceConfig config;
  config.firmware_version = 41;
  auto device = DynamixelDevice::create(rig->bus(), config).value();
  CaptureSink sink;
  feed(*device, *rig, dxl_instruction(kBroadcast, 0x06, {0xFF}), sink);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(device->item(j, dxa::kId, 1), 1U) << "joint " << j;  // every address lost
  }
  run_for(*device, *rig, config.boot_time_s + 0.01, sink);
  EXPECT_TRUE(sink.take().empty());
  // Three servos now share id 1; the first answers Clear with an
  // Instruction Error (Clear needs firmware 42).
  feed(*device, *rig, dxl_instruction(1, 0x10, kClearMultiTurn), sink);
  const Bytes reply = sink.take();
  ASSERT_GT(reply.size(), 8U);
  EXPECT_EQ(reply[8], dynamixel_error::kInstruction);
}

// --- Protocol 2.0, "Reboot (0x08)"; the boot time is not the manual's --------

TEST_F(DynamixelDeviceTest, RebootAnswersThenTheServoIsDeafUntilItHasBooted) {
  // The e-Manual's Reboot example: FF FF FD 00 01 03 00 08 2F 4E.
  const Bytes reboot = hex("FFFFFD0001030008 2F4E");
  EXPECT_EQ(reboot, dxl_instruction(1, 0x08, {}));
  EXPECT_EQ(exchange(reboot), hex("FFFFFD0001040055 00A10C"));
  const double boot_s = device_->config().boot_time_s;
  ASSERT_GT(boot_s, 0.1);
  run(boot_s / 2.0);
  EXPECT_TRUE(device_->booting(0));
  EXPECT_TRUE(exchange(dxl_instruction(1, 0x01, {})).empty()) << "still booting";
  // The other servos on the line answer meanwhile.
  EXPECT_EQ(exchange(dxl_instruction(2, 0x01, {})).size(), 14U);
  // A broadcast Ping meanwhile hears two servos, not three.
  send(dxl_instruction(kBroadcast, 0x01, {}));
  EXPECT_EQ(sink_.sent.size(), 2U);
  sink_.sent.clear();
  run(boot_s / 2.0 + 0.002);
  EXPECT_FALSE(device_->booting(0));
  EXPECT_EQ(exchange(dxl_instruction(1, 0x01, {})).size(), 14U);
}

TEST(DynamixelBoot, TheBootTimeIsAConfiguredFigureWithinItsRange) {
  auto rig = make_rig(dynamixel_rig());
  DynamixelDeviceConfig config;
  config.boot_time_s = 11.0;
  EXPECT_FALSE(DynamixelDevice::create(rig->bus(), config).has_value());
  config.boot_time_s = 0.0;  // an instant reboot, for tests that want one
  auto device = DynamixelDevice::create(rig->bus(), config).value();
  CaptureSink sink;
  feed(*device, *rig, dxl_instruction(1, 0x08, {}), sink);
  sink.take();
  feed(*device, *rig, dxl_instruction(1, 0x01, {}), sink);
  EXPECT_EQ(sink.take().size(), 14U);
}

// --- Protocol 2.0, "Clear (0x10)" --------------------------------------------------

TEST_F(DynamixelDeviceTest, ClearBringsPresentPositionBackWithinOneRotation) {
  // A Homing Offset of two turns puts Present Position in the third turn.
  exchange(write_instruction(1, dxa::kOperatingMode, {4}));  // extended position
  exchange(write_instruction(1, dxa::kHomingOffset, le(2 * 4096, 4)));
  EXPECT_EQ(exchange(read_instruction(1, dxa::kPresentPosition, 4)),
            expected_status(1, 0, le(2048 + 2 * 4096, 4)));
  // Held there with torque on (stopped: Clear is allowed).
  exchange(write_instruction(1, dxa::kGoalPosition, le(2048 + 2 * 4096, 4)));
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  run(0.05);
  // The e-Manual's example packet, with its CRC, and its status.
  const Bytes clear = hex("FFFFFD0001080010 0144584C22 B1DC");
  EXPECT_EQ(clear, dxl_instruction(1, 0x10, kClearMultiTurn));
  EXPECT_EQ(exchange(clear), hex("FFFFFD0001040055 00A10C"));
  EXPECT_EQ(exchange(read_instruction(1, dxa::kPresentPosition, 4)),
            expected_status(1, 0, le(2048, 4)));
  // The servo does not spin two turns: the goal moved with the position
  // (the model's assumption).
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 2048U);
  run(0.1);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 2048.0, 1.0);
}

TEST_F(DynamixelDeviceTest, ClearWhileMovingIsAResultFail) {
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  exchange(write_instruction(1, dxa::kGoalPosition, le(3500, 4)));
  run(0.05);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x10, kClearMultiTurn))),
            dynamixel_error::kResultFail);
  // Wrong fixed bytes or count: Data Range, Data Length (the model's choice).
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x10, {0x01, 0x44, 0x58, 0x4C, 0x00}))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x10, {0x01}))), dynamixel_error::kDataLength);
}

// --- XL430-W250, "Operating Mode(11)" -------------------------------------------

TEST_F(DynamixelDeviceTest, OperatingModeTakesOnlyTheXl430sModes) {
  for (const int m : {0, 2, 5, 6, 15}) {
    const auto mode = static_cast<std::uint8_t>(m);
    EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kOperatingMode, {mode}))),
              dynamixel_error::kDataRange)
        << "mode " << m;
  }
  exchange(write_instruction(1, dxa::kProfileVelocity, le(300, 4)));
  for (const int m : {1, 4, 16, 3}) {
    const auto mode = static_cast<std::uint8_t>(m);
    EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kOperatingMode, {mode}))), 0x00)
        << "mode " << m;
    EXPECT_EQ(device_->item(0, dxa::kOperatingMode, 1), static_cast<std::uint32_t>(m));
  }
  // A change of mode clears the profiles and sets Goal PWM to PWM Limit.
  EXPECT_EQ(device_->item(0, dxa::kProfileVelocity, 4), 0U);
  EXPECT_EQ(device_->item(0, dxa::kGoalPwm, 2), 885U);
}

TEST_F(DynamixelDeviceTest, GoalPwmAndVelocityStayWithinTheirLimitItems) {
  exchange(write_instruction(1, dxa::kVelocityLimit, le(100, 4)));
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalVelocity, le(101, 4)))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalVelocity, le(100, 4)))), 0x00);
  exchange(write_instruction(1, dxa::kPwmLimit, le(500, 2)));
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kGoalPwm, le(0x10000 - 501, 2)))),
            dynamixel_error::kDataRange);
}

// --- XL430-W250, control table past 146 -----------------------------------------

TEST_F(DynamixelDeviceTest, TheTableGoesOnPast146WithItsInitialValues) {
  // Backup Ready (147): no backup yet. Indirect Address 1 (168) initial
  // 224, 28 (222) 251, 29 (578) 634, 56 (632) 661; Indirect Data 0.
  EXPECT_EQ(exchange(read_instruction(1, dxa::kBackupReady, 1)), expected_status(1, 0, {0}));
  EXPECT_EQ(device_->item(0, 168, 2), 224U);
  EXPECT_EQ(device_->item(0, 222, 2), 251U);
  EXPECT_EQ(device_->item(0, 578, 2), 634U);
  EXPECT_EQ(device_->item(0, 632, 2), 661U);
  EXPECT_EQ(device_->item(0, 661, 1), 0U);
  // Startup Configuration (60) is an EEPROM item, 0 at the factory.
  EXPECT_EQ(device_->item(0, dxa::kStartupConfiguration, 1), 0U);
  // A read may span gaps (148..167 read 0); the gap itself is not writable.
  const Bytes span = exchange(read_instruction(1, 146, 24));
  ASSERT_EQ(span.size(), 11U + 24U);
  EXPECT_EQ(span[9 + 0], 30);                           // Present Temperature
  EXPECT_EQ(span[9 + 22] | (span[9 + 23] << 8U), 224);  // Indirect Address 1
  EXPECT_EQ(error_of(exchange(write_instruction(1, 150, {1}))), dynamixel_error::kAccess);
  // Backup Ready is read-only.
  EXPECT_EQ(error_of(exchange(write_instruction(1, dxa::kBackupReady, {1}))),
            dynamixel_error::kAccess);
}

// --- XL430-W250, "Indirect Address, Indirect Data" ------------------------------

TEST_F(DynamixelDeviceTest, IndirectDataActsAsTheItemItsAddressNames) {
  // Example 1: Indirect Address 1 (168) = 65 (LED); Indirect Data 1 (224)
  // then is the LED.
  EXPECT_EQ(error_of(exchange(write_instruction(1, 168, le(65, 2)))), 0x00);
  EXPECT_EQ(error_of(exchange(write_instruction(1, 224, {1}))), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 1U);
  exchange(write_instruction(1, 224, {0}));
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 0U);
  // It inherits the range: the LED takes 0 or 1.
  EXPECT_EQ(error_of(exchange(write_instruction(1, 224, {2}))), dynamixel_error::kDataRange);

  // Example 2: Goal Position (116..119) through Indirect Data 2..5
  // (225..228), allocated byte by byte at Indirect Address 2..5 (170..176).
  const Bytes addresses = cat({le(116, 2), le(117, 2), le(118, 2), le(119, 2)});
  EXPECT_EQ(error_of(exchange(write_instruction(1, 170, addresses))), 0x00);
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  EXPECT_EQ(error_of(exchange(write_instruction(1, 225, le(1024, 4)))), 0x00);
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 1024U);
  run(1.0);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 1024.0, 1.0);  // it moved
  // Read back through the same indirect bytes; Present Position likewise.
  EXPECT_EQ(exchange(read_instruction(1, 225, 4)), expected_status(1, 0, le(1024, 4)));
  // Half of the item through indirect bytes is a Data Length error, as a
  // direct half-write is.
  EXPECT_EQ(error_of(exchange(write_instruction(1, 225, le(900, 2)))),
            dynamixel_error::kDataLength);
  EXPECT_EQ(device_->item(0, dxa::kGoalPosition, 4), 1024U);
}

TEST_F(DynamixelDeviceTest, IndirectAddressesTakeOnlyTheRamArea) {
  // "Indirect Address Range 64 ~ 661": an EEPROM address is refused.
  EXPECT_EQ(error_of(exchange(write_instruction(1, 168, le(dxa::kId, 2)))),
            dynamixel_error::kDataRange);
  EXPECT_EQ(error_of(exchange(write_instruction(1, 168, le(662, 2)))), dynamixel_error::kDataRange);
  // Read-only items stay read-only through an indirect byte.
  exchange(write_instruction(1, 168, le(dxa::kPresentTemperature, 2)));
  EXPECT_EQ(exchange(read_instruction(1, 224, 1)), expected_status(1, 0, {30}));
  EXPECT_EQ(error_of(exchange(write_instruction(1, 224, {40}))), dynamixel_error::kAccess);
  // Indirect Address 29..56 and Data 29..56 work the same way.
  exchange(write_instruction(1, 578, le(dxa::kLed, 2)));
  exchange(write_instruction(1, 634, {1}));
  EXPECT_EQ(device_->item(0, dxa::kLed, 1), 1U);
}

TEST_F(DynamixelDeviceTest, SyncReadThroughIndirectDataReadsScatteredItemsInOnePacket) {
  // What hosts use indirect addressing for: Present Position (132..135) and
  // Moving (122) side by side at 224..228 on every servo, one Sync Read.
  const Bytes addresses = cat({le(132, 2), le(133, 2), le(134, 2), le(135, 2), le(122, 2)});
  EXPECT_TRUE(
      exchange(dxl_instruction(
                   kBroadcast, 0x83,
                   cat({le(168, 2), le(10, 2), {1}, addresses, {2}, addresses, {3}, addresses})))
          .empty());
  send(dxl_instruction(kBroadcast, 0x82, cat({le(224, 2), le(5, 2), {1, 2, 3}})));
  ASSERT_EQ(sink_.sent.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(sink_.sent[k].bytes,
              expected_status(static_cast<std::uint8_t>(k + 1), 0, cat({le(2048, 4), {0}})));
  }
}

// --- Protocol 2.0, "Control Table Backup (0x20)"; XL430 Backup Ready(147),
// Startup Configuration(60) ---------------------------------------------------------

TEST_F(DynamixelDeviceTest, ABackupStoresAndARestoreRebootsWithTheStoredEeprom) {
  // The e-Manual's example packet (for an XC330, the same layout): store.
  const Bytes store = hex("FFFFFD0001080020 0143 54 52 4C 16F5");
  EXPECT_EQ(store, dxl_instruction(1, 0x20, kBackupStore));
  exchange(write_instruction(1, dxa::kReturnDelayTime, {7}));
  exchange(write_instruction(1, 168, le(dxa::kLed, 2)));
  EXPECT_EQ(exchange(store), expected_status(1, 0, {}));
  EXPECT_EQ(exchange(read_instruction(1, dxa::kBackupReady, 1)), expected_status(1, 0, {1}));
  exchange(write_instruction(1, dxa::kReturnDelayTime, {99}));
  // Restoring: the EEPROM comes back, and the servo reboots.
  EXPECT_EQ(exchange(dxl_instruction(1, 0x20, kBackupRestore)), expected_status(1, 0, {}));
  EXPECT_EQ(device_->item(0, dxa::kReturnDelayTime, 1), 7U);
  EXPECT_TRUE(device_->booting(0));
  run(device_->config().boot_time_s + 0.01);
  // The RAM came back at its defaults (Startup Configuration bit 1 off).
  EXPECT_EQ(device_->item(0, 168, 2), 224U);
  EXPECT_EQ(exchange(read_instruction(1, dxa::kBackupReady, 1)), expected_status(1, 0, {1}));
}

TEST_F(DynamixelDeviceTest, ABackupNeedsTorqueOffAndARestoreNeedsABackup) {
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x20, kBackupRestore))),
            dynamixel_error::kResultFail);  // nothing stored yet
  exchange(write_instruction(1, dxa::kTorqueEnable, {1}));
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x20, kBackupStore))),
            dynamixel_error::kResultFail);
  EXPECT_EQ(error_of(exchange(dxl_instruction(1, 0x20, {0x01, 0x43, 0x54, 0x52, 0x00}))),
            dynamixel_error::kDataRange);
}

TEST_F(DynamixelDeviceTest, StartupConfigurationTurnsTorqueOnAndRestoresRamAtBoot) {
  exchange(write_instruction(1, dxa::kProfileVelocity, le(123, 4)));
  exchange(write_instruction(1, 168, le(dxa::kLed, 2)));
  exchange(dxl_instruction(1, 0x20, kBackupStore));
  exchange(write_instruction(1, dxa::kStartupConfiguration, {0x03}));
  exchange(dxl_instruction(1, 0x08, {}));
  run(device_->config().boot_time_s + 0.01);
  EXPECT_EQ(device_->item(0, dxa::kTorqueEnable, 1), 1U);
  EXPECT_EQ(device_->item(0, dxa::kProfileVelocity, 4), 123U);  // restored from the backup
  EXPECT_EQ(device_->item(0, 168, 2), static_cast<std::uint32_t>(dxa::kLed));
  // With torque on it holds where it stands.
  run(0.1);
  EXPECT_NEAR(rig_->bus().actual_units()[0], 2048.0, 1.0);
}

// --- Protocol 2.0, "Fast Sync Read (0x8A)" ------------------------------------------

/// The e-Manual's Fast Sync Read example: ids 3, 7, 4 at Present Position
/// 166, 2079 and 1023 (joint limits opened so those poses are allowed).
struct FastReadBus {
  FastReadBus() {
    RigDescription r = dynamixel_rig();
    const int ids[3] = {3, 7, 4};
    const double present[3] = {166.0, 2079.0, 1023.0};
    sim::SimConfig sim;
    for (std::size_t j = 0; j < 3; ++j) {
      r.joints[j].servo.channel = ids[j];
      r.joints[j].min_rad = -170.0 * std::numbers::pi / 180.0;
      r.joints[j].max_rad = 170.0 * std::numbers::pi / 180.0;
      const ServoMapping& m = r.joints[j].servo;
      sim.initial_angles_rad[j] =
          (present[j] - m.zero_units) / (m.units_per_rad * static_cast<double>(m.direction));
    }
    rig = make_rig(r, sim);
    device = DynamixelDevice::create(rig->bus()).value();
  }
  std::unique_ptr<SimRig> rig;
  std::unique_ptr<DynamixelDevice> device;
  CaptureSink sink;
};

TEST(DynamixelFastRead, FastSyncReadOfTheEManualIsOnePacketBuiltByThreeServos) {
  FastReadBus b;
  const Bytes fast = hex("FFFFFD00FE0A008A 84000400 030704 20F2");
  EXPECT_EQ(fast, dxl_instruction(kBroadcast, 0x8A, cat({le(132, 2), le(4, 2), {3, 7, 4}})));
  feed(*b.device, *b.rig, fast, b.sink);
  ASSERT_EQ(b.sink.sent.size(), 3U);
  // Each servo's part as the e-Manual lists it.
  EXPECT_EQ(b.sink.sent[0].bytes, hex("FFFFFD00FE190055 00 03 A6000000 8408"));
  EXPECT_EQ(b.sink.sent[1].bytes, hex("00 07 1F080000 16CA"));
  EXPECT_EQ(b.sink.sent[2].bytes, hex("00 04 FF030000 D19E"));
  // The whole is a valid status packet (the last CRC over all before it).
  const Bytes whole = cat({b.sink.sent[0].bytes, b.sink.sent[1].bytes, b.sink.sent[2].bytes});
  EXPECT_EQ(whole, with_crc16(Bytes(whole.begin(), whole.end() - 2)));
  // The parts follow each other on the line.
  EXPECT_DOUBLE_EQ(b.sink.sent[0].delay_s, 500e-6);
  EXPECT_NEAR(b.sink.sent[1].delay_s, 500e-6 + 16 * 10.0 / 57600.0, 1e-12);
}

TEST(DynamixelFastRead, FastBulkReadReadsEachServosOwnItem) {
  FastReadBus b;
  // Present Position of id 7, Present Temperature (146) of id 3.
  feed(*b.device, *b.rig,
       dxl_instruction(kBroadcast, 0x9A,
                       cat({{7}, le(132, 2), le(4, 2), {3}, le(146, 2), le(1, 2)})),
       b.sink);
  const Bytes whole = b.sink.take();
  // Length: instruction, then (error, id, data, CRC) twice: 1 + 8 + 5 = 14;
  // each CRC over the packet so far (the tests' own CRC reference).
  const Bytes expected =
      with_crc16(cat({with_crc16(hex("FFFFFD00FE0E0055 00 07 1F080000")), {0x00, 0x03, 30}}));
  EXPECT_EQ(whole, expected);
}

}  // namespace
}  // namespace swingspin::sim::wire
