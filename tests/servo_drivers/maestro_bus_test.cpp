// MaestroBus against a stand-in Maestro (fake_maestro.hpp) on a
// MemoryStream: the exact bytes of each operation (hand-encoded from the
// manual, 0J40 section 5), the lifecycle, retries, thresholds, faults, a
// lost link and reconnection.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "bus_fixture.hpp"
#include "fake_maestro.hpp"
#include "servo_test_rigs.hpp"
#include "support/memory_stream.hpp"
#include "swingspin/drivers/maestro.hpp"

namespace swingspin::drivers {
namespace {

using Bytes = std::vector<std::uint8_t>;
using servo_test::FakeMaestro;
using servo_test::maestro_rig;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class MaestroBusTest : public servo_test::BusFixture<MaestroBus, FakeMaestro, MaestroOptions> {
 protected:
  MaestroBusTest() : BusFixture(maestro_rig()) {}

  void activate_ok(const ServoBus::Units& hold = {1500.0, 2300.0, 1100.3}) {
    ASSERT_TRUE(bus->activate(hold)) << bus->last_error();
    ASSERT_EQ(bus->state(), DeviceState::active);
  }
};

TEST_F(MaestroBusTest, OpenReadsBeforeItWritesAndSetsTheRigsLimits) {
  open_ok();
  // Speed 160 (4000 us/s) = 20 01, acceleration 128 (40000 us/s^2) = 00 01.
  const std::vector<Bytes> expected = {
      {0xA1},
      {0x87, 0x03, 0x20, 0x01, 0x89, 0x03, 0x00, 0x01},
      {0x87, 0x04, 0x20, 0x01, 0x89, 0x04, 0x00, 0x01},
      {0x87, 0x05, 0x20, 0x01, 0x89, 0x05, 0x00, 0x01},
      {0x90, 0x03},
      {0x90, 0x04},
      {0x90, 0x05},
      {0xA1},
  };
  EXPECT_EQ(stream->writes, expected);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(bus->fault(), DeviceFault::none);
  EXPECT_FALSE(bus->has_position_feedback());
  EXPECT_EQ(fake.speed[3], 160);
  EXPECT_EQ(fake.acceleration[5], 128);
  ASSERT_TRUE(bus->speed_limits().has_value());
  EXPECT_EQ((*bus->speed_limits())[1], 160);
}

TEST_F(MaestroBusTest, OpenWithDeviceSettingsSendsNoLimitsAndUnlimitedSendsZero) {
  MaestroOptions o;
  o.limits = MaestroLimits::device_settings;
  open_ok(o);
  for (const Bytes& w : stream->writes) {
    EXPECT_NE(w[0], 0x87);
    EXPECT_NE(w[0], 0x89);
  }
  EXPECT_FALSE(bus->speed_limits().has_value());
  o.limits = MaestroLimits::unlimited;
  fake.speed[3] = 99;
  open_ok(o);
  EXPECT_EQ(stream->writes[1], (Bytes{0x87, 0x03, 0x00, 0x00, 0x89, 0x03, 0x00, 0x00}));
  EXPECT_EQ(fake.speed[3], 0);
}

TEST_F(MaestroBusTest, PololuProtocolWithCrcFramesEveryPacket) {
  fake.pololu = true;
  fake.crc = true;
  MaestroOptions o;
  o.framing = {maestro::Protocol::pololu, 12, true};
  open_ok(o);
  // CRC-7 bytes computed offline by the manual's algorithm.
  EXPECT_EQ(stream->writes.front(), (Bytes{0xAA, 0x0C, 0x21, 0x78}));
  EXPECT_EQ(stream->writes[4], (Bytes{0xAA, 0x0C, 0x10, 0x03, 0x53}));
  const std::size_t n = writes();
  activate_ok({1500.0, 2300.0, 1100.3});
  ASSERT_GE(writes(), n + 2);
  const Bytes& targets = stream->writes[n + 1];
  ASSERT_GE(targets.size(), 7U);
  EXPECT_EQ(Bytes(targets.begin(), targets.begin() + 7),
            (Bytes{0xAA, 0x0C, 0x04, 0x03, 0x70, 0x2E, 0x40}));
  EXPECT_EQ(fake.target[4], 9200);
  EXPECT_EQ(fake.errors, 0);  // the fake checked every CRC
}

TEST_F(MaestroBusTest, ASilentMaestroFailsOpenWithTheSettingsToCheck) {
  fake.drop_replies = 1000;
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::timeout);
  EXPECT_NE(r.error().message.find("did not answer Get Errors"), std::string::npos);
  EXPECT_NE(r.error().message.find("compact protocol"), std::string::npos);
  EXPECT_NE(r.error().message.find("memory"), std::string::npos);  // the port
  // One Get Errors, with the budget of a start ((1 + 2 retries) x
  // failure_threshold 3: what the tick path gets before it latches a
  // fault), nothing else.
  EXPECT_EQ(fake.commands(), Bytes(9, 0xA1));
  EXPECT_NE(r.error().message.find("9 attempts"), std::string::npos) << r.error().message;
}

TEST_F(MaestroBusTest, OpenRidesOutAsManyLostRepliesAsTheTickPathDoes) {
  // Eight lost replies in a row: more than one transaction's three
  // attempts, fewer than the nine the tick path gets before a fault.
  fake.drop_replies = 8;
  open_ok();
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(bus->counters().timeouts, 8U);
  EXPECT_EQ(bus->counters().failed_transactions, 2U);
  // The first Get Errors, asked nine times: eight lost, one answered.
  const Bytes c = fake.commands();
  ASSERT_GE(c.size(), 10U);
  EXPECT_EQ(Bytes(c.begin(), c.begin() + 9), Bytes(9, 0xA1));
  EXPECT_NE(c[9], 0xA1) << "then the probe goes on";
}

TEST_F(MaestroBusTest, ErrorsOnOurOwnCommandsFailOpenNamingThem) {
  fake.sticky_errors = maestro::error_bit::kSerialCrc;
  auto r = open_bus();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::device);
  EXPECT_NE(r.error().message.find("serial CRC error"), std::string::npos);
  EXPECT_NE(r.error().message.find("CRC setting (off)"), std::string::npos);
}

TEST_F(MaestroBusTest, ErrorsLatchedBeforeWeCameAreClearedAndKept) {
  fake.errors = maestro::error_bit::kSerialTimeout;
  open_ok();
  EXPECT_EQ(bus->errors_at_open(), maestro::error_bit::kSerialTimeout);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
}

TEST_F(MaestroBusTest, NoTargetIsWrittenBeforeTheProbeReads) {
  open_ok();
  const Bytes c = fake.commands();
  for (const std::uint8_t cmd : c) {
    EXPECT_NE(cmd, 0x84);
    EXPECT_NE(cmd, 0x9F);
  }
  // And a bus that failed its probe wrote none either.
  FakeMaestro silent;
  silent.drop_replies = 1000;
  auto s = std::make_unique<test::MemoryStream>(silent.responder());
  auto r = MaestroBus::open(maestro_rig(), std::move(s), {}, {});
  ASSERT_FALSE(r);
  for (const std::uint8_t cmd : silent.commands()) {
    EXPECT_EQ(cmd, 0xA1);
  }
}

TEST_F(MaestroBusTest, ActivateSeedsTheTargetsFromHoldUnits) {
  open_ok();
  const std::size_t n = writes();
  activate_ok({1500.0, 2300.0, 1100.3});
  // Get Errors, the three targets (6000, 9200, 4401), Get Errors.
  const std::vector<Bytes> expected = {
      {0xA1},
      {0x84, 0x03, 0x70, 0x2E, 0x84, 0x04, 0x70, 0x47, 0x84, 0x05, 0x31, 0x22},
      {0xA1},
  };
  EXPECT_EQ(writes_from(n), expected);
  EXPECT_EQ(fake.target[3], 6000);
  EXPECT_EQ(fake.target[4], 9200);
  EXPECT_EQ(fake.target[5], 4401);
}

TEST_F(MaestroBusTest, MiniMaestroSendsOneSetMultipleTargetsForConsecutiveChannels) {
  MaestroOptions o;
  o.mini_maestro = true;
  open_ok(o);
  const std::size_t n = writes();
  activate_ok({1500.0, 2300.0, 1100.3});
  EXPECT_EQ(stream->writes[n + 1], (Bytes{0x9F, 0x03, 0x03, 0x70, 0x2E, 0x70, 0x47, 0x31, 0x22}));
  // Joints on channels 5, 3, 4: the packet is by channel.
  open_ok(o, maestro_rig({5, 3, 4}));
  const std::size_t m = writes();
  activate_ok({1500.0, 2300.0, 1100.3});
  EXPECT_EQ(stream->writes[m + 1], (Bytes{0x9F, 0x03, 0x03, 0x70, 0x47, 0x31, 0x22, 0x70, 0x2E}));
  EXPECT_EQ(fake.target[5], 6000);
}

TEST_F(MaestroBusTest, ChannelsWithGapsGetOneSetTargetEach) {
  MaestroOptions o;
  o.mini_maestro = true;
  open_ok(o, maestro_rig({0, 2, 7}));
  const std::size_t n = writes();
  activate_ok({1500.0, 1500.0, 1500.0});
  EXPECT_EQ(stream->writes[n + 1],
            (Bytes{0x84, 0x00, 0x70, 0x2E, 0x84, 0x02, 0x70, 0x2E, 0x84, 0x07, 0x70, 0x2E}));
}

TEST_F(MaestroBusTest, WriteTargetsRoundsToQuarterMicroseconds) {
  open_ok();
  activate_ok();
  const std::size_t n = writes();
  ASSERT_TRUE(bus->write_targets({1500.1, 1500.13, 2500.0}));
  // 6000.4 -> 6000, 6000.52 -> 6001 (71 2E), 10000 (10 4E).
  EXPECT_EQ(writes_from(n), (std::vector<Bytes>{{0x84, 0x03, 0x70, 0x2E, 0x84, 0x04, 0x71, 0x2E,
                                                 0x84, 0x05, 0x10, 0x4E}}));
  EXPECT_EQ(bus->counters().target_writes, 1U);
}

TEST_F(MaestroBusTest, ATargetAHairPastTheRangeEndIsTheEnd) {
  open_ok();
  activate_ok();
  ASSERT_TRUE(bus->write_targets({2500.0 + 1e-10, 500.0 - 1e-10, 1500.0}));
  EXPECT_EQ(fake.target[3], 10000);
  EXPECT_EQ(fake.target[4], 2000);
}

TEST_F(MaestroBusTest, NanOrOutOfRangeTargetsNeverReachTheWire) {
  open_ok();
  activate_ok();
  const std::size_t n = writes();
  const std::vector<ServoBus::Units> bad = {
      {kNaN, 1500.0, 1500.0},    {1500.0, std::numeric_limits<double>::infinity(), 1500.0},
      {1500.0, 1500.0, 2500.01}, {1500.0, 1500.0, 499.0},
      {-1500.0, 1500.0, 1500.0},
  };
  for (const auto& u : bad) {
    EXPECT_FALSE(bus->write_targets(u));
  }
  EXPECT_EQ(writes(), n);  // nothing at all was written
  EXPECT_EQ(bus->counters().rejected_targets, bad.size());
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_NE(bus->last_error().find("nothing was written"), std::string_view::npos);
  EXPECT_NE(bus->last_error().find("'plane_of_elevation'"), std::string_view::npos);
  // Nor through activate.
  bus->deactivate();
  const std::size_t m = writes();
  EXPECT_FALSE(bus->activate({kNaN, 1500.0, 1500.0}));
  EXPECT_EQ(writes(), m);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
}

TEST_F(MaestroBusTest, WritesAreRefusedUntilActivated) {
  open_ok();
  const std::size_t n = writes();
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(writes(), n);
  EXPECT_EQ(bus->counters().rejected_targets, 1U);
}

TEST_F(MaestroBusTest, GetErrorsFollowsEveryNthWrite) {
  MaestroOptions o;
  o.health_check_every = 3;
  open_ok(o);
  activate_ok();
  const std::size_t n = fake.packets.size();
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  }
  Bytes cmds;
  for (std::size_t i = n; i < fake.packets.size(); ++i) {
    cmds.push_back(fake.packets[i][0]);
  }
  EXPECT_EQ(cmds, (Bytes{0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0xA1,
                         0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0x84, 0xA1}));
  EXPECT_EQ(bus->counters().health_checks, 2U);
}

TEST_F(MaestroBusTest, ADueGetErrorsGoesInTheSameWriteAsTheTargets) {
  MaestroOptions o;
  o.health_check_every = 1;
  open_ok(o);
  activate_ok();
  for (int i = 0; i < 3; ++i) {
    const std::size_t n = writes();
    ASSERT_TRUE(bus->write_targets({1500.0, 1500.0, 1500.0})) << bus->last_error();
    const std::vector<Bytes> w = writes_from(n);
    ASSERT_EQ(w.size(), 1U) << "one write: the targets, then Get Errors";
    ASSERT_EQ(w[0].size(), 13U);
    EXPECT_EQ(w[0][0], 0x84);
    EXPECT_EQ(w[0][4], 0x84);
    EXPECT_EQ(w[0][8], 0x84);
    EXPECT_EQ(w[0][12], 0xA1);
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_EQ(bus->counters().target_writes, 3U);
  EXPECT_EQ(bus->counters().health_checks, 3U);
}

TEST_F(MaestroBusTest, ScriptErrorLatchesDeviceFaultNamedAndTurnsPulsesOff) {
  MaestroOptions o;
  o.health_check_every = 1;
  open_ok(o);
  activate_ok();
  fake.errors = maestro::error_bit::kScriptStack;
  EXPECT_FALSE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
  EXPECT_NE(bus->last_error().find("script stack error"), std::string_view::npos);
  EXPECT_EQ(bus->last_device_errors(), maestro::error_bit::kScriptStack);
  // The release: target 0 on every channel.
  EXPECT_EQ(stream->writes.back(),
            (Bytes{0x84, 0x03, 0x00, 0x00, 0x84, 0x04, 0x00, 0x00, 0x84, 0x05, 0x00, 0x00}));
  EXPECT_EQ(fake.target[3], 0);
  // Latched: no more writes.
  const std::size_t n = writes();
  EXPECT_FALSE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_EQ(writes(), n);
}

TEST_F(MaestroBusTest, LineErrorsAreToleratedUntilTheyPersist) {
  MaestroOptions o;
  o.health_check_every = 1;
  open_ok(o);
  activate_ok();
  fake.errors = maestro::error_bit::kSerialCrc;  // one corrupted command
  EXPECT_TRUE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_EQ(bus->counters().device_errors, 1U);
  EXPECT_NE(bus->last_error().find("serial CRC error"), std::string_view::npos);
  EXPECT_TRUE(bus->write_targets({1600.0, 1600.0, 1600.0}));  // clean check resets
  // Three checks in a row with line errors: Fault(bad_reply).
  fake.sticky_errors = maestro::error_bit::kSerialProtocol;
  EXPECT_TRUE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_TRUE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_FALSE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::bad_reply);
  EXPECT_NE(bus->last_error().find("3 consecutive checks"), std::string_view::npos);
}

TEST_F(MaestroBusTest, WithCrcOnLineErrorsNeverLatchAFault) {
  // CRC-7 makes a corrupted packet a dropped one: a noisy line keeps the
  // bus Active (the next write repeats the targets), the errors counted.
  fake.crc = true;
  MaestroOptions o;
  o.framing.crc = true;
  o.health_check_every = 1;
  open_ok(o);
  activate_ok();
  fake.sticky_errors = maestro::error_bit::kSerialCrc;
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(bus->write_targets({1600.0, 1600.0, 1600.0})) << i;
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_GE(bus->counters().device_errors, 10U);
  EXPECT_NE(bus->last_error().find("serial CRC error"), std::string_view::npos);
  // A device error proper still latches at once.
  fake.sticky_errors = maestro::error_bit::kScriptStack;
  EXPECT_FALSE(bus->write_targets({1600.0, 1600.0, 1600.0}));
  EXPECT_EQ(bus->fault(), DeviceFault::device_error);
}

TEST_F(MaestroBusTest, LostRepliesAreRetriedThenSucceed) {
  open_ok();
  activate_ok();
  fake.drop_replies = 2;
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ((*p)[0], 1500.0);
  EXPECT_EQ(bus->counters().retries, 2U);
  EXPECT_EQ(bus->counters().timeouts, 2U);
  EXPECT_EQ(bus->counters().failed_transactions, 0U);
  EXPECT_EQ(bus->state(), DeviceState::active);
}

TEST_F(MaestroBusTest, ConsecutiveFailedTransactionsLatchTimeoutAtTheThreshold) {
  open_ok();
  activate_ok();
  fake.drop_replies = 1000;
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::active);  // two of three
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::timeout);
  EXPECT_EQ(bus->counters().failed_transactions, 3U);
  EXPECT_EQ(bus->counters().timeouts, 9U);  // 3 transactions x 3 attempts
  EXPECT_NE(bus->last_error().find("transactions in a row failed every attempt"),
            std::string_view::npos)
      << bus->last_error();
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
}

TEST_F(MaestroBusTest, ASuccessInBetweenResetsTheFailureCount) {
  open_ok();
  activate_ok();
  for (int i = 0; i < 5; ++i) {
    fake.drop_replies = 3;  // one whole transaction fails
    EXPECT_FALSE(bus->read_positions().has_value());
    EXPECT_TRUE(bus->read_positions().has_value());
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
}

TEST_F(MaestroBusTest, GarbageRepliesAreBadRepliesNeverValues) {
  open_ok();
  activate_ok();
  // Every Get Position reply is three bytes: one too many.
  fake.tamper = [](std::uint8_t cmd, const Bytes& r) {
    Bytes out = r;
    if (cmd == 0x90) {
      out.push_back(0x55);
    }
    return out;
  };
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->counters().bad_replies, 3U);
  // Undefined error bits.
  fake.tamper = [](std::uint8_t cmd, const Bytes& r) {
    return cmd == 0xA1 ? Bytes{0xFF, 0xFF} : r;
  };
  EXPECT_FALSE(bus->activate({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(bus->counters().bad_replies, 6U);
  // A position above 14 bits.
  fake.tamper = [](std::uint8_t cmd, const Bytes& r) {
    return cmd == 0x90 ? Bytes{0xFF, 0x7F} : r;
  };
  EXPECT_FALSE(bus->read_positions().has_value());
  EXPECT_EQ(bus->counters().bad_replies, 9U);
}

TEST_F(MaestroBusTest, ReadPositionsReportsTheCommandedPulses) {
  open_ok();
  EXPECT_FALSE(bus->read_positions().has_value());  // pulses off: unknown
  activate_ok({1500.0, 2300.0, 1100.3});
  const auto p = bus->read_positions();
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ((*p)[0], 1500.0);
  EXPECT_DOUBLE_EQ((*p)[1], 2300.0);
  EXPECT_DOUBLE_EQ((*p)[2], 1100.25);  // 4401 quarter-us
}

TEST_F(MaestroBusTest, DeactivateTurnsPulsesOff) {
  open_ok();
  activate_ok();
  bus->deactivate();
  EXPECT_EQ(stream->writes.back(),
            (Bytes{0x84, 0x03, 0x00, 0x00, 0x84, 0x04, 0x00, 0x00, 0x84, 0x05, 0x00, 0x00}));
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(fake.target[4], 0);
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
}

TEST_F(MaestroBusTest, ALostLinkStopsWritingAndReconnectLandsInactive) {
  open_ok();
  activate_ok();
  stream->link_lost = true;
  const std::size_t n = writes();
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(bus->state(), DeviceState::reconnecting);
  EXPECT_EQ(bus->fault(), DeviceFault::link_lost);
  EXPECT_EQ(bus->counters().link_losses, 1U);
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  EXPECT_FALSE(bus->read_positions().has_value());
  bus->deactivate();
  EXPECT_EQ(writes(), n);
  const Status cleared = bus->clear_fault();
  ASSERT_FALSE(cleared.ok());
  EXPECT_EQ(cleared.error().code, ErrorCode::invalid_state);
  EXPECT_NE(cleared.error().message.find("reconnect()"), std::string::npos);

  ASSERT_TRUE(bus->reconnect().ok()) << bus->last_error();
  EXPECT_EQ(reopens, 1);
  EXPECT_EQ(bus->state(), DeviceState::inactive);  // never straight back to Active
  EXPECT_EQ(bus->fault(), DeviceFault::none);
  EXPECT_EQ(bus->counters().reconnects, 1U);
  EXPECT_EQ(stream->writes.front(), (Bytes{0xA1}));  // the new stream: probed first
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  activate_ok();
}

TEST_F(MaestroBusTest, ReconnectFailsCleanlyWhileTheDeviceIsStillAway) {
  open_ok();
  stream->link_lost = true;
  EXPECT_FALSE(bus->read_positions().has_value());
  ASSERT_EQ(bus->state(), DeviceState::reconnecting);
  fake.drop_replies = 1000;
  const Status s = bus->reconnect();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::timeout);
  EXPECT_EQ(bus->state(), DeviceState::reconnecting);
}

TEST_F(MaestroBusTest, ReconnectWithoutAnOpenerSaysSo) {
  auto s = std::make_unique<test::MemoryStream>(fake.responder());
  test::MemoryStream* raw = s.get();
  auto r = MaestroBus::open(maestro_rig(), std::move(s), {}, {});
  ASSERT_TRUE(r);
  raw->link_lost = true;
  EXPECT_FALSE(r.value()->read_positions().has_value());
  const Status st = r.value()->reconnect();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::io);
  EXPECT_NE(st.error().message.find("without an opener"), std::string::npos);
}

TEST_F(MaestroBusTest, ClearFaultProbesAgainAndLandsInactive) {
  open_ok();
  activate_ok();
  fake.drop_replies = 9;
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(bus->read_positions().has_value());
  }
  ASSERT_EQ(bus->state(), DeviceState::fault);
  ASSERT_TRUE(bus->clear_fault().ok()) << bus->last_error();
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(bus->fault(), DeviceFault::none);
}

TEST_F(MaestroBusTest, MovingStateOnAMiniMaestroOnly) {
  MaestroOptions o;
  o.mini_maestro = true;
  open_ok(o);
  fake.moving = true;
  EXPECT_EQ(bus->moving(), std::optional<bool>(true));
  EXPECT_EQ(stream->writes.back(), (Bytes{0x93}));
  fake.moving = false;
  EXPECT_EQ(bus->moving(), std::optional<bool>(false));
  open_ok();
  const std::size_t n = writes();
  EXPECT_FALSE(bus->moving().has_value());
  EXPECT_EQ(writes(), n);
}

TEST_F(MaestroBusTest, RigsAndOptionsTheMaestroCannotServeAreRefused) {
  RigDescription rig = maestro_rig();
  rig.joints[1].servo.bus = BusKind::dynamixel;
  auto r = open_bus({}, rig);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::usage);  // a rig for another driver
  EXPECT_NE(r.error().message.find("joint 1 ('elevation')"), std::string::npos);

  r = open_bus({}, maestro_rig({3, 4, 3}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::duplicate_name);
  EXPECT_NE(r.error().message.find("also joint 0"), std::string::npos);

  r = open_bus({}, maestro_rig({3, 4, 24}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::out_of_range);
  EXPECT_NE(r.error().message.find("outside 0..23"), std::string::npos);

  rig = maestro_rig();
  rig.joints[2].servo.max_units = 4100.0;
  r = open_bus({}, rig);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("4095.75"), std::string::npos);

  MaestroOptions o;
  o.link.retries = -1;
  r = open_bus(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("retries"), std::string::npos);
  o = {};
  o.health_check_every = 0;
  EXPECT_FALSE(open_bus(o));
  o = {};
  o.framing.device_number = 200;
  EXPECT_FALSE(open_bus(o));
  EXPECT_TRUE(fake.packets.empty());  // none of these touched the wire
}

TEST_F(MaestroBusTest, OpensThroughTheOpenerWhenGivenNoStream) {
  auto r = MaestroBus::open(maestro_rig(), nullptr, opener(), {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(reopens, 1);
  EXPECT_EQ(r.value()->state(), DeviceState::inactive);
}

}  // namespace
}  // namespace swingspin::drivers
