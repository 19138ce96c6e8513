// The lifecycle face of the ServoBus seam (core/include/swingspin/core/
// seams.hpp): recover() is what a device assembly calls, whatever the
// driver, and it does what the state says (reconnect after a lost link,
// clear_fault after a fault, nothing otherwise); the defaults of a bus
// without a link refuse what they cannot do; a controller that cannot
// start says why in the bus's own words.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "control_fixtures.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"

namespace swingspin::control_test {
namespace {

/// A bus with only the tick face: the lifecycle face is the seam's default.
class TickOnlyBus final : public ServoBus {
 public:
  bool activate(const Units& /*hold_units*/) noexcept override {
    if (refuse) {
      return false;
    }
    state_ = DeviceState::active;
    return true;
  }
  void deactivate() noexcept override { state_ = DeviceState::inactive; }
  bool write_targets(const Units& /*units*/) noexcept override {
    return state_ == DeviceState::active;
  }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override { return std::nullopt; }
  [[nodiscard]] bool has_position_feedback() const noexcept override { return false; }
  [[nodiscard]] DeviceState state() const noexcept override { return state_; }
  [[nodiscard]] DeviceFault fault() const noexcept override { return fault_; }

  DeviceState state_ = DeviceState::inactive;
  DeviceFault fault_ = DeviceFault::none;
  bool refuse = false;
};

/// A bus that refuses activation and says why in its status.
class RefusingBus final : public ServoBus {
 public:
  bool activate(const Units& /*hold_units*/) noexcept override { return false; }
  void deactivate() noexcept override {}
  bool write_targets(const Units& /*units*/) noexcept override { return false; }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override { return std::nullopt; }
  [[nodiscard]] bool has_position_feedback() const noexcept override { return false; }
  [[nodiscard]] DeviceState state() const noexcept override { return state_; }
  [[nodiscard]] DeviceFault fault() const noexcept override { return fault_; }
  [[nodiscard]] DeviceStatus status() const override {
    DeviceStatus st;
    st.name = "refusing bus";
    st.state = state_;
    st.fault = fault_;
    st.last_error = "joint 1 hold 900 counts is 400 from where the servo stands";
    return st;
  }
  DeviceState state_ = DeviceState::inactive;
  DeviceFault fault_ = DeviceFault::none;
};

TEST(ServoBusLifecycle, RecoverDoesWhatTheStateOfTheSimulatedBusSays) {
  const RigDescription rig = load_rig(kGimbalRig);
  sim::SimClock clock;
  auto made = sim::SimServoBus::create(rig, clock, sim::default_bus_config(rig));
  ASSERT_TRUE(made) << made.error().message;
  sim::SimServoBus& sim_bus = **made;
  ServoBus& bus = sim_bus;  // the assembly sees only the seam
  const ServoBus::Units hold = sim_bus.actual_units();

  EXPECT_TRUE(bus.recover().ok()) << "Inactive: nothing to do";
  ASSERT_TRUE(bus.activate(hold));
  EXPECT_TRUE(bus.recover().ok()) << "Active: nothing to do";
  EXPECT_EQ(bus.state(), DeviceState::active);
  const Status refused = bus.reconnect();
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::invalid_state);

  ASSERT_TRUE(sim_bus.inject_fault(DeviceFault::timeout));
  EXPECT_EQ(bus.status().last_error, "fault injected: timeout");
  ASSERT_TRUE(bus.recover().ok());
  EXPECT_EQ(bus.state(), DeviceState::inactive) << "never straight back to Active";
  EXPECT_EQ(bus.fault(), DeviceFault::none);

  ASSERT_TRUE(sim_bus.inject_fault(DeviceFault::link_lost));
  ASSERT_TRUE(bus.recover().ok());
  EXPECT_EQ(bus.state(), DeviceState::inactive);
  const DeviceStatus st = bus.status();
  EXPECT_EQ(st.name, "simulated servo bus");
  EXPECT_EQ(st.state, DeviceState::inactive);
  EXPECT_TRUE(st.last_error.empty());
}

TEST(ServoBusLifecycle, TheDefaultsOfABusWithoutALinkRefuseWhatTheyCannotDo) {
  TickOnlyBus bus;
  EXPECT_TRUE(bus.reconnect().ok()) << "Inactive: already connected";
  EXPECT_TRUE(bus.clear_fault().ok()) << "no fault to clear";
  EXPECT_TRUE(bus.recover().ok());
  EXPECT_EQ(bus.status().name, "servo bus");
  EXPECT_EQ(bus.status().counters.transactions, 0U);

  bus.state_ = DeviceState::fault;
  bus.fault_ = DeviceFault::device_error;
  const Status cleared = bus.recover();
  ASSERT_FALSE(cleared.ok());
  EXPECT_EQ(cleared.error().code, ErrorCode::unsupported);
  EXPECT_NE(cleared.error().message.find("device_error"), std::string::npos);

  bus.state_ = DeviceState::reconnecting;
  bus.fault_ = DeviceFault::link_lost;
  const Status reconnected = bus.recover();
  ASSERT_FALSE(reconnected.ok());
  EXPECT_EQ(reconnected.error().code, ErrorCode::unsupported);
  EXPECT_NE(reconnected.error().message.find("no link to reopen"), std::string::npos);
  EXPECT_EQ(bus.status().state, DeviceState::reconnecting);
}

TEST(ServoBusLifecycle, AControllerThatCannotStartSaysWhyInTheBussWords) {
  const RigDescription rig = load_rig(kGimbalRig);
  RefusingBus bus;
  Controller c(rig, bus);
  const Status s = c.start({0.0, 0.0, 0.0});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::device);
  EXPECT_NE(s.error().message.find("did not activate (inactive)"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("400 from where the servo stands"), std::string::npos)
      << s.error().message;
  bus.state_ = DeviceState::reconnecting;
  bus.fault_ = DeviceFault::link_lost;
  const Status lost = c.start({0.0, 0.0, 0.0});
  ASSERT_FALSE(lost.ok());
  EXPECT_EQ(lost.error().code, ErrorCode::io);
  EXPECT_NE(lost.error().message.find("(reconnecting, link_lost)"), std::string::npos)
      << lost.error().message;
}

}  // namespace
}  // namespace swingspin::control_test
