#include "swingspin/sim/sim_rig.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace swingspin::sim {

Result<std::unique_ptr<SimRig>> SimRig::create(const RigDescription& rig, const SimConfig& config) {
  if (Status rig_ok = check_rig(rig); !rig_ok) {
    return rig_ok.error();
  }
  SimServoBusConfig bus_config = default_bus_config(rig);
  bus_config.substep_s = config.substep_s;
  ServoBus::Units initial{};
  for (std::size_t i = 0; i < 3; ++i) {
    ServoDynamics& d = bus_config.servos[i];
    d.speed_factor = config.speed_factor;
    if (config.lag_time_constant_s) {
      d.lag_time_constant_s = *config.lag_time_constant_s;
    }
    if (config.deadband_units) {
      d.deadband_units = *config.deadband_units;
    }
    if (!std::isfinite(config.initial_angles_rad[i])) {
      return Error{ErrorCode::non_finite, "simulated rig: joint " + std::to_string(i + 1) + " (" +
                                              rig.joints[i].name +
                                              "): initial angle is not finite"};
    }
    initial[i] = rig.joints[i].servo.to_units(config.initial_angles_rad[i]);
  }
  bus_config.initial_units = initial;
  // The humerus sensor looks back by its latency and up to one period; a
  // margin of a few substeps covers the grid.
  bus_config.history_s = 0.0;
  const double rate_hz = config.imu.sample_rate_hz;
  if (std::isfinite(config.imu.latency_s) && std::isfinite(rate_hz) && rate_hz > 0.0) {
    bus_config.history_s = std::clamp(config.imu.latency_s + 1.0 / rate_hz + 0.01, 0.0, 10.0);
  }

  std::unique_ptr<SimRig> sim(new SimRig(config));  // private constructor
  auto bus = SimServoBus::create(rig, sim->clock_, bus_config);
  if (!bus) {
    return bus.error();
  }
  sim->bus_ = std::move(bus).value();
  sim->model_ = std::make_unique<ShoulderModel>(*sim->bus_);
  auto imu = SimImu::on_humerus(*sim->model_, sim->clock_, config.imu);
  if (!imu) {
    return imu.error();
  }
  sim->imu_ = std::move(imu).value();
  if (config.thorax_imu) {
    SimImuConfig thorax_config = *config.thorax_imu;
    thorax_config.q_world_thorax = config.imu.q_world_thorax;  // one world for both
    auto thorax = SimImu::on_thorax(sim->clock_, config.q_thorax_thorax_imu, thorax_config);
    if (!thorax) {
      return Error{thorax.error().code, "thorax sensor: " + thorax.error().message};
    }
    sim->thorax_imu_ = std::move(thorax).value();
  }
  return sim;
}

bool SimRig::advance(double dt_s) noexcept {
  if (!clock_.advance(dt_s)) {
    return false;
  }
  bus_->sync();
  return true;
}

}  // namespace swingspin::sim
