// The JSON forms of the core's values (swingspin/json/core_json.hpp) and the
// strict readers (parse_json.hpp), on values whose numbers are known by
// hand: w first, canonical, -0 written as 0, degrees under _deg names,
// vectors named with their frame; errors that name the field.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "swingspin/core/readout.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/parse_json.hpp"

namespace swingspin::json {
namespace {

using Json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

Rotation about(const Eigen::Vector3d& axis, double angle_deg) {
  return *Rotation::from_axis_angle(axis, angle_deg * kPi / 180.0);
}

TEST(CoreJson, QuaternionsAreWFirstAndRotationsCanonical) {
  // 90 deg about Y: [cos 45, 0, sin 45, 0].
  const Json q = rotation_json(about(Eigen::Vector3d::UnitY(), 90.0));
  ASSERT_EQ(q.size(), 4U);
  EXPECT_NEAR(q[0].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(q[1].get<double>(), 0.0);
  EXPECT_NEAR(q[2].get<double>(), std::sqrt(0.5), 1e-15);
  // 270 about Y is -90 about Y: canonical w >= 0, so [cos 45, 0, -sin 45, 0].
  const Json r = rotation_json(about(Eigen::Vector3d::UnitY(), 270.0));
  EXPECT_GT(r[0].get<double>(), 0.0);
  EXPECT_NEAR(r[2].get<double>(), -std::sqrt(0.5), 1e-15);
  // A half turn with w exactly 0: the first non-zero of x, y, z is positive.
  const Json h =
      rotation_json(Rotation::from_quaternion(Quaternion::from_wxyz(0.0, 0.0, -1.0, 0.0)).value());
  EXPECT_EQ(h, Json::parse("[0.0, 0.0, 1.0, 0.0]"));
  // A quaternion that is no rotation is written as stored: the ratio -k.
  const Json k = quaternion_json(Quaternion::from_wxyz(-1.0, 0.0, 0.0, -2.0));
  EXPECT_EQ(k, Json::parse("[-1.0, 0.0, 0.0, -2.0]"));
}

TEST(CoreJson, MinusZeroIsWrittenZeroAndNonFiniteIsNull) {
  const Json v = vector_json(Eigen::Vector3d(-0.0, 1.5, -2.0));
  EXPECT_EQ(v.dump(), "[0.0,1.5,-2.0]");
  EXPECT_EQ(
      Json::parse(
          vector_json(Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0)).dump())[0],
      nullptr);
  EXPECT_TRUE(optional_vector_json(std::nullopt).is_null());
}

// 30 deg of abduction: ISB plane 0, elevation 30 (raw b -30), axial 0; the
// swing 30 about -X; the globe's long axis Rx(-30) Y.
TEST(CoreJson, TheReadoutsObjectsNameTheirFramesAndUseDegrees) {
  const AnatomicalReadout r = anatomical_readout(about(Eigen::Vector3d::UnitX(), -30.0));
  const Json isb = isb_json(r.isb);
  EXPECT_NEAR(isb["plane_deg"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(isb["elevation_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(isb["raw_b_deg"].get<double>(), -30.0, 1e-9);
  EXPECT_NEAR(isb["axial_deg"].get<double>(), 0.0, 1e-9);
  EXPECT_EQ(isb["singular"], false);
  EXPECT_EQ(isb["singularity"], "none");
  EXPECT_TRUE(isb.contains("defined_deg"));
  const Json ss = swing_spin_json(r.swing_spin);
  EXPECT_NEAR(ss["swing_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_EQ(ss["swing_axis_thorax"].size(), 3U);
  EXPECT_NEAR(ss["swing_axis_thorax"][0].get<double>(), -1.0, 1e-12);
  EXPECT_EQ(ss["spin_defined"], true);
  const Json g = globe_json(r.globe);
  EXPECT_NEAR(g["elevation_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(g["long_axis_thorax"][1].get<double>(), std::cos(kPi / 6), 1e-12);
  EXPECT_NEAR(g["long_axis_thorax"][2].get<double>(), -std::sin(kPi / 6), 1e-12);
  const Json h = helical_json(r.helical);
  EXPECT_NEAR(h["angle_deg"].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(h["axis_thorax"][0].get<double>(), -1.0, 1e-12);
  const Json axes = humerus_axes_json(r.axes_thorax);
  EXPECT_EQ(axes.size(), 3U);
  EXPECT_NEAR(axes["y"][2].get<double>(), -0.5, 1e-12);  // up the arm, tilted medially
}

// A pose: its quaternion and its ISB angles as the readout gives them; at
// the side the plane is 0 and the turn is all axial.
TEST(CoreJson, APoseIsItsQuaternionAndTheReadoutsIsbAngles) {
  const Json p = pose_json(about(Eigen::Vector3d::UnitY(), -90.0));
  EXPECT_EQ(p.size(), 2U);
  EXPECT_EQ(p["q_thorax_humerus"].size(), 4U);
  EXPECT_EQ(p["isb"]["singularity"], "arm_at_side");
  EXPECT_EQ(p["isb"]["singular"], true);
  EXPECT_NEAR(p["isb"]["plane_deg"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(p["isb"]["axial_deg"].get<double>(), -90.0, 1e-9);
  EXPECT_NEAR(p["isb"]["defined_deg"].get<double>(), -90.0, 1e-9);
}

// The frames CLI's forms: a swing of 90 about Z carrying Y to -X, no spin.
TEST(CoreJson, TheFramesFormsOfASwingAndASpin) {
  auto split = decompose(about(Eigen::Vector3d::UnitZ(), 90.0), Eigen::Vector3d::UnitY());
  ASSERT_TRUE(split.has_value());
  const Json sw = swing_json(*split);
  EXPECT_NEAR(sw["angle_deg"].get<double>(), 90.0, 1e-12);
  EXPECT_NEAR(sw["axis"][2].get<double>(), 1.0, 1e-12);
  const Json sp = spin_json(*split);
  EXPECT_NEAR(sp["angle_deg"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(sp["axis"][0].get<double>(), -1.0, 1e-12);
  // No swing: the swing has no axis.
  auto none = decompose(about(Eigen::Vector3d::UnitY(), 40.0), Eigen::Vector3d::UnitY());
  ASSERT_TRUE(none.has_value());
  EXPECT_FALSE(swing_json(*none).contains("axis"));
  const Frame f{{1, 0, 0}, {0, 2, 0}, {0, 0, 3}};
  EXPECT_EQ(frame_json(f).dump(), R"({"F1":[1.0,0.0,0.0],"F2":[0.0,2.0,0.0],"F3":[0.0,0.0,3.0]})");
}

TEST(ParseJson, RotationsAreReadEitherWayAndBadShapesNameTheField) {
  auto q = rotation_from_json(Json::parse(R"({"quaternion": [2, 0, 0, 2]})"), "rotation");
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(q->is_near(about(Eigen::Vector3d::UnitZ(), 90.0), 1e-12));
  auto a = rotation_from_json(Json::parse(R"({"axis": [0, 0, 5], "angle_deg": 90})"), "r");
  ASSERT_TRUE(a.has_value());
  EXPECT_TRUE(a->is_near(*q, 1e-12));
  auto both = rotation_from_json(
      Json::parse(R"({"quaternion": [1, 0, 0, 0], "axis": [1, 0, 0], "angle_deg": 1})"), "r");
  ASSERT_FALSE(both.has_value());
  EXPECT_EQ(both.error().code, ErrorCode::parse);
  auto short_q = rotation_from_json(Json::parse(R"({"quaternion": [1, 0, 0]})"), "rotation");
  ASSERT_FALSE(short_q.has_value());
  EXPECT_NE(short_q.error().message.find("rotation.quaternion"), std::string::npos);
  auto zero = rotation_from_json(Json::parse(R"({"quaternion": [0, 0, 0, 0]})"), "rotation");
  ASSERT_FALSE(zero.has_value());
  EXPECT_EQ(zero.error().code, ErrorCode::zero_length);
  auto unknown = rotation_from_json(Json::parse(R"({"quat": [1, 0, 0, 0]})"), "rotation");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find(R"(unknown field "rotation.quat")"), std::string::npos);
  auto text = vector_from_json(Json::parse(R"([1, "2", 3])"), "axis");
  ASSERT_FALSE(text.has_value());
  EXPECT_NE(text.error().message.find("axis[1] must be a number"), std::string::npos);
}

TEST(ParseJson, FramesAreCheckedAndFramedVectorsDefaultToTheOrigin) {
  auto flat =
      frame_from_json(Json::parse(R"({"F1": [1,0,0], "F2": [0,1,0], "F3": [1,1,0]})"), "from");
  ASSERT_FALSE(flat.has_value());
  EXPECT_EQ(flat.error().code, ErrorCode::coplanar_frame);
  auto missing = frame_from_json(Json::parse(R"({"F1": [1,0,0], "F2": [0,1,0]})"), "from");
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.error().message.find("from.F3 is missing"), std::string::npos);
  auto fv = framed_vector_from_json(
      Json::parse(R"({"E": [2,0,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]})"), "fv");
  ASSERT_TRUE(fv.has_value());
  EXPECT_EQ(fv->L, Eigen::Vector3d::Zero());
  EXPECT_EQ(fv->E, Eigen::Vector3d(2, 0, 0));
  EXPECT_FALSE(expect_object(Json::parse("[1]"), {"a"}, "").ok());
}

}  // namespace
}  // namespace swingspin::json
