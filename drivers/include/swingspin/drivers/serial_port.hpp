// The serial transport: a ByteStream on a serial port, opened by path or by
// USB identity, 8N1 without flow control.
//
// Two backends behave alike behind this one class:
//  - libserialport (0.1.1 on Debian 12) for real ports: ttyUSB (FTDI, CP210x),
//    ttyACM (the Maestro's CDC ports), ttyS, ttyAMA;
//  - posix-tty, POSIX termios on the file descriptor, for pseudo-terminals,
//    which libserialport 0.1.1 cannot open (docs/HARDWARE.md: it looks the port
//    up in /sys/class/tty and reads modem lines a pty does not have). The
//    simulated devices of `swingspin sim` live on ptys.
// `automatic` uses libserialport, and falls back to posix-tty only when the
// port is a pty slave (after resolving symlinks) and libserialport refused
// it. Either backend may also be asked for by name (tests exercise both).
//
// A vanished device (USB unplug, the simulator closing its pty) is reported
// as IoStatus::link_lost, never as a silent timeout: a tty that has been hung
// up reads nothing and fails its ioctls with EIO, and that is what both
// backends look for. Link loss is latched: every later call returns
// link_lost at once, and the owner reconnects by opening the port again
// (docs/ARCHITECTURE.md: Reconnecting -> Inactive).
//
// Each open port holds an advisory exclusive lock (flock) on the device, so
// two swingspin processes cannot drive one servo bus; libserialport 0.1.1
// takes no lock of its own.
//
// Threading: one thread at a time. Execution context: open_serial is
// setup-time (allocates, reads sysfs). read/write/drain/flush_input/
// input_waiting are noexcept and allocation-free and block for at most
// their timeout, so drivers call them from the control tick.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/drivers/byte_stream.hpp"

namespace swingspin::drivers {

enum class SerialBackend : std::uint8_t {
  automatic = 0,      ///< libserialport; posix-tty for a pty libserialport refuses
  libserialport = 1,  ///< libserialport only (a pty needs the test interposer)
  posix_tty = 2,      ///< termios on the file descriptor (any tty)
};

/// "automatic", "libserialport" or "posix-tty".
std::string_view to_string(SerialBackend backend) noexcept;
/// The inverse of to_string; ErrorCode::parse naming the choices otherwise.
Result<SerialBackend> parse_serial_backend(std::string_view text);

struct SerialOptions {
  /// A device path (/dev/ttyUSB0, a udev symlink such as
  /// /dev/serial/by-id/..., a pty slave or a link to one), or a USB
  /// identity "usb:VID:PID", "usb:VID:PID:SERIAL" or either with ":ifNN"
  /// (hex VID and PID; see port_list.hpp) matched against the ports
  /// libserialport lists.
  std::string port;
  /// Bits per second, > 0. A pty ignores it (bytes move at memory speed).
  /// The posix-tty backend on a real port needs a rate termios has a
  /// constant for (B9600 ... B4000000).
  int baud = 115200;
  SerialBackend backend = SerialBackend::automatic;
};

/// An open serial port: 8 data bits, no parity, 1 stop bit, no hardware or
/// software flow control, DTR and RTS asserted, raw bytes (no line
/// discipline). Input and output are flushed at open.
///
/// Timeouts are wall time from the call; a read or write that moves some
/// bytes and then waits counts the wait against the same deadline. Negative
/// or NaN timeouts mean "do not wait"; timeouts above one day are cut to one
/// day. libserialport takes whole milliseconds: its backend rounds a timeout
/// up to the next millisecond (never returns before the deadline).
class SerialPort : public ByteStream {
 public:
  /// "libserialport" or "posix-tty".
  [[nodiscard]] virtual std::string_view backend() const noexcept = 0;
  /// The device the port resolved to, e.g. /dev/ttyACM0 or /dev/pts/7
  /// (name() is what it was opened by: the path or the "usb:..." identity).
  [[nodiscard]] virtual const std::string& device_path() const noexcept = 0;
  [[nodiscard]] virtual int baud() const noexcept = 0;
  /// True once the link was seen lost; stays true (open the port again).
  [[nodiscard]] virtual bool link_lost() const noexcept = 0;
};

/// Opens and configures a port. Errors say what and where, e.g.
///   not_found: "serial: cannot open /dev/ttyUSB0: No such file or directory
///              (is the device plugged in? `swingspin devices` lists ports)"
///   io:        "serial: cannot open /dev/ttyUSB0: Permission denied (add
///              yourself to the dialout group; see README)"
///   io:        "serial: /dev/ttyUSB0 is in use by another process"
///   not_found: "serial: no serial port matches usb:1ffb:0089 (seen: ...)"
///   out_of_range: a baud that is not positive.
Result<std::unique_ptr<SerialPort>> open_serial(const SerialOptions& options);

/// True when `path` (after resolving symlinks) is a pseudo-terminal slave
/// (Unix98 pty slaves: character devices with major numbers 136..143).
/// False for paths that do not exist.
bool is_pty_slave(const std::string& path) noexcept;

}  // namespace swingspin::drivers
