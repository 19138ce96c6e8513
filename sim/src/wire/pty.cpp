#include "swingspin/sim/wire/pty.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace swingspin::sim::wire {
namespace {

Error os_error(const char* call, const std::string& what) {
  const int e = errno;
  return Error{ErrorCode::io, std::string("pty: ") + call + " failed for " + what + ": " +
                                  std::strerror(e) + " (errno " + std::to_string(e) + ")"};
}

// Raw mode: 8 bits, no parity, no echo, no canonical input, no signals,
// no translation of CR or NL either way.
bool make_raw(int fd) noexcept {
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    return false;
  }
  cfmakeraw(&t);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  return tcsetattr(fd, TCSANOW, &t) == 0;
}

}  // namespace

Result<Pty> Pty::open(const std::string& link_path) {
  Pty pty;
  pty.master_fd_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (pty.master_fd_ < 0) {
    return os_error("posix_openpt", "/dev/ptmx");
  }
  if (grantpt(pty.master_fd_) != 0 || unlockpt(pty.master_fd_) != 0) {
    return os_error("grantpt/unlockpt", "/dev/ptmx");
  }
  char name[128] = {};
  if (ptsname_r(pty.master_fd_, name, sizeof name) != 0) {
    return os_error("ptsname_r", "/dev/ptmx");
  }
  pty.slave_path_ = name;
  pty.slave_keepalive_fd_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (pty.slave_keepalive_fd_ < 0) {
    return os_error("open", pty.slave_path_);
  }
  if (!make_raw(pty.slave_keepalive_fd_) || !make_raw(pty.master_fd_)) {
    return os_error("tcsetattr", pty.slave_path_);
  }
  if (!link_path.empty()) {
    // Re-point the link atomically: a new link beside it, then rename.
    const std::string tmp = link_path + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0) {
      return os_error("symlink", tmp);
    }
    if (std::rename(tmp.c_str(), link_path.c_str()) != 0) {
      return os_error("rename", link_path);
    }
    pty.link_path_ = link_path;
  }
  return pty;
}

Pty::Pty(Pty&& other) noexcept
    : master_fd_(std::exchange(other.master_fd_, -1)),
      slave_keepalive_fd_(std::exchange(other.slave_keepalive_fd_, -1)),
      slave_path_(std::move(other.slave_path_)),
      link_path_(std::move(other.link_path_)) {
  other.slave_path_.clear();
  other.link_path_.clear();
}

Pty& Pty::operator=(Pty&& other) noexcept {
  if (this != &other) {
    close();
    master_fd_ = std::exchange(other.master_fd_, -1);
    slave_keepalive_fd_ = std::exchange(other.slave_keepalive_fd_, -1);
    slave_path_ = std::move(other.slave_path_);
    link_path_ = std::move(other.link_path_);
    other.slave_path_.clear();
    other.link_path_.clear();
  }
  return *this;
}

Pty::~Pty() {
  close();
}

void Pty::flush_slave_input() const noexcept {
  if (slave_keepalive_fd_ >= 0) {
    ::tcflush(slave_keepalive_fd_, TCIFLUSH);
  }
}

void Pty::close() noexcept {
  if (!link_path_.empty()) {
    // Only remove the link if it still points at this pty (a newer pty may
    // have taken it over).
    char target[256] = {};
    const ssize_t n = ::readlink(link_path_.c_str(), target, sizeof target - 1);
    if (n > 0 && slave_path_ == std::string(target, static_cast<std::size_t>(n))) {
      ::unlink(link_path_.c_str());
    }
    link_path_.clear();
  }
  if (slave_keepalive_fd_ >= 0) {
    ::close(slave_keepalive_fd_);
    slave_keepalive_fd_ = -1;
  }
  if (master_fd_ >= 0) {
    ::close(master_fd_);
    master_fd_ = -1;
  }
}

}  // namespace swingspin::sim::wire
