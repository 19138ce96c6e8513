// The full loop over the wire: the control core drives the shoulder through
// the Codman sequence via the Maestro driver, then via the Dynamixel
// driver, through libserialport, against the simulated controllers on
// pseudo-terminals; the simulated humerus ends where the in-process run
// ends, and where Codman's paradox says (the arm at the side, turned 90 deg
// externally about its long axis: a rotation of -90 deg about thorax Y).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "wire_rig.hpp"

namespace swingspin::test {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

Rotation in_process_codman_end(const RigDescription& rig) {
  swingspin::rig::SessionOptions so;
  auto s = swingspin::rig::RigSession::open_simulated(rig, so);
  EXPECT_TRUE(s) << s.error().message;
  auto st = run_sequence(**s, "sequences/codman.seq", 0.2);
  EXPECT_TRUE(st) << st.error().message;
  (*s)->hold(0.5);
  return (*s)->measured_orientation();
}

Rotation wire_codman_end(const RigDescription& rig, const std::string& description_has) {
  LinkDir dir;
  WireRig w = start_wire_rig(rig, dir.file("servos"));
  swingspin::rig::SessionOptions so;
  swingspin::rig::BackendOptions b;
  b.port = w.link;
  auto s = swingspin::rig::open_session(rig, "", b, so);
  EXPECT_TRUE(s) << s.error().message;
  if (!s) {
    return Rotation::identity();
  }
  EXPECT_TRUE((*s)->is_hardware());
  // The real serial code path: libserialport (the test's interposer lets
  // it open the pty), not the posix fallback.
  EXPECT_THAT((*s)->backend_description(), HasSubstr("libserialport"));
  EXPECT_THAT((*s)->backend_description(), HasSubstr(description_has));
  auto st = run_sequence(**s, "sequences/codman.seq", 0.2);
  EXPECT_TRUE(st) << st.error().message;
  (*s)->hold(0.5);
  const Rotation end =
      w.server->with_rig([](sim::SimRig& r) { return r.model().q_thorax_humerus(); });
  EXPECT_EQ(w.server->thread_error(), std::nullopt);
  // How the loop kept its 10 ms ticks with the wire's round trips in them
  // is said, not asserted: late ticks on a loaded machine are the
  // scheduler's, not the protocol's (the loop's timing is measured in
  // tests/bench: loop_latency, wire_bench).
  const drivers::LoopStats stats = (*s)->loop_stats();
  EXPECT_GT(stats.ticks, 0U);
  std::printf("%llu of %llu ticks overran; tick median %.3f ms\n",
              static_cast<unsigned long long>(stats.overruns),
              static_cast<unsigned long long>(stats.ticks), stats.tick_median_s * 1e3);
  return end;
}

void expect_codman_end(const Rotation& q, double tolerance_rad) {
  const Rotation expected = *Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -90.0 * kDeg);
  EXPECT_LT(q.angular_distance_rad(expected), tolerance_rad)
      << "ended " << q.angular_distance_rad(expected) / kDeg << " deg from Ry(-90)";
}

TEST(WireLoop, CodmanViaTheMaestroEndsWhereTheInProcessRunEnds) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_maestro.toml");
  const Rotation reference = in_process_codman_end(rig);
  const Rotation over_wire = wire_codman_end(rig, "Maestro");
  // Hobby servos rest within their 5 us deadband (0.5 deg) of the command.
  EXPECT_LT(over_wire.angular_distance_rad(reference), 1.5 * kDeg)
      << over_wire.angular_distance_rad(reference) / kDeg << " deg apart";
  expect_codman_end(over_wire, 2.0 * kDeg);
}

TEST(WireLoop, CodmanViaTheDynamixelBusEndsWhereTheInProcessRunEnds) {
  const RigDescription rig = load_rig("rigs/gimbal_yxy_dynamixel.toml");
  const Rotation reference = in_process_codman_end(rig);
  const Rotation over_wire = wire_codman_end(rig, "Dynamixel");
  // Position feedback: both rest within a count or two of the command.
  EXPECT_LT(over_wire.angular_distance_rad(reference), 0.5 * kDeg)
      << over_wire.angular_distance_rad(reference) / kDeg << " deg apart";
  expect_codman_end(over_wire, 0.5 * kDeg);
}

}  // namespace
}  // namespace swingspin::test
