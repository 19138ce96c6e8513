#include "swingspin/drivers/maestro.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace swingspin::drivers {
namespace {

using maestro::kMax14Bit;

constexpr double kUnitsTolerance = 1e-9;  // check_rig's: a hair past the range end is the end
constexpr double kMinPulseUs = 1.0;
constexpr double kMaxPulseUs = kMax14Bit / 4.0;  // 4095.75 us

std::string joint_label(const RigDescription& rig, std::size_t j) {
  return "joint " + std::to_string(j) + " ('" + rig.joints[j].name + "')";
}

Status check_options(const MaestroOptions& o) {
  if (auto s = check_link_options(o.link, "Maestro options"); !s) {
    return s;
  }
  if (o.framing.device_number > 127) {
    return Error{ErrorCode::out_of_range, "Maestro options: device_number " +
                                              std::to_string(o.framing.device_number) +
                                              " is outside 0..127"};
  }
  if (o.baud < 300 || o.baud > 250000) {
    return Error{ErrorCode::out_of_range,
                 "Maestro options: baud " + std::to_string(o.baud) + " is outside 300..250000"};
  }
  if (o.health_check_every < 1 || o.health_check_every > 1000) {
    return Error{ErrorCode::out_of_range, "Maestro options: health_check_every " +
                                              std::to_string(o.health_check_every) +
                                              " is outside 1..1000"};
  }
  return {};
}

Status check_rig_for_maestro(const RigDescription& rig, const MaestroOptions& o) {
  for (std::size_t j = 0; j < 3; ++j) {
    const JointSpec& js = rig.joints[j];
    const ServoMapping& s = js.servo;
    const std::string who = "Maestro: " + joint_label(rig, j);
    if (s.bus != BusKind::maestro) {
      return Error{ErrorCode::usage,
                   who + ": servo.bus is " + std::string(to_string(s.bus)) + ", not maestro"};
    }
    if (s.channel < 0 || s.channel >= maestro::kChannels) {
      return Error{ErrorCode::out_of_range,
                   who + ": servo.channel " + std::to_string(s.channel) + " is outside 0..23"};
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (rig.joints[k].servo.channel == s.channel) {
        return Error{ErrorCode::duplicate_name, who + ": servo.channel " +
                                                    std::to_string(s.channel) + " is also " +
                                                    joint_label(rig, k) + "'s"};
      }
    }
    if (!std::isfinite(s.min_units) || !std::isfinite(s.max_units) || s.min_units < kMinPulseUs ||
        s.max_units > kMaxPulseUs || !(s.min_units < s.max_units)) {
      return Error{ErrorCode::out_of_range,
                   who + ": servo range " + std::to_string(s.min_units) + ".." +
                       std::to_string(s.max_units) +
                       " us is not within 1..4095.75 us (14-bit quarter-microseconds)"};
    }
    if (o.limits == MaestroLimits::from_rig) {
      const double per_rad = std::abs(s.units_per_rad);
      if (!maestro::speed_from_us_per_s(js.max_speed_rad_s * per_rad) ||
          !maestro::acceleration_from_us_per_s2(js.max_accel_rad_s2 * per_rad)) {
        return Error{ErrorCode::out_of_range,
                     who +
                         ": max_speed_rad_s, max_accel_rad_s2 and servo.units_per_rad must be "
                         "finite and non-zero to set the Maestro's limits from the rig "
                         "(or use MaestroLimits::unlimited / device_settings)"};
      }
    }
  }
  return {};
}

}  // namespace

Result<std::unique_ptr<MaestroBus>> MaestroBus::open(const RigDescription& rig,
                                                     std::unique_ptr<ByteStream> stream,
                                                     StreamOpener opener,
                                                     const MaestroOptions& options) {
  if (auto s = check_options(options); !s) {
    return s.error();
  }
  if (auto s = check_rig_for_maestro(rig, options); !s) {
    return s.error();
  }
  auto opened = ServoLink::open_stream(std::move(stream), opener, "Maestro");
  if (!opened) {
    return opened.error();
  }
  std::unique_ptr<MaestroBus> bus(
      new MaestroBus(rig, std::move(opened).value(), std::move(opener), options));
  if (auto s = bus->probe(); !s) {
    return s.error();
  }
  return bus;
}

MaestroBus::MaestroBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream,
                       StreamOpener opener, const MaestroOptions& options)
    : link_(std::move(stream), std::move(opener), options.link), options_(options) {
  link_.set_health_check_every(options.health_check_every);
  for (std::size_t j = 0; j < 3; ++j) {
    const JointSpec& js = rig.joints[j];
    channels_[j] = static_cast<std::uint8_t>(js.servo.channel);
    min_units_[j] = js.servo.min_units;
    max_units_[j] = js.servo.max_units;
    joint_names_[j] = js.name;
    const double per_rad = std::abs(js.servo.units_per_rad);
    if (options.limits == MaestroLimits::from_rig) {
      speed_[j] = maestro::speed_from_us_per_s(js.max_speed_rad_s * per_rad).value_or(0);
      accel_[j] = maestro::acceleration_from_us_per_s2(js.max_accel_rad_s2 * per_rad).value_or(0);
    }
  }
  // Set Multiple Targets needs consecutive channels (in any joint order).
  const std::uint8_t lo = *std::min_element(channels_.begin(), channels_.end());
  const std::uint8_t hi = *std::max_element(channels_.begin(), channels_.end());
  multiple_targets_ = options.mini_maestro && hi - lo == 2;
  first_channel_ = lo;
  for (std::size_t j = 0; j < 3; ++j) {
    slot_[j] = static_cast<std::size_t>(channels_[j] - lo);
  }
  encode_fixed_packets();
}

void MaestroBus::encode_fixed_packets() noexcept {
  // The arguments were checked in open(), so these encodings succeed.
  get_errors_size_ = maestro::encode_get_errors(options_.framing, get_errors_).value_or(0);
  for (std::size_t j = 0; j < 3; ++j) {
    get_position_size_ =
        maestro::encode_get_position(options_.framing, channels_[j], get_position_[j]).value_or(0);
  }
  pulses_off_size_ = encode_targets({0, 0, 0}, pulses_off_);
  link_.set_release_packet(std::span(pulses_off_.data(), pulses_off_size_));
}

std::size_t MaestroBus::encode_targets(const std::array<std::uint16_t, 3>& targets,
                                       std::span<std::uint8_t> out) const noexcept {
  if (multiple_targets_) {
    std::array<std::uint16_t, 3> by_channel{};
    for (std::size_t j = 0; j < 3; ++j) {
      by_channel[slot_[j]] = targets[j];
    }
    return maestro::encode_set_multiple_targets(options_.framing, first_channel_, by_channel, out)
        .value_or(0);
  }
  std::size_t n = 0;
  for (std::size_t j = 0; j < 3; ++j) {
    const auto k =
        maestro::encode_set_target(options_.framing, channels_[j], targets[j], out.subspan(n));
    if (!k) {
      return 0;
    }
    n += *k;
  }
  return n;
}

double MaestroBus::reply_deadline_s(std::size_t request_bytes,
                                    std::size_t reply_bytes) const noexcept {
  return options_.link.reply_timeout_s +
         ServoLink::wire_time_s(request_bytes + reply_bytes, options_.baud);
}

Attempt MaestroBus::write_packet(std::span<const std::uint8_t> packet) noexcept {
  if (packet.empty()) {
    return Attempt::bad_reply;  // unreachable: every packet was checked when encoded
  }
  const double timeout_s = reply_deadline_s(packet.size(), 0);
  return link_.transact([&]() noexcept { return link_.write(packet, timeout_s); });
}

template <class Check>
Attempt MaestroBus::request(std::span<const std::uint8_t> packet, std::size_t reply_bytes,
                            Check&& check, bool* wrote) noexcept {
  const double timeout_s = reply_deadline_s(packet.size(), reply_bytes);
  return link_.transact([&]() noexcept {
    if (const Attempt w = link_.write(packet, timeout_s); w != Attempt::ok) {
      return w;
    }
    if (wrote != nullptr) {
      *wrote = true;
    }
    const std::span<std::uint8_t> reply(rx_.data(), reply_bytes);
    if (const Attempt r = link_.read(reply, timeout_s); r != Attempt::ok) {
      return r;
    }
    // Anything more is not ours (a late reply to an earlier request): the
    // bytes just read may be that one, so they cannot be trusted either.
    const int extra = link_.stream().input_waiting();
    if (extra < 0) {
      return Attempt::link_lost;
    }
    if (extra > 0 || !check(std::span<const std::uint8_t>(reply))) {
      return Attempt::bad_reply;
    }
    return Attempt::ok;
  });
}

Attempt MaestroBus::get_errors(std::uint16_t* bits, std::size_t prefix_bytes,
                               bool* wrote) noexcept {
  std::span<const std::uint8_t> packet(get_errors_.data(), get_errors_size_);
  if (prefix_bytes > 0) {
    std::copy_n(get_errors_.data(), get_errors_size_, tx_.data() + prefix_bytes);
    packet = std::span(tx_.data(), prefix_bytes + get_errors_size_);
  }
  return request(
      packet, maestro::kErrorsReplyBytes,
      [&](std::span<const std::uint8_t> reply) noexcept {
        const auto d = maestro::decode_errors(reply.first<maestro::kErrorsReplyBytes>());
        if (d) {
          *bits = *d;
        }
        return d.has_value();
      },
      wrote);
}

Attempt MaestroBus::get_position(std::size_t joint, std::uint16_t* quarter_us) noexcept {
  return request(std::span(get_position_[joint].data(), get_position_size_),
                 maestro::kPositionReplyBytes, [&](std::span<const std::uint8_t> reply) noexcept {
                   const auto d =
                       maestro::decode_position(reply.first<maestro::kPositionReplyBytes>());
                   if (d) {
                     *quarter_us = *d;
                   }
                   return d.has_value();
                 });
}

Status MaestroBus::probe_error(ErrorCode code, const std::string& message) {
  link_.set_error(message);
  return Error{code, message};
}

Status MaestroBus::probe() {
  const std::string where = "Maestro on " + link_.name();
  const std::string framing =
      options_.framing.protocol == maestro::Protocol::compact
          ? std::string("compact protocol")
          : "Pololu protocol, device number " + std::to_string(options_.framing.device_number);
  const std::string settings = "check the port, the baud rate (" + std::to_string(options_.baud) +
                               "), the serial mode (" + framing + ") and the CRC setting (" +
                               (options_.framing.crc ? "on" : "off") + ")";
  const std::string attempts =
      std::to_string((options_.link.retries + 1) * options_.link.failure_threshold) + " attempts";
  const ServoLinkCounters before = link_.counters();

  std::uint16_t bits = 0;
  if (const Attempt a = get_errors(&bits); a != Attempt::ok) {
    if (link_.saw_line_noise(before)) {
      return probe_error(error_code_of(a), where + ": Get Errors failed (" + describe(a) + ", " +
                                               attempts + ")" + link_.line_noise_note(before));
    }
    return probe_error(error_code_of(a), where + " did not answer Get Errors (" + describe(a) +
                                             ", " + attempts + "): " + settings);
  }
  errors_at_open_ = bits;

  if (options_.limits != MaestroLimits::device_settings) {
    for (std::size_t j = 0; j < 3; ++j) {
      std::array<std::uint8_t, 2 * maestro::kMaxPacketBytes> buf{};
      std::size_t n =
          maestro::encode_set_speed(options_.framing, channels_[j], speed_[j], buf).value_or(0);
      n += maestro::encode_set_acceleration(options_.framing, channels_[j], accel_[j],
                                            std::span(buf).subspan(n))
               .value_or(0);
      if (const Attempt a = write_packet(std::span(buf.data(), n)); a != Attempt::ok) {
        std::string message = where;
        message += ": setting the speed and acceleration of channel ";
        message += std::to_string(channels_[j]);
        message += std::string(" failed (") + describe(a) + ", " + attempts + ")";
        return probe_error(error_code_of(a), message + link_.line_noise_note(before));
      }
    }
  }

  for (std::size_t j = 0; j < 3; ++j) {
    if (const Attempt a = get_position(j, &positions_at_open_[j]); a != Attempt::ok) {
      std::string message = where;
      message += " did not answer Get Position for channel ";
      message += std::to_string(channels_[j]);
      message += std::string(" (") + describe(a) + ", " + attempts + ")";
      return probe_error(error_code_of(a), message + link_.line_noise_note(before));
    }
  }

  if (const Attempt a = get_errors(&bits); a != Attempt::ok) {
    return probe_error(error_code_of(a), where + " stopped answering Get Errors (" + describe(a) +
                                             ", " + attempts + ")" + link_.line_noise_note(before));
  }
  if (bits != 0) {
    last_errors_ = bits;
    ++link_.counters().device_errors;
    return probe_error(ErrorCode::device,
                       where + " reports " + maestro::describe_errors(bits) +
                           " after our own commands: " + settings +
                           "; a channel number the device lacks (a Micro Maestro has 0..5) "
                           "does this too");
  }

  link_.set_state(DeviceState::inactive);
  link_.note_success();
  link_.set_error(std::string_view{});
  link_.restart_health_checks();
  line_error_checks_ = 0;
  return {};
}

bool MaestroBus::to_targets(const Units& units, std::array<std::uint16_t, 3>* targets) noexcept {
  for (std::size_t j = 0; j < 3; ++j) {
    const double u = units[j];
    std::optional<std::uint16_t> q;
    if (std::isfinite(u) && u >= min_units_[j] - kUnitsTolerance &&
        u <= max_units_[j] + kUnitsTolerance) {
      q = maestro::quarter_us_from_us(std::clamp(u, min_units_[j], max_units_[j]));
    }
    if (!q) {
      ++link_.counters().rejected_targets;
      link_.set_error(
          "Maestro: joint %zu ('%s') target %.4f us is not within %.1f..%.1f us: "
          "nothing was written",
          j, joint_names_[j].c_str(), u, min_units_[j], max_units_[j]);
      return false;
    }
    (*targets)[j] = *q;
  }
  return true;
}

bool MaestroBus::handle_device_errors(std::uint16_t bits) noexcept {
  if (bits == 0) {
    line_error_checks_ = 0;
    return true;
  }
  last_errors_ = bits;
  ++link_.counters().device_errors;
  if ((bits & maestro::error_bit::kSerialCrc) != 0) {
    ++link_.counters().crc_errors;  // a command reached it corrupted: line noise
  }
  std::array<char, 200> names{};
  maestro::format_errors(bits, names);
  if ((bits & ~maestro::kLineErrorBits) != 0) {
    link_.set_error("Maestro on %s reports %s", link_.name().c_str(), names.data());
    link_.enter_fault(DeviceFault::device_error);
    return false;
  }
  ++line_error_checks_;
  // With CRC-7 on, a line error is a corrupted packet the Maestro dropped
  // whole (the next write repeats its targets): counted, never a fault. A
  // wrong setting shows at open, which needs a clean Get Errors. Without
  // CRC a corrupted data byte can pass unseen, so errors that persist mean
  // the line cannot be trusted.
  if (!options_.framing.crc && line_error_checks_ >= options_.link.failure_threshold) {
    link_.set_error("Maestro on %s reported line errors in %d consecutive checks (last: %s)",
                    link_.name().c_str(), line_error_checks_, names.data());
    link_.enter_fault(DeviceFault::bad_reply);
    return false;
  }
  link_.set_error("Maestro on %s reported %s: a corrupted command was dropped",
                  link_.name().c_str(), names.data());
  return true;
}

bool MaestroBus::activate(const Units& hold_units) noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  std::array<std::uint16_t, 3> targets{};
  if (!to_targets(hold_units, &targets)) {
    return false;
  }
  // A valid read right before the first target. The bits it returns built
  // up while nothing was commanded (a serial timeout while idle, say) and
  // are cleared by reading, so they do not count against activation.
  std::uint16_t bits = 0;
  if (get_errors(&bits) != Attempt::ok) {
    return false;
  }
  const std::size_t n = encode_targets(targets, tx_);
  if (write_packet(std::span(tx_.data(), n)) != Attempt::ok) {
    return false;
  }
  const Attempt a = get_errors(&bits);
  if (a != Attempt::ok || bits != 0) {
    if (a == Attempt::ok && !handle_device_errors(bits)) {
      return false;  // latched: the release packet already turned pulses off
    }
    if (link_.state() == DeviceState::inactive || link_.state() == DeviceState::active) {
      // Unconfirmed: turn the pulses off again and stay Inactive.
      static_cast<void>(write_packet(std::span(pulses_off_.data(), pulses_off_size_)));
      if (link_.state() == DeviceState::active) {
        link_.set_state(DeviceState::inactive);
      }
    }
    return false;
  }
  line_error_checks_ = 0;
  link_.restart_health_checks();
  link_.set_state(DeviceState::active);
  return true;
}

void MaestroBus::deactivate() noexcept {
  const DeviceState s = link_.state();
  if (s == DeviceState::reconnecting || s == DeviceState::unconfigured) {
    return;
  }
  const Attempt a = write_packet(std::span(pulses_off_.data(), pulses_off_size_));
  if (link_.state() != DeviceState::active) {
    return;
  }
  if (a == Attempt::ok) {
    link_.set_state(DeviceState::inactive);
  } else {
    link_.set_error("Maestro on %s: the pulses-off command did not go out", link_.name().c_str());
    link_.enter_fault(DeviceFault::timeout);
  }
}

bool MaestroBus::health_check(std::size_t target_bytes) noexcept {
  std::uint16_t bits = 0;
  bool wrote = false;
  const Attempt a = get_errors(&bits, target_bytes, &wrote);
  if (!link_.note_folded_health_check(wrote)) {
    return false;
  }
  if (a != Attempt::ok) {
    return link_.state() == DeviceState::active;
  }
  return handle_device_errors(bits);
}

bool MaestroBus::write_targets(const Units& units) noexcept {
  if (link_.state() != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  std::array<std::uint16_t, 3> targets{};
  if (!to_targets(units, &targets)) {
    return false;
  }
  const std::size_t n = encode_targets(targets, tx_);
  if (link_.health_check_due()) {
    // Get Errors goes in the same write as the targets (one transfer on a
    // USB adapter, not two): tx_ has room for both (kTxBytes).
    return health_check(n);
  }
  if (write_packet(std::span(tx_.data(), n)) != Attempt::ok) {
    return false;
  }
  link_.note_target_write();
  return true;
}

std::optional<ServoBus::Units> MaestroBus::read_positions() noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    return std::nullopt;
  }
  Units u{};
  bool all_on = true;
  for (std::size_t j = 0; j < 3; ++j) {
    std::uint16_t q = 0;
    if (get_position(j, &q) != Attempt::ok) {
      return std::nullopt;
    }
    all_on = all_on && q != 0;
    u[j] = maestro::us_from_quarter_us(q);
  }
  if (!all_on) {
    return std::nullopt;
  }
  return u;
}

std::optional<bool> MaestroBus::moving() noexcept {
  const DeviceState s = link_.state();
  if (!options_.mini_maestro || (s != DeviceState::inactive && s != DeviceState::active)) {
    return std::nullopt;
  }
  std::array<std::uint8_t, maestro::kMaxPacketBytes> buf{};
  const std::size_t n = maestro::encode_get_moving_state(options_.framing, buf).value_or(0);
  std::optional<bool> moving;
  if (request(std::span(buf.data(), n), maestro::kMovingStateReplyBytes,
              [&](std::span<const std::uint8_t> reply) noexcept {
                moving = maestro::decode_moving_state(reply[0]);
                return moving.has_value();
              }) != Attempt::ok) {
    return std::nullopt;
  }
  return moving;
}

std::optional<std::array<std::uint16_t, 3>> MaestroBus::speed_limits() const noexcept {
  if (options_.limits == MaestroLimits::device_settings) {
    return std::nullopt;
  }
  return speed_;
}

std::optional<std::array<std::uint16_t, 3>> MaestroBus::acceleration_limits() const noexcept {
  if (options_.limits == MaestroLimits::device_settings) {
    return std::nullopt;
  }
  return accel_;
}

Status MaestroBus::reconnect() {
  return link_.reconnect("Maestro on", [this] { return probe(); });
}

Status MaestroBus::clear_fault() {
  return link_.clear_fault("Maestro on", [this] { return probe(); });
}

DeviceStatus MaestroBus::status() const {
  return link_.status("Maestro on " + link_.name());
}

}  // namespace swingspin::drivers
