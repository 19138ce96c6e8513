// BridgeBus and BridgeImu against a stand-in firmware on an in-memory
// stream (fake_bridge.hpp): the exact bytes of the probe (the first ones
// checked against PROTOCOL.md's examples), the lifecycle, Acks taken
// without waiting, refusals and silence latching faults, a lost link and a
// reconnect, the IMU stream in SI units on the host clock, and ticks that
// allocate nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "fake_bridge.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/drivers/bridge.hpp"

namespace swingspin::bridge_test {
namespace {

using drivers::BridgeBus;
using drivers::BridgeOptions;
using test::MemoryStream;

RigDescription bridge_rig() {
  RigDescription rig;
  rig.name = "bridge test rig";
  const std::array<Eigen::Vector3d, 3> axes = {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                               Eigen::Vector3d::UnitY()};
  for (std::size_t j = 0; j < 3; ++j) {
    JointSpec& js = rig.joints[j];
    js.name = std::to_string(j);
    js.name.insert(js.name.begin(), 'j');
    js.axis_thorax = axes[j];
    js.min_rad = -1.5;
    js.max_rad = 1.5;
    js.max_speed_rad_s = 6.0;
    js.max_accel_rad_s2 = 60.0;
    js.servo.bus = BusKind::bridge_pwm;
    js.servo.channel = static_cast<int>(j);
    js.servo.units_per_rad = 600.0;
    js.servo.zero_units = 1500.0;
    js.servo.direction = 1;
    js.servo.min_units = 500.0;
    js.servo.max_units = 2500.0;
  }
  return rig;
}

/// The driver's stream: a MemoryStream answered by the fake, shared with
/// the test (which keeps a pointer to inspect and to push input).
struct Wire {
  FakeBridge fake;
  MemoryStream* stream = nullptr;
  std::unique_ptr<drivers::ByteStream> make() {
    auto s = std::make_unique<MemoryStream>(fake.responder());
    stream = s.get();
    return s;
  }
};

BridgeOptions options_on(ManualClock& clock) {
  BridgeOptions o;
  o.clock = &clock;
  o.boot_wait_s = 0.0;
  return o;
}

std::unique_ptr<BridgeBus> open_bus(Wire& w, ManualClock& clock,
                                    const RigDescription& rig = bridge_rig()) {
  auto bus = BridgeBus::open(rig, w.make(), {}, options_on(clock));
  if (!bus) {
    ADD_FAILURE() << bus.error().message;
    return nullptr;
  }
  return std::move(bus).value();
}

TEST(BridgeBus, OpenProbesInTheDocumentedOrderWithTheDocumentedBytes) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  const auto& writes = w.stream->writes;
  ASSERT_GE(writes.size(), 2U);
  EXPECT_EQ(writes[0], (Bytes{0x00}));  // the resynchronising delimiter
  // HelloRequest, sequence 0: PROTOCOL.md's first example.
  EXPECT_EQ(writes[1], (Bytes{0x03, 0x01, 0x01, 0x03, 0x9D, 0xC8, 0x00}));
  std::vector<std::uint8_t> types;
  for (const bp::Frame& f : w.fake.received) {
    types.push_back(f.type);
  }
  EXPECT_EQ(types, (std::vector<std::uint8_t>{bp::msg::kHelloRequest, bp::msg::kOutputsOff,
                                              bp::msg::kSetConfig, bp::msg::kSetLimits,
                                              bp::msg::kSetLimits, bp::msg::kSetLimits,
                                              bp::msg::kGetStatus}));
  const auto config = w.fake.of_type(bp::msg::kSetConfig);
  ASSERT_EQ(config.size(), 1U);
  EXPECT_EQ(Bytes(config[0].payload, config[0].payload + config[0].len),
            (Bytes{0x20, 0x4E, 0xFA, 0x00, 0x01, 0x01, 0x0A}));  // 20000 us, 250 ms, off, on, 10 ms
  const auto limits = w.fake.of_type(bp::msg::kSetLimits);
  for (std::size_t j = 0; j < 3; ++j) {
    // Channel j, 500..2500 us = 1000..5000 ticks.
    EXPECT_EQ(Bytes(limits[j].payload, limits[j].payload + limits[j].len),
              (Bytes{static_cast<std::uint8_t>(j), 0xE8, 0x03, 0x88, 0x13}));
  }
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(bus->hello().channels, 8);
  EXPECT_FALSE(bus->read_positions());  // nothing commanded yet
  EXPECT_FALSE(bus->has_position_feedback());
}

TEST(BridgeBus, OpenWithoutAnAnswerIsATimeoutNamingThePort) {
  Wire w;
  w.fake.silent = true;
  ManualClock clock;
  auto bus = BridgeBus::open(bridge_rig(), w.make(), {}, options_on(clock));
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::timeout);
  EXPECT_NE(bus.error().message.find("memory"), std::string::npos);
  EXPECT_NE(bus.error().message.find("Hello"), std::string::npos);
  // The budget of a start: (1 + 2 retries) x failure_threshold 3.
  EXPECT_EQ(w.fake.of_type(bp::msg::kHelloRequest).size(), 9U);
  EXPECT_NE(bus.error().message.find("at least 9 attempts"), std::string::npos)
      << bus.error().message;
}

// --- opening the port: the host procedure of bridge.hpp ----------------------

/// Wire bytes of frames a board sent before this host opened its port:
/// a Hello of an earlier start, a Status with the failsafe latched, an IMU
/// sample, and an Ack that would match the first commands of a new host.
Bytes old_output(FakeBridge& fake) {
  Bytes out;
  std::uint8_t p[bp::kMaxPayload];
  bp::Hello h = fake.hello;
  h.reset_cause = bp::reset_cause::kWatchdog;
  std::uint8_t n = bp::pack_hello(h, p);
  Bytes f = frame_bytes(bp::msg::kHello, 0, Bytes(p, p + n));
  out.insert(out.end(), f.begin(), f.end());
  bp::Status st{};
  st.flags = bp::flag::kFailsafeActive | bp::flag::kEstopLatched;
  st.failsafe_reason = bp::failsafe::kHeartbeatTimeout;
  n = bp::pack_status(st, p);
  f = frame_bytes(bp::msg::kStatus, 1, Bytes(p, p + n));
  out.insert(out.end(), f.begin(), f.end());
  bp::ImuSample imu{};
  imu.t_us = 5000;
  imu.index = 7;
  n = bp::pack_imu_sample(imu, p);
  f = frame_bytes(bp::msg::kImuSample, 2, Bytes(p, p + n));
  out.insert(out.end(), f.begin(), f.end());
  for (std::uint8_t seq = 0; seq < 4; ++seq) {
    const bp::Ack a{bp::msg::kOutputsOff, seq, bp::result::kOk};
    n = bp::pack_ack(a, p);
    f = frame_bytes(bp::msg::kAck, static_cast<std::uint8_t>(3 + seq), Bytes(p, p + n));
    out.insert(out.end(), f.begin(), f.end());
  }
  out.push_back(0x42);  // and half a frame
  out.push_back(0x17);
  return out;
}

std::unique_ptr<BridgeBus> open_on(std::unique_ptr<BootingStream> s, ManualClock& clock,
                                   double boot_wait_s = 2.5) {
  BridgeOptions o = options_on(clock);
  o.boot_wait_s = boot_wait_s;
  auto bus = BridgeBus::open(bridge_rig(), std::move(s), {}, o);
  if (!bus) {
    ADD_FAILURE() << bus.error().message;
    return nullptr;
  }
  return std::move(bus).value();
}

TEST(BridgeOpen, TheOutputWaitingAtOpenIsDroppedUnread) {
  FakeBridge fake;
  ManualClock clock;
  auto stream = std::make_unique<BootingStream>(fake, clock);
  const Bytes old = old_output(fake);
  stream->preload(old);
  BootingStream* s = stream.get();
  auto bus = open_on(std::move(stream), clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_GE(s->flushes, 1);
  EXPECT_GE(bus->counters().discarded_bytes, old.size());
  // Nothing of it was taken for the board's: not its Hello (the reset
  // cause is the running board's), not its latches, not its samples.
  EXPECT_EQ(bus->reset_cause(), bp::reset_cause::kPowerOn);
  EXPECT_TRUE(bus->last_error().empty()) << bus->last_error();
  EXPECT_EQ(bus->imu().available(), 0U);
  EXPECT_EQ(bus->bridge_counters().firmware_resets_seen, 0U);
  EXPECT_EQ(fake.of_type(bp::msg::kClear).size(), 0U);  // no latched failsafe to clear
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0})) << bus->last_error();
}

TEST(BridgeOpen, AnythingBeforeTheFirstHelloIsIgnored) {
  // The board had output queued that reaches the host after its flush and
  // before the answer to its HelloRequest (a running board's transmit
  // buffer): a Status with latches, a sample, and Acks whose sequence
  // numbers the new host is about to use. All of it is read and not acted
  // on; the handshake's OutputsOff is matched by its own Ack.
  FakeBridge fake;
  const Bytes old = old_output(fake);
  const auto end_of_old_hello = std::find(old.begin(), old.end(), std::uint8_t{0});
  fake.before_hello.assign(end_of_old_hello + 1, old.end() - 2);  // whole frames, no Hello
  ManualClock clock;
  auto bus = open_on(std::make_unique<BootingStream>(fake, clock), clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_EQ(bus->bridge_counters().frames_before_hello, 6U);  // Status, sample, 4 Acks
  EXPECT_EQ(bus->imu().available(), 0U);
  EXPECT_EQ(bus->bridge_counters().acks_late, 0U);
  ASSERT_TRUE(bus->last_status().has_value());
  EXPECT_EQ(bus->last_status()->flags & bp::flag::kFailsafeActive, 0);
  EXPECT_TRUE(bus->last_error().empty()) << bus->last_error();
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0})) << bus->last_error();
}

TEST(BridgeOpen, AResetOnOpenIsWaitedOutAndTheFirmwaresStartHelloAccepted) {
  FakeBridge fake;
  ManualClock clock;
  auto stream = std::make_unique<BootingStream>(fake, clock);
  const double t0 = clock.t;
  stream->boot_at_s = t0 + 1.5;  // an Uno's bootloader
  BootingStream* s = stream.get();
  auto bus = open_on(std::move(stream), clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_GT(s->lost_bytes, 0U) << "requests went to the bootloader";
  EXPECT_GE(clock.t, t0 + 1.5);
  EXPECT_LT(clock.t, t0 + 2.5) << "done once the board answered, within boot_wait_s";
  EXPECT_EQ(bus->reset_cause(), bp::reset_cause::kExternal);  // the start that came
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_EQ(bus->bridge_counters().firmware_resets_seen, 0U);
  // Whatever answers to the repeated requests were still on their way
  // came before the handshake's Ack: a Hello from now on is a restart.
  EXPECT_TRUE(bus->poll());
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0})) << bus->last_error();
  fake.restart(bp::reset_cause::kWatchdog);
  s->preload(fake.hello_frame());
  EXPECT_TRUE(bus->poll());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->bridge_counters().firmware_resets_seen, 1U);
}

TEST(BridgeOpen, AnOldHelloInFlightIsNotTakenForABoardThatIsStillBooting) {
  // A Hello the board sent before its port was opened reaches the host
  // just after its flush, while the reset the open caused keeps the board
  // in its bootloader: the handshake's OutputsOff finds nobody, and the
  // host waits for the Hello of the start that comes.
  FakeBridge fake;
  ManualClock clock;
  auto stream = std::make_unique<BootingStream>(fake, clock);
  bp::Hello old = fake.hello;
  old.reset_cause = bp::reset_cause::kWatchdog;
  std::uint8_t p[bp::kMaxPayload];
  const std::uint8_t n = bp::pack_hello(old, p);
  stream->in_flight = frame_bytes(bp::msg::kHello, 0, Bytes(p, p + n));
  stream->boot_at_s = clock.t + 1.0;
  auto bus = open_on(std::move(stream), clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_EQ(bus->reset_cause(), bp::reset_cause::kExternal);
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  EXPECT_GE(fake.of_type(bp::msg::kOutputsOff).size(), 1U);
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0})) << bus->last_error();
}

TEST(BridgeOpen, ABoardThatDoesNotStartWithinBootWaitIsATimeoutSayingHowLongItWaited) {
  FakeBridge fake;
  ManualClock clock;
  auto stream = std::make_unique<BootingStream>(fake, clock);
  const double t0 = clock.t;
  stream->boot_at_s = t0 + 5.0;
  BridgeOptions o = options_on(clock);
  o.boot_wait_s = 2.5;
  auto bus = BridgeBus::open(bridge_rig(), std::move(stream), {}, o);
  ASSERT_FALSE(bus);
  EXPECT_EQ(bus.error().code, ErrorCode::timeout);
  EXPECT_NE(bus.error().message.find("did not answer Hello"), std::string::npos)
      << bus.error().message;
  EXPECT_NE(bus.error().message.find("for 2.5 s"), std::string::npos) << bus.error().message;
  // Bounded: it gave up after boot_wait_s, plus at most one round's waits.
  EXPECT_GE(clock.t, t0 + 2.5);
  EXPECT_LT(clock.t, t0 + 2.5 + 0.5);
}

TEST(BridgeBus, OpenRefusesAnotherProtocolVersionAndTooFewChannels) {
  {
    Wire w;
    w.fake.hello.protocol_version = 2;
    ManualClock clock;
    auto bus = BridgeBus::open(bridge_rig(), w.make(), {}, options_on(clock));
    ASSERT_FALSE(bus);
    EXPECT_EQ(bus.error().code, ErrorCode::device_config);
    EXPECT_NE(bus.error().message.find("version 2"), std::string::npos);
    EXPECT_TRUE(w.fake.of_type(bp::msg::kSetConfig).empty());  // nothing configured
  }
  {
    Wire w;
    w.fake.hello.channels = 2;
    ManualClock clock;
    auto bus = BridgeBus::open(bridge_rig(), w.make(), {}, options_on(clock));
    ASSERT_FALSE(bus);
    EXPECT_EQ(bus.error().code, ErrorCode::device_config);
    EXPECT_NE(bus.error().message.find("2 servo channels"), std::string::npos);
  }
}

TEST(BridgeBus, OpenRefusesRigsTheBridgeCannotDrive) {
  auto expect_refused = [](RigDescription rig, const std::string& fragment,
                           ErrorCode code = ErrorCode::out_of_range) {
    Wire w;
    ManualClock clock;
    auto bus = BridgeBus::open(rig, w.make(), {}, options_on(clock));
    ASSERT_FALSE(bus);
    EXPECT_EQ(bus.error().code, code) << bus.error().message;
    EXPECT_NE(bus.error().message.find(fragment), std::string::npos) << bus.error().message;
    EXPECT_TRUE(w.fake.received.empty());  // refused before touching the wire
  };
  RigDescription r = bridge_rig();
  r.joints[1].servo.bus = BusKind::maestro;
  expect_refused(r, "not bridge_pwm", ErrorCode::usage);
  r = bridge_rig();
  r.joints[2].servo.channel = 0;
  expect_refused(r, "also joint 0", ErrorCode::duplicate_name);
  r = bridge_rig();
  r.joints[0].servo.min_units = 400.0;
  expect_refused(r, "500..2500");
  r = bridge_rig();
  r.joints[0].servo.channel = 16;
  expect_refused(r, "0..15");
}

TEST(BridgeBus, ActivateSeedsTheHoldPulsesAsTicks) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.25, 1000.0, 2499.9}));
  EXPECT_EQ(bus->state(), DeviceState::active);
  const auto p = w.fake.of_type(bp::msg::kSetPulses);
  ASSERT_EQ(p.size(), 1U);
  // first 0, count 3; 3001 (1500.5 us, the nearest tick), 2000, 5000.
  EXPECT_EQ(Bytes(p[0].payload, p[0].payload + p[0].len),
            (Bytes{0x00, 0x03, 0xB9, 0x0B, 0xD0, 0x07, 0x88, 0x13}));
  EXPECT_EQ(bus->read_positions(), (ServoBus::Units{1500.25, 1000.0, 2499.9}));
}

TEST(BridgeBus, JointsOnScatteredChannelsShareOneFrameWithTheGapsOff) {
  RigDescription rig = bridge_rig();
  rig.joints[0].servo.channel = 5;
  rig.joints[1].servo.channel = 2;
  rig.joints[2].servo.channel = 3;
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock, rig);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1000.0, 1500.0, 2000.0}));
  const auto p = w.fake.of_type(bp::msg::kSetPulses);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(Bytes(p[0].payload, p[0].payload + p[0].len),
            (Bytes{0x02, 0x04, 0xB8, 0x0B, 0xA0, 0x0F, 0x00, 0x00, 0xD0, 0x07}));
}

TEST(BridgeBus, ActivationIsRefusedWhileTheFirmwareHasItsEstopLatched) {
  Wire w;
  w.fake.status.flags = bp::flag::kEstopLatched;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_NE(bus->last_error().find("e-stop is latched"), std::string_view::npos);
  EXPECT_FALSE(bus->activate({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  ASSERT_TRUE(bus->clear_estop());
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
}

TEST(BridgeBus, AFailsafeLatchedBeforeTheSessionIsClearedAtOpenAndReported) {
  Wire w;
  w.fake.status.flags = bp::flag::kFailsafeActive;
  w.fake.status.failsafe_reason = bp::failsafe::kWatchdogReset;
  w.fake.hello.reset_cause = bp::reset_cause::kWatchdog;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  EXPECT_EQ(bus->reset_cause(), bp::reset_cause::kWatchdog);
  EXPECT_NE(bus->last_error().find("watchdog"), std::string_view::npos);
  EXPECT_EQ(w.fake.of_type(bp::msg::kClear).size(), 1U);
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
}

TEST(BridgeBus, WriteTargetsDoesNotWaitAndTakesAcksAsTheyArrive) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(bus->write_targets({1500.0 + k, 1500.0, 1500.0 - k}));
    clock.t += 0.01;
  }
  // No read blocked for a reply: each write only took what was waiting.
  EXPECT_LE(bus->acks_outstanding(), 1U);
  EXPECT_EQ(bus->counters().target_writes, 20U);
  EXPECT_EQ(bus->state(), DeviceState::active);
  ASSERT_TRUE(w.fake.last_pulses);
  EXPECT_EQ(w.fake.last_pulses->ticks[0], 2 * 1519);
  EXPECT_EQ(w.fake.last_pulses->ticks[2], 2 * 1481);
}

TEST(BridgeBus, NoAckForTheStallTimeLatchesATimeoutFault) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  w.fake.drop_acks = true;
  const double t0 = clock.t;
  int writes = 0;
  while (bus->state() == DeviceState::active && writes < 50) {
    bus->write_targets({1500.0, 1500.0, 1500.0});
    clock.t += 0.03;  // each deadline (50 ms + wire time) passes after two ticks
    ++writes;
  }
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->fault(), DeviceFault::timeout);
  // Latched at the first write past ack_stall_s (0.25 s) without an Ack.
  EXPECT_GT(clock.t - t0, 0.25);
  EXPECT_LE(clock.t - t0, 0.25 + 2 * 0.03);
  EXPECT_NE(bus->last_error().find("stopped acknowledging"), std::string_view::npos);
  // Entering Fault turned the outputs off (the release packet).
  EXPECT_EQ(w.fake.received.back().type, bp::msg::kOutputsOff);
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  // clear_fault probes again: Inactive, never straight back to Active.
  w.fake.drop_acks = false;
  ASSERT_TRUE(bus->clear_fault());
  EXPECT_EQ(bus->state(), DeviceState::inactive);
}

TEST(BridgeBus, AStallShorterThanTheStallTimeIsNotAFault) {
  // A busy host or a USB hiccup: 150 ms with no Ack at 100 writes a second
  // (15 late Acks in a row), then the Acks flow again.
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  for (int k = 0; k < 60; ++k) {
    w.fake.drop_acks = k >= 20 && k < 35;
    ASSERT_TRUE(bus->write_targets({1500.0, 1500.0, 1500.0})) << k;
    clock.t += 0.01;
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_GE(bus->counters().failed_transactions, 10U);
}

TEST(BridgeBus, OneLostAckAmongGoodOnesIsNotAFault) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  for (int k = 0; k < 30; ++k) {
    w.fake.drop_acks = k % 10 == 3;
    ASSERT_TRUE(bus->write_targets({1500.0, 1500.0, 1500.0}));
    clock.t += 0.01;
  }
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_GE(bus->counters().failed_transactions, 2U);
}

TEST(BridgeBus, ARefusedWriteOrALatchedFailsafeInStatusLatchesADeviceFault) {
  {
    Wire w;
    ManualClock clock;
    auto bus = open_bus(w, clock);
    ASSERT_NE(bus, nullptr);
    ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
    w.fake.pulses_result = bp::result::kRefusedFailsafe;
    bus->write_targets({1500.0, 1500.0, 1500.0});
    bus->poll();
    EXPECT_EQ(bus->state(), DeviceState::fault);
    EXPECT_EQ(bus->fault(), DeviceFault::device_error);
    EXPECT_NE(bus->last_error().find("failsafe"), std::string_view::npos);
  }
  {
    Wire w;
    ManualClock clock;
    auto bus = open_bus(w, clock);
    ASSERT_NE(bus, nullptr);
    ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
    w.fake.status.flags = bp::flag::kFailsafeActive;
    w.fake.status.failsafe_reason = bp::failsafe::kHeartbeatTimeout;
    w.fake.push_status(*w.stream);
    EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
    EXPECT_EQ(bus->state(), DeviceState::fault);
    EXPECT_NE(bus->last_error().find("heartbeat"), std::string_view::npos);
  }
}

TEST(BridgeBus, AnUnaskedHelloMeansTheFirmwareRestartedAndLatchesAFault) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  std::uint8_t p[bp::kMaxPayload];
  bp::Hello h = w.fake.hello;
  h.reset_cause = bp::reset_cause::kWatchdog;
  const std::uint8_t n = bp::pack_hello(h, p);
  w.fake.push(*w.stream, bp::msg::kHello, Bytes(p, p + n));
  bus->poll();
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(bus->bridge_counters().firmware_resets_seen, 1U);
  EXPECT_NE(bus->last_error().find("restarted (reset cause 0x08)"), std::string_view::npos);
}

TEST(BridgeBus, TargetsOutsideTheRangeOrNotFiniteAreRefusedBeforeTheWire) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  const std::size_t frames = w.fake.received.size();
  EXPECT_FALSE(bus->write_targets({2500.1, 1500.0, 1500.0}));
  EXPECT_FALSE(bus->write_targets({1500.0, std::nan(""), 1500.0}));
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, -std::numeric_limits<double>::infinity()}));
  EXPECT_EQ(w.fake.received.size(), frames);
  EXPECT_EQ(bus->counters().rejected_targets, 3U);
  EXPECT_EQ(bus->state(), DeviceState::active);
  EXPECT_NE(bus->last_error().find("joint 2"), std::string_view::npos);
}

TEST(BridgeBus, ALostLinkGoesReconnectingAndAReconnectLandsInactive) {
  Wire w;
  ManualClock clock;
  FakeBridge fake2;
  MemoryStream* second = nullptr;
  auto opener = [&]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    auto s = std::make_unique<MemoryStream>(fake2.responder());
    second = s.get();
    return std::unique_ptr<drivers::ByteStream>(std::move(s));
  };
  auto opened = BridgeBus::open(bridge_rig(), w.make(), opener, options_on(clock));
  ASSERT_TRUE(opened) << opened.error().message;
  auto& bus = *opened;
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  w.stream->link_lost = true;
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  EXPECT_EQ(bus->state(), DeviceState::reconnecting);
  EXPECT_EQ(bus->fault(), DeviceFault::link_lost);
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  ASSERT_TRUE(bus->reconnect());
  EXPECT_EQ(bus->state(), DeviceState::inactive);
  ASSERT_NE(second, nullptr);
  EXPECT_FALSE(fake2.of_type(bp::msg::kHelloRequest).empty());  // probed again
  EXPECT_TRUE(fake2.of_type(bp::msg::kSetPulses).empty());      // nothing moved
  EXPECT_EQ(bus->counters().reconnects, 1U);
}

TEST(BridgeBus, EstopSendsItAndLatchesAFaultUntilClearEstop) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  ASSERT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
  ASSERT_TRUE(bus->estop());
  EXPECT_EQ(bus->state(), DeviceState::fault);
  EXPECT_EQ(w.fake.of_type(bp::msg::kEstop).size(), 1U);
  EXPECT_FALSE(bus->write_targets({1500.0, 1500.0, 1500.0}));
  ASSERT_TRUE(bus->clear_fault());  // probes, but the firmware's latch stays
  EXPECT_FALSE(bus->activate({1500.0, 1500.0, 1500.0}));
  ASSERT_TRUE(bus->clear_estop());
  EXPECT_TRUE(bus->activate({1500.0, 1500.0, 1500.0}));
}

TEST(BridgeImu, SamplesComeInSiUnits) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  drivers::BridgeImu& imu = bus->imu();
  EXPECT_FALSE(imu.next());
  bp::ImuSample s{};
  s.accel[1] = 8192;   // +1 g at +-4 g
  s.accel[2] = -4096;  // -0.5 g
  s.gyro[0] = 655;     // 10 deg/s at 65.5 LSB per deg/s
  s.gyro[1] = -131;    // -2 deg/s
  w.fake.push_imu(*w.stream, s);
  const auto x = imu.next();
  ASSERT_TRUE(x);
  EXPECT_EQ(x->accel_mps2.x(), 0.0);
  EXPECT_NEAR(x->accel_mps2.y(), 9.80665, 1e-12);
  EXPECT_NEAR(x->accel_mps2.z(), -0.5 * 9.80665, 1e-12);
  EXPECT_NEAR(x->gyro_rad_s.x(), 10.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_NEAR(x->gyro_rad_s.y(), -2.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(x->gyro_rad_s.z(), 0.0);
  EXPECT_FALSE(x->mag_uT);  // an MPU-6050 has none
  EXPECT_FALSE(imu.next());
}

TEST(BridgeImu, TimestampsKeepTheMcuSpacingAcrossItsWrapAndSettleOnTheLeastLatency) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> latency(0.001, 0.005);  // USB: 1..5 ms
  bp::ImuSample s{};
  const std::uint32_t t0 = 0xFFFFFFFFU - 500000U;  // the 32-bit MCU clock wraps 0.5 s in
  std::vector<RawImuSample> got;
  std::uint16_t index = 0;
  for (int k = 0; k < 3000; ++k) {  // 30 s at 100 Hz
    if (k == 1500) {
      ++index;  // one sample lost on the line
      continue;
    }
    s.index = index++;
    s.t_us = t0 + 10000U * static_cast<std::uint32_t>(k);
    clock.t = 500.0 + 0.01 * k + latency(rng);
    w.fake.push_imu(*w.stream, s);
    bus->poll();
    while (auto x = bus->imu().next()) {
      got.push_back(*x);
    }
  }
  ASSERT_EQ(got.size(), 2999U);
  for (std::size_t i = 1; i < got.size(); ++i) {
    const double expected = i == 1500 ? 0.020 : 0.010;
    ASSERT_NEAR(got[i].t_s - got[i - 1].t_s, expected, expected * 1e-3 + 1e-9) << "sample " << i;
  }
  // Measured at 500 + 0.01 k; the least latency drawn is about 1 ms.
  const double t_last_measured = 500.0 + 0.01 * 2999;
  EXPECT_NEAR(got.back().t_s - t_last_measured, 0.001, 0.0003);
  EXPECT_EQ(bus->bridge_counters().imu_samples_lost, 1U);
}

TEST(BridgeImu, ReadGivesTheNewestAndAFullQueueDropsTheOldest) {
  Wire w;
  ManualClock clock;
  auto bus = open_bus(w, clock);
  ASSERT_NE(bus, nullptr);
  bp::ImuSample s{};
  for (std::uint16_t k = 0; k < BridgeBus::kImuQueue + 10; ++k) {
    s.index = k;
    s.t_us = 1000U * k;
    s.accel[0] = static_cast<std::int16_t>(k);
    w.fake.push_imu(*w.stream, s);
    if (k % 50 == 0) {
      bus->poll();
    }
  }
  bus->poll();
  EXPECT_EQ(bus->imu().available(), BridgeBus::kImuQueue);
  EXPECT_EQ(bus->bridge_counters().imu_queue_overflows, 10U);
  const auto newest = bus->imu().read();
  ASSERT_TRUE(newest);
  EXPECT_NEAR(newest->accel_mps2.x(), (BridgeBus::kImuQueue + 9) / 8192.0 * 9.80665, 1e-9);
  EXPECT_EQ(bus->imu().available(), 0U);
}

/// A firmware stand-in that allocates nothing: it acknowledges every frame
/// it is sent, through a fixed ring (for the allocation count).
class AckingStream final : public drivers::ByteStream {
 public:
  drivers::IoResult read(std::span<std::uint8_t> buf, double /*timeout_s*/) noexcept override {
    std::size_t n = 0;
    while (n < buf.size() && tail_ != head_) {
      buf[n++] = ring_[tail_];
      tail_ = (tail_ + 1) % ring_.size();
    }
    return {n == buf.size() ? drivers::IoStatus::ok : drivers::IoStatus::timeout, n, 0};
  }
  drivers::IoResult write(std::span<const std::uint8_t> bytes,
                          double /*timeout_s*/) noexcept override {
    for (std::uint8_t b : bytes) {
      bp::Frame f{};
      if (rx_.push(b, &f) != bp::RxEvent::frame) {
        continue;
      }
      std::uint8_t p[bp::kMaxPayload];
      std::uint8_t w[bp::kMaxWire];
      std::size_t n = 0;
      if (f.type == bp::msg::kHelloRequest) {
        const bp::Hello h{1, 1, 0, bp::mcu::kAtmega328p, 8, 1, 500, 8192, 655};
        n = bp::encode_frame(bp::msg::kHello, 0, p, bp::pack_hello(h, p), w, sizeof w);
      } else if (f.type == bp::msg::kGetStatus) {
        const bp::Status st{};
        n = bp::encode_frame(bp::msg::kStatus, 0, p, bp::pack_status(st, p), w, sizeof w);
      } else if (f.type != bp::msg::kHeartbeat) {
        const bp::Ack a{f.type, f.seq, bp::result::kOk};
        n = bp::encode_frame(bp::msg::kAck, 0, p, bp::pack_ack(a, p), w, sizeof w);
      }
      for (std::size_t i = 0; i < n; ++i) {
        ring_[head_] = w[i];
        head_ = (head_ + 1) % ring_.size();
      }
    }
    return {drivers::IoStatus::ok, bytes.size(), 0};
  }
  drivers::IoResult drain() noexcept override { return {}; }
  void flush_input() noexcept override { tail_ = head_; }
  [[nodiscard]] int input_waiting() noexcept override {
    return static_cast<int>((head_ + ring_.size() - tail_) % ring_.size());
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }

 private:
  std::array<std::uint8_t, 4096> ring_{};
  std::size_t head_ = 0;
  std::size_t tail_ = 0;
  bp::FrameReceiver rx_;
  std::string name_ = "acking";
};

TEST(BridgeBus, TheTickPathAllocatesNothing) {
  ManualClock clock;
  auto opened =
      BridgeBus::open(bridge_rig(), std::make_unique<AckingStream>(), {}, options_on(clock));
  ASSERT_TRUE(opened) << opened.error().message;
  BridgeBus& bus = **opened;
  ASSERT_TRUE(bus.activate({1500.0, 1500.0, 1500.0}));
  const std::size_t before = control_test::allocation_count();
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(bus.write_targets({1500.0 + k, 1500.0, 1500.0}));
    ASSERT_TRUE(bus.keep_alive());
    static_cast<void>(bus.imu().next());
    static_cast<void>(bus.read_positions());
    clock.t += 0.01;
  }
  EXPECT_EQ(control_test::allocation_count(), before);
  EXPECT_EQ(bus.state(), DeviceState::active);
  EXPECT_EQ(bus.acks_outstanding(), 0U);
}

}  // namespace
}  // namespace swingspin::bridge_test
