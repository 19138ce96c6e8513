// The host driver and the real firmware together: BridgeBus and BridgeImu
// over the simulated board's UART (FirmwareStream, in board time through
// FirmwareClock), the firmware's pins driving the simulated servos, its
// MPU-6050 strapped on the simulated humerus. The control core drives
// Codman's sequence through all of it, and the humerus ends where the
// paradox says, as the rig's own model and the firmware's IMU stream both
// show.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "firmware_fixture.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/drivers/bridge.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/sim/firmware/firmware_stream.hpp"

namespace swingspin::firmware_test {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kPeriod = 0.01;  // 100 Hz control ticks

struct Bench {
  std::unique_ptr<sim::FirmwareRig> rig;
  std::unique_ptr<sim::FirmwareClock> clock;
  std::unique_ptr<drivers::BridgeBus> bus;
  sim::FirmwareStream* stream = nullptr;
};

Bench open_bench(sim::AvrMcu mcu = sim::AvrMcu::atmega328p) {
  Bench b;
  b.rig = make_rig(mcu);
  if (!b.rig) {
    return b;
  }
  b.clock = std::make_unique<sim::FirmwareClock>(*b.rig);
  auto stream = std::make_unique<sim::FirmwareStream>(*b.rig);
  b.stream = stream.get();
  drivers::BridgeOptions o;
  o.clock = b.clock.get();
  auto bus = drivers::BridgeBus::open(gimbal_rig(), std::move(stream), {}, o);
  if (!bus) {
    ADD_FAILURE() << "BridgeBus::open: " << bus.error().message;
    return b;
  }
  b.bus = std::move(bus).value();
  return b;
}

/// The newest pulse width on a channel, us.
double last_width_us(sim::FirmwareRig& rig, int channel) {
  const auto p = rig.pulses(channel).last();
  return p ? sim::PulseMeter::us(p->width_cycles) : -1.0;
}

TEST(BridgeEndToEnd, TheDriverDrivesPulsesThroughTheFirmware) {
  for (sim::AvrMcu mcu : {sim::AvrMcu::atmega328p, sim::AvrMcu::atmega2560}) {
    SCOPED_TRACE(std::string(sim::to_string(mcu)));
    Bench b = open_bench(mcu);
    ASSERT_NE(b.bus, nullptr);
    drivers::BridgeBus& bus = *b.bus;
    EXPECT_EQ(bus.state(), DeviceState::inactive);
    EXPECT_EQ(bus.hello().mcu,
              mcu == sim::AvrMcu::atmega328p ? bridge::mcu::kAtmega328p : bridge::mcu::kAtmega2560);
    EXPECT_EQ(b.rig->pulses(0).count(), 0U);  // open moved nothing
    // The gimbal's zero pose, then a ramp of the third joint.
    ASSERT_TRUE(bus.activate({1100.0, 700.0, 1500.0})) << bus.last_error();
    b.clock->sleep_until(b.clock->now_s() + 0.05);
    EXPECT_NEAR(last_width_us(*b.rig, 0), 1100.0, 1.0);
    EXPECT_NEAR(last_width_us(*b.rig, 1), 700.0, 1.0);
    EXPECT_NEAR(last_width_us(*b.rig, 2), 1500.0, 1.0);
    double t = b.clock->now_s();
    for (int k = 0; k <= 50; ++k) {
      ASSERT_TRUE(bus.write_targets({1100.0, 700.0, 1500.0 + 4.0 * k})) << bus.last_error();
      t += kPeriod;
      b.clock->sleep_until(t);
    }
    b.clock->sleep_until(t + 0.05);
    bus.poll();
    EXPECT_NEAR(last_width_us(*b.rig, 2), 1700.0, 1.0);
    EXPECT_EQ(bus.state(), DeviceState::active);
    EXPECT_EQ(bus.acks_outstanding(), 0U);
    EXPECT_EQ(bus.counters().failed_transactions, 0U);
    // The simulated servo followed (within its 5 us deadband).
    EXPECT_NEAR(b.rig->sim().bus().actual_units()[2], 1700.0, 5.0);
    // Deactivate: the pulses stop (the frame in progress completes).
    bus.deactivate();
    EXPECT_EQ(bus.state(), DeviceState::inactive);
    const std::uint64_t n = b.rig->pulses(2).count();
    b.clock->sleep_until(b.clock->now_s() + 0.1);
    EXPECT_LE(b.rig->pulses(2).count(), n + 1);
    EXPECT_EQ(b.rig->sim().bus().state(), DeviceState::inactive);  // the model saw pulses stop
  }
}

TEST(BridgeEndToEnd, AHostThatOpensLongAfterTheBoardStartedSeesItThrough) {
  // The board has run for 3 s with nobody reading: its start-up Hello and
  // hundreds of samples and Status frames wait at the port. The host drops
  // them, asks, and gets the running board's own answer.
  auto rig = make_rig(sim::AvrMcu::atmega328p);
  ASSERT_NE(rig, nullptr);
  ASSERT_TRUE(rig->run_for(3.0));
  const std::size_t waiting = rig->board().uart_available();
  EXPECT_GT(waiting, 2000U) << "old output waits at the port";
  sim::FirmwareClock clock(*rig);
  drivers::BridgeOptions o;
  o.clock = &clock;
  auto bus =
      drivers::BridgeBus::open(gimbal_rig(), std::make_unique<sim::FirmwareStream>(*rig), {}, o);
  ASSERT_TRUE(bus) << bus.error().message;
  EXPECT_EQ((*bus)->state(), DeviceState::inactive);
  EXPECT_GE((*bus)->counters().discarded_bytes, waiting);
  EXPECT_EQ((*bus)->bridge_counters().firmware_resets_seen, 0U);
  EXPECT_LT(rig->time_s(), 3.0 + 0.5) << "no boot wait: the board answered at once";
  ASSERT_TRUE((*bus)->activate({1100.0, 700.0, 1500.0})) << (*bus)->last_error();
  clock.sleep_until(clock.now_s() + 0.05);
  EXPECT_NEAR(last_width_us(*rig, 2), 1500.0, 1.0);
  EXPECT_GT((*bus)->imu().available(), 0U) << "the samples of this session come";
}

TEST(BridgeEndToEnd, ABoardThatRestartsAsTheHostOpensIsWaitedForAndItsLatchCleared) {
  // An earlier host left the board hung (its main loop stopped: the
  // watchdog self-test) just before this host opens: the requests of the
  // handshake go unanswered, the watchdog resets the chip, the firmware
  // starts and sends its Hello, which is taken; the failsafe the reset
  // latched is cleared; later Hellos answering the repeated requests are
  // not restarts.
  auto rig = make_rig(sim::AvrMcu::atmega328p);
  ASSERT_NE(rig, nullptr);
  Host earlier(*rig);
  ASSERT_TRUE(earlier.run_for(0.05));
  std::vector<std::uint8_t> magic(4);
  bp::pack_watchdog_selftest(magic.data());
  ASSERT_EQ(earlier.command(bp::msg::kWatchdogSelftest, magic)->result, bp::result::kOk);
  const double t_open = rig->time_s();
  sim::FirmwareClock clock(*rig);
  drivers::BridgeOptions o;
  o.clock = &clock;
  auto bus =
      drivers::BridgeBus::open(gimbal_rig(), std::make_unique<sim::FirmwareStream>(*rig), {}, o);
  ASSERT_TRUE(bus) << bus.error().message;
  EXPECT_NE((*bus)->reset_cause() & bp::reset_cause::kWatchdog, 0) << "the start that came";
  EXPECT_GT(rig->time_s() - t_open, 0.2) << "it waited for the watchdog's reset";
  EXPECT_LT(rig->time_s() - t_open, o.boot_wait_s);
  EXPECT_NE((*bus)->last_error().find("watchdog"), std::string_view::npos) << (*bus)->last_error();
  EXPECT_NE((*bus)->last_error().find("was cleared"), std::string_view::npos);
  clock.sleep_until(clock.now_s() + 0.2);
  EXPECT_TRUE((*bus)->poll());
  EXPECT_EQ((*bus)->state(), DeviceState::inactive);
  EXPECT_EQ((*bus)->bridge_counters().firmware_resets_seen, 0U);
  ASSERT_TRUE((*bus)->activate({1100.0, 700.0, 1500.0})) << (*bus)->last_error();
  double t = clock.now_s();
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE((*bus)->write_targets({1100.0, 700.0, 1500.0 + 5.0 * k})) << (*bus)->last_error();
    t += kPeriod;
    clock.sleep_until(t);
  }
  EXPECT_EQ((*bus)->state(), DeviceState::active);
}

TEST(BridgeEndToEnd, AHostThatGoesQuietTripsTheFirmwareAndTheDriverSaysSo) {
  Bench b = open_bench();
  ASSERT_NE(b.bus, nullptr);
  drivers::BridgeBus& bus = *b.bus;
  ASSERT_TRUE(bus.activate({1100.0, 700.0, 1500.0}));
  b.clock->sleep_until(b.clock->now_s() + 0.4);  // no writes, no heartbeat
  bus.poll();
  EXPECT_EQ(bus.state(), DeviceState::fault);
  EXPECT_EQ(bus.fault(), DeviceFault::device_error);
  EXPECT_NE(bus.last_error().find("failsafe"), std::string_view::npos);
  EXPECT_EQ(b.rig->sim().bus().state(), DeviceState::inactive);  // pulses stopped
  // clear_fault() acknowledges it (the probe clears the firmware's latch).
  ASSERT_TRUE(bus.clear_fault());
  EXPECT_EQ(bus.state(), DeviceState::inactive);
  ASSERT_TRUE(bus.activate({1100.0, 700.0, 1500.0})) << bus.last_error();
  // keep_alive() holds it without writes.
  double t = b.clock->now_s();
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE(bus.keep_alive());
    t += 0.02;
    b.clock->sleep_until(t);
  }
  EXPECT_EQ(bus.state(), DeviceState::active);
}

TEST(BridgeEndToEnd, TheFirmwaresImuStreamArrivesAsSamplesOnTheBoardClock) {
  Bench b = open_bench();
  ASSERT_NE(b.bus, nullptr);
  drivers::BridgeImu& imu = b.bus->imu();
  // A reader polling at the sample rate (the host stamps arrivals when it
  // reads them).
  std::vector<RawImuSample> s;
  double t = b.clock->now_s();
  for (int k = 0; k < 50; ++k) {
    t += 0.01;
    b.clock->sleep_until(t);
    while (auto x = imu.next()) {
      s.push_back(*x);
    }
  }
  ASSERT_GE(s.size(), 40U);
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_NEAR(s[i].t_s - s[i - 1].t_s, 0.010, 0.010 * 1e-3 + 2e-6);
  }
  // At rest at the zero pose: +1 g up the humerus, no rotation.
  EXPECT_NEAR(s.back().accel_mps2.y(), 9.80665, 0.01);
  EXPECT_NEAR(s.back().accel_mps2.x(), 0.0, 0.01);
  EXPECT_NEAR(s.back().gyro_rad_s.norm(), 0.0, 1e-9);
  // Stamped a little after it was measured: within the line time of a
  // frame or two of the board time it arrived at.
  EXPECT_LT(b.clock->now_s() - s.back().t_s, 0.03);
  EXPECT_GE(b.clock->now_s() - s.back().t_s, 0.0);
  ASSERT_TRUE(imu.state());
  EXPECT_EQ(*imu.state(), bridge::imu_state::kRunning);
}

/// Integrates body rates into an orientation (first-order per step, the
/// rate of each sample over the interval before it).
Eigen::Quaterniond integrate(const std::vector<RawImuSample>& s) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (std::size_t i = 1; i < s.size(); ++i) {
    const double dt = s[i].t_s - s[i - 1].t_s;
    const Eigen::Vector3d w = 0.5 * (s[i].gyro_rad_s + s[i - 1].gyro_rad_s);
    const double angle = w.norm() * dt;
    if (angle > 0.0) {
      q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized()));
    }
  }
  return q.normalized();
}

TEST(BridgeEndToEnd, CodmansSequenceThroughTheFirmwareLeavesTheArmTurnedMinus90Deg) {
  Bench b = open_bench();
  ASSERT_NE(b.bus, nullptr);
  drivers::BridgeBus& bus = *b.bus;
  const RigDescription rig = gimbal_rig();
  Controller controller(rig, bus);
  ASSERT_TRUE(controller.start(JointAngles{0.0, 0.0, 0.0}));  // the sim starts at the zero pose
  auto seq = sequence::load_sequence_file(source_path("sequences/codman.seq"),
                                          b.rig->sim().model().q_thorax_humerus());
  ASSERT_TRUE(seq) << seq.error().message;

  const Eigen::Matrix3d start = b.rig->sim().model().q_thorax_humerus().matrix();
  std::vector<RawImuSample> samples;
  double t = b.clock->now_s();
  auto tick = [&] {
    const TickReport r = controller.tick();
    EXPECT_NE(r.state, ControllerState::fault) << bus.last_error();
    while (auto x = bus.imu().next()) {
      samples.push_back(*x);
    }
    t += kPeriod;
    b.clock->sleep_until(t);
  };
  int moves = 0;
  for (const sequence::Step& step : seq->steps) {
    if (step.kind == sequence::StepKind::wait) {
      for (int k = 0; k < static_cast<int>(std::lround(step.wait_s / kPeriod)); ++k) {
        tick();
      }
      continue;
    }
    PlanOptions po;
    po.mode = step.mode;
    po.period_s = kPeriod;
    auto plan = plan_motion(rig, controller.command_rad(), step.target, po);
    ASSERT_TRUE(plan) << "line " << step.line << ": " << plan.error().message;
    ASSERT_TRUE(controller.load_plan(&*plan));
    while (!controller.plan_done()) {
      tick();
      ASSERT_EQ(bus.state(), DeviceState::active) << bus.last_error();
    }
    for (int k = 0; k < 30; ++k) {  // settle
      tick();
    }
    ++moves;
  }
  EXPECT_EQ(moves, 4);
  const Eigen::Matrix3d end = b.rig->sim().model().q_thorax_humerus().matrix();
  // The long axis is back where it started, and the rotation since the
  // start is -90 deg about it (external rotation), by the rig's own model.
  const Eigen::Vector3d axis0 = start.col(1);
  EXPECT_LE(std::acos(std::clamp(axis0.dot(end.col(1)), -1.0, 1.0)), 1.5 * kDeg);
  const Eigen::AngleAxisd turned(Eigen::Matrix3d(end * start.transpose()));
  EXPECT_NEAR(turned.angle(), 90.0 * kDeg, 2.0 * kDeg);
  EXPECT_NEAR(turned.axis().dot(axis0) * turned.angle(), -90.0 * kDeg, 2.0 * kDeg);

  // The firmware's IMU stream saw the same: its gyro, integrated, turns
  // the sensor (on the humerus, axes aligned) by the same rotation.
  ASSERT_GT(samples.size(), 500U);
  const Eigen::Quaterniond q_imu = integrate(samples);
  const Eigen::Quaterniond q_model(Eigen::Matrix3d(start.transpose() * end));  // in sensor axes
  EXPECT_LE(q_imu.angularDistance(q_model), 3.0 * kDeg);
  RecordProperty("imu_vs_model_deg", std::to_string(q_imu.angularDistance(q_model) / kDeg));
  RecordProperty("board_time_s", std::to_string(b.rig->time_s()));
  EXPECT_EQ(bus.counters().failed_transactions, 0U);
  EXPECT_EQ(bus.bridge_counters().imu_samples_lost, 0U);
  EXPECT_EQ(b.rig->servo_out_of_range(), 0U);
}

}  // namespace
}  // namespace swingspin::firmware_test
