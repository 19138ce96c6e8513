// The readout sample (schema 2: what `readout --json` writes a line of and
// the browser view streams), for poses whose readouts are known by hand
// (ISB thorax axes: X forward, Y up, Z right; right arm).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "swingspin/core/readout.hpp"
#include "swingspin/json/sample_json.hpp"

namespace swingspin::json {
namespace {

using Json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-9;

Rotation about(const Eigen::Vector3d& axis, double angle_deg) {
  return *Rotation::from_axis_angle(axis, angle_deg * kPi / 180.0);
}

void expect_vec(const Json& v, double x, double y, double z, const char* what) {
  ASSERT_TRUE(v.is_array()) << what;
  ASSERT_EQ(v.size(), 3U) << what;
  EXPECT_NEAR(v[0].get<double>(), x, kTol) << what;
  EXPECT_NEAR(v[1].get<double>(), y, kTol) << what;
  EXPECT_NEAR(v[2].get<double>(), z, kTol) << what;
}

// Abduction, 90 deg: the elbow goes from straight down (-Y) out to the
// right (+Z), a rotation of -90 deg about the forward X axis.
TEST(SampleJson, AbductionToTheHorizontal) {
  const Rotation q = about(Eigen::Vector3d::UnitX(), -90.0);
  SampleInfo info;
  info.source = "rig";
  info.source_description = "test rig";
  const Json s = sample_json(12.5, anatomical_readout(q), info);
  EXPECT_EQ(s["schema"], 2);
  EXPECT_EQ(s["schema"], kSchema);
  EXPECT_EQ(s["t_s"], 12.5);
  EXPECT_EQ(s["source"], "rig");
  EXPECT_EQ(s["source_description"], "test rig");
  EXPECT_EQ(s["stale"], false);
  EXPECT_EQ(s["age_s"], 0.0);
  EXPECT_TRUE(s["sensor_calibration"].is_null());
  // [w, x, y, z] = [cos 45, -sin 45, 0, 0]
  const double h = std::sqrt(0.5);
  const Json& qj = s["q_thorax_humerus"];
  ASSERT_EQ(qj.size(), 4U);
  EXPECT_NEAR(qj[0].get<double>(), h, kTol);
  EXPECT_NEAR(qj[1].get<double>(), -h, kTol);
  EXPECT_NEAR(qj[2].get<double>(), 0.0, kTol);
  EXPECT_NEAR(qj[3].get<double>(), 0.0, kTol);
  // Humerus axes in thorax coordinates: x stays forward, the long axis
  // (up the arm) points medially, z points up.
  expect_vec(s["humerus_axes_thorax"]["x"], 1, 0, 0, "x");
  expect_vec(s["humerus_axes_thorax"]["y"], 0, 0, -1, "y");
  expect_vec(s["humerus_axes_thorax"]["z"], 0, 1, 0, "z");
  const Json& isb = s["isb"];
  EXPECT_NEAR(isb["plane_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(isb["elevation_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(isb["axial_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(isb["raw_b_deg"].get<double>(), -90.0, 1e-7);
  EXPECT_EQ(isb["singular"], false);
  EXPECT_EQ(isb["singularity"], "none");
  EXPECT_NEAR(s["swing_spin"]["swing_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["swing_spin"]["spin_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_EQ(s["swing_spin"]["spin_defined"], true);
  expect_vec(s["swing_spin"]["swing_axis_thorax"], -1, 0, 0, "swing axis");
  EXPECT_NEAR(s["globe"]["plane_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(s["globe"]["elevation_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["helical"]["angle_deg"].get<double>(), 90.0, 1e-7);
  expect_vec(s["helical"]["axis_thorax"], -1, 0, 0, "helical axis");
  expect_vec(s["globe"]["long_axis_thorax"], 0, 0, -1, "long axis");
  for (const char* absent :
       {"q_world_thorax", "q_world_imu", "q_world_thorax_imu", "raw", "truth", "recorded"}) {
    EXPECT_FALSE(s.contains(absent)) << absent;
  }
}

// Forward flexion, 90 deg: +90 about Z carries the elbow from -Y to +X.
// ISB reads plane 90, elevation 90, axial -90 (the Euler bookkeeping,
// readout.hpp); the swing is 90 with no spin.
TEST(SampleJson, ForwardFlexionToTheHorizontal) {
  const Json s = sample_json(0.0, anatomical_readout(about(Eigen::Vector3d::UnitZ(), 90.0)), {});
  EXPECT_NEAR(s["isb"]["plane_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["isb"]["elevation_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["isb"]["axial_deg"].get<double>(), -90.0, 1e-7);
  EXPECT_NEAR(s["swing_spin"]["swing_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["swing_spin"]["spin_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(s["globe"]["plane_deg"].get<double>(), 90.0, 1e-7);
  // The elbow (-y) points forward.
  expect_vec(s["humerus_axes_thorax"]["y"], -1, 0, 0, "y");
}

// Hanging: ISB's singular pose. No swing axis, no helical axis, no plane
// on the globe: nulls, not made-up numbers.
TEST(SampleJson, ArmHangingIsSingularWithNullAxes) {
  const Json s = sample_json(1.0, anatomical_readout(Rotation::identity()), {});
  EXPECT_EQ(s["isb"]["singular"], true);
  EXPECT_EQ(s["isb"]["singularity"], "arm_at_side");
  EXPECT_NEAR(s["isb"]["elevation_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_TRUE(s["swing_spin"]["swing_axis_thorax"].is_null());
  EXPECT_TRUE(s["helical"]["axis_thorax"].is_null());
  EXPECT_TRUE(s["globe"]["plane_deg"].is_null());
  EXPECT_NEAR(s["swing_spin"]["swing_deg"].get<double>(), 0.0, 1e-7);
  expect_vec(s["humerus_axes_thorax"]["y"], 0, 1, 0, "y");
}

// The end of Codman's sequence: hanging again, turned 90 deg externally
// about the long axis (-90 about Y): a pure spin of -90.
TEST(SampleJson, CodmanEndIsAPureSpin) {
  const Json s = sample_json(7.0, anatomical_readout(about(Eigen::Vector3d::UnitY(), -90.0)), {});
  EXPECT_NEAR(s["swing_spin"]["swing_deg"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(s["swing_spin"]["spin_deg"].get<double>(), -90.0, 1e-7);
  EXPECT_EQ(s["isb"]["singular"], true);
  EXPECT_NEAR(s["isb"]["defined_deg"].get<double>(), -90.0, 1e-7);
  // The forearm (humerus x) now points out to the right... of the thorax:
  // Ry(-90) takes X to +Z.
  expect_vec(s["humerus_axes_thorax"]["x"], 0, 0, 1, "x");
}

TEST(SampleJson, QuaternionsAreWFirstAndCanonical) {
  // A rotation through 270 deg about X is the same as -90 about X; its
  // canonical form has w >= 0.
  AnatomicalReadout r = anatomical_readout(about(Eigen::Vector3d::UnitX(), 270.0));
  SampleInfo info;
  info.q_world_thorax = about(Eigen::Vector3d::UnitY(), 300.0);
  const Json s = sample_json(0.0, r, info);
  EXPECT_GE(s["q_thorax_humerus"][0].get<double>(), 0.0);
  EXPECT_NEAR(s["q_thorax_humerus"][1].get<double>(), -std::sqrt(0.5), kTol);
  // 300 deg about Y = -60 about Y: [cos 30, 0, -sin 30, 0].
  const Json& qw = s["q_world_thorax"];
  ASSERT_EQ(qw.size(), 4U);
  EXPECT_NEAR(qw[0].get<double>(), std::cos(kPi / 6), kTol);
  EXPECT_NEAR(qw[2].get<double>(), -0.5, kTol);
}

TEST(SampleJson, CarriesTheProducersFlags) {
  AnatomicalReadout r = anatomical_readout(Rotation::identity());
  r.calibrated = true;
  r.thorax_source = ThoraxSource::thorax_sensor;
  SampleInfo info;
  info.source = "bno055";
  info.source_description = "BNO055 on /dev/ttyUSB0";
  info.stale = true;
  info.age_s = 0.25;
  info.sensor_calibration = 2;
  const Json s = sample_json(3.0, r, info);
  EXPECT_EQ(s["stale"], true);
  EXPECT_EQ(s["calibrated"], true);
  EXPECT_EQ(s["thorax_source"], "thorax_sensor");
  EXPECT_EQ(s["source"], "bno055");
  EXPECT_EQ(s["source_description"], "BNO055 on /dev/ttyUSB0");
  EXPECT_EQ(s["age_s"], 0.25);
  EXPECT_EQ(s["sensor_calibration"], 2);
}

TEST(SampleJson, NonFiniteTimeIsWrittenAsNull) {
  const Json s = sample_json(std::numeric_limits<double>::quiet_NaN(),
                             anatomical_readout(Rotation::identity()), {});
  const Json back = Json::parse(s.dump());
  EXPECT_TRUE(back["t_s"].is_null());
}

// What a sensor source adds: the sensors' orientations (w first,
// canonical), the raw sample, the truth with its ISB angles and error, and
// the recorded angles, all in degrees where they are angles.
TEST(SampleJson, TheSensorsRawTruthAndRecordedAnglesWhenTheProducerHasThem) {
  const Rotation flexed = about(Eigen::Vector3d::UnitZ(), 90.0);
  SampleInfo info;
  info.q_world_imu = about(Eigen::Vector3d::UnitX(), -120.0);        // canonical: w = cos 60 > 0
  info.q_world_thorax_imu = about(Eigen::Vector3d::UnitY(), 200.0);  // -160 about Y
  RawImuSample raw;
  raw.accel_mps2 = Eigen::Vector3d(0.0, 9.81, 0.5);
  raw.gyro_rad_s = Eigen::Vector3d(0.1, -0.2, 0.3);
  info.raw = raw;
  info.truth_q_thorax_humerus = about(Eigen::Vector3d::UnitZ(), 92.0);
  readout_io::RecordedAngles rec;
  rec.plane_rad = kPi / 2;
  rec.elevation_rad = kPi / 4;
  rec.axial_rad = -kPi / 6;
  rec.swing_rad = kPi / 3;
  rec.spin_rad = kPi;
  info.recorded = rec;
  const Json s = sample_json(2.0, anatomical_readout(flexed), info);
  const Json& q = s["q_world_imu"];
  EXPECT_NEAR(q[0].get<double>(), 0.5, kTol);
  EXPECT_NEAR(q[1].get<double>(), -std::sqrt(0.75), kTol);
  const Json& t = s["q_world_thorax_imu"];
  EXPECT_NEAR(t[0].get<double>(), std::cos(80.0 * kPi / 180.0), kTol);
  EXPECT_NEAR(t[2].get<double>(), -std::sin(80.0 * kPi / 180.0), kTol);
  expect_vec(s["raw"]["accel_mps2"], 0.0, 9.81, 0.5, "accel");
  expect_vec(s["raw"]["gyro_rad_s"], 0.1, -0.2, 0.3, "gyro");
  EXPECT_TRUE(s["raw"]["mag_uT"].is_null());
  EXPECT_NEAR(s["truth"]["error_deg"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(s["truth"]["isb"]["plane_deg"].get<double>(), 90.0, 1e-7);
  EXPECT_NEAR(s["truth"]["isb"]["elevation_deg"].get<double>(), 92.0, 1e-7);
  EXPECT_EQ(s["truth"]["q_thorax_humerus"].size(), 4U);
  EXPECT_NEAR(s["recorded"]["plane_deg"].get<double>(), 90.0, 1e-12);
  EXPECT_NEAR(s["recorded"]["elevation_deg"].get<double>(), 45.0, 1e-12);
  EXPECT_NEAR(s["recorded"]["axial_deg"].get<double>(), -30.0, 1e-12);
  EXPECT_NEAR(s["recorded"]["swing_deg"].get<double>(), 60.0, 1e-12);
  EXPECT_NEAR(s["recorded"]["spin_deg"].get<double>(), 180.0, 1e-12);
}

}  // namespace
}  // namespace swingspin::json
