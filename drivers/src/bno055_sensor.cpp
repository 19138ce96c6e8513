// Bno055Sensor: setup, transactions with retries, the polls of the reader
// (datasheet BST-BNO055-DS000 sections 3.3, 3.4, 3.6.4, 4.7; see bno055.hpp;
// the thread, staleness and faults are ThreadedSensor's).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "swingspin/drivers/bno055.hpp"

namespace swingspin::drivers {

using bno055::OperatingMode;
using bno055::UartStatus;

struct Bno055Sensor::Transaction {
  enum class Outcome : std::uint8_t { ok, status, timeout, malformed, link_lost, io_error };
  Outcome outcome = Outcome::ok;
  UartStatus status = UartStatus::read_fail;
  int attempts = 0;
  int os_error = 0;
};

namespace {

// QUA_Data_w_LSB (0x20) through SYS_ERR (0x3A): quaternion, calibration and
// system status in one request.
constexpr std::size_t kPollBytes = bno055::reg::sys_err - bno055::reg::qua + 1;
static_assert(kPollBytes == 27);
// Wait after a bus over-run before repeating: the chip is busy with the
// fusion; a fusion step takes well under a millisecond.
constexpr double kOverrunPause_s = 0.002;
// Quiet time that ends a garbled reply (a byte at 115200 takes 87 us).
constexpr double kSettleQuiet_s = 0.005;
// After a reset the chip may need longer than the nominal 650 ms to answer.
constexpr double kBootWindow_s = 1.0;
// Polls in a row with the chip out of fusion before it counts as reset.
constexpr int kNotRunningPollsToFault = 3;

Error option_error(const std::string& what) {
  return Error{ErrorCode::out_of_range, "bno055 options: " + what};
}

Status check_options(const Bno055Options& o) {
  if (!std::isfinite(o.reply_timeout_s) || !(o.reply_timeout_s > 0.0) || o.reply_timeout_s > 10.0) {
    return option_error("reply_timeout_s must lie in (0, 10] s, got " +
                        std::to_string(o.reply_timeout_s));
  }
  if (o.retries < 0 || o.retries > 100) {
    return option_error("retries must lie in [0, 100], got " + std::to_string(o.retries));
  }
  if (!std::isfinite(o.sample_rate_hz) || !(o.sample_rate_hz > 0.0) || o.sample_rate_hz > 200.0) {
    return option_error("sample_rate_hz must lie in (0, 200] Hz, got " +
                        std::to_string(o.sample_rate_hz));
  }
  if (o.stale_after_periods < 1 || o.stale_after_periods > 1000) {
    return option_error("stale_after_periods must lie in [1, 1000], got " +
                        std::to_string(o.stale_after_periods));
  }
  if (o.write_chunk_bytes && (*o.write_chunk_bytes < 1 || *o.write_chunk_bytes > 132)) {
    return option_error("write_chunk_bytes must lie in [1, 132], got " +
                        std::to_string(*o.write_chunk_bytes));
  }
  if (!std::isfinite(o.chunk_pause_s) || o.chunk_pause_s < 0.0 || o.chunk_pause_s > 0.1) {
    return option_error("chunk_pause_s must lie in [0, 0.1] s, got " +
                        std::to_string(o.chunk_pause_s));
  }
  if (Result<bno055::AxisRemapRegisters> r = bno055::encode_axis_remap(o.axis_remap); !r) {
    return Error{r.error().code, "bno055 options: " + r.error().message};
  }
  return {};
}

StalenessRule rule_of(const Bno055Options& o) noexcept {
  return {o.stale_after_periods, o.detect_frozen};
}

}  // namespace

Bno055Sensor::Bno055Sensor(std::unique_ptr<ByteStream> stream, ByteStreamOpener reopen,
                           Clock& clock, const Bno055Options& options)
    : ThreadedSensor(clock, "bno055 on " + stream->name(), rule_of(options)),
      stream_(std::move(stream)),
      reopen_(std::move(reopen)),
      options_(options),
      fusion_mode_(options.mode == Bno055FusionMode::imu ? OperatingMode::imu
                                                         : OperatingMode::ndof) {
  set_period_s(1.0 / options.sample_rate_hz);
  if (options.output_axes == Bno055OutputAxes::chip) {
    q_remapped_out_ = bno055::remap_rotation(options.axis_remap).inverse();
  }
}

Result<std::unique_ptr<Bno055Sensor>> Bno055Sensor::open(std::unique_ptr<ByteStream> stream,
                                                         ByteStreamOpener reopen, Clock& clock,
                                                         const Bno055Options& options) {
  if (!stream) {
    return Error{ErrorCode::io, "bno055: no byte stream given"};
  }
  if (Status ok = check_options(options); !ok) {
    return ok.error();
  }
  std::optional<bno055::CalibrationProfile> profile;
  if (options.calibration_file) {
    Result<bno055::CalibrationProfile> p = bno055::load_calibration_file(*options.calibration_file);
    if (!p) {
      return Error{p.error().code, "bno055 on " + stream->name() + ": " + p.error().message};
    }
    profile = *p;
  }
  // The constructor is private: make_unique cannot reach it.
  std::unique_ptr<Bno055Sensor> s(
      new Bno055Sensor(std::move(stream), std::move(reopen), clock, options));
  if (Status ok = s->setup(profile); !ok) {
    return ok.error();
  }
  s->start_reader();
  return s;
}

Bno055Sensor::~Bno055Sensor() {
  stop_reader();
}

// Transactions ----------------------------------------------------------------

bool Bno055Sensor::send(std::span<const std::uint8_t> request, Transaction& t) noexcept {
  const std::size_t chunk = options_.write_chunk_bytes.value_or(request.size());
  std::size_t sent = 0;
  while (sent < request.size()) {
    if (sent > 0) {
      clock().sleep_until(clock().now_s() + options_.chunk_pause_s);
    }
    const std::size_t n = std::min(chunk, request.size() - sent);
    const IoResult w = stream_->write(request.subspan(sent, n), options_.reply_timeout_s);
    if (w.status == IoStatus::link_lost) {
      t.outcome = Transaction::Outcome::link_lost;
      return false;
    }
    if (!w.ok()) {
      t.outcome = Transaction::Outcome::io_error;
      t.os_error = w.os_error;
      return false;
    }
    sent += n;
  }
  return true;
}

Bno055Sensor::Transaction Bno055Sensor::transact(std::span<const std::uint8_t> request,
                                                 std::span<std::uint8_t> reply_data,
                                                 bool is_read) noexcept {
  using Outcome = Transaction::Outcome;
  Transaction t;
  // Reads the rest of a garbled reply until the line is quiet, so the next
  // attempt starts clean.
  const auto settle = [this] {
    std::array<std::uint8_t, 64> scratch{};
    for (int i = 0; i < 64; ++i) {
      const IoResult r = stream_->read(scratch, kSettleQuiet_s);
      if (r.bytes == 0 || r.status == IoStatus::link_lost) {
        break;
      }
    }
    stream_->flush_input();
  };
  const int attempts = 1 + options_.retries;
  for (int a = 0; a < attempts; ++a) {
    if (a > 0) {
      // A stop is waiting for the reader: give up rather than retry (the
      // destructor should not wait out every retry's timeout).
      if (stopping()) {
        break;
      }
      counters_.retries.fetch_add(1, std::memory_order_relaxed);
    }
    t.attempts = a + 1;
    stream_->flush_input();
    if (!send(request, t)) {
      if (t.outcome == Outcome::link_lost) {
        break;
      }
      continue;
    }
    std::array<std::uint8_t, 2> head{};
    IoResult r = stream_->read(head, options_.reply_timeout_s);
    if (r.status == IoStatus::link_lost || stream_->input_waiting() < 0) {
      t.outcome = Outcome::link_lost;
      break;
    }
    if (!r.ok()) {
      counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
      t.outcome = r.status == IoStatus::timeout ? Outcome::timeout : Outcome::io_error;
      t.os_error = r.os_error;
      if (r.bytes > 0) {
        settle();
      }
      continue;
    }
    const bno055::ReplyHeader h = bno055::decode_reply_header(head[0], head[1]);
    if (h.kind == bno055::ReplyHeader::Kind::status) {
      if (h.status == UartStatus::write_success) {
        if (!is_read) {
          t.outcome = Outcome::ok;
          break;
        }
        counters_.bad_replies.fetch_add(1, std::memory_order_relaxed);
        t.outcome = Outcome::malformed;
        continue;
      }
      t.outcome = Outcome::status;
      t.status = h.status;
      if (h.status == UartStatus::bus_over_run) {
        counters_.overruns.fetch_add(1, std::memory_order_relaxed);
        clock().sleep_until(clock().now_s() + kOverrunPause_s);
      }
      if (bno055::is_transient(h.status)) {
        continue;
      }
      break;
    }
    if (h.kind == bno055::ReplyHeader::Kind::malformed || !is_read ||
        h.length != reply_data.size()) {
      counters_.bad_replies.fetch_add(1, std::memory_order_relaxed);
      t.outcome = Outcome::malformed;
      settle();
      continue;
    }
    r = stream_->read(reply_data, options_.reply_timeout_s);
    if (r.status == IoStatus::link_lost) {
      t.outcome = Outcome::link_lost;
      break;
    }
    if (!r.ok()) {
      counters_.timeouts.fetch_add(1, std::memory_order_relaxed);
      t.outcome = Outcome::timeout;
      continue;
    }
    t.outcome = Outcome::ok;
    break;
  }
  counters_.transactions.fetch_add(1, std::memory_order_relaxed);
  return t;
}

Error Bno055Sensor::error_of(const Transaction& t, std::string_view what) const {
  using Outcome = Transaction::Outcome;
  const std::string tries =
      " (" + std::to_string(t.attempts) + " attempt" + (t.attempts == 1 ? "" : "s") + ")";
  const std::string w(what);
  switch (t.outcome) {
    case Outcome::ok:
      break;
    case Outcome::status:
      return Error{ErrorCode::device, name() + ": " + w + " answered EE " +
                                          bno055::hex_byte(static_cast<std::uint8_t>(t.status)) +
                                          " (" + std::string(bno055::to_string(t.status)) + ")" +
                                          tries};
    case Outcome::timeout: {
      std::string hint;
      if (t.attempts > 1 || options_.retries == 0) {
        hint = ": is it powered, wired TX to RX, in UART mode (PS1 high, PS0 low), at 115200 baud?";
      }
      return Error{ErrorCode::timeout, name() + ": no reply to " + w + " within " +
                                           std::to_string(options_.reply_timeout_s) + " s" + tries +
                                           hint};
    }
    case Outcome::malformed:
      return Error{ErrorCode::device, name() + ": " + w + " got replies that are not BNO055 " +
                                          "UART replies (BB len data / EE status)" + tries};
    case Outcome::link_lost:
      return Error{ErrorCode::io, name() + ": link lost during " + w};
    case Outcome::io_error:
      return Error{ErrorCode::io, name() + ": I/O error during " + w + " (errno " +
                                      std::to_string(t.os_error) + ")"};
  }
  return Error{ErrorCode::device, name() + ": " + w + " failed"};
}

Status Bno055Sensor::read_registers(std::uint8_t reg, std::span<std::uint8_t> out,
                                    std::string_view what) {
  const bno055::ReadRequest req = bno055::encode_read(reg, out.size());
  const Transaction t = transact(req, out, true);
  if (t.outcome != Transaction::Outcome::ok) {
    return error_of(t, what);
  }
  return {};
}

Status Bno055Sensor::write_registers(std::uint8_t reg, std::span<const std::uint8_t> data,
                                     std::string_view what) {
  const bno055::WriteRequest req = bno055::encode_write(reg, data);
  const Transaction t = transact(req.span(), {}, false);
  if (t.outcome != Transaction::Outcome::ok) {
    return error_of(t, what);
  }
  return {};
}

// Setup (sections 3.3, 3.4, 3.6.4) ---------------------------------------------

Status Bno055Sensor::set_mode(OperatingMode mode) {
  const std::array<std::uint8_t, 1> value{static_cast<std::uint8_t>(mode)};
  const std::string what = "OPR_MODE write (" + std::string(bno055::to_string(mode)) + ")";
  if (Status ok = write_registers(bno055::reg::opr_mode, value, what); !ok) {
    return ok;
  }
  // Table 3-6. Until the first switch the previous mode is unknown: wait as
  // for the longer direction.
  clock().sleep_until(clock().now_s() + bno055::mode_switch_delay_s(mode_, mode));
  mode_ = mode;
  return {};
}

Status Bno055Sensor::setup(const std::optional<bno055::CalibrationProfile>& profile) {
  using bno055::hex_byte;
  namespace reg = bno055::reg;
  stream_->flush_input();
  // Unknown until we set it: assume an operation mode (the longer delay).
  mode_ = OperatingMode::ndof;

  const auto probe = [this]() -> Status {
    std::array<std::uint8_t, 1> id{};
    const bno055::ReadRequest req = bno055::encode_read(reg::chip_id, id.size());
    Transaction t = transact(req, id, true);
    if (t.outcome == Transaction::Outcome::status && t.status == UartStatus::invalid_address) {
      // Register page 1 is selected (0x00 is reserved there): PAGE_ID sits
      // at 0x07 on both pages.
      const std::array<std::uint8_t, 1> page0{0};
      if (Status p = write_registers(reg::page_id, page0, "PAGE_ID write"); !p) {
        return p;
      }
      t = transact(req, id, true);
    }
    if (t.outcome != Transaction::Outcome::ok) {
      return error_of(t, "CHIP_ID read");
    }
    if (id[0] != bno055::kChipId) {
      return Error{ErrorCode::device, name() + ": CHIP_ID read " + hex_byte(id[0]) +
                                          " (expected 0xA0): not a BNO055, or another "
                                          "device on this port"};
    }
    return {};
  };
  if (Status ok = probe(); !ok) {
    return ok;
  }

  if (options_.reset_on_open) {
    // The chip may reset before it answers: the reply does not matter.
    const std::array<std::uint8_t, 1> reset{bno055::kSysTriggerReset};
    const bno055::WriteRequest req = bno055::encode_write(reg::sys_trigger, reset);
    Transaction t;
    if (!send(req.span(), t) && t.outcome == Transaction::Outcome::link_lost) {
      return error_of(t, "SYS_TRIGGER reset");
    }
    const double reset_s = clock().now_s();
    clock().sleep_until(reset_s + bno055::kResetTime_s);
    stream_->flush_input();
    for (;;) {
      Status ok = probe();
      if (ok) {
        break;
      }
      if (ok.error().code != ErrorCode::timeout ||
          clock().now_s() > reset_s + bno055::kResetTime_s + kBootWindow_s) {
        return Error{ok.error().code, ok.error().message + " (after a reset)"};
      }
    }
    mode_ = OperatingMode::config;  // the reset state
  }

  if (Status ok = set_mode(OperatingMode::config); !ok) {
    return ok;
  }
  const std::array<std::uint8_t, 1> page0{0};
  if (Status ok = write_registers(reg::page_id, page0, "PAGE_ID write"); !ok) {
    return ok;
  }
  bno055::UnitSelection units;
  const std::array<std::uint8_t, 1> unit_sel{bno055::encode_unit_sel(units)};
  if (Status ok = write_registers(reg::unit_sel, unit_sel, "UNIT_SEL write"); !ok) {
    return ok;
  }
  const std::array<std::uint8_t, 1> normal_power{0};
  if (Status ok = write_registers(reg::pwr_mode, normal_power, "PWR_MODE write"); !ok) {
    return ok;
  }

  // Axis remap (section 3.4): the chip ignores an invalid remap silently, so
  // read it back.
  const Result<bno055::AxisRemapRegisters> remap = bno055::encode_axis_remap(options_.axis_remap);
  if (!remap) {
    return remap.error();
  }
  const std::array<std::uint8_t, 2> map{remap->config, remap->sign};
  if (Status ok = write_registers(reg::axis_map_config, map, "AXIS_MAP_CONFIG/SIGN write"); !ok) {
    return ok;
  }
  std::array<std::uint8_t, 2> map_back{};
  if (Status ok = read_registers(reg::axis_map_config, map_back, "AXIS_MAP_CONFIG/SIGN read");
      !ok) {
    return ok;
  }
  if (map_back != map) {
    return Error{ErrorCode::device,
                 name() + ": axis remap " + bno055::format_axis_remap(options_.axis_remap) +
                     " written as " + hex_byte(map[0]) + " " + hex_byte(map[1]) + " reads back " +
                     hex_byte(map_back[0]) + " " + hex_byte(map_back[1])};
  }

  if (profile) {
    const std::array<std::uint8_t, bno055::kProfileBytes> bytes = bno055::encode_profile(*profile);
    if (Status ok = write_registers(reg::calibration_profile, bytes, "calibration profile write");
        !ok) {
      return ok;
    }
  }

  if (Status ok = set_mode(fusion_mode_); !ok) {
    return ok;
  }
  std::array<std::uint8_t, 1> mode_back{};
  if (Status ok = read_registers(reg::opr_mode, mode_back, "OPR_MODE read"); !ok) {
    return ok;
  }
  if (mode_back[0] != static_cast<std::uint8_t>(fusion_mode_)) {
    return Error{ErrorCode::device, name() + ": OPR_MODE reads " + hex_byte(mode_back[0]) +
                                        " after writing " +
                                        hex_byte(static_cast<std::uint8_t>(fusion_mode_)) + " (" +
                                        std::string(bno055::to_string(fusion_mode_)) + ")"};
  }
  not_running_polls_ = 0;
  return {};
}

Status Bno055Sensor::with_config_mode(const std::function<Status()>& body) {
  Status result = set_mode(OperatingMode::config);
  if (result) {
    result = body();
  }
  // Back to the fusion whatever happened in between.
  Status back = set_mode(fusion_mode_);
  if (result && !back) {
    result = back;
  }
  return result;
}

// Calibration profile (section 3.6.4) ----------------------------------------

Status Bno055Sensor::save_calibration(const std::filesystem::path& path) {
  if (latched() == DeviceFault::link_lost || !stream_) {
    return Error{ErrorCode::io, name() + ": link lost: reconnect() before saving the calibration"};
  }
  stop_reader();
  std::optional<bno055::CalibrationStatus> status;
  if (const std::uint16_t c = calib_stat_.load(); (c & 0x100U) != 0) {
    status = bno055::decode_calib_stat(static_cast<std::uint8_t>(c & 0xFFU));
  }
  std::array<std::uint8_t, bno055::kProfileBytes> bytes{};
  Status ok = with_config_mode([&] {
    return read_registers(bno055::reg::calibration_profile, bytes, "calibration profile read");
  });
  if (!ok && ok.error().code == ErrorCode::io) {
    latch(DeviceFault::link_lost, ok.error().message);
  }
  start_reader();
  if (!ok) {
    return ok;
  }
  return bno055::save_calibration_file(path, bno055::decode_profile(bytes), status);
}

Status Bno055Sensor::load_calibration(const std::filesystem::path& path) {
  Result<bno055::CalibrationProfile> profile = bno055::load_calibration_file(path);
  if (!profile) {
    return Error{profile.error().code, name() + ": " + profile.error().message};
  }
  if (latched() == DeviceFault::link_lost || !stream_) {
    return Error{ErrorCode::io, name() + ": link lost: reconnect() before loading a calibration"};
  }
  stop_reader();
  const std::array<std::uint8_t, bno055::kProfileBytes> bytes = bno055::encode_profile(*profile);
  Status ok = with_config_mode([&] {
    return write_registers(bno055::reg::calibration_profile, bytes, "calibration profile write");
  });
  if (!ok && ok.error().code == ErrorCode::io) {
    latch(DeviceFault::link_lost, ok.error().message);
  }
  start_reader();
  return ok;
}

// The lifecycle face (ThreadedSensor's reconnect and clear_fault) -------------------

Status Bno055Sensor::reopen() {
  if (!reopen_) {
    return Error{ErrorCode::io, name() + ": no way to reopen the stream (no opener given)"};
  }
  stream_.reset();
  Result<std::unique_ptr<ByteStream>> s = reopen_();
  if (!s) {
    return Error{s.error().code, name() + ": reopen failed: " + s.error().message};
  }
  if (!*s) {
    return Error{ErrorCode::io, name() + ": the opener gave no stream"};
  }
  stream_ = std::move(*s);
  return {};
}

Status Bno055Sensor::reconfigure() {
  std::optional<bno055::CalibrationProfile> profile;
  if (options_.calibration_file) {
    Result<bno055::CalibrationProfile> p =
        bno055::load_calibration_file(*options_.calibration_file);
    if (!p) {
      return Error{p.error().code, name() + ": " + p.error().message};
    }
    profile = *p;
  }
  return setup(profile);
}

DeviceCounters Bno055Sensor::device_counters() const noexcept {
  constexpr auto r = std::memory_order_relaxed;
  DeviceCounters c;
  c.transactions = counters_.transactions.load(r);
  c.retries = counters_.retries.load(r);
  c.timeouts = counters_.timeouts.load(r);
  c.bad_replies = counters_.bad_replies.load(r);
  c.samples = counters_.samples.load(r);
  return c;
}

// The reader ---------------------------------------------------------------------

bool Bno055Sensor::poll_once() noexcept {
  if (options_.polling != Bno055Polling::caller || latched() != DeviceFault::none || !stream_) {
    return false;
  }
  const std::uint64_t before = counters_.samples.load(std::memory_order_relaxed);
  poll();
  return counters_.samples.load(std::memory_order_relaxed) != before;
}

void Bno055Sensor::run_reader(const std::stop_token& stop) noexcept {
  double next_s = clock().now_s();
  while (!stop.stop_requested() && latched() == DeviceFault::none) {
    poll();
    next_s += period_s();
    // Fallen behind by more than a period (a slow reply): start a new grid
    // rather than polling back to back.
    const double now_s = clock().now_s();
    if (now_s > next_s + period_s()) {
      next_s = now_s;
    }
    // A sleep may end early (a signal, a simulated clock): poll only once the
    // deadline has passed, so the grid never runs ahead. A poll that latched
    // a fault ends the reader at once, without a last sleep: whoever saw the
    // fault may be joining it already (reconnect()), and a clock that only
    // its owner moves would never wake it.
    while (!stop.stop_requested() && latched() == DeviceFault::none && clock().now_s() < next_s) {
      clock().sleep_until(next_s);
    }
  }
}

void Bno055Sensor::poll() noexcept {
  namespace reg = bno055::reg;
  std::array<std::uint8_t, kPollBytes> data{};
  const bno055::ReadRequest req = bno055::encode_read(reg::qua, data.size());
  const Transaction t = transact(req, data, true);
  if (t.outcome == Transaction::Outcome::link_lost) {
    latch(DeviceFault::link_lost, "link lost (the reader stopped: reconnect())");
    return;
  }
  if (t.outcome != Transaction::Outcome::ok) {
    return;  // counted; shows as staleness if it lasts
  }
  const std::uint8_t calib = data[reg::calib_stat - reg::qua];
  const std::uint8_t sys_status = data[reg::sys_status - reg::qua];
  const std::uint8_t sys_err = data[reg::sys_err - reg::qua];
  calib_stat_.store(static_cast<std::uint16_t>(0x100U | calib), std::memory_order_relaxed);
  const std::optional<bno055::SystemStatus> status = bno055::decode_sys_status(sys_status);
  if (status == bno055::SystemStatus::system_error) {
    latch(DeviceFault::device_error, "SYS_STATUS system error, SYS_ERR " +
                                         bno055::hex_byte(sys_err) + " (" +
                                         std::string(bno055::describe_sys_err(sys_err)) + ")");
    return;
  }
  if (status != bno055::SystemStatus::fusion_running) {
    if (++not_running_polls_ >= kNotRunningPollsToFault) {
      const std::string what = status ? std::string(bno055::to_string(*status))
                                      : "unknown value " + bno055::hex_byte(sys_status);
      latch(DeviceFault::device_error, "the chip left its fusion mode (SYS_STATUS " +
                                           std::to_string(sys_status) + ", " + what +
                                           "): it has probably reset; reconnect() configures it");
    }
    return;
  }
  not_running_polls_ = 0;
  const std::span<const std::uint8_t, 8> qua(data.data(), 8);
  const std::optional<Rotation> q = bno055::quaternion_rotation(bno055::decode_quaternion(qua));
  if (!q) {
    counters_.bad_samples.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // Bno055OutputAxes::chip: turned back into the chip's own axes (the
  // identity otherwise).
  feed().publish(clock().now_s(), *q * q_remapped_out_, bno055::decode_calib_stat(calib).sys, qua);
  counters_.samples.fetch_add(1, std::memory_order_relaxed);
}

// Readers (any thread) ---------------------------------------------------------

std::optional<bno055::CalibrationStatus> Bno055Sensor::calibration() const noexcept {
  const std::uint16_t c = calib_stat_.load(std::memory_order_relaxed);
  if ((c & 0x100U) == 0) {
    return std::nullopt;
  }
  return bno055::decode_calib_stat(static_cast<std::uint8_t>(c & 0xFFU));
}

Bno055Counters Bno055Sensor::counters() const noexcept {
  constexpr auto r = std::memory_order_relaxed;
  return {counters_.transactions.load(r), counters_.retries.load(r),     counters_.overruns.load(r),
          counters_.timeouts.load(r),     counters_.bad_replies.load(r), counters_.samples.load(r),
          counters_.bad_samples.load(r)};
}

}  // namespace swingspin::drivers
