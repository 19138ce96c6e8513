#include "swingspin/drivers/dynamixel_protocol.hpp"

#include <algorithm>
#include <cstring>

namespace swingspin::drivers::dynamixel {
namespace {

constexpr std::array<std::uint8_t, 4> kHeader = {0xFF, 0xFF, 0xFD, 0x00};
constexpr std::uint8_t kStuffByte = 0xFD;

// Table of the MSB-first CRC-16 with polynomial 0x8005: entry i is the CRC
// register after shifting the byte i through it (e-Manual, "CRC").
constexpr std::array<std::uint16_t, 256> make_crc_table() noexcept {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    auto crc = static_cast<std::uint16_t>(i << 8U);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000U) != 0
                ? static_cast<std::uint16_t>((static_cast<unsigned>(crc) << 1U) ^ 0x8005U)
                : static_cast<std::uint16_t>(static_cast<unsigned>(crc) << 1U);
    }
    t[i] = crc;
  }
  return t;
}
constexpr std::array<std::uint16_t, 256> kCrcTable = make_crc_table();

std::size_t append_names(std::span<char> out, std::uint16_t bits, unsigned bit_count,
                         std::string_view (*name_of)(unsigned)) noexcept {
  if (out.empty()) {
    return 0;
  }
  std::size_t n = 0;
  auto append = [&](std::string_view s) noexcept {
    const std::size_t room = out.size() - 1 - n;
    const std::size_t k = std::min(s.size(), room);
    std::memcpy(out.data() + n, s.data(), k);
    n += k;
  };
  if (bits == 0) {
    append("none");
  }
  bool first = true;
  for (unsigned bit = 0; bit < bit_count; ++bit) {
    if ((bits & (1U << bit)) == 0) {
      continue;
    }
    if (!first) {
      append(", ");
    }
    first = false;
    const std::string_view name = name_of(bit);
    if (name.empty()) {
      const std::array<char, 1> digit = {static_cast<char>('0' + bit)};
      append("undefined bit ");
      append(std::string_view(digit.data(), 1));
    } else {
      append(name);
    }
  }
  out[n] = '\0';
  return n;
}

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) noexcept {
  for (const std::uint8_t b : bytes) {
    const auto i = static_cast<std::uint8_t>((crc >> 8U) ^ b);
    crc = static_cast<std::uint16_t>((crc << 8U) ^ kCrcTable[i]);
  }
  return crc;
}

InstructionWriter::InstructionWriter(std::span<std::uint8_t> out, std::uint8_t id,
                                     std::uint8_t instruction_byte) noexcept
    : out_(out) {
  for (const std::uint8_t h : kHeader) {
    put(h);
  }
  put(id);
  put(0);  // LEN, filled in by finish()
  put(0);
  put(instruction_byte);
}

void InstructionWriter::put(std::uint8_t byte) noexcept {
  if (size_ >= out_.size()) {
    ok_ = false;
    return;
  }
  out_[size_++] = byte;
}

void InstructionWriter::u8(std::uint8_t value) noexcept {
  put(value);
  // "Byte Stuffing": FF FF FD in the payload is sent as FF FF FD FD.
  if (value == 0xFF) {
    ++ff_run_;
  } else if (value == kStuffByte && ff_run_ >= 2) {
    put(kStuffByte);
    ff_run_ = 0;
  } else {
    ff_run_ = 0;
  }
}

void InstructionWriter::u16(std::uint16_t value) noexcept {
  u8(static_cast<std::uint8_t>(value & 0xFFU));
  u8(static_cast<std::uint8_t>(value >> 8U));
}

void InstructionWriter::u32(std::uint32_t value) noexcept {
  for (unsigned shift = 0; shift < 32; shift += 8) {
    u8(static_cast<std::uint8_t>((value >> shift) & 0xFFU));
  }
}

std::optional<std::size_t> InstructionWriter::finish() noexcept {
  // LEN: INST + parameters (stuffed) + 2 CRC bytes.
  const std::size_t len = size_ - kPrefixBytes + 2;
  if (!ok_ || len > 0xFFFF || size_ + 2 > out_.size()) {
    return std::nullopt;
  }
  out_[5] = static_cast<std::uint8_t>(len & 0xFFU);
  out_[6] = static_cast<std::uint8_t>(len >> 8U);
  const std::uint16_t crc = crc16(out_.first(size_));
  out_[size_++] = static_cast<std::uint8_t>(crc & 0xFFU);
  out_[size_++] = static_cast<std::uint8_t>(crc >> 8U);
  return size_;
}

std::optional<std::size_t> encode_ping(std::uint8_t id, std::span<std::uint8_t> out) noexcept {
  if (id > kMaxId && id != kBroadcastId) {
    return std::nullopt;
  }
  InstructionWriter w(out, id, instruction::kPing);
  return w.finish();
}

std::optional<std::size_t> encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length,
                                       std::span<std::uint8_t> out) noexcept {
  if (id > kMaxId || length == 0) {
    return std::nullopt;
  }
  InstructionWriter w(out, id, instruction::kRead);
  w.u16(address);
  w.u16(length);
  return w.finish();
}

std::optional<std::size_t> encode_write(std::uint8_t id, std::uint16_t address,
                                        std::span<const std::uint8_t> data,
                                        std::span<std::uint8_t> out) noexcept {
  if ((id > kMaxId && id != kBroadcastId) || data.empty()) {
    return std::nullopt;
  }
  InstructionWriter w(out, id, instruction::kWrite);
  w.u16(address);
  for (const std::uint8_t b : data) {
    w.u8(b);
  }
  return w.finish();
}

std::optional<std::size_t> encode_sync_read(std::uint16_t address, std::uint16_t length,
                                            std::span<const std::uint8_t> ids,
                                            std::span<std::uint8_t> out) noexcept {
  if (ids.empty() || length == 0) {
    return std::nullopt;
  }
  InstructionWriter w(out, kBroadcastId, instruction::kSyncRead);
  w.u16(address);
  w.u16(length);
  for (const std::uint8_t id : ids) {
    if (id > kMaxId) {
      return std::nullopt;
    }
    w.u8(id);
  }
  return w.finish();
}

std::optional<std::size_t> encode_sync_write(std::uint16_t address, std::uint16_t length,
                                             std::span<const std::uint8_t> ids,
                                             std::span<const std::uint8_t> data,
                                             std::span<std::uint8_t> out) noexcept {
  if (ids.empty() || length == 0 || data.size() != ids.size() * length) {
    return std::nullopt;
  }
  InstructionWriter w(out, kBroadcastId, instruction::kSyncWrite);
  w.u16(address);
  w.u16(length);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] > kMaxId) {
      return std::nullopt;
    }
    w.u8(ids[i]);
    for (const std::uint8_t b : data.subspan(i * length, length)) {
      w.u8(b);
    }
  }
  return w.finish();
}

std::optional<std::size_t> encode_reboot(std::uint8_t id, std::span<std::uint8_t> out) noexcept {
  if (id > kMaxId && id != kBroadcastId) {
    return std::nullopt;
  }
  InstructionWriter w(out, id, instruction::kReboot);
  return w.finish();
}

std::string_view status_error_name(std::uint8_t number) noexcept {
  switch (number) {
    case 0:
      return "none";
    case status_error::kResultFail:
      return "result fail";
    case status_error::kInstruction:
      return "instruction error";
    case status_error::kCrc:
      return "CRC error";
    case status_error::kDataRange:
      return "data range error";
    case status_error::kDataLength:
      return "data length error";
    case status_error::kDataLimit:
      return "data limit error";
    case status_error::kAccess:
      return "access error";
    default:
      return "unknown error";
  }
}

// --- StatusParser -----------------------------------------------------------

void StatusParser::append(std::span<const std::uint8_t> bytes) noexcept {
  if (bytes.size() > kCapacity) {
    discarded_ += bytes.size() - kCapacity;
    bytes = bytes.last(kCapacity);
  }
  if (size_ + bytes.size() > kCapacity) {
    const std::size_t excess = size_ + bytes.size() - kCapacity;
    discarded_ += excess;
    drop(excess);
  }
  std::copy(bytes.begin(), bytes.end(), buf_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += bytes.size();
}

void StatusParser::drop(std::size_t n) noexcept {
  n = std::min(n, size_);
  std::memmove(buf_.data(), buf_.data() + n, size_ - n);
  size_ -= n;
}

void StatusParser::reject(Rejection why) noexcept {
  ++rejected_;
  if (why == Rejection::bad_crc) {
    ++crc_rejected_;
  }
  last_rejection_ = why;
  ++discarded_;
  drop(1);
}

void StatusParser::sync_to_header() noexcept {
  // The first position where the buffered bytes agree with the header for
  // as far as they go.
  std::size_t i = 0;
  for (; i < size_; ++i) {
    const std::size_t k = std::min(kHeader.size(), size_ - i);
    if (std::equal(kHeader.begin(), kHeader.begin() + static_cast<std::ptrdiff_t>(k),
                   buf_.begin() + static_cast<std::ptrdiff_t>(i))) {
      break;
    }
  }
  discarded_ += i;
  drop(i);
}

std::optional<StatusPacket> StatusParser::next() noexcept {
  for (;;) {
    sync_to_header();
    if (size_ < kPrefixBytes) {
      return std::nullopt;
    }
    const std::size_t len =
        static_cast<std::size_t>(buf_[5]) | (static_cast<std::size_t>(buf_[6]) << 8U);
    if (len < 3) {  // an instruction packet's minimum: INST and the CRC
      reject(Rejection::bad_length);
      continue;
    }
    if (len > kMaxLength) {
      reject(Rejection::too_long);
      continue;
    }
    const std::size_t total = kPrefixBytes + len;
    if (size_ < total) {
      return std::nullopt;
    }
    const std::size_t crc_at = total - 2;
    const auto sent_crc = static_cast<std::uint16_t>(buf_[crc_at] | (buf_[crc_at + 1] << 8U));
    if (crc16(std::span(buf_.data(), crc_at)) != sent_crc) {
      reject(Rejection::bad_crc);
      continue;
    }
    // Unstuff INST..parameters; FF FF FD must be followed by the stuffed FD.
    std::size_t m = 0;
    int ff_run = 0;
    bool expect_stuff = false;
    bool stuffing_ok = true;
    for (std::size_t i = kPrefixBytes; i < crc_at; ++i) {
      const std::uint8_t b = buf_[i];
      if (expect_stuff) {
        if (b != kStuffByte) {
          stuffing_ok = false;
          break;
        }
        expect_stuff = false;
        continue;
      }
      unstuffed_[m++] = b;
      if (b == 0xFF) {
        ++ff_run;
      } else if (b == kStuffByte && ff_run >= 2) {
        expect_stuff = true;
        ff_run = 0;
      } else {
        ff_run = 0;
      }
    }
    if (!stuffing_ok || expect_stuff) {
      reject(Rejection::bad_stuffing);
      continue;
    }
    if (unstuffed_[0] != instruction::kStatus) {
      ++skipped_;
      drop(total);
      continue;
    }
    if (m < 2) {
      reject(Rejection::bad_length);
      continue;
    }
    if (buf_[4] > kMaxId) {
      reject(Rejection::bad_id);
      continue;
    }
    StatusPacket p;
    p.id = buf_[4];
    p.error = unstuffed_[1];
    p.params = std::span<const std::uint8_t>(unstuffed_.data() + 2, m - 2);
    drop(total);
    return p;
  }
}

std::size_t StatusParser::min_bytes_needed() const noexcept {
  if (size_ < kPrefixBytes) {
    return std::max<std::size_t>(kMinStatusBytes - size_, 1);
  }
  const std::size_t len =
      static_cast<std::size_t>(buf_[5]) | (static_cast<std::size_t>(buf_[6]) << 8U);
  const std::size_t total = kPrefixBytes + len;
  return total > size_ ? total - size_ : 1;
}

// --- X-series names -------------------------------------------------------

namespace xseries {

std::string_view hardware_error_bit_name(unsigned bit) noexcept {
  switch (bit) {
    case 0:
      return "input voltage error";
    case 2:
      return "overheating error";
    case 3:
      return "motor encoder error";
    case 4:
      return "electrical shock error";
    case 5:
      return "overload error";
    default:
      return {};
  }
}

std::size_t format_hardware_errors(std::uint8_t bits, std::span<char> out) noexcept {
  return append_names(out, bits, 8, &hardware_error_bit_name);
}

std::string describe_hardware_errors(std::uint8_t bits) {
  std::array<char, 160> buf{};
  const std::size_t n = format_hardware_errors(bits, buf);
  return {buf.data(), n};
}

std::string_view operating_mode_name(std::uint8_t mode) noexcept {
  switch (mode) {
    case 0:
      return "current control";
    case 1:
      return "velocity control";
    case 3:
      return "position control";
    case 4:
      return "extended position control";
    case 5:
      return "current-based position control";
    case 16:
      return "PWM control";
    default:
      return "unknown mode";
  }
}

}  // namespace xseries

}  // namespace swingspin::drivers::dynamixel
