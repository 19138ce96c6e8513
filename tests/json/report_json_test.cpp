// The reports of the commands that move the rig (swingspin/json/
// report_json.hpp): every line an event of schema 2; a move's report with
// its target and the pose reached as poses, the error, the planned swing
// and spin and those from the start in degrees, and the peak joint speeds.
#include <gtest/gtest.h>

#include <cmath>

#include "swingspin/json/report_json.hpp"
#include "swingspin/json/sample_json.hpp"

namespace swingspin::json {
namespace {

using Json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

TEST(ReportJson, EveryLineIsAnEventOfTheSchema) {
  const Json e = event_json("summary");
  EXPECT_EQ(e["schema"], kSchema);
  EXPECT_EQ(e["schema"], 2);
  EXPECT_EQ(e["event"], "summary");
  EXPECT_EQ(e.size(), 2U);
}

TEST(ReportJson, AMovesReportHasOneShape) {
  MoveReport m;
  m.label = "90 deg forward flexion";
  m.mode = PlanMode::swing_then_spin;
  m.index = 2;
  m.target = *Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), 90 * kDeg);
  m.reached = *Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), 89 * kDeg);
  m.error_rad = 1.0 * kDeg;
  auto planned = decompose(m.target, Eigen::Vector3d::UnitY());
  ASSERT_TRUE(planned.has_value());
  m.planned = *planned;
  auto from_start = decompose(m.reached, Eigen::Vector3d::UnitY());
  ASSERT_TRUE(from_start.has_value());
  m.from_start = *from_start;
  m.time_s = 1.25;
  m.peak_speed_rad_s = {1.0, -2.0, 0.5};
  const Json j = move_report_json("step", m);
  EXPECT_EQ(j["schema"], 2);
  EXPECT_EQ(j["event"], "step");
  EXPECT_EQ(j["label"], "90 deg forward flexion");
  EXPECT_EQ(j["mode"], "swing_then_spin");
  EXPECT_EQ(j["index"], 2);
  // Poses: the quaternion (w first) and the readout's ISB angles.
  EXPECT_NEAR(j["target"]["q_thorax_humerus"][0].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(j["target"]["q_thorax_humerus"][3].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(j["target"]["isb"]["plane_deg"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["reached"]["isb"]["elevation_deg"].get<double>(), 89.0, 1e-9);
  EXPECT_NEAR(j["error_deg"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["planned"]["swing_deg"].get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j["planned"]["spin_deg"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(j["from_start"]["swing_deg"].get<double>(), 89.0, 1e-9);
  EXPECT_EQ(j["time_s"], 1.25);
  ASSERT_EQ(j["peak_speed_deg_s"].size(), 3U);
  EXPECT_NEAR(j["peak_speed_deg_s"][0].get<double>(), 180.0 / kPi, 1e-12);
  EXPECT_NEAR(j["peak_speed_deg_s"][1].get<double>(), -360.0 / kPi, 1e-12);

  // Without a mode, an index or the splits, those keys are left out.
  MoveReport bare;
  const Json b = move_report_json("move", bare);
  for (const char* absent : {"mode", "index", "planned", "from_start"}) {
    EXPECT_FALSE(b.contains(absent)) << absent;
  }
  for (const char* present : {"label", "target", "reached", "error_deg", "time_s"}) {
    EXPECT_TRUE(b.contains(present)) << present;
  }
}

}  // namespace
}  // namespace swingspin::json
