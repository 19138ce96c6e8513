// The control tick is real-time safe: thousands of Controller::tick() calls
// (through a plan to its end, idle, an e-stop, the stop held, a refused
// load, an unpowered hold, a bus fault, ticks while faulted), and RtLoop::run ticking the
// controller over the simulated clock, allocate nothing. Planning and setup
// allocate, outside the measured windows.
//
// The three real-time rules and how each is covered:
//  - no allocation: measured here, with the global operator new of this
//    binary replaced by a counting one (tests/support/allocation_counter.cpp);
//  - no exceptions: every call on the tick path is noexcept, asserted at
//    compile time below (a throw inside would terminate, never unwind into
//    the loop);
//  - no locks: the tick path calls only the controller's arithmetic, the
//    ServoBus and DigitalInput virtuals and Plan::at_tick (an index into a
//    vector); none of these takes a lock (controller.cpp and the sim's bus
//    use no locking API: no mutex, condition variable or blocking call),
//    and the loop's stop flag is a relaxed std::atomic<bool>, asserted
//    lock-free below.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <vector>

#include "control_fixtures.hpp"
#include "support/allocation_counter.hpp"
#include "swingspin/core/controller.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/core/tracking.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace swingspin::control_test {
namespace {

// The tick path, noexcept end to end.
static_assert(noexcept(std::declval<Controller&>().tick()));
static_assert(noexcept(std::declval<Controller&>().load_plan(nullptr)));
static_assert(noexcept(std::declval<Controller&>().request_stop()));
static_assert(noexcept(std::declval<Controller&>().acknowledge_stop()));
static_assert(noexcept(std::declval<Controller&>().hold_unpowered()));
static_assert(noexcept(std::declval<const Controller&>().to_units(JointAngles{}, nullptr)));
static_assert(noexcept(std::declval<const Plan&>().at_tick(0)));
static_assert(noexcept(std::declval<ServoBus&>().write_targets(ServoBus::Units{})));
static_assert(noexcept(std::declval<ServoBus&>().read_positions()));
static_assert(noexcept(std::declval<DigitalInput&>().asserted()));
static_assert(noexcept(std::declval<Clock&>().sleep_until(0.0)));
static_assert(noexcept(std::declval<const Clock&>().now_s()));
static_assert(noexcept(std::declval<sim::SimRig&>().advance(0.01)));
static_assert(std::atomic<bool>::is_always_lock_free);
// The mirror's tick path (core/tracking.hpp, Controller::stream_command).
static_assert(noexcept(std::declval<Controller&>().stream_command(JointAngles{})));
static_assert(noexcept(std::declval<OrientationTracker&>().set_target(Rotation::identity(), 0.01)));
static_assert(noexcept(std::declval<OrientationTracker&>().step()));
static_assert(noexcept(std::declval<OrientationTracker&>().hold()));
static_assert(noexcept(track_ik(std::declval<const RigDescription&>(),
                                std::declval<const Mechanism&>(), Rotation::identity(),
                                JointAngles{})));

constexpr double kPeriod = 0.01;

// Keeps test allocations observable (a new-expression whose result is never
// used may be elided).
void* volatile g_sink = nullptr;

/// How often each controller state was reported, without allocating.
struct StateCounts {
  std::array<std::size_t, 5> n{};
  void add(ControllerState s) noexcept { ++n[static_cast<std::size_t>(s)]; }
  [[nodiscard]] std::size_t of(ControllerState s) const noexcept {
    return n[static_cast<std::size_t>(s)];
  }
};

TEST(TickAllocation, TheCounterSeesEveryFormOfNew) {
  struct alignas(64) Wide {
    double v[8];
  };
  std::size_t before = allocation_count();
  g_sink = new int(1);
  delete static_cast<int*>(g_sink);
  EXPECT_EQ(allocation_count(), before + 1);

  before = allocation_count();
  g_sink = new double[4];
  delete[] static_cast<double*>(g_sink);
  EXPECT_EQ(allocation_count(), before + 1);

  before = allocation_count();
  g_sink = new (std::nothrow) int(2);
  delete static_cast<int*>(g_sink);
  EXPECT_EQ(allocation_count(), before + 1);

  before = allocation_count();
  g_sink = new Wide{};
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(g_sink) % 64, 0U);
  delete static_cast<Wide*>(g_sink);
  EXPECT_EQ(allocation_count(), before + 1);

  before = allocation_count();
  auto v = std::make_unique<std::vector<int>>(100, 0);
  EXPECT_GE(allocation_count(), before + 2);
}

TEST(TickAllocation, ThousandsOfTicksThroughPlansStopsAndFaultsAllocateNothing) {
  const RigDescription rig = load_rig(kGimbalRig);
  auto made = sim::SimRig::create(rig);
  ASSERT_TRUE(made.has_value()) << made.error().message;
  sim::SimRig& sim = **made;
  FlagInput estop;
  Controller c(rig, sim.bus(), &estop);
  ASSERT_TRUE(c.start(sim.model().joint_angles_rad()).ok());

  // Planning allocates: all of it before the measured window.
  const auto first_plan = make_plan(rig, c.command_rad(), isb_target(90, 90, 0), kPeriod);
  ASSERT_TRUE(first_plan.has_value());
  const Plan& first = *first_plan;
  const auto second_plan = make_plan(rig, first.final_angles_rad(), isb_target(0, 60, 30), kPeriod);
  const auto refused_plan =
      make_plan(rig, first.final_angles_rad(), isb_target(30, 30, 0), kPeriod);
  ASSERT_TRUE(second_plan.has_value() && refused_plan.has_value());
  const Plan& second = *second_plan;
  const Plan& refused = *refused_plan;
  ASSERT_GT(first.ticks(), 10U);
  ASSERT_GT(second.ticks(), 30U);

  StateCounts states;
  std::size_t ticks = 0;
  bool loaded_first = false;
  bool loaded_second = false;
  bool loaded_while_stopped = true;
  auto tick = [&]() noexcept {
    states.add(c.tick().state);
    sim.advance(kPeriod);
    ++ticks;
  };

  const std::size_t before = allocation_count();
  loaded_first = c.load_plan(&first);
  while (!c.plan_done()) {
    tick();
  }
  for (int k = 0; k < 300; ++k) {  // idle after the end of the plan
    tick();
  }
  loaded_second = c.load_plan(&second);
  for (int k = 0; k < 20; ++k) {
    tick();
  }
  c.request_stop();
  for (int k = 0; k < 1000; ++k) {  // held while stopped
    tick();
  }
  loaded_while_stopped = c.load_plan(&refused);
  estop.pressed = true;
  for (int k = 0; k < 1000; ++k) {  // the input asserted as well
    tick();
  }
  estop.pressed = false;
  c.hold_unpowered();  // the power cut: an unpowered hold to the end
  while (ticks < 3000) {
    tick();
  }
  const std::size_t after_stop = allocation_count();

  // Resume (setup-time: acknowledge, and start again as after a power
  // cut), plan again, then a bus fault mid-move.
  estop.pressed = false;
  ASSERT_TRUE(c.acknowledge_stop());
  ASSERT_TRUE(c.start(sim.model().joint_angles_rad()).ok());
  const auto third_plan = make_plan(rig, c.command_rad(), isb_target(45, 100, -20), kPeriod);
  ASSERT_TRUE(third_plan.has_value());
  const Plan& third = *third_plan;
  ASSERT_GT(third.ticks(), 30U);
  bool loaded_third = false;
  const std::size_t before_fault = allocation_count();
  loaded_third = c.load_plan(&third);
  for (int k = 0; k < 25; ++k) {
    tick();
  }
  sim.bus().inject_fault(DeviceFault::link_lost);
  while (ticks < 5000) {  // the failed write, then ticks while faulted
    tick();
  }
  const std::size_t after_fault = allocation_count();

  EXPECT_EQ(after_stop - before, 0U) << "allocations in " << ticks << " ticks";
  EXPECT_EQ(after_fault - before_fault, 0U);
  // The windows covered what they claim to.
  EXPECT_TRUE(loaded_first);
  EXPECT_TRUE(loaded_second);
  EXPECT_FALSE(loaded_while_stopped);
  EXPECT_TRUE(loaded_third);
  EXPECT_EQ(ticks, 5000U);
  EXPECT_GT(states.of(ControllerState::moving), 50U);
  EXPECT_GT(states.of(ControllerState::idle), 300U);
  EXPECT_GE(states.of(ControllerState::stopped), 2000U);
  EXPECT_GT(states.of(ControllerState::fault), 1000U);
  EXPECT_EQ(c.fault(), ControlFault::bus_write_failed);
}

TEST(TickAllocation, RtLoopOverTheSimClockTickingTheControllerAllocatesNothing) {
  const RigDescription rig = load_rig(kGimbalRig);
  auto made = sim::SimRig::create(rig);
  ASSERT_TRUE(made.has_value()) << made.error().message;
  sim::SimRig& sim = **made;
  Controller c(rig, sim.bus());
  ASSERT_TRUE(c.start(sim.model().joint_angles_rad()).ok());
  const auto out_plan = make_plan(rig, c.command_rad(), isb_target(90, 90, 0), kPeriod);
  ASSERT_TRUE(out_plan.has_value());
  const auto back_plan =
      make_plan(rig, out_plan->final_angles_rad(), isb_target(0, 45, 45), kPeriod);
  ASSERT_TRUE(back_plan.has_value());
  const Plan& out = *out_plan;
  const Plan& back = *back_plan;
  drivers::RtLoop loop(sim.clock(), kPeriod, 8192);  // allocates its statistics here

  std::size_t ticks = 0;
  std::size_t moving = 0;
  bool loaded = false;
  const std::size_t before = allocation_count();
  loaded = c.load_plan(&out);
  const std::uint64_t first_run = loop.run([&]() noexcept {
    if (c.tick().state == ControllerState::moving) {
      ++moving;
    }
    return ++ticks < 2500;
  });
  loaded = loaded && c.load_plan(&back);
  const std::uint64_t second_run = loop.run([&]() noexcept {
    if (c.tick().state == ControllerState::moving) {
      ++moving;
    }
    return ++ticks < 5000;
  });
  const std::size_t after = allocation_count();

  EXPECT_EQ(after - before, 0U);
  EXPECT_TRUE(loaded);
  EXPECT_EQ(first_run + second_run, 5000U);
  EXPECT_GT(moving, 50U);
  EXPECT_EQ(loop.stats().ticks, 5000U);  // stats() may allocate: after the window
}

// The mirror's tick: a target sample (the tracking IK: in reach, near the
// singular pose, out of reach), the tracking law's step, the streamed
// command and the controller's tick, at 100 Hz and 1 kHz, through a hold and
// an e-stop, allocate nothing.
TEST(TickAllocation, TheMirrorTickAllocatesNothing) {
  const RigDescription rig = load_rig(kGimbalRig);
  for (const double period : {0.01, 0.001}) {
    auto made = sim::SimRig::create(rig);
    ASSERT_TRUE(made.has_value()) << made.error().message;
    sim::SimRig& sim = **made;
    Controller c(rig, sim.bus());
    ASSERT_TRUE(c.start(sim.model().joint_angles_rad()).ok());
    TrackingOptions to;
    to.period_s = period;
    OrientationTracker tracker(rig, to);
    tracker.reset(c.command_rad());
    const std::array<Rotation, 4> targets{isb_target(90, 90, 0), isb_target(30, 0.3, 0),
                                          isb_target(175, 90, 0), isb_target(40, 60, 20)};
    std::size_t streamed = 0;
    std::size_t written = 0;
    const std::size_t before = allocation_count();
    for (int k = 0; k < 4000; ++k) {
      if (k % 10 == 0) {
        tracker.set_target(targets[static_cast<std::size_t>(k / 1000)], 10 * period);
      }
      if (k == 3500) {
        tracker.hold();
      }
      if (k == 3900) {
        c.request_stop();
      }
      streamed += c.stream_command(tracker.step()) ? 1U : 0U;
      written += c.tick().wrote ? 1U : 0U;
      sim.advance(period);
    }
    const std::size_t after = allocation_count();
    EXPECT_EQ(after - before, 0U) << "period " << period;
    EXPECT_EQ(streamed, 3900U);
    EXPECT_EQ(written, 4000U);
    EXPECT_EQ(c.state(), ControllerState::stopped);
  }
}

}  // namespace
}  // namespace swingspin::control_test
