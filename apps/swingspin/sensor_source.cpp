#include "sensor_source.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <system_error>
#include <utility>

#include "report.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/drivers/bridge.hpp"
#include "swingspin/drivers/hid_sensor.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/rigfile/devices.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/sim/sim_raw_imu.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::app {

std::string_view to_string(SourceKind kind) noexcept {
  switch (kind) {
    case SourceKind::simulated:
      return "simulated";
    case SourceKind::bno055:
      return "bno055";
    case SourceKind::hid:
      return "hid";
    case SourceKind::replay:
      return "replay";
    case SourceKind::bridge:
      return "bridge";
  }
  return "unknown";
}

Rotation nominal_world_thorax(const Eigen::Vector3d& up_world) noexcept {
  // between() fails only for a zero or non-finite vector; the callers'
  // up_world is a unit axis.
  Result<Rotation> r = Rotation::between(Eigen::Vector3d::UnitY(), up_world);
  return r ? *r : Rotation::identity();
}

namespace {

// --- the simulated rig ---------------------------------------------------------

/// The simulation's step: the controller ticks and the sensors are read
/// every 5 ms of rig time. The fused sensor (100 Hz) is then seen at every
/// sample, and the raw sensor's FIFO (200 Hz) is drained well within the
/// ~20 ms of servo history the rig keeps for it.
constexpr double kStep_s = 0.005;
/// Unpaced, one poll moves the rig on by this much.
constexpr double kUnpacedChunk_s = 0.05;
/// Paced, a poll that finds the rig further behind than this (the process
/// was suspended, the machine is overloaded) lets the rest go rather than
/// catch up in one burst.
constexpr double kMaxCatchUp_s = 0.25;

// The built-in motions, as sequence scripts (sequences/README.md). Each
// starts from `home`, so it repeats seamlessly.
constexpr std::string_view kCodmanScript = R"(name Codman's paradox
home
wait 1
swing 0 0 1 90
wait 1
swing 0 1 0 -90
wait 1
swing 1 0 0 90
wait 2
home
wait 1
)";

// The elbow round a cone of half-angle 30 deg about the forward axis, in
// six straight swings (directions d = (cos 30, -sin 30 cos t, sin 30 sin t)
// for t = 0, 60, ..., 360 deg), then lowered and the conjunct spin undone.
constexpr std::string_view kCircumductionScript = R"(name Circumduction
home
wait 1
point 0.8660254 -0.5 0
wait 0.5
point 0.8660254 -0.25 0.4330127
point 0.8660254 0.25 0.4330127
point 0.8660254 0.5 0
point 0.8660254 0.25 -0.4330127
point 0.8660254 -0.25 -0.4330127
point 0.8660254 -0.5 0
wait 0.5
point 0 -1 0
wait 1
home
wait 1
)";

constexpr std::string_view kFlexionScript = R"(name Forward flexion
home
wait 1
swing 0 0 1 90
wait 1
home
wait 1
)";

constexpr std::string_view kStillScript = R"(name Still
home
wait 1
)";

constexpr std::string_view kHoldReferenceScript = R"(name The reference pose
home
wait 0.3
)";

// Forward flexion in the sagittal plane (about the thorax's Z axis) and
// back, for the functional calibration; the last wait lets the servos
// settle before the action counts as done.
constexpr std::string_view kCalibrationFlexionScript = R"(name Functional flexion
swing 0 0 1 90
wait 0.2
home
wait 0.3
)";

struct Script {
  std::string_view text;
  std::string source_name;
  bool repeat = true;
};

Result<sequence::Sequence> load_motion(const std::string& motion, const Rotation& start) {
  std::string_view text;
  if (motion == "codman") {
    text = kCodmanScript;
  } else if (motion == "circumduction") {
    text = kCircumductionScript;
  } else if (motion == "flexion") {
    text = kFlexionScript;
  } else if (motion == "still") {
    text = kStillScript;
  }
  if (!text.empty()) {
    return sequence::parse_sequence(text, "motion " + motion, start);
  }
  auto seq = sequence::load_sequence_file(motion, start);
  if (!seq && seq.error().code == ErrorCode::not_found) {
    return Error{ErrorCode::not_found, "--motion " + motion + ": neither a built-in motion (" +
                                           std::string(kBuiltInMotions) +
                                           ") nor a readable sequence file (" +
                                           seq.error().message + ")"};
  }
  return seq;
}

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
  SimulatedSource(const RigDescription& rig, const SimSourceOptions& o) : rig_(rig), options_(o) {}
  Status start_script(std::string_view text, const std::string& name, bool repeat);
  Status set_steps(sequence::Sequence seq, bool repeat);
  Status schedule();
  Status step(std::vector<SourceSample>& out);
  void read_sensors(std::vector<SourceSample>& out);
  [[nodiscard]] Rotation commanded_orientation() const noexcept {
    return forward_kinematics(mechanism_of(rig_), controller_->command_rad());
  }

  RigDescription rig_;
  SimSourceOptions options_;
  std::unique_ptr<sim::SimRig> sim_;
  std::unique_ptr<Controller> controller_;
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
  std::optional<Plan> plan_;  ///< the plan the controller runs (it holds a pointer)
  double hold_until_s_ = 0.0;
  bool done_ = false;

  std::optional<double> last_fused_t_s_;
  std::optional<double> newest_t_s_;
  std::optional<std::uint8_t> last_calibration_;

  drivers::SystemClock wall_;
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

  std::unique_ptr<SimulatedSource> s(new SimulatedSource(slowed(rig, o.motion_speed_deg_s), o));
  sim::SimConfig config;
  config.imu = o.typical_errors ? sim::typical_imu_config(o.seed) : sim::SimImuConfig{};
  config.imu.seed = o.seed;
  sim::SimRawImuConfig raw_config =
      o.typical_errors ? sim::typical_raw_imu_config(o.seed) : sim::SimRawImuConfig{};
  raw_config.seed = o.seed;
  if (!o.raw) {
    config.imu.q_mount_error = *error_rot * config.imu.q_mount_error;
    s->true_mounting_ = s->rig_.q_humerus_imu * config.imu.q_mount_error;
    if (o.two_sensors) {
      sim::SimImuConfig thorax =
          o.typical_errors ? sim::typical_imu_config(o.seed + 1) : sim::SimImuConfig{};
      thorax.seed = o.seed + 1;
      thorax.q_mount_error = Rotation::identity();
      config.thorax_imu = thorax;
    }
  }
  auto created = sim::SimRig::create(s->rig_, config);
  if (!created) {
    return Error{created.error().code, "simulated rig: " + created.error().message};
  }
  s->sim_ = std::move(created).value();
  s->fused_latency_s_ = config.imu.latency_s;
  s->rate_hz_ = config.imu.sample_rate_hz;
  if (o.raw) {
    raw_config.q_mount_error = *error_rot * raw_config.q_mount_error;
    s->true_mounting_ = s->rig_.q_humerus_imu * raw_config.q_mount_error;
    auto h = sim::SimRawImu::on_humerus(s->sim_->model(), s->sim_->clock(), raw_config);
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
      auto t = sim::SimRawImu::on_thorax(s->sim_->clock(), Rotation::identity(), thorax);
      if (!t) {
        return Error{t.error().code, "simulated sternum sensor: " + t.error().message};
      }
      s->raw_thorax_ = std::move(t).value();
      s->ahrs_thorax_ = *ahrs;
    }
    s->rate_hz_ = raw_config.sample_rate_hz;
  }
  s->controller_ = std::make_unique<Controller>(s->rig_, s->sim_->bus());
  if (Status st = s->controller_->start(s->sim_->model().joint_angles_rad()); !st) {
    return Error{st.error().code, "simulated rig: " + st.error().message};
  }
  auto seq = load_motion(o.motion, s->commanded_orientation());
  if (!seq) {
    return seq.error();
  }
  s->motion_name_ = seq->name;
  if (Status st = s->set_steps(std::move(seq).value(), true); !st) {
    return st.error();
  }
  s->wall_anchor_s_ = s->wall_.now_s();
  s->rig_anchor_s_ = s->sim_->clock().now_s();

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
  if (!controller_->plan_done()) {
    // Hold where the command is: a plan to the command's own pose replaces
    // the one running (the controller refuses a plan while moving).
    return Error{ErrorCode::out_of_range, "the simulated rig is still moving"};
  }
  motion_name_ = seq.name;
  steps_ = std::move(seq.steps);
  repeat_ = repeat;
  next_step_ = 0;
  hold_until_s_ = sim_->clock().now_s();
  done_ = false;
  return schedule();
}

Status SimulatedSource::perform(RigAction action) {
  // Let a running plan finish first (the rig never jumps): step until the
  // controller is idle, keeping the samples out of the caller's way.
  std::vector<SourceSample> discard;
  while (!controller_->plan_done()) {
    if (Status st = step(discard); !st) {
      return st;
    }
    discard.clear();
  }
  const std::string_view text =
      action == RigAction::hold_reference ? kHoldReferenceScript : kCalibrationFlexionScript;
  auto seq = sequence::parse_sequence(text, "calibration", commanded_orientation());
  if (!seq) {
    return seq.error();
  }
  return set_steps(std::move(seq).value(), false);
}

Status SimulatedSource::schedule() {
  if (!controller_->plan_done() || sim_->clock().now_s() < hold_until_s_) {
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
      hold_until_s_ = sim_->clock().now_s() + st.wait_s;
      return {};
    }
    if (commanded_orientation().is_near(st.target, 1e-9)) {
      continue;  // already there
    }
    PlanOptions po;
    po.mode = st.mode;
    po.period_s = kStep_s;
    auto plan = plan_motion(rig_, controller_->command_rad(), st.target, po);
    if (!plan) {
      return Error{plan.error().code, motion_name_ + ", line " + std::to_string(st.line) + " (" +
                                          st.text + "): " + plan.error().message};
    }
    plan_.emplace(std::move(plan).value());
    if (!controller_->load_plan(&*plan_)) {
      return Error{ErrorCode::out_of_range, "the simulated rig refused the plan of " +
                                                motion_name_ + ", line " + std::to_string(st.line) +
                                                ": " +
                                                std::string(to_string(controller_->fault()))};
    }
    return {};
  }
  return {};  // every step is a move to where the rig already is
}

Status SimulatedSource::step(std::vector<SourceSample>& out) {
  if (Status st = schedule(); !st) {
    return st;
  }
  const TickReport r = controller_->tick();
  if (r.state == ControllerState::fault) {
    return Error{ErrorCode::out_of_range, "the simulated rig's controller stopped on a fault: " +
                                              std::string(to_string(controller_->fault()))};
  }
  sim_->advance(kStep_s);
  read_sensors(out);
  return {};
}

void SimulatedSource::read_sensors(std::vector<SourceSample>& out) {
  const sim::ShoulderModel& model = sim_->model();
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
  std::optional<OrientationSample> s = sim_->imu().read();
  if (!s || (last_fused_t_s_ && s->t_s == *last_fused_t_s_)) {
    return;
  }
  last_fused_t_s_ = s->t_s;
  SourceSample out_sample;
  out_sample.t_s = s->t_s;
  out_sample.q_world_imu = s->q_world_imu;
  out_sample.sensor_calibration = s->calibration;
  if (sim::SimImu* thorax = sim_->thorax_imu()) {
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
  const double now = sim_->clock().now_s();
  double target = now + kUnpacedChunk_s;
  if (options_.pace > 0.0) {
    target = rig_anchor_s_ + options_.pace * (wall_.now_s() - wall_anchor_s_);
    if (target > now + kMaxCatchUp_s) {
      target = now + kMaxCatchUp_s;
      rig_anchor_s_ = target;
      wall_anchor_s_ = wall_.now_s();
    }
  }
  while (sim_->clock().now_s() + 0.5 * kStep_s <= target) {
    if (Status st = step(out); !st) {
      return st;
    }
  }
  return {};
}

SourceStatus SimulatedSource::status() const {
  SourceStatus st;
  st.now_s = sim_->clock().now_s();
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

// --- devices -------------------------------------------------------------------------

Eigen::Vector3d device_up(const DeviceSourceOptions& o) {
  // A fused sensor's world is the earth's, Z up, whatever port it is on: a
  // simulated BNO055 on a pseudo-terminal reports it as a real one does.
  return o.up_world ? *o.up_world : Eigen::Vector3d::UnitZ();
}

/// Opens the serial port (at open, and again at every reconnect).
std::function<Result<std::unique_ptr<drivers::ByteStream>>()> serial_opener(
    const drivers::SerialOptions& options) {
  return [options]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    auto p = drivers::open_serial(options);
    if (!p) {
      return p.error();
    }
    return std::unique_ptr<drivers::ByteStream>(std::move(p).value());
  };
}

std::string up_name(const Eigen::Vector3d& up) {
  return up.isApprox(Eigen::Vector3d::UnitZ()) ? "Z up" : "Y up";
}

/// The driver's message without its own prefix `driver_name` ("bno055 on
/// NAME"; the source's own names the port: one "BNO055 on PORT: ..." in the
/// end).
std::string driver_detail(const std::string& message, const std::string& driver_name) {
  const std::string own = driver_name + ": ";
  return message.starts_with(own) ? message.substr(own.size()) : message;
}

class Bno055Source final : public SampleSource {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const std::string& port,
                                                      const DeviceSourceOptions& o);

  Status poll(std::vector<SourceSample>& out) override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::bno055; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return sensor_->options().sample_rate_hz;
  }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return false; }
  Status save_sensor_profile(const std::string& path) override;

 private:
  Bno055Source() = default;
  // The clock first: the sensor's reader uses it until the sensor is gone.
  drivers::SystemClock clock_;
  std::unique_ptr<drivers::Bno055Sensor> sensor_;
  std::string port_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  /// q_chip_remapped^-1: turns a remapped sample back into the chip's axes.
  Rotation q_remapped_chip_ = Rotation::identity();
  std::optional<double> last_t_s_;
  double next_reconnect_s_ = 0.0;
  std::string reconnect_error_;
  std::string description_;
};

Result<std::unique_ptr<SampleSource>> Bno055Source::create(const std::string& port,
                                                           const DeviceSourceOptions& o) {
  drivers::Bno055Options bo;
  if (o.bno055_mode == "ndof") {
    bo.mode = drivers::Bno055FusionMode::ndof;
  } else if (o.bno055_mode == "imu") {
    bo.mode = drivers::Bno055FusionMode::imu;
  } else {
    return Error{ErrorCode::out_of_range,
                 "--bno055-mode " + o.bno055_mode + ": must be ndof or imu"};
  }
  if (!o.bno055_placement.empty()) {
    auto remap = drivers::bno055::parse_axis_remap(o.bno055_placement);
    if (!remap) {
      return Error{ErrorCode::out_of_range,
                   "--bno055-placement " + o.bno055_placement + ": " + remap.error().message};
    }
    bo.axis_remap = *remap;
  }
  if (!o.bno055_profile.empty()) {
    bo.calibration_file = o.bno055_profile;
  }
  drivers::SerialOptions so;
  so.port = port;
  so.baud = o.baud != 0 ? o.baud : 115200;
  const drivers::ByteStreamOpener opener = serial_opener(so);
  auto stream = opener();
  if (!stream) {
    // The serial port's message names the port already.
    return Error{stream.error().code, "BNO055: " + stream.error().message};
  }
  const std::string stream_name = (*stream)->name();
  std::unique_ptr<Bno055Source> s(new Bno055Source());
  auto sensor = drivers::Bno055Sensor::open(std::move(stream).value(), opener, s->clock_, bo);
  if (!sensor) {
    return Error{sensor.error().code,
                 "BNO055 on " + port + ": " +
                     driver_detail(sensor.error().message, "bno055 on " + stream_name)};
  }
  s->sensor_ = std::move(sensor).value();
  s->port_ = port;
  s->q_remapped_chip_ = drivers::bno055::remap_rotation(bo.axis_remap).inverse();
  s->up_ = device_up(o);
  s->description_ = "BNO055 on " + port + " (" + o.bno055_mode + ", " +
                    format("%.0f Hz", bo.sample_rate_hz) + ", world " + up_name(s->up_);
  if (!o.bno055_placement.empty()) {
    s->description_ += "; placement " + o.bno055_placement + " (remap " +
                       drivers::bno055::format_axis_remap(bo.axis_remap) +
                       "), read in the chip's own axes";
  }
  if (!o.bno055_profile.empty()) {
    s->description_ += "; calibration profile restored from " + o.bno055_profile;
  }
  s->description_ += ")";
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status Bno055Source::save_sensor_profile(const std::string& path) {
  const std::optional<drivers::bno055::CalibrationStatus> c = sensor_->calibration();
  if (!c || c->sys < 3) {
    return Error{
        ErrorCode::out_of_range,
        "BNO055 on " + port_ + ": calibration profile not saved to " + path +
            (c ? format(": the chip is not fully calibrated yet (sys %u gyr %u acc %u mag %u; "
                        "sys 3 is needed): keep it still, then turn it slowly about each axis "
                        "and hold it in a few orientations",
                        c->sys, c->gyr, c->acc, c->mag)
               : std::string(": no calibration status read from the chip yet"))};
  }
  if (Status st = sensor_->save_calibration(path); !st) {
    return Error{st.error().code,
                 "BNO055 on " + port_ + ": " + driver_detail(st.error().message, sensor_->name())};
  }
  return {};
}

Status Bno055Source::poll(std::vector<SourceSample>& out) {
  if (sensor_->fault() == DeviceFault::link_lost && clock_.now_s() >= next_reconnect_s_) {
    // Setup-time, blocking for the reply timeouts: the display pauses.
    Status st = sensor_->reconnect();
    reconnect_error_ = st ? std::string() : st.error().message;
    next_reconnect_s_ = clock_.now_s() + 1.0;
  }
  std::optional<OrientationSample> s = sensor_->read();
  if (s && (!last_t_s_ || s->t_s != *last_t_s_)) {
    last_t_s_ = s->t_s;
    SourceSample o;
    o.t_s = s->t_s;
    o.q_world_imu = s->q_world_imu * q_remapped_chip_;  // the chip's own axes
    o.sensor_calibration = s->calibration;
    o.stale = false;  // read() gives no sample while stale
    out.push_back(o);
  }
  return {};
}

SourceStatus Bno055Source::status() const {
  SourceStatus st;
  st.now_s = clock_.now_s();
  st.age_s = sensor_->age_s();
  st.stale = sensor_->stale();
  st.fault = sensor_->fault();
  st.fault_message = sensor_->fault_message();
  if (!reconnect_error_.empty()) {
    st.fault_message +=
        (st.fault_message.empty() ? "" : "; ") + std::string("reconnecting: ") + reconnect_error_;
  }
  if (std::optional<drivers::bno055::CalibrationStatus> c = sensor_->calibration()) {
    st.sensor_calibration = c->sys;
    st.calibration_detail = format("sys %u gyr %u acc %u mag %u", c->sys, c->gyr, c->acc, c->mag);
  }
  return st;
}

class HidSource final : public SampleSource {
 public:
  static Result<std::unique_ptr<SampleSource>> create(const std::string& path,
                                                      const DeviceSourceOptions& o);

  Status poll(std::vector<SourceSample>& out) override;
  [[nodiscard]] SourceStatus status() const override;
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::hid; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override {
    return 1.0 / sensor_->period_s();
  }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return false; }

 private:
  HidSource() = default;
  drivers::SystemClock clock_;
  std::unique_ptr<drivers::HidOrientationSensor> sensor_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  std::optional<double> last_t_s_;
  double next_reconnect_s_ = 0.0;
  std::string reconnect_error_;
  std::string description_;
};

Result<std::unique_ptr<SampleSource>> HidSource::create(const std::string& path_given,
                                                        const DeviceSourceOptions& o) {
  std::string path = path_given;
  if (path.empty()) {
    auto list = drivers::list_hid_sensors();
    if (!list) {
      return Error{list.error().code, "HID sensors: " + list.error().message};
    }
    for (const drivers::HidSensorInfo& info : *list) {
      if (info.has_orientation_quaternion) {
        path = info.path;
        break;
      }
    }
    if (path.empty()) {
      return Error{ErrorCode::not_found,
                   "no HID orientation sensor found (`swingspin devices` lists what is seen)"};
    }
  }
  auto device = drivers::open_hid_device(path);
  if (!device) {
    return Error{device.error().code, "HID sensor " + path + ": " + device.error().message};
  }
  std::unique_ptr<HidSource> s(new HidSource());
  auto sensor = drivers::HidOrientationSensor::open(
      std::move(device).value(), drivers::hid_device_opener(path), s->clock_, {});
  if (!sensor) {
    return Error{sensor.error().code, "HID sensor " + path + ": " + sensor.error().message};
  }
  s->sensor_ = std::move(sensor).value();
  s->up_ = device_up(o);
  s->description_ = "HID orientation sensor " + path +
                    format(" (%.0f Hz, world ", 1.0 / s->sensor_->period_s()) + up_name(s->up_) +
                    ")";
  return std::unique_ptr<SampleSource>(std::move(s));
}

Status HidSource::poll(std::vector<SourceSample>& out) {
  if (sensor_->fault() == DeviceFault::link_lost && clock_.now_s() >= next_reconnect_s_) {
    Status st = sensor_->reconnect();
    reconnect_error_ = st ? std::string() : st.error().message;
    next_reconnect_s_ = clock_.now_s() + 1.0;
  }
  std::optional<OrientationSample> s = sensor_->read();
  if (s && (!last_t_s_ || s->t_s != *last_t_s_)) {
    last_t_s_ = s->t_s;
    SourceSample o;
    o.t_s = s->t_s;
    o.q_world_imu = s->q_world_imu;
    o.sensor_calibration = s->calibration;
    out.push_back(o);
  }
  return {};
}

SourceStatus HidSource::status() const {
  SourceStatus st;
  st.now_s = clock_.now_s();
  st.age_s = sensor_->age_s();
  st.stale = sensor_->stale();
  st.fault = sensor_->fault();
  if (st.fault == DeviceFault::link_lost) {
    st.fault_message =
        "the HID device went away" +
        (reconnect_error_.empty() ? std::string() : "; reconnecting: " + reconnect_error_);
  }
  return st;
}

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

// --- a recording ------------------------------------------------------------------

class ReplaySource final : public SampleSource {
 public:
  /// Precondition: the recording has rows (open_replay_source checks).
  ReplaySource(readout_io::Recording recording, double speed, const std::string& name)
      : recording_(std::move(recording)),
        speed_(speed),
        t0_s_(recording_.rows.front().t_s),
        now_s_(t0_s_) {
    const auto& rows = recording_.rows;
    const double span = rows.back().t_s - rows.front().t_s;
    rate_hz_ = rows.size() > 1 && span > 0.0 ? static_cast<double>(rows.size() - 1) / span : 0.0;
    if (recording_.header.mounting) {
      up_ = recording_.header.mounting->q_world_thorax * Eigen::Vector3d::UnitY();
    }
    description_ = "recording " + name +
                   (recording_.header.source.empty() ? "" : " (" + recording_.header.source + ")") +
                   (speed > 0.0 ? format(", speed %g", speed) : ", as fast as it goes");
    wall0_s_ = wall_.now_s();
  }

  Status poll(std::vector<SourceSample>& out) override {
    const auto& rows = recording_.rows;
    double until = std::numeric_limits<double>::infinity();
    std::size_t budget = rows.size();
    if (speed_ > 0.0) {
      until = t0_s_ + speed_ * (wall_.now_s() - wall0_s_);
    } else {
      budget = 50;
    }
    while (next_ < rows.size() && budget > 0 && rows[next_].t_s <= until) {
      const readout_io::RecordingRow& r = rows[next_++];
      --budget;
      SourceSample s;
      s.t_s = r.t_s;
      s.q_world_imu = r.q_world_imu;
      s.q_world_thorax_imu = r.q_world_thorax_imu;
      s.raw = r.raw;
      s.recorded_angles = r.angles;
      newest_t_s_ = r.t_s;
      out.push_back(s);
    }
    now_s_ = speed_ > 0.0 ? std::min(until, rows.back().t_s) : newest_t_s_.value_or(t0_s_);
    return {};
  }

  [[nodiscard]] SourceStatus status() const override {
    SourceStatus st;
    st.now_s = now_s_;
    if (newest_t_s_) {
      st.age_s = std::max(0.0, now_s_ - *newest_t_s_);
    }
    st.finished = next_ == recording_.rows.size();
    st.calibration_detail = "recorded";
    return st;
  }
  [[nodiscard]] const std::string& description() const noexcept override { return description_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::replay; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override { return rate_hz_; }
  [[nodiscard]] bool paced() const noexcept override { return speed_ > 0.0; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override {
    return recording_.rows.front().q_world_thorax_imu.has_value();
  }

 private:
  readout_io::Recording recording_;
  double speed_;
  double t0_s_ = 0.0;
  double now_s_ = 0.0;
  double rate_hz_ = 0.0;
  std::size_t next_ = 0;
  std::optional<double> newest_t_s_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitY();
  drivers::SystemClock wall_;
  double wall0_s_ = 0.0;
  std::string description_;
};

}  // namespace

Result<std::unique_ptr<SampleSource>> open_simulated_source(const RigDescription& rig,
                                                            const SimSourceOptions& options) {
  return SimulatedSource::create(rig, options);
}

Result<std::optional<Eigen::Vector3d>> parse_world_up(std::string_view text) {
  if (text == "auto") {
    return std::optional<Eigen::Vector3d>();
  }
  if (text == "y" || text == "Y") {
    return std::optional<Eigen::Vector3d>(Eigen::Vector3d::UnitY());
  }
  if (text == "z" || text == "Z") {
    return std::optional<Eigen::Vector3d>(Eigen::Vector3d::UnitZ());
  }
  return Error{ErrorCode::parse, "--world-up " + std::string(text) +
                                     ": must be y, z or auto (the axis of the "
                                     "sensor's world that points up)"};
}

Result<std::unique_ptr<SampleSource>> open_bno055_source(const std::string& port,
                                                         const DeviceSourceOptions& options) {
  return Bno055Source::create(port, options);
}

Result<std::unique_ptr<SampleSource>> open_hid_source(const std::string& path,
                                                      const DeviceSourceOptions& options) {
  return HidSource::create(path, options);
}

Result<std::unique_ptr<SampleSource>> open_bridge_source(const RigDescription& rig,
                                                         const std::string& port,
                                                         const DeviceSourceOptions& options) {
  return BridgeSource::create(rig, port, options);
}

Result<std::unique_ptr<SampleSource>> open_replay_source(readout_io::Recording recording,
                                                         double speed, const std::string& name) {
  if (!(std::isfinite(speed) && speed >= 0.0)) {
    return Error{ErrorCode::out_of_range, "--speed must be 0 (as fast as it goes) or positive"};
  }
  if (recording.rows.empty()) {
    return Error{ErrorCode::out_of_range, name + ": the recording has no samples"};
  }
  return std::unique_ptr<SampleSource>(
      std::make_unique<ReplaySource>(std::move(recording), speed, name));
}

std::string conflicting_source_options(const SourceOptions& options) {
  std::vector<std::string> given;
  if (!options.port.empty()) {
    given.emplace_back("--port");
  }
  if (options.hid) {
    given.emplace_back("--hid");
  }
  if (!options.bridge_port.empty()) {
    given.emplace_back("--bridge");
  }
  if (given.size() > 1) {
    std::string names = given[0];
    for (std::size_t i = 1; i < given.size(); ++i) {
      names += (i + 1 == given.size() ? " and " : ", ") + given[i];
    }
    return names + " name " + (given.size() == 2 ? "two" : "three") + " sensors: give one";
  }
  if ((!given.empty() || options.hardware) && options.sim_options_given) {
    return "the simulated rig's options (--motion, --two-sensors, --raw, --typical-errors, "
           "--mount-error-deg, --pace, ...) do not apply to a sensor on --port, --hid, "
           "--bridge or --hardware";
  }
  return {};
}

bool is_usage_error(const Error& e) {
  return e.code == ErrorCode::out_of_range && e.message.starts_with("--");
}

namespace {

/// `file` as named in the rig file at `rig_path`: a relative path is taken
/// from the rig file's folder.
std::string beside_rig_file(const std::string& file, const std::string& rig_path) {
  const std::filesystem::path p(file);
  if (p.is_absolute()) {
    return file;
  }
  return (std::filesystem::path(rig_path).parent_path() / p).lexically_normal().string();
}

/// The --bno055-* options given, by name ("--bno055-mode, --bno055-placement").
std::string bno055_options_given(const SourceOptions& o) {
  std::vector<std::string> names;
  if (!o.bno055_mode.empty()) {
    names.emplace_back("--bno055-mode");
  }
  if (!o.bno055_placement.empty()) {
    names.emplace_back("--bno055-placement");
  }
  if (!o.bno055_profile.empty()) {
    names.emplace_back("--bno055-profile");
  }
  if (o.save_bno055_profile) {
    names.emplace_back("--save-bno055-profile");
  }
  std::string out;
  for (const std::string& n : names) {
    out += (out.empty() ? "" : ", ") + n;
  }
  return out;
}

}  // namespace

Result<ResolvedSourceOptions> resolve_source_options(const SourceOptions& cli,
                                                     const std::string& rig_path) {
  ResolvedSourceOptions r;
  r.options = cli;
  SourceOptions& o = r.options;
  const bool named = !o.port.empty() || o.hid || !o.bridge_port.empty();
  const bool save_to_rig_file = o.save_bno055_profile && o.save_bno055_profile->empty();
  std::optional<rigfile::RigDevices> devices;
  if ((o.hardware || !o.port.empty() || !o.bridge_port.empty() || save_to_rig_file) &&
      !rig_path.empty()) {
    auto d = rigfile::load_rig_devices(rig_path);
    if (!d) {
      return d.error();
    }
    devices = std::move(d).value();
  }
  const std::optional<rigfile::SensorPortConfig> rig_sensor =
      devices ? devices->sensor : std::nullopt;

  if (o.hardware && !named) {
    if (!rig_sensor) {
      return Error{ErrorCode::not_found,
                   "--hardware: the rig file " + (rig_path.empty() ? "(none)" : rig_path) +
                       " has no [devices.sensor] section, so it names no sensor to open: add "
                       "one (driver, port, ...; rigs/README.md, \"[devices]\"), or name the "
                       "sensor with --port, --hid or --bridge"};
    }
    if (rig_sensor->driver == "bno055") {
      o.port = rig_sensor->port;
    } else if (rig_sensor->driver == "hid") {
      o.hid = rig_sensor->port;
    } else {
      o.bridge_port = rig_sensor->port;
      if (o.bridge_port.empty() && devices->servos) {
        // One board: the servo line's port, at its baud unless given.
        o.bridge_port = devices->servos->port;
        if (o.baud == 0 && rig_sensor->baud == 0) {
          o.baud = devices->servos->baud;
        }
      }
      if (o.bridge_port.empty()) {
        return Error{ErrorCode::not_found,
                     "--hardware: the rig file " + rig_path +
                         " has [devices.sensor] driver \"bridge\" without a port, and no "
                         "[devices.servos] port either: name the bridge's serial port in one "
                         "of them, or give --bridge PORT"};
      }
    }
    if (rig_sensor->driver != "bno055") {
      std::vector<std::string> ignored;
      if (rig_sensor->mode != "ndof") {
        ignored.emplace_back("mode");
      }
      if (!rig_sensor->placement.empty()) {
        ignored.emplace_back("placement");
      }
      if (!rig_sensor->calibration_file.empty()) {
        ignored.emplace_back("calibration_file");
      }
      if (!ignored.empty()) {
        std::string keys;
        for (const std::string& k : ignored) {
          keys += (keys.empty() ? "" : ", ") + k;
        }
        r.warnings.push_back(rig_path + ": [devices.sensor] " + keys +
                             " apply to a BNO055 only; ignored for driver \"" + rig_sensor->driver +
                             "\"");
      }
    }
  }

  const bool bno055 = !o.port.empty();
  std::string rig_profile;  // the rig file's calibration_file, resolved
  if (bno055 && rig_sensor && rig_sensor->driver == "bno055") {
    if (o.baud == 0) {
      o.baud = rig_sensor->baud;
    }
    if (o.bno055_mode.empty()) {
      o.bno055_mode = rig_sensor->mode;
    }
    if (o.bno055_placement.empty()) {
      o.bno055_placement = rig_sensor->placement;
    }
    if (!rig_sensor->calibration_file.empty()) {
      rig_profile = beside_rig_file(rig_sensor->calibration_file, rig_path);
      if (o.bno055_profile.empty()) {
        std::error_code ec;
        if (std::filesystem::exists(rig_profile, ec)) {
          o.bno055_profile = rig_profile;
        } else {
          r.warnings.push_back(
              rig_path + ": [devices.sensor] calibration_file " + rig_profile +
              " does not exist yet: the BNO055 calibrates from scratch (save a profile with "
              "--save-bno055-profile once it is fully calibrated)");
        }
      }
    }
  }
  if (!o.bridge_port.empty() && rig_sensor && rig_sensor->driver == "bridge" && o.baud == 0) {
    o.baud = rig_sensor->baud;
  }

  if (!bno055) {
    if (std::string given = bno055_options_given(cli); !given.empty()) {
      return Error{ErrorCode::out_of_range,
                   given +
                       ": for a BNO055 only (--port, or --hardware with a [devices.sensor] "
                       "of driver \"bno055\"), and the sensor here is " +
                       (o.hid                    ? std::string("a HID sensor")
                        : !o.bridge_port.empty() ? std::string("the firmware bridge's IMU")
                                                 : std::string("the simulated rig's"))};
    }
  }
  if (save_to_rig_file) {
    if (rig_profile.empty()) {
      return Error{ErrorCode::out_of_range,
                   "--save-bno055-profile without a FILE saves to the rig file's "
                   "[devices.sensor] calibration_file, and " +
                       (rig_path.empty() ? std::string("there is no rig file") : rig_path) +
                       " names none (for driver \"bno055\"): give the file"};
    }
    o.save_bno055_profile = rig_profile;
  }
  return r;
}

Result<std::unique_ptr<SampleSource>> open_source(const RigDescription& rig,
                                                  const SourceOptions& options) {
  if (std::string why = conflicting_source_options(options); !why.empty()) {
    return Error{ErrorCode::out_of_range, why};
  }
  auto up = parse_world_up(options.world_up);
  if (!up) {
    return up.error();
  }
  DeviceSourceOptions device;
  device.up_world = *up;
  device.baud = options.baud;
  device.bno055_mode = options.bno055_mode.empty() ? "ndof" : options.bno055_mode;
  device.bno055_placement = options.bno055_placement;
  device.bno055_profile = options.bno055_profile;
  const bool named = !options.port.empty() || options.hid || !options.bridge_port.empty();
  if (options.hardware && !named) {
    return Error{ErrorCode::out_of_range,
                 "--hardware: the rig file's [devices.sensor] was not read "
                 "(resolve_source_options)"};
  }
  if (!options.port.empty()) {
    return open_bno055_source(options.port, device);
  }
  if (options.hid) {
    return open_hid_source(*options.hid, device);
  }
  if (!options.bridge_port.empty()) {
    if (*up && !(*up)->isApprox(Eigen::Vector3d::UnitY())) {
      return Error{
          ErrorCode::out_of_range,
          "--world-up: the bridge's IMU is fused by swingspin's AHRS, whose world is Y up"};
    }
    return open_bridge_source(rig, options.bridge_port, device);
  }
  if (*up && !(*up)->isApprox(Eigen::Vector3d::UnitY())) {
    return Error{ErrorCode::out_of_range,
                 "--world-up: the simulated rig's sensors report in a Y-up world"};
  }
  return open_simulated_source(rig, options.sim);
}

}  // namespace swingspin::app
