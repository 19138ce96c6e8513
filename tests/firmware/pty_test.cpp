// `swingspin sim --firmware`'s server: the simulated board behind a real
// pseudo-terminal, paced to the wall clock, driven by BridgeBus through the
// project's serial transport as a person's `swingspin drive --port` would.
// Kept short (about a second of wall time).
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <sstream>
#include <thread>

#include "firmware_fixture.hpp"
#include "swingspin/drivers/bridge.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/sim/firmware/firmware_pty.hpp"

namespace swingspin::firmware_test {
namespace {

TEST(FirmwarePty, TheBridgeDriverDrivesTheSimulatedBoardOverAPtyInRealTime) {
  sim::FirmwareRigConfig c;
  c.elf_path = elf_path(sim::AvrMcu::atmega328p);
  c.mcu = sim::AvrMcu::atmega328p;
  auto server = sim::FirmwarePtyServer::open(gimbal_rig(), c);
  ASSERT_TRUE(server) << server.error().message;
  sim::FirmwarePtyServer& s = **server;
  std::atomic<bool> stop{false};
  Status run_status;
  const auto wall0 = std::chrono::steady_clock::now();
  std::thread board([&] { run_status = s.run(stop); });
  // However the test ends (a failed ASSERT returns early), the board stops
  // and its thread is joined.
  struct Joiner {
    std::atomic<bool>& stop;
    std::thread& thread;
    Joiner(std::atomic<bool>& s, std::thread& t) : stop(s), thread(t) {}
    Joiner(const Joiner&) = delete;
    Joiner& operator=(const Joiner&) = delete;
    Joiner(Joiner&&) = delete;
    Joiner& operator=(Joiner&&) = delete;
    ~Joiner() {
      stop = true;
      if (thread.joinable()) {
        thread.join();
      }
    }
  } joiner(stop, board);

  drivers::SerialOptions so;
  so.port = s.path();
  so.backend = drivers::SerialBackend::posix_tty;
  auto port = drivers::open_serial(so);
  ASSERT_TRUE(port) << port.error().message;
  drivers::BridgeOptions bo;
  bo.link.reply_timeout_s = 0.25;  // a shared, busy machine
  auto bus = drivers::BridgeBus::open(gimbal_rig(), std::move(port).value(), {}, bo);
  ASSERT_TRUE(bus) << bus.error().message;
  ASSERT_TRUE((*bus)->activate({1100.0, 700.0, 1500.0})) << (*bus)->last_error();
  for (int k = 0; k < 30; ++k) {  // 0.6 s at 50 Hz
    ASSERT_TRUE((*bus)->write_targets({1100.0, 700.0 + 10.0 * k, 1500.0})) << (*bus)->last_error();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Synchronised on the board's own clock, not on the wall's: the board
  // reports its uptime 10 times a second. The first report read after the
  // last command was made at or after the moment those bytes were waiting
  // on the pty; 200 ms of board time later the firmware has read them and
  // put out whole 20 ms pulses of the last width. A busy machine only makes
  // this take longer (the deadline is for a board that stopped).
  const auto uptime_ms = [&]() -> std::optional<std::uint32_t> {
    const auto& st = (*bus)->last_status();
    return st ? std::optional<std::uint32_t>(st->uptime_ms) : std::nullopt;
  };
  std::size_t imu = 0;
  const auto drain_imu = [&] {
    while ((*bus)->imu().next()) {
      ++imu;
    }
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const std::optional<std::uint32_t> before = uptime_ms();
  std::optional<std::uint32_t> first_after;
  while (std::chrono::steady_clock::now() < deadline) {
    // The same target again, as a host's loop does (the failsafe is fed).
    ASSERT_TRUE((*bus)->write_targets({1100.0, 990.0, 1500.0})) << (*bus)->last_error();
    EXPECT_TRUE((*bus)->poll()) << (*bus)->last_error();
    drain_imu();
    const std::optional<std::uint32_t> now = uptime_ms();
    if (!first_after && now && now != before) {
      first_after = now;
    }
    if (first_after && now && *now >= *first_after + 200U && imu > 30U) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(first_after) << "no status report from the board after the last command";
  ASSERT_GE(*uptime_ms(), *first_after + 200U) << "the board's clock stopped";
  EXPECT_EQ((*bus)->state(), DeviceState::active) << (*bus)->last_error();
  stop = true;
  board.join();
  // Read after the board has stopped: it ran no further than this.
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  ASSERT_TRUE(run_status) << run_status.error().message;

  // The board ran in step with the wall clock: never ahead of it, and what
  // it did not run is accounted as slipped (stalls of this process on a
  // busy machine, never run as one jump). How far it fell behind depends
  // on the machine's load: printed, not asserted.
  const double paced = s.stats().board_time_s + s.stats().slipped_s;
  EXPECT_LE(paced, wall + 0.005);
  std::printf("board %.3f s + slipped %.3f s in %.3f s of wall time; most behind %.1f ms\n",
              s.stats().board_time_s, s.stats().slipped_s, wall, 1e3 * s.stats().max_lag_s);
  // ... and the last command reached the pin, exactly (the bridge's units
  // are microseconds of pulse).
  const auto p = s.rig().pulses(1).last();
  ASSERT_TRUE(p);
  EXPECT_NEAR(sim::PulseMeter::us(p->width_cycles), 990.0, 1.0);
  EXPECT_GT(imu, 30U);  // the IMU stream came over the pty too
  EXPECT_EQ(s.stats().bytes_dropped, 0U);
}

TEST(FirmwarePty, RunFirmwareSimSaysWhereItIsAndStopsWhenAsked) {
  sim::FirmwareRigConfig c;
  c.elf_path = elf_path(sim::AvrMcu::atmega328p);
  std::atomic<bool> stop{true};  // already asked: prints the path, runs one step, returns
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(sim::run_firmware_sim(gimbal_rig(), c, {}, stop, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("firmware bridge (atmega328p"), std::string::npos);
  EXPECT_NE(out.str().find("/dev/pts/"), std::string::npos);
  c.elf_path = "/nonexistent.elf";
  EXPECT_EQ(sim::run_firmware_sim(gimbal_rig(), c, {}, stop, out, err), 1);
  EXPECT_NE(err.str().find("/nonexistent.elf"), std::string::npos);
}

/// The host's end of the simulated board's pty, opened as a driver opens a
/// serial port, and the frames it has read.
class Port {
 public:
  explicit Port(const std::string& path)
      : fd_(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC)) {
    termios t{};
    if (fd_ >= 0 && ::tcgetattr(fd_, &t) == 0) {
      ::cfmakeraw(&t);
      ::tcsetattr(fd_, TCSANOW, &t);
    }
  }
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;
  Port(Port&&) = delete;
  Port& operator=(Port&&) = delete;
  ~Port() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  [[nodiscard]] bool is_open() const noexcept { return fd_ >= 0; }
  bool write(const std::vector<std::uint8_t>& bytes) const {
    return ::write(fd_, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  }
  /// Reads what has arrived, decoding frames (raw bytes kept too).
  void pump() {
    std::array<std::uint8_t, 256> buf{};
    for (;;) {
      const ssize_t n = ::read(fd_, buf.data(), buf.size());
      if (n <= 0) {
        return;
      }
      for (ssize_t i = 0; i < n; ++i) {
        raw.push_back(buf[static_cast<std::size_t>(i)]);
        bp::Frame f{};
        if (rx_.push(buf[static_cast<std::size_t>(i)], &f) == bp::RxEvent::frame) {
          frames.push_back(f);
        }
      }
    }
  }
  std::vector<bp::Frame> frames;
  std::vector<std::uint8_t> raw;

 private:
  int fd_;
  bp::FrameReceiver rx_;
};

std::vector<std::uint8_t> hello_request() {
  std::array<std::uint8_t, bp::kMaxWire> w{};
  const std::size_t n = bp::encode_frame(bp::msg::kHelloRequest, 0, nullptr, 0, w.data(), w.size());
  return {w.begin(), w.begin() + static_cast<std::ptrdiff_t>(n)};
}

/// Steps the server on board time, 5 ms at a time, until done() or t_end_s.
template <class F>
bool step_until(sim::FirmwarePtyServer& s, double t_end_s, F&& done) {
  for (double t = s.rig().time_s() + 0.005; t <= t_end_s; t += 0.005) {
    if (!s.step(t)) {
      return false;
    }
    if (done()) {
      return true;
    }
  }
  return false;
}

// firmware_pty.hpp: a board as on the desk. The firmware starts at power-on
// and talks to nobody; a host that opens the port resets it (the Uno's DTR
// auto-reset), the bootloader runs, and the first frame the host reads is
// the new start's Hello (sequence 0, reset cause EXTRF), never old output.
TEST(FirmwarePty, OpeningThePortResetsTheBoardAndTheBootloaderRunsFirst) {
  sim::FirmwareRigConfig c;
  c.elf_path = elf_path(sim::AvrMcu::atmega328p);
  auto server = sim::FirmwarePtyServer::open(gimbal_rig(), c);
  ASSERT_TRUE(server) << server.error().message;
  sim::FirmwarePtyServer& s = **server;
  // Up and talking (Hello, Status every 100 ms, the IMU stream) to nobody.
  ASSERT_FALSE(step_until(s, 0.5, [] { return false; }));
  EXPECT_GT(s.stats().bytes_no_host, 500U);
  EXPECT_EQ(s.stats().resets_on_open, 0U);

  // A host opens the port and at once sends the lone delimiter and a
  // HelloRequest (PROTOCOL.md, "Opening the port").
  Port host(s.path());
  ASSERT_TRUE(host.is_open());
  std::vector<std::uint8_t> hello = hello_request();
  hello.insert(hello.begin(), 0x00);
  ASSERT_TRUE(host.write(hello));
  ASSERT_TRUE(step_until(s, 5.0, [&] {
    host.pump();
    return !host.frames.empty();
  })) << "no frame after the open";
  EXPECT_EQ(s.stats().resets_on_open, 1U);
  EXPECT_EQ(s.hosts(), 1);
  const bp::Frame& first = host.frames.front();
  EXPECT_EQ(first.type, bp::msg::kHello) << "the first frame is the new start's Hello";
  EXPECT_EQ(first.seq, 0) << "numbered from 0 at every start";
  bp::Hello h{};
  ASSERT_TRUE(bp::parse_hello(first, &h));
  EXPECT_EQ(h.reset_cause, bp::reset_cause::kExternal);
  // The bootloader took the host's bytes (they never reached the sketch)
  // and, given one that is no upload, gave up after the LED's 0.375 s and
  // its 16 ms watchdog: Optiboot's timing.
  EXPECT_EQ(s.rig().board().bootloader_bytes(), hello.size());
  const auto reset_s = s.rig().board().last_reset_s();
  const auto started_s = s.rig().board().sketch_started_s();
  ASSERT_TRUE(reset_s && started_s);
  EXPECT_NEAR(*started_s - *reset_s, 0.375 + 0.016, 1e-6);
  // Only the Hello's bytes before it: nothing stale.
  EXPECT_EQ(host.raw.front(), 0x03) << "a frame's first COBS code";
}

TEST(FirmwarePty, ASilentHostWaitsForTheBootloadersWholeTimeout) {
  sim::FirmwareRigConfig c;
  c.elf_path = elf_path(sim::AvrMcu::atmega328p);
  auto server = sim::FirmwarePtyServer::open(gimbal_rig(), c);
  ASSERT_TRUE(server) << server.error().message;
  sim::FirmwarePtyServer& s = **server;
  ASSERT_FALSE(step_until(s, 0.2, [] { return false; }));
  Port host(s.path());
  ASSERT_TRUE(host.is_open());
  ASSERT_TRUE(step_until(s, 5.0, [&] {
    host.pump();
    return !host.frames.empty();
  }));
  const auto reset_s = s.rig().board().last_reset_s();
  const auto started_s = s.rig().board().sketch_started_s();
  ASSERT_TRUE(reset_s && started_s);
  EXPECT_NEAR(*started_s - *reset_s, 0.375 + 1.0, 1e-6);
  EXPECT_EQ(host.frames.front().type, bp::msg::kHello);
  // A second host opening while the first has it open: no new reset (the
  // DTR line is already up).
  Port second(s.path());
  ASSERT_TRUE(second.is_open());
  ASSERT_FALSE(step_until(s, s.rig().time_s() + 0.1, [] { return false; }));
  EXPECT_EQ(s.stats().resets_on_open, 1U);
  EXPECT_EQ(s.hosts(), 2);
}

TEST(FirmwarePty, WithoutAutoResetTheBoardRunsOnAcrossAnOpen) {
  sim::FirmwareRigConfig c;
  c.elf_path = elf_path(sim::AvrMcu::atmega328p);
  sim::FirmwarePtyOptions o;
  o.reset_on_open = false;
  auto server = sim::FirmwarePtyServer::open(gimbal_rig(), c, o);
  ASSERT_TRUE(server) << server.error().message;
  sim::FirmwarePtyServer& s = **server;
  ASSERT_FALSE(step_until(s, 0.3, [] { return false; }));
  Port host(s.path());
  ASSERT_TRUE(host.is_open());
  ASSERT_TRUE(host.write(hello_request()));
  ASSERT_TRUE(step_until(s, 1.0, [&] {
    host.pump();
    return std::any_of(host.frames.begin(), host.frames.end(),
                       [](const bp::Frame& f) { return f.type == bp::msg::kHello; });
  }));
  EXPECT_EQ(s.stats().resets_on_open, 0U);
  EXPECT_FALSE(s.rig().board().last_reset_s().has_value());
}

}  // namespace
}  // namespace swingspin::firmware_test
