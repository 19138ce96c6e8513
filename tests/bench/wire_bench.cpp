// Round trips over a pseudo-terminal: what the drivers add to the bare pty.
//
// Each benchmark times one driver call that waits for its device's reply (a
// servo command with its confirmation, a position read, a sensor poll)
// beside the bare pty round trip of exactly the same bytes, measured in the
// same run: the floor. docs/PERFORMANCE.md ("Drivers over a pty") has the
// figures and the goal (the drivers add under 50% to the floor).
//
// How the bytes are made real and the far end made equal for both sides:
//  1. A WireServer serves the simulated device (sim/wire: written from the
//     manuals, independently of the drivers) on its own pty, at real time
//     and the device's real baud.
//  2. The driver opens a second pty, whose far end is a Responder thread of
//     this file. While the driver opens and probes, and during one recorded
//     call of the benchmarked operation, the Responder forwards bytes both
//     ways between the driver and the simulated device, and records that
//     call's exchanges (the request bytes, then the reply bytes).
//  3. The WireServer is stopped, and the Responder replays the recording:
//     it reads each request, checks it byte for byte against the recorded
//     one, and writes the recorded reply at once. The driver runs its real
//     code (encode, transport, deadlines, decode, checks) against a far end
//     that answers in no time.
//  4. The floor: a second Responder replays the same recording to a client
//     of plain POSIX calls (write the request, blocking read(2) until the
//     reply is in), the least any program can do for the same exchange.
// So the difference between the two is the driver and its transport alone.
// A request that differs from the recording is not answered (the driver
// times out) and the benchmark stops with an error.
//
// The driver runs through both transports: posix_tty (what a user of
// `swingspin sim` gets, since libserialport 0.1.1 cannot open a pty) and
// libserialport (what real ports use), the latter through the test-only pty
// interposer (tests/support), which is why this program is its own binary
// (swingspin_wire_bench), never installed.
//
// Times are wall time per call (UseManualTime, a steady_clock read either
// side), since a round trip is mostly waiting for the other thread.
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "support/pty_interposer.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/dynamixel.hpp"
#include "swingspin/drivers/maestro.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sim/sim_rig.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#include "swingspin/sim/wire/pty.hpp"
#include "swingspin/sim/wire/wire_server.hpp"

namespace swingspin::bench {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// One request and what came back for it (empty: nothing does).
struct Exchange {
  Bytes request;
  Bytes reply;
};

std::string errno_text(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

/// Raw mode on a tty descriptor: no echo, no line discipline, VMIN 1.
bool make_raw(int fd) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    return false;
  }
  ::cfmakeraw(&t);
  return ::tcsetattr(fd, TCSANOW, &t) == 0;
}

/// Writes every byte to a descriptor that may be non-blocking.
bool write_all(int fd, const std::uint8_t* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, 100);
      continue;
    }
    return false;
  }
  return true;
}

/// The far end of a pty the driver opens: first a recording proxy to the
/// simulated device's own pty, then a replay of the recording.
class Responder {
 public:
  /// `upstream`: the simulated device's pty to forward to (proxy mode
  /// until replay()); empty: replay only (call replay() before traffic).
  static Result<std::unique_ptr<Responder>> create(const std::string& upstream = {}) {
    Result<sim::wire::Pty> pty = sim::wire::Pty::open();
    if (!pty) {
      return pty.error();
    }
    int fd = -1;
    if (!upstream.empty()) {
      fd = ::open(upstream.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
      if (fd < 0 || !make_raw(fd)) {
        const Error e{ErrorCode::io, errno_text("cannot open " + upstream)};
        if (fd >= 0) {
          ::close(fd);
        }
        return e;
      }
    }
    return std::unique_ptr<Responder>(new Responder(std::move(*pty), fd));
  }

  Responder(const Responder&) = delete;
  Responder& operator=(const Responder&) = delete;
  Responder(Responder&&) = delete;
  Responder& operator=(Responder&&) = delete;
  ~Responder() {
    stop_.store(true);
    thread_.join();
    if (upstream_fd_ >= 0) {
      ::close(upstream_fd_);
    }
  }

  /// The path the driver (or the floor's client) opens.
  [[nodiscard]] const std::string& path() const { return pty_.slave_path(); }

  /// Proxy mode: records every exchange from now until stop_recording().
  void start_recording() {
    const std::lock_guard lock(mutex_);
    recorded_.clear();
    current_ = {};
    recording_ = true;
  }
  /// Call only once the recorded call has returned (its reply is in).
  std::vector<Exchange> stop_recording() {
    const std::lock_guard lock(mutex_);
    if (!current_.request.empty() || !current_.reply.empty()) {
      recorded_.push_back(std::move(current_));
    }
    recording_ = false;
    return std::move(recorded_);
  }

  /// From now on answer each request of `script` (cycled through in
  /// order) with its reply, and forward nothing. Call while no traffic is
  /// in flight.
  void replay(std::vector<Exchange> script) {
    const std::lock_guard lock(mutex_);
    script_ = std::move(script);
    next_ = 0;
    pending_size_ = 0;
    replaying_.store(true, std::memory_order_release);
  }

  /// Requests that differed from the recording (each left unanswered).
  [[nodiscard]] int mismatches() const { return mismatches_.load(); }

 private:
  Responder(sim::wire::Pty pty, int upstream_fd)
      : pty_(std::move(pty)), upstream_fd_(upstream_fd), thread_([this] { run(); }) {}

  void run() {
    std::array<std::uint8_t, 4096> buf{};
    while (!stop_.load(std::memory_order_relaxed)) {
      const bool replaying = replaying_.load(std::memory_order_acquire);
      std::array<pollfd, 2> fds{pollfd{pty_.master_fd(), POLLIN, 0},
                                pollfd{upstream_fd_, POLLIN, 0}};
      const nfds_t count = (!replaying && upstream_fd_ >= 0) ? 2 : 1;
      if (::poll(fds.data(), count, 50) <= 0) {
        continue;
      }
      if ((fds[0].revents & POLLIN) != 0) {
        const ssize_t n = ::read(pty_.master_fd(), buf.data(), buf.size());
        if (n > 0) {
          from_host(buf.data(), static_cast<std::size_t>(n));
        }
      }
      if (count == 2 && (fds[1].revents & POLLIN) != 0) {
        const ssize_t n = ::read(upstream_fd_, buf.data(), buf.size());
        if (n > 0) {
          from_device(buf.data(), static_cast<std::size_t>(n));
        }
      }
    }
  }

  void from_host(const std::uint8_t* data, std::size_t size) {
    if (replaying_.load(std::memory_order_acquire)) {
      answer(data, size);
      return;
    }
    {
      const std::lock_guard lock(mutex_);
      if (recording_) {
        if (!current_.reply.empty()) {
          recorded_.push_back(std::move(current_));
          current_ = {};
        }
        current_.request.insert(current_.request.end(), data, data + size);
      }
    }
    write_all(upstream_fd_, data, size);
  }

  void from_device(const std::uint8_t* data, std::size_t size) {
    {
      const std::lock_guard lock(mutex_);
      if (recording_) {
        current_.reply.insert(current_.reply.end(), data, data + size);
      }
    }
    write_all(pty_.master_fd(), data, size);
  }

  /// Replay: no lock and no allocation on this path (the script is fixed
  /// while replaying).
  void answer(const std::uint8_t* data, std::size_t size) {
    if (script_.empty() || pending_size_ + size > pending_.size()) {
      mismatches_.fetch_add(1);
      pending_size_ = 0;
      return;
    }
    std::memcpy(pending_.data() + pending_size_, data, size);
    pending_size_ += size;
    for (;;) {
      const Exchange& e = script_[next_];
      if (pending_size_ < e.request.size()) {
        return;
      }
      if (std::memcmp(pending_.data(), e.request.data(), e.request.size()) != 0) {
        mismatches_.fetch_add(1);
        pending_size_ = 0;
        return;
      }
      pending_size_ -= e.request.size();
      std::memmove(pending_.data(), pending_.data() + e.request.size(), pending_size_);
      write_all(pty_.master_fd(), e.reply.data(), e.reply.size());
      next_ = (next_ + 1) % script_.size();
    }
  }

  sim::wire::Pty pty_;
  int upstream_fd_ = -1;
  std::mutex mutex_;  ///< the recording, and the switch to replay
  bool recording_ = false;
  std::vector<Exchange> recorded_;
  Exchange current_;
  std::atomic<bool> replaying_{false};
  std::vector<Exchange> script_;
  std::size_t next_ = 0;
  std::array<std::uint8_t, 4096> pending_{};
  std::size_t pending_size_ = 0;
  std::atomic<int> mismatches_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;  ///< last: started once the rest is built
};

/// The floor's client: the pty slave with plain POSIX calls.
class RawPort {
 public:
  explicit RawPort(const std::string& path)
      : fd_(::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC)) {
    if (fd_ >= 0 && !make_raw(fd_)) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  RawPort(const RawPort&) = delete;
  RawPort& operator=(const RawPort&) = delete;
  RawPort(RawPort&&) = delete;
  RawPort& operator=(RawPort&&) = delete;
  ~RawPort() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  /// One pass of the script: each request written, its reply read in full
  /// (blocking reads) into `in`. False on an I/O error or a reply other
  /// than the recorded one.
  bool run(const std::vector<Exchange>& script, std::vector<std::uint8_t>& in) const {
    for (const Exchange& e : script) {
      if (!write_all(fd_, e.request.data(), e.request.size())) {
        return false;
      }
      std::size_t got = 0;
      while (got < e.reply.size()) {
        const ssize_t n = ::read(fd_, in.data() + got, e.reply.size() - got);
        if (n <= 0) {
          return false;
        }
        got += static_cast<std::size_t>(n);
      }
      if (std::memcmp(in.data(), e.reply.data(), e.reply.size()) != 0) {
        return false;
      }
    }
    return true;
  }

 private:
  int fd_ = -1;
};

// The cases ------------------------------------------------------------------

enum class Op : std::uint8_t {
  maestro_command,      ///< write_targets: Set Multiple Targets + Get Errors (checked every write)
  maestro_positions,    ///< read_positions: Get Position of three channels
  dynamixel_command,    ///< write_targets: Sync Write + Sync Read of Hardware Error Status
  dynamixel_positions,  ///< read_positions: Sync Read of Present Position, three ids
  bno055_poll,          ///< poll_once: QUA..SYS_ERR, 27 bytes
};

/// A driver on the second pty, recorded and switched to replay, with the
/// one call to time.
struct DriverCase {
  std::unique_ptr<sim::wire::WireServer> server;
  std::unique_ptr<Responder> responder;
  std::unique_ptr<drivers::MaestroBus> maestro;
  std::unique_ptr<drivers::DynamixelBus> dynamixel;
  drivers::SystemClock clock;
  std::unique_ptr<drivers::Bno055Sensor> bno055;
  std::function<bool()> call;
  std::vector<Exchange> script;
  std::string error;  ///< set when the case could not be made
};

std::string source_path(const std::string& rel) {
  return std::string(SWINGSPIN_SOURCE_DIR) + "/" + rel;
}

/// The hold (and target) of every servo: the joint's zero, inside its range.
ServoBus::Units zero_units(const RigDescription& rig) {
  ServoBus::Units u{};
  for (std::size_t i = 0; i < 3; ++i) {
    const ServoMapping& s = rig.joints[i].servo;
    u[i] = std::fmin(std::fmax(s.to_units(0.0), s.min_units), s.max_units);
  }
  return u;
}

Result<std::unique_ptr<drivers::ByteStream>> open_port(const std::string& path,
                                                       drivers::SerialBackend backend, int baud) {
  drivers::SerialOptions o;
  o.port = path;
  o.baud = baud;
  o.backend = backend;
  Result<std::unique_ptr<drivers::SerialPort>> p = drivers::open_serial(o);
  if (!p) {
    return p.error();
  }
  return std::unique_ptr<drivers::ByteStream>(std::move(*p));
}

/// Opens the driver of `op` through `backend` against the simulated device
/// (proxied), records one call, and switches to replay.
std::unique_ptr<DriverCase> make_case(Op op, drivers::SerialBackend backend) {
  auto c = std::make_unique<DriverCase>();
  const bool dynamixel = op == Op::dynamixel_command || op == Op::dynamixel_positions;
  Result<RigDescription> rig = rigfile::load_rig_file(
      source_path(dynamixel ? "rigs/gimbal_yxy_dynamixel.toml" : "rigs/gimbal_yxy_maestro.toml"));
  if (!rig) {
    c->error = rig.error().message;
    return c;
  }
  auto sim_rig = sim::SimRig::create(*rig);
  if (!sim_rig) {
    c->error = sim_rig.error().message;
    return c;
  }
  auto server = sim::wire::WireServer::create(std::move(*sim_rig));
  if (!server) {
    c->error = server.error().message;
    return c;
  }
  c->server = std::move(*server);
  std::unique_ptr<sim::wire::WireDevice> device;
  int baud = 115200;
  bool mini_maestro = false;
  if (op == Op::bno055_poll) {
    sim::wire::Bno055DeviceConfig config;
    device = std::make_unique<sim::wire::Bno055Device>(c->server->rig().imu(), config);
  } else if (dynamixel) {
    sim::wire::DynamixelDeviceConfig config;
    auto d = sim::wire::DynamixelDevice::create(c->server->rig().bus(), config);
    if (!d) {
      c->error = d.error().message;
      return c;
    }
    baud = sim::wire::dynamixel_baud(config.baud_index).value_or(57600);
    device = std::move(*d);
  } else {
    sim::wire::MaestroDeviceConfig config = sim::wire::maestro_config_for(*rig);
    baud = config.baud;
    mini_maestro = config.channel_count > 6;
    auto d = sim::wire::MaestroDevice::create(c->server->rig().bus(), config);
    if (!d) {
      c->error = d.error().message;
      return c;
    }
    device = std::move(*d);
  }
  auto id = c->server->add_device(std::move(device));
  if (!id) {
    c->error = id.error().message;
    return c;
  }
  if (Status ok = c->server->start(); !ok) {
    c->error = ok.error().message;
    return c;
  }
  auto responder = Responder::create(c->server->slave_path(*id));
  if (!responder) {
    c->error = responder.error().message;
    return c;
  }
  c->responder = std::move(*responder);
  auto stream = open_port(c->responder->path(), backend, baud);
  if (!stream) {
    c->error = stream.error().message;
    return c;
  }
  if (backend == drivers::SerialBackend::libserialport &&
      test::pty_interposer_emulated_calls() == 0) {
    c->error = "libserialport opened a pty without the interposer: it is not linked in";
    return c;
  }
  const ServoBus::Units hold = zero_units(*rig);
  switch (op) {
    case Op::maestro_command:
    case Op::maestro_positions: {
      drivers::MaestroOptions mo;
      mo.baud = baud;
      mo.mini_maestro = mini_maestro;
      mo.health_check_every = 1;
      auto bus = drivers::MaestroBus::open(*rig, std::move(*stream), {}, mo);
      if (!bus) {
        c->error = bus.error().message;
        return c;
      }
      c->maestro = std::move(*bus);
      // Pulses on: Get Position has a place to report only then.
      if (!c->maestro->activate(hold)) {
        c->error = "Maestro activate: " + std::string(c->maestro->last_error());
        return c;
      }
      drivers::MaestroBus* m = c->maestro.get();
      if (op == Op::maestro_command) {
        c->call = [m, hold] { return m->write_targets(hold); };
      } else {
        c->call = [m] { return m->read_positions().has_value(); };
      }
      break;
    }
    case Op::dynamixel_command:
    case Op::dynamixel_positions: {
      drivers::DynamixelOptions dx;
      dx.baud = baud;
      dx.health_check_every = 1;
      auto bus = drivers::DynamixelBus::open(*rig, std::move(*stream), {}, dx);
      if (!bus) {
        c->error = bus.error().message;
        return c;
      }
      c->dynamixel = std::move(*bus);
      drivers::DynamixelBus* d = c->dynamixel.get();
      const std::optional<ServoBus::Units> present = d->read_positions();
      if (!present || !d->activate(*present)) {
        c->error = "Dynamixel activate: " + std::string(d->last_error());
        return c;
      }
      if (op == Op::dynamixel_command) {
        const ServoBus::Units target = *present;
        c->call = [d, target] { return d->write_targets(target); };
      } else {
        c->call = [d] { return d->read_positions().has_value(); };
      }
      break;
    }
    case Op::bno055_poll: {
      drivers::Bno055Options bo;
      bo.polling = drivers::Bno055Polling::caller;
      bo.detect_frozen = false;  // the replayed quaternion repeats bit for bit
      auto s = drivers::Bno055Sensor::open(std::move(*stream), {}, c->clock, bo);
      if (!s) {
        c->error = s.error().message;
        return c;
      }
      c->bno055 = std::move(*s);
      drivers::Bno055Sensor* b = c->bno055.get();
      c->call = [b] { return b->poll_once(); };
      break;
    }
  }
  // Calls through the simulated device until two in a row succeed (the
  // first after the probe may differ, and a BNO055 just switched into its
  // fusion mode has no quaternion for a moment), then the one that is
  // recorded.
  int good = 0;
  for (int i = 0; i < 200 && good < 2; ++i) {
    good = c->call() ? good + 1 : 0;
    if (good == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (good < 2) {
    c->error = "the call kept failing against the simulated device";
    if (c->maestro) {
      c->error += ": " + std::string(c->maestro->last_error());
    } else if (c->dynamixel) {
      c->error += ": " + std::string(c->dynamixel->last_error());
    }
    return c;
  }
  c->responder->start_recording();
  const bool ok = c->call();
  c->script = c->responder->stop_recording();
  if (!ok || c->script.empty()) {
    c->error = "the recorded call failed against the simulated device";
    return c;
  }
  c->server->stop();
  c->responder->replay(c->script);
  return c;
}

const char* op_name(Op op) {
  switch (op) {
    case Op::maestro_command:
      return "maestro_command";
    case Op::maestro_positions:
      return "maestro_positions";
    case Op::dynamixel_command:
      return "dynamixel_command";
    case Op::dynamixel_positions:
      return "dynamixel_positions";
    case Op::bno055_poll:
      return "bno055_poll";
  }
  return "?";
}

/// Made on first use and kept for the run (opening takes up to a second
/// of simulated device time).
DriverCase& driver_case(Op op, drivers::SerialBackend backend) {
  static std::map<std::pair<Op, drivers::SerialBackend>, std::unique_ptr<DriverCase>> cases;
  auto& c = cases[{op, backend}];
  if (!c) {
    c = make_case(op, backend);
  }
  return *c;
}

std::size_t bytes_of(const std::vector<Exchange>& script) {
  std::size_t n = 0;
  for (const Exchange& e : script) {
    n += e.request.size() + e.reply.size();
  }
  return n;
}

void set_counters(benchmark::State& state, const std::vector<Exchange>& script) {
  state.counters["exchanges"] = static_cast<double>(script.size());
  state.counters["bytes"] = static_cast<double>(bytes_of(script));
}

template <Op O, drivers::SerialBackend B>
void bm_driver(benchmark::State& state) {
  DriverCase& c = driver_case(O, B);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = c.call();
    const auto t1 = std::chrono::steady_clock::now();
    if (!ok) {
      state.SkipWithError(c.responder->mismatches() > 0
                              ? "the driver sent other bytes than it did when recorded"
                              : "the driver call failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
  set_counters(state, c.script);
}

/// The same exchanges with plain POSIX calls on a pty of their own.
template <Op O>
void bm_floor(benchmark::State& state) {
  // The recording of the posix_tty case (the libserialport one is the same
  // bytes: the driver's packets do not depend on the transport).
  DriverCase& c = driver_case(O, drivers::SerialBackend::posix_tty);
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  const DriverCase& sp = driver_case(O, drivers::SerialBackend::libserialport);
  if (sp.error.empty()) {
    const auto same = [](const std::vector<Exchange>& a, const std::vector<Exchange>& b) {
      return a.size() == b.size() &&
             std::equal(a.begin(), a.end(), b.begin(), [](auto& x, auto& y) {
               return x.request == y.request && x.reply == y.reply;
             });
    };
    if (!same(c.script, sp.script)) {
      state.SkipWithError("the two transports' recordings differ: no common floor");
      return;
    }
  }
  auto responder = Responder::create();
  if (!responder) {
    state.SkipWithError(responder.error().message.c_str());
    return;
  }
  (*responder)->replay(c.script);
  const RawPort port((*responder)->path());
  if (!port.is_open()) {
    state.SkipWithError("cannot open the floor's pty");
    return;
  }
  std::vector<std::uint8_t> in(bytes_of(c.script));
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = port.run(c.script, in);
    const auto t1 = std::chrono::steady_clock::now();
    if (!ok) {
      state.SkipWithError("the bare round trip failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
  set_counters(state, c.script);
}

// The transport alone: serial_echo8 -------------------------------------------
// Eight bytes written through a SerialPort and the same eight read back from
// a Responder replaying an echo, beside the same exchange with plain POSIX
// calls (the floor): what the transport adds before any driver code, the
// round trip every driver case above is built on. (The transport unit tests
// check that these round trips come back intact; their speed is measured
// here.)

const std::vector<Exchange>& echo8_script() {
  static const std::vector<Exchange> script{
      Exchange{Bytes{0x84, 0x02, 0x70, 0x2E, 0x0D, 0x0A, 0x00, 0xFF},
               Bytes{0x84, 0x02, 0x70, 0x2E, 0x0D, 0x0A, 0x00, 0xFF}}};
  return script;
}

template <drivers::SerialBackend B>
void bm_serial_echo8(benchmark::State& state) {
  auto responder = Responder::create();
  if (!responder) {
    state.SkipWithError(responder.error().message.c_str());
    return;
  }
  (*responder)->replay(echo8_script());
  auto port = open_port((*responder)->path(), B, 115200);
  if (!port) {
    state.SkipWithError(port.error().message.c_str());
    return;
  }
  if (B == drivers::SerialBackend::libserialport && test::pty_interposer_emulated_calls() == 0) {
    state.SkipWithError("libserialport opened a pty without the interposer: it is not linked in");
    return;
  }
  const Exchange& e = echo8_script().front();
  Bytes in(e.reply.size());
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const drivers::IoResult w = (*port)->write(e.request, 1.0);
    const drivers::IoResult r = (*port)->read(in, 1.0);
    const auto t1 = std::chrono::steady_clock::now();
    if (!w.ok() || !r.ok() || in != e.reply) {
      state.SkipWithError((*responder)->mismatches() > 0 ? "the echo saw other bytes than sent"
                                                         : "the round trip failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
  set_counters(state, echo8_script());
}

void bm_serial_echo8_floor(benchmark::State& state) {
  auto responder = Responder::create();
  if (!responder) {
    state.SkipWithError(responder.error().message.c_str());
    return;
  }
  (*responder)->replay(echo8_script());
  const RawPort port((*responder)->path());
  if (!port.is_open()) {
    state.SkipWithError("cannot open the floor's pty");
    return;
  }
  Bytes in(bytes_of(echo8_script()));
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = port.run(echo8_script(), in);
    const auto t1 = std::chrono::steady_clock::now();
    if (!ok) {
      state.SkipWithError("the bare round trip failed");
      break;
    }
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
  set_counters(state, echo8_script());
}

constexpr auto kPosix = drivers::SerialBackend::posix_tty;
constexpr auto kSp = drivers::SerialBackend::libserialport;

template <Op O>
void register_op() {
  const std::string base = op_name(O);
  benchmark::RegisterBenchmark((base + "/pty_floor").c_str(), bm_floor<O>)->UseManualTime();
  benchmark::RegisterBenchmark((base + "/driver_posix_tty").c_str(), bm_driver<O, kPosix>)
      ->UseManualTime();
  benchmark::RegisterBenchmark((base + "/driver_libserialport").c_str(), bm_driver<O, kSp>)
      ->UseManualTime();
}

[[maybe_unused]] const bool registered = [] {
  benchmark::RegisterBenchmark("serial_echo8/pty_floor", bm_serial_echo8_floor)->UseManualTime();
  benchmark::RegisterBenchmark("serial_echo8/serial_port_posix_tty",
                               bm_serial_echo8<drivers::SerialBackend::posix_tty>)
      ->UseManualTime();
  benchmark::RegisterBenchmark("serial_echo8/serial_port_libserialport",
                               bm_serial_echo8<drivers::SerialBackend::libserialport>)
      ->UseManualTime();
  register_op<Op::maestro_command>();
  register_op<Op::maestro_positions>();
  register_op<Op::dynamixel_command>();
  register_op<Op::dynamixel_positions>();
  register_op<Op::bno055_poll>();
  return true;
}();

}  // namespace
}  // namespace swingspin::bench
