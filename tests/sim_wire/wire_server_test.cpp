// The devices on real pseudo-terminals behind the wire server, talked to
// with plain POSIX read/write on the slave (not the drivers): wire time,
// the protocols end to end, and the injected faults.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <thread>

#include "swingspin/core/angles.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#include "swingspin/sim/wire/wire_server.hpp"
#include "wire_test_support.hpp"

namespace swingspin::sim::wire {
namespace {

namespace dxa = dynamixel_address;
using wire_test::Bytes;
using wire_test::cat;
using wire_test::Clock;
using wire_test::dxl_instruction;
using wire_test::dynamixel_rig;
using wire_test::HostPort;
using wire_test::le;
using wire_test::maestro_gimbal_rig;
using wire_test::make_rig;
using wire_test::seconds_between;
using wire_test::with_crc16;
using wire_test::with_crc7;

void sleep_s(double s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

/// A temporary folder for stable links, removed at the end.
class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/swingspin-wire-test-XXXXXX";
    path_ = ::mkdtemp(name) != nullptr ? name : "";
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  TempDir(TempDir&&) = delete;
  TempDir& operator=(TempDir&&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct DynamixelSetup {
  std::unique_ptr<WireServer> server;
  DynamixelDevice* device = nullptr;
  DeviceId id = 0;
};

DynamixelSetup serve_dynamixel(const DynamixelDeviceConfig& config = {},
                               const std::string& link = {}, const WireServerConfig& wire = {}) {
  DynamixelSetup s;
  s.server = WireServer::create(make_rig(dynamixel_rig()), wire).value();
  auto device = DynamixelDevice::create(s.server->rig().bus(), config).value();
  s.device = device.get();
  s.id = s.server->add_device(std::move(device), link).value();
  EXPECT_TRUE(s.server->start().ok());
  return s;
}

struct MaestroSetup {
  std::unique_ptr<WireServer> server;
  MaestroDevice* device = nullptr;
  DeviceId id = 0;
};

MaestroSetup serve_maestro(const MaestroDeviceConfig* config = nullptr,
                           const WireServerConfig& wire = {}) {
  MaestroSetup s;
  s.server = WireServer::create(make_rig(maestro_gimbal_rig()), wire).value();
  const MaestroDeviceConfig c =
      config != nullptr ? *config : maestro_config_for(s.server->rig().rig());
  auto device = MaestroDevice::create(s.server->rig().bus(), c).value();
  s.device = device.get();
  s.id = s.server->add_device(std::move(device)).value();
  EXPECT_TRUE(s.server->start().ok());
  return s;
}

Bytes ping(std::uint8_t id) {
  return dxl_instruction(id, 0x01, {});
}

/// Until the server's rig time reaches t_s (a hang guard of 60 s of wall
/// time, far beyond any wait here).
void wait_for_rig_time(const WireServer& server, double t_s) {
  const Clock::time_point give_up = Clock::now() + std::chrono::seconds(60);
  while (server.now_s() < t_s && Clock::now() < give_up) {
    sleep_s(0.002);
  }
}

// --- wire time -----------------------------------------------------------

// Timing on a shared host: every trial must respect the lower bounds (the
// server never sends early), and the best of the trials the upper bound (a
// busy host may delay any one of them: trials go on, up to 20, until one
// meets it). The upper bound's slack, kLateSlack_s, is wide: it catches a
// reply held for a poll or a whole extra reply time, not a scheduler's
// wake-up, which a loaded 2-core host can stretch to several milliseconds
// on every trial.
constexpr double kLateSlack_s = 0.025;

TEST(WireTime, APingAt9600BaudTakesItsBytesOnTheLinePlusTheReturnDelay) {
  DynamixelDeviceConfig config;
  config.baud_index = 0;  // 9600
  DynamixelSetup s = serve_dynamixel(config);
  HostPort host(s.server->path(s.id));
  ASSERT_TRUE(host.is_open());
  const double byte_s = 10.0 / 9600.0;
  const double expected_first_s = 10 * byte_s + 500e-6 + byte_s;      // 11.96 ms
  const double expected_last_s = 10 * byte_s + 500e-6 + 14 * byte_s;  // 25.5 ms
  double best_last_s = 1e9;
  for (int trial = 0; trial < 20 && !(best_last_s < expected_last_s + kLateSlack_s); ++trial) {
    const Clock::time_point sent = Clock::now();
    ASSERT_TRUE(host.write_all(ping(1)));      // 10 bytes in
    const Bytes reply = host.read_n(14, 1.0);  // 14 bytes out
    ASSERT_EQ(reply.size(), 14U);
    const double first_s = seconds_between(sent, host.arrivals().front());
    const double last_s = seconds_between(sent, host.arrivals().back());
    EXPECT_GE(first_s, expected_first_s - 1e-4);
    EXPECT_GE(last_s, expected_last_s - 1e-4);
    best_last_s = std::min(best_last_s, last_s);
  }
  EXPECT_LT(best_last_s, expected_last_s + kLateSlack_s);
}

TEST(WireTime, AddedLatencyAndJitterDelayRepliesWithinTheirBounds) {
  DynamixelDeviceConfig config;
  config.baud_index = 3;  // 1 Mbps
  config.return_delay = 0;
  DynamixelSetup s = serve_dynamixel(config);
  LinkFaults faults;
  faults.added_latency_s = 0.030;
  faults.jitter_s = 0.010;
  ASSERT_TRUE(s.server->set_faults(s.id, faults).ok());
  HostPort host(s.server->path(s.id));
  double best_s = 1e9;
  std::uint64_t pings = 0;
  // At least 4 trials; more (up to 20) until one meets the upper bound.
  for (int i = 0; i < 20 && (i < 4 || !(best_s < 0.040 + kLateSlack_s)); ++i) {
    const Clock::time_point sent = Clock::now();
    ASSERT_TRUE(host.write_all(ping(2)));
    ASSERT_EQ(host.read_n(14, 1.0).size(), 14U);
    ++pings;
    const double t = seconds_between(sent, host.arrivals().back());
    EXPECT_GE(t, 0.030);
    best_s = std::min(best_s, t);
  }
  EXPECT_LT(best_s, 0.040 + kLateSlack_s);
  EXPECT_EQ(s.server->fault_counters(s.id).replies_delayed, pings);
}

TEST(WirePace, RigTimeRunsAtThePaceTimesTheWallClock) {
  WireServerConfig wire;
  wire.pace = 10.0;
  DynamixelSetup s = serve_dynamixel({}, {}, wire);
  const double t0 = s.server->now_s();
  const Clock::time_point w0 = Clock::now();
  // Rig time is pace x wall time, read from the server thread's last
  // wake-up: either end may lag by a wake-up, and this thread may be
  // descheduled before it reads the wall clock. The bounds allow two whole
  // seconds of such lag (a loaded host's wake-ups are far shorter) and
  // still tell pace 10 from a server that ran at pace 1 or without pacing.
  wait_for_rig_time(*s.server, t0 + 20.0);
  const double rig_s = s.server->now_s() - t0;
  const double wall_s = seconds_between(w0, Clock::now());
  EXPECT_GE(rig_s, 20.0);
  EXPECT_GT(rig_s / wall_s, 5.0);
  EXPECT_LT(rig_s / wall_s, 20.0);
}

// --- the Maestro over the pty ---------------------------------------------

TEST(MaestroOnThePty, SetTargetThenGetPositionRampsAtTheSpeedAndTheHumerusMoves) {
  WireServerConfig wire;
  wire.pace = 2.0;  // the checks below are in rig time
  MaestroSetup s = serve_maestro(nullptr, wire);
  HostPort host(s.server->path(s.id));
  const Rotation q0 = s.server->with_rig([](SimRig& r) { return r.model().q_thorax_humerus(); });
  // 1100 us (joint 1 at 0), speed 10 (250 us/s), then 1700 us: a 2.4 s
  // ramp of rig time, long beside any wake-up of a loaded host.
  ASSERT_TRUE(host.write_all({0x84, 0x00, 0x30, 0x22, 0x87, 0x00, 0x0A, 0x00}));
  ASSERT_TRUE(host.write_all({0x84, 0x00, 0x10, 0x35}));  // 6800 qus
  // The pulse and the rig times that bracket the request's arrival.
  struct Sample {
    double position_qus;
    double t_before_s;
    double t_after_s;
  };
  auto position = [&] {
    Sample out{-1.0, s.server->now_s(), 0.0};
    EXPECT_TRUE(host.write_all({0x90, 0x00}));
    const Bytes r = host.read_n(2, 5.0);
    out.t_after_s = s.server->now_s();
    if (r.size() == 2) {
      out.position_qus = static_cast<double>(r[0] | (r[1] << 8U));
    }
    return out;
  };
  // The ramp has begun when the pulse has left 4400 (an event, not a
  // time: the server takes the commands at its own pace).
  Sample a = position();
  for (int i = 0; i < 2000 && !(a.position_qus > 4400.0); ++i) {
    a = position();
  }
  ASSERT_GT(a.position_qus, 4400.0);
  wait_for_rig_time(*s.server, a.t_after_s + 0.5);
  const Sample b = position();
  ASSERT_LT(b.position_qus, 6800.0) << "the ramp ended 2.4 s of rig time after it began";
  // 10 quarter-us per 10 ms = 1000 qus/s; the pulse moves in 10 ms steps of
  // 10, so allow two steps either way besides the timing bracket.
  const double moved = b.position_qus - a.position_qus;
  EXPECT_LE((moved - 20.0) / (b.t_after_s - a.t_before_s), 1000.0);
  EXPECT_GE((moved + 20.0) / (b.t_before_s - a.t_after_s), 1000.0);
  wait_for_rig_time(*s.server, b.t_after_s + 2.4);
  EXPECT_EQ(position().position_qus, 6800.0);
  const double turned_deg = s.server->with_rig(
      [&](SimRig& r) { return rad_to_deg(q0.angular_distance_rad(r.model().q_thorax_humerus())); });
  EXPECT_NEAR(turned_deg, 60.0, 0.6);  // 600 us at 10 us/deg, within the deadband
}

TEST(MaestroOnThePty, GetErrorsAfterGarbageReportsTheProtocolErrorAndThenClears) {
  MaestroSetup s = serve_maestro();
  HostPort host(s.server->path(s.id));
  ASSERT_TRUE(host.write_all({0x05, 0x06}));
  ASSERT_TRUE(host.write_all({0xA1}));
  EXPECT_EQ(host.read_n(2, 0.5), (Bytes{0x10, 0x00}));
  ASSERT_TRUE(host.write_all({0xA1}));
  EXPECT_EQ(host.read_n(2, 0.5), (Bytes{0x00, 0x00}));
}

TEST(MaestroOnThePty, CrcPacketsWithABadCrcAreRejectedAndCounted) {
  MaestroDeviceConfig config;
  config.crc = true;
  config.channel_count = 6;
  MaestroSetup s = serve_maestro(&config);
  HostPort host(s.server->path(s.id));
  Bytes bad = with_crc7({0x84, 0x03, 0x70, 0x2E});
  bad.back() = static_cast<std::uint8_t>(bad.back() ^ 0x04);
  ASSERT_TRUE(host.write_all(bad));
  ASSERT_TRUE(host.write_all(with_crc7({0x90, 0x03})));
  EXPECT_EQ(host.read_n(2, 0.5), (Bytes{0x00, 0x00}));  // never applied: still off
  ASSERT_TRUE(host.write_all(with_crc7({0xA1})));
  EXPECT_EQ(host.read_n(2, 0.5), (Bytes{0x08, 0x00}));
  const CommandCounters c = s.server->with_rig([&](SimRig&) { return s.device->log().counters(); });
  EXPECT_EQ(c.rejected_checksum, 1U);
  EXPECT_EQ(c.applied, 2U);
}

// --- the Dynamixel bus over the pty -----------------------------------------

TEST(DynamixelOnThePty, EManualPingReadWriteSyncWriteAndSyncReadByteForByte) {
  DynamixelSetup s = serve_dynamixel();
  HostPort host(s.server->path(s.id));
  // Ping id 1 (e-Manual): model 1060 = 0x0424, firmware 46.
  ASSERT_TRUE(host.write_all(Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
  EXPECT_EQ(host.read_n(14, 0.5),
            with_crc16({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x24, 0x04, 0x2E}));
  // Write Goal Position 512 to id 1 (e-Manual) and its OK status.
  ASSERT_TRUE(host.write_all(Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x09, 0x00, 0x03, 0x74, 0x00, 0x00,
                                   0x02, 0x00, 0x00, 0xCA, 0x89}));
  EXPECT_EQ(host.read_n(11, 0.5),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C}));
  // Sync Write goals 150 and 170 to ids 1 and 2 (e-Manual): no answer.
  ASSERT_TRUE(host.write_all(Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83,
                                   0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00,
                                   0x00, 0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87}));
  EXPECT_TRUE(host.read_n(1, 0.02).empty());
  // Sync Read of the goals: two statuses, id 1 then id 2.
  ASSERT_TRUE(host.write_all(dxl_instruction(0xFE, 0x82, cat({le(116, 2), le(4, 2), {1, 2}}))));
  const Bytes both = host.read_n(30, 0.5);
  EXPECT_EQ(
      both,
      cat({with_crc16(cat({{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00}, le(150, 4)})),
           with_crc16(cat({{0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x08, 0x00, 0x55, 0x00}, le(170, 4)}))}));
  // Read Present Position of id 1 (e-Manual's packet): at the centre.
  ASSERT_TRUE(host.write_all(
      Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15}));
  EXPECT_EQ(host.read_n(15, 0.5),
            with_crc16(cat({{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00}, le(2048, 4)})));
}

TEST(DynamixelOnThePty, EepromWriteWithTorqueOnGetsTheAccessError) {
  DynamixelSetup s = serve_dynamixel();
  HostPort host(s.server->path(s.id));
  ASSERT_TRUE(host.write_all(dxl_instruction(3, 0x03, cat({le(dxa::kTorqueEnable, 2), {1}}))));
  EXPECT_EQ(host.read_n(11, 0.5),
            with_crc16({0xFF, 0xFF, 0xFD, 0x00, 0x03, 0x04, 0x00, 0x55, 0x00}));
  ASSERT_TRUE(host.write_all(dxl_instruction(3, 0x03, cat({le(dxa::kOperatingMode, 2), {4}}))));
  EXPECT_EQ(host.read_n(11, 0.5),
            with_crc16({0xFF, 0xFF, 0xFD, 0x00, 0x03, 0x04, 0x00, 0x55, 0x07}));
  EXPECT_EQ(s.server->with_rig([&](SimRig&) { return s.device->item(2, dxa::kOperatingMode, 1); }),
            3U);
}

TEST(DynamixelOnThePty, AStalledServoReportsTheAlertBit) {
  DynamixelDeviceConfig config;
  config.overload_delay_s = 0.05;
  DynamixelSetup s = serve_dynamixel(config);
  HostPort host(s.server->path(s.id));
  ASSERT_TRUE(host.write_all(dxl_instruction(2, 0x03, cat({le(dxa::kTorqueEnable, 2), {1}}))));
  ASSERT_EQ(host.read_n(11, 0.5).size(), 11U);
  s.server->with_rig([&](SimRig&) { return s.device->set_stalled(1, true); });
  ASSERT_TRUE(
      host.write_all(dxl_instruction(2, 0x03, cat({le(dxa::kGoalPosition, 2), le(1500, 4)}))));
  ASSERT_EQ(host.read_n(11, 0.5).size(), 11U);
  sleep_s(0.1);
  ASSERT_TRUE(host.write_all(ping(2)));
  const Bytes status = host.read_n(14, 0.5);
  ASSERT_EQ(status.size(), 14U);
  EXPECT_EQ(status[8], dynamixel_error::kAlert);
  ASSERT_TRUE(
      host.write_all(dxl_instruction(2, 0x02, cat({le(dxa::kHardwareErrorStatus, 2), le(1, 2)}))));
  const Bytes hw = host.read_n(12, 0.5);
  ASSERT_EQ(hw.size(), 12U);
  EXPECT_EQ(hw[9], dynamixel_hardware_error::kOverload);
}

// --- corruption: never a corrupted command applied ---------------------------

TEST(CorruptionOnThePty, WithOnePercentCorruptionNoCorruptedSyncWriteIsEverApplied) {
  DynamixelDeviceConfig config;
  config.baud_index = 3;  // 1 Mbps
  config.return_delay = 0;
  DynamixelSetup s = serve_dynamixel(config);
  s.server->with_rig([&](SimRig&) { s.device->log().set_capacity(100000); });
  LinkFaults faults;
  faults.to_device.corrupt_rate = 0.01;
  ASSERT_TRUE(s.server->set_faults(s.id, faults).ok());
  HostPort host(s.server->path(s.id));
  constexpr int kPackets = 1000;
  // Keys as strings: GCC 12 warns falsely on std::set<std::vector<uint8_t>>.
  std::set<std::string> sent;
  Bytes stream;
  for (int i = 0; i < kPackets; ++i) {
    const auto g1 = static_cast<std::uint32_t>(1024 + i);
    const auto g2 = static_cast<std::uint32_t>(3000 - i);
    const Bytes p = dxl_instruction(
        0xFE, 0x83, cat({le(dxa::kGoalPosition, 2), le(4, 2), {1}, le(g1, 4), {2}, le(g2, 4)}));
    sent.insert(std::string(p.begin(), p.end()));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  ASSERT_TRUE(host.write_all(stream));
  // 24 000 bytes at 1 Mbps: 0.24 s on the wire from the first byte.
  wait_for_rig_time(*s.server, s.server->now_s() + 0.3);
  const FaultCounters f = s.server->fault_counters(s.id);
  EXPECT_EQ(f.bytes_to_device, stream.size());
  EXPECT_GT(f.corrupted_to_device, 150U);  // 1% of 24 000: about 240
  s.server->with_rig([&](SimRig&) {
    const CommandLog& log = s.device->log();
    const CommandCounters& c = log.counters();
    ASSERT_EQ(log.applied_packets().size(), c.applied);
    for (const auto& p : log.applied_packets()) {
      EXPECT_EQ(sent.count(std::string(p.begin(), p.end())), 1U)
          << "a packet that was never sent was applied";
    }
    // About 0.99^24 = 79% of the packets arrive whole.
    EXPECT_GT(c.applied, 700U);
    EXPECT_LT(c.applied, kPackets);
    EXPECT_GT(c.rejected_checksum, 100U);
    // The goals are those of the last whole packet.
    const auto& last = log.applied_packets().back();
    EXPECT_EQ(s.device->item(0, dxa::kGoalPosition, 4),
              static_cast<std::uint32_t>(last[13] | (last[14] << 8U) | (last[15] << 16U)));
  });
}

TEST(CorruptionOnThePty, WithOnePercentCorruptionNoCorruptedMaestroCrcPacketIsEverApplied) {
  MaestroDeviceConfig config;
  config.crc = true;
  config.channel_count = 6;
  config.baud = 200000;
  MaestroSetup s = serve_maestro(&config);
  s.server->with_rig([&](SimRig&) { s.device->log().set_capacity(100000); });
  LinkFaults faults;
  faults.to_device.corrupt_rate = 0.01;
  ASSERT_TRUE(s.server->set_faults(s.id, faults).ok());
  HostPort host(s.server->path(s.id));
  constexpr int kPackets = 1000;
  // Keys as strings: GCC 12 warns falsely on std::set<std::vector<uint8_t>>.
  std::set<std::string> sent;
  Bytes stream;
  for (int i = 0; i < kPackets; ++i) {
    const auto target = static_cast<std::uint16_t>(4000 + 3 * i);  // within 992..2000 us
    const Bytes p = with_crc7({0x84, 0x04, static_cast<std::uint8_t>(target & 0x7FU),
                               static_cast<std::uint8_t>(target >> 7U)});
    sent.insert(std::string(p.begin(), p.end()));
    stream.insert(stream.end(), p.begin(), p.end());
  }
  ASSERT_TRUE(host.write_all(stream));
  // 5000 bytes at 200 kbaud: 0.25 s on the wire from the first byte.
  wait_for_rig_time(*s.server, s.server->now_s() + 0.3);
  EXPECT_EQ(s.server->fault_counters(s.id).bytes_to_device, stream.size());
  EXPECT_GT(s.server->fault_counters(s.id).corrupted_to_device, 25U);  // about 50
  s.server->with_rig([&](SimRig&) {
    const CommandLog& log = s.device->log();
    ASSERT_EQ(log.applied_packets().size(), log.counters().applied);
    for (const auto& p : log.applied_packets()) {
      EXPECT_EQ(sent.count(std::string(p.begin(), p.end())), 1U)
          << "a packet that was never sent was applied";
    }
    EXPECT_GT(log.counters().applied, 850U);  // 0.99^5 = 95%
    EXPECT_GT(log.counters().rejected(), 10U);
  });
}

TEST(CorruptionOnThePty, EveryRepliedByteCanBeLostOrCorruptedOnTheWayBack) {
  DynamixelSetup s = serve_dynamixel();
  HostPort host(s.server->path(s.id));
  LinkFaults faults;
  faults.from_device.drop_rate = 1.0;
  ASSERT_TRUE(s.server->set_faults(s.id, faults).ok());
  ASSERT_TRUE(host.write_all(ping(1)));
  EXPECT_TRUE(host.read_n(14, 0.05).empty());
  EXPECT_EQ(s.server->fault_counters(s.id).dropped_from_device, 14U);
  faults.from_device = {1.0, 0.0};
  ASSERT_TRUE(s.server->set_faults(s.id, faults).ok());
  ASSERT_TRUE(host.write_all(ping(1)));
  const Bytes got = host.read_n(14, 0.5);
  const Bytes good =
      with_crc16({0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x24, 0x04, 0x2E});
  ASSERT_EQ(got.size(), good.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(__builtin_popcount(static_cast<unsigned>(got[i] ^ good[i])), 1) << "byte " << i;
  }
}

// --- disconnect and reconnect -------------------------------------------------

TEST(LinkOnThePty, DisconnectHangsUpTheHostAndReconnectServesTheSameLinkAgain) {
  TempDir dir;
  const std::string link = dir.file("dynamixel");
  DynamixelSetup s = serve_dynamixel({}, link);
  EXPECT_EQ(s.server->path(s.id), link);
  const std::string first_slave = s.server->slave_path(s.id);
  EXPECT_EQ(std::filesystem::read_symlink(link).string(), first_slave);
  {
    HostPort host(link);
    ASSERT_TRUE(host.write_all(ping(1)));
    ASSERT_EQ(host.read_n(14, 0.5).size(), 14U);
    ASSERT_TRUE(s.server->disconnect_now(s.id).ok());
    EXPECT_FALSE(s.server->connected(s.id));
    EXPECT_TRUE(host.read_n(1, 0.2).empty());
    EXPECT_TRUE(host.hung_up());
    // The slave of a closed master is hung up: reads give end of file,
    // writes fail with EIO.
    std::uint8_t b = 0;
    EXPECT_EQ(::read(host.fd(), &b, 1), 0);
    EXPECT_EQ(::write(host.fd(), &b, 1), -1);
    EXPECT_EQ(errno, EIO);
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link)));
  }
  ASSERT_TRUE(s.server->reconnect_now(s.id).ok());
  EXPECT_EQ(std::filesystem::read_symlink(link).string(), s.server->slave_path(s.id));
  HostPort again(link);
  ASSERT_TRUE(again.write_all(ping(2)));
  EXPECT_EQ(again.read_n(14, 0.5).size(), 14U);
  const FaultCounters f = s.server->fault_counters(s.id);
  EXPECT_EQ(f.disconnects, 1U);
  EXPECT_EQ(f.reconnects, 1U);
}

TEST(LinkOnThePty, ADisconnectScheduledAtARigTimeHappensThenAndReconnectsLater) {
  TempDir dir;
  const std::string link = dir.file("servo");
  DynamixelSetup s = serve_dynamixel({}, link);
  const double t0 = s.server->now_s();
  ASSERT_TRUE(s.server->disconnect_at(s.id, t0 + 0.25).ok());
  ASSERT_TRUE(s.server->reconnect_at(s.id, t0 + 0.4).ok());
  HostPort host(link);
  ASSERT_TRUE(host.write_all(ping(1)));
  EXPECT_EQ(host.read_n(14, 0.5).size(), 14U);
  auto wait_until = [&](bool connected) {
    for (int i = 0; i < 400 && s.server->connected(s.id) != connected; ++i) {
      sleep_s(0.002);
    }
    return s.server->now_s();
  };
  const double lost_s = wait_until(false);
  EXPECT_GE(lost_s, t0 + 0.25);
  EXPECT_TRUE(host.read_n(1, 0.05).empty());
  EXPECT_TRUE(host.hung_up());
  const double back_s = wait_until(true);
  EXPECT_TRUE(s.server->connected(s.id));
  EXPECT_GE(back_s, t0 + 0.4);
  HostPort again(link);
  ASSERT_TRUE(again.write_all(ping(3)));
  EXPECT_EQ(again.read_n(14, 0.5).size(), 14U);
}

TEST(LinkOnThePty, TheDeviceKeepsItsStateAcrossAnUnplug) {
  DynamixelSetup s = serve_dynamixel();
  {
    HostPort host(s.server->path(s.id));
    ASSERT_TRUE(host.write_all(dxl_instruction(1, 0x03, cat({le(dxa::kLed, 2), {1}}))));
    ASSERT_EQ(host.read_n(11, 0.5).size(), 11U);
  }
  ASSERT_TRUE(s.server->disconnect_now(s.id).ok());
  ASSERT_TRUE(s.server->reconnect_now(s.id).ok());
  HostPort host(s.server->path(s.id));
  ASSERT_TRUE(host.write_all(dxl_instruction(1, 0x02, cat({le(dxa::kLed, 2), le(1, 2)}))));
  const Bytes r = host.read_n(12, 0.5);
  ASSERT_EQ(r.size(), 12U);
  EXPECT_EQ(r[9], 1);
}

// --- set-up errors ---------------------------------------------------------------

TEST(WireServerSetup, RefusesABadPaceAndALinkInAFolderThatDoesNotExist) {
  WireServerConfig zero_pace;
  zero_pace.pace = 0.0;
  auto bad = WireServer::create(make_rig(dynamixel_rig()), zero_pace);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("pace"), std::string::npos);
  auto server = WireServer::create(make_rig(dynamixel_rig())).value();
  auto device = DynamixelDevice::create(server->rig().bus()).value();
  auto id = server->add_device(std::move(device), "/nonexistent-folder/dynamixel");
  ASSERT_FALSE(id.has_value());
  EXPECT_EQ(id.error().code, ErrorCode::io);
  EXPECT_NE(id.error().message.find("dynamixel"), std::string::npos);
  EXPECT_FALSE(server->set_faults(7, {}).ok());
  WireServerConfig priority;
  priority.realtime_priority = 100;
  EXPECT_FALSE(WireServer::create(make_rig(dynamixel_rig()), priority).has_value());
}

}  // namespace
}  // namespace swingspin::sim::wire
