// The simulated firmware bridge behind a pseudo-terminal, paced to the wall
// clock, for a person's tools: `swingspin sim --firmware` runs it and
// prints the path, and `swingspin drive --port PATH` (the bridge driver)
// talks to the real firmware ELF on the simulated board as it would to an
// Arduino on /dev/ttyACM0.
//
// Each step moves what the host wrote on the pty into the firmware's UART
// receiver, runs the board (and the shoulder model, FirmwareRig) up to the
// wall-clock time (at most 5 ms of board time a step: after a stall of
// this process the board slips behind the wall clock rather than jumping),
// and writes what the firmware sent to the pty. The pty
// moves bytes at memory speed; the UART's byte time is simavr's. Bytes the
// pty cannot take (nobody reading, its buffer full) are dropped and
// counted, as a USB-serial bridge drops them when the host stops reading.
//
// A board as on the desk (an Uno): while no host has the port open, what
// the firmware sends is discarded (a USB-serial bridge with no host reading
// keeps none of it), so a host never reads old output. When a host opens
// the port (the pty's slave: seen with inotify, IN_OPEN; the first open
// while none is open, as the DTR line rises once) the board resets
// (AvrBoard::external_reset: the host's DTR edge through an Uno's
// auto-reset capacitor) and its bootloader runs before the sketch: about
// 1.4 s when the host stays silent, 0.39 s when it sends a byte that is
// no upload (as a host following firmware_bridge/PROTOCOL.md, "Opening the
// port", does). reset_on_open = false keeps the board running across opens
// instead (a board without auto-reset, or one with it disabled).
//
// Threading: run() on the caller's thread until `stop` is set (a signal
// handler may set it). Not real-time code: it is the simulator.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/sim/firmware/firmware_rig.hpp"
#include "swingspin/sim/wire/pty.hpp"

namespace swingspin::sim {

struct FirmwarePtyOptions {
  /// A stable link to the pty's slave (its folder must exist); empty: none.
  std::string link_path;
  /// Board seconds per wall-clock second, (0, 100]. 1 is real time; the
  /// simulator manages about 6-8 on these machines.
  double pace = 1.0;
  /// How often run() calls its report callback (wall seconds).
  double report_period_s = 1.0;
  /// Reset the board when a host opens the port, and run the bootloader
  /// (as an Uno does; see above).
  bool reset_on_open = true;
  /// The bootloader's timing (defaults: Optiboot on an Uno).
  AvrBoard::Bootloader bootloader{};
};

struct FirmwarePtyStats {
  double board_time_s = 0.0;
  double wall_time_s = 0.0;
  std::uint64_t bytes_to_firmware = 0;
  std::uint64_t bytes_from_firmware = 0;
  std::uint64_t bytes_dropped = 0;   ///< firmware output the pty would not take
  std::uint64_t bytes_no_host = 0;   ///< firmware output discarded while no host had the port open
  std::uint64_t resets_on_open = 0;  ///< external resets by a host opening the port
  double max_lag_s = 0.0;            ///< most the board fell behind its pace (after slips)
  /// Wall time the board gave up to stalls of this process (it never runs
  /// more than 5 ms of board time in one step, so a stall slows it rather
  /// than making it jump).
  double slipped_s = 0.0;
};

class FirmwarePtyServer {
 public:
  /// Errors: those of FirmwareRig::create and Pty::open; out_of_range for
  /// the options (naming the field).
  static Result<std::unique_ptr<FirmwarePtyServer>> open(const RigDescription& rig,
                                                         const FirmwareRigConfig& config,
                                                         const FirmwarePtyOptions& options = {});

  FirmwarePtyServer(const FirmwarePtyServer&) = delete;
  FirmwarePtyServer& operator=(const FirmwarePtyServer&) = delete;
  FirmwarePtyServer(FirmwarePtyServer&&) = delete;
  FirmwarePtyServer& operator=(FirmwarePtyServer&&) = delete;
  ~FirmwarePtyServer();

  /// The path a driver opens (the link, or the slave).
  [[nodiscard]] const std::string& path() const noexcept { return pty_.path(); }
  /// Hosts that have the port open now.
  [[nodiscard]] int hosts() const noexcept { return hosts_; }
  [[nodiscard]] FirmwareRig& rig() noexcept { return *rig_; }
  [[nodiscard]] const FirmwarePtyStats& stats() const noexcept { return stats_; }

  /// One exchange: host bytes in, the board run to board time t_s,
  /// firmware bytes out. Errors: io (the pty), device (the core stopped).
  Status step(double t_s);
  /// Steps paced to the wall clock until `stop` is set or, when given,
  /// `duration_s` of board time have run; calls `report` every
  /// report_period_s.
  Status run(const std::atomic<bool>& stop, std::optional<double> duration_s = std::nullopt,
             const std::function<void(const FirmwarePtyStats&)>& report = {});

 private:
  FirmwarePtyServer() = default;
  /// Takes the inotify events of the slave: opens and closes by hosts;
  /// the first open resets the board. Returns true when it reset.
  bool watch_opens();

  std::unique_ptr<FirmwareRig> rig_;
  int inotify_fd_ = -1;
  int hosts_ = 0;
  wire::Pty pty_;
  FirmwarePtyOptions options_;
  FirmwarePtyStats stats_;
  std::vector<std::uint8_t> out_;
};

/// `swingspin sim --firmware` in one call: opens the server, prints the
/// path to `out` ("firmware bridge (atmega328p, bridge_328p.elf) on
/// /dev/pts/7"), runs until `stop`, prints a status line every second
/// (board time, pace achieved, bytes each way, the humerus's joint angles)
/// and returns the exit code (0; 1 with the error on `err`).
int run_firmware_sim(const RigDescription& rig, const FirmwareRigConfig& config,
                     const FirmwarePtyOptions& options, const std::atomic<bool>& stop,
                     std::ostream& out, std::ostream& err);

}  // namespace swingspin::sim
