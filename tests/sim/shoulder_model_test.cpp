// The shoulder model against an independent derivation: the product of
// Rodrigues matrices of the joint axes times the zero pose, and hand-worked
// poses of the gimbal (ISB: elevation about X is negative, plane of
// elevation 0 is abduction, 90 deg is forward flexion).
#include <gtest/gtest.h>

#include <array>
#include <memory>

#include "sim_reference.hpp"
#include "sim_test_rigs.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/sim/shoulder_model.hpp"
#include "swingspin/sim/sim_clock.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"

namespace swingspin::sim {
namespace {

using sim_test::chain_matrix;
using sim_test::gimbal_rig;
using sim_test::matrix_of;
using sim_test::max_abs_diff;
using sim_test::zxy_dynamixel_rig;

struct Posed {
  SimClock clock;
  std::unique_ptr<SimServoBus> bus;
  std::unique_ptr<ShoulderModel> model;
};

// A rig whose servos stand at the units of the given joint angles.
std::unique_ptr<Posed> posed(const RigDescription& rig, const std::array<double, 3>& angles_deg) {
  auto p = std::make_unique<Posed>();
  SimServoBusConfig config = default_bus_config(rig);
  ServoBus::Units units{};
  for (std::size_t i = 0; i < 3; ++i) {
    units[i] = rig.joints[i].servo.to_units(deg_to_rad(angles_deg[i]));
  }
  config.initial_units = units;
  auto bus = SimServoBus::create(rig, p->clock, config);
  EXPECT_TRUE(bus.has_value()) << (bus ? "" : bus.error().message);
  p->bus = std::move(bus).value();
  p->model = std::make_unique<ShoulderModel>(*p->bus);
  return p;
}

std::array<double, 3> radians(const std::array<double, 3>& deg) {
  return {deg_to_rad(deg[0]), deg_to_rad(deg[1]), deg_to_rad(deg[2])};
}

TEST(ShoulderModel, OrientationIsTheProductOfTheJointRotationsOnBothRigs) {
  const std::array<std::array<double, 3>, 6> gimbal_poses{{
      {0.0, 0.0, 0.0},
      {90.0, -90.0, 0.0},
      {-60.0, -180.0, 100.0},
      {140.0, 20.0, -100.0},
      {33.3, -47.1, 12.9},
      {0.0, -1e-7, 0.0},
  }};
  const std::array<std::array<double, 3>, 5> zxy_poses{{
      {0.0, 0.0, 0.0},
      {170.0, -150.0, 120.0},
      {-90.0, 30.0, -120.0},
      {45.0, -90.0, 30.0},
      {12.5, -66.6, 77.7},
  }};
  for (const auto& deg : gimbal_poses) {
    auto p = posed(gimbal_rig(), deg);
    const JointAngles angles = p->model->joint_angles_rad();
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(angles[i], deg_to_rad(deg[i]), 1e-12);
    }
    EXPECT_LT(max_abs_diff(matrix_of(p->model->q_thorax_humerus()),
                           chain_matrix(gimbal_rig(), radians(deg))),
              1e-12)
        << deg[0] << " " << deg[1] << " " << deg[2];
  }
  for (const auto& deg : zxy_poses) {
    auto p = posed(zxy_dynamixel_rig(), deg);
    const JointAngles angles = p->model->joint_angles_rad();
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(angles[i], deg_to_rad(deg[i]), 1e-12);
    }
    EXPECT_LT(max_abs_diff(matrix_of(p->model->q_thorax_humerus()),
                           chain_matrix(zxy_dynamixel_rig(), radians(deg))),
              1e-12)
        << deg[0] << " " << deg[1] << " " << deg[2];
  }
}

TEST(ShoulderModel, ReversedServoMapsBackToTheJointAngle) {
  // Joint 2 of the Z-X-Y rig has direction -1: 30 deg is 2048 - 30 *
  // 4096 / 360 counts.
  auto p = posed(zxy_dynamixel_rig(), {0.0, 30.0, 0.0});
  EXPECT_NEAR(p->bus->actual_units()[1], 2048.0 - 30.0 * sim_test::kCountsPerDeg, 1e-9);
  EXPECT_NEAR(p->model->joint_angles_rad()[1], deg_to_rad(30.0), 1e-12);
}

TEST(ShoulderModel, HumerusPointsFromTheCentreToTheElbow) {
  struct Case {
    std::array<double, 3> deg;
    Eigen::Vector3d elbow_dir_thorax;
  };
  // Hanging: the elbow straight down. Elevation 90 in plane 0: abduction,
  // the elbow out to the right (+Z). Plane 90: forward flexion (+X). Axial
  // rotation turns the frame, not the long axis.
  const Case cases[] = {
      {{0.0, 0.0, 0.0}, -Eigen::Vector3d::UnitY()},
      {{0.0, -90.0, 0.0}, Eigen::Vector3d::UnitZ()},
      {{90.0, -90.0, 0.0}, Eigen::Vector3d::UnitX()},
      {{90.0, -90.0, 60.0}, Eigen::Vector3d::UnitX()},
      {{0.0, -180.0, 0.0}, Eigen::Vector3d::UnitY()},
  };
  for (const Case& c : cases) {
    auto p = posed(gimbal_rig(), c.deg);
    const FramedVector h = p->model->humerus();
    EXPECT_EQ(h.L, Eigen::Vector3d::Zero());
    EXPECT_LT((h.E - 0.3 * c.elbow_dir_thorax).norm(), 1e-12)
        << c.deg[0] << " " << c.deg[1] << " " << c.deg[2];
    const Eigen::Matrix3d r = chain_matrix(gimbal_rig(), radians(c.deg));
    EXPECT_LT((h.F.F1 - r.col(0)).norm(), 1e-12);
    EXPECT_LT((h.F.F2 - r.col(1)).norm(), 1e-12);
    EXPECT_LT((h.F.F3 - r.col(2)).norm(), 1e-12);
  }
  // The axial rotation turns the humerus X about the long axis; by hand,
  // Ry(90) Rx(-90) Ry(60) (1, 0, 0) = Ry(90) Rx(-90) (cos60, 0, -sin60)
  // = Ry(90) (cos60, -sin60, 0) = (0, -sin60, -cos60).
  auto p = posed(gimbal_rig(), {90.0, -90.0, 60.0});
  EXPECT_LT((p->model->humerus().F.F1 - Eigen::Vector3d(0.0, -std::sqrt(3.0) / 2.0, -0.5)).norm(),
            1e-12);
}

TEST(ShoulderModel, FollowsTheServosAsTheyMove) {
  auto p = posed(gimbal_rig(), {0.0, 0.0, 0.0});
  ASSERT_TRUE(p->bus->activate(p->bus->actual_units()));
  // Axial rotation to +90 deg (2400 us): 400 deg/s, so 40 deg after 0.1 s.
  ASSERT_TRUE(p->bus->write_targets({1100.0, 2300.0, 2400.0}));
  p->clock.sleep_until(0.1);
  EXPECT_NEAR(rad_to_deg(p->model->joint_angles_rad()[2]), 40.0, 1e-9);
  EXPECT_LT(max_abs_diff(matrix_of(p->model->q_thorax_humerus()),
                         sim_test::rodrigues(Eigen::Vector3d::UnitY(), deg_to_rad(40.0))),
            1e-12);
  // And looks back on the way it came.
  EXPECT_NEAR(rad_to_deg(p->model->joint_angles_rad_at(0.05)[2]), 20.0, 1e-9);
  EXPECT_LT(max_abs_diff(matrix_of(p->model->q_thorax_humerus_at(0.05)),
                         sim_test::rodrigues(Eigen::Vector3d::UnitY(), deg_to_rad(20.0))),
            1e-12);
  EXPECT_LT((p->model->humerus_at(0.05).F.F1 -
             Eigen::Vector3d(std::cos(deg_to_rad(20.0)), 0.0, -std::sin(deg_to_rad(20.0))))
                .norm(),
            1e-12);
}

}  // namespace
}  // namespace swingspin::sim
