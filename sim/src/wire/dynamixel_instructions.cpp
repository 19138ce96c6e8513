// The Protocol 2.0 instructions of the simulated Dynamixel, one function
// each (ROBOTIS e-Manual, "DYNAMIXEL Protocol 2.0": Ping, Read, Write, Reg
// Write, Action, Factory Reset, Reboot, Clear, Control Table Backup, Sync
// Read, Sync Write, Bulk Read, Bulk Write). The rules each follows are in
// dynamixel_device.hpp.
#include <algorithm>
#include <tuple>
#include <utility>

#include "dynamixel_framing.hpp"
#include "dynamixel_table.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"

namespace swingspin::sim::wire {
namespace {

namespace addr = dynamixel_address;

// Instructions ("Instruction").
constexpr std::uint8_t kPing = 0x01;
constexpr std::uint8_t kRead = 0x02;
constexpr std::uint8_t kWrite = 0x03;
constexpr std::uint8_t kRegWrite = 0x04;
constexpr std::uint8_t kAction = 0x05;
constexpr std::uint8_t kFactoryReset = 0x06;
constexpr std::uint8_t kReboot = 0x08;
constexpr std::uint8_t kClear = 0x10;
constexpr std::uint8_t kBackup = 0x20;
constexpr std::uint8_t kSyncRead = 0x82;
constexpr std::uint8_t kSyncWrite = 0x83;
constexpr std::uint8_t kBulkRead = 0x92;
constexpr std::uint8_t kBulkWrite = 0x93;
constexpr std::uint8_t kFastSyncRead = 0x8A;
constexpr std::uint8_t kFastBulkRead = 0x9A;

// Factory Reset options.
constexpr std::uint8_t kResetAll = 0xFF;
constexpr std::uint8_t kResetAllButId = 0x01;
constexpr std::uint8_t kResetAllButIdAndBaud = 0x02;
// The firmware that ignores a broadcast Reset All, and supports Clear.
constexpr std::uint8_t kSafeResetFirmware = 42;
// The firmware that supports Control Table Backup, Fast Sync Read and Fast
// Bulk Read (X430/540 series).
constexpr std::uint8_t kBackupFirmware = 45;
constexpr std::uint8_t kFastReadFirmware = 45;
// Clear's multi-turn reset: option 0x01, then the fixed "DXL\"".
constexpr std::uint8_t kClearParams[5] = {0x01, 0x44, 0x58, 0x4C, 0x22};
// Backup's options, then the fixed "CTRL".
constexpr std::uint8_t kBackupStore = 0x01;
constexpr std::uint8_t kBackupRestore = 0x02;
constexpr std::uint8_t kBackupMagic[4] = {0x43, 0x54, 0x52, 0x4C};

constexpr double kCountsPerTurnInt = 4096.0;

std::uint16_t u16(const std::vector<std::uint8_t>& p, std::size_t i) noexcept {
  return static_cast<std::uint16_t>(p[i] | (p[i + 1] << 8U));
}

}  // namespace

/// One instruction being answered: its targets, the Status Return Level
/// each had when it arrived, and the replies gathered.
struct DynamixelDevice::Exchange {
  Exchange(const dxl_framing::Packet& p, double t) : packet(p), t_s(t) {}

  const dxl_framing::Packet& packet;
  double t_s;
  bool broadcast = false;
  std::vector<Servo*> targets{};
  std::vector<std::pair<const Servo*, std::uint8_t>> levels{};
  std::vector<Reply> replies{};
  /// Bytes to send as they are, with their delays (Fast Sync/Bulk Read).
  std::vector<std::pair<std::vector<std::uint8_t>, double>> sends{};
  bool applied = false;
  bool malformed = false;

  [[nodiscard]] const std::vector<std::uint8_t>& params() const noexcept { return packet.params; }
  [[nodiscard]] std::uint8_t level_before(const Servo* s) const noexcept {
    for (const auto& [servo, l] : levels) {
      if (servo == s) {
        return l;
      }
    }
    return s->table[addr::kStatusReturnLevel];
  }
};

void DynamixelDevice::answer(Exchange& x, Servo* s, std::uint8_t error,
                             std::span<const std::uint8_t> data, std::uint8_t min_level) {
  // Unicast answers only (never to the broadcast id), at the Status Return
  // Level in force when the instruction arrived (a write of the level is
  // answered at the old one).
  if (!x.broadcast && x.level_before(s) >= min_level) {
    x.replies.push_back(Reply{s, status(*s, error, data)});
  }
}

void DynamixelDevice::handle(const dxl_framing::Packet& packet, double t_s, ReplySink& out) {
  if (packet.instruction == dxl_framing::kStatusInstruction) {
    log_.ignored();  // another device's status on a shared line
    return;
  }
  Exchange x(packet, t_s);
  x.broadcast = packet.id == dxl_framing::kBroadcastId;
  if (x.broadcast) {
    x.targets = hearing();
  } else if (Servo* s = find(packet.id); s != nullptr) {
    x.targets.push_back(s);
  }
  if (x.targets.empty()) {
    log_.ignored();  // an id not on this bus (or rebooting)
    return;
  }
  for (Servo* s : x.targets) {
    s->last_instruction_s = t_s;
    x.levels.emplace_back(s, s->table[addr::kStatusReturnLevel]);
  }
  switch (packet.instruction) {
    case kPing:
      on_ping(x);
      break;
    case kRead:
      on_read(x);
      break;
    case kWrite:
      on_write(x, false);
      break;
    case kRegWrite:
      on_write(x, true);
      break;
    case kAction:
      on_action(x);
      break;
    case kFactoryReset:
      on_factory_reset(x);
      break;
    case kReboot:
      on_reboot(x);
      break;
    case kClear:
      on_clear(x);
      break;
    case kBackup:
      on_backup(x);
      break;
    case kSyncRead:
      on_sync_read(x);
      break;
    case kBulkRead:
      on_bulk_read(x);
      break;
    case kSyncWrite:
      on_sync_write(x);
      break;
    case kBulkWrite:
      on_bulk_write(x);
      break;
    case kFastSyncRead:
    case kFastBulkRead:
      on_fast_read(x);
      break;
    default:
      answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 1);
      break;
  }
  if (x.applied) {
    log_.applied(packet.raw);
  } else {
    log_.rejected(x.malformed ? CommandLog::Rejection::malformed : CommandLog::Rejection::invalid);
  }
  send_replies(x.replies, out);
  for (const auto& [bytes, delay_s] : x.sends) {
    out.send(bytes, delay_s);
  }
  follow_line_baud();
}

void DynamixelDevice::on_ping(Exchange& x) {
  for (Servo* s : x.targets) {
    const std::uint8_t data[3] = {s->table[addr::kModelNumber], s->table[addr::kModelNumber + 1],
                                  s->table[addr::kFirmwareVersion]};
    x.replies.push_back(Reply{s, status(*s, 0, data)});  // every level answers Ping
  }
  x.applied = true;
}

void DynamixelDevice::on_read(Exchange& x) {
  if (x.broadcast) {
    return;  // "Read Instructions are not executed when sent to the Broadcast ID"
  }
  Servo* s = x.targets.front();
  if (x.params().size() != 4) {
    answer(x, s, dynamixel_error::kDataLength, {}, 1);
    x.malformed = true;
    return;
  }
  std::vector<std::uint8_t> data;
  const std::uint8_t error = read(*s, u16(x.params(), 0), u16(x.params(), 2), data);
  answer(x, s, error,
         error == 0 ? std::span<const std::uint8_t>(data) : std::span<const std::uint8_t>(), 1);
  x.applied = error == 0;
}

void DynamixelDevice::on_write(Exchange& x, bool registered) {
  if (x.params().size() < 3) {
    for (Servo* s : x.targets) {
      answer(x, s, dynamixel_error::kDataLength, {}, 2);
    }
    x.malformed = true;
    return;
  }
  const std::uint16_t address = u16(x.params(), 0);
  const std::span<const std::uint8_t> data(x.params().data() + 2, x.params().size() - 2);
  for (Servo* s : x.targets) {
    // Checked before anything changes; the status is made before the write
    // takes effect (a new ID answers from the id it was addressed by).
    const std::uint8_t error = write(*s, address, data, false);
    answer(x, s, error, {}, 2);
    if (error == 0) {
      if (registered) {
        s->registered.emplace(address, std::vector<std::uint8_t>(data.begin(), data.end()));
      } else {
        static_cast<void>(write(*s, address, data, true));
      }
      x.applied = true;
    }
  }
}

void DynamixelDevice::on_action(Exchange& x) {
  for (Servo* s : x.targets) {
    std::uint8_t error = dynamixel_error::kInstruction;  // Action without Reg Write
    if (s->registered) {
      const auto [address, data] = *s->registered;
      s->registered.reset();
      error = write(*s, address, data, true);
      x.applied = x.applied || error == 0;
    }
    answer(x, s, error, {}, 2);
  }
}

void DynamixelDevice::on_factory_reset(Exchange& x) {
  const std::uint8_t mode = x.params().size() == 1 ? x.params()[0] : 0;
  const bool valid = mode == kResetAll || mode == kResetAllButId || mode == kResetAllButIdAndBaud;
  for (Servo* s : x.targets) {
    if (valid && x.broadcast && mode == kResetAll &&
        s->table[addr::kFirmwareVersion] >= kSafeResetFirmware) {
      // "Factory Reset (0x06)": a broadcast Reset All is not executed on
      // firmware 42 and later.
      continue;
    }
    answer(x, s, valid ? 0 : dynamixel_error::kDataRange, {}, 2);
    if (valid) {
      factory_reset(*s, mode);
      begin_boot(*s, x.t_s);  // "the device is rebooted"
      x.applied = true;
    }
  }
}

void DynamixelDevice::on_reboot(Exchange& x) {
  for (Servo* s : x.targets) {
    answer(x, s, 0, {}, 2);  // the status goes out before the reboot
    begin_boot(*s, x.t_s);
  }
  x.applied = true;
}

void DynamixelDevice::on_clear(Exchange& x) {
  for (Servo* s : x.targets) {
    if (s->table[addr::kFirmwareVersion] < kSafeResetFirmware) {
      answer(x, s, dynamixel_error::kInstruction, {}, 2);
      continue;
    }
    if (x.params().size() != std::size(kClearParams)) {
      answer(x, s, dynamixel_error::kDataLength, {}, 2);
      x.malformed = true;
      continue;
    }
    if (!std::equal(x.params().begin(), x.params().end(), std::begin(kClearParams))) {
      answer(x, s, dynamixel_error::kDataRange, {}, 2);
      continue;
    }
    refresh(*s);
    if (s->table[addr::kMoving] != 0) {
      answer(x, s, dynamixel_error::kResultFail, {}, 2);  // only while stopped
      continue;
    }
    // Present Position keeps its place within the turn, 0..4095.
    const std::int64_t present = dxl_table::get_signed4(s->table, addr::kPresentPosition);
    const auto turns =
        static_cast<std::int64_t>(std::floor(static_cast<double>(present) / kCountsPerTurnInt));
    const std::int64_t removed = turns * static_cast<std::int64_t>(kCountsPerTurnInt);
    s->cleared_counts += removed;
    dxl_table::set_signed4(s->table, addr::kGoalPosition,
                           dxl_table::get_signed4(s->table, addr::kGoalPosition) - removed);
    refresh(*s);
    update_drive(*s);
    answer(x, s, 0, {}, 2);
    x.applied = true;
  }
}

void DynamixelDevice::on_backup(Exchange& x) {
  for (Servo* s : x.targets) {
    if (s->table[addr::kFirmwareVersion] < kBackupFirmware) {
      answer(x, s, dynamixel_error::kInstruction, {}, 2);
      continue;
    }
    if (x.params().size() != 5) {
      answer(x, s, dynamixel_error::kDataLength, {}, 2);
      x.malformed = true;
      continue;
    }
    const std::uint8_t option = x.params()[0];
    if ((option != kBackupStore && option != kBackupRestore) ||
        !std::equal(x.params().begin() + 1, x.params().end(), std::begin(kBackupMagic))) {
      answer(x, s, dynamixel_error::kDataRange, {}, 2);
      continue;
    }
    if (s->table[addr::kTorqueEnable] != 0 || (option == kBackupRestore && !s->backup)) {
      answer(x, s, dynamixel_error::kResultFail, {}, 2);  // torque on, or nothing to restore
      continue;
    }
    answer(x, s, 0, {}, 2);
    if (option == kBackupStore) {
      s->backup = s->table;
    } else {
      // EEPROM from the backup, then a reboot (the RAM items come back at
      // boot when Startup Configuration asks for it).
      for (std::uint16_t a = 0; a < addr::kTorqueEnable; ++a) {
        const dxl_table::Item* it = dxl_table::item_covering(a);
        if (it != nullptr && it->writable) {
          s->table[a] = (*s->backup)[a];
        }
      }
      begin_boot(*s, x.t_s);
    }
    x.applied = true;
  }
}

void DynamixelDevice::on_sync_read(Exchange& x) {
  if (!x.broadcast) {
    answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 1);
    return;
  }
  const std::vector<std::uint8_t>& p = x.params();
  if (p.size() < 5) {
    x.malformed = true;
    return;
  }
  for (std::size_t i = 4; i < p.size(); ++i) {
    Servo* s = find(p[i]);
    if (s == nullptr || s->table[addr::kStatusReturnLevel] < 1) {
      continue;
    }
    std::vector<std::uint8_t> data;
    const std::uint8_t error = read(*s, u16(p, 0), u16(p, 2), data);
    x.replies.push_back(
        Reply{s, status(*s, error, error == 0 ? data : std::vector<std::uint8_t>())});
    x.applied = x.applied || error == 0;
  }
}

void DynamixelDevice::on_bulk_read(Exchange& x) {
  if (!x.broadcast) {
    answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 1);
    return;
  }
  const std::vector<std::uint8_t>& p = x.params();
  if (p.empty() || p.size() % 5 != 0) {
    x.malformed = true;
    return;
  }
  for (std::size_t i = 0; i < p.size(); i += 5) {
    Servo* s = find(p[i]);
    if (s == nullptr || s->table[addr::kStatusReturnLevel] < 1) {
      continue;
    }
    std::vector<std::uint8_t> data;
    const std::uint8_t error = read(*s, u16(p, i + 1), u16(p, i + 3), data);
    x.replies.push_back(
        Reply{s, status(*s, error, error == 0 ? data : std::vector<std::uint8_t>())});
    x.applied = x.applied || error == 0;
  }
}

void DynamixelDevice::on_fast_read(Exchange& x) {
  // "Fast Sync Read (0x8A)" and Fast Bulk Read (0x9A): the listed servos
  // build one status packet between them. It has the broadcast id and a
  // length covering every listed servo; each servo adds its error, its id,
  // its data and the CRC of the packet so far (the first servo's error is
  // where a status packet has it; the last servo's CRC ends the packet).
  // No byte stuffing.
  if (!x.broadcast) {
    answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 1);
    return;
  }
  const std::vector<std::uint8_t>& p = x.params();
  const bool bulk = x.packet.instruction == kFastBulkRead;
  std::vector<std::tuple<std::uint8_t, std::uint16_t, std::uint16_t>> reads;
  if (bulk) {
    if (p.empty() || p.size() % 5 != 0) {
      x.malformed = true;
      return;
    }
    for (std::size_t i = 0; i < p.size(); i += 5) {
      reads.emplace_back(p[i], u16(p, i + 1), u16(p, i + 3));
    }
  } else {
    if (p.size() < 5) {
      x.malformed = true;
      return;
    }
    for (std::size_t i = 4; i < p.size(); ++i) {
      reads.emplace_back(p[i], u16(p, 0), u16(p, 2));
    }
  }
  // A firmware without the instruction answers nothing to a broadcast.
  for (const auto& [id, address, length] : reads) {
    const Servo* s = find(id);
    if (s != nullptr && s->table[addr::kFirmwareVersion] < kFastReadFirmware) {
      return;
    }
  }
  // The length: instruction, then per servo error, id, data, and 2 CRC
  // bytes (the last servo's is the packet's).
  std::size_t length = 1;
  for (const auto& [id, address, length_i] : reads) {
    length += 2 + length_i + 2;
  }
  std::vector<std::uint8_t> packet = {0xFF,
                                      0xFF,
                                      0xFD,
                                      0x00,
                                      dxl_framing::kBroadcastId,
                                      static_cast<std::uint8_t>(length & 0xFFU),
                                      static_cast<std::uint8_t>(length >> 8U),
                                      dxl_framing::kStatusInstruction};
  const auto put_crc = [&packet](std::vector<std::uint8_t>& part) {
    const std::uint16_t crc = dynamixel_crc16(packet);
    for (const std::uint8_t b :
         {static_cast<std::uint8_t>(crc & 0xFFU), static_cast<std::uint8_t>(crc >> 8U)}) {
      part.push_back(b);
      packet.push_back(b);
    }
  };
  double at_s = 0.0;
  for (std::size_t k = 0; k < reads.size(); ++k) {
    const auto& [id, address, length_k] = reads[k];
    Servo* s = find(id);
    if (s == nullptr || s->table[addr::kStatusReturnLevel] < 1) {
      // A listed servo that does not answer: its part is missing and the
      // packet comes up short (the next servo waits for it).
      break;
    }
    std::vector<std::uint8_t> data;
    const std::uint8_t error = read(*s, address, length_k, data);
    data.resize(length_k, 0);  // an error still sends its share (zeros: the model's choice)
    std::vector<std::uint8_t> part;
    if (k == 0) {
      part = packet;  // the first servo sends the header
      at_s = reply_delay_s(*s);
    }
    for (const std::uint8_t b : {status_error(*s, error), s->table[addr::kId]}) {
      part.push_back(b);
      packet.push_back(b);
    }
    for (const std::uint8_t b : data) {
      part.push_back(b);
      packet.push_back(b);
    }
    put_crc(part);  // of the packet so far: the last servo's ends it
    // The next servo follows at once (the e-Manual gives no gap: the
    // model's reading).
    x.sends.emplace_back(part, at_s);
    at_s += static_cast<double>(part.size()) * byte_time_s();
    x.applied = x.applied || error == 0;
  }
}

void DynamixelDevice::on_sync_write(Exchange& x) {
  if (!x.broadcast) {
    answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 2);
    return;
  }
  const std::vector<std::uint8_t>& p = x.params();
  const std::size_t length = p.size() >= 4 ? u16(p, 2) : 0;
  if (length == 0 || p.size() == 4 || (p.size() - 4) % (1 + length) != 0) {
    x.malformed = true;
    return;
  }
  for (std::size_t i = 4; i < p.size(); i += 1 + length) {
    Servo* s = find(p[i]);
    const std::span<const std::uint8_t> data(p.data() + i + 1, length);
    if (s != nullptr && write(*s, u16(p, 0), data, false) == 0) {
      static_cast<void>(write(*s, u16(p, 0), data, true));
      x.applied = true;
    }
  }
}

void DynamixelDevice::on_bulk_write(Exchange& x) {
  if (!x.broadcast) {
    answer(x, x.targets.front(), dynamixel_error::kInstruction, {}, 2);
    return;
  }
  // (id, address, data) per servo; the whole packet is parsed before any
  // of it is applied.
  const std::vector<std::uint8_t>& p = x.params();
  std::vector<std::tuple<std::uint8_t, std::uint16_t, std::span<const std::uint8_t>>> writes;
  std::size_t i = 0;
  while (i + 5 <= p.size()) {
    const std::size_t length = u16(p, i + 3);
    if (length == 0 || i + 5 + length > p.size()) {
      break;
    }
    writes.emplace_back(p[i], u16(p, i + 1),
                        std::span<const std::uint8_t>(p.data() + i + 5, length));
    i += 5 + length;
  }
  if (i != p.size() || writes.empty()) {
    x.malformed = true;
    return;
  }
  for (const auto& [id, address, data] : writes) {
    Servo* s = find(id);
    if (s != nullptr && write(*s, address, data, false) == 0) {
      static_cast<void>(write(*s, address, data, true));
      x.applied = true;
    }
  }
}

}  // namespace swingspin::sim::wire
