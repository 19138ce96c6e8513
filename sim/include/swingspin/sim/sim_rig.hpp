// SimRig: the whole simulated rig in one object, for apps and tests: a
// SimClock, a SimServoBus for the rig's servos, the ShoulderModel that
// follows them, a SimImu on the humerus and, on request, a second SimImu on
// the thorax. Everything is wired to the one clock; time moves only through
// it (SimRig::advance, or the clock's sleep_until from a control loop).
//
// Threading: single-threaded use. Execution context: create() is
// setup-time (validates, allocates); advance() and every accessor are
// noexcept, allocation-free and lock-free (real-time safe). Lifetime: the
// parts live as long as the SimRig; references to them stay valid until it
// is destroyed (it is neither copied nor moved: create() hands out a
// unique_ptr).
#pragma once

#include <memory>
#include <optional>

#include "swingspin/core/kinematics.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/sim/shoulder_model.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_imu.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"

namespace swingspin::sim {

/// Every parameter of the simulated rig. An absent optional means "the
/// default of the joint's bus kind" (default_dynamics), never a sentinel.
struct SimConfig {
  /// Rated servo speed as a multiple of each joint's max_speed_rad_s.
  double speed_factor = 1.0;
  /// The servos' lag time constant; absent: by bus kind (20 ms hobby,
  /// 10 ms Dynamixel).
  std::optional<double> lag_time_constant_s;
  /// The servos' deadband in servo units; absent: by bus kind (5 us hobby,
  /// 1 count Dynamixel).
  std::optional<double> deadband_units;
  /// The physics substep.
  double substep_s = 0.5e-3;
  /// Where the servos stand at the start, as joint angles (default: the
  /// zero pose). Must map into each joint's servo range.
  JointAngles initial_angles_rad{0.0, 0.0, 0.0};
  /// The sensor on the humerus.
  SimImuConfig imu{};
  /// A second sensor on the sternum, when present (its q_world_thorax is
  /// replaced by imu's: both sensors report in one world).
  std::optional<SimImuConfig> thorax_imu;
  /// The sternum sensor's mounting: its coordinates -> thorax.
  Rotation q_thorax_thorax_imu = Rotation::identity();
};

class SimRig {
 public:
  /// Checks the rig and the configuration (errors as SimServoBus::create
  /// and SimImu's factories, naming the part and the field).
  static Result<std::unique_ptr<SimRig>> create(const RigDescription& rig,
                                                const SimConfig& config = {});

  SimRig(const SimRig&) = delete;
  SimRig& operator=(const SimRig&) = delete;
  SimRig(SimRig&&) = delete;
  SimRig& operator=(SimRig&&) = delete;
  ~SimRig() = default;

  /// Moves simulated time on by dt_s and brings the servo physics up to
  /// it (the cost a benchmark measures: a few arithmetic operations per
  /// servo and substep, no allocation). False (no effect) when dt_s is
  /// negative or not finite.
  bool advance(double dt_s) noexcept;

  [[nodiscard]] SimClock& clock() noexcept { return clock_; }
  [[nodiscard]] SimServoBus& bus() noexcept { return *bus_; }
  [[nodiscard]] const ShoulderModel& model() const noexcept { return *model_; }
  [[nodiscard]] SimImu& imu() noexcept { return *imu_; }
  /// The sternum sensor; null unless SimConfig::thorax_imu was given.
  [[nodiscard]] SimImu* thorax_imu() noexcept { return thorax_imu_.get(); }
  [[nodiscard]] const RigDescription& rig() const noexcept { return bus_->rig(); }
  [[nodiscard]] const SimConfig& config() const noexcept { return config_; }

 private:
  explicit SimRig(const SimConfig& config) : config_(config) {}

  SimConfig config_;
  SimClock clock_;
  std::unique_ptr<SimServoBus> bus_;
  std::unique_ptr<ShoulderModel> model_;
  std::unique_ptr<SimImu> imu_;
  std::unique_ptr<SimImu> thorax_imu_;
};

}  // namespace swingspin::sim
