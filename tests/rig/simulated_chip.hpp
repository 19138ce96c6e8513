// A simulated BNO055 for the rig layer's tests: the chip speaking its UART
// protocol on a pseudo-terminal (sim/wire), strapped on the gimbal's
// humerus, the rig standing in forward flexion; the model's pose is the
// truth the readout is checked against.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <string>

#include "rig_test_support.hpp"
#include "swingspin/sim/sim_rig.hpp"
#include "swingspin/sim/wire/bno055_device.hpp"
#include "swingspin/sim/wire/wire_server.hpp"

namespace swingspin::rig::test {

/// A simulated BNO055 on a pseudo-terminal, strapped on the gimbal's
/// humerus, the rig standing in forward flexion (Ry(90) Rx(-90) Ry(-90) =
/// Rz(90)).
struct SimulatedChip {
  explicit SimulatedChip(const sim::wire::Bno055DeviceConfig& config = {}) {
    auto sim_rig = sim::SimRig::create(gimbal(), {});
    EXPECT_TRUE(sim_rig.has_value()) << sim_rig.error().message;
    auto created = sim::wire::WireServer::create(std::move(sim_rig).value(), {});
    EXPECT_TRUE(created.has_value()) << created.error().message;
    server = std::move(created).value();
    auto added =
        server->add_device(std::make_unique<sim::wire::Bno055Device>(server->rig().imu(), config));
    EXPECT_TRUE(added.has_value()) << added.error().message;
    id = *added;
    server->with_rig([](sim::SimRig& r) {
      std::array<double, 3> units{};
      const std::array<double, 3> joints{90 * kDeg, -90 * kDeg, -90 * kDeg};
      for (std::size_t j = 0; j < 3; ++j) {
        units[j] = r.rig().joints[j].servo.to_units(joints[j]);
      }
      EXPECT_TRUE(r.bus().activate(units));
      return 0;
    });
    EXPECT_TRUE(server->start().ok());
  }
  SimulatedChip(const SimulatedChip&) = delete;
  SimulatedChip& operator=(const SimulatedChip&) = delete;
  SimulatedChip(SimulatedChip&&) = delete;
  SimulatedChip& operator=(SimulatedChip&&) = delete;
  ~SimulatedChip() { server->stop(); }

  [[nodiscard]] std::string port() const { return server->slave_path(id); }
  /// `f(device)` on the server's thread's side of the lock.
  template <class F>
  decltype(auto) inspect(F&& f) {
    return server->with_rig([&](sim::SimRig& /*rig*/) {
      return f(static_cast<sim::wire::Bno055Device&>(server->device(id)));
    });
  }
  [[nodiscard]] Rotation truth() {
    return server->with_rig([](sim::SimRig& r) { return r.model().q_thorax_humerus(); });
  }

  std::unique_ptr<sim::wire::WireServer> server;
  sim::wire::DeviceId id{};
};

}  // namespace swingspin::rig::test
