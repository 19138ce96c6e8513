// The servo power-enable line and the e-stop of a hardware session.
//
// (a) With fake e-stop and power lines and a fake servo bus that records,
// in order, every power switch, activation, deactivation, reconnect and
// write (and whether the servos were powered at the time): the power goes
// off the tick the e-stop latches or the controller faults, stays off while
// the e-stop is pressed (recover() and reconnect_devices() refuse to switch
// it on), and comes back on with recover() before the bus is activated
// again, so that nothing is ever commanded to unpowered servos.
//
// While the power is cut the controller holds without writing (an
// unpowered hold): not one write reaches the fake bus in a long hold, and
// (c) a Dynamixel rig on the wire, its servos silent while unpowered, held
// for many health-check intervals latches no fault and recovers.
//
// (b) Through open_session and the rig file, against a simulated servo
// controller on a pty: a rig file that requires an e-stop the machine
// cannot open (or names a power line it cannot open) makes opening the
// session fail, naming the device, with not one byte sent to the servos.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/drivers/dynamixel.hpp"
#include "swingspin/drivers/serial_port.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "wire_rig.hpp"

namespace swingspin::test {
namespace {

using ::testing::AllOf;
using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;

// --- (a) fakes ----------------------------------------------------------

/// What happened to the devices, in order. Consecutive writes collapse
/// into one "write" (or "write unpowered") entry; the power line's entries
/// are its transitions ("power on", "power off"; the tick switches it off
/// again on every tick of a stop).
struct DeviceLog {
  bool power = false;
  std::vector<std::string> events;
  std::vector<bool> power_states;  ///< every transition of the power line
  /// Writes whose targets changed while the servos were unpowered: motion
  /// commanded to servos that cannot follow.
  int unpowered_motion = 0;
  int unpowered_activations = 0;
  std::optional<ServoBus::Units> last_activation_hold;

  void add(const std::string& e) {
    if (events.empty() || events.back() != e || e.rfind("write", 0) != 0) {
      events.push_back(e);
    }
  }
};

class FakePower final : public DigitalOutput {
 public:
  explicit FakePower(DeviceLog& log) : log_(log) {}
  void set(bool on) noexcept override {
    if (on != log_.power || log_.power_states.empty()) {
      log_.power_states.push_back(on);
      log_.add(on ? "power on" : "power off");
    }
    log_.power = on;
  }

 private:
  DeviceLog& log_;
};

class FakeEstop final : public DigitalInput {
 public:
  [[nodiscard]] bool asserted() noexcept override { return pressed; }
  bool pressed = false;
};

/// Ideal servos: they stand where they were last commanded while powered
/// and active (or where the test lets them sag), can be read back only
/// when powered (like a Dynamixel) when `feedback`, else report the last
/// command (like a Maestro).
class FakeBus final : public ServoBus {
 public:
  FakeBus(DeviceLog& log, const Units& start, bool feedback)
      : log_(log), feedback_(feedback), pos_(start), last_(start) {}

  bool activate(const Units& hold_units) noexcept override {
    if (state_ != DeviceState::inactive && state_ != DeviceState::active) {
      return false;
    }
    log_.add("activate");
    if (!log_.power) {
      ++log_.unpowered_activations;
    }
    log_.last_activation_hold = hold_units;
    state_ = DeviceState::active;
    last_ = hold_units;
    if (log_.power) {
      pos_ = hold_units;
    }
    return true;
  }
  void deactivate() noexcept override {
    if (state_ == DeviceState::active) {
      state_ = DeviceState::inactive;
      log_.add("deactivate");
    }
  }
  bool write_targets(const Units& units) noexcept override {
    ++write_calls_;
    if (state_ != DeviceState::active) {
      return false;
    }
    if (fail_writes > 0) {
      --fail_writes;
      if (fault_on_failure) {
        state_ = DeviceState::fault;
        fault_ = DeviceFault::device_error;
      }
      return false;
    }
    if (log_.power) {
      pos_ = units;
      log_.add("write");
    } else {
      if (units != last_) {
        ++log_.unpowered_motion;
      }
      log_.add("write unpowered");
    }
    last_ = units;
    return true;
  }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override {
    if (!feedback_) {
      return last_;
    }
    if (!log_.power) {
      return std::nullopt;  // an unpowered Dynamixel does not answer
    }
    return pos_;
  }
  [[nodiscard]] bool has_position_feedback() const noexcept override { return feedback_; }
  [[nodiscard]] DeviceState state() const noexcept override { return state_; }
  [[nodiscard]] DeviceFault fault() const noexcept override { return fault_; }

  /// What the real drivers' reconnect does (through recover()): clears the
  /// fault, lands Inactive.
  Status reconnect() override {
    log_.add(log_.power ? "reconnect" : "reconnect unpowered");
    state_ = DeviceState::inactive;
    fault_ = DeviceFault::none;
    return {};
  }
  /// The real drivers' clear_fault probes the device again as reconnect
  /// does; the fake logs it alike.
  Status clear_fault() override { return reconnect(); }
  /// The unpowered arm drops: the servos stand elsewhere than commanded.
  void sag(const Units& to) { pos_ = to; }
  /// The device latches a fault by itself (as a driver finds on its next
  /// transaction: a lost link, an error status).
  void latch_fault() {
    state_ = DeviceState::fault;
    fault_ = DeviceFault::device_error;
  }
  [[nodiscard]] const Units& position() const noexcept { return pos_; }

  /// Every write_targets call, accepted or not.
  [[nodiscard]] std::uint64_t write_calls() const noexcept { return write_calls_; }

  int fail_writes = 0;            ///< the next n writes fail
  bool fault_on_failure = false;  ///< and the bus latches a fault on them

 private:
  DeviceLog& log_;
  bool feedback_;
  DeviceState state_ = DeviceState::inactive;
  DeviceFault fault_ = DeviceFault::none;
  Units pos_;
  Units last_;
  std::uint64_t write_calls_ = 0;
};

ServoBus::Units units_of(const RigDescription& rig, const JointAngles& a) {
  ServoBus::Units u{};
  for (std::size_t i = 0; i < 3; ++i) {
    u[i] = rig.joints[i].servo.to_units(a[i]);
  }
  return u;
}

/// A hardware session on the fakes (owned by the session; the test keeps
/// raw pointers to them).
struct FakeRig {
  RigDescription rig;
  DeviceLog log;
  FakeBus* bus = nullptr;
  FakeEstop* estop = nullptr;
  std::unique_ptr<swingspin::rig::RigSession> session;
  std::string open_error;  ///< why open_hardware refused, when it did
};

/// `estop_pressed`: the e-stop is down when the session opens (then
/// nothing may power the servos, as open_session does not).
std::unique_ptr<FakeRig> open_fake_rig(bool feedback, bool estop_pressed = false) {
  auto f = std::make_unique<FakeRig>();
  f->rig = load_rig(feedback ? "rigs/gimbal_yxy_dynamixel.toml" : "rigs/gimbal_yxy_maestro.toml");
  swingspin::rig::HardwareParts parts;
  auto bus = std::make_unique<FakeBus>(f->log, units_of(f->rig, {0.0, 0.0, 0.0}), feedback);
  auto estop = std::make_unique<FakeEstop>();
  f->bus = bus.get();
  f->estop = estop.get();
  parts.bus = std::move(bus);
  parts.estop = std::move(estop);
  parts.power = std::make_unique<FakePower>(f->log);
  // As open_session does: powered servos before the bus is read, unless
  // the e-stop is pressed.
  f->estop->pressed = estop_pressed;
  if (!estop_pressed) {
    parts.power->set(true);
  }
  parts.description = feedback ? "fake Dynamixel" : "fake Maestro";
  swingspin::rig::SessionOptions so;
  so.rate_hz = 100.0;
  so.settle_timeout_s = 0.3;
  so.power_on_settle_s = 0.02;
  auto s = swingspin::rig::RigSession::open_hardware(
      f->rig, so, std::move(parts),
      feedback ? std::nullopt : std::optional<JointAngles>(JointAngles{0.0, 0.0, 0.0}));
  if (estop_pressed) {
    EXPECT_FALSE(s) << "a session opened with the e-stop pressed";
    if (!s) {
      f->open_error = s.error().message;
    }
    return f;
  }
  EXPECT_TRUE(s) << s.error().message;
  if (!s) {
    return nullptr;
  }
  f->session = std::move(s).value();
  return f;
}

/// A small joint move from where the rig stands, within the limits.
JointAngles small_step(const RigDescription& rig, const JointAngles& from, double step_rad) {
  JointAngles to = from;
  for (std::size_t i = 0; i < 3; ++i) {
    to[i] = std::clamp(from[i] + step_rad, rig.joints[i].min_rad, rig.joints[i].max_rad);
  }
  return to;
}

void expect_at(const FakeRig& f, const JointAngles& a) {
  const ServoBus::Units want = units_of(f.rig, a);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(f.bus->position()[i], want[i], 1e-6) << "joint " << i;
  }
}

class SessionPower : public ::testing::TestWithParam<bool> {};

TEST_P(SessionPower, EstopCutsThePowerAndRecoverPowersTheServosBeforeReactivating) {
  const bool feedback = GetParam();
  auto f = open_fake_rig(feedback);
  ASSERT_NE(f, nullptr);
  swingspin::rig::RigSession& s = *f->session;
  EXPECT_THAT(f->log.events, ElementsAre("power on", "activate")) << "power before activation";

  const JointAngles first = small_step(f->rig, {0.0, 0.0, 0.0}, 0.1);
  auto m = s.move_joints(first);
  ASSERT_TRUE(m) << m.error().message;
  expect_at(*f, first);
  EXPECT_TRUE(f->log.power);

  // The e-stop: power off within the tick, the command held.
  f->estop->pressed = true;
  s.hold(0.05);
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
  EXPECT_FALSE(f->log.power) << "the power must go off when the e-stop latches";

  // Held unpowered for many ticks: nothing is written (an unpowered hold).
  const std::uint64_t writes_before = f->bus->write_calls();
  s.hold(2.0);
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
  EXPECT_EQ(f->bus->write_calls(), writes_before) << "written to the unpowered servos";

  // Still pressed: recover() refuses and the power stays off.
  auto refused = s.recover();
  ASSERT_FALSE(refused);
  EXPECT_THAT(refused.error().message, HasSubstr("e-stop"));
  EXPECT_FALSE(f->log.power) << "no power while the e-stop is pressed";
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
  auto latched = s.move_joints(small_step(f->rig, first, 0.1));
  ASSERT_FALSE(latched);
  EXPECT_THAT(latched.error().message, HasSubstr("latched"));

  // Released, the arm having dropped while unpowered (readable only on a
  // bus with feedback): recover() powers the servos, then re-activates the
  // bus holding where they stand.
  f->estop->pressed = false;
  const JointAngles dropped = small_step(f->rig, first, -0.05);
  if (feedback) {
    f->bus->sag(units_of(f->rig, dropped));
  }
  const std::size_t before_recover = f->log.events.size();
  auto ok = s.recover();
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(f->log.power) << "recover() must switch the servo power back on";
  EXPECT_EQ(s.controller().state(), ControllerState::idle);
  EXPECT_EQ(s.bus().state(), DeviceState::active);
  const std::vector<std::string> recovery(
      f->log.events.begin() + static_cast<std::ptrdiff_t>(before_recover), f->log.events.end());
  EXPECT_THAT(recovery, ElementsAre("deactivate", "power on", "activate"));
  ASSERT_TRUE(f->log.last_activation_hold);
  const ServoBus::Units hold = units_of(f->rig, feedback ? dropped : first);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR((*f->log.last_activation_hold)[i], hold[i], 1e-6)
        << "re-activated holding where the servos stand (joint " << i << ")";
  }

  // The next move is commanded to powered servos and gets there.
  const JointAngles second = small_step(f->rig, feedback ? dropped : first, 0.08);
  auto again = s.move_joints(second);
  ASSERT_TRUE(again) << again.error().message;
  expect_at(*f, second);

  EXPECT_THAT(f->log.power_states, ElementsAre(true, false, true));
  EXPECT_EQ(f->log.unpowered_motion, 0) << "motion was commanded to unpowered servos";
  EXPECT_EQ(f->log.unpowered_activations, 0);
  // The hold ends on the tick the e-stop latched (no further write to the
  // unpowered servos).
  EXPECT_THAT(f->log.events, ElementsAre("power on", "activate", "write", "power off", "deactivate",
                                         "power on", "activate", "write"));
}

TEST_P(SessionPower, AnEstopPressedAtOpenRefusesTheSessionUnpowered) {
  auto f = open_fake_rig(GetParam(), /*estop_pressed=*/true);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->session, nullptr);
  EXPECT_THAT(f->open_error, HasSubstr("e-stop is pressed")) << f->open_error;
  EXPECT_FALSE(f->log.power);
  EXPECT_THAT(f->log.power_states, Not(Contains(true))) << "never powered";
  EXPECT_EQ(f->log.unpowered_activations, 0);
  EXPECT_THAT(f->log.events, Not(Contains("activate")));
}

TEST_P(SessionPower, AFaultCutsThePowerAndRecoverRestoresItBeforeReactivating) {
  const bool feedback = GetParam();
  auto f = open_fake_rig(feedback);
  ASSERT_NE(f, nullptr);
  swingspin::rig::RigSession& s = *f->session;
  const JointAngles first = small_step(f->rig, {0.0, 0.0, 0.0}, 0.1);
  // One failed write mid-move (the bus itself stays Active): the
  // controller faults and the power goes off.
  f->bus->fail_writes = 1;
  auto m = s.move_joints(first);
  ASSERT_FALSE(m);
  EXPECT_THAT(m.error().message, HasSubstr("bus_write_failed"));
  EXPECT_EQ(s.controller().state(), ControllerState::fault);
  EXPECT_EQ(s.bus().state(), DeviceState::active);
  EXPECT_FALSE(f->log.power) << "the power must go off on a fault";
  s.hold(0.05);
  EXPECT_FALSE(f->log.power);

  const std::size_t before_recover = f->log.events.size();
  auto ok = s.recover();
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(f->log.power) << "recover() must switch the servo power back on";
  EXPECT_EQ(s.controller().state(), ControllerState::idle);
  const std::vector<std::string> recovery(
      f->log.events.begin() + static_cast<std::ptrdiff_t>(before_recover), f->log.events.end());
  EXPECT_THAT(recovery, ElementsAre("deactivate", "power on", "activate"));

  auto again = s.move_joints(first);
  ASSERT_TRUE(again) << again.error().message;
  expect_at(*f, first);
  EXPECT_THAT(f->log.power_states, ElementsAre(true, false, true));
  EXPECT_EQ(f->log.unpowered_motion, 0) << "motion was commanded to unpowered servos";
  EXPECT_EQ(f->log.unpowered_activations, 0);
}

TEST_P(SessionPower, ABusFaultIsReconnectedPoweredAndReactivatedPowered) {
  const bool feedback = GetParam();
  auto f = open_fake_rig(feedback);
  ASSERT_NE(f, nullptr);
  swingspin::rig::RigSession& s = *f->session;
  const JointAngles first = small_step(f->rig, {0.0, 0.0, 0.0}, 0.1);
  f->bus->fail_writes = 1;
  f->bus->fault_on_failure = true;
  auto m = s.move_joints(first);
  ASSERT_FALSE(m);
  EXPECT_EQ(s.bus().state(), DeviceState::fault);
  EXPECT_FALSE(f->log.power);

  auto ok = s.recover();
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(f->log.power);
  EXPECT_EQ(s.bus().state(), DeviceState::active);
  EXPECT_THAT(f->log.events, ElementsAre("power on", "activate", "power off", "power on",
                                         "reconnect", "activate"));
  auto again = s.move_joints(first);
  ASSERT_TRUE(again) << again.error().message;
  expect_at(*f, first);
  EXPECT_THAT(f->log.power_states, ElementsAre(true, false, true));
  EXPECT_EQ(f->log.unpowered_motion, 0);
}

TEST_P(SessionPower, NoPowerForAReconnectWhileTheEstopIsPressed) {
  const bool feedback = GetParam();
  auto f = open_fake_rig(feedback);
  ASSERT_NE(f, nullptr);
  swingspin::rig::RigSession& s = *f->session;
  // Pressed, then the bus faults while the rig holds unpowered.
  f->estop->pressed = true;
  s.hold(0.03);
  ASSERT_FALSE(f->log.power);
  f->bus->latch_fault();
  s.hold(0.03);
  ASSERT_EQ(s.bus().state(), DeviceState::fault);

  // The link may be re-opened, but not powered; recover() refuses.
  EXPECT_TRUE(s.reconnect_devices());
  EXPECT_FALSE(f->log.power) << "reconnect_devices() powered the servos with the e-stop pressed";
  EXPECT_EQ(s.bus().state(), DeviceState::inactive);
  auto refused = s.recover();
  ASSERT_FALSE(refused);
  EXPECT_FALSE(f->log.power) << "recover() powered the servos with the e-stop pressed";
  EXPECT_EQ(s.bus().state(), DeviceState::inactive);

  f->estop->pressed = false;
  auto ok = s.recover();
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_TRUE(f->log.power);
  EXPECT_EQ(s.controller().state(), ControllerState::idle);
  // The first hold ends on the tick the e-stop latched; the second writes
  // nothing (an unpowered hold).
  EXPECT_THAT(f->log.events, ElementsAre("power on", "activate", "write", "power off",
                                         "reconnect unpowered", "power on", "activate"));
  EXPECT_THAT(f->log.power_states, ElementsAre(true, false, true));
  auto again = s.move_joints(small_step(f->rig, s.controller().command_rad(), 0.05));
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(f->log.unpowered_motion, 0);
}

// A new run after a stop (drive --resume): a bus that opens with a latched
// fault refuses the session unless acknowledge_latched is set; with it the
// fault is cleared through the bus's lifecycle face, the pose measured then
// (where the servos stand, not the zero pose) is where the controller
// starts and holds, and the next move runs from there.
TEST_P(SessionPower,
       ALatchedFaultAtOpenIsRefusedUnlessAcknowledgedThenItStartsFromTheMeasuredPose) {
  const bool feedback = GetParam();
  for (const bool acknowledge : {false, true}) {
    SCOPED_TRACE(acknowledge ? "acknowledged" : "not acknowledged");
    const RigDescription rig =
        load_rig(feedback ? "rigs/gimbal_yxy_dynamixel.toml" : "rigs/gimbal_yxy_maestro.toml");
    DeviceLog log;
    const JointAngles stands = small_step(rig, {0.0, 0.0, 0.0}, 0.2);
    auto bus = std::make_unique<FakeBus>(log, units_of(rig, stands), feedback);
    FakeBus* b = bus.get();
    b->latch_fault();
    swingspin::rig::HardwareParts parts;
    parts.bus = std::move(bus);
    parts.power = std::make_unique<FakePower>(log);
    parts.power->set(true);
    parts.description = "fake bus";
    swingspin::rig::SessionOptions so;
    so.settle_timeout_s = 0.3;
    so.acknowledge_latched = acknowledge;
    auto s = swingspin::rig::RigSession::open_hardware(
        rig, so, std::move(parts), feedback ? std::nullopt : std::optional<JointAngles>(stands));
    if (!acknowledge) {
      ASSERT_FALSE(s);
      EXPECT_EQ(s.error().code, ErrorCode::invalid_state);
      EXPECT_THAT(s.error().message,
                  AllOf(HasSubstr("latched a fault (device_error)"), HasSubstr("nothing moved")));
      EXPECT_THAT(log.events, ElementsAre("power on")) << "nothing activated, nothing written";
      continue;
    }
    ASSERT_TRUE(s) << s.error().message;
    swingspin::rig::RigSession& session = **s;
    EXPECT_THAT(session.acknowledged_at_open(),
                AllOf(HasSubstr("fake bus"), HasSubstr("device_error"), HasSubstr("acknowledged")));
    EXPECT_THAT(log.events, ElementsAre("power on", "reconnect", "activate"));
    ASSERT_TRUE(log.last_activation_hold);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR((*log.last_activation_hold)[i], units_of(rig, stands)[i], 1e-6)
          << "activated holding where the servos stand (joint " << i << ")";
      EXPECT_NEAR(session.controller().command_rad()[i], stands[i], 1e-9);
    }
    const JointAngles next = small_step(rig, stands, 0.05);
    auto m = session.move_joints(next);
    ASSERT_TRUE(m) << m.error().message;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(b->position()[i], units_of(rig, next)[i], 1e-6) << "joint " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Buses, SessionPower, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& p) {
                           return p.param ? std::string("WithFeedback")
                                          : std::string("HobbyServos");
                         });

// --- (b) the rig file's e-stop and power line, on the wire -----------------

/// The rig file at `rel` with its [devices] replaced by `devices`, written
/// to `path`.
void write_rig_with_devices(const std::string& rel, const std::string& devices,
                            const std::string& path) {
  std::ifstream in(source_path(rel));
  std::stringstream text;
  text << in.rdbuf();
  std::string body = text.str();
  if (const auto at = body.find("[devices"); at != std::string::npos) {
    body.erase(at);
  }
  std::ofstream out(path);
  out << body << "\n" << devices;
}

struct WireCase {
  const char* rig;
  const char* name;
};

class RequiredDevices : public ::testing::TestWithParam<WireCase> {};

/// The bytes the simulated servo controller received (after giving the
/// server time to read anything in flight).
std::uint64_t bytes_to_servos(WireRig& w) {
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return w.server->fault_counters(w.servos).bytes_to_device;
}

// A line name no machine has: on this machine there is no GPIO chip at all,
// on a board with a gpiochip0 the line is missing; either way it cannot be
// opened.
constexpr const char* kNoLine = "SWINGSPIN_TEST_NO_SUCH_LINE";

TEST_P(RequiredDevices, ARequiredEstopThatCannotBeOpenedRefusesTheSessionBeforeAnyByte) {
  const RigDescription rig = load_rig(GetParam().rig);
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  const std::string path = dir.file("rig.toml");
  write_rig_with_devices(GetParam().rig,
                         "[devices.servos]\nport = \"" + w.link +
                             "\"\n\n[devices.estop]\nchip = \"gpiochip0\"\nline = \"" + kNoLine +
                             "\"\nrequired = true\n",
                         path);
  swingspin::rig::BackendOptions b;
  b.hardware = true;
  auto s = swingspin::rig::open_session(rig, path, b, {});
  ASSERT_FALSE(s) << "hardware motion without the required e-stop: " << (*s)->backend_description();
  EXPECT_THAT(s.error().message, AllOf(HasSubstr("requires an e-stop"), HasSubstr("gpiochip0")))
      << s.error().message;
  EXPECT_EQ(bytes_to_servos(w), 0U) << "a byte reached the servo controller";
  EXPECT_EQ(w.server->with_rig([](sim::SimRig& r) { return r.bus().state(); }),
            DeviceState::inactive);
}

TEST_P(RequiredDevices, AnEstopNotRequiredIsNotedAndTheSessionOpens) {
  // The control for the test above: the same rig file and link work when
  // the e-stop is not required, so it was the e-stop that refused.
  const RigDescription rig = load_rig(GetParam().rig);
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  const std::string path = dir.file("rig.toml");
  write_rig_with_devices(GetParam().rig,
                         "[devices.servos]\nport = \"" + w.link +
                             "\"\n\n[devices.estop]\nchip = \"gpiochip0\"\nline = \"" + kNoLine +
                             "\"\nrequired = false\n",
                         path);
  swingspin::rig::BackendOptions b;
  b.hardware = true;
  auto s = swingspin::rig::open_session(rig, path, b, {});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_THAT((*s)->backend_description(), HasSubstr("no e-stop"));
  EXPECT_GT(bytes_to_servos(w), 0U);
  s->reset();
}

TEST_P(RequiredDevices, APowerLineThatCannotBeOpenedRefusesTheSessionBeforeAnyByte) {
  const RigDescription rig = load_rig(GetParam().rig);
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  const std::string path = dir.file("rig.toml");
  write_rig_with_devices(GetParam().rig,
                         "[devices.servos]\nport = \"" + w.link +
                             "\"\n\n[devices.power_enable]\nchip = \"gpiochip0\"\nline = \"" +
                             kNoLine + "\"\n",
                         path);
  swingspin::rig::BackendOptions b;
  b.hardware = true;
  auto s = swingspin::rig::open_session(rig, path, b, {});
  ASSERT_FALSE(s) << "opened without its power line: " << (*s)->backend_description();
  EXPECT_THAT(s.error().message, HasSubstr("servo power enable")) << s.error().message;
  EXPECT_EQ(bytes_to_servos(w), 0U) << "a byte reached the servo controller";
}

INSTANTIATE_TEST_SUITE_P(Rigs, RequiredDevices,
                         ::testing::Values(WireCase{"rigs/gimbal_yxy_maestro.toml", "Maestro"},
                                           WireCase{"rigs/gimbal_yxy_dynamixel.toml", "Dynamixel"}),
                         [](const ::testing::TestParamInfo<WireCase>& p) {
                           return std::string(p.param.name);
                         });

// --- (c) the unpowered hold of a Dynamixel rig on the wire ------------------

/// The servo power of a simulated Dynamixel bus on the wire: off, the
/// servos hear and answer nothing (every byte either way is lost) and go
/// limp; on, the line is clean again.
class WirePower final : public DigitalOutput {
 public:
  explicit WirePower(WireRig& w) : w_(w) {}
  void set(bool on) noexcept override {
    if (on == on_) {
      return;
    }
    on_ = on;
    sim::wire::LinkFaults f;
    if (!on) {
      f.to_device.drop_rate = 1.0;
      f.from_device.drop_rate = 1.0;
      w_.server->with_rig([](sim::SimRig& r) { r.bus().deactivate(); });
    }
    (void)w_.server->set_faults(w_.servos, f);
  }

 private:
  WireRig& w_;
  bool on_ = true;
};

TEST(UnpoweredHold, ADynamixelRigHeldUnpoweredForManyHealthChecksLatchesNoFault) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  drivers::SerialOptions so;
  so.port = w.link;
  so.baud = 57600;
  drivers::StreamOpener opener = [so]() -> Result<std::unique_ptr<drivers::ByteStream>> {
    auto p = drivers::open_serial(so);
    if (!p) {
      return p.error();
    }
    return std::unique_ptr<drivers::ByteStream>(std::move(p).value());
  };
  drivers::DynamixelOptions dx;
  dx.baud = so.baud;
  auto bus = drivers::DynamixelBus::open(rig, nullptr, opener, dx);
  ASSERT_TRUE(bus) << bus.error().message;
  drivers::DynamixelBus* dyn = bus->get();
  swingspin::rig::HardwareParts parts;
  parts.bus = std::move(bus).value();
  auto estop = std::make_unique<FakeEstop>();
  FakeEstop* button = estop.get();
  parts.estop = std::move(estop);
  parts.power = std::make_unique<WirePower>(w);
  parts.description = "simulated Dynamixel bus";
  swingspin::rig::SessionOptions opts;
  opts.rate_hz = 100.0;
  opts.power_on_settle_s = 0.05;
  auto made = swingspin::rig::RigSession::open_hardware(rig, opts, std::move(parts));
  ASSERT_TRUE(made) << made.error().message;
  swingspin::rig::RigSession& s = **made;

  const JointAngles first = small_step(rig, s.measured_angles_rad(), 0.1);
  auto m = s.move_joints(first);
  ASSERT_TRUE(m) << m.error().message;

  button->pressed = true;
  s.hold(0.05);
  ASSERT_EQ(s.controller().state(), ControllerState::stopped);
  // 3 s at 100 Hz: 30 health-check intervals of 10 writes (the driver's
  // default); writing, the first due check would time out against the
  // silent servos and three in a row latch a fault.
  const DeviceCounters before = dyn->status().counters;
  s.hold(3.0);
  const DeviceCounters after = dyn->status().counters;
  EXPECT_EQ(s.bus().state(), DeviceState::active) << dyn->status().last_error;
  EXPECT_EQ(s.controller().state(), ControllerState::stopped);
  EXPECT_EQ(s.controller().fault(), ControlFault::none);
  EXPECT_EQ(after.transactions, before.transactions) << "the unpowered servos were talked to";
  EXPECT_EQ(after.timeouts, before.timeouts);

  // Released and recovered: powered, re-measured, and moving again from
  // where the limp servos stand.
  button->pressed = false;
  auto ok = s.recover();
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(s.controller().state(), ControllerState::idle);
  EXPECT_EQ(s.bus().state(), DeviceState::active);
  const JointAngles second = small_step(rig, s.measured_angles_rad(), 0.05);
  auto again = s.move_joints(second);
  ASSERT_TRUE(again) << again.error().message;
  const JointAngles reached =
      w.server->with_rig([](sim::SimRig& r) { return r.model().joint_angles_rad(); });
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(reached[i], second[i], s.deadband_rad(i) + 1e-6) << "joint " << i + 1;
  }
}

// --- (d) measured speeds: a real overspeed against timing jitter -------------

/// Servos on a simulated clock shared with the session: each stands at its
/// last command (ideal), read back as whole units. `jitter_s`: every reply
/// takes a random time in [0, jitter_s] (seeded), after the servos sampled
/// their position, as over a USB serial port. `ahead`: joint 1 runs ahead
/// of its command, `ahead` times as far from the start as commanded (up
/// to the target): it really moves faster than commanded.
class SpeedBus final : public ServoBus {
 public:
  SpeedBus(sim::SimClock& clock, const Units& start) : clock_(clock), start_(start), pos_(start) {}
  bool activate(const Units& hold) noexcept override {
    active_ = true;
    pos_ = hold;
    return true;
  }
  void deactivate() noexcept override { active_ = false; }
  bool write_targets(const Units& units) noexcept override {
    if (!active_) {
      return false;
    }
    pos_ = units;
    return true;
  }
  [[nodiscard]] std::optional<Units> read_positions() noexcept override {
    Units u = pos_;
    if (ahead > 1.0) {
      const double span = target[0] - start_[0];
      const double f = span == 0.0 ? 1.0 : std::min(1.0, ahead * (u[0] - start_[0]) / span);
      u[0] = start_[0] + f * span;
    }
    for (double& v : u) {
      v = std::round(v);
    }
    if (jitter_s > 0.0) {
      (void)clock_.advance(std::uniform_real_distribution<double>(0.0, jitter_s)(rng_));
    }
    return u;
  }
  [[nodiscard]] bool has_position_feedback() const noexcept override { return true; }
  [[nodiscard]] DeviceState state() const noexcept override {
    return active_ ? DeviceState::active : DeviceState::inactive;
  }
  [[nodiscard]] DeviceFault fault() const noexcept override { return DeviceFault::none; }

  double jitter_s = 0.0;
  double ahead = 1.0;
  Units target{};

 private:
  sim::SimClock& clock_;
  Units start_;
  Units pos_;
  bool active_ = false;
  std::mt19937_64 rng_{7};
};

struct SpeedCase {
  const char* name;
  double jitter_s;
  double ahead;
};

class MeasuredSpeed : public ::testing::TestWithParam<SpeedCase> {};

TEST_P(MeasuredSpeed, OnlyARealOverspeedIsAFault) {
  const SpeedCase c = GetParam();
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  sim::SimClock clock;
  const JointAngles from{0.0, 0.0, 0.0};
  JointAngles to = from;
  to[0] = std::clamp(1.2, rig.joints[0].min_rad, rig.joints[0].max_rad);
  auto bus = std::make_unique<SpeedBus>(clock, units_of(rig, from));
  bus->jitter_s = c.jitter_s;
  bus->ahead = c.ahead;
  bus->target = units_of(rig, to);
  swingspin::rig::HardwareParts parts;
  parts.bus = std::move(bus);
  parts.description = "speed bus";
  parts.clock = &clock;
  swingspin::rig::SessionOptions so;
  so.settle_timeout_s = 0.3;
  auto made = swingspin::rig::RigSession::open_hardware(rig, so, std::move(parts));
  ASSERT_TRUE(made) << made.error().message;
  auto m = (*made)->move_joints(to);
  ASSERT_TRUE(m) << m.error().message;
  const double limit = rig.joints[0].max_speed_rad_s;
  // The plan kept the limit: what was commanded is not the question.
  ASSERT_LE(m->commanded_peak_speed_rad_s[0], limit);
  ASSERT_GT(m->commanded_peak_speed_rad_s[0], 0.5 * limit);
  if (c.ahead > 1.0) {
    EXPECT_GT(m->proven_speed_rad_s[0], limit);
    EXPECT_THAT(m->overspeed, AllOf(HasSubstr("overspeed fault"), HasSubstr("joint 1"),
                                    HasSubstr("max_speed_deg_s")));
  } else {
    // Jitter and whole units alone never prove more than was commanded.
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_LE(m->proven_speed_rad_s[i], m->commanded_peak_speed_rad_s[i] * (1.0 + 1e-9))
          << "joint " << i + 1;
    }
    EXPECT_EQ(m->overspeed, "");
    if (c.jitter_s > 0.0) {
      // The control: over the replies' arrival times alone, the jitter
      // makes the same motion look faster than it was commanded.
      EXPECT_GT(m->peak_speed_rad_s[0], m->commanded_peak_speed_rad_s[0]);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Buses, MeasuredSpeed,
                         ::testing::Values(SpeedCase{"Ideal", 0.0, 1.0},
                                           SpeedCase{"Jitter15ms", 0.015, 1.0},
                                           SpeedCase{"RunsAhead", 0.0, 2.0},
                                           SpeedCase{"RunsAheadWithJitter", 0.015, 2.0}),
                         [](const ::testing::TestParamInfo<SpeedCase>& p) {
                           return std::string(p.param.name);
                         });

}  // namespace
}  // namespace swingspin::test
