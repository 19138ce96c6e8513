// The fixture the serial servo bus tests share (MaestroBus, DynamixelBus):
// a stand-in device (fake_maestro.hpp, fake_dynamixel.hpp) answering on a
// MemoryStream, the bus opened on it with an opener that makes a fresh
// MemoryStream on the same device (for reconnect()), and the writes the
// bus made.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <memory>
#include <vector>

#include "support/memory_stream.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/drivers/servo_link.hpp"

namespace swingspin::servo_test {

/// `Bus` has open(rig, stream, opener, options); `Fake` has responder().
template <class Bus, class Fake, class Options>
class BusFixture : public ::testing::Test {
 protected:
  using Bytes = test::MemoryStream::Bytes;

  explicit BusFixture(RigDescription rig) : default_rig_(std::move(rig)) {}

  Fake fake;
  test::MemoryStream* stream = nullptr;  // owned by the bus
  int reopens = 0;
  std::unique_ptr<Bus> bus;

  /// Each call makes a new MemoryStream on the same fake device.
  drivers::StreamOpener opener() {
    return [this]() -> Result<std::unique_ptr<drivers::ByteStream>> {
      auto s = std::make_unique<test::MemoryStream>(fake.responder());
      stream = s.get();
      ++reopens;
      return std::unique_ptr<drivers::ByteStream>(std::move(s));
    };
  }

  Result<std::unique_ptr<Bus>> open_bus(const Options& options = {}) {
    return open_bus(options, default_rig_);
  }
  Result<std::unique_ptr<Bus>> open_bus(const Options& options, const RigDescription& rig) {
    auto s = std::make_unique<test::MemoryStream>(fake.responder());
    stream = s.get();
    return Bus::open(rig, std::move(s), opener(), options);
  }

  void open_ok(const Options& options = {}) { open_ok(options, default_rig_); }
  void open_ok(const Options& options, const RigDescription& rig) {
    auto r = open_bus(options, rig);
    ASSERT_TRUE(r) << r.error().message;
    bus = std::move(r.value());
  }

  [[nodiscard]] std::size_t writes() const { return stream->writes.size(); }
  [[nodiscard]] std::vector<Bytes> writes_from(std::size_t n) const {
    return {stream->writes.begin() + static_cast<std::ptrdiff_t>(n), stream->writes.end()};
  }

 private:
  RigDescription default_rig_;
};

}  // namespace swingspin::servo_test
