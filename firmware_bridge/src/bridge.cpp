// The bridge's behaviour (bridge.h); wire format in PROTOCOL.md.
#include "bridge.h"

#include "board.h"
#include "bridge_protocol.h"
#include "mpu6050.h"
#include "timer1.h"
#include "uart.h"

namespace fw {
namespace bridge {
namespace {

namespace bp = swingspin::bridge;

constexpr uint32_t kStatusPeriodUs = 100000;  // 10 Hz
// IMU samples go out only while the transmit ring keeps this much room
// beyond them, so a stream faster than the line (about 300 Hz at 115200
// baud) drops samples (counted) instead of starving Acks and Status.
constexpr uint8_t kReplyReserve = 96;

bp::Config g_config;
uint16_t g_min[kChannels];
uint16_t g_max[kChannels];
uint16_t g_cmd[kChannels];  // ticks, 0 = off
bool g_estop = false;
bool g_failsafe = false;
uint8_t g_failsafe_reason = bp::failsafe::kNone;
uint8_t g_reset_cause = 0;
bool g_hang = false;

uint32_t g_last_rx_us = 0;
uint32_t g_last_status_us = 0;
uint32_t g_ms_base_us = 0;
uint32_t g_uptime_ms = 0;
bool g_have_seq = false;
uint8_t g_last_seq = 0;
uint8_t g_tx_seq = 0;

uint16_t g_rx_frames = 0;
uint16_t g_crc_errors = 0;
uint16_t g_framing_errors = 0;
uint16_t g_bad_messages = 0;
uint16_t g_seq_gaps = 0;
uint16_t g_tx_dropped = 0;
uint16_t g_clamped = 0;

bp::FrameReceiver g_rx;
bp::Frame g_frame;
uint8_t g_payload[bp::kMaxPayload];
uint8_t g_wire[bp::kMaxWire];

inline void inc(uint16_t* c) {
  *c = static_cast<uint16_t>(*c + 1U);
}

void send(uint8_t type, const uint8_t* payload, uint8_t len, uint8_t reserve = 0) {
  const size_t n = bp::encode_frame(type, g_tx_seq, payload, len, g_wire, sizeof g_wire);
  if (n == 0 || n + reserve > uart::tx_free() || !uart::write(g_wire, static_cast<uint8_t>(n))) {
    inc(&g_tx_dropped);
    return;
  }
  g_tx_seq = static_cast<uint8_t>(g_tx_seq + 1U);
}

void ack(uint8_t result) {
  bp::Ack a;
  a.type = g_frame.type;
  a.seq = g_frame.seq;
  a.result = result;
  send(bp::msg::kAck, g_payload, bp::pack_ack(a, g_payload));
}

bool any_on() {
  for (uint8_t c = 0; c < kChannels; ++c) {
    if (g_cmd[c] != 0) {
      return true;
    }
  }
  return false;
}

bool armed() {
  return any_on() && !g_failsafe && !g_estop;
}

uint16_t frame_ticks() {
  return static_cast<uint16_t>(g_config.frame_us * 2U);
}

void forget_commands() {
  for (uint8_t c = 0; c < kChannels; ++c) {
    g_cmd[c] = 0;
  }
}

void publish() {
  timer1::publish(g_cmd, frame_ticks());
}

/// Clamps a nonzero command into the channel's limits (counted).
uint16_t clamp(uint8_t c, uint16_t ticks, bool* clamped) {
  if (ticks == 0) {
    return 0;
  }
  uint16_t v = ticks;
  if (v < g_min[c]) {
    v = g_min[c];
  } else if (v > g_max[c]) {
    v = g_max[c];
  }
  if (v != ticks) {
    *clamped = true;
    inc(&g_clamped);
  }
  return v;
}

void send_status() {
  bp::Status s;
  const uint32_t now = timer1::micros();
  s.flags = 0;
  s.flags |= timer1::channels_on() != 0 ? bp::flag::kOutputsOn : 0;
  s.flags |= g_failsafe ? bp::flag::kFailsafeActive : 0;
  s.flags |= g_estop ? bp::flag::kEstopLatched : 0;
  s.flags |= mpu6050::state() == bp::imu_state::kRunning ? bp::flag::kImuOk : 0;
  s.flags |= g_config.imu_stream != 0 ? bp::flag::kImuStreaming : 0;
  s.flags |= armed() ? bp::flag::kFailsafeArmed : 0;
  s.failsafe_reason = g_failsafe_reason;
  s.imu_state = mpu6050::state();
  s.reset_cause = g_reset_cause;
  s.uptime_ms = g_uptime_ms;
  const uint32_t age_ms = (now - g_last_rx_us) / 1000UL;
  s.heartbeat_age_ms = age_ms > 0xFFFFUL ? 0xFFFFU : static_cast<uint16_t>(age_ms);
  s.channels_on = timer1::channels_on();
  s.rx_frames = g_rx_frames;
  s.crc_errors = g_crc_errors;
  s.framing_errors = g_framing_errors;
  s.bad_messages = g_bad_messages;
  s.uart_overruns = uart::overruns();
  s.uart_frame_errors = uart::frame_errors();
  s.seq_gaps = g_seq_gaps;
  s.tx_dropped = g_tx_dropped;
  s.i2c_errors = mpu6050::i2c_errors();
  s.i2c_timeouts = mpu6050::i2c_timeouts();
  s.imu_samples = mpu6050::samples();
  s.clamped = g_clamped;
  s.late_edges = timer1::late_edges();
  send(bp::msg::kStatus, g_payload, bp::pack_status(s, g_payload));
  g_last_status_us = now;
}

/// The length rule (PROTOCOL.md, "Framing"): a payload of the wrong length
/// is not acted on, is counted and is answered bad_length.
void bad_length() {
  inc(&g_bad_messages);
  ack(bp::result::kBadLength);
}

void on_set_pulses() {
  bp::SetPulses m;
  if (g_frame.len >= 2 && g_frame.len == 2U + 2U * g_frame.payload[1] &&
      (g_frame.payload[1] == 0 || g_frame.payload[1] > bp::kMaxChannels)) {
    ack(bp::result::kBadValue);  // the length fits its count: the count is out of range
    return;
  }
  if (!bp::parse_set_pulses(g_frame, &m)) {
    bad_length();
    return;
  }
  if (static_cast<uint16_t>(m.first) + m.count > kChannels) {
    ack(bp::result::kBadChannel);
    return;
  }
  if (g_estop) {
    ack(bp::result::kRefusedEstop);
    return;
  }
  if (g_failsafe) {
    ack(bp::result::kRefusedFailsafe);
    return;
  }
  bool clamped = false;
  for (uint8_t i = 0; i < m.count; ++i) {
    const uint8_t c = static_cast<uint8_t>(m.first + i);
    g_cmd[c] = clamp(c, m.ticks[i], &clamped);
  }
  publish();
  ack(clamped ? bp::result::kClamped : bp::result::kOk);
}

void on_set_limits() {
  bp::SetLimits m;
  if (!bp::parse_set_limits(g_frame, &m)) {
    bad_length();
    return;
  }
  if (m.channel >= kChannels) {
    ack(bp::result::kBadChannel);
    return;
  }
  if (m.min_ticks < bp::kAbsMinTicks || m.max_ticks > bp::kAbsMaxTicks ||
      m.min_ticks >= m.max_ticks ||
      static_cast<uint32_t>(m.max_ticks) + 2U * bp::kFrameMarginUs > frame_ticks()) {
    ack(bp::result::kBadValue);
    return;
  }
  g_min[m.channel] = m.min_ticks;
  g_max[m.channel] = m.max_ticks;
  bool clamped = false;
  g_cmd[m.channel] = clamp(m.channel, g_cmd[m.channel], &clamped);
  publish();
  ack(clamped ? bp::result::kClamped : bp::result::kOk);
}

void on_set_config() {
  bp::Config c;
  if (g_frame.len != 7) {
    bad_length();
    return;
  }
  if (!bp::parse_config(g_frame, &c)) {
    ack(bp::result::kBadValue);
    return;
  }
  for (uint8_t ch = 0; ch < kChannels; ++ch) {
    if (static_cast<uint32_t>(g_max[ch]) + 2U * bp::kFrameMarginUs >
        static_cast<uint32_t>(c.frame_us) * 2U) {
      ack(bp::result::kBadValue);  // a channel's maximum pulse would not fit
      return;
    }
  }
  g_config = c;
  mpu6050::set_period_ms(c.imu_period_ms);
  publish();
  ack(bp::result::kOk);
}

void on_clear() {
  uint8_t what = 0;
  if (g_frame.len != 1) {
    bad_length();
    return;
  }
  if (!bp::parse_clear(g_frame, &what)) {
    ack(bp::result::kBadValue);
    return;
  }
  if ((what & bp::clear::kEstop) != 0) {
    g_estop = false;
  }
  if ((what & bp::clear::kFailsafe) != 0) {
    g_failsafe = false;
    g_failsafe_reason = bp::failsafe::kNone;
  }
  ack(bp::result::kOk);
  send_status();
}

void on_frame(uint32_t now_us) {
  inc(&g_rx_frames);
  g_last_rx_us = now_us;
  if (g_have_seq) {
    // Frames missing between this one and the last; a repeat (gap 255)
    // is a retransmission, not 255 lost frames.
    const uint8_t gap = static_cast<uint8_t>(g_frame.seq - g_last_seq - 1U);
    if (gap != 0xFFU) {
      g_seq_gaps = static_cast<uint16_t>(g_seq_gaps + gap);
    }
  }
  g_have_seq = true;
  g_last_seq = g_frame.seq;

  const bool empty = g_frame.len == 0;
  switch (g_frame.type) {
    case bp::msg::kHelloRequest:
      if (!empty) {
        bad_length();
        break;
      }
      send_hello();
      break;
    case bp::msg::kSetPulses:
      on_set_pulses();
      break;
    case bp::msg::kSetLimits:
      on_set_limits();
      break;
    case bp::msg::kSetConfig:
      on_set_config();
      break;
    case bp::msg::kHeartbeat:
      // Every valid frame was a heartbeat already (above).
      if (!empty) {
        bad_length();
      }
      break;
    case bp::msg::kEstop:
      // A stop is acted on whatever its length (stopping is always safe);
      // a stray payload is counted and the Ack says it was acted on.
      g_estop = true;
      forget_commands();
      publish();
      if (!empty) {
        inc(&g_bad_messages);
      }
      ack(empty ? bp::result::kOk : bp::result::kStoppedBadLength);
      send_status();
      break;
    case bp::msg::kClear:
      on_clear();
      break;
    case bp::msg::kGetStatus:
      if (!empty) {
        bad_length();
        break;
      }
      send_status();
      break;
    case bp::msg::kOutputsOff:
      forget_commands();
      publish();
      if (!empty) {
        inc(&g_bad_messages);
      }
      ack(empty ? bp::result::kOk : bp::result::kStoppedBadLength);
      break;
    case bp::msg::kWatchdogSelftest:
      if (g_frame.len != 4) {
        bad_length();
      } else if (bp::parse_watchdog_selftest(g_frame)) {
        ack(bp::result::kOk);
        g_hang = true;
      } else {
        ack(bp::result::kBadValue);
      }
      break;
    default:
      // An unknown host type, or a board-to-host type (0x80..0xFF) sent by
      // a host: not acted on, counted.
      inc(&g_bad_messages);
      ack(bp::result::kUnknownType);
      break;
  }
}

}  // namespace

void init(uint8_t reset_cause, uint32_t now_us) {
  g_config = bp::default_config();
  for (uint8_t c = 0; c < kChannels; ++c) {
    g_min[c] = bp::kDefaultMinTicks;
    g_max[c] = bp::kDefaultMaxTicks;
    g_cmd[c] = 0;
  }
  g_reset_cause = reset_cause;
  if ((reset_cause & bp::reset_cause::kWatchdog) != 0) {
    // The firmware hung and was reset: the host must acknowledge it.
    g_failsafe = true;
    g_failsafe_reason = bp::failsafe::kWatchdogReset;
  }
  g_last_rx_us = now_us;
  g_last_status_us = now_us;
  g_ms_base_us = now_us;
  g_rx.reset();
}

void on_byte(uint8_t byte, uint32_t now_us) {
  switch (g_rx.push(byte, &g_frame)) {
    case bp::RxEvent::none:
      break;
    case bp::RxEvent::frame:
      on_frame(now_us);
      break;
    case bp::RxEvent::bad_crc:
      inc(&g_crc_errors);
      break;
    case bp::RxEvent::bad_version:
      inc(&g_bad_messages);
      break;
    case bp::RxEvent::oversize:
    case bp::RxEvent::bad_cobs:
    case bp::RxEvent::too_short:
      inc(&g_framing_errors);
      break;
  }
}

void tick(uint32_t now_us) {
  while (now_us - g_ms_base_us >= 1000UL) {
    g_ms_base_us += 1000UL;
    ++g_uptime_ms;
  }
  if (armed() && now_us - g_last_rx_us > static_cast<uint32_t>(g_config.heartbeat_ms) * 1000UL) {
    g_failsafe = true;
    g_failsafe_reason = bp::failsafe::kHeartbeatTimeout;
    if (g_config.safe_state == bp::safe_state::kOff) {
      forget_commands();
      publish();
    }
    send_status();
  }
  bp::ImuSample sample;
  if (mpu6050::poll(now_us, &sample) && g_config.imu_stream != 0) {
    send(bp::msg::kImuSample, g_payload, bp::pack_imu_sample(sample, g_payload), kReplyReserve);
  }
  if (now_us - g_last_status_us >= kStatusPeriodUs) {
    send_status();
  }
}

void send_hello() {
  bp::Hello h;
  h.protocol_version = bp::kProtocolVersion;
  h.fw_major = kFwMajor;
  h.fw_minor = kFwMinor;
  h.mcu = kMcu;
  h.channels = kChannels;
  h.reset_cause = g_reset_cause;
  h.tick_ns = bp::kTickNs;
  h.accel_lsb_per_g = bp::kAccelLsbPerG;
  h.gyro_lsb_per_dps_x10 = bp::kGyroLsbPerDpsX10;
  send(bp::msg::kHello, g_payload, bp::pack_hello(h, g_payload));
}

bool latched() {
  return g_estop || g_failsafe;
}

bool hang_requested() {
  return g_hang;
}

}  // namespace bridge
}  // namespace fw
