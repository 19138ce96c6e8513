// The Pololu Maestro on the wire; section numbers are those of the Pololu
// Maestro Servo Controller User's Guide (0J40).
#include "swingspin/sim/wire/maestro_device.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace swingspin::sim::wire {
namespace {

// Command bytes (5.e, 5.f).
constexpr std::uint8_t kSetTarget = 0x84;
constexpr std::uint8_t kSetSpeed = 0x87;
constexpr std::uint8_t kSetAcceleration = 0x89;
constexpr std::uint8_t kSetPwm = 0x8A;
constexpr std::uint8_t kGetPosition = 0x90;
constexpr std::uint8_t kGetMovingState = 0x93;
constexpr std::uint8_t kSetMultipleTargets = 0x9F;
constexpr std::uint8_t kGetErrors = 0xA1;
constexpr std::uint8_t kGoHome = 0xA2;
constexpr std::uint8_t kStopScript = 0xA4;
constexpr std::uint8_t kRestartScript = 0xA7;
constexpr std::uint8_t kRestartScriptWithParameter = 0xA8;
constexpr std::uint8_t kGetScriptStatus = 0xAE;
// Protocol start bytes (5.c).
constexpr std::uint8_t kPololuStart = 0xAA;
constexpr std::uint8_t kMiniSscStart = 0xFF;

// The pulse is updated every 10 ms (the unit of the speed limit, 5.e).
constexpr double kUpdatePeriodS = 0.010;
// The acceleration unit is per 80 ms: a/8 per 10 ms update.
constexpr double kUpdatesPerAccelerationUnit = 8.0;
// 14-bit values: the largest target the protocol can carry.
constexpr double kMaxTargetQus = 16383.0;

Error config_error(const std::string& what) {
  return Error{ErrorCode::out_of_range, "Maestro: " + what};
}

std::uint16_t to_qus(double us) noexcept {
  return static_cast<std::uint16_t>(std::lround(std::clamp(us * 4.0, 0.0, kMaxTargetQus)));
}

bool is_hobby(BusKind bus) noexcept {
  return bus == BusKind::maestro || bus == BusKind::bridge_pwm;
}

std::uint16_t value14(std::uint8_t lo, std::uint8_t hi) noexcept {
  return static_cast<std::uint16_t>((lo & 0x7FU) | ((hi & 0x7FU) << 7U));
}

}  // namespace

std::uint8_t maestro_crc7(std::span<const std::uint8_t> bytes) noexcept {
  // 5.d: each byte is XORed in, then shifted out LSB first through the
  // polynomial 0x91.
  unsigned crc = 0;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int bit = 0; bit < 8; ++bit) {
      if ((crc & 1U) != 0U) {
        crc ^= 0x91U;
      }
      crc >>= 1U;
    }
  }
  return static_cast<std::uint8_t>(crc & 0x7FU);
}

MaestroDeviceConfig maestro_config_for(const RigDescription& rig) {
  MaestroDeviceConfig config;
  int highest = -1;
  for (const JointSpec& j : rig.joints) {
    if (is_hobby(j.servo.bus)) {
      highest = std::max(highest, j.servo.channel);
    }
  }
  for (int count : {6, 12, 18, 24}) {
    config.channel_count = count;
    if (highest < count) {
      break;
    }
  }
  config.channels.resize(static_cast<std::size_t>(config.channel_count));
  for (const JointSpec& j : rig.joints) {
    if (is_hobby(j.servo.bus) && j.servo.channel >= 0 && j.servo.channel < config.channel_count) {
      MaestroChannelConfig& c = config.channels[static_cast<std::size_t>(j.servo.channel)];
      c.min_us = j.servo.min_units;
      c.max_us = j.servo.max_units;
    }
  }
  return config;
}

Result<std::unique_ptr<MaestroDevice>> MaestroDevice::create(SimServoBus& bus,
                                                             const MaestroDeviceConfig& config) {
  const int n = config.channel_count;
  if (n != 6 && n != 12 && n != 18 && n != 24) {
    return config_error("channel_count must be 6, 12, 18 or 24, got " + std::to_string(n));
  }
  if (config.baud < 300 || config.baud > 200000) {
    return config_error("baud must lie in 300..200000, got " + std::to_string(config.baud));
  }
  if (config.device_number < 0 || config.device_number > 127) {
    return config_error("device_number must lie in 0..127, got " +
                        std::to_string(config.device_number));
  }
  if (config.mini_ssc_offset < 0 || config.mini_ssc_offset > 254) {
    return config_error("mini_ssc_offset must lie in 0..254, got " +
                        std::to_string(config.mini_ssc_offset));
  }
  if (!std::isfinite(config.neutral_us) || !std::isfinite(config.range_us) ||
      config.range_us < 0.0) {
    return config_error("neutral_us and range_us must be finite, range_us >= 0");
  }
  if (!std::isfinite(config.reply_delay_s) || config.reply_delay_s < 0.0 ||
      (config.serial_timeout_s &&
       (!std::isfinite(*config.serial_timeout_s) || !(*config.serial_timeout_s > 0.0)))) {
    return config_error("reply_delay_s must be finite and >= 0, serial_timeout_s finite and > 0");
  }
  if (config.channels.size() > static_cast<std::size_t>(n)) {
    return config_error("channels has " + std::to_string(config.channels.size()) +
                        " entries for a " + std::to_string(n) + "-channel Maestro");
  }
  for (std::size_t c = 0; c < config.channels.size(); ++c) {
    const MaestroChannelConfig& ch = config.channels[c];
    const std::string label = "channel " + std::to_string(c) + ": ";
    if (!std::isfinite(ch.min_us) || !std::isfinite(ch.max_us) || !(ch.min_us > 0.0) ||
        !(ch.min_us < ch.max_us) || ch.max_us > kMaxTargetQus / 4.0) {
      return config_error(label + "limits must satisfy 0 < min_us < max_us <= 4095.75, got " +
                          std::to_string(ch.min_us) + ".." + std::to_string(ch.max_us));
    }
    if (ch.home.mode == MaestroHome::Mode::pulse &&
        !(ch.home.pulse_us >= ch.min_us && ch.home.pulse_us <= ch.max_us)) {
      return config_error(label + "home pulse " + std::to_string(ch.home.pulse_us) +
                          " us lies outside its limits");
    }
  }
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& servo = bus.rig().joints[j].servo;
    if (is_hobby(servo.bus) && (servo.channel < 0 || servo.channel >= n)) {
      return config_error("joint " + std::to_string(j + 1) + " (" + bus.rig().joints[j].name +
                          ") is on channel " + std::to_string(servo.channel) + ", beyond a " +
                          std::to_string(n) + "-channel Maestro");
    }
  }
  // The constructor is private: make_unique cannot reach it.
  return std::unique_ptr<MaestroDevice>(new MaestroDevice(bus, config));
}

MaestroDevice::MaestroDevice(SimServoBus& bus, const MaestroDeviceConfig& config)
    : config_(config), drive_(bus), channels_(static_cast<std::size_t>(config.channel_count)) {
  for (std::size_t c = 0; c < config_.channels.size(); ++c) {
    channels_[c].config = config_.channels[c];
  }
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& servo = bus.rig().joints[j].servo;
    if (is_hobby(servo.bus)) {
      joint_channel_[j] = servo.channel;
    }
  }
  const double t0 = bus.clock().now_s();
  next_update_s_ = t0 + kUpdatePeriodS;
  last_valid_s_ = t0;
}

std::uint16_t MaestroDevice::target_qus(int channel) const noexcept {
  return valid_channel(channel) ? channels_[static_cast<std::size_t>(channel)].target_qus : 0;
}

std::uint16_t MaestroDevice::position_qus(int channel) const noexcept {
  if (!valid_channel(channel)) {
    return 0;
  }
  return static_cast<std::uint16_t>(
      std::lround(channels_[static_cast<std::size_t>(channel)].position_qus));
}

bool MaestroDevice::set_stalled(std::size_t joint, bool stalled) noexcept {
  if (joint >= 3 || joint_channel_[joint] < 0) {
    return false;
  }
  drive_.set_stalled(joint, stalled);
  drive_.flush();
  return true;
}

// --- the parser (5.c) --------------------------------------------------

void MaestroDevice::receive(std::uint8_t byte, double t_s, ReplySink& out) {
  advance_to(t_s);
  if (config_.detect_baud && !baud_detected_) {
    // Until the baud indication byte, the Maestro cannot read the line.
    if (byte == kPololuStart) {
      baud_detected_ = true;
    } else {
      log_.discarded(1);
    }
    return;
  }
  if (state_ == State::mini_ssc) {
    // Mini SSC data bytes may have the MSB set; only 0xFF is not a valid
    // data byte (the servo number and target are 0..254).
    if (byte == kMiniSscStart) {
      protocol_error(CommandLog::Rejection::malformed);
      packet_.assign(1, byte);
      return;
    }
    packet_.push_back(byte);
    if (packet_.size() == 3) {
      finish_mini_ssc(t_s);
    }
    return;
  }
  if ((byte & 0x80U) != 0U) {
    if (state_ == State::pololu_device || state_ == State::pololu_command ||
        state_ == State::data) {
      // An unfinished packet cut short by another command byte.
      protocol_error(CommandLog::Rejection::malformed);
    }
    start_packet(byte, t_s, out);
    return;
  }
  switch (state_) {
    case State::idle:
      // A data byte where a command byte belongs.
      log_.discarded(1);
      raise_error(maestro_error::kSerialProtocol);
      state_ = State::skip;
      return;
    case State::skip:
      log_.discarded(1);
      return;
    case State::pololu_device:
      packet_.push_back(byte);
      if (byte == config_.device_number) {
        state_ = State::pololu_command;
      } else {
        // Another device's packet on a daisy chain: its data bytes are
        // ignored up to the next command byte.
        log_.ignored();
        state_ = State::skip;
      }
      return;
    case State::pololu_command:
      packet_.push_back(byte);
      begin_command(static_cast<std::uint8_t>(byte | 0x80U), t_s, out);
      return;
    case State::data: {
      packet_.push_back(byte);
      const std::size_t have = packet_.size() - data_start_;
      if (command_ == kSetMultipleTargets && have == 1) {
        data_needed_ = 2 + 2 * static_cast<std::size_t>(byte);
      }
      if (have == data_needed_ + (config_.crc ? 1 : 0)) {
        finish_packet(t_s, out);
      }
      return;
    }
    case State::mini_ssc:
      return;  // handled above
  }
}

void MaestroDevice::start_packet(std::uint8_t command_byte, double t_s, ReplySink& out) {
  packet_.assign(1, command_byte);
  if (command_byte == kPololuStart) {
    state_ = State::pololu_device;
    return;
  }
  if (command_byte == kMiniSscStart) {
    state_ = State::mini_ssc;
    return;
  }
  begin_command(command_byte, t_s, out);
}

std::optional<std::size_t> MaestroDevice::data_length(std::uint8_t command) const noexcept {
  const bool mini = config_.channel_count > 6;
  switch (command) {
    case kSetTarget:
    case kSetSpeed:
    case kSetAcceleration:
    case kRestartScriptWithParameter:
      return 3;
    case kSetPwm:
      return mini ? std::optional<std::size_t>(4) : std::nullopt;
    case kSetMultipleTargets:
      // The count, the first channel, then two bytes per target: known
      // once the count is in.
      return mini ? std::optional<std::size_t>(2) : std::nullopt;
    case kGetPosition:
    case kRestartScript:
      return 1;
    case kGetMovingState:
    case kGetErrors:
    case kGoHome:
    case kStopScript:
    case kGetScriptStatus:
      return 0;
    default:
      return std::nullopt;
  }
}

void MaestroDevice::begin_command(std::uint8_t command, double t_s, ReplySink& out) {
  const std::optional<std::size_t> length = data_length(command);
  if (!length) {
    // A command byte that matches no command.
    protocol_error(CommandLog::Rejection::malformed);
    state_ = State::skip;
    return;
  }
  command_ = command;
  data_needed_ = *length;
  data_start_ = packet_.size();
  state_ = State::data;
  if (data_needed_ == 0 && !config_.crc) {
    finish_packet(t_s, out);
  }
}

void MaestroDevice::finish_packet(double t_s, ReplySink& out) {
  state_ = State::idle;
  std::span<const std::uint8_t> data(packet_.data() + data_start_, packet_.size() - data_start_);
  if (config_.crc) {
    const std::span<const std::uint8_t> covered(packet_.data(), packet_.size() - 1);
    if (maestro_crc7(covered) != packet_.back()) {
      // 4.e: the packet is ignored and the CRC error raised.
      log_.rejected(CommandLog::Rejection::checksum);
      raise_error(maestro_error::kSerialCrc);
      return;
    }
    data = data.first(data.size() - 1);
  }
  execute(data, t_s, out);
}

void MaestroDevice::finish_mini_ssc(double t_s) {
  state_ = State::idle;
  const int channel = static_cast<int>(packet_[1]) - config_.mini_ssc_offset;
  if (!valid_channel(channel)) {
    log_.ignored();  // a servo number of another controller on the line
    return;
  }
  // 5.c: 127 is the neutral pulse, 0 and 254 neutral -+ range.
  const double pulse_us =
      config_.neutral_us + (static_cast<double>(packet_[2]) - 127.0) * config_.range_us / 127.0;
  set_target(channels_[static_cast<std::size_t>(channel)], to_qus(pulse_us));
  last_valid_s_ = t_s;
  log_.applied(packet_);
  push_outputs();
}

void MaestroDevice::execute(std::span<const std::uint8_t> data, double t_s, ReplySink& out) {
  auto channel_at = [&](std::size_t i) -> Channel* {
    const int c = data[i];
    return valid_channel(c) ? &channels_[static_cast<std::size_t>(c)] : nullptr;
  };
  switch (command_) {
    case kSetTarget: {
      Channel* ch = channel_at(0);
      if (ch == nullptr) {
        protocol_error(CommandLog::Rejection::invalid);
        return;
      }
      set_target(*ch, value14(data[1], data[2]));
      break;
    }
    case kSetMultipleTargets: {
      const std::size_t count = data[0];
      const std::size_t first = data[1];
      if (first + count > channels_.size()) {
        protocol_error(CommandLog::Rejection::invalid);
        return;
      }
      for (std::size_t k = 0; k < count; ++k) {
        set_target(channels_[first + k], value14(data[2 + 2 * k], data[3 + 2 * k]));
      }
      break;
    }
    case kSetSpeed:
    case kSetAcceleration: {
      Channel* ch = channel_at(0);
      if (ch == nullptr) {
        protocol_error(CommandLog::Rejection::invalid);
        return;
      }
      const std::uint16_t v = value14(data[1], data[2]);
      if (command_ == kSetSpeed) {
        ch->speed = v;
      } else {
        // The acceleration limit is 0..255 (5.e); larger values are taken
        // as 255.
        ch->acceleration = std::min<std::uint16_t>(v, 255);
      }
      break;
    }
    case kSetPwm:
    case kStopScript:
    case kRestartScript:
    case kRestartScriptWithParameter:
      break;  // no PWM output or script is modelled
    case kGetPosition: {
      Channel* ch = channel_at(0);
      if (ch == nullptr) {
        protocol_error(CommandLog::Rejection::invalid);
        return;
      }
      const auto p = static_cast<std::uint16_t>(std::lround(ch->position_qus));
      const std::uint8_t bytes[2] = {static_cast<std::uint8_t>(p & 0xFFU),
                                     static_cast<std::uint8_t>(p >> 8U)};
      reply(bytes, out);
      break;
    }
    case kGetMovingState: {
      const bool moving = std::any_of(channels_.begin(), channels_.end(), [](const Channel& c) {
        return c.target_qus != 0 && std::lround(c.position_qus) != c.target_qus;
      });
      const std::uint8_t bytes[1] = {static_cast<std::uint8_t>(moving ? 1 : 0)};
      reply(bytes, out);
      break;
    }
    case kGetErrors: {
      const std::uint8_t bytes[2] = {static_cast<std::uint8_t>(errors_ & 0xFFU),
                                     static_cast<std::uint8_t>(errors_ >> 8U)};
      errors_ = 0;
      reply(bytes, out);
      break;
    }
    case kGoHome:
      go_home();
      break;
    case kGetScriptStatus: {
      const std::uint8_t bytes[1] = {0x01};  // stopped: there is no script
      reply(bytes, out);
      break;
    }
    default:
      protocol_error(CommandLog::Rejection::malformed);
      return;
  }
  last_valid_s_ = t_s;
  log_.applied(packet_);
  push_outputs();
}

void MaestroDevice::reply(std::span<const std::uint8_t> bytes, ReplySink& out) const {
  out.send(bytes, config_.reply_delay_s);
}

void MaestroDevice::protocol_error(CommandLog::Rejection why) {
  log_.rejected(why);
  raise_error(maestro_error::kSerialProtocol);
}

void MaestroDevice::raise_error(std::uint16_t bits) {
  errors_ = static_cast<std::uint16_t>(errors_ | bits);
  // 4.e: every error sends the channels home.
  go_home();
  push_outputs();
}

// --- the channels --------------------------------------------------------

void MaestroDevice::set_target(Channel& channel, std::uint16_t target_qus) noexcept {
  if (target_qus == 0) {
    channel.target_qus = 0;
    channel.position_qus = 0.0;
    channel.velocity_qus = 0.0;
    return;
  }
  const std::uint16_t lo = to_qus(channel.config.min_us);
  const std::uint16_t hi = to_qus(channel.config.max_us);
  channel.target_qus = std::clamp(target_qus, lo, hi);
  if (channel.position_qus == 0.0 || (channel.speed == 0 && channel.acceleration == 0)) {
    // From pulses off the Maestro cannot ramp: it does not know where the
    // servo is. With speed and acceleration both 0 the guide (5.e, Set
    // Speed) has a new target change the position at once: Get Position
    // shows it before the next 10 ms update.
    channel.position_qus = channel.target_qus;
    channel.velocity_qus = 0.0;
  }
}

void MaestroDevice::go_home() noexcept {
  for (Channel& c : channels_) {
    switch (c.config.home.mode) {
      case MaestroHome::Mode::off:
        set_target(c, 0);
        break;
      case MaestroHome::Mode::ignore:
        break;
      case MaestroHome::Mode::pulse:
        set_target(c, to_qus(c.config.home.pulse_us));
        break;
    }
  }
}

void MaestroDevice::update_ramp(Channel& c) noexcept {
  if (c.target_qus == 0) {
    return;
  }
  const double target = c.target_qus;
  const double d = target - c.position_qus;
  if (d == 0.0) {
    c.velocity_qus = 0.0;
    return;
  }
  const double dir = d > 0.0 ? 1.0 : -1.0;
  const double distance = std::abs(d);
  if (c.speed == 0 && c.acceleration == 0) {
    c.position_qus = target;
    c.velocity_qus = 0.0;
    return;
  }
  const double cap = c.speed == 0 ? distance : static_cast<double>(c.speed);
  if (c.acceleration == 0) {
    c.velocity_qus = dir * std::min(cap, distance);
  } else {
    // Toward the target no faster than lets it stop there at this
    // acceleration (v^2 = 2 a d), and at least one step of a, so it
    // arrives; the velocity changes by at most a an update.
    const double a = static_cast<double>(c.acceleration) / kUpdatesPerAccelerationUnit;
    const double allowed = std::min(cap, std::max(std::sqrt(2.0 * a * distance), a));
    c.velocity_qus += std::clamp(dir * allowed - c.velocity_qus, -a, a);
  }
  const double next = c.position_qus + c.velocity_qus;
  if ((target - next) * dir <= 0.0 && c.velocity_qus * dir > 0.0) {
    c.position_qus = target;  // arrived (or would pass it)
    c.velocity_qus = 0.0;
  } else {
    c.position_qus = next;
  }
}

void MaestroDevice::advance_to(double t_s) noexcept {
  bool updated = false;
  while (next_update_s_ <= t_s) {
    for (Channel& c : channels_) {
      update_ramp(c);
    }
    next_update_s_ += kUpdatePeriodS;
    updated = true;
  }
  if (updated) {
    push_outputs();
  }
}

void MaestroDevice::push_outputs() noexcept {
  for (std::size_t j = 0; j < 3; ++j) {
    if (joint_channel_[j] < 0) {
      continue;
    }
    const Channel& c = channels_[static_cast<std::size_t>(joint_channel_[j])];
    if (c.target_qus == 0) {
      drive_.release(j);
    } else {
      drive_.drive(j, static_cast<double>(std::lround(c.position_qus)) / 4.0);
    }
  }
  drive_.flush();
}

void MaestroDevice::tick(double t_s, ReplySink& out) {
  static_cast<void>(out);
  advance_to(t_s);
  if (config_.serial_timeout_s && t_s - last_valid_s_ >= *config_.serial_timeout_s) {
    last_valid_s_ = t_s;  // once per timeout period
    raise_error(maestro_error::kSerialTimeout);
  }
}

}  // namespace swingspin::sim::wire
