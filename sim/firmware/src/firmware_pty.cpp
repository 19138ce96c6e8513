// FirmwarePtyServer and run_firmware_sim (firmware_pty.hpp).
#include "swingspin/sim/firmware/firmware_pty.hpp"

#include <sys/inotify.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ostream>
#include <thread>

namespace swingspin::sim {
namespace {

double wall_now_s() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The most board time one step runs (s).
constexpr double kMaxStepS = 0.005;

Error io_error(const char* call, const std::string& path) {
  const int e = errno;
  return Error{ErrorCode::io, std::string("firmware pty: ") + call + " on " + path +
                                  " failed: " + std::strerror(e)};
}

}  // namespace

Result<std::unique_ptr<FirmwarePtyServer>> FirmwarePtyServer::open(
    const RigDescription& rig, const FirmwareRigConfig& config, const FirmwarePtyOptions& options) {
  if (!(options.pace > 0.0 && options.pace <= 100.0)) {
    return Error{ErrorCode::out_of_range,
                 "firmware pty: pace " + std::to_string(options.pace) + " is not in (0, 100]"};
  }
  if (!(options.report_period_s > 0.0 && std::isfinite(options.report_period_s))) {
    return Error{ErrorCode::out_of_range, "firmware pty: report_period_s must be positive"};
  }
  std::unique_ptr<FirmwarePtyServer> s(new FirmwarePtyServer());
  auto r = FirmwareRig::create(rig, config);
  if (!r) {
    return r.error();
  }
  s->rig_ = std::move(r).value();
  auto pty = wire::Pty::open(options.link_path);
  if (!pty) {
    return pty.error();
  }
  s->pty_ = std::move(pty).value();
  s->options_ = options;
  // Opens and closes of the slave by hosts (the pty keeps its own keepalive
  // open from before the watch, so that one is not counted).
  s->inotify_fd_ = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (s->inotify_fd_ < 0 || inotify_add_watch(s->inotify_fd_, s->pty_.slave_path().c_str(),
                                              IN_OPEN | IN_CLOSE_WRITE | IN_CLOSE_NOWRITE) < 0) {
    return io_error("inotify", s->pty_.slave_path());
  }
  return s;
}

FirmwarePtyServer::~FirmwarePtyServer() {
  if (inotify_fd_ >= 0) {
    ::close(inotify_fd_);
  }
}

bool FirmwarePtyServer::watch_opens() {
  alignas(inotify_event) std::array<char, 4096> buf{};
  bool reset = false;
  for (;;) {
    const ssize_t n = ::read(inotify_fd_, buf.data(), buf.size());
    if (n <= 0) {
      return reset;  // EAGAIN: no more events
    }
    for (ssize_t at = 0; at < n;) {
      inotify_event e{};
      std::memcpy(&e, buf.data() + at, sizeof e);
      at += static_cast<ssize_t>(sizeof(inotify_event) + e.len);
      if ((e.mask & IN_OPEN) != 0U) {
        if (hosts_ == 0 && options_.reset_on_open) {
          // The DTR edge: the board resets, and what it had sent for
          // nobody is gone (flushed from the pty too).
          pty_.flush_slave_input();
          out_.clear();
          rig_->board().external_reset(options_.bootloader);
          ++stats_.resets_on_open;
          reset = true;
        }
        ++hosts_;
      }
      if ((e.mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE)) != 0U) {
        hosts_ = std::max(0, hosts_ - 1);
      }
    }
  }
}

Status FirmwarePtyServer::step(double t_s) {
  std::array<std::uint8_t, 512> buf{};
  watch_opens();
  std::vector<std::uint8_t> in;
  for (;;) {
    const ssize_t n = ::read(pty_.master_fd(), buf.data(), buf.size());
    if (n > 0) {
      in.insert(in.end(), buf.begin(), buf.begin() + n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EIO && errno != EINTR) {
      return io_error("read", pty_.slave_path());
    }
    break;  // nothing more now (EIO: no reader has the slave open)
  }
  // A host that opened the port and wrote at once: its bytes follow the
  // reset its open caused (they are the bootloader's).
  watch_opens();
  if (!in.empty()) {
    rig_->board().uart_write(in);
    stats_.bytes_to_firmware += in.size();
  }
  if (!rig_->run_until(t_s)) {
    return Error{ErrorCode::device, "firmware pty: " + rig_->board().stop_reason()};
  }
  AvrBoard& board = rig_->board();
  while (board.uart_available() > 0) {
    const std::size_t n = board.uart_read(buf);
    stats_.bytes_from_firmware += n;
    if (hosts_ == 0 && options_.reset_on_open) {
      stats_.bytes_no_host += n;  // nobody has the port open: not kept
      continue;
    }
    out_.insert(out_.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  while (!out_.empty()) {
    const ssize_t n = ::write(pty_.master_fd(), out_.data(), out_.size());
    if (n > 0) {
      out_.erase(out_.begin(), out_.begin() + n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return io_error("write", pty_.slave_path());
    }
    break;
  }
  // Keep at most a frame's worth of backlog: a reader that stopped reading
  // loses the oldest output, as a USB bridge would.
  constexpr std::size_t kMaxBacklog = 4096;
  if (out_.size() > kMaxBacklog) {
    stats_.bytes_dropped += out_.size() - kMaxBacklog;
    out_.erase(out_.begin(), out_.end() - static_cast<std::ptrdiff_t>(kMaxBacklog));
  }
  stats_.board_time_s = rig_->time_s();
  return {};
}

Status FirmwarePtyServer::run(const std::atomic<bool>& stop, std::optional<double> duration_s,
                              const std::function<void(const FirmwarePtyStats&)>& report) {
  const double wall0 = wall_now_s();
  const double board0 = rig_->time_s();
  double slipped_s = 0.0;  // board time given up to stalls of this process
  double next_report = wall0 + options_.report_period_s;
  while (!stop.load(std::memory_order_relaxed)) {
    const double wall = wall_now_s();
    double target = board0 + (wall - wall0) * options_.pace - slipped_s;
    // Never jump: after a stall (the machine busy elsewhere) the board
    // slips behind the wall clock instead of running the missed time in
    // one step, which would deliver the host's bytes all at once and then
    // starve the firmware of them (tripping its failsafe for nothing).
    const double now = rig_->time_s();
    if (target - now > kMaxStepS) {
      slipped_s += target - now - kMaxStepS;
      target = now + kMaxStepS;
    }
    if (duration_s && target > board0 + *duration_s) {
      target = board0 + *duration_s;
    }
    if (Status st = step(target); !st) {
      return st;
    }
    stats_.wall_time_s = wall_now_s() - wall0;
    stats_.slipped_s = slipped_s / options_.pace;
    const double behind = board0 + stats_.wall_time_s * options_.pace - slipped_s - rig_->time_s();
    stats_.max_lag_s = std::max(stats_.max_lag_s, behind / options_.pace);
    if (report && wall >= next_report) {
      report(stats_);
      next_report += options_.report_period_s;
    }
    if (duration_s && rig_->time_s() >= board0 + *duration_s) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return {};
}

int run_firmware_sim(const RigDescription& rig, const FirmwareRigConfig& config,
                     const FirmwarePtyOptions& options, const std::atomic<bool>& stop,
                     std::ostream& out, std::ostream& err) {
  auto server = FirmwarePtyServer::open(rig, config, options);
  if (!server) {
    err << "swingspin sim --firmware: " << server.error().message << "\n";
    return 1;
  }
  FirmwarePtyServer& s = **server;
  out << "firmware bridge (" << to_string(config.mcu) << ", " << config.elf_path << ") on "
      << s.path() << "\n"
      << "  drive it with: swingspin drive --port " << s.path() << " (Ctrl-C stops)\n"
      << std::flush;
  double last_board = s.rig().time_s();
  double last_wall = 0.0;
  const Status st = s.run(stop, std::nullopt, [&](const FirmwarePtyStats& stats) {
    const JointAngles a = s.rig().sim().model().joint_angles_rad();
    const double dw = stats.wall_time_s - last_wall;
    const double pace = dw > 0.0 ? (stats.board_time_s - last_board) / dw : 0.0;
    last_board = stats.board_time_s;
    last_wall = stats.wall_time_s;
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    out << "  t=" << stats.board_time_s << " s  pace " << pace << "  in " << stats.bytes_to_firmware
        << " B  out " << stats.bytes_from_firmware << " B  joints(deg) " << a[0] * kDeg << " "
        << a[1] * kDeg << " " << a[2] * kDeg << "\n"
        << std::flush;
  });
  if (!st) {
    err << "swingspin sim --firmware: " << st.error().message << "\n";
    return 1;
  }
  return 0;
}

}  // namespace swingspin::sim
