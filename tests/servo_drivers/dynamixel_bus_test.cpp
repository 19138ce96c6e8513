// DynamixelBus against a stand-in X-series bus (fake_dynamixel.hpp) on a
// MemoryStream: exact packets (from the e-Manual's formats, CRCs computed
// offline), the lifecycle, the probe's checks, alerts and hardware errors,
// retries, thresholds, a lost link and reconnection, reply deadlines.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "bus_fixture.hpp"
#include "fake_dynamixel.hpp"
#include "servo_test_rigs.hpp"
#include "support/memory_stream.hpp"
#include "swingspin/drivers/dynamixel.hpp"

namespace swingspin::drivers {
namespace {

using Bytes = std::vector<std::uint8_t>;
using servo_test::dynamixel_rig;
using servo_test::FakeDynamixelBus;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const Bytes kPingId1 = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E};
const Bytes kSyncReadPresent123 = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0A, 0x00, 0x82, 0x84,
                                   0x00, 0x04, 0x00, 0x01, 0x02, 0x03, 0x2A, 0x6C};
const Bytes kSyncWriteGoal2048_1000_3000 = {
    0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x16, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00, 0x01, 0x00, 0x08,
    0x00, 0x00, 0x02, 0xE8, 0x03, 0x00, 0x00, 0x03, 0xB8, 0x0B, 0x00, 0x00, 0x47, 0x4C};
const Bytes kTorqueOn123 = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0D, 0x00, 0x83, 0x40, 0x00,
                            0x01, 0x00, 0x01, 0x01, 0x02, 0x01, 0x03, 0x01, 0x97, 0xD1};
const Bytes kTorqueOff123 = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0D, 0x00, 0x83, 0x40, 0x00,
                             0x01, 0x00, 0x01, 0x00, 0x02, 0x00, 0x03, 0x00, 0xFE, 0x51};
const Bytes kReadHardwareErrorId2 = {0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x07, 0x00,
                                     0x02, 0x46, 0x00, 0x01, 0x00, 0x36, 0x93};

/// A ByteStream over a MemoryStream that records each read's timeout.
class TimeoutRecorder final : public ByteStream {
 public:
  explicit TimeoutRecorder(test::MemoryStream::Responder r) : inner(std::move(r)) {}
  IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    read_timeouts.push_back(timeout_s);
    return inner.read(buf, timeout_s);
  }
  IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    return inner.write(bytes, timeout_s);
  }
  IoResult drain() noexcept override { return inner.drain(); }
  void flush_input() noexcept override { inner.flush_input(); }
  int input_waiting() noexcept override { return inner.input_waiting(); }
  [[nodiscard]] const std::string& name() const noexcept override { return inner.name(); }
  test::MemoryStream inner;
  std::vector<double> read_timeouts;
};

class DynamixelBusTest
    : public servo_test::BusFixture<DynamixelBus, FakeDynamixelBus, DynamixelOptions> {
 protected:
  DynamixelBusTest() : BusFixture(dynamixel_rig()) {
    fake.add(1, 2048);
    fake.add(2, 1000);
    fake.add(3, 3000);
  }

  const ServoBus::Units kPresent = {2048.0, 1000.0, 3000.0};

  void activate_ok() {
    ASSERT_TRUE(bus->activate(kPresent)) << bus->last_error();
    ASSERT_EQ(bus->state(), DeviceState::active);
  }

  FakeDynamixelBus::Servo& servo(std::uint8_t id) { return fake.servos.at(id); }
};

TEST_F(DynamixelBusTest, OpenPingsEveryIdFirstAndWritesNothing) {
  open_ok();
  EXPECT_EQ(stream->writes.front(), kPingId1);
  std::vector<std::uint8_t> instructions;
  for (const auto& i : fake.received) {
    instructions.push_back(i.instruction);
  }
  // Per id: Ping, Read 68, 9, 64, 11, 48 (8 bytes), 70; then Sync Read 132.
  const Bytes per_id = {0x01, 0x02, 0x02, 0x02, 0x02, 0x02, 0x02};
  Bytes expected;
  for (int k = 0; k < 3; ++k) {
    expected.insert(expected.end(), per_id.begin(), per_id.end());
  }
  expected.push_back(0x82);
  EXPECT_EQ(instructions, expected);
  EXPECT_EQ(stream->writes.back(), kSyncReadPresent123);
  EXPECT_TRUE(fake.of(0x03).empty());
  EXPECT_TRUE(fake.of(0x83).empty());
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_TRUE(bus->has_position_feedback());
  EXPECT_EQ(bus->servos()[0].model_number, 1030);
  EXPECT_EQ(bus->servos()[0].firmware_version, 38);
  EXPECT_EQ(bus->servos()[1].return_delay_raw, 250);
  EXPECT_EQ(bus->servos()[2].present_position_at_open, 3000);
}

TEST_F(DynamixelBusTest, AMissingIdFailsOpenNamingItAndItsJoint) {
  fake.servos.erase(3);
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::timeout);
  EXPECT_NE(r.error().message.find("id 3"), std::string::npos);
  EXPECT_NE(r.error().message.find("'axial_rotation'"), std::string::npos);
  EXPECT_NE(r.error().message.find("did not answer Ping"), std::string::npos);
  EXPECT_NE(r.error().message.find("57600"), std::string::npos);
}

TEST_F(DynamixelBusTest, AServoOutsidePositionModeIsRefusedByName) {
  servo(2).table[11] = 1;
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::device_config);
  EXPECT_NE(r.error().message.find("id 2"), std::string::npos);
  EXPECT_NE(r.error().message.find("velocity control"), std::string::npos);
  EXPECT_TRUE(fake.of(0x03).empty());  // nothing was changed
}

TEST_F(DynamixelBusTest, PositionModeIsSetOnRequestOnlyWithTorqueOff) {
  servo(2).table[11] = 4;  // extended position
  DynamixelOptions o;
  o.set_position_mode = true;
  open_ok(o);
  EXPECT_EQ(servo(2).table[11], 3);
  ASSERT_EQ(fake.of(0x03).size(), 1U);
  EXPECT_EQ(fake.of(0x03)[0].params, (Bytes{11, 0, 3}));

  servo(3).table[11] = 1;
  servo(3).table[64] = 1;  // torque on
  auto r = open_bus(o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::invalid_state);
  EXPECT_NE(r.error().message.find("torque on"), std::string::npos);
  EXPECT_EQ(servo(3).table[11], 1);
}

TEST_F(DynamixelBusTest, ARigRangeBeyondTheServosLimitsIsRefused) {
  FakeDynamixelBus::set32(servo(1), 48, 3000);  // max position limit
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::device_config);
  EXPECT_NE(r.error().message.find("position limits 0..3000"), std::string::npos);
}

TEST_F(DynamixelBusTest, AStatusReturnLevelOfZeroIsExplained) {
  servo(1).table[68] = 0;
  // Such a servo answers Ping only.
  fake.tamper = [this](const Bytes& reply) {
    return servo(1).table[68] == 0 && fake.received.back().instruction != 0x01 ? Bytes{} : reply;
  };
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::timeout);
  EXPECT_NE(r.error().message.find("Status Return Level (68)"), std::string::npos);
  EXPECT_EQ(r.error().message.find("line noise"), std::string::npos) << r.error().message;
}

/// Flips one bit of the CRC of every reply while `corrupt` says so (the
/// reply's index counted from 0), as a noisy line does.
std::function<Bytes(const Bytes&)> corrupting(std::function<bool(int)> corrupt) {
  auto n = std::make_shared<int>(0);
  return [n, corrupt = std::move(corrupt)](const Bytes& reply) {
    Bytes r = reply;
    if (!r.empty() && corrupt((*n)++)) {
      r.back() ^= 0x10;
    }
    return r;
  };
}

TEST_F(DynamixelBusTest, CorruptedReadRepliesAreLineNoiseNotAStatusReturnLevel) {
  // Ping answers come through; every Read reply of id 1 fails its CRC.
  fake.tamper = [this, inner = corrupting([](int) { return true; })](const Bytes& reply) {
    return fake.received.back().instruction == 0x02 ? inner(reply) : reply;
  };
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::device);
  const std::string& m = r.error().message;
  EXPECT_EQ(m.find("may be 0"), std::string::npos) << m;
  EXPECT_EQ(m.find("set it to 1 or 2"), std::string::npos) << m;
  EXPECT_NE(m.find("reading Status Return Level (68) failed (replies that fail their checks, 9 "
                   "attempts)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("9 CRC errors"), std::string::npos) << m;
  EXPECT_NE(m.find("line noise, not a setting of the device"), std::string::npos) << m;
}

TEST_F(DynamixelBusTest, TimeoutsAfterCorruptedRepliesAreLineNoiseToo) {
  // A corrupted LEN leaves the driver waiting for bytes that never come:
  // timeouts, with garbage on the line. Not a Status Return Level of 0.
  fake.tamper = [this](const Bytes& reply) {
    if (fake.received.back().instruction != 0x02) {
      return reply;
    }
    Bytes r = reply;
    r[5] = 0x40;  // LEN 64: far more than comes
    return r;
  };
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::timeout);
  EXPECT_EQ(r.error().message.find("may be 0"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("line noise"), std::string::npos) << r.error().message;
}

TEST_F(DynamixelBusTest, OpenRidesOutTheCorruptionTheTickPathRidesOut) {
  // Five corrupted replies, then a good one, over and over: every exchange
  // of the probe needs six attempts, two transactions of three. The tick
  // path latches a fault only after nine (three transactions), so must the
  // start: it succeeds, and counts what it saw.
  fake.tamper = corrupting([](int k) { return k % 6 != 5; });
  open_ok();
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_GT(bus->counters().crc_errors, 40U);
  EXPECT_EQ(bus->counters().crc_errors, bus->counters().bad_replies);
  EXPECT_EQ(bus->counters().crc_errors, 5U * bus->counters().failed_transactions);
  // The first read of a session, before anything moves, has that budget
  // too; and so has the activation.
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ((*p)[1], 1000.0);
  activate_ok();
  const DeviceStatus st = bus->status();
  EXPECT_EQ(st.state, DeviceState::active);
  EXPECT_EQ(st.counters.crc_errors, bus->counters().crc_errors);
  EXPECT_NE(st.name.find("Dynamixel bus on memory"), std::string::npos) << st.name;
}

TEST_F(DynamixelBusTest, CorruptionBeyondTheBudgetFailsOpenSayingItIsLineNoise) {
  fake.tamper = corrupting([](int k) { return k % 10 != 9; });  // nine in a row
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("Ping failed (replies that fail their checks, 9 attempts)"),
            std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("9 CRC errors"), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find("check its id"), std::string::npos) << r.error().message;
}

TEST_F(DynamixelBusTest, AHardwareErrorAtOpenLeavesTheBusInFaultForReboot) {
  servo(2).table[70] = 0x24;
  open_ok();
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
  EXPECT_NE(bus->last_error().find("id 2"), std::string_view::npos);
  EXPECT_NE(bus->last_error().find("overheating error, overload error"), std::string_view::npos);
  EXPECT_FALSE(bus->activate(kPresent));
  EXPECT_FALSE(bus->clear_fault().ok());  // it persists

  ASSERT_TRUE(bus->reboot().ok()) << bus->last_error();
  EXPECT_EQ(fake.reboots, 3);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(servo(2).table[70], 0);
  activate_ok();
}

TEST_F(DynamixelBusTest, ActivateSeedsGoalFromHoldUnitsThenEnablesTorque) {
  open_ok();
  const std::size_t n = writes();
  activate_ok();
  // Sync Read of Goal Position (116, 4 bytes) of ids 1, 2, 3, by the
  // fake's own encoder.
  const Bytes sync_read_goal =
      FakeDynamixelBus::packet(0xFE, {0x82, 0x74, 0x00, 0x04, 0x00, 0x01, 0x02, 0x03});
  const std::vector<Bytes> expected = {kSyncReadPresent123, kSyncWriteGoal2048_1000_3000,
                                       sync_read_goal, kTorqueOn123};
  ASSERT_EQ(writes(), n + 5);
  EXPECT_EQ(std::vector<Bytes>(stream->writes.begin() + static_cast<std::ptrdiff_t>(n),
                               stream->writes.begin() + static_cast<std::ptrdiff_t>(n + 4)),
            expected);
  EXPECT_EQ(fake.received.back().instruction, 0x82);  // Sync Read of Torque Enable
  EXPECT_EQ(fake.received.back().params, (Bytes{64, 0, 1, 0, 1, 2, 3}));
  for (std::uint8_t id = 1; id <= 3; ++id) {
    EXPECT_EQ(servo(id).table[64], 1);
  }
  EXPECT_EQ(FakeDynamixelBus::get32(servo(2), 116), 1000);
}

/// Loses the first `n` Sync Writes at `address` (as the line corrupting
/// them: the servos drop a packet whose CRC fails, and say nothing).
std::function<bool(const FakeDynamixelBus::Instruction&)> lose_sync_writes(std::uint8_t address,
                                                                           int n) {
  auto left = std::make_shared<int>(n);
  return [address, left](const FakeDynamixelBus::Instruction& i) {
    if (i.instruction != 0x83 || i.params.empty() || i.params[0] != address || *left == 0) {
      return false;
    }
    --*left;
    return true;
  };
}

TEST_F(DynamixelBusTest, ASyncWriteTheLineLostIsSentAgainUntilTheServosShowIt) {
  open_ok();
  // The goal left in a servo differs from the hold (a servo that missed
  // the new goal would drive to it once its torque is on).
  FakeDynamixelBus::set32(servo(2), 116, 1090);
  fake.lose = lose_sync_writes(116, 1);
  ASSERT_TRUE(bus->activate(kPresent)) << bus->last_error();
  EXPECT_EQ(FakeDynamixelBus::get32(servo(2), 116), 1000);
  EXPECT_EQ(fake.of(0x83).size(), 3U) << "goal twice, torque once";
  bus->deactivate();
  ASSERT_EQ(servo(1).table[64], 0);
  fake.lose = lose_sync_writes(64, 1);
  const std::size_t sync_writes = fake.of(0x83).size();
  ASSERT_TRUE(bus->activate(kPresent)) << bus->last_error();
  EXPECT_EQ(fake.of(0x83).size(), sync_writes + 3U) << "goal once, torque twice";
  EXPECT_EQ(servo(1).table[64], 1);
}

TEST_F(DynamixelBusTest, TorqueNeverGoesOnOverAGoalAServoKeepsMissing) {
  open_ok();
  FakeDynamixelBus::set32(servo(3), 116, 3090);
  fake.lose = lose_sync_writes(116, 9);  // (1 + retries) x failure_threshold writes, all lost
  EXPECT_FALSE(bus->activate(kPresent));
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_NE(bus->last_error().find("id 3 (joint 2 'axial_rotation')"), std::string_view::npos)
      << bus->last_error();
  EXPECT_NE(bus->last_error().find("did not take Goal Position 3000 (116) in 9 writes"),
            std::string_view::npos)
      << bus->last_error();
  EXPECT_EQ(fake.of(0x83).size(), 9U) << "no torque write";
  for (std::uint8_t id = 1; id <= 3; ++id) {
    EXPECT_EQ(servo(id).table[64], 0) << "id " << int{id};
  }
  EXPECT_TRUE(bus->activate(kPresent)) << bus->last_error();  // the line clean again
}

TEST_F(DynamixelBusTest, AHoldFarFromWhereTheServoStandsIsRefused) {
  open_ok();
  const std::size_t goals = fake.of(0x83).size();
  EXPECT_FALSE(bus->activate({2048.0, 1600.0, 3000.0}));
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(fake.of(0x83).size(), goals);  // no goal, no torque
  EXPECT_NE(bus->last_error().find("'elevation'"), std::string_view::npos);
  EXPECT_EQ(bus->counters().rejected_targets, 1U);
}

TEST_F(DynamixelBusTest, WriteTargetsIsOneSyncWriteOfRoundedCounts) {
  open_ok();
  activate_ok();
  const std::size_t n = writes();
  ASSERT_TRUE(bus->write_targets({2047.6, 1000.4, 2999.5}));
  ASSERT_EQ(writes(), n + 1);
  EXPECT_EQ(stream->writes.back(), kSyncWriteGoal2048_1000_3000);
  ASSERT_TRUE(bus->write_targets({600.0, 3500.0, 2048.0}));
  EXPECT_EQ(FakeDynamixelBus::get32(servo(1), 116), 600);
  EXPECT_EQ(FakeDynamixelBus::get32(servo(2), 116), 3500);
  EXPECT_EQ(bus->counters().target_writes, 2U);
}

TEST_F(DynamixelBusTest, ReadPositionsIsOneSyncReadOfPresentPosition) {
  open_ok();
  FakeDynamixelBus::set32(servo(3), 132, 2900);
  const std::size_t n = writes();
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(writes(), n + 1);
  EXPECT_EQ(stream->writes.back(), kSyncReadPresent123);
  EXPECT_DOUBLE_EQ((*p)[0], 2048.0);
  EXPECT_DOUBLE_EQ((*p)[1], 1000.0);
  EXPECT_DOUBLE_EQ((*p)[2], 2900.0);
}

TEST_F(DynamixelBusTest, NanOrOutOfRangeTargetsNeverReachTheWire) {
  open_ok();
  activate_ok();
  const std::size_t n = writes();
  EXPECT_FALSE(bus->write_targets({kNaN, 2048.0, 2048.0}));
  EXPECT_FALSE(bus->write_targets({2048.0, -std::numeric_limits<double>::infinity(), 2048.0}));
  EXPECT_FALSE(bus->write_targets({2048.0, 2048.0, 3584.5}));
  EXPECT_FALSE(bus->write_targets({511.0, 2048.0, 2048.0}));
  EXPECT_EQ(writes(), n);
  EXPECT_EQ(bus->counters().rejected_targets, 4U);
  EXPECT_EQ(bus->state(), DeviceState::active);
}

TEST_F(DynamixelBusTest, AnAlertBitReadsHardwareErrorStatusAndFaultsWithNames) {
  open_ok();
  activate_ok();
  servo(2).table[70] = 0x24;  // overheating + overload
  servo(2).table[64] = 0;     // the shutdown took torque off
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
  // Hardware Error Status of id 2 read, then the release (torque off).
  const auto n = stream->writes.size();
  EXPECT_EQ(stream->writes[n - 2], kReadHardwareErrorId2);
  EXPECT_EQ(stream->writes[n - 1], kTorqueOff123);
  EXPECT_NE(bus->last_error().find("id 2"), std::string_view::npos);
  EXPECT_NE(bus->last_error().find("'elevation'"), std::string_view::npos);
  EXPECT_NE(bus->last_error().find("0x24"), std::string_view::npos);
  EXPECT_NE(bus->last_error().find("overheating error, overload error"), std::string_view::npos);
  EXPECT_EQ(bus->servos()[1].hardware_errors, 0x24);
  EXPECT_FALSE(bus->write_targets(kPresent));
}

TEST_F(DynamixelBusTest, TheHealthCheckFindsAHardwareErrorBetweenWrites) {
  DynamixelOptions o;
  o.health_check_every = 2;
  open_ok(o);
  activate_ok();
  EXPECT_TRUE(bus->write_targets(kPresent));
  servo(3).table[70] = 0x01;  // input voltage
  EXPECT_FALSE(bus->write_targets(kPresent));
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
  EXPECT_NE(bus->last_error().find("input voltage error"), std::string_view::npos);
  EXPECT_EQ(bus->counters().health_checks, 1U);
}

TEST_F(DynamixelBusTest, ADueHealthCheckGoesInTheSameWriteAsTheTargets) {
  DynamixelOptions o;
  o.health_check_every = 1;
  open_ok(o);
  activate_ok();  // the activation itself is not folded: torque on, checked
  const ServoBus::Units target = {2100.0, 1000.0, 3000.0};
  for (int i = 0; i < 3; ++i) {
    const std::size_t n = writes();
    ASSERT_TRUE(bus->write_targets(target)) << bus->last_error();
    ASSERT_EQ(writes(), n + 1) << "one write: the Sync Write, then the Sync Read";
    const Bytes& w = stream->writes.back();
    // FF FF FD 00 | FE | LEN_L LEN_H | instruction ...
    ASSERT_GT(w.size(), 8U);
    EXPECT_EQ(w[4], 0xFE);
    EXPECT_EQ(w[7], 0x83) << "Sync Write first";
    const std::size_t second =
        7U + (static_cast<std::size_t>(w[5]) | (static_cast<std::size_t>(w[6]) << 8U));
    ASSERT_LT(second + 8U, w.size());
    EXPECT_EQ(Bytes(w.begin() + static_cast<std::ptrdiff_t>(second),
                    w.begin() + static_cast<std::ptrdiff_t>(second) + 4),
              (Bytes{0xFF, 0xFF, 0xFD, 0x00}));
    EXPECT_EQ(w[second + 7], 0x82) << "then the Sync Read";
    EXPECT_EQ(w[second + 8], 70) << "of Hardware Error Status (70)";
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_EQ(bus->counters().target_writes, 3U);
  EXPECT_EQ(bus->counters().health_checks, 3U);
  EXPECT_EQ(servo(1).table[116], 0x34) << "Goal Position 2100 = 0x0834 applied";
  EXPECT_EQ(servo(1).table[117], 0x08);
  servo(2).table[70] = 0x04;  // overheating: found by the folded check
  EXPECT_FALSE(bus->write_targets(kPresent));
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
}

TEST_F(DynamixelBusTest, AnErrorNumberIsARefusedInstruction) {
  open_ok();
  servo(1).forced_error = 4;  // data range error
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::rejected_command);
  EXPECT_NE(bus->last_error().find("data range error"), std::string_view::npos);
  EXPECT_EQ(bus->counters().retries, 0U);  // refusals are not retried
}

TEST_F(DynamixelBusTest, AServoReportingACrcErrorIsAskedAgain) {
  open_ok();
  servo(1).forced_error = 3;  // it got a corrupted instruction
  int calls = 0;
  fake.tamper = [&](const Bytes& reply) {
    if (++calls == 1) {
      servo(1).forced_error = 0;  // after this (already built) reply
    }
    return reply;
  };
  EXPECT_TRUE(bus->read_positions().has_value());
  EXPECT_EQ(bus->counters().bad_replies, 1U);
  EXPECT_EQ(bus->counters().crc_errors, 1U);  // as the servo reported it
  EXPECT_EQ(bus->state(), DeviceState::inactive);
}

TEST_F(DynamixelBusTest, ACorruptedStatusIsCountedAndRetriedNeverUsed) {
  open_ok();
  activate_ok();
  int replies = 0;
  fake.tamper = [&](const Bytes& reply) {
    Bytes r = reply;
    if (++replies == 1) {
      r[10] ^= 0x04;  // a bit of id 1's present position
    }
    return r;
  };
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ((*p)[0], 2048.0);  // the retried, clean reading
  EXPECT_EQ(bus->counters().bad_replies, 1U);
  EXPECT_EQ(bus->counters().crc_errors, 1U);
  EXPECT_EQ(bus->counters().retries, 1U);
}

TEST_F(DynamixelBusTest, GarbageBeforeAStatusIsSkippedAndCounted) {
  open_ok();
  fake.garbage_before_reply = {0x00, 0xFF, 0x13, 0xFF, 0xFF};
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ((*p)[2], 3000.0);
  EXPECT_EQ(bus->counters().bad_replies, 0U);
  EXPECT_EQ(bus->counters().discarded_bytes, 5U);
}

TEST_F(DynamixelBusTest, AnAdaptersEchoIsSkipped) {
  fake.echo = true;
  open_ok();
  activate_ok();
  EXPECT_TRUE(bus->read_positions().has_value());
  EXPECT_EQ(bus->counters().bad_replies, 0U);
}

TEST_F(DynamixelBusTest, AStatusFromAnIdNotAskedIsABadReply) {
  open_ok();
  fake.tamper = [](const Bytes& reply) {
    Bytes r = FakeDynamixelBus::status(9, 0, {0, 0, 0, 0});
    r.insert(r.end(), reply.begin(), reply.end());
    return r;
  };
  // Inactive: the read has the whole budget of the tick path, three
  // transactions of three attempts, and then the fault the tick path
  // would have latched.
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->counters().bad_replies, 9U);
  EXPECT_EQ(bus->counters().crc_errors, 0U);
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::bad_reply);
  EXPECT_NE(bus->last_error().find("the replies failed their checks (line noise"),
            std::string_view::npos)
      << bus->last_error();
}

TEST_F(DynamixelBusTest, TruncatedRepliesTimeOutAndLatchAtTheThreshold) {
  open_ok();
  activate_ok();
  fake.tamper = [](const Bytes& reply) { return Bytes(reply.begin(), reply.end() - 3); };
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::timeout);
  EXPECT_EQ(bus->counters().timeouts, 9U);
  EXPECT_EQ(stream->writes.back(), kTorqueOff123);  // released
  // The person sees why, not only a state.
  EXPECT_NE(
      bus->last_error().find("3 transactions in a row failed every attempt (the last: timeout)"),
      std::string_view::npos)
      << bus->last_error();
}

TEST_F(DynamixelBusTest, ALostLinkStopsWritingAndReconnectLandsInactive) {
  open_ok();
  activate_ok();
  stream->link_lost = true;
  const std::size_t n = writes();
  EXPECT_FALSE(bus->write_targets(kPresent));
  EXPECT_EQ(bus->state(), DeviceState::reconnecting);
  EXPECT_EQ(bus->fault(), DeviceFault::link_lost);
  EXPECT_FALSE(bus->read_positions().has_value());
  bus->deactivate();
  const Status rebooted = bus->reboot();
  ASSERT_FALSE(rebooted.ok());
  EXPECT_EQ(rebooted.error().code, ErrorCode::invalid_state);
  EXPECT_EQ(writes(), n);

  ASSERT_TRUE(bus->reconnect().ok()) << bus->last_error();
  EXPECT_EQ(reopens, 1);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(stream->writes.front(), kPingId1);
  EXPECT_FALSE(bus->write_targets(kPresent));
  EXPECT_EQ(bus->counters().reconnects, 1U);
}

TEST_F(DynamixelBusTest, DeactivateTurnsTorqueOff) {
  open_ok();
  activate_ok();
  bus->deactivate();
  EXPECT_EQ(stream->writes.back(), kTorqueOff123);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(servo(1).table[64], 0);
}

TEST_F(DynamixelBusTest, RebootIsRefusedWhileActive) {
  open_ok();
  activate_ok();
  const Status s = bus->reboot();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::invalid_state);
  EXPECT_NE(s.error().message.find("Active"), std::string::npos);
  const Status r = bus->reconnect();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_state);
  EXPECT_NE(r.error().message.find("reconnect while Active"), std::string::npos);
  EXPECT_EQ(fake.reboots, 0);
}

TEST_F(DynamixelBusTest, ReplyDeadlinesIncludeEachServosReturnDelayAndWireTime) {
  auto s = std::make_unique<TimeoutRecorder>(fake.responder());
  TimeoutRecorder* rec = s.get();
  DynamixelOptions o;
  o.link.reply_timeout_s = 0.010;
  auto r = DynamixelBus::open(dynamixel_rig(), std::move(s), {}, o);
  ASSERT_TRUE(r) << r.error().message;
  rec->read_timeouts.clear();
  ASSERT_TRUE(r.value()->read_positions().has_value());
  ASSERT_FALSE(rec->read_timeouts.empty());
  // 10 ms + request 17 B + 3 x (500 us + 15 B) at 57600 baud.
  const double expected = 0.010 + 17 * 10.0 / 57600 + 3 * (500e-6 + 15 * 10.0 / 57600);
  EXPECT_NEAR(rec->read_timeouts.front(), expected, 1e-3);
  EXPECT_GT(rec->read_timeouts.front(), expected - 1e-3);
  EXPECT_LE(rec->read_timeouts.front(), expected + 1e-9);
}

TEST_F(DynamixelBusTest, RigsAndOptionsTheBusCannotServeAreRefused) {
  RigDescription rig = dynamixel_rig();
  rig.joints[0].servo.bus = BusKind::maestro;
  auto r = open_bus({}, rig);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::usage);
  EXPECT_NE(r.error().message.find("not dynamixel"), std::string::npos);
  r = open_bus({}, dynamixel_rig({1, 2, 1}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::duplicate_name);
  EXPECT_NE(r.error().message.find("id 1 is also joint 0"), std::string::npos);
  r = open_bus({}, dynamixel_rig({1, 2, 253}));
  ASSERT_FALSE(r);
  DynamixelOptions o;
  o.baud = 100;
  EXPECT_FALSE(open_bus(o));
  o = {};
  o.max_activation_jump_units = kNaN;
  EXPECT_FALSE(open_bus(o));
  EXPECT_TRUE(fake.received.empty());
}

}  // namespace
}  // namespace swingspin::drivers
