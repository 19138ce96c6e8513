// AvrBoard: a real firmware ELF running on Debian's libsimavr (1.6), with
// its UART, GPIO pins and TWI bus reachable from the host program: the
// board on the bench, simulated cycle by cycle.
//
// Set-up (docs/HARDWARE.md, "avr-gcc 5.4 and simavr 1.6"): the ELF is read with
// elf_read_firmware and loaded into a core made by avr_make_mcu_by_name;
// the clock is forced to 16 MHz (whatever the ELF's .mmcu tag says); the
// core's sleep is a no-op (a sleeping firmware would otherwise run at
// wall-clock speed); the UART's STDIO and POLL_SLEEP flags are cleared
// (else every status poll sleeps 1 us and output is echoed to stdout);
// simavr's log output is silenced.
//
// UART0. Bytes given to uart_write() are queued and fed to the firmware's
// receiver only while the UART's XON says its 64-byte FIFO has room and the
// receiver is enabled (bytes fed before RXEN would be dropped); the feeder
// never re-enters itself (feeding raises XOFF/XON synchronously). simavr
// then delivers them at the line's byte time (it counts 11 bits a byte).
// Everything the firmware transmits is kept until uart_read().
//
// Pins. watch_pin() calls back on every level change of an output pin,
// with the cycle of the instruction that changed it.
//
// TWI. attach_i2c() puts a simulated slave at a 7-bit address; it answers
// synchronously on simavr's TWI IRQs (TWI_IRQ_OUTPUT in, TWI_IRQ_INPUT
// out, with avr_twi_irq_msg). Addresses with no slave are not acknowledged.
//
// Time is the core's cycle counter (avr->cycle), which keeps counting
// across a watchdog reset and an external reset; time_s() = cycle / 16 MHz.
//
// External reset and the bootloader. external_reset() is the reset pin
// pulled low (on an Uno or Mega: the host's DTR edge through the auto-reset
// capacitor when it opens the port): the core restarts at once (its pins
// become inputs, so a pulse in progress is cut short), and the bootloader
// holds it before the sketch runs. The bootloader is not simulated
// instruction by instruction (no bootloader image is loaded); its timing
// is modelled on Optiboot, the Uno's (optiboot.c; its Makefile's atmega328
// target: LED_START_FLASHES=3): it flashes the LED three times (six
// toggles of 1/16 s on Timer1 at clk/1024: flash_s = 0.375 s), then waits
// for an STK500 upload under a 1 s watchdog (WATCHDOG_1S, restarted by every
// byte it reads); a first byte followed by anything but CRC_EOP (0x20) makes
// it give up within the 16 ms watchdog (WATCHDOG_16MS), and a pair that
// does end in 0x20 is answered STK_INSYNC, STK_OK (0x14 0x10) as Optiboot
// answers an unknown command. The UART holds two bytes while the LED
// flashes (the rest are lost). Bytes the bootloader reads never reach the
// sketch. When it times out the sketch starts with MCUSR = EXTRF (the
// cause the reset pin gives; what a sketch really sees depends on the
// bootloader's version: Optiboot 4.4 clears MCUSR, later ones pass the
// flags in r2, 8.x keeps EXTRF). The uploads themselves (STK500 commands
// with arguments) are not modelled, nor the ATmega2560's own bootloader
// (the same timing is used for both boards).
//
// Threading: single-threaded; callbacks run inside run_*() on the caller's
// thread. Not real-time safe (a simulator): setup allocates, and the
// callbacks may. Lifetime: I2C slaves must outlive the board (or be
// detached).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swingspin/core/result.hpp"

struct avr_t;
struct avr_irq_t;

namespace swingspin::sim {

enum class AvrMcu : std::uint8_t { atmega328p = 1, atmega2560 = 2 };
/// The simavr / avr-gcc name: "atmega328p", "atmega2560".
std::string_view to_string(AvrMcu mcu) noexcept;

/// A simulated I2C slave (the master is the firmware's TWI).
class I2cSlave {
 public:
  I2cSlave() = default;
  I2cSlave(const I2cSlave&) = delete;
  I2cSlave& operator=(const I2cSlave&) = delete;
  I2cSlave(I2cSlave&&) = delete;
  I2cSlave& operator=(I2cSlave&&) = delete;
  virtual ~I2cSlave() = default;
  /// A start or repeated start addressed to this slave; `read`: the R/W
  /// bit. True acknowledges the address.
  virtual bool on_start(bool read) = 0;
  /// A byte from the master; true acknowledges it.
  virtual bool on_write(std::uint8_t byte) = 0;
  /// The next byte the master reads.
  virtual std::uint8_t on_read() = 0;
  /// A stop condition.
  virtual void on_stop() = 0;
};

class AvrBoard {
 public:
  static constexpr std::uint32_t kFrequencyHz = 16'000'000;

  /// Loads `elf_path` into a new core of `mcu`. Errors: not_found when the
  /// file cannot be read as an AVR ELF, device when simavr cannot make or
  /// initialise the core. Setup-time.
  static Result<std::unique_ptr<AvrBoard>> load(const std::string& elf_path, AvrMcu mcu);

  AvrBoard(const AvrBoard&) = delete;
  AvrBoard& operator=(const AvrBoard&) = delete;
  AvrBoard(AvrBoard&&) = delete;
  AvrBoard& operator=(AvrBoard&&) = delete;
  ~AvrBoard();

  [[nodiscard]] AvrMcu mcu() const noexcept { return mcu_; }
  [[nodiscard]] std::uint64_t cycle() const noexcept;
  [[nodiscard]] double time_s() const noexcept;
  [[nodiscard]] static std::uint64_t cycles_of(double seconds) noexcept;

  /// Runs the core until its cycle counter reaches `target_cycle` (a
  /// little past: whole instructions). False when the core stopped
  /// (crashed, or the firmware ended): stop_reason() says which, and
  /// nothing runs again.
  bool run_until_cycle(std::uint64_t target_cycle);
  bool run_until(double t_s) { return run_until_cycle(cycles_of(t_s)); }
  bool run_for(double dt_s) { return run_until_cycle(cycle() + cycles_of(dt_s)); }
  [[nodiscard]] bool stopped() const noexcept { return !stop_reason_.empty(); }
  [[nodiscard]] const std::string& stop_reason() const noexcept { return stop_reason_; }

  // --- UART0 ---------------------------------------------------------------
  /// Queues bytes for the firmware's receiver.
  void uart_write(std::span<const std::uint8_t> bytes);
  /// Queued bytes not yet fed to the firmware.
  [[nodiscard]] std::size_t uart_input_pending() const noexcept { return to_avr_.size(); }
  /// Drops queued input (a host flushing its output).
  void uart_drop_input() noexcept { to_avr_.clear(); }
  /// Bytes the firmware sent and nobody has read yet.
  [[nodiscard]] std::size_t uart_available() const noexcept { return from_avr_.size(); }
  /// Takes up to out.size() sent bytes, oldest first; returns how many.
  std::size_t uart_read(std::span<std::uint8_t> out) noexcept;
  /// Bytes fed to the firmware so far.
  [[nodiscard]] std::uint64_t uart_bytes_fed() const noexcept { return fed_; }
  /// Bytes the firmware has sent so far.
  [[nodiscard]] std::uint64_t uart_bytes_sent() const noexcept { return sent_; }
  /// Called with each byte the firmware sends, as it is sent (in addition
  /// to the buffer uart_read() takes from). Empty: none.
  void on_uart_byte(std::function<void(std::uint8_t, std::uint64_t cycle)> callback) {
    byte_callback_ = std::move(callback);
  }

  // --- GPIO --------------------------------------------------------------
  /// Calls `on_change(high, cycle)` at every level change of pin `bit` of
  /// port `port` ('A'..'L'). False when the MCU has no such port.
  bool watch_pin(char port, int bit, std::function<void(bool high, std::uint64_t cycle)> on_change);

  // --- TWI -----------------------------------------------------------------
  /// Attaches (or with nullptr detaches) a slave at a 7-bit address.
  void attach_i2c(std::uint8_t address7, I2cSlave* slave);

  // --- reset and the bootloader ---------------------------------------------
  /// The bootloader's timing (see above), seconds.
  struct Bootloader {
    double flash_s = 0.375;  ///< three LED flashes
    double timeout_s = 1.0;  ///< waiting for an upload
    double abort_s = 0.016;  ///< giving up on a byte that is no upload
  };
  /// Resets the core through its reset pin, then holds it in the
  /// bootloader (see above). Input queued and output not yet read are
  /// dropped. Setup-time (not on a tick).
  void external_reset(const Bootloader& bootloader);
  /// True while the bootloader holds the core.
  [[nodiscard]] bool in_bootloader() const noexcept { return boot_.has_value(); }
  /// Bytes the bootloader took (read, or lost while it flashed the LED).
  [[nodiscard]] std::uint64_t bootloader_bytes() const noexcept { return bootloader_bytes_; }
  /// Board times of the last external reset and of the sketch's start after
  /// it (nullopt before the first reset, or while the bootloader runs).
  [[nodiscard]] std::optional<double> last_reset_s() const noexcept { return last_reset_s_; }
  [[nodiscard]] std::optional<double> sketch_started_s() const noexcept {
    return sketch_started_s_;
  }

  /// The core (for inspection in tests: registers, MCUSR, reset flags).
  [[nodiscard]] avr_t* core() noexcept { return avr_; }

 private:
  struct PinWatch {
    AvrBoard* board = nullptr;
    bool level = false;
    std::function<void(bool, std::uint64_t)> on_change;
  };

  /// The bootloader between an external reset and the sketch.
  struct BootState {
    enum class Stk : std::uint8_t { first, eop, spinning };
    std::uint64_t flash_end_cycle = 0;
    std::uint64_t deadline_cycle = 0;  ///< the watchdog, once the LED has flashed
    std::uint64_t timeout_cycles = 0;
    std::uint64_t abort_cycles = 0;
    std::vector<std::uint8_t> fifo;  ///< the UART's two bytes while it flashes
    Stk stk = Stk::first;
  };

  explicit AvrBoard(AvrMcu mcu) : mcu_(mcu) {}
  void bootloader_byte(std::uint8_t byte, std::uint64_t cycle);
  void run_bootloader(std::uint64_t target_cycle);
  void feed_uart() noexcept;
  [[nodiscard]] bool receiver_enabled() const noexcept;

  static void on_uart_out(avr_irq_t* irq, std::uint32_t value, void* param);
  static void on_uart_xon(avr_irq_t* irq, std::uint32_t value, void* param);
  static void on_uart_xoff(avr_irq_t* irq, std::uint32_t value, void* param);
  static void on_pin(avr_irq_t* irq, std::uint32_t value, void* param);
  static void on_twi(avr_irq_t* irq, std::uint32_t value, void* param);

  AvrMcu mcu_;
  avr_t* avr_ = nullptr;
  std::string stop_reason_;

  avr_irq_t* uart_in_ = nullptr;
  std::deque<std::uint8_t> to_avr_;
  std::deque<std::uint8_t> from_avr_;
  bool xon_ = false;
  bool feeding_ = false;
  int fed_since_xon_ = 0;
  std::uint64_t fed_ = 0;
  std::uint64_t sent_ = 0;
  std::function<void(std::uint8_t, std::uint64_t)> byte_callback_;

  std::vector<std::unique_ptr<PinWatch>> pins_;

  std::optional<BootState> boot_;
  std::uint64_t bootloader_bytes_ = 0;
  std::optional<double> last_reset_s_;
  std::optional<double> sketch_started_s_;

  avr_irq_t* twi_in_ = nullptr;
  std::vector<I2cSlave*> slaves_ = std::vector<I2cSlave*>(128, nullptr);
  I2cSlave* selected_ = nullptr;
  std::uint8_t selected_sla_ = 0;
};

}  // namespace swingspin::sim
