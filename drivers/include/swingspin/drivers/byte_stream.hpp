// ByteStream: the transport seam (docs/ARCHITECTURE.md). A byte pipe to one device:
// reads with a timeout, writes, drain and flush, and a vanished device
// reported as link_lost, never as a silent timeout.
//
// Implementations: the serial port (serial_port.hpp: libserialport for
// real ports, POSIX termios for pseudo-terminals, which libserialport 0.1.1
// cannot open).
//
// Threading: one thread at a time. Execution context: read/write/drain/
// flush_input are noexcept and allocation-free (they may block in the
// kernel for at most their timeout), so drivers may call them from the
// control tick. Opening is setup-time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace swingspin::drivers {

enum class IoStatus : std::uint8_t {
  ok = 0,         ///< every byte asked for was transferred
  timeout = 1,    ///< the timeout passed first; `bytes` says how many moved
  link_lost = 2,  ///< the device went away (unplugged, other side closed)
  error = 3,      ///< any other I/O error (errno in `os_error`)
};

struct IoResult {
  IoStatus status = IoStatus::ok;
  std::size_t bytes = 0;
  int os_error = 0;
  [[nodiscard]] bool ok() const noexcept { return status == IoStatus::ok; }
};

class ByteStream {
 public:
  ByteStream() = default;
  ByteStream(const ByteStream&) = delete;
  ByteStream& operator=(const ByteStream&) = delete;
  ByteStream(ByteStream&&) = delete;
  ByteStream& operator=(ByteStream&&) = delete;
  virtual ~ByteStream() = default;

  /// Reads exactly buf.size() bytes, or fewer when `timeout_s` (wall time
  /// from the call) passes first (status timeout) or the link is lost.
  virtual IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept = 0;
  /// Reads at least min(at_least, buf.size()) bytes, and with them
  /// whatever else has already arrived, up to buf.size(): for a reader that
  /// knows only the least a reply still needs (a packet parser), so that a
  /// reply already in whole costs one read instead of one per field.
  /// Status ok once at least that many came (`bytes` says how many);
  /// timeout or link_lost as read(). This default reads the least, then
  /// what input_waiting() reports; the serial ports do it in one call.
  virtual IoResult read_some(std::span<std::uint8_t> buf, std::size_t at_least,
                             double timeout_s) noexcept {
    const std::size_t need = at_least < buf.size() ? at_least : buf.size();
    IoResult r = read(buf.first(need), timeout_s);
    if (!r.ok() || need == buf.size()) {
      return r;
    }
    const int waiting = input_waiting();
    if (waiting > 0) {
      const std::size_t rest = buf.size() - need;
      const auto more_wanted = static_cast<std::size_t>(waiting);
      const IoResult more = read(buf.subspan(need, more_wanted < rest ? more_wanted : rest), 0.0);
      r.bytes += more.bytes;
    }
    return r;
  }
  /// Writes every byte, or fewer when `timeout_s` passes or the link is
  /// lost.
  virtual IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept = 0;
  /// Blocks until every written byte has left (tcdrain).
  virtual IoResult drain() noexcept = 0;
  /// Discards input received but not yet read (after a bad reply, so the
  /// next one starts clean).
  virtual void flush_input() noexcept = 0;
  /// Bytes waiting to be read; negative when the link is lost.
  [[nodiscard]] virtual int input_waiting() noexcept = 0;
  /// For messages: the path or USB identity it was opened by.
  [[nodiscard]] virtual const std::string& name() const noexcept = 0;
};

}  // namespace swingspin::drivers
