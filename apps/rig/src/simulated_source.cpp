#include "swingspin/rig/simulated_source.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "swingspin/core/ahrs.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/motions.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rig/text.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/sim/sim_raw_imu.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::rig {
namespace {

/// The loop's rate: a tick, and a read of the sensors, every 5 ms of rig
/// time (simulated_source.hpp).
constexpr double kRate_hz = 200.0;
/// Unpaced, one poll moves the rig on by this much.
constexpr double kUnpacedChunk_s = 0.05;
/// Paced, a poll that finds the rig further behind than this (the process
/// was suspended, the machine is overloaded) lets the rest go rather than
/// catch up in one burst.
constexpr double kMaxCatchUp_s = 0.25;

/// The rig with its joints slowed to `speed_deg_s` (the accelerations in
/// proportion), so a scripted motion can be followed by eye.
RigDescription slowed(const RigDescription& rig, double speed_deg_s) {
  RigDescription out = rig;
  const double limit = deg_to_rad(speed_deg_s);
  for (JointSpec& j : out.joints) {
    if (j.max_speed_rad_s > limit) {
      const double ratio = limit / j.max_speed_rad_s;
      j.max_speed_rad_s = limit;
      j.max_accel_rad_s2 *= ratio;
    }
  }
  return out;
}

class SimulatedSource final : public SampleSource {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const RigDescription& rig,
                                                      const SimSourceOptions& o);

  Status poll(std::vector<SourceSample>& out) override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::simulated; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override { return rate_hz_; }
  [[nodiscard]] bool paced() const noexcept override { return options_.pace > 0.0; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override {
    return Eigen::Vector3d::UnitY();
  }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return options_.two_sensors; }
  [[nodiscard]] bool performs_actions() const noexcept override { return true; }
  Status perform(RigAction action) override;
  [[nodiscard]] bool action_done() const noexcept override { return done_; }
  [[nodiscard]] std::optional<Rotation> true_q_humerus_imu() const noexcept override {
    return true_mounting_;
  }

 private:
  explicit SimulatedSource(const SimSourceOptions& o) : options_(o) {}
  Status set_steps(sequence::Sequence seq, bool repeat);
  Status schedule();
  Status step(std::vector<SourceSample>& out);
  void read_sensors(std::vector<SourceSample>& out);
  [[nodiscard]] double now_s() const noexcept { return session_->time_s(); }
  [[nodiscard]] sim::SimRig& sim() noexcept { return *session_->simulated_rig(); }

  SimSourceOptions options_;
  /// The rig: a session on the simulated backend (its controller, planner
  /// and loop); its SimRig carries the sensors.
  std::unique_ptr<RigSession> session_;
  std::unique_ptr<sim::SimRawImu> raw_humerus_;
  std::unique_ptr<sim::SimRawImu> raw_thorax_;
  std::optional<Ahrs> ahrs_humerus_;
  std::optional<Ahrs> ahrs_thorax_;
  double fused_latency_s_ = 0.0;
  double rate_hz_ = 100.0;
  Rotation true_mounting_ = Rotation::identity();

  std::string motion_name_;
  std::vector<sequence::Step> steps_;
  bool repeat_ = true;
  std::size_t next_step_ = 0;
  double hold_until_s_ = 0.0;
  bool done_ = false;

  std::optional<double> last_fused_t_s_;
  std::optional<double> newest_t_s_;
  std::optional<std::uint8_t> last_calibration_;

  drivers::SystemClock system_clock_;
  const Clock& wall_ = options_.wall != nullptr ? *options_.wall : system_clock_;
  double wall_anchor_s_ = 0.0;
  double rig_anchor_s_ = 0.0;
  std::string description_;
};

Result<std::unique_ptr<SampleSource>> SimulatedSource::create(const RigDescription& rig,
                                                              const SimSourceOptions& o) {
  if (!(std::isfinite(o.pace) && o.pace >= 0.0)) {
    return Error{ErrorCode::out_of_range, "--pace must be 0 (as fast as it goes) or positive"};
  }
  if (!(std::isfinite(o.motion_speed_deg_s) && o.motion_speed_deg_s > 0.0)) {
    return Error{ErrorCode::out_of_range, "--motion-speed-deg-s must be positive"};
  }
  if (!std::isfinite(o.mount_error_deg) || std::abs(o.mount_error_deg) > 180.0) {
    return Error{ErrorCode::out_of_range, "--mount-error-deg must be within -180..180"};
  }
  Result<Rotation> error_rot =
      o.mount_error_deg == 0.0
          ? Result<Rotation>(Rotation::identity())
          : Rotation::from_axis_angle(o.mount_error_axis, deg_to_rad(o.mount_error_deg));
  if (!error_rot) {
    return Error{error_rot.error().code, "--mount-error-axis: " + error_rot.error().message};
  }

  std::unique_ptr<SimulatedSource> s(new SimulatedSource(o));
  const RigDescription moving = slowed(rig, o.motion_speed_deg_s);
  SessionOptions so;
  so.rate_hz = kRate_hz;
  so.realtime = false;  // the source paces itself against the wall clock (poll)
  sim::SimConfig& config = so.sim;
  config.imu = o.typical_errors ? sim::typical_imu_config(o.seed) : sim::SimImuConfig{};
  config.imu.seed = o.seed;
  sim::SimRawImuConfig raw_config =
      o.typical_errors ? sim::typical_raw_imu_config(o.seed) : sim::SimRawImuConfig{};
  raw_config.seed = o.seed;
  if (!o.raw) {
    config.imu.q_mount_error = *error_rot * config.imu.q_mount_error;
    s->true_mounting_ = moving.q_humerus_imu * config.imu.q_mount_error;
    if (o.two_sensors) {
      sim::SimImuConfig thorax =
          o.typical_errors ? sim::typical_imu_config(o.seed + 1) : sim::SimImuConfig{};
      thorax.seed = o.seed + 1;
      thorax.q_mount_error = Rotation::identity();
      config.thorax_imu = thorax;
    }
  }
  auto session = RigSession::open_simulated(moving, so);
  if (!session) {
    return Error{session.error().code, "simulated rig: " + session.error().message};
  }
  s->session_ = std::move(session).value();
  s->fused_latency_s_ = config.imu.latency_s;
  s->rate_hz_ = config.imu.sample_rate_hz;
  if (o.raw) {
    raw_config.q_mount_error = *error_rot * raw_config.q_mount_error;
    s->true_mounting_ = moving.q_humerus_imu * raw_config.q_mount_error;
    auto h = sim::SimRawImu::on_humerus(s->sim().model(), s->sim().clock(), raw_config);
    if (!h) {
      return Error{h.error().code, "simulated raw sensor: " + h.error().message};
    }
    s->raw_humerus_ = std::move(h).value();
    auto ahrs = Ahrs::create(AhrsConfig{});
    if (!ahrs) {
      return ahrs.error();
    }
    s->ahrs_humerus_ = *ahrs;
    if (o.two_sensors) {
      sim::SimRawImuConfig thorax = raw_config;
      thorax.q_mount_error = Rotation::identity();
      thorax.seed = o.seed + 1;
      auto t = sim::SimRawImu::on_thorax(s->sim().clock(), Rotation::identity(), thorax);
      if (!t) {
        return Error{t.error().code, "simulated sternum sensor: " + t.error().message};
      }
      s->raw_thorax_ = std::move(t).value();
      s->ahrs_thorax_ = *ahrs;
    }
    s->rate_hz_ = raw_config.sample_rate_hz;
  }
  auto seq = load_motion(o.motion, s->session_->commanded_orientation());
  if (!seq) {
    return seq.error();
  }
  if (Status st = s->set_steps(std::move(seq).value(), true); !st) {
    return st.error();
  }
  s->wall_anchor_s_ = s->wall_.now_s();
  s->rig_anchor_s_ = s->now_s();

  std::string sensors =
      o.raw ? format("raw accel/gyro/mag sensor through the AHRS (%.0f Hz)", s->rate_hz_)
            : format("fused sensor (%.0f Hz)", s->rate_hz_);
  s->description_ = "simulated rig " + rig.name + " (in process): " + sensors + " on the humerus" +
                    (o.two_sensors ? " and one on the sternum" : "") +
                    (o.typical_errors ? ", typical sensor errors" : "") + "; motion " + o.motion;
  if (o.mount_error_deg != 0.0) {
    const Eigen::Vector3d a = o.mount_error_axis.normalized();
    s->description_ += format("; sensor mis-mounted by %.1f deg about [%.2f %.2f %.2f]",
                              o.mount_error_deg, a.x(), a.y(), a.z());
  }
  s->description_ += o.pace > 0.0 ? format("; pace %g", o.pace) : "; as fast as it goes";
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status SimulatedSource::set_steps(sequence::Sequence seq, bool repeat) {
  if (!session_->move_done()) {
    return Error{ErrorCode::out_of_range, "the simulated rig is still moving"};
  }
  motion_name_ = seq.name;
  steps_ = std::move(seq.steps);
  repeat_ = repeat;
  next_step_ = 0;
  hold_until_s_ = now_s();
  done_ = false;
  return schedule();
}

Status SimulatedSource::perform(RigAction action) {
  // Let a running move finish first (the rig never jumps): step until the
  // session is idle, keeping the samples out of the caller's way.
  std::vector<SourceSample> discard;
  while (!session_->move_done()) {
    if (Status st = step(discard); !st) {
      return st;
    }
    discard.clear();
  }
  return set_steps(calibration_motion(action, session_->commanded_orientation()), false);
}

Status SimulatedSource::schedule() {
  if (!session_->move_done() || now_s() < hold_until_s_) {
    return {};
  }
  // The AHRS converges with the sensor still: in its start-up phase it
  // trusts every accelerometer reading with a high gain, and the jolts of
  // a moving servo would tilt its estimate (ahrs.hpp).
  if (ahrs_humerus_ && (!ahrs_humerus_->started() || ahrs_humerus_->status().initialising)) {
    return {};
  }
  for (std::size_t visited = 0; visited <= steps_.size(); ++visited) {
    if (next_step_ == steps_.size()) {
      if (!repeat_) {
        done_ = true;
        return {};
      }
      next_step_ = 0;
    }
    const sequence::Step& st = steps_[next_step_++];
    if (st.kind == sequence::StepKind::wait) {
      hold_until_s_ = now_s() + st.wait_s;
      return {};
    }
    if (session_->commanded_orientation().is_near(st.target, 1e-9)) {
      continue;  // already there
    }
    if (Status started = session_->start_move(st.target, st.mode); !started) {
      return Error{started.error().code, motion_name_ + ", line " + std::to_string(st.line) + " (" +
                                             st.text + "): " + started.error().message};
    }
    return {};
  }
  return {};  // every step is a move to where the rig already is
}

Status SimulatedSource::step(std::vector<SourceSample>& out) {
  if (Status st = schedule(); !st) {
    return st;
  }
  session_->tick(1);
  if (session_->controller().state() == ControllerState::fault) {
    return Error{ErrorCode::out_of_range,
                 "the simulated rig's controller stopped on a fault: " +
                     std::string(to_string(session_->controller().fault()))};
  }
  read_sensors(out);
  return {};
}

void SimulatedSource::read_sensors(std::vector<SourceSample>& out) {
  const sim::ShoulderModel& model = sim().model();
  if (raw_humerus_) {
    // The sternum first: its samples share the humerus sensor's times.
    if (raw_thorax_) {
      while (std::optional<RawImuSample> t = raw_thorax_->next()) {
        (void)ahrs_thorax_->update(*t);
      }
    }
    while (std::optional<RawImuSample> s = raw_humerus_->next()) {
      const AhrsStep result = ahrs_humerus_->update(*s);
      if (result == AhrsStep::rejected_non_finite || result == AhrsStep::rejected_time) {
        continue;
      }
      SourceSample out_sample;
      out_sample.t_s = s->t_s;
      out_sample.q_world_imu = ahrs_humerus_->q_world_imu();
      if (ahrs_thorax_) {
        out_sample.q_world_thorax_imu = ahrs_thorax_->q_world_imu();
      }
      out_sample.raw = *s;
      // The AHRS's own confidence on the 0..3 scale: 0 while it converges,
      // 2 without a magnetic heading, 3 with one.
      const AhrsStatus& as = ahrs_humerus_->status();
      out_sample.sensor_calibration = static_cast<std::uint8_t>(
          as.initialising ? 0 : (ahrs_humerus_->heading_referenced() ? 3 : 2));
      out_sample.truth_q_thorax_humerus = model.q_thorax_humerus_at(s->t_s);
      last_calibration_ = out_sample.sensor_calibration;
      newest_t_s_ = s->t_s;
      out.push_back(out_sample);
    }
    return;
  }
  std::optional<OrientationSample> s = sim().imu().read();
  if (!s || (last_fused_t_s_ && s->t_s == *last_fused_t_s_)) {
    return;
  }
  last_fused_t_s_ = s->t_s;
  SourceSample out_sample;
  out_sample.t_s = s->t_s;
  out_sample.q_world_imu = s->q_world_imu;
  out_sample.sensor_calibration = s->calibration;
  if (sim::SimImu* thorax = sim().thorax_imu()) {
    if (std::optional<OrientationSample> t = thorax->read()) {
      out_sample.q_world_thorax_imu = t->q_world_imu;
    }
  }
  // The fused sensor stamps arrival; it measured latency_s earlier.
  out_sample.truth_q_thorax_humerus = model.q_thorax_humerus_at(s->t_s - fused_latency_s_);
  last_calibration_ = s->calibration;
  newest_t_s_ = s->t_s;
  out.push_back(out_sample);
}

Status SimulatedSource::poll(std::vector<SourceSample>& out) {
  const double period_s = 1.0 / kRate_hz;
  const double now = now_s();
  double target = now + kUnpacedChunk_s;
  if (options_.pace > 0.0) {
    target = rig_anchor_s_ + options_.pace * (wall_.now_s() - wall_anchor_s_);
    if (target > now + kMaxCatchUp_s) {
      target = now + kMaxCatchUp_s;
      rig_anchor_s_ = target;
      wall_anchor_s_ = wall_.now_s();
    }
  }
  while (now_s() + 0.5 * period_s <= target) {
    if (Status st = step(out); !st) {
      return st;
    }
  }
  return {};
}

SourceStatus SimulatedSource::status() const {
  SourceStatus st;
  st.now_s = now_s();
  if (newest_t_s_) {
    st.age_s = std::max(0.0, st.now_s - *newest_t_s_);
  }
  st.sensor_calibration = last_calibration_;
  if (ahrs_humerus_) {
    st.calibration_detail = ahrs_humerus_->status().initialising ? "AHRS converging (start-up)"
                            : ahrs_humerus_->heading_referenced()
                                ? "AHRS running, magnetic heading"
                                : "AHRS running, no magnetic heading";
  } else if (last_calibration_) {
    st.calibration_detail = format("simulated fused sensor, status %u", *last_calibration_);
  }
  return st;
}

}  // namespace

Result<std::unique_ptr<SampleSource>> open_simulated_source(const RigDescription& rig,
                                                            const SimSourceOptions& options) {
  return SimulatedSource::create(rig, options);
}

}  // namespace swingspin::rig
