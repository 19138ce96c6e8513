// Pty: a pseudo-terminal pair for a simulated device. The simulator keeps
// the master side; a driver opens the slave path (or the stable link to it)
// exactly as it would open /dev/ttyUSB0.
//
// A stable link (e.g. /tmp/swingspin-sim/maestro -> /dev/pts/7) lets a
// simulated unplug and replug behave like a udev symlink: the old pty is
// closed (the driver's reads see the link lost), a new one is made later
// and the link re-pointed to it, so the driver reconnects by the same name.
//
// Threading: not shared; one owner. Setup-time (opens, allocates).
#pragma once

#include <string>

#include "swingspin/core/result.hpp"

namespace swingspin::sim::wire {

class Pty {
 public:
  /// A new pair in raw mode (no echo, no line discipline, no CR/LF
  /// translation), the master non-blocking. `link_path`, when not empty,
  /// is (re)made a symbolic link to the slave. Errors name the system call
  /// and errno.
  static Result<Pty> open(const std::string& link_path = {});

  Pty() = default;
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  Pty(Pty&& other) noexcept;
  Pty& operator=(Pty&& other) noexcept;
  ~Pty();

  /// Closes the master (the slave's reader sees a hang-up) and removes the
  /// link. Idempotent.
  void close() noexcept;

  /// Drops what the master wrote that no reader of the slave has taken
  /// (a serial line's receive buffer emptied when a new host opens it).
  void flush_slave_input() const noexcept;

  [[nodiscard]] bool is_open() const noexcept { return master_fd_ >= 0; }
  [[nodiscard]] int master_fd() const noexcept { return master_fd_; }
  /// The slave device, e.g. /dev/pts/7.
  [[nodiscard]] const std::string& slave_path() const noexcept { return slave_path_; }
  /// The stable link, or the slave path when there is none.
  [[nodiscard]] const std::string& path() const noexcept {
    return link_path_.empty() ? slave_path_ : link_path_;
  }

 private:
  int master_fd_ = -1;
  /// Held open so the pty does not see a hang-up before the driver opens
  /// the slave (the master reads EIO while no slave is open).
  int slave_keepalive_fd_ = -1;
  std::string slave_path_;
  std::string link_path_;
};

}  // namespace swingspin::sim::wire
