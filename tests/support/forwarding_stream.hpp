// ForwardingStream: a ByteStream that hands every call to another one, for
// tests that watch or record a driver's traffic on a real port (derive and
// override read or write). read_some is left to ByteStream's default, so
// that it goes through the derived read().
#pragma once

#include <memory>
#include <span>
#include <string>
#include <utility>

#include "swingspin/drivers/byte_stream.hpp"

namespace swingspin::test {

class ForwardingStream : public drivers::ByteStream {
 public:
  explicit ForwardingStream(std::unique_ptr<drivers::ByteStream> inner)
      : inner_(std::move(inner)) {}

  drivers::IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    return inner_->read(buf, timeout_s);
  }
  drivers::IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    return inner_->write(bytes, timeout_s);
  }
  drivers::IoResult drain() noexcept override { return inner_->drain(); }
  void flush_input() noexcept override { inner_->flush_input(); }
  [[nodiscard]] int input_waiting() noexcept override { return inner_->input_waiting(); }
  [[nodiscard]] const std::string& name() const noexcept override { return inner_->name(); }

 protected:
  [[nodiscard]] drivers::ByteStream& inner() noexcept { return *inner_; }

 private:
  std::unique_ptr<drivers::ByteStream> inner_;
};

}  // namespace swingspin::test
