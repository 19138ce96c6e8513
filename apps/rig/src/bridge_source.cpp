#include "swingspin/rig/bridge_source.hpp"

#include <optional>
#include <utility>

#include "device_common.hpp"
#include "swingspin/core/ahrs.hpp"
#include "swingspin/drivers/bridge.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::rig {
namespace {

using detail::serial_opener;

class BridgeSource final : public SampleSource {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const RigDescription& rig,
                                                      const std::string& port,
                                                      const DeviceSourceOptions& o);

  Status poll(std::vector<SourceSample>& out) override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::bridge; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override { return rate_hz_; }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override {
    return Eigen::Vector3d::UnitY();
  }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return false; }

 private:
  BridgeSource() = default;
  // The clock first: the bus uses it until it is gone.
  drivers::SystemClock clock_;
  std::unique_ptr<drivers::BridgeBus> bus_;
  std::optional<Ahrs> ahrs_;
  double rate_hz_ = 100.0;
  std::optional<double> last_t_s_;
  std::optional<double> last_arrival_s_;
  double next_keep_alive_s_ = 0.0;
  double next_reconnect_s_ = 0.0;
  std::string reconnect_error_;
  std::string description_;
};

Result<std::unique_ptr<SampleSource>> BridgeSource::create(const RigDescription& rig,
                                                           const std::string& port,
                                                           const DeviceSourceOptions& o) {
  for (const JointSpec& j : rig.joints) {
    if (j.servo.bus != BusKind::bridge_pwm) {
      return Error{ErrorCode::out_of_range,
                   "--bridge: rig " + rig.name + " has joint '" + j.name + "' on bus " +
                       std::string(to_string(j.servo.bus)) +
                       "; the bridge needs a rig whose joints are on bridge_pwm channels (such "
                       "as rigs/gimbal_yxy.toml, the default)"};
    }
  }
  drivers::SerialOptions so;
  so.port = port;
  so.baud = o.baud != 0 ? o.baud : 115200;
  const drivers::StreamOpener opener = serial_opener(so);
  std::unique_ptr<BridgeSource> s(new BridgeSource());
  drivers::BridgeOptions bo;
  bo.baud = so.baud;
  bo.clock = &s->clock_;
  auto bus = drivers::BridgeBus::open(rig, nullptr, opener, bo);
  if (!bus) {
    return Error{bus.error().code, "the firmware bridge on " + port + ": " + bus.error().message};
  }
  s->bus_ = std::move(bus).value();
  auto ahrs = Ahrs::create(AhrsConfig{});
  if (!ahrs) {
    return ahrs.error();
  }
  s->ahrs_ = *ahrs;
  if (bo.firmware.imu_period_ms > 0) {
    s->rate_hz_ = 1000.0 / bo.firmware.imu_period_ms;
  }
  s->description_ = "the firmware bridge's MPU-6050 on " + port +
                    format(
                        " (%.0f Hz, accel + gyro fused by swingspin's AHRS, world Y up, no "
                        "magnetometer: the heading drifts)",
                        s->rate_hz_);
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status BridgeSource::poll(std::vector<SourceSample>& out) {
  const double now = clock_.now_s();
  const DeviceState state = bus_->state();
  if ((state == DeviceState::reconnecting || state == DeviceState::fault) &&
      now >= next_reconnect_s_) {
    // Setup-time, blocking for the probe: the display pauses.
    Status st = state == DeviceState::fault ? bus_->clear_fault() : bus_->reconnect();
    reconnect_error_ = st ? std::string() : st.error().message;
    next_reconnect_s_ = clock_.now_s() + 1.0;
    if (st) {
      ahrs_->reset();  // a gap: start-up again
    }
  }
  const double after_reconnect = clock_.now_s();
  // The servos are never activated here, so the firmware's failsafe is not
  // armed; a heartbeat now and then keeps its heartbeat age honest anyway.
  if (after_reconnect >= next_keep_alive_s_) {
    (void)bus_->keep_alive();
    next_keep_alive_s_ = after_reconnect + 0.1;
  } else {
    (void)bus_->poll();
  }
  while (std::optional<RawImuSample> raw = bus_->imu().next()) {
    const AhrsStep step = ahrs_->update(*raw);
    if (step == AhrsStep::rejected_non_finite || step == AhrsStep::rejected_time) {
      continue;  // never shown: the estimate did not take it
    }
    last_t_s_ = raw->t_s;
    last_arrival_s_ = after_reconnect;
    SourceSample o;
    o.t_s = raw->t_s;
    o.q_world_imu = ahrs_->q_world_imu();
    o.raw = *raw;
    o.sensor_calibration = static_cast<std::uint8_t>(ahrs_->status().initialising ? 0 : 2);
    out.push_back(o);
  }
  return {};
}

SourceStatus BridgeSource::status() const {
  SourceStatus st;
  st.now_s = clock_.now_s();
  if (last_arrival_s_) {
    st.age_s = st.now_s - *last_arrival_s_;
    st.stale = *st.age_s > 3.0 / rate_hz_;
  }
  st.fault = bus_->fault();
  st.fault_message = std::string(bus_->last_error());
  if (const auto imu_state = bus_->imu().state();
      imu_state &&
      (*imu_state == bridge::imu_state::kMissing || *imu_state == bridge::imu_state::kWrongId)) {
    st.fault_message += (st.fault_message.empty() ? "" : "; ") +
                        std::string(*imu_state == bridge::imu_state::kMissing
                                        ? "the bridge's IMU does not answer (missing or failing)"
                                        : "the bridge's IMU is not an MPU-6050 (WHO_AM_I)");
  }
  if (!reconnect_error_.empty()) {
    st.fault_message +=
        (st.fault_message.empty() ? "" : "; ") + std::string("reconnecting: ") + reconnect_error_;
  }
  if (ahrs_->started()) {
    st.sensor_calibration = static_cast<std::uint8_t>(ahrs_->status().initialising ? 0 : 2);
  }
  st.calibration_detail = !ahrs_->started()              ? "AHRS: no sample yet"
                          : ahrs_->status().initialising ? "AHRS converging (start-up)"
                                                         : "AHRS converged (no magnetometer)";
  return st;
}
}  // namespace

Result<std::unique_ptr<SampleSource>> open_bridge_source(const RigDescription& rig,
                                                         const std::string& port,
                                                         const DeviceSourceOptions& options) {
  return BridgeSource::create(rig, port, options);
}

}  // namespace swingspin::rig
