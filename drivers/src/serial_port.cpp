// The serial transport: choosing the port (path, symlink or USB identity),
// choosing the backend, and the libserialport backend.
//
// libserialport 0.1.1 behaviour relied on (docs/HARDWARE.md, and observed on
// Debian 12 with strace): sp_get_port_by_name looks the port up in
// /sys/class/tty/<name below /dev> (lstat, readlink), which pty slaves do
// not have; sp_open and every sp_set_config read the modem lines with
// ioctl(TIOCMGET) and set DTR/RTS with TIOCMBIS/TIOCMBIC, which ptys refuse
// (ENOTTY). sp_blocking_read returns a short count at its timeout; once the
// tty is hung up, read(2) returns 0 at once and sp_blocking_read spins until
// its timeout, while sp_input_waiting fails (EIO): that is the link-lost
// signal. The blocking calls wait with select(2), so the descriptor must be
// below FD_SETSIZE.
//
// Reads and writes first move what they can without waiting
// (sp_nonblocking_*: one system call when the reply is already there), then
// check the link (sp_input_waiting) so a hung-up port is reported at once
// instead of after a spin to the deadline, then wait in sp_blocking_* for
// the rest until the same deadline.
#include "swingspin/drivers/serial_port.hpp"

#include <fcntl.h>
#include <libserialport.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "posix_tty.hpp"
#include "swingspin/drivers/port_list.hpp"

namespace swingspin::drivers {
namespace {

using serial_detail::clamp_timeout;
using serial_detail::describe;
using serial_detail::errno_means_link_lost;

// Unix98 pty slaves: UNIX98_PTY_SLAVE_MAJOR 136, eight majors
// (Documentation/admin-guide/devices.txt).
constexpr unsigned pty_slave_major_first = 136;
constexpr unsigned pty_slave_major_last = 143;

// The milliseconds libserialport's blocking calls take, from now to the
// deadline: rounded up so a call never returns before the deadline, at
// least 1 while the deadline is ahead (its 0 means "wait forever"), and 0
// once it has passed (do not call).
unsigned ms_until(double deadline_s) noexcept {
  const double left_ms = (deadline_s - serial_detail::monotonic_now_s()) * 1000.0;
  if (!(left_ms > 0.0)) {
    return 0U;
  }
  return left_ms <= 1.0 ? 1U : static_cast<unsigned>(std::ceil(left_ms));
}

class LibSerialPort final : public SerialPort {
 public:
  LibSerialPort(sp_port* port, std::string name, std::string device_path, int baud)
      : port_(port), name_(std::move(name)), device_path_(std::move(device_path)), baud_(baud) {}
  LibSerialPort(const LibSerialPort&) = delete;
  LibSerialPort& operator=(const LibSerialPort&) = delete;
  LibSerialPort(LibSerialPort&&) = delete;
  LibSerialPort& operator=(LibSerialPort&&) = delete;
  ~LibSerialPort() override {
    if (open_) {
      sp_close(port_);
    }
    sp_free_port(port_);
  }

  IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    if (buf.empty()) {
      return {IoStatus::ok, 0, 0};  // libserialport refuses a null buffer
    }
    const double t = clamp_timeout(timeout_s);
    const double deadline_s = t > 0.0 ? serial_detail::monotonic_now_s() + t : 0.0;
    // What is already there, without select(2): a reply that has arrived
    // costs one read(2).
    const int first = sp_nonblocking_read(port_, buf.data(), buf.size());
    if (first < 0) {
      return failure(0, sp_last_error_code());
    }
    auto got = static_cast<std::size_t>(first);
    if (got == buf.size() || t <= 0.0 || !still_linked()) {
      return finish(got, buf.size());
    }
    const unsigned ms = ms_until(deadline_s);
    if (ms == 0) {
      return finish(got, buf.size());
    }
    const int rest = sp_blocking_read(port_, buf.data() + got, buf.size() - got, ms);
    if (rest < 0) {
      return failure(got, sp_last_error_code());
    }
    return finish(got + static_cast<std::size_t>(rest), buf.size());
  }

  IoResult read_some(std::span<std::uint8_t> buf, std::size_t at_least,
                     double timeout_s) noexcept override {
    const std::size_t need = std::min(at_least, buf.size());
    if (need == buf.size()) {
      return read(buf, timeout_s);
    }
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    const double t = clamp_timeout(timeout_s);
    const double deadline_s = t > 0.0 ? serial_detail::monotonic_now_s() + t : 0.0;
    const int first = sp_nonblocking_read(port_, buf.data(), buf.size());
    if (first < 0) {
      return failure(0, sp_last_error_code());
    }
    auto got = static_cast<std::size_t>(first);
    if (got == 0 && need == 0 && !still_linked()) {
      return {IoStatus::link_lost, 0, EIO};  // a hung-up tty reads 0 at once
    }
    while (got < need) {
      if (t <= 0.0 || !still_linked()) {
        return finish(got, need);
      }
      const unsigned ms = ms_until(deadline_s);
      if (ms == 0) {
        return finish(got, need);
      }
      // Returns once anything has come, with all that has (up to the end).
      const int more = sp_blocking_read_next(port_, buf.data() + got, buf.size() - got, ms);
      if (more < 0) {
        return failure(got, sp_last_error_code());
      }
      if (more == 0) {
        return finish(got, need);  // the deadline, or a hang-up (finish tells)
      }
      got += static_cast<std::size_t>(more);
    }
    return {IoStatus::ok, got, 0};
  }

  IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    if (bytes.empty()) {
      return {IoStatus::ok, 0, 0};  // libserialport refuses a null buffer
    }
    const double t = clamp_timeout(timeout_s);
    const double deadline_s = t > 0.0 ? serial_detail::monotonic_now_s() + t : 0.0;
    const int first = sp_nonblocking_write(port_, bytes.data(), bytes.size());
    if (first < 0) {
      return failure(0, sp_last_error_code());
    }
    auto done = static_cast<std::size_t>(first);
    if (done == bytes.size() || t <= 0.0 || !still_linked()) {
      return finish(done, bytes.size());
    }
    const unsigned ms = ms_until(deadline_s);
    if (ms == 0) {
      return finish(done, bytes.size());
    }
    const int rest = sp_blocking_write(port_, bytes.data() + done, bytes.size() - done, ms);
    if (rest < 0) {
      return failure(done, sp_last_error_code());
    }
    return finish(done + static_cast<std::size_t>(rest), bytes.size());
  }

  IoResult drain() noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    if (sp_drain(port_) != SP_OK) {
      return failure(0, sp_last_error_code());
    }
    return {IoStatus::ok, 0, 0};
  }

  void flush_input() noexcept override {
    if (!lost_) {
      sp_flush(port_, SP_BUF_INPUT);
    }
  }

  [[nodiscard]] int input_waiting() noexcept override {
    if (lost_) {
      return -1;
    }
    const int n = sp_input_waiting(port_);
    if (n < 0) {
      lost_ = true;
      return -1;
    }
    return n;
  }

  [[nodiscard]] const std::string& name() const noexcept override { return name_; }
  [[nodiscard]] std::string_view backend() const noexcept override { return "libserialport"; }
  [[nodiscard]] const std::string& device_path() const noexcept override { return device_path_; }
  [[nodiscard]] int baud() const noexcept override { return baud_; }
  [[nodiscard]] bool link_lost() const noexcept override { return lost_; }

  /// Setup: open, 8N1 at the baud, lock, flush. Errors name `what`.
  Status configure(const std::string& what, bool is_pty);

 private:
  // Before waiting: a hung-up tty reads 0 at once and sp_blocking_read would
  // spin on it until the deadline; its failing ioctl tells.
  bool still_linked() noexcept {
    if (sp_input_waiting(port_) < 0) {
      lost_ = true;
    }
    return !lost_;
  }

  IoResult finish(std::size_t n, std::size_t wanted) noexcept {
    if (n >= wanted) {
      return {IoStatus::ok, n, 0};
    }
    // Short: the timeout passed, or the tty was hung up (reads return 0 and
    // the ioctl behind sp_input_waiting fails).
    if (lost_ || !still_linked()) {
      return {IoStatus::link_lost, n, EIO};
    }
    return {IoStatus::timeout, n, 0};
  }

  IoResult failure(std::size_t bytes, int e) noexcept {
    if (errno_means_link_lost(e)) {
      lost_ = true;
      return {IoStatus::link_lost, bytes, e};
    }
    return {IoStatus::error, bytes, e};
  }

  sp_port* port_;
  std::string name_;
  std::string device_path_;
  int baud_;
  bool open_ = false;
  bool lost_ = false;
};

Status LibSerialPort::configure(const std::string& what, bool is_pty) {
  if (sp_open(port_, SP_MODE_READ_WRITE) != SP_OK) {
    const int e = sp_last_error_code();
    if (is_pty && (e == ENOTTY || e == EINVAL)) {
      return Error{ErrorCode::io, "serial: libserialport cannot open the pseudo-terminal " + what +
                                      " (it has no modem lines); the posix-tty backend can"};
    }
    return serial_detail::open_error(what, e);
  }
  open_ = true;
  int fd = -1;
  if (sp_get_port_handle(port_, &fd) != SP_OK || fd < 0) {
    return Error{ErrorCode::io, "serial: no file descriptor for " + what};
  }
  if (fd >= FD_SETSIZE) {
    return Error{ErrorCode::io, "serial: the descriptor of " + what + " (" + std::to_string(fd) +
                                    ") is beyond the select() limit libserialport waits with (" +
                                    std::to_string(FD_SETSIZE) + "); use the posix-tty backend"};
  }
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);  // libserialport opens without O_CLOEXEC
  if (Status locked = serial_detail::lock_exclusive(fd, what); !locked) {
    return locked;
  }

  sp_port_config* config = nullptr;
  if (sp_new_config(&config) != SP_OK) {
    return Error{ErrorCode::io, "serial: out of memory configuring " + what};
  }
  const std::unique_ptr<sp_port_config, void (*)(sp_port_config*)> owner(config, sp_free_config);
  const bool built = sp_set_config_baudrate(config, baud_) == SP_OK &&
                     sp_set_config_bits(config, 8) == SP_OK &&
                     sp_set_config_parity(config, SP_PARITY_NONE) == SP_OK &&
                     sp_set_config_stopbits(config, 1) == SP_OK &&
                     sp_set_config_flowcontrol(config, SP_FLOWCONTROL_NONE) == SP_OK &&
                     sp_set_config_rts(config, SP_RTS_ON) == SP_OK &&
                     sp_set_config_dtr(config, SP_DTR_ON) == SP_OK;
  if (!built || sp_set_config(port_, config) != SP_OK) {
    const int e = sp_last_error_code();
    return Error{ErrorCode::io, "serial: cannot set " + std::to_string(baud_) + " 8N1 on " + what +
                                    ": " + (e != 0 ? std::strerror(e) : "rejected")};
  }
  int actual_baud = 0;
  if (sp_get_config(port_, config) == SP_OK &&
      sp_get_config_baudrate(config, &actual_baud) == SP_OK && actual_baud != baud_) {
    return Error{ErrorCode::io, "serial: " + what + " runs at " + std::to_string(actual_baud) +
                                    " baud after asking for " + std::to_string(baud_)};
  }
  sp_flush(port_, SP_BUF_BOTH);
  return {};
}

Result<std::unique_ptr<SerialPort>> open_with_libserialport(const std::string& name,
                                                            const std::string& device_path,
                                                            int baud, bool is_pty) {
  const std::string what = describe(name, device_path);
  sp_port* raw = nullptr;
  if (sp_get_port_by_name(device_path.c_str(), &raw) != SP_OK || raw == nullptr) {
    if (is_pty) {
      return Error{ErrorCode::io, "serial: libserialport cannot open the pseudo-terminal " + what +
                                      " (ptys have no /sys/class/tty entry); the posix-tty "
                                      "backend can"};
    }
    return Error{ErrorCode::not_found, "serial: " + what +
                                           " is not a serial port the kernel lists (no "
                                           "/sys/class/tty entry)"};
  }
  auto port = std::make_unique<LibSerialPort>(raw, name, device_path, baud);
  if (Status configured = port->configure(what, is_pty); !configured) {
    return configured.error();
  }
  return std::unique_ptr<SerialPort>(std::move(port));
}

struct ResolvedPort {
  std::string device_path;
  bool is_pty = false;
};

// The character device behind a path (through symlinks) or a USB identity.
Result<ResolvedPort> resolve(const std::string& port) {
  std::string path = port;
  if (is_usb_selector(port)) {
    auto selector = parse_usb_selector(port);
    if (!selector) {
      return selector.error();
    }
    auto ports = list_serial_ports();
    if (!ports) {
      return ports.error();
    }
    auto found = match_usb_port(*selector, *ports);
    if (!found) {
      return found.error();
    }
    path = found->name;
  }
  std::array<char, PATH_MAX> buffer{};
  if (::realpath(path.c_str(), buffer.data()) == nullptr) {
    const int e = errno;
    std::string what = describe(port, path);
    std::array<char, PATH_MAX> target{};
    const ssize_t n = ::readlink(path.c_str(), target.data(), target.size() - 1);
    if (n > 0) {
      what += " (a link to " + std::string(target.data(), static_cast<std::size_t>(n)) + ")";
    }
    return serial_detail::open_error(what, e);
  }
  const std::string resolved(buffer.data());
  struct stat st {};
  if (::stat(resolved.c_str(), &st) != 0) {
    return serial_detail::open_error(describe(port, resolved), errno);
  }
  if (!S_ISCHR(st.st_mode)) {
    return Error{ErrorCode::io, "serial: " + describe(port, resolved) +
                                    " is not a character device (serial ports are /dev/tty*)"};
  }
  const unsigned maj = major(st.st_rdev);
  return ResolvedPort{resolved, maj >= pty_slave_major_first && maj <= pty_slave_major_last};
}

}  // namespace

std::string_view to_string(SerialBackend backend) noexcept {
  switch (backend) {
    case SerialBackend::automatic:
      return "automatic";
    case SerialBackend::libserialport:
      return "libserialport";
    case SerialBackend::posix_tty:
      return "posix-tty";
  }
  return "automatic";
}

Result<SerialBackend> parse_serial_backend(std::string_view text) {
  for (const SerialBackend b :
       {SerialBackend::automatic, SerialBackend::libserialport, SerialBackend::posix_tty}) {
    if (text == to_string(b)) {
      return b;
    }
  }
  return Error{ErrorCode::parse, "serial: unknown backend '" + std::string(text) +
                                     "' (automatic, libserialport or posix-tty)"};
}

bool is_pty_slave(const std::string& path) noexcept {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISCHR(st.st_mode)) {
    return false;
  }
  const unsigned maj = major(st.st_rdev);
  return maj >= pty_slave_major_first && maj <= pty_slave_major_last;
}

Result<std::unique_ptr<SerialPort>> open_serial(const SerialOptions& options) {
  if (options.port.empty()) {
    return Error{ErrorCode::not_found,
                 "serial: no port given (a path such as /dev/ttyUSB0, or usb:VID:PID)"};
  }
  if (options.baud <= 0) {
    return Error{ErrorCode::out_of_range, "serial: baud " + std::to_string(options.baud) + " for " +
                                              options.port + " is not a positive rate"};
  }
  auto resolved = resolve(options.port);
  if (!resolved) {
    return resolved.error();
  }
  const std::string& device = resolved->device_path;
  switch (options.backend) {
    case SerialBackend::posix_tty:
      return serial_detail::open_posix_tty(options.port, device, options.baud, resolved->is_pty);
    case SerialBackend::libserialport:
      return open_with_libserialport(options.port, device, options.baud, resolved->is_pty);
    case SerialBackend::automatic:
      break;
  }
  auto port = open_with_libserialport(options.port, device, options.baud, resolved->is_pty);
  if (port || !resolved->is_pty) {
    return port;
  }
  return serial_detail::open_posix_tty(options.port, device, options.baud, true);
}

}  // namespace swingspin::drivers
