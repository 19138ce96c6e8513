#include "swingspin/drivers/dynamixel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace swingspin::drivers {
namespace {

namespace dxl = dynamixel;
namespace xs = dynamixel::xseries;

constexpr double kUnitsTolerance = 1e-9;  // check_rig's: a hair past the range end is the end
constexpr double kReturnDelayUnitS = 2e-6;

std::string joint_label(const std::string& name, std::size_t j) {
  return "joint " + std::to_string(j) + " ('" + name + "')";
}

Status check_options(const DynamixelOptions& o) {
  if (auto s = check_link_options(o.link, "Dynamixel options"); !s) {
    return s;
  }
  if (o.baud < 9600 || o.baud > 4500000) {
    return Error{ErrorCode::out_of_range,
                 "Dynamixel options: baud " + std::to_string(o.baud) + " is outside 9600..4500000"};
  }
  if (!std::isfinite(o.max_activation_jump_units) || o.max_activation_jump_units <= 0.0) {
    return Error{ErrorCode::out_of_range,
                 "Dynamixel options: max_activation_jump_units must be "
                 "finite and > 0"};
  }
  if (o.health_check_every < 1 || o.health_check_every > 1000) {
    return Error{ErrorCode::out_of_range, "Dynamixel options: health_check_every " +
                                              std::to_string(o.health_check_every) +
                                              " is outside 1..1000"};
  }
  if (!std::isfinite(o.reboot_timeout_s) || o.reboot_timeout_s <= 0.0 ||
      o.reboot_timeout_s > 30.0) {
    return Error{ErrorCode::out_of_range, "Dynamixel options: reboot_timeout_s is outside (0, 30]"};
  }
  return {};
}

Status check_rig_for_dynamixel(const RigDescription& rig) {
  constexpr double kInt32Max = std::numeric_limits<std::int32_t>::max();
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& s = rig.joints[j].servo;
    const std::string who = "Dynamixel: " + joint_label(rig.joints[j].name, j);
    if (s.bus != BusKind::dynamixel) {
      return Error{ErrorCode::usage,
                   who + ": servo.bus is " + std::string(to_string(s.bus)) + ", not dynamixel"};
    }
    if (s.channel < 0 || s.channel > dxl::kMaxId) {
      return Error{ErrorCode::out_of_range, who + ": servo.channel (the Dynamixel id) " +
                                                std::to_string(s.channel) + " is outside 0..252"};
    }
    for (std::size_t k = 0; k < j; ++k) {
      if (rig.joints[k].servo.channel == s.channel) {
        return Error{ErrorCode::duplicate_name, who + ": id " + std::to_string(s.channel) +
                                                    " is also " +
                                                    joint_label(rig.joints[k].name, k) + "'s"};
      }
    }
    if (!std::isfinite(s.min_units) || !std::isfinite(s.max_units) || s.min_units < -kInt32Max ||
        s.max_units > kInt32Max || !(s.min_units < s.max_units)) {
      return Error{ErrorCode::out_of_range, who + ": servo range " + std::to_string(s.min_units) +
                                                ".." + std::to_string(s.max_units) +
                                                " counts is not a finite 32-bit range"};
    }
  }
  return {};
}

std::string hex2(std::uint8_t v) {
  constexpr std::string_view kDigits = "0123456789ABCDEF";
  return {kDigits[v >> 4U], kDigits[v & 0xFU]};
}

void put_le32(std::int32_t v, std::span<std::uint8_t> out) noexcept {
  const auto u = static_cast<std::uint32_t>(v);
  for (std::size_t i = 0; i < 4; ++i) {
    out[i] = static_cast<std::uint8_t>((u >> (8U * i)) & 0xFFU);
  }
}

}  // namespace

Result<std::unique_ptr<DynamixelBus>> DynamixelBus::open(const RigDescription& rig,
                                                         std::unique_ptr<ByteStream> stream,
                                                         StreamOpener opener,
                                                         const DynamixelOptions& options) {
  if (auto s = check_options(options); !s) {
    return s.error();
  }
  if (auto s = check_rig_for_dynamixel(rig); !s) {
    return s.error();
  }
  auto opened = ServoLink::open_stream(std::move(stream), opener, "Dynamixel");
  if (!opened) {
    return opened.error();
  }
  std::unique_ptr<DynamixelBus> bus(
      new DynamixelBus(rig, std::move(opened).value(), std::move(opener), options));
  if (auto s = bus->probe(); !s) {
    return s.error();
  }
  return bus;
}

DynamixelBus::DynamixelBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream,
                           StreamOpener opener, const DynamixelOptions& options)
    : link_(std::move(stream), std::move(opener), options.link), options_(options) {
  link_.set_health_check_every(options.health_check_every);
  for (std::size_t j = 0; j < 3; ++j) {
    const ServoMapping& s = rig.joints[j].servo;
    ids_[j] = static_cast<std::uint8_t>(s.channel);
    servos_[j].id = ids_[j];
    min_units_[j] = s.min_units;
    max_units_[j] = s.max_units;
    joint_names_[j] = rig.joints[j].name;
  }
  encode_fixed_packets();
}

void DynamixelBus::encode_fixed_packets() noexcept {
  // The ids were checked in open(), so these encodings succeed.
  sync_read_present_size_ =
      dxl::encode_sync_read(xs::kPresentPosition, 4, ids_, sync_read_present_).value_or(0);
  sync_read_hardware_size_ =
      dxl::encode_sync_read(xs::kHardwareErrorStatus, 1, ids_, sync_read_hardware_).value_or(0);
  sync_read_torque_size_ =
      dxl::encode_sync_read(xs::kTorqueEnable, 1, ids_, sync_read_torque_).value_or(0);
  sync_read_goal_size_ =
      dxl::encode_sync_read(xs::kGoalPosition, 4, ids_, sync_read_goal_).value_or(0);
  constexpr std::array<std::uint8_t, 3> kOn = {1, 1, 1};
  constexpr std::array<std::uint8_t, 3> kOff = {0, 0, 0};
  torque_on_size_ = dxl::encode_sync_write(xs::kTorqueEnable, 1, ids_, kOn, torque_on_).value_or(0);
  torque_off_size_ =
      dxl::encode_sync_write(xs::kTorqueEnable, 1, ids_, kOff, torque_off_).value_or(0);
  for (std::size_t j = 0; j < 3; ++j) {
    read_hardware_size_ =
        dxl::encode_read(ids_[j], xs::kHardwareErrorStatus, 1, read_hardware_[j]).value_or(0);
  }
  link_.set_release_packet(std::span(torque_off_.data(), torque_off_size_));
}

double DynamixelBus::deadline_budget_s(std::size_t request_bytes,
                                       std::span<const std::size_t> joints,
                                       std::size_t data_len) const noexcept {
  double t = options_.link.reply_timeout_s + ServoLink::wire_time_s(request_bytes, options_.baud);
  for (const std::size_t j : joints) {
    t += kReturnDelayUnitS * servos_[j].return_delay_raw +
         ServoLink::wire_time_s(dxl::kMinStatusBytes + data_len, options_.baud);
  }
  return t;
}

Attempt DynamixelBus::exchange(std::span<const std::uint8_t> request,
                               std::span<const std::size_t> joints, std::size_t data_len,
                               bool* wrote) noexcept {
  const double budget_s = deadline_budget_s(request.size(), joints, data_len);
  const std::uint64_t discarded_before = parser_.discarded_bytes();
  const std::uint64_t crc_before = parser_.crc_rejected_packets();
  const Attempt result = link_.transact([&]() noexcept {
    if (const Attempt w = link_.write(request, budget_s); w != Attempt::ok) {
      return w;
    }
    if (wrote != nullptr) {
      *wrote = true;
    }
    // What an earlier attempt left half-parsed (a reply cut short, a
    // corrupted length) is garbage: dropped and counted.
    link_.counters().discarded_bytes += parser_.buffered();
    parser_.reset();
    const std::uint64_t rejected_before = parser_.rejected_packets();
    const double deadline_s = ServoLink::now_s() + budget_s;
    std::array<bool, 3> seen{};
    std::size_t received = 0;
    bool timed_out = false;
    for (;;) {
      while (received < joints.size()) {
        const auto p = parser_.next();
        if (!p) {
          break;
        }
        std::size_t k = joints.size();
        for (std::size_t i = 0; i < joints.size(); ++i) {
          if (!seen[i] && ids_[joints[i]] == p->id) {
            k = i;
            break;
          }
        }
        if (k == joints.size()) {
          return Attempt::bad_reply;  // a status nobody was asked for
        }
        if (p->error_number() == dxl::status_error::kCrc) {
          ++link_.counters().crc_errors;
          return Attempt::bad_reply;  // the servo got a corrupted instruction: send it again
        }
        if (p->error_number() == 0 && p->params.size() != data_len) {
          return Attempt::bad_reply;
        }
        Reply& r = replies_[k];
        r.error = p->error;
        r.size = static_cast<std::uint8_t>(std::min(p->params.size(), r.data.size()));
        std::copy_n(p->params.begin(), r.size, r.data.begin());
        seen[k] = true;
        ++received;
      }
      if (parser_.rejected_packets() != rejected_before) {
        return Attempt::bad_reply;
      }
      if (received == joints.size()) {
        break;
      }
      const double remaining_s = deadline_s - ServoLink::now_s();
      if (timed_out || remaining_s <= 0.0) {
        return Attempt::timeout;
      }
      // The least the parser needs (never wait for bytes that are not
      // coming), with whatever else has already arrived: a reply that is
      // in whole is one read, not two per status packet.
      const std::size_t need = std::min(parser_.min_bytes_needed(), rx_chunk_.size());
      std::size_t got = 0;
      const Attempt r = link_.read_some(rx_chunk_, need, remaining_s, &got);
      parser_.append(std::span(rx_chunk_.data(), got));
      if (r == Attempt::link_lost || r == Attempt::io_error) {
        return r;
      }
      timed_out = r == Attempt::timeout;
    }
    // Bytes read past the last status expected (read_some takes what has
    // come): not ours, dropped and counted, as prepare() would have.
    if (parser_.buffered() > 0) {
      link_.counters().discarded_bytes += parser_.buffered();
      parser_.reset();
    }
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if ((replies_[i].error & 0x7FU) != 0) {
        return Attempt::rejected;
      }
    }
    return Attempt::ok;
  });
  link_.counters().discarded_bytes += parser_.discarded_bytes() - discarded_before;
  link_.counters().crc_errors += parser_.crc_rejected_packets() - crc_before;
  return result;
}

Attempt DynamixelBus::read_register(std::size_t joint, std::uint16_t address,
                                    std::uint16_t length) noexcept {
  const std::size_t n = dxl::encode_read(ids_[joint], address, length, tx_).value_or(0);
  const std::array<std::size_t, 1> one = {joint};
  return exchange(std::span(tx_.data(), n), one, length);
}

Attempt DynamixelBus::write_packet(std::span<const std::uint8_t> packet) noexcept {
  const double timeout_s =
      options_.link.reply_timeout_s + ServoLink::wire_time_s(packet.size(), options_.baud);
  return link_.transact([&]() noexcept { return link_.write(packet, timeout_s); });
}

Status DynamixelBus::probe_error(ErrorCode code, const std::string& message) {
  link_.set_error(message);
  return Error{code, message};
}

Status DynamixelBus::probe_servo(std::size_t j) {
  DynamixelServoInfo& info = servos_[j];
  const std::string who = "Dynamixel id " + std::to_string(ids_[j]) + " (" +
                          joint_label(joint_names_[j], j) + ") on " + link_.name();
  const std::string attempts =
      std::to_string((options_.link.retries + 1) * options_.link.failure_threshold) + " attempts";
  const ServoLinkCounters before = link_.counters();
  auto failed = [&](Attempt a, const std::string& what) {
    std::string detail = describe(a);
    if (a == Attempt::rejected) {
      detail += ": " + std::string(dxl::status_error_name(replies_[0].error & 0x7FU));
    }
    return probe_error(error_code_of(a), who + ": " + what + " failed (" + detail + ", " +
                                             attempts + ")" + link_.line_noise_note(before));
  };

  {
    std::array<std::uint8_t, 16> ping{};
    const std::size_t n = dxl::encode_ping(ids_[j], ping).value_or(0);
    const std::array<std::size_t, 1> one = {j};
    if (const Attempt a = exchange(std::span(ping.data(), n), one, dxl::kPingStatusParams);
        a != Attempt::ok) {
      if (a == Attempt::timeout && !link_.saw_line_noise(before)) {
        return probe_error(ErrorCode::timeout, who + " did not answer Ping (" + attempts +
                                                   "): check its id, the baud "
                                                   "rate (" +
                                                   std::to_string(options_.baud) +
                                                   "), its power, and that it speaks Protocol 2.0");
      }
      return failed(a, "Ping");
    }
    info.model_number = dxl::le16(replies_[0].data);
    info.firmware_version = replies_[0].data[2];
  }

  if (const Attempt a = read_register(j, xs::kStatusReturnLevel, 1); a != Attempt::ok) {
    // A servo at Status Return Level 0 answers Ping and nothing else: every
    // Read times out with not a byte on the line. Replies that came
    // corrupted are line noise, and say so (failed() adds the counts).
    if (a == Attempt::timeout && !link_.saw_line_noise(before)) {
      return probe_error(ErrorCode::timeout,
                         who +
                             " answers Ping but not Read: its Status Return Level (68) may "
                             "be 0 (Ping only); set it to 1 or 2");
    }
    return failed(a, "reading Status Return Level (68)");
  }
  info.status_return_level = replies_[0].data[0];

  if (const Attempt a = read_register(j, xs::kReturnDelayTime, 1); a != Attempt::ok) {
    return failed(a, "reading Return Delay Time (9)");
  }
  info.return_delay_raw = replies_[0].data[0];

  if (const Attempt a = read_register(j, xs::kTorqueEnable, 1); a != Attempt::ok) {
    return failed(a, "reading Torque Enable (64)");
  }
  info.torque_on_at_open = replies_[0].data[0] != 0;

  if (const Attempt a = read_register(j, xs::kOperatingMode, 1); a != Attempt::ok) {
    return failed(a, "reading Operating Mode (11)");
  }
  info.operating_mode = replies_[0].data[0];
  if (info.operating_mode != xs::kPositionControlMode) {
    const std::string mode = std::to_string(info.operating_mode) + " (" +
                             std::string(xs::operating_mode_name(info.operating_mode)) + ")";
    if (!options_.set_position_mode) {
      return probe_error(ErrorCode::device_config,
                         who + " is in operating mode " + mode +
                             ", not 3 (position control): set Operating Mode (11) to 3 with "
                             "torque off, or open with set_position_mode");
    }
    if (info.torque_on_at_open) {
      return probe_error(ErrorCode::invalid_state,
                         who + " is in operating mode " + mode +
                             " with torque on: the mode (EEPROM) can only change with torque off, "
                             "and turning it off here could drop the limb");
    }
    const std::array<std::uint8_t, 1> mode3 = {xs::kPositionControlMode};
    const std::size_t n = dxl::encode_write(ids_[j], xs::kOperatingMode, mode3, tx_).value_or(0);
    const std::array<std::size_t, 1> one = {j};
    const Attempt a = info.status_return_level >= 2 ? exchange(std::span(tx_.data(), n), one, 0)
                                                    : write_packet(std::span(tx_.data(), n));
    if (a != Attempt::ok) {
      return failed(a, "writing Operating Mode (11) = 3");
    }
    if (const Attempt r = read_register(j, xs::kOperatingMode, 1); r != Attempt::ok) {
      return failed(r, "reading Operating Mode (11) back");
    }
    info.operating_mode = replies_[0].data[0];
    if (info.operating_mode != xs::kPositionControlMode) {
      return probe_error(ErrorCode::device, who + " kept operating mode " +
                                                std::to_string(info.operating_mode) +
                                                " after Operating Mode (11) = 3 was written");
    }
  }

  // Max Position Limit (48) and Min Position Limit (52), 4 bytes each.
  if (const Attempt a = read_register(j, xs::kMaxPositionLimit, 8); a != Attempt::ok) {
    return failed(a, "reading the position limits (48, 52)");
  }
  info.max_position_limit = static_cast<std::int32_t>(dxl::le32(replies_[0].data));
  info.min_position_limit =
      static_cast<std::int32_t>(dxl::le32(std::span(replies_[0].data).subspan(4)));
  if (min_units_[j] < info.min_position_limit || max_units_[j] > info.max_position_limit) {
    return probe_error(ErrorCode::device_config,
                       who + ": the rig's servo range " + std::to_string(min_units_[j]) + ".." +
                           std::to_string(max_units_[j]) +
                           " counts is not within the servo's position limits " +
                           std::to_string(info.min_position_limit) + ".." +
                           std::to_string(info.max_position_limit) +
                           " (Min/Max Position Limit, 52/48): it would ignore such goals");
  }

  if (const Attempt a = read_register(j, xs::kHardwareErrorStatus, 1); a != Attempt::ok) {
    return failed(a, "reading Hardware Error Status (70)");
  }
  info.hardware_errors = replies_[0].data[0];
  return {};
}

Status DynamixelBus::probe() {
  if (!link_.has_stream()) {
    return probe_error(ErrorCode::io, "Dynamixel: no stream");
  }
  for (std::size_t j = 0; j < 3; ++j) {
    if (auto s = probe_servo(j); !s) {
      return s;
    }
  }
  const ServoLinkCounters before = link_.counters();
  const Attempt a =
      exchange(std::span(sync_read_present_.data(), sync_read_present_size_), kAllJoints, 4);
  if (a != Attempt::ok) {
    return probe_error(
        error_code_of(a),
        "Dynamixel on " + link_.name() + ": Sync Read of Present Position (132) failed (" +
            describe(a) + ", " +
            std::to_string((options_.link.retries + 1) * options_.link.failure_threshold) +
            " attempts)" + link_.line_noise_note(before));
  }
  for (std::size_t j = 0; j < 3; ++j) {
    servos_[j].present_position_at_open = static_cast<std::int32_t>(dxl::le32(replies_[j].data));
  }
  link_.set_state(DeviceState::inactive);
  link_.note_success();
  link_.set_error(std::string_view{});
  link_.restart_health_checks();
  for (std::size_t j = 0; j < 3; ++j) {
    if (servos_[j].hardware_errors != 0) {
      // The link works but the servo has shut down: Fault, so that reboot()
      // can clear it (open() still hands the bus over for that).
      link_.enter_fault(DeviceFault::device_error);
      link_.set_error("Dynamixel id " + std::to_string(ids_[j]) + " (" +
                      joint_label(joint_names_[j], j) + ") on " + link_.name() +
                      " reports Hardware Error Status 0x" + hex2(servos_[j].hardware_errors) +
                      ": " + xs::describe_hardware_errors(servos_[j].hardware_errors) +
                      "; reboot() clears it");
      break;
    }
  }
  return {};
}

Status DynamixelBus::after_probe_state() const {
  if (link_.state() == DeviceState::fault) {
    return Error{ErrorCode::device, std::string(link_.last_error())};
  }
  return {};
}

bool DynamixelBus::to_counts(const Units& units, std::array<std::int32_t, 3>* counts) noexcept {
  for (std::size_t j = 0; j < 3; ++j) {
    const double u = units[j];
    if (!std::isfinite(u) || u < min_units_[j] - kUnitsTolerance ||
        u > max_units_[j] + kUnitsTolerance) {
      ++link_.counters().rejected_targets;
      link_.set_error(
          "Dynamixel: joint %zu ('%s') target %.4f counts is not within %.1f..%.1f: "
          "nothing was written",
          j, joint_names_[j].c_str(), u, min_units_[j], max_units_[j]);
      return false;
    }
    (*counts)[j] =
        static_cast<std::int32_t>(std::lround(std::clamp(u, min_units_[j], max_units_[j])));
  }
  return true;
}

void DynamixelBus::fault_hardware_error(std::size_t j) noexcept {
  // The alert bit says "read Hardware Error Status" (e-Manual, Status
  // Packet): do so, to name the cause.
  std::array<char, 160> names{};
  const std::array<std::size_t, 1> one = {j};
  const Attempt a = exchange(std::span(read_hardware_[j].data(), read_hardware_size_), one, 1);
  ++link_.counters().device_errors;
  if (a == Attempt::ok) {
    servos_[j].hardware_errors = replies_[0].data[0];
    xs::format_hardware_errors(servos_[j].hardware_errors, names);
    link_.set_error(
        "Dynamixel id %u (joint %zu '%s') on %s: hardware error status 0x%02X: %s; "
        "reboot() clears it",
        static_cast<unsigned>(ids_[j]), j, joint_names_[j].c_str(), link_.name().c_str(),
        static_cast<unsigned>(servos_[j].hardware_errors), names.data());
  } else {
    link_.set_error(
        "Dynamixel id %u (joint %zu '%s') on %s: alert bit set, and reading its "
        "Hardware Error Status (70) failed",
        static_cast<unsigned>(ids_[j]), j, joint_names_[j].c_str(), link_.name().c_str());
  }
  if (link_.state() != DeviceState::reconnecting) {
    link_.enter_fault(DeviceFault::device_error);
  }
}

bool DynamixelBus::check_replies(Attempt a, std::span<const std::size_t> joints,
                                 const char* what) noexcept {
  if (a == Attempt::rejected) {
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const std::uint8_t number = replies_[i].error & 0x7FU;
      if (number != 0) {
        const std::size_t j = joints[i];
        ++link_.counters().device_errors;
        link_.set_error("Dynamixel id %u (joint %zu '%s') on %s refused %s: %.*s",
                        static_cast<unsigned>(ids_[j]), j, joint_names_[j].c_str(),
                        link_.name().c_str(), what,
                        static_cast<int>(dxl::status_error_name(number).size()),
                        dxl::status_error_name(number).data());
        break;
      }
    }
    link_.enter_fault(DeviceFault::rejected_command);
    return false;
  }
  if (a != Attempt::ok) {
    return false;
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if ((replies_[i].error & dxl::kAlertBit) != 0) {
      fault_hardware_error(joints[i]);
      return false;
    }
  }
  return true;
}

bool DynamixelBus::activate(const Units& hold_units) noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  std::array<std::int32_t, 3> counts{};
  if (!to_counts(hold_units, &counts)) {
    return false;
  }
  const Attempt a =
      exchange(std::span(sync_read_present_.data(), sync_read_present_size_), kAllJoints, 4);
  if (!check_replies(a, kAllJoints, "Sync Read of Present Position")) {
    return false;
  }
  for (std::size_t j = 0; j < 3; ++j) {
    const auto present =
        static_cast<double>(static_cast<std::int32_t>(dxl::le32(replies_[j].data)));
    if (std::abs(hold_units[j] - present) > options_.max_activation_jump_units) {
      ++link_.counters().rejected_targets;
      link_.set_error(
          "Dynamixel: joint %zu ('%s') hold %.1f counts is %.1f from where the servo "
          "stands (%.0f), more than max_activation_jump_units %.1f: not activated",
          j, joint_names_[j].c_str(), hold_units[j], std::abs(hold_units[j] - present), present,
          options_.max_activation_jump_units);
      return false;
    }
  }
  std::array<std::uint8_t, 12> data{};
  for (std::size_t j = 0; j < 3; ++j) {
    put_le32(counts[j], std::span(data).subspan(4 * j, 4));
  }
  const std::size_t n = dxl::encode_sync_write(xs::kGoalPosition, 4, ids_, data, tx_).value_or(0);
  // A Sync Write gets no status: one the line corrupted is dropped by the
  // servos unseen. So each write is read back, and sent again until every
  // servo shows it, with the budget an exchange has ((1 + retries) x
  // failure_threshold writes): the goal before the torque (a servo that
  // missed it would drive to its old goal), then the torque.
  const int rounds = (options_.link.retries + 1) * options_.link.failure_threshold;
  const auto release = [this] {
    if (link_.state() == DeviceState::inactive || link_.state() == DeviceState::active) {
      static_cast<void>(write_packet(std::span(torque_off_.data(), torque_off_size_)));
      link_.set_state(DeviceState::inactive);
    }
  };
  std::size_t missing = 3;
  for (int round = 0; round < rounds; ++round) {
    if (write_packet(std::span(tx_.data(), n)) != Attempt::ok) {
      return false;
    }
    const Attempt g =
        exchange(std::span(sync_read_goal_.data(), sync_read_goal_size_), kAllJoints, 4);
    if (!check_replies(g, kAllJoints, "Sync Read of Goal Position")) {
      release();
      return false;
    }
    missing = 3;
    for (std::size_t j = 0; j < 3; ++j) {
      if (static_cast<std::int32_t>(dxl::le32(replies_[j].data)) != counts[j]) {
        missing = j;
        break;
      }
    }
    if (missing == 3) {
      break;
    }
  }
  if (missing != 3) {
    link_.set_error(
        "Dynamixel id %u (joint %zu '%s') on %s did not take Goal Position %d (116) in %d "
        "writes: torque stays off",
        static_cast<unsigned>(ids_[missing]), missing, joint_names_[missing].c_str(),
        link_.name().c_str(), counts[missing], rounds);
    return false;
  }
  missing = 3;
  for (int round = 0; round < rounds; ++round) {
    if (write_packet(std::span(torque_on_.data(), torque_on_size_)) != Attempt::ok) {
      return false;
    }
    const Attempt t =
        exchange(std::span(sync_read_torque_.data(), sync_read_torque_size_), kAllJoints, 1);
    if (!check_replies(t, kAllJoints, "Sync Read of Torque Enable")) {
      release();
      return false;
    }
    missing = 3;
    for (std::size_t j = 0; j < 3; ++j) {
      if (replies_[j].data[0] != 1) {
        missing = j;
        break;
      }
    }
    if (missing == 3) {
      break;
    }
  }
  if (missing != 3) {
    release();
    link_.set_error("Dynamixel id %u (joint %zu '%s') on %s did not enable torque in %d writes",
                    static_cast<unsigned>(ids_[missing]), missing, joint_names_[missing].c_str(),
                    link_.name().c_str(), rounds);
    return false;
  }
  link_.restart_health_checks();
  link_.set_state(DeviceState::active);
  return true;
}

void DynamixelBus::deactivate() noexcept {
  const DeviceState s = link_.state();
  if (s == DeviceState::reconnecting || s == DeviceState::unconfigured) {
    return;
  }
  const Attempt a = write_packet(std::span(torque_off_.data(), torque_off_size_));
  if (link_.state() != DeviceState::active) {
    return;
  }
  if (a == Attempt::ok) {
    link_.set_state(DeviceState::inactive);
  } else {
    link_.set_error("Dynamixel on %s: the torque-off command did not go out", link_.name().c_str());
    link_.enter_fault(DeviceFault::timeout);
  }
}

bool DynamixelBus::health_check(std::size_t target_bytes) noexcept {
  std::copy_n(sync_read_hardware_.data(), sync_read_hardware_size_, tx_.data() + target_bytes);
  const std::span<const std::uint8_t> request(tx_.data(), target_bytes + sync_read_hardware_size_);
  bool wrote = false;
  const Attempt a = exchange(request, kAllJoints, 1, &wrote);
  if (!link_.note_folded_health_check(wrote)) {
    return false;
  }
  if (!check_replies(a, kAllJoints, "Sync Read of Hardware Error Status")) {
    return link_.state() == DeviceState::active;
  }
  for (std::size_t j = 0; j < 3; ++j) {
    if (replies_[j].data[0] != 0) {
      fault_hardware_error(j);
      return false;
    }
  }
  return true;
}

bool DynamixelBus::write_targets(const Units& units) noexcept {
  if (link_.state() != DeviceState::active) {
    ++link_.counters().rejected_targets;
    return false;
  }
  std::array<std::int32_t, 3> counts{};
  if (!to_counts(units, &counts)) {
    return false;
  }
  std::array<std::uint8_t, 12> data{};
  for (std::size_t j = 0; j < 3; ++j) {
    put_le32(counts[j], std::span(data).subspan(4 * j, 4));
  }
  const std::size_t n = dxl::encode_sync_write(xs::kGoalPosition, 4, ids_, data, tx_).value_or(0);
  if (link_.health_check_due()) {
    // Its Sync Read goes in the same write as the Sync Write (one transfer
    // on a USB adapter, not two; tx_ has room for both, kTxBytes); the
    // servos take the packets in order, and a retry repeats both (the
    // goals are the same).
    return health_check(n);
  }
  if (write_packet(std::span(tx_.data(), n)) != Attempt::ok) {
    return false;
  }
  link_.note_target_write();
  return true;
}

std::optional<ServoBus::Units> DynamixelBus::read_positions() noexcept {
  const DeviceState s = link_.state();
  if (s != DeviceState::inactive && s != DeviceState::active) {
    return std::nullopt;
  }
  const Attempt a =
      exchange(std::span(sync_read_present_.data(), sync_read_present_size_), kAllJoints, 4);
  if (!check_replies(a, kAllJoints, "Sync Read of Present Position")) {
    return std::nullopt;
  }
  Units u{};
  for (std::size_t j = 0; j < 3; ++j) {
    u[j] = static_cast<double>(static_cast<std::int32_t>(dxl::le32(replies_[j].data)));
  }
  return u;
}

Status DynamixelBus::reconnect() {
  if (auto s = link_.reconnect("Dynamixel on", [this] { return probe(); }); !s) {
    return s;
  }
  return after_probe_state();
}

Status DynamixelBus::clear_fault() {
  if (auto s = link_.clear_fault("Dynamixel on", [this] { return probe(); }); !s) {
    return s;
  }
  return after_probe_state();
}

DeviceStatus DynamixelBus::status() const {
  return link_.status("Dynamixel bus on " + link_.name());
}

Status DynamixelBus::reboot() {
  const DeviceState s = link_.state();
  if (s == DeviceState::active) {
    return Error{ErrorCode::invalid_state, "Dynamixel on " + link_.name() +
                                               ": reboot while Active (the limb would drop); "
                                               "deactivate first"};
  }
  if (s == DeviceState::reconnecting || s == DeviceState::unconfigured || !link_.has_stream()) {
    return Error{ErrorCode::invalid_state,
                 "Dynamixel on " + link_.name() + ": the link is lost; reconnect()"};
  }
  for (std::size_t j = 0; j < 3; ++j) {
    const std::size_t n = dxl::encode_reboot(ids_[j], tx_).value_or(0);
    // A servo at Status Return Level 2 answers before it restarts; the
    // Ping loop below drops that status with the rest of the stale input.
    if (const Attempt a = write_packet(std::span(tx_.data(), n)); a != Attempt::ok) {
      return probe_error(error_code_of(a), "Dynamixel on " + link_.name() + ": Reboot of id " +
                                               std::to_string(ids_[j]) + " failed (" + describe(a) +
                                               ")");
    }
  }
  // Wait for each servo to answer Ping again, on the wall clock and with a
  // bounded number of attempts (a stream that times out at once must not
  // spin).
  std::array<std::uint8_t, 16> ping{};
  const double deadline_s = ServoLink::now_s() + options_.reboot_timeout_s;
  const int max_attempts =
      static_cast<int>(std::ceil(options_.reboot_timeout_s / options_.link.reply_timeout_s)) + 1;
  for (std::size_t j = 0; j < 3; ++j) {
    const std::size_t n = dxl::encode_ping(ids_[j], ping).value_or(0);
    const std::array<std::size_t, 1> one = {j};
    bool answered = false;
    for (int i = 0; i < max_attempts && !answered; ++i) {
      answered = exchange(std::span(ping.data(), n), one, dxl::kPingStatusParams) == Attempt::ok;
      if (ServoLink::now_s() > deadline_s) {
        break;
      }
    }
    if (!answered) {
      return probe_error(ErrorCode::timeout, "Dynamixel id " + std::to_string(ids_[j]) + " (" +
                                                 joint_label(joint_names_[j], j) + ") on " +
                                                 link_.name() + " did not answer Ping within " +
                                                 std::to_string(options_.reboot_timeout_s) +
                                                 " s of its Reboot");
    }
  }
  if (auto st = probe(); !st) {
    return st;
  }
  return after_probe_state();
}

}  // namespace swingspin::drivers
