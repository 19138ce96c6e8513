// AvrBoard (avr_board.hpp) on libsimavr 1.6. The simavr set-up steps and
// the reasons for each are in docs/HARDWARE.md ("avr-gcc 5.4 and simavr
// 1.6").
#include "swingspin/sim/firmware/avr_board.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" {
#include <avr_ioport.h>
#include <avr_twi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
}

#if defined(__SANITIZE_ADDRESS__)
// libsimavr 1.6 never frees its IRQ pool, the IRQ names it strdup()s or
// the notify hooks (avr_terminate leaves them): a few KB per board, not
// ours to free. LeakSanitizer reads this hook in sanitizer builds so those
// reports do not hide real leaks; anything allocated outside libsimavr is
// still reported.
extern "C" const char* __lsan_default_suppressions();  // NOLINT(readability-identifier-naming)
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libsimavr.so\n";
}
#endif

namespace swingspin::sim {
namespace {

// UCSR0B lives at data address 0xC1 on both the ATmega328P and the
// ATmega2560; RXEN0 is bit 4 (ATmega328P datasheet, Atmel-8271J, 20.11.3).
constexpr std::size_t kUcsr0b = 0xC1;
constexpr std::uint8_t kRxen0 = 1U << 4;
// Bytes fed after one XON: the FIFO holds 64, and XON means it was empty.
constexpr int kFeedPerXon = 48;
// MCUSR lives at data address 0x54 on both MCUs (I/O 0x34); EXTRF is bit 1
// (ATmega328P datasheet, Atmel-8271J, 10.9.1, MCUSR).
constexpr std::size_t kMcusr = 0x54;
constexpr std::uint8_t kExtrf = 1U << 1;
// STK500 (Atmel AVR061): CRC_EOP ends a command; STK_INSYNC, STK_OK answer.
constexpr std::uint8_t kStkCrcEop = 0x20;
constexpr std::uint8_t kStkInsync = 0x14;
constexpr std::uint8_t kStkOk = 0x10;
// The USART's receive buffer is a two-level FIFO (ATmega328P datasheet,
// Atmel-8271J, USART0: data reception).
constexpr std::size_t kUartFifo = 2;

void quiet_logger(avr_t* /*avr*/, const int level, const char* format, va_list ap) {
  // simavr reports firmware faults (bad opcodes, stack overflows) as
  // errors: those go to stderr; its chatter does not.
  if (level <= LOG_ERROR) {
    std::fputs("simavr: ", stderr);
    // simavr's own printf-style format, passed through.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
    std::vfprintf(stderr, format, ap);
#pragma GCC diagnostic pop
  }
}

void sleep_noop(avr_t* /*avr*/, avr_cycle_count_t /*how_long*/) {}

// simavr's C API allocates these with malloc and leaves them to the
// caller; they are freed the same way.
// NOLINTBEGIN(cppcoreguidelines-no-malloc)
void free_firmware(elf_firmware_t& fw) {
  std::free(fw.flash);
  fw.flash = nullptr;
  std::free(fw.eeprom);
  fw.eeprom = nullptr;
#if ELF_SYMBOLS
  if (fw.symbol != nullptr) {
    for (std::uint32_t i = 0; i < fw.symbolcount; ++i) {
      std::free(fw.symbol[i]);
    }
    std::free(fw.symbol);
    fw.symbol = nullptr;
  }
#endif
}
// NOLINTEND(cppcoreguidelines-no-malloc)

}  // namespace

std::string_view to_string(AvrMcu mcu) noexcept {
  switch (mcu) {
    case AvrMcu::atmega328p:
      return "atmega328p";
    case AvrMcu::atmega2560:
      return "atmega2560";
  }
  return "?";
}

Result<std::unique_ptr<AvrBoard>> AvrBoard::load(const std::string& elf_path, AvrMcu mcu) {
  avr_global_logger_set(&quiet_logger);
  const std::string name(to_string(mcu));

  elf_firmware_t fw{};
  if (elf_read_firmware(elf_path.c_str(), &fw) != 0) {
    free_firmware(fw);
    return Error{ErrorCode::not_found, "firmware ELF '" + elf_path + "' cannot be read"};
  }
  const std::string built_for(&fw.mmcu[0], ::strnlen(&fw.mmcu[0], sizeof fw.mmcu));
  if (!built_for.empty() && built_for != name) {
    free_firmware(fw);
    return Error{ErrorCode::device,
                 "firmware ELF '" + elf_path + "' is built for " + built_for + ", not " + name};
  }
  std::unique_ptr<AvrBoard> board(new AvrBoard(mcu));
  board->avr_ = avr_make_mcu_by_name(name.c_str());
  if (board->avr_ == nullptr) {
    free_firmware(fw);
    return Error{ErrorCode::device, "simavr has no core named " + name};
  }
  avr_t* avr = board->avr_;
  if (avr_init(avr) != 0) {
    free_firmware(fw);
    return Error{ErrorCode::device, "simavr could not initialise the " + name + " core"};
  }
  avr_load_firmware(avr, &fw);
  free_firmware(fw);
  avr->frequency = kFrequencyHz;
  avr->sleep = &sleep_noop;
  avr->log = LOG_ERROR;

  std::uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~static_cast<std::uint32_t>(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  board->uart_in_ = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          &AvrBoard::on_uart_out, board.get());
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                          &AvrBoard::on_uart_xon, board.get());
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                          &AvrBoard::on_uart_xoff, board.get());

  board->twi_in_ = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT),
                          &AvrBoard::on_twi, board.get());
  if (board->uart_in_ == nullptr || board->twi_in_ == nullptr) {
    return Error{ErrorCode::device, "simavr's " + name + " core lacks UART0 or TWI"};
  }
  return board;
}

AvrBoard::~AvrBoard() {
  if (avr_ != nullptr) {
    avr_terminate(avr_);
    std::free(avr_);  // NOLINT(cppcoreguidelines-no-malloc): simavr's malloc'd core
  }
}

std::uint64_t AvrBoard::cycle() const noexcept {
  return avr_->cycle;
}

double AvrBoard::time_s() const noexcept {
  return static_cast<double>(avr_->cycle) / static_cast<double>(kFrequencyHz);
}

std::uint64_t AvrBoard::cycles_of(double seconds) noexcept {
  if (!(seconds > 0.0)) {
    return 0;
  }
  return static_cast<std::uint64_t>(std::llround(seconds * static_cast<double>(kFrequencyHz)));
}

bool AvrBoard::run_until_cycle(std::uint64_t target_cycle) {
  if (stopped()) {
    return false;
  }
  run_bootloader(target_cycle);
  while (avr_->cycle < target_cycle) {
    const int state = avr_run(avr_);
    if (state == cpu_Done || state == cpu_Crashed) {
      stop_reason_ = state == cpu_Done ? "the firmware stopped (cpu_Done)"
                                       : "the firmware crashed (cpu_Crashed)";
      return false;
    }
    if (xon_ && !to_avr_.empty()) {
      feed_uart();
    }
  }
  return true;
}

void AvrBoard::external_reset(const Bootloader& bootloader) {
  const std::uint64_t now = avr_->cycle;
  avr_reset(avr_);
  avr_->cycle = now;  // time goes on (avr_reset's own handling aside)
  // The pins become inputs: a pulse in progress ends here.
  for (const std::unique_ptr<PinWatch>& w : pins_) {
    if (w->level) {
      w->level = false;
      if (w->on_change) {
        w->on_change(false, now);
      }
    }
  }
  to_avr_.clear();
  from_avr_.clear();
  xon_ = false;
  fed_since_xon_ = 0;
  BootState b;
  b.flash_end_cycle = now + cycles_of(bootloader.flash_s);
  b.timeout_cycles = cycles_of(bootloader.timeout_s);
  b.abort_cycles = cycles_of(bootloader.abort_s);
  b.deadline_cycle = b.flash_end_cycle + b.timeout_cycles;
  boot_ = b;
  last_reset_s_ = time_s();
  sketch_started_s_.reset();
}

void AvrBoard::bootloader_byte(std::uint8_t byte, std::uint64_t cycle) {
  BootState& b = *boot_;
  ++bootloader_bytes_;
  switch (b.stk) {
    case BootState::Stk::spinning:
      return;  // it busy-waits for its watchdog: the UART is not read
    case BootState::Stk::first:
      b.deadline_cycle = cycle + b.timeout_cycles;  // every byte read restarts it
      b.stk = BootState::Stk::eop;
      return;
    case BootState::Stk::eop:
      if (byte == kStkCrcEop) {
        b.deadline_cycle = cycle + b.timeout_cycles;
        for (const std::uint8_t r : {kStkInsync, kStkOk}) {
          from_avr_.push_back(r);
          ++sent_;
        }
        b.stk = BootState::Stk::first;
      } else {
        b.deadline_cycle = cycle + b.abort_cycles;
        b.stk = BootState::Stk::spinning;
      }
      return;
  }
}

void AvrBoard::run_bootloader(std::uint64_t target_cycle) {
  while (boot_ && avr_->cycle < target_cycle) {
    BootState& b = *boot_;
    if (avr_->cycle < b.flash_end_cycle) {
      avr_->cycle = std::min(target_cycle, b.flash_end_cycle);  // held: nothing runs
      if (avr_->cycle == b.flash_end_cycle) {
        const std::vector<std::uint8_t> held = std::move(b.fifo);
        b.fifo.clear();
        for (const std::uint8_t byte : held) {
          bootloader_byte(byte, b.flash_end_cycle);
        }
      }
      continue;
    }
    if (avr_->cycle < b.deadline_cycle) {
      avr_->cycle = std::min(target_cycle, b.deadline_cycle);
      continue;
    }
    // The watchdog resets the chip and the bootloader starts the sketch.
    avr_->data[kMcusr] = kExtrf;
    boot_.reset();
    sketch_started_s_ = time_s();
  }
}

void AvrBoard::uart_write(std::span<const std::uint8_t> bytes) {
  if (boot_) {
    for (const std::uint8_t byte : bytes) {
      if (avr_->cycle < boot_->flash_end_cycle) {
        if (boot_->fifo.size() < kUartFifo) {
          boot_->fifo.push_back(byte);
        } else {
          ++bootloader_bytes_;  // an overrun: lost
        }
      } else {
        bootloader_byte(byte, avr_->cycle);
      }
    }
    return;
  }
  to_avr_.insert(to_avr_.end(), bytes.begin(), bytes.end());
  if (xon_) {
    feed_uart();
  }
}

std::size_t AvrBoard::uart_read(std::span<std::uint8_t> out) noexcept {
  const std::size_t n = std::min(out.size(), from_avr_.size());
  std::copy_n(from_avr_.begin(), n, out.begin());
  from_avr_.erase(from_avr_.begin(), from_avr_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

bool AvrBoard::receiver_enabled() const noexcept {
  return (avr_->data[kUcsr0b] & kRxen0) != 0;
}

void AvrBoard::feed_uart() noexcept {
  if (feeding_) {
    return;  // raising the input IRQ re-enters through XON/XOFF
  }
  feeding_ = true;
  if (!receiver_enabled()) {
    xon_ = false;  // reset (watchdog): wait for the firmware's next XON
  }
  while (xon_ && fed_since_xon_ < kFeedPerXon && !to_avr_.empty()) {
    const std::uint8_t b = to_avr_.front();
    to_avr_.pop_front();
    ++fed_since_xon_;
    ++fed_;
    avr_raise_irq(uart_in_, b);
  }
  feeding_ = false;
}

void AvrBoard::on_uart_out(avr_irq_t* /*irq*/, std::uint32_t value, void* param) {
  auto* self = static_cast<AvrBoard*>(param);
  const auto b = static_cast<std::uint8_t>(value & 0xFFU);
  self->from_avr_.push_back(b);
  ++self->sent_;
  if (self->byte_callback_) {
    self->byte_callback_(b, self->avr_->cycle);
  }
}

void AvrBoard::on_uart_xon(avr_irq_t* /*irq*/, std::uint32_t /*value*/, void* param) {
  auto* self = static_cast<AvrBoard*>(param);
  self->xon_ = true;
  if (!self->feeding_) {
    self->fed_since_xon_ = 0;
  }
}

void AvrBoard::on_uart_xoff(avr_irq_t* /*irq*/, std::uint32_t value, void* param) {
  auto* self = static_cast<AvrBoard*>(param);
  if (value != 0) {
    self->xon_ = false;
  }
}

bool AvrBoard::watch_pin(char port, int bit,
                         std::function<void(bool high, std::uint64_t cycle)> on_change) {
  if (bit < 0 || bit > 7) {
    return false;
  }
  avr_irq_t* irq = avr_io_getirq(avr_, static_cast<std::uint32_t>(AVR_IOCTL_IOPORT_GETIRQ(port)),
                                 static_cast<int>(IOPORT_IRQ_PIN0) + bit);
  if (irq == nullptr) {
    return false;
  }
  auto w = std::make_unique<PinWatch>();
  w->board = this;
  w->on_change = std::move(on_change);
  avr_irq_register_notify(irq, &AvrBoard::on_pin, w.get());
  pins_.push_back(std::move(w));
  return true;
}

void AvrBoard::on_pin(avr_irq_t* /*irq*/, std::uint32_t value, void* param) {
  auto* w = static_cast<PinWatch*>(param);
  const bool high = value != 0;
  if (high == w->level) {
    return;  // a write that left this pin as it was
  }
  w->level = high;
  if (w->on_change) {
    w->on_change(high, w->board->avr_->cycle);
  }
}

void AvrBoard::attach_i2c(std::uint8_t address7, I2cSlave* slave) {
  slaves_.at(address7 & 0x7FU) = slave;
}

void AvrBoard::on_twi(avr_irq_t* /*irq*/, std::uint32_t value, void* param) {
  auto* self = static_cast<AvrBoard*>(param);
  avr_twi_msg_irq_t m{};
  m.u.v = value;
  const std::uint8_t msg = m.u.twi.msg;
  const std::uint8_t sla = m.u.twi.addr;
  const std::uint8_t data = m.u.twi.data;
  if ((msg & TWI_COND_STOP) != 0) {
    if (self->selected_ != nullptr) {
      self->selected_->on_stop();
    }
    self->selected_ = nullptr;
  }
  if ((msg & TWI_COND_START) != 0) {
    // The address byte (after a start or a repeated start).
    I2cSlave* s = self->slaves_[sla >> 1];
    self->selected_ = nullptr;
    if (s != nullptr && s->on_start((sla & 1U) != 0)) {
      self->selected_ = s;
      self->selected_sla_ = sla;
      avr_raise_irq(self->twi_in_, avr_twi_irq_msg(TWI_COND_ACK, sla, 1));
    }
    return;
  }
  if (self->selected_ == nullptr) {
    return;  // no reply: the master sees a NACK
  }
  if ((msg & TWI_COND_WRITE) != 0) {
    const bool ack = self->selected_->on_write(data);
    avr_raise_irq(self->twi_in_, avr_twi_irq_msg(TWI_COND_ACK, self->selected_sla_, ack ? 1 : 0));
  } else if ((msg & TWI_COND_READ) != 0) {
    const std::uint8_t b = self->selected_->on_read();
    avr_raise_irq(self->twi_in_, avr_twi_irq_msg(TWI_COND_READ, self->selected_sla_, b));
  }
}

}  // namespace swingspin::sim
