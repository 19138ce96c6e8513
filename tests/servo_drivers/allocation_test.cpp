// The tick-path members of both buses allocate nothing: counted with the
// global operator new replacements of tests/support/allocation_counter.cpp,
// over a stream that answers from fixed buffers once the bus is open (the
// MemoryStream allocates for every write, so it serves only the setup).
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <memory>

#include "fake_dynamixel.hpp"
#include "fake_maestro.hpp"
#include "servo_test_rigs.hpp"
#include "support/allocation_counter.hpp"
#include "support/memory_stream.hpp"
#include "swingspin/drivers/dynamixel.hpp"
#include "swingspin/drivers/maestro.hpp"

namespace swingspin::drivers {
namespace {

using control_test::allocation_count;
using Bytes = std::vector<std::uint8_t>;

/// Setup through a MemoryStream; after `canned` is set, replies come from
/// fixed buffers chosen by the request's first bytes, without allocating.
class CannedStream final : public ByteStream {
 public:
  explicit CannedStream(test::MemoryStream::Responder r) : inner_(std::move(r)) {}

  /// A request starting with `prefix` (up to 9 bytes) gets `reply`.
  void add(const Bytes& prefix, const Bytes& reply) {
    Rule& rule = rules_.at(rule_count_++);
    rule.prefix_size = prefix.size();
    std::memcpy(rule.prefix.data(), prefix.data(), prefix.size());
    rule.reply_size = reply.size();
    std::memcpy(rule.reply.data(), reply.data(), reply.size());
  }
  bool canned = false;
  std::size_t canned_writes = 0;

  IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    if (!canned) {
      return inner_.read(buf, timeout_s);
    }
    const std::size_t n = std::min(buf.size(), size_ - head_);
    std::memcpy(buf.data(), in_.data() + head_, n);
    head_ += n;
    return {n == buf.size() ? IoStatus::ok : IoStatus::timeout, n, 0};
  }
  IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    if (!canned) {
      return inner_.write(bytes, timeout_s);
    }
    ++canned_writes;
    for (std::size_t i = 0; i < rule_count_; ++i) {
      const Rule& r = rules_[i];
      if (bytes.size() >= r.prefix_size &&
          std::memcmp(bytes.data(), r.prefix.data(), r.prefix_size) == 0) {
        std::memcpy(in_.data(), r.reply.data(), r.reply_size);
        head_ = 0;
        size_ = r.reply_size;
        break;
      }
    }
    return {IoStatus::ok, bytes.size(), 0};
  }
  IoResult drain() noexcept override { return {}; }
  void flush_input() noexcept override {
    if (canned) {
      head_ = size_ = 0;
    } else {
      inner_.flush_input();
    }
  }
  int input_waiting() noexcept override {
    return canned ? static_cast<int>(size_ - head_) : inner_.input_waiting();
  }
  [[nodiscard]] const std::string& name() const noexcept override { return inner_.name(); }

 private:
  struct Rule {
    std::array<std::uint8_t, 9> prefix{};
    std::size_t prefix_size = 0;
    std::array<std::uint8_t, 64> reply{};
    std::size_t reply_size = 0;
  };
  test::MemoryStream inner_;
  std::array<Rule, 8> rules_{};
  std::size_t rule_count_ = 0;
  std::array<std::uint8_t, 64> in_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

TEST(ServoDriverAllocation, MaestroTickPathAllocatesNothing) {
  servo_test::FakeMaestro fake;
  auto s = std::make_unique<CannedStream>(fake.responder());
  CannedStream* stream = s.get();
  MaestroOptions o;
  o.health_check_every = 2;
  auto r = MaestroBus::open(servo_test::maestro_rig(), std::move(s), {}, o);
  ASSERT_TRUE(r) << r.error().message;
  MaestroBus& bus = *r.value();
  stream->add({0xA1}, {0x00, 0x00});
  stream->add({0x90}, {0x70, 0x17});  // 1500 us
  stream->canned = true;

  int ok = 0;
  const std::size_t before = allocation_count();
  ok += bus.activate({1500.0, 1500.0, 1500.0}) ? 1 : 0;
  for (int i = 0; i < 200; ++i) {
    const double u = 1400.0 + i;
    ok += bus.write_targets({u, u, u}) ? 1 : 0;
    ok += bus.read_positions().has_value() ? 1 : 0;
  }
  ok += bus.write_targets({1500.0, std::nan(""), 1500.0}) ? 0 : 1;  // refused, with a message
  bus.deactivate();
  ok += bus.activate({1500.0, 1500.0, 1500.0}) ? 1 : 0;
  const std::size_t after = allocation_count();

  EXPECT_EQ(after - before, 0U);
  EXPECT_EQ(ok, 403);
  EXPECT_GT(stream->canned_writes, 600U);
  EXPECT_EQ(bus.state(), DeviceState::active);
}

TEST(ServoDriverAllocation, DynamixelTickPathAllocatesNothing) {
  servo_test::FakeDynamixelBus fake;
  fake.add(1, 2048);
  fake.add(2, 2048);
  fake.add(3, 2048);
  auto s = std::make_unique<CannedStream>(fake.responder());
  CannedStream* stream = s.get();
  DynamixelOptions o;
  o.health_check_every = 2;
  auto r = DynamixelBus::open(servo_test::dynamixel_rig(), std::move(s), {}, o);
  ASSERT_TRUE(r) << r.error().message;
  DynamixelBus& bus = *r.value();
  using F = servo_test::FakeDynamixelBus;
  auto three = [](std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
    Bytes out;
    for (std::uint8_t id = 1; id <= 3; ++id) {
      const Bytes st = F::status(id, 0, d == 0xFF ? Bytes{a} : Bytes{a, b, c, d});
      out.insert(out.end(), st.begin(), st.end());
    }
    return out;
  };
  // Sync Reads by address: present position (132), goal position (116),
  // torque (64), hardware errors (70).
  stream->add({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0A, 0x00, 0x82, 0x84}, three(0x00, 0x08, 0, 0));
  stream->add({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0A, 0x00, 0x82, 0x74}, three(0x00, 0x08, 0, 0));
  stream->add({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0A, 0x00, 0x82, 0x40}, three(1, 0, 0, 0xFF));
  stream->add({0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0A, 0x00, 0x82, 0x46}, three(0, 0, 0, 0xFF));
  stream->canned = true;

  int ok = 0;
  const std::size_t before = allocation_count();
  ok += bus.activate({2048.0, 2048.0, 2048.0}) ? 1 : 0;
  for (int i = 0; i < 200; ++i) {
    const double u = 2000.0 + i;
    ok += bus.write_targets({u, u, u}) ? 1 : 0;
    ok += bus.read_positions().has_value() ? 1 : 0;
  }
  ok += bus.write_targets({2048.0, 2048.0, 1e9}) ? 0 : 1;
  bus.deactivate();
  ok += bus.activate({2048.0, 2048.0, 2048.0}) ? 1 : 0;
  const std::size_t after = allocation_count();

  EXPECT_EQ(after - before, 0U);
  EXPECT_EQ(ok, 403);
  EXPECT_EQ(bus.state(), DeviceState::active) << bus.last_error();
  EXPECT_EQ(bus.counters().health_checks, 100U);
}

}  // namespace
}  // namespace swingspin::drivers
