// The posix-tty backend: termios(3) and poll(2) on the descriptor, for
// pseudo-terminals (and any other tty when asked for by name).
//
// The descriptor is non-blocking with VMIN = 1, VTIME = 0, so read(2)
// returns EAGAIN when no byte is there and 0 only at end of file, which on
// a tty means it was hung up (n_tty: a "polling" read with VMIN = 0 would
// return 0 for "nothing yet" and hide the hang-up). A pty slave whose master
// closed reads EIO and then 0, and polls POLLHUP: both are link_lost.
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <ctime>
#include <utility>

#include "posix_tty.hpp"

namespace swingspin::drivers::serial_detail {
namespace {

struct BaudConstant {
  int baud;
  speed_t constant;
};

constexpr std::array<BaudConstant, 31> baud_constants{{
    {50, B50},
    {75, B75},
    {110, B110},
    {134, B134},
    {150, B150},
    {200, B200},
    {300, B300},
    {600, B600},
    {1200, B1200},
    {1800, B1800},
    {2400, B2400},
    {4800, B4800},
    {9600, B9600},
    {19200, B19200},
    {38400, B38400},
    {57600, B57600},
    {115200, B115200},
    {230400, B230400},
    {460800, B460800},
    {500000, B500000},
    {576000, B576000},
    {921600, B921600},
    {1000000, B1000000},
    {1152000, B1152000},
    {1500000, B1500000},
    {2000000, B2000000},
    {2500000, B2500000},
    {3000000, B3000000},
    {3500000, B3500000},
    {4000000, B4000000},
    {0, B0},
}};

bool baud_constant(int baud, speed_t& out) noexcept {
  for (const BaudConstant& b : baud_constants) {
    if (b.baud == baud && baud > 0) {
      out = b.constant;
      return true;
    }
  }
  return false;
}

timespec to_timespec(double s) noexcept {
  timespec ts{};
  const double whole = std::floor(s);
  ts.tv_sec = static_cast<time_t>(whole);
  ts.tv_nsec = static_cast<long>((s - whole) * 1e9);
  if (ts.tv_nsec >= 1000000000L) {
    ts.tv_nsec = 999999999L;
  }
  return ts;
}

class PosixTty final : public SerialPort {
 public:
  PosixTty(int fd, std::string name, std::string device_path, int baud)
      : fd_(fd), name_(std::move(name)), device_path_(std::move(device_path)), baud_(baud) {}
  PosixTty(const PosixTty&) = delete;
  PosixTty& operator=(const PosixTty&) = delete;
  PosixTty(PosixTty&&) = delete;
  PosixTty& operator=(PosixTty&&) = delete;
  ~PosixTty() override { ::close(fd_); }

  IoResult read(std::span<std::uint8_t> buf, double timeout_s) noexcept override {
    return read_some(buf, buf.size(), timeout_s);
  }

  IoResult read_some(std::span<std::uint8_t> buf, std::size_t at_least,
                     double timeout_s) noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    const std::size_t need = std::min(at_least, buf.size());
    const double deadline_s = monotonic_now_s() + clamp_timeout(timeout_s);
    std::size_t got = 0;
    while (got < buf.size()) {
      // Each read(2) takes all that has arrived, up to the buffer's end; a
      // short one means nothing more was there.
      const ssize_t n = ::read(fd_, buf.data() + got, buf.size() - got);
      if (n > 0) {
        got += static_cast<std::size_t>(n);
        if (got >= need) {
          break;
        }
        continue;
      }
      if (n == 0) {
        return lose(got, EIO);  // end of file on a tty: hung up
      }
      const int e = errno;
      if (e == EINTR) {
        continue;
      }
      if (e != EAGAIN) {
        return failure(got, e);
      }
      if (got >= need) {
        break;  // at_least 0: nothing had arrived
      }
      const IoStatus waited = wait(POLLIN, deadline_s);
      if (waited != IoStatus::ok) {
        return {waited, got, waited == IoStatus::error ? errno : 0};
      }
    }
    return {IoStatus::ok, got, 0};
  }

  IoResult write(std::span<const std::uint8_t> bytes, double timeout_s) noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    const double deadline_s = monotonic_now_s() + clamp_timeout(timeout_s);
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      const int e = n < 0 ? errno : EAGAIN;
      if (e == EINTR) {
        continue;
      }
      if (e != EAGAIN) {
        return failure(done, e);
      }
      const IoStatus waited = wait(POLLOUT, deadline_s);
      if (waited != IoStatus::ok) {
        return {waited, done, waited == IoStatus::error ? errno : 0};
      }
    }
    return {IoStatus::ok, done, 0};
  }

  IoResult drain() noexcept override {
    if (lost_) {
      return {IoStatus::link_lost, 0, EIO};
    }
    while (::tcdrain(fd_) != 0) {
      const int e = errno;
      if (e != EINTR) {
        return failure(0, e);
      }
    }
    return {IoStatus::ok, 0, 0};
  }

  void flush_input() noexcept override {
    if (!lost_) {
      ::tcflush(fd_, TCIFLUSH);
    }
  }

  [[nodiscard]] int input_waiting() noexcept override {
    if (lost_) {
      return -1;
    }
    int n = 0;
    if (::ioctl(fd_, FIONREAD, &n) != 0) {
      lost_ = true;  // a hung-up tty fails every ioctl with EIO
      return -1;
    }
    return n;
  }

  [[nodiscard]] const std::string& name() const noexcept override { return name_; }
  [[nodiscard]] std::string_view backend() const noexcept override { return "posix-tty"; }
  [[nodiscard]] const std::string& device_path() const noexcept override { return device_path_; }
  [[nodiscard]] int baud() const noexcept override { return baud_; }
  [[nodiscard]] bool link_lost() const noexcept override { return lost_; }

 private:
  IoResult lose(std::size_t bytes, int e) noexcept {
    lost_ = true;
    return {IoStatus::link_lost, bytes, e};
  }

  IoResult failure(std::size_t bytes, int e) noexcept {
    if (errno_means_link_lost(e)) {
      return lose(bytes, e);
    }
    return {IoStatus::error, bytes, e};
  }

  // Waits for `events` until the deadline: ok when the descriptor is ready
  // (or hung up: the next read/write reports that), timeout, or error with
  // errno set.
  IoStatus wait(short events, double deadline_s) noexcept {
    while (true) {
      const double left_s = deadline_s - monotonic_now_s();
      if (left_s <= 0.0) {
        return IoStatus::timeout;
      }
      pollfd p{fd_, events, 0};
      const timespec ts = to_timespec(left_s);
      const int rc = ::ppoll(&p, 1, &ts, nullptr);
      if (rc > 0) {
        if ((p.revents & POLLNVAL) != 0) {
          errno = EBADF;
          return IoStatus::error;
        }
        if ((p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & events) == 0) {
          lost_ = true;
          return IoStatus::link_lost;
        }
        return IoStatus::ok;
      }
      if (rc == 0) {
        return IoStatus::timeout;
      }
      if (errno != EINTR) {
        return IoStatus::error;
      }
    }
  }

  int fd_;
  std::string name_;
  std::string device_path_;
  int baud_;
  bool lost_ = false;
};

}  // namespace

std::string describe(const std::string& name, const std::string& device_path) {
  return name == device_path ? name : name + " (" + device_path + ")";
}

Error open_error(const std::string& what, int error_number) {
  std::string message = "serial: cannot open " + what + ": " + std::strerror(error_number);
  ErrorCode code = ErrorCode::io;
  switch (error_number) {
    case ENOENT:
    case ENODEV:
    case ENXIO:
      code = ErrorCode::not_found;
      message += " (is the device plugged in? `swingspin devices` lists the serial ports)";
      break;
    case EACCES:
    case EPERM:
      message += " (add yourself to the dialout group; see README)";
      break;
    case EBUSY:
      message += " (another program has it open)";
      break;
    default:
      break;
  }
  return Error{code, message};
}

Status lock_exclusive(int fd, const std::string& what) {
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    if (e == EINTR) {
      continue;
    }
    if (e == EWOULDBLOCK) {
      return Error{ErrorCode::io,
                   "serial: " + what + " is in use by another process (it holds the port's lock)"};
    }
    return Error{ErrorCode::io, "serial: cannot lock " + what + ": " + std::strerror(e)};
  }
  return {};
}

double monotonic_now_s() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

Result<std::unique_ptr<SerialPort>> open_posix_tty(const std::string& name,
                                                   const std::string& device_path, int baud,
                                                   bool is_pty) {
  const std::string what = describe(name, device_path);
  speed_t speed = B0;
  const bool have_speed = baud_constant(baud, speed);
  if (!have_speed && !is_pty) {
    return Error{ErrorCode::unsupported,
                 "serial: baud " + std::to_string(baud) + " for " + what +
                     " has no termios constant (the posix-tty backend takes 50 ... 4000000 in "
                     "the standard steps); use the libserialport backend for custom rates"};
  }
  const int fd = ::open(device_path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    return open_error(what, errno);
  }
  auto port = std::make_unique<PosixTty>(fd, name, device_path, baud);
  if (::isatty(fd) == 0) {
    return Error{ErrorCode::io, "serial: " + what + " is not a terminal device"};
  }
  if (Status locked = lock_exclusive(fd, what); !locked) {
    return locked.error();
  }
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    return Error{ErrorCode::io,
                 "serial: cannot read the settings of " + what + ": " + std::strerror(errno)};
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | HUPCL);
  t.c_cflag |= static_cast<tcflag_t>(CS8 | CLOCAL | CREAD);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (have_speed && (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0)) {
    return Error{ErrorCode::io, "serial: cannot set baud " + std::to_string(baud) + " on " + what +
                                    ": " + std::strerror(errno)};
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    return Error{ErrorCode::io, "serial: cannot set " + std::to_string(baud) + " 8N1 on " + what +
                                    ": " + std::strerror(errno)};
  }
  // DTR and RTS asserted as libserialport leaves them; a pty has no modem
  // lines (ENOTTY), which is not an error.
  int lines = TIOCM_DTR | TIOCM_RTS;
  if (::ioctl(fd, TIOCMBIS, &lines) != 0 && errno != ENOTTY && errno != EINVAL) {
    return Error{ErrorCode::io,
                 "serial: cannot assert DTR and RTS on " + what + ": " + std::strerror(errno)};
  }
  ::tcflush(fd, TCIOFLUSH);
  return std::unique_ptr<SerialPort>(std::move(port));
}

}  // namespace swingspin::drivers::serial_detail
