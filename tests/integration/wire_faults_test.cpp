// Faults on the wire, end to end through the real drivers and
// libserialport: with 1% of the bytes corrupted in both directions no
// corrupted command is ever applied (every packet the simulated device
// acted on is byte for byte one the driver wrote) and the sequence still
// ends where it should; a disconnect mid-motion stops the motion, says so,
// and the bus comes back Inactive when the device returns; a frozen sensor
// is flagged stale within three sample periods.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <mutex>
#include <numbers>
#include <set>
#include <thread>

#include "support/forwarding_stream.hpp"
#include "support/pty_interposer.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/dynamixel.hpp"
#include "swingspin/drivers/maestro.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "wire_rig.hpp"

namespace swingspin::test {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::Not;
using Bytes = std::vector<std::uint8_t>;

constexpr double kDeg = std::numbers::pi / 180.0;

/// The serial port, with a copy of every write (the bytes before the line
/// corrupts them). Test-only: it allocates on write.
class RecordingStream final : public test::ForwardingStream {
 public:
  RecordingStream(std::unique_ptr<drivers::ByteStream> inner,
                  std::shared_ptr<std::vector<Bytes>> log)
      : ForwardingStream(std::move(inner)), log_(std::move(log)) {}
  drivers::IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    log_->emplace_back(bytes.begin(), bytes.end());
    return inner().write(bytes, timeout_s);
  }

 private:
  std::shared_ptr<std::vector<Bytes>> log_;
};

drivers::StreamOpener recording_opener(const std::string& port, int baud,
                                       const std::shared_ptr<std::vector<Bytes>>& log) {
  return [port, baud, log]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    drivers::SerialOptions so;
    so.port = port;
    so.baud = baud;
    so.backend = drivers::SerialBackend::libserialport;
    auto p = drivers::open_serial(so);
    if (!p) {
      return p.error();
    }
    return std::unique_ptr<drivers::ByteStream>(
        std::make_unique<RecordingStream>(std::move(p).value(), log));
  };
}

/// Maestro packets of the written bytes: each starts at a command byte (MSB
/// set); data and CRC-7 bytes have the MSB clear.
std::set<std::string> maestro_packets(const std::vector<Bytes>& writes) {
  std::set<std::string> out;
  for (const Bytes& w : writes) {
    std::string cur;
    for (const std::uint8_t b : w) {
      if ((b & 0x80U) != 0 && !cur.empty()) {
        out.insert(cur);
        cur.clear();
      }
      cur.push_back(static_cast<char>(b));
    }
    if (!cur.empty()) {
      out.insert(cur);
    }
  }
  return out;
}

/// Dynamixel packets of the written bytes: each starts at FF FF FD 00.
std::set<std::string> dynamixel_packets(const std::vector<Bytes>& writes) {
  std::set<std::string> out;
  for (const Bytes& w : writes) {
    std::size_t start = 0;
    for (std::size_t i = 1; i + 3 < w.size(); ++i) {
      if (w[i] == 0xFF && w[i + 1] == 0xFF && w[i + 2] == 0xFD && w[i + 3] == 0x00) {
        out.insert(std::string(w.begin() + static_cast<std::ptrdiff_t>(start),
                               w.begin() + static_cast<std::ptrdiff_t>(i)));
        start = i;
      }
    }
    out.insert(std::string(w.begin() + static_cast<std::ptrdiff_t>(start), w.end()));
  }
  return out;
}

struct CorruptionRun {
  std::uint64_t applied = 0;
  std::uint64_t rejected_checksum = 0;
  std::uint64_t never_sent_but_applied = 0;
  std::uint64_t corrupted_bytes = 0;
  Rotation end = Rotation::identity();
};

CorruptionRun run_codman_with_corruption(const RigDescription& rig) {
  CorruptionRun r;
  LinkDir dir;
  const bool maestro = rig.joints[0].servo.bus == BusKind::maestro;
  WireRig w = start_wire_rig(rig, dir.file("servos"), /*maestro_crc=*/true);
  sim::wire::CommandLog* log = nullptr;
  w.server->with_rig([&](sim::SimRig&) {
    auto& dev = w.server->device(w.servos);
    log = maestro ? &dynamic_cast<sim::wire::MaestroDevice&>(dev).log()
                  : &dynamic_cast<sim::wire::DynamixelDevice&>(dev).log();
    log->set_capacity(1'000'000);
  });
  auto writes = std::make_shared<std::vector<Bytes>>();
  writes->reserve(100000);
  const int baud = maestro ? 115200 : 57600;
  auto opener = recording_opener(w.link, baud, writes);
  swingspin::rig::HardwareParts parts;
  if (maestro) {
    drivers::MaestroOptions mo;
    mo.framing.crc = true;
    mo.baud = baud;
    auto bus = drivers::MaestroBus::open(rig, nullptr, opener, mo);
    EXPECT_TRUE(bus) << bus.error().message;
    if (!bus) {
      return r;
    }
    parts.bus = std::move(bus).value();
  } else {
    drivers::DynamixelOptions dx;
    dx.baud = baud;
    // At 1% a byte, half of all Sync Read attempts for three servos (62
    // bytes there and back) fail, and one transaction in ten fails all
    // three of its attempts. The default threshold (3 in a row) then
    // latches a fault about once in a thousand reads, and the session reads
    // several times in a row between moves. This test is about integrity
    // and ending in place on such a line, so it allows 8 in a row (odds of
    // one in a hundred million per read).
    dx.link.failure_threshold = 8;
    auto bus = drivers::DynamixelBus::open(rig, nullptr, opener, dx);
    EXPECT_TRUE(bus) << bus.error().message;
    if (!bus) {
      return r;
    }
    parts.bus = std::move(bus).value();
  }
  parts.description = "corrupted line";
  auto s = swingspin::rig::RigSession::open_hardware(
      rig, {}, std::move(parts),
      maestro ? std::optional<JointAngles>(JointAngles{0.0, 0.0, 0.0}) : std::nullopt);
  EXPECT_TRUE(s) << s.error().message;
  if (!s) {
    return r;
  }
  // The line turns noisy once the bus is open (a probe on a noisy line is
  // refused: it cannot tell noise from a wrong serial setting).
  sim::wire::LinkFaults faults;
  faults.to_device.corrupt_rate = 0.01;
  faults.from_device.corrupt_rate = 0.01;
  EXPECT_TRUE(w.server->set_faults(w.servos, faults));
  auto st = run_sequence(**s, "sequences/codman.seq", 0.2);
  EXPECT_TRUE(st) << st.error().message;
  if (!st) {
    // Why the bus gave up, in the failure message.
    if (auto* dx = dynamic_cast<drivers::DynamixelBus*>(&(*s)->bus())) {
      ADD_FAILURE() << "the Dynamixel bus: " << dx->last_error();
    } else if (auto* m = dynamic_cast<drivers::MaestroBus*>(&(*s)->bus())) {
      ADD_FAILURE() << "the Maestro: " << m->last_error();
    }
  }
  // The last commands, on a clean line again, to compare the end pose.
  EXPECT_TRUE(w.server->set_faults(w.servos, {}));
  (*s)->hold(0.5);
  const auto sent = maestro ? maestro_packets(*writes) : dynamixel_packets(*writes);
  w.server->with_rig([&](sim::SimRig& rig_now) {
    r.applied = log->counters().applied;
    r.rejected_checksum = log->counters().rejected_checksum;
    for (const auto& p : log->applied_packets()) {
      if (sent.count(std::string(p.begin(), p.end())) == 0) {
        ++r.never_sent_but_applied;
      }
    }
    EXPECT_EQ(log->applied_packets().size(), log->counters().applied);
    r.end = rig_now.model().q_thorax_humerus();
  });
  r.corrupted_bytes = w.server->fault_counters(w.servos).corrupted_to_device;
  return r;
}

void expect_codman_end(const Rotation& q, double tolerance_rad) {
  const Rotation expected = *Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -90.0 * kDeg);
  EXPECT_LT(q.angular_distance_rad(expected), tolerance_rad)
      << "ended " << q.angular_distance_rad(expected) / kDeg << " deg from Ry(-90)";
}

TEST(WireFaults, OnePercentCorruptionNeverAppliesACorruptedMaestroCommand) {
  const CorruptionRun r = run_codman_with_corruption(load_rig("rigs/gimbal_yxy_maestro.toml"));
  EXPECT_GT(r.corrupted_bytes, 20U) << "the line did corrupt bytes";
  EXPECT_GT(r.rejected_checksum, 5U) << "the Maestro's CRC-7 caught them";
  EXPECT_GT(r.applied, 1000U);
  EXPECT_EQ(r.never_sent_but_applied, 0U) << "a corrupted command was applied";
  expect_codman_end(r.end, 2.0 * kDeg);
}

TEST(WireFaults, OnePercentCorruptionNeverAppliesACorruptedDynamixelInstruction) {
  const CorruptionRun r = run_codman_with_corruption(load_rig("rigs/gimbal_yxy_dynamixel.toml"));
  EXPECT_GT(r.corrupted_bytes, 20U) << "the line did corrupt bytes";
  EXPECT_GT(r.rejected_checksum, 5U) << "the servos' CRC-16 caught them";
  // Hundreds of instructions crossed the noisy line (about 450 here: the
  // targets, the health checks, the session's position reads every 20 ms).
  EXPECT_GT(r.applied, 300U);
  EXPECT_EQ(r.never_sent_but_applied, 0U) << "a corrupted instruction was applied";
  expect_codman_end(r.end, 1.0 * kDeg);
}

/// The serial port, with the replies to chosen instructions corrupted:
/// while `corrupt(k)` says so for the k-th write (from 1), the last byte
/// of the last status packet that answers it (a CRC byte) has a bit
/// flipped. The driver then refuses the reply only once all of it has
/// come, so no part of it is left to confuse the next attempt. A pattern
/// of writes, not a rate: every run corrupts the same attempts, whatever
/// the timing. Test-only (the pattern is a std::function).
class CorruptingStream final : public test::ForwardingStream {
 public:
  struct Pattern {
    std::function<bool(std::uint64_t)> corrupt;
    std::atomic<bool> on{true};
    std::atomic<std::uint64_t> corrupted{0};
  };
  CorruptingStream(std::unique_ptr<drivers::ByteStream> inner, std::shared_ptr<Pattern> pattern)
      : ForwardingStream(std::move(inner)), pattern_(std::move(pattern)) {}
  drivers::IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    ++writes_;
    // Statuses expected (Protocol 2.0): one for Ping (0x01) and Read (0x02),
    // one per id for Sync Read (0x82: LEN = INST + 4 + ids + CRC).
    expected_ = 0;
    if (bytes.size() >= 8) {
      const std::size_t len = bytes[5] | (static_cast<std::size_t>(bytes[6]) << 8U);
      expected_ = bytes[7] == 0x82 ? len - 7 : (bytes[7] == 0x01 || bytes[7] == 0x02 ? 1 : 0);
    }
    armed_ = pattern_->on.load() && pattern_->corrupt(writes_) && expected_ > 0;
    header_.clear();
    seen_ = 0;
    status_end_ = 0;
    index_ = 0;
    return inner().write(bytes, timeout_s);
  }
  drivers::IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    const drivers::IoResult r = inner().read(buf, timeout_s);
    for (std::size_t i = 0; i < r.bytes; ++i, ++index_) {
      if (!armed_) {
        continue;
      }
      if (index_ >= status_end_ && header_.size() < 7) {
        header_.push_back(buf[i]);
        if (header_.size() == 7) {
          const std::size_t len = header_[5] | (static_cast<std::size_t>(header_[6]) << 8U);
          status_end_ = index_ + 1 + len;  // the index after this status's last byte
          ++seen_;
        }
        continue;
      }
      if (seen_ == expected_ && index_ + 1 == status_end_) {
        buf[i] ^= 0x01U;
        ++pattern_->corrupted;
        armed_ = false;
      }
      if (index_ + 1 == status_end_) {
        header_.clear();
      }
    }
    return r;
  }

 private:
  std::shared_ptr<Pattern> pattern_;
  std::uint64_t writes_ = 0;
  bool armed_ = false;
  std::size_t expected_ = 0;
  std::vector<std::uint8_t> header_;  // reserved: at most 7 bytes
  std::size_t seen_ = 0;
  std::size_t status_end_ = 0;
  std::size_t index_ = 0;
};

struct NoisyOpen {
  Result<std::unique_ptr<drivers::DynamixelBus>> bus = Error{ErrorCode::io, "not opened"};
  std::shared_ptr<CorruptingStream::Pattern> pattern;
};

NoisyOpen open_dynamixel_on_noisy_line(const RigDescription& rig, const std::string& port,
                                       std::function<bool(std::uint64_t)> corrupt) {
  NoisyOpen o;
  o.pattern = std::make_shared<CorruptingStream::Pattern>();
  o.pattern->corrupt = std::move(corrupt);
  auto pattern = o.pattern;
  drivers::StreamOpener opener = [port, pattern]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    drivers::SerialOptions so;
    so.port = port;
    so.baud = 57600;
    so.backend = drivers::SerialBackend::libserialport;
    auto p = drivers::open_serial(so);
    if (!p) {
      return p.error();
    }
    return std::unique_ptr<drivers::ByteStream>(
        std::make_unique<CorruptingStream>(std::move(p).value(), pattern));
  };
  drivers::DynamixelOptions dx;
  dx.baud = 57600;
  // A loaded machine may delay a clean reply: that must not count as noise.
  dx.link.reply_timeout_s = 0.25;
  o.bus = drivers::DynamixelBus::open(rig, nullptr, opener, dx);
  return o;
}

TEST(WireFaults, AStartOverANoisyLineGetsTheBudgetTheTickPathHas) {
  // Five replies in six corrupted: every exchange of the start needs up to
  // six attempts, more than one transaction's three, fewer than the nine
  // (three transactions) after which the tick path latches a fault. The
  // probe, the session's first read and the activation all ride it out.
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  NoisyOpen o =
      open_dynamixel_on_noisy_line(rig, w.link, [](std::uint64_t k) { return k % 6 != 0; });
  ASSERT_TRUE(o.bus) << o.bus.error().message;
  drivers::DynamixelBus& bus = **o.bus;
  EXPECT_EQ(bus.state(), DeviceState::inactive);
  EXPECT_GT(bus.counters().failed_transactions, 10U) << "transactions failed and were repeated";
  EXPECT_GE(bus.counters().crc_errors, 4 * bus.counters().failed_transactions);
  swingspin::rig::HardwareParts parts;
  parts.bus = std::move(o.bus).value();
  parts.description = "a noisy line";
  auto s = swingspin::rig::RigSession::open_hardware(rig, {}, std::move(parts), std::nullopt);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ((*s)->bus().state(), DeviceState::active);
  const std::uint64_t corrupted = o.pattern->corrupted.load();
  EXPECT_GT(corrupted, 80U);
  // The line clean again: the rig moves (the tick path's own budget is
  // tested on a line with a rate of corruption above).
  o.pattern->on = false;
  const Rotation target = rotation_from_isb(0.0, 0.0, 0.0);
  auto m = (*s)->move_to(target, PlanMode::swing_then_spin);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_LT((*s)->measured_orientation().angular_distance_rad(target), 1.0 * kDeg);
}

TEST(WireFaults, ALineThatCorruptsEveryReplyFailsTheStartSayingItIsLineNoise) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  NoisyOpen o = open_dynamixel_on_noisy_line(rig, w.link, [](std::uint64_t) { return true; });
  ASSERT_FALSE(o.bus);
  const std::string& m = o.bus.error().message;
  EXPECT_EQ(o.bus.error().code, ErrorCode::device) << m;
  EXPECT_THAT(m, HasSubstr("id 1 (joint 0 ('plane_of_elevation'))")) << m;
  EXPECT_THAT(m, HasSubstr("Ping failed (replies that fail their checks, 9 attempts)")) << m;
  EXPECT_THAT(m, HasSubstr("9 CRC errors")) << m;
  EXPECT_THAT(m, HasSubstr("line noise, not a setting of the device")) << m;
  EXPECT_THAT(m, Not(HasSubstr("Status Return Level"))) << m;
  EXPECT_THAT(m, Not(HasSubstr("check its id"))) << m;
}

TEST(WireFaults, ADisconnectMidMotionStopsItAndTheBusComesBackInactive) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  swingspin::rig::BackendOptions b;
  b.port = w.link;
  auto s = swingspin::rig::open_session(rig, "", b, {});
  ASSERT_TRUE(s) << s.error().message;
  swingspin::rig::RigSession& session = **s;
  // The link drops 0.15 s into a 90 deg elevation (about 0.35 s long at
  // the rig's speeds) and comes back 1.65 s later.
  const double t0 = w.server->now_s();
  ASSERT_TRUE(w.server->disconnect_at(w.servos, t0 + 0.15));
  ASSERT_TRUE(w.server->reconnect_at(w.servos, t0 + 1.8));
  const Rotation target = rotation_from_isb(0.0, 90.0 * kDeg, 0.0);
  auto m = session.move_to(target, PlanMode::swing_then_spin);
  ASSERT_FALSE(m) << "the move cannot finish without its link";
  EXPECT_EQ(m.error().code, ErrorCode::io) << m.error().message;
  EXPECT_THAT(m.error().message, HasSubstr("link_lost")) << m.error().message;
  EXPECT_EQ(session.bus().state(), DeviceState::reconnecting);
  EXPECT_EQ(session.controller().state(), ControllerState::fault);
  // Motion stopped: the servos hold their last goal (at most one tick
  // ahead of where the link dropped), well short of the target.
  auto pose = [&] {
    return w.server->with_rig([](sim::SimRig& r) { return r.model().q_thorax_humerus(); });
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const Rotation held = pose();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_LT(pose().angular_distance_rad(held), 0.2 * kDeg) << "the arm must not move on";
  EXPECT_GT(held.angular_distance_rad(target), 20.0 * kDeg) << "it stopped mid-motion";
  // While the device is away, reconnecting fails and says why.
  EXPECT_FALSE(session.reconnect_devices());
  // Once it is back, the bus comes back Inactive, the controller still
  // latched until the explicit recover().
  Status back = Error{ErrorCode::io, "not yet"};
  for (int i = 0; i < 60 && !back; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    back = session.reconnect_devices();
  }
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(session.bus().state(), DeviceState::inactive);
  EXPECT_EQ(session.controller().state(), ControllerState::fault);
  ASSERT_TRUE(session.recover());
  EXPECT_EQ(session.bus().state(), DeviceState::active);
  // Seeded from where the servos are: nothing jumps, and the move resumes.
  EXPECT_LT(session.measured_orientation().angular_distance_rad(held), 0.5 * kDeg);
  auto again = session.move_to(target, PlanMode::swing_then_spin);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_LT(pose().angular_distance_rad(target), 0.5 * kDeg);
}

TEST(WireFaults, AFrozenSensorIsFlaggedStaleNotBeforeThreePeriodsAndThawsByItself) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy.toml");
  LinkDir dir;
  auto sim_rig = sim::SimRig::create(rig);
  ASSERT_TRUE(sim_rig) << sim_rig.error().message;
  auto server = sim::wire::WireServer::create(std::move(sim_rig).value());
  ASSERT_TRUE(server) << server.error().message;
  sim::wire::Bno055DeviceConfig config;
  auto device = std::make_unique<sim::wire::Bno055Device>((*server)->rig().imu(), config);
  sim::wire::Bno055Device* bno = device.get();
  auto id = (*server)->add_device(std::move(device), dir.file("bno055"));
  ASSERT_TRUE(id) << id.error().message;
  ASSERT_TRUE((*server)->start());
  drivers::SystemClock clock;
  // When the quaternion the driver reads (in the 27-byte QUA..SYS_ERR reply
  // of each poll) last changed, on the driver's clock: the arrival of the
  // last fresh sample. Test-only: the stream locks.
  struct Arrivals {
    std::mutex mutex;
    std::array<std::uint8_t, 8> qua{};
    double changed_s = 0.0;
    std::uint64_t replies = 0;
    std::uint64_t same_since = 0;  ///< replies with the value since it changed
  };
  auto arrivals = std::make_shared<Arrivals>();
  class ArrivalStream final : public test::ForwardingStream {
   public:
    ArrivalStream(std::unique_ptr<drivers::ByteStream> inner, const Clock& clock,
                  std::shared_ptr<Arrivals> arrivals)
        : ForwardingStream(std::move(inner)), clock_(clock), arrivals_(std::move(arrivals)) {}
    drivers::IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
      const drivers::IoResult r = inner().read(buf, timeout_s);
      if (buf.size() == 27 && r.ok()) {
        const double t = clock_.now_s();
        const std::lock_guard lock(arrivals_->mutex);
        if (arrivals_->replies == 0 ||
            !std::equal(arrivals_->qua.begin(), arrivals_->qua.end(), buf.begin())) {
          std::copy_n(buf.begin(), arrivals_->qua.size(), arrivals_->qua.begin());
          arrivals_->changed_s = t;
          arrivals_->same_since = 0;
        } else {
          ++arrivals_->same_since;
        }
        ++arrivals_->replies;
      }
      return r;
    }

   private:
    const Clock& clock_;
    std::shared_ptr<Arrivals> arrivals_;
  };
  // The port through libserialport (the interposer lets it open the pty).
  drivers::SerialOptions so;
  so.port = (*server)->path(*id);
  so.baud = 115200;
  so.backend = drivers::SerialBackend::libserialport;
  auto opener = [so, &clock, arrivals]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    auto p = drivers::open_serial(so);
    if (!p) {
      return p.error();
    }
    EXPECT_EQ((*p)->backend(), "libserialport");
    return std::unique_ptr<drivers::ByteStream>(
        std::make_unique<ArrivalStream>(std::move(p).value(), clock, arrivals));
  };
  const int interposed_before = pty_interposer_emulated_calls();
  auto stream = opener();
  ASSERT_TRUE(stream) << stream.error().message;
  EXPECT_GT(pty_interposer_emulated_calls(), interposed_before);
  drivers::Bno055Options options;
  const double period_s = 1.0 / options.sample_rate_hz;  // 10 ms
  const double limit_s = options.stale_after_periods * period_s;
  auto sensor = drivers::Bno055Sensor::open(std::move(stream).value(), opener, clock, options);
  ASSERT_TRUE(sensor) << sensor.error().message;
  // Streaming: fresh samples.
  std::optional<OrientationSample> first;
  for (int i = 0; i < 100 && !first; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    first = (*sensor)->read();
  }
  ASSERT_TRUE(first.has_value());
  EXPECT_FALSE((*sensor)->stale());
  // Freeze the chip's output, and watch for the driver to say so: the
  // start of the last check that found it fresh, the end of the first that
  // found it stale.
  double frozen_at_s = 0.0;
  (*server)->with_rig([&](sim::SimRig&) {
    sim::wire::Bno055DeviceFaults f = bno->faults();
    f.frozen = true;
    bno->set_faults(f);
    frozen_at_s = clock.now_s();
  });
  // Generous deadlines: they only bound a hang. The exact timing of the rule
  // (stale once N periods pass with no new value, not before) is asserted on
  // a manual clock in Bno055Loop and OrientationFeed; over a real port the
  // scheduler may delay this thread or the reader by more than a period, so
  // here only what no delay can change is asserted.
  constexpr double kDeadline_s = 10.0;
  std::optional<double> flagged_s;
  while (clock.now_s() - frozen_at_s < kDeadline_s) {
    if ((*sensor)->stale()) {
      flagged_s = clock.now_s();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(flagged_s.has_value()) << "never flagged stale";
  EXPECT_EQ((*sensor)->fault(), DeviceFault::timeout);
  EXPECT_FALSE((*sensor)->read().has_value()) << "a stale sample is never handed out";
  double last_new_s = 0.0;
  std::uint64_t same_replies = 0;  // the chip still answers, with the same value
  {
    const std::lock_guard lock(arrivals->mutex);
    last_new_s = arrivals->changed_s;
    same_replies = arrivals->same_since;
  }
  const double after_last_new_ms = (*flagged_s - last_new_s) * 1000;
  const double after_freeze_ms = (*flagged_s - frozen_at_s) * 1000;
  RecordProperty("flagged_after_last_fresh_sample_ms", std::to_string(after_last_new_ms));
  RecordProperty("flagged_after_freeze_ms", std::to_string(after_freeze_ms));
  const std::string figures = "flagged " + std::to_string(after_last_new_ms) +
                              " ms after the last fresh sample, " +
                              std::to_string(after_freeze_ms) + " ms after the freeze, " +
                              std::to_string(same_replies) + " identical replies in between";
  std::printf("%s\n", figures.c_str());
  // Not before three 10 ms periods since the last fresh sample (the first
  // poll reply that carried the value the chip froze on). Whatever the
  // delays: the driver stamps a reply after this stream saw it, and the
  // check above read the clock after stale() did.
  EXPECT_GT(*flagged_s - last_new_s, limit_s) << figures;
  // The chip keeps answering with the frozen value: identical replies never
  // count as new. Wait for three more of them (an event, not a time) and
  // the sensor is still stale, the last new value still the one it froze on.
  const auto identical_replies = [&] {
    const std::lock_guard lock(arrivals->mutex);
    return std::pair{arrivals->same_since, arrivals->changed_s};
  };
  while (identical_replies().first < same_replies + 3 && clock.now_s() - *flagged_s < kDeadline_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const auto [same_after, changed_after_s] = identical_replies();
  ASSERT_GE(same_after, same_replies + 3) << "the frozen chip stopped answering";
  EXPECT_EQ(changed_after_s, last_new_s) << "a frozen chip's reply changed";
  EXPECT_TRUE((*sensor)->stale()) << same_after << " identical replies counted as new";
  EXPECT_EQ((*sensor)->fault(), DeviceFault::timeout);
  // Thawed, the chip's values change again and the staleness ends by itself.
  (*server)->with_rig([&](sim::SimRig&) { bno->set_faults({}); });
  const double thawed_s = clock.now_s();
  while ((*sensor)->stale() && clock.now_s() - thawed_s < kDeadline_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_FALSE((*sensor)->stale()) << "still stale after the chip thawed";
  EXPECT_EQ((*sensor)->fault(), DeviceFault::none);
}

}  // namespace
}  // namespace swingspin::test
