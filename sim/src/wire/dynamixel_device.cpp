// The simulated Dynamixel servos: set-up, the servo model, reads and writes
// of the control table. References: ROBOTIS e-Manual, "DYNAMIXEL Protocol
// 2.0" and "XL430-W250" (control table, hardware error status, Bus
// Watchdog, Indirect Address). The instructions are in
// dynamixel_instructions.cpp, the framing in dynamixel_framing.cpp, the
// table in dynamixel_table.cpp.
#include "swingspin/sim/wire/dynamixel_device.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "dynamixel_framing.hpp"
#include "dynamixel_table.hpp"

namespace swingspin::sim::wire {
namespace {

namespace addr = dynamixel_address;
namespace tbl = dxl_table;

constexpr std::uint8_t kMaxId = 252;
constexpr double kReturnDelayUnitS = 2e-6;
constexpr double kWatchdogUnitS = 0.020;
constexpr std::uint8_t kWatchdogTripped = 0xFF;  // -1
constexpr double kVelocityUnitRpm = 0.229;
constexpr double kCountsPerTurn = 4096.0;
constexpr double kVelocityWindowS = 0.010;
// Startup Configuration (60) bits.
constexpr std::uint8_t kStartupTorqueOn = 0x01;
constexpr std::uint8_t kStartupRamRestore = 0x02;

Error config_error(const std::string& what) {
  return Error{ErrorCode::out_of_range, "Dynamixel: " + what};
}

bool is_goal(std::uint16_t item_address) noexcept {
  return item_address == addr::kGoalPwm || item_address == addr::kGoalVelocity ||
         item_address == addr::kGoalPosition;
}

}  // namespace

// --- set-up ----------------------------------------------------------------

Result<std::unique_ptr<DynamixelDevice>> DynamixelDevice::create(
    SimServoBus& bus, const DynamixelDeviceConfig& config) {
  if (!dynamixel_baud(config.baud_index)) {
    return config_error("baud_index must lie in 0..7, got " + std::to_string(config.baud_index));
  }
  if (config.return_delay > 254) {
    return config_error("return_delay must lie in 0..254, got " +
                        std::to_string(config.return_delay));
  }
  for (double d : {config.processing_delay_s, config.overload_delay_s, config.packet_timeout_s}) {
    if (!std::isfinite(d) || d < 0.0) {
      return config_error(
          "processing_delay_s, overload_delay_s and packet_timeout_s must be finite and >= 0");
    }
  }
  if (!std::isfinite(config.boot_time_s) || config.boot_time_s < 0.0 || config.boot_time_s > 10.0) {
    return config_error("boot_time_s must lie in [0, 10] s, got " +
                        std::to_string(config.boot_time_s));
  }
  const RigDescription& rig = bus.rig();
  bool any = false;
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& servo = rig.joints[j].servo;
    if (servo.bus != BusKind::dynamixel) {
      continue;
    }
    any = true;
    const std::string label = "joint " + std::to_string(j + 1) + " (" + rig.joints[j].name + ")";
    if (servo.channel < 0 || servo.channel > kMaxId) {
      return config_error(label + ": id must lie in 0..252, got " + std::to_string(servo.channel));
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (rig.joints[k].servo.bus == BusKind::dynamixel &&
          rig.joints[k].servo.channel == servo.channel) {
        return config_error(label + ": id " + std::to_string(servo.channel) + " is also joint " +
                            std::to_string(k + 1) + "'s");
      }
    }
  }
  if (!any) {
    return config_error("rig " + rig.name + " has no joint on a Dynamixel bus");
  }
  // The constructor is private: make_unique cannot reach it.
  return std::unique_ptr<DynamixelDevice>(new DynamixelDevice(bus, config));
}

DynamixelDevice::DynamixelDevice(SimServoBus& bus, const DynamixelDeviceConfig& config)
    : config_(config),
      drive_(bus),
      line_baud_index_(config.baud_index),
      parser_(std::make_unique<dxl_framing::PacketParser>()),
      last_byte_s_(bus.clock().now_s()),
      now_s_(last_byte_s_) {
  const RigDescription& rig = bus.rig();
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& servo = rig.joints[j].servo;
    if (servo.bus != BusKind::dynamixel) {
      continue;
    }
    Servo s;
    s.joint = j;
    tbl::set_factory(s.table);
    tbl::set(s.table, addr::kModelNumber, 2, config.model_number);
    s.table[addr::kFirmwareVersion] = config.firmware_version;
    s.table[addr::kId] = static_cast<std::uint8_t>(servo.channel);
    s.table[addr::kBaudRate] = config.baud_index;
    s.table[addr::kReturnDelayTime] = config.return_delay;
    const auto lo = static_cast<std::int64_t>(std::ceil(std::max(0.0, servo.min_units)));
    const auto hi = static_cast<std::int64_t>(std::floor(std::min(4095.0, servo.max_units)));
    tbl::set_signed4(s.table, addr::kMinPositionLimit, lo);
    tbl::set_signed4(s.table, addr::kMaxPositionLimit, hi);
    s.last_instruction_s = now_s_;
    servos_.push_back(s);
  }
  std::sort(servos_.begin(), servos_.end(),
            [](const Servo& a, const Servo& b) { return a.table[addr::kId] < b.table[addr::kId]; });
  for (Servo& s : servos_) {
    hold_where_it_stands(s);
  }
}

DynamixelDevice::~DynamixelDevice() = default;

int DynamixelDevice::baud() const noexcept {
  return dynamixel_baud(line_baud_index_).value_or(57600);
}

double DynamixelDevice::byte_time_s() const noexcept {
  return 10.0 / static_cast<double>(baud());
}

double DynamixelDevice::reply_delay_s(const Servo& s) const noexcept {
  return kReturnDelayUnitS * static_cast<double>(s.table[addr::kReturnDelayTime]) +
         config_.processing_delay_s;
}

std::vector<std::size_t> DynamixelDevice::joints() const {
  std::vector<std::size_t> out;
  for (const Servo& s : servos_) {
    out.push_back(s.joint);
  }
  return out;
}

std::optional<std::uint32_t> DynamixelDevice::item(std::size_t joint, std::uint16_t address,
                                                   std::size_t size) const noexcept {
  if (size != 1 && size != 2 && size != 4) {
    return std::nullopt;
  }
  for (const Servo& s : servos_) {
    if (s.joint == joint) {
      if (address + size > addr::kTableSize) {
        return std::nullopt;
      }
      std::uint32_t v = 0;
      for (std::size_t i = 0; i < size; ++i) {
        v |= static_cast<std::uint32_t>(byte_at(s, static_cast<std::uint16_t>(address + i)))
             << (8U * i);
      }
      return v;
    }
  }
  return std::nullopt;
}

bool DynamixelDevice::booting(std::size_t joint) const noexcept {
  return std::any_of(servos_.begin(), servos_.end(), [joint](const Servo& s) {
    return s.joint == joint && s.booting_until_s.has_value();
  });
}

bool DynamixelDevice::set_stalled(std::size_t joint, bool stalled) noexcept {
  for (Servo& s : servos_) {
    if (s.joint == joint) {
      drive_.set_stalled(joint, stalled);
      s.straining_since_s.reset();
      drive_.flush();
      return true;
    }
  }
  return false;
}

bool DynamixelDevice::inject_hardware_error(std::size_t joint, std::uint8_t bits) noexcept {
  for (Servo& s : servos_) {
    if (s.joint == joint) {
      latch_hardware_error(s, bits);
      return true;
    }
  }
  return false;
}

// --- the servo model ---------------------------------------------------------

void DynamixelDevice::refresh(Servo& s) noexcept {
  const SimServoBus& bus = drive_.bus();
  const double actual = bus.actual_units()[s.joint];
  const double before = bus.actual_units_at(now_s_ - kVelocityWindowS)[s.joint];
  const std::int64_t homing = tbl::get_signed4(s.table, addr::kHomingOffset);
  const std::int64_t present = std::llround(actual) + homing - s.cleared_counts;
  tbl::set_signed4(s.table, addr::kPresentPosition, present);
  const double rpm = (actual - before) / kVelocityWindowS * 60.0 / kCountsPerTurn;
  const std::int64_t velocity = std::llround(rpm / kVelocityUnitRpm);
  tbl::set_signed4(s.table, addr::kPresentVelocity, velocity);
  const std::int64_t goal = tbl::get_signed4(s.table, addr::kGoalPosition);
  const bool torque = s.table[addr::kTorqueEnable] != 0;
  const bool driven = torque && tbl::position_controlled(s.table[addr::kOperatingMode]);
  const bool arrived = !driven || std::llabs(goal - present) <= 1;
  const auto threshold = static_cast<std::int64_t>(tbl::get(s.table, addr::kMovingThreshold, 4));
  const bool moving = std::llabs(velocity) > threshold || (!arrived && !drive_.stalled(s.joint));
  s.table[addr::kMoving] = moving ? 1 : 0;
  s.table[addr::kMovingStatus] =
      static_cast<std::uint8_t>((arrived ? 0x01U : 0x00U) | (moving ? 0x02U : 0x00U));
  const auto tick_ms = static_cast<std::int64_t>(std::floor(now_s_ * 1000.0));
  tbl::set(s.table, addr::kRealtimeTick, 2, static_cast<std::uint32_t>(tick_ms % 32768));
  s.table[addr::kRegisteredInstruction] = s.registered ? 1 : 0;
  s.table[addr::kBackupReady] = s.backup ? 1 : 0;
  tbl::set_signed4(s.table, addr::kPositionTrajectory, goal);
  tbl::set_signed4(s.table, addr::kVelocityTrajectory, 0);
}

void DynamixelDevice::hold_where_it_stands(Servo& s) noexcept {
  refresh(s);
  tbl::set_signed4(s.table, addr::kGoalPosition, tbl::get_signed4(s.table, addr::kPresentPosition));
  update_drive(s);
}

void DynamixelDevice::update_drive(Servo& s) noexcept {
  const bool torque = s.table[addr::kTorqueEnable] != 0;
  if (torque && !s.booting_until_s && tbl::position_controlled(s.table[addr::kOperatingMode])) {
    const std::int64_t goal = tbl::get_signed4(s.table, addr::kGoalPosition) -
                              tbl::get_signed4(s.table, addr::kHomingOffset) + s.cleared_counts;
    drive_.drive(s.joint, static_cast<double>(goal));
  } else {
    drive_.release(s.joint);
  }
  drive_.flush();
}

void DynamixelDevice::latch_hardware_error(Servo& s, std::uint8_t bits) noexcept {
  s.table[addr::kHardwareErrorStatus] =
      static_cast<std::uint8_t>(s.table[addr::kHardwareErrorStatus] | bits);
  if ((bits & s.table[addr::kShutdown]) != 0U) {
    // Shutdown: the torque goes off and stays off until Reboot.
    s.table[addr::kTorqueEnable] = 0;
    update_drive(s);
  }
}

void DynamixelDevice::begin_boot(Servo& s, double t_s) noexcept {
  // Rebooting: limp and deaf until the boot time has passed.
  s.table[addr::kTorqueEnable] = 0;
  s.booting_until_s = t_s + config_.boot_time_s;
  s.registered.reset();
  s.straining_since_s.reset();
  update_drive(s);
  if (config_.boot_time_s == 0.0) {
    finish_boot(s);
  }
}

void DynamixelDevice::finish_boot(Servo& s) noexcept {
  s.booting_until_s.reset();
  // The RAM area comes back at its defaults (Hardware Error Status too),
  // or restored from the backup when Startup Configuration says so.
  tbl::set_factory_from(s.table, addr::kTorqueEnable);
  const std::uint8_t startup = s.table[addr::kStartupConfiguration];
  if ((startup & kStartupRamRestore) != 0 && s.backup) {
    for (std::uint16_t a = addr::kTorqueEnable; a < addr::kTableSize; ++a) {
      if (tbl::backed_up(a)) {
        s.table[a] = (*s.backup)[a];
      }
    }
  }
  s.cleared_counts = 0;
  s.last_instruction_s = now_s_;
  if ((startup & kStartupTorqueOn) != 0) {
    s.table[addr::kTorqueEnable] = 1;
  }
  hold_where_it_stands(s);
}

void DynamixelDevice::factory_reset(Servo& s, std::uint8_t mode) noexcept {
  const std::uint8_t id = s.table[addr::kId];
  const std::uint8_t baud = s.table[addr::kBaudRate];
  for (const tbl::Item* it = tbl::items_begin(); it != tbl::items_end(); ++it) {
    if (tbl::in_eeprom(it->address) && it->writable) {
      tbl::set(s.table, it->address, it->size, it->factory);
    }
  }
  if (mode == 0x01 || mode == 0x02) {
    s.table[addr::kId] = id;
  }
  if (mode == 0x02) {
    s.table[addr::kBaudRate] = baud;
  }
}

void DynamixelDevice::follow_line_baud() noexcept {
  const std::uint8_t first = servos_.front().table[addr::kBaudRate];
  const bool agree = std::all_of(servos_.begin(), servos_.end(), [first](const Servo& s) {
    return s.table[addr::kBaudRate] == first;
  });
  if (agree) {
    line_baud_index_ = first;
  }
}

// --- reads and writes -----------------------------------------------------------

std::uint8_t DynamixelDevice::byte_at(const Servo& s, std::uint16_t address) const noexcept {
  if (const std::optional<std::uint16_t> ia = tbl::indirect_address_item(address)) {
    // Indirect Data: the byte its Indirect Address holds (one level).
    const auto target = static_cast<std::uint16_t>(tbl::get(s.table, *ia, 2));
    return target < addr::kTableSize ? s.table[target] : 0;
  }
  return s.table[address];
}

std::uint8_t DynamixelDevice::read(Servo& s, std::uint16_t address, std::uint16_t length,
                                   std::vector<std::uint8_t>& data) noexcept {
  if (length == 0) {
    return dynamixel_error::kDataLength;
  }
  if (static_cast<std::size_t>(address) + length > addr::kTableSize) {
    return dynamixel_error::kAccess;  // beyond the table: no data
  }
  refresh(s);
  data.resize(length);
  for (std::uint16_t i = 0; i < length; ++i) {
    data[i] = byte_at(s, static_cast<std::uint16_t>(address + i));
  }
  return 0;
}

std::uint8_t DynamixelDevice::resolve_write(const Servo& s, std::uint16_t address,
                                            std::span<const std::uint8_t> data,
                                            std::vector<ByteWrite>& out) const {
  if (data.empty()) {
    return dynamixel_error::kDataLength;
  }
  if (static_cast<std::size_t>(address) + data.size() > addr::kTableSize) {
    return dynamixel_error::kAccess;
  }
  out.clear();
  out.reserve(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) {
    auto a = static_cast<std::uint16_t>(address + i);
    if (const std::optional<std::uint16_t> ia = tbl::indirect_address_item(a)) {
      a = static_cast<std::uint16_t>(tbl::get(s.table, *ia, 2));
    }
    out.push_back(ByteWrite{a, data[i]});
  }
  return 0;
}

std::uint8_t DynamixelDevice::check_write(const Servo& s,
                                          std::span<const ByteWrite> bytes) const noexcept {
  // The table as it would be after the write, so that checks that look at
  // other items (the goal against the limits) see the new values.
  Table after = s.table;
  for (const ByteWrite& b : bytes) {
    after[b.address] = b.value;
  }
  auto written = [&](std::uint16_t a) {
    return std::any_of(bytes.begin(), bytes.end(),
                       [a](const ByteWrite& b) { return b.address == a; });
  };
  const bool torque = s.table[addr::kTorqueEnable] != 0;
  const bool tripped = s.table[addr::kBusWatchdog] == kWatchdogTripped;
  for (const ByteWrite& b : bytes) {
    const tbl::Item* it = tbl::item_covering(b.address);
    if (it == nullptr) {
      return dynamixel_error::kAccess;  // a gap: no item
    }
    for (std::uint16_t k = 0; k < it->size; ++k) {
      if (!written(static_cast<std::uint16_t>(it->address + k))) {
        return dynamixel_error::kDataLength;  // only part of the item
      }
    }
    if (!it->writable || (tbl::in_eeprom(it->address) && torque)) {
      return dynamixel_error::kAccess;  // read-only, or EEPROM with torque on
    }
    const std::int64_t v = tbl::value_of(after, *it);
    if (it->address == addr::kBusWatchdog && tripped && v != 0) {
      return dynamixel_error::kDataRange;  // only 0 clears a tripped watchdog
    }
    if (v < it->min || v > it->max) {
      return dynamixel_error::kDataRange;
    }
    if (is_goal(it->address) && tripped) {
      return dynamixel_error::kDataRange;  // read-only until the watchdog is cleared
    }
    switch (it->address) {
      case addr::kOperatingMode:
        if (!tbl::operating_mode_supported(v)) {
          return dynamixel_error::kDataRange;
        }
        break;
      case addr::kGoalPwm:
        if (std::llabs(v) > static_cast<std::int64_t>(tbl::get(after, addr::kPwmLimit, 2))) {
          return dynamixel_error::kDataRange;
        }
        break;
      case addr::kGoalVelocity:
        if (std::llabs(v) > static_cast<std::int64_t>(tbl::get(after, addr::kVelocityLimit, 4))) {
          return dynamixel_error::kDataRange;
        }
        break;
      case addr::kTorqueEnable:
        if (v == 1 && (s.table[addr::kHardwareErrorStatus] & s.table[addr::kShutdown]) != 0U) {
          return dynamixel_error::kResultFail;  // shut down until Reboot
        }
        break;
      case addr::kGoalPosition:
        if (after[addr::kOperatingMode] == 3 &&
            (v < tbl::get_signed4(after, addr::kMinPositionLimit) ||
             v > tbl::get_signed4(after, addr::kMaxPositionLimit))) {
          return dynamixel_error::kDataLimit;
        }
        break;
      default:
        break;
    }
  }
  return 0;
}

void DynamixelDevice::apply_write(Servo& s, std::span<const ByteWrite> bytes) noexcept {
  const std::uint8_t mode_before = s.table[addr::kOperatingMode];
  bool drive_changed = false;
  for (const ByteWrite& b : bytes) {
    s.table[b.address] = b.value;
    const tbl::Item* it = tbl::item_covering(b.address);
    const std::uint16_t item = it != nullptr ? it->address : b.address;
    drive_changed = drive_changed || item == addr::kTorqueEnable || item == addr::kGoalPosition ||
                    item == addr::kOperatingMode || item == addr::kHomingOffset;
  }
  if (s.table[addr::kOperatingMode] != mode_before) {
    // Operating Mode(11): a new mode clears the profiles and sets Goal PWM
    // to PWM Limit.
    tbl::set(s.table, addr::kProfileAcceleration, 4, 0);
    tbl::set(s.table, addr::kProfileVelocity, 4, 0);
    tbl::set(s.table, addr::kGoalPwm, 2, tbl::get(s.table, addr::kPwmLimit, 2));
  }
  if (drive_changed) {
    update_drive(s);
  }
}

std::uint8_t DynamixelDevice::write(Servo& s, std::uint16_t address,
                                    std::span<const std::uint8_t> data, bool apply) {
  std::vector<ByteWrite> bytes;
  if (const std::uint8_t e = resolve_write(s, address, data, bytes); e != 0) {
    return e;
  }
  if (const std::uint8_t e = check_write(s, bytes); e != 0) {
    return e;
  }
  if (apply) {
    apply_write(s, bytes);
  }
  return 0;
}

// --- the line ---------------------------------------------------------------------

DynamixelDevice::Servo* DynamixelDevice::find(std::uint8_t id) noexcept {
  for (Servo& s : servos_) {
    if (s.table[addr::kId] == id && s.table[addr::kBaudRate] == line_baud_index_ &&
        !s.booting_until_s) {
      return &s;
    }
  }
  return nullptr;
}

std::vector<DynamixelDevice::Servo*> DynamixelDevice::hearing() noexcept {
  std::vector<Servo*> out;
  for (Servo& s : servos_) {
    if (s.table[addr::kBaudRate] == line_baud_index_ && !s.booting_until_s) {
      out.push_back(&s);
    }
  }
  std::sort(out.begin(), out.end(), [](const Servo* a, const Servo* b) {
    return a->table[addr::kId] < b->table[addr::kId];
  });
  return out;
}

std::uint8_t DynamixelDevice::status_error(const Servo& s, std::uint8_t error) const noexcept {
  const bool alert = s.table[addr::kHardwareErrorStatus] != 0;
  return static_cast<std::uint8_t>(error | (alert ? dynamixel_error::kAlert : 0U));
}

std::vector<std::uint8_t> DynamixelDevice::status(const Servo& s, std::uint8_t error,
                                                  std::span<const std::uint8_t> params) const {
  return dxl_framing::status_packet(s.table[addr::kId], status_error(s, error), params);
}

void DynamixelDevice::send_replies(const std::vector<Reply>& replies, ReplySink& out) {
  // Each servo answers its return delay after the end of the previous
  // answer (the first: after the instruction).
  double at_s = 0.0;
  for (const Reply& r : replies) {
    at_s += reply_delay_s(*r.servo);
    out.send(r.bytes, at_s);
    at_s += static_cast<double>(r.bytes.size()) * byte_time_s();
  }
}

void DynamixelDevice::receive(std::uint8_t byte, double t_s, ReplySink& out) {
  advance(t_s);
  parser_->push(byte);
  last_byte_s_ = t_s;
  parse(t_s, out);
}

void DynamixelDevice::parse(double t_s, ReplySink& out) {
  while (std::optional<dxl_framing::Found> f = parser_->next()) {
    log_.discarded(parser_->take_discarded());
    if (f->kind == dxl_framing::Found::Kind::crc_error) {
      log_.rejected(CommandLog::Rejection::checksum);
      // Answered with the CRC error when the id is one of this bus's
      // servos (never to a broadcast, a status, or at level 0).
      Servo* s = f->packet.id == dxl_framing::kBroadcastId ? nullptr : find(f->packet.id);
      if (s != nullptr && f->packet.instruction != dxl_framing::kStatusInstruction &&
          s->table[addr::kStatusReturnLevel] != 0) {
        send_replies({Reply{s, status(*s, dynamixel_error::kCrc, {})}}, out);
      }
      continue;
    }
    handle(f->packet, t_s, out);
  }
  log_.discarded(parser_->take_discarded());
}

void DynamixelDevice::advance(double t_s) noexcept {
  now_s_ = t_s;
  for (Servo& s : servos_) {
    if (s.booting_until_s && t_s >= *s.booting_until_s) {
      finish_boot(s);
    }
  }
}

void DynamixelDevice::tick(double t_s, ReplySink& out) {
  advance(t_s);
  const double timeout_s = std::max(config_.packet_timeout_s, 20.0 * byte_time_s());
  if (!parser_->empty() && t_s - last_byte_s_ > timeout_s) {
    // The line went quiet inside a packet: give up on it, but look for
    // whole packets behind its header.
    while (!parser_->empty()) {
      parser_->drop_one();
      parse(t_s, out);
    }
  }
  const SimServoBus& bus = drive_.bus();
  for (Servo& s : servos_) {
    if (s.booting_until_s) {
      continue;
    }
    const bool torque = s.table[addr::kTorqueEnable] != 0;
    const std::uint8_t watchdog = s.table[addr::kBusWatchdog];
    if (torque && watchdog > 0 && watchdog != kWatchdogTripped &&
        t_s - s.last_instruction_s >= kWatchdogUnitS * watchdog) {
      // Bus Watchdog(98): the host went quiet. Stop where it stands, clear
      // the profiles, and read -1 until cleared.
      s.table[addr::kBusWatchdog] = kWatchdogTripped;
      tbl::set(s.table, addr::kProfileAcceleration, 4, 0);
      tbl::set(s.table, addr::kProfileVelocity, 4, 0);
      hold_where_it_stands(s);
    }
    if (torque && drive_.stalled(s.joint) &&
        tbl::position_controlled(s.table[addr::kOperatingMode])) {
      const auto commanded =
          static_cast<double>(tbl::get_signed4(s.table, addr::kGoalPosition) -
                              tbl::get_signed4(s.table, addr::kHomingOffset) + s.cleared_counts);
      if (std::abs(commanded - bus.actual_units()[s.joint]) > kStallErrorCounts) {
        if (!s.straining_since_s) {
          s.straining_since_s = t_s;
        } else if (t_s - *s.straining_since_s >= config_.overload_delay_s) {
          s.straining_since_s.reset();
          latch_hardware_error(s, dynamixel_hardware_error::kOverload);
        }
      } else {
        s.straining_since_s.reset();
      }
    } else {
      s.straining_since_s.reset();
    }
  }
}

}  // namespace swingspin::sim::wire
