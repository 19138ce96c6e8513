// The readout of a sample source (swingspin/rig/readout.hpp): the sample in
// the JSON every consumer reads, the pipeline set up from a calibration
// file or a recording's header, and what a person is warned about.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rig_test_support.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/simulated_source.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

// The schema of docs/JSON.md, checked on a hand-made pose: 90 deg of
// forward flexion, q = Rz(90) = [cos 45, 0, 0, sin 45] (w first).
TEST(ReadoutSample, SampleJsonCarriesTheDocumentedSchemaWithWFirst) {
  const Rotation flexion = Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), kPi / 2).value();
  SourceSample s;
  s.t_s = 1.25;
  s.q_world_imu = flexion;
  s.sensor_calibration = 3;
  s.truth_q_thorax_humerus = flexion;
  ReadoutPipeline pipeline;
  const AnatomicalReadout r = pipeline.update({s.t_s, s.q_world_imu, std::nullopt});
  SourceStatus st;
  st.now_s = 1.26;
  const nlohmann::json j = nlohmann::json::parse(
      sample_json(s, r, st, SourceKind::simulated, "simulated rig (test)").dump());
  EXPECT_DOUBLE_EQ(j.at("t_s").get<double>(), 1.25);
  EXPECT_EQ(j.at("schema"), 2);
  EXPECT_EQ(j.at("source"), "simulated");
  EXPECT_EQ(j.at("source_description"), "simulated rig (test)");
  EXPECT_FALSE(j.at("calibrated").get<bool>());
  EXPECT_EQ(j.at("sensor_calibration"), 3);
  EXPECT_FALSE(j.at("stale").get<bool>());
  EXPECT_NEAR(j.at("age_s").get<double>(), 0.01, 1e-12);
  const double c45 = std::sqrt(0.5);
  const std::vector<double> q = j.at("q_thorax_humerus").get<std::vector<double>>();
  ASSERT_EQ(q.size(), 4U);
  EXPECT_NEAR(q[0], c45, 1e-12);
  EXPECT_NEAR(q[1], 0.0, 1e-12);
  EXPECT_NEAR(q[2], 0.0, 1e-12);
  EXPECT_NEAR(q[3], c45, 1e-12);
  EXPECT_EQ(j.at("q_world_imu").size(), 4U);
  EXPECT_FALSE(j.contains("q_world_thorax_imu"));
  EXPECT_NEAR(j.at("isb").at("plane_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("isb").at("elevation_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("isb").at("axial_deg").get<double>(), -90.0, 1e-9);
  EXPECT_EQ(j.at("isb").at("singularity"), "none");
  EXPECT_NEAR(j.at("swing_spin").at("swing_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("swing_spin").at("spin_deg").get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(j.at("swing_spin").at("spin_defined").get<bool>());
  EXPECT_EQ(j.at("swing_spin").at("swing_axis_thorax").size(), 3U);
  EXPECT_NEAR(j.at("globe").at("plane_deg").get<double>(), 90.0, 1e-9);
  EXPECT_NEAR(j.at("helical").at("angle_deg").get<double>(), 90.0, 1e-9);
  // The humerus's long axis (Y) now points backwards: Rz(90) Y = -X.
  const std::vector<double> y = j.at("humerus_axes_thorax").at("y").get<std::vector<double>>();
  EXPECT_NEAR(y[0], -1.0, 1e-12);
  EXPECT_EQ(j.at("thorax_source"), "calibration");
  EXPECT_NEAR(j.at("truth").at("error_deg").get<double>(), 0.0, 1e-9);
  EXPECT_FALSE(j.contains("raw"));
  EXPECT_FALSE(j.contains("recorded"));
}

TEST(ReadoutSample, AtTheSideTheJsonSaysWhatIsDefinedAndTheGlobeHasNoPlane) {
  const Rotation turned = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -kPi / 2).value();
  ReadoutPipeline pipeline;
  const AnatomicalReadout r = pipeline.update({0.0, turned, std::nullopt});
  SourceSample s;
  s.q_world_imu = turned;
  const nlohmann::json j = sample_json(s, r, {}, SourceKind::replay, "a recording");
  EXPECT_EQ(j.at("isb").at("singularity"), "arm_at_side");
  EXPECT_NEAR(j.at("isb").at("defined_deg").get<double>(), -90.0, 1e-9);
  EXPECT_TRUE(j.at("globe").at("plane_deg").is_null());
  EXPECT_TRUE(j.at("swing_spin").at("swing_axis_thorax").is_null());
}
// A source that names its up and its sensors, for the setup's checks.
class StubSource final : public SampleSource {
 public:
  StubSource(Eigen::Vector3d up, bool thorax) : up_(std::move(up)), thorax_(thorax) {}
  Status poll(std::vector<SourceSample>& /*out*/) override { return {}; }
  [[nodiscard]] SourceStatus status() const override { return {}; }
  [[nodiscard]] const std::string& description() const noexcept override { return name_; }
  [[nodiscard]] SourceKind kind() const noexcept override { return SourceKind::bno055; }
  [[nodiscard]] double nominal_rate_hz() const noexcept override { return 100.0; }
  [[nodiscard]] bool paced() const noexcept override { return true; }
  [[nodiscard]] Eigen::Vector3d up_world() const noexcept override { return up_; }
  [[nodiscard]] bool has_thorax_sensor() const noexcept override { return thorax_; }

 private:
  Eigen::Vector3d up_;
  bool thorax_;
  std::string name_ = "stub";
};

// Uncalibrated: the rig's nominal mounting in the source's world (Z up
// here: the thorax's Y carried onto Z by a quarter turn about X), said so.
TEST(ReadoutSetup, UncalibratedItIsTheRigsNominalMountingInTheSourcesWorld) {
  const RigDescription rig = gimbal();
  const StubSource z_up(Eigen::Vector3d::UnitZ(), false);
  const ReadoutSetup setup = readout_setup(rig, z_up, std::nullopt, "");
  EXPECT_FALSE(setup.pipeline.calibrated());
  EXPECT_TRUE(setup.warnings.empty());
  EXPECT_NE(setup.calibration_text.find("UNCALIBRATED"), std::string::npos);
  EXPECT_NE(setup.calibration_text.find(rig.name), std::string::npos);
  const SensorMounting& m = setup.pipeline.mounting();
  EXPECT_TRUE(m.q_humerus_imu.is_near(rig.q_humerus_imu, 0.0));
  EXPECT_TRUE(
      (m.q_world_thorax * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_NEAR(m.q_world_thorax.angle_rad(), kPi / 2, 1e-12);
  EXPECT_FALSE(m.q_thorax_thorax_imu.has_value());
}

// A calibration made in a Y-up world for two sensors, used on a Z-up
// sensor alone: the readout is calibrated, with both mismatches named.
TEST(ReadoutSetup, ACalibrationFromAnotherWorldOrForTwoSensorsIsUsedWithWarnings) {
  const RigDescription rig = gimbal();
  readout_io::CalibrationFile file;
  file.created_utc = "2025-01-01T00:00:00Z";
  file.calibration.up_world = Eigen::Vector3d::UnitY();
  file.calibration.mounting.q_humerus_imu =
      Rotation::from_axis_angle(Eigen::Vector3d::UnitX(), 0.2).value();
  file.calibration.mounting.q_thorax_thorax_imu = Rotation::identity();
  const StubSource z_up(Eigen::Vector3d::UnitZ(), false);
  const ReadoutSetup setup = readout_setup(rig, z_up, file, "cal.toml");
  EXPECT_TRUE(setup.pipeline.calibrated());
  EXPECT_TRUE(setup.pipeline.mounting().q_humerus_imu.is_near(
      file.calibration.mounting.q_humerus_imu, 1e-15));
  EXPECT_NE(setup.calibration_text.find("calibrated from cal.toml (2025-01-01T00:00:00Z"),
            std::string::npos)
      << setup.calibration_text;
  ASSERT_EQ(setup.warnings.size(), 2U);
  EXPECT_NE(setup.warnings[0].find("up along [0, 1, 0]"), std::string::npos) << setup.warnings[0];
  EXPECT_NE(setup.warnings[0].find("[0, 0, 1]"), std::string::npos) << setup.warnings[0];
  EXPECT_NE(setup.warnings[1].find("two sensors"), std::string::npos) << setup.warnings[1];
  // The same file on a Y-up source with a sternum sensor: nothing to say.
  const StubSource y_up(Eigen::Vector3d::UnitY(), true);
  EXPECT_TRUE(readout_setup(rig, y_up, file, "cal.toml").warnings.empty());
}

// A recording's header decides: its mounting as calibrated, as nominal, or
// (none in the header) the fallback rig's in a Y-up world.
TEST(ReadoutSetup, AReplayRunsAsTheRecordingsReadoutRan) {
  readout_io::RecordingHeader header;
  SensorMounting m;
  m.q_humerus_imu = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), 0.3).value();
  header.mounting = m;
  header.calibration = "cal.toml";
  EXPECT_FALSE(replay_needs_rig(header));
  const ReadoutSetup calibrated = replay_setup(header, false, nullptr);
  EXPECT_TRUE(calibrated.pipeline.calibrated());
  EXPECT_TRUE(calibrated.pipeline.mounting().q_humerus_imu.is_near(m.q_humerus_imu, 0.0));
  EXPECT_NE(calibrated.calibration_text.find("calibrated from cal.toml (as recorded)"),
            std::string::npos);
  header.calibration.clear();
  const ReadoutSetup nominal = replay_setup(header, false, nullptr);
  EXPECT_FALSE(nominal.pipeline.calibrated());
  EXPECT_TRUE(nominal.pipeline.mounting().q_humerus_imu.is_near(m.q_humerus_imu, 0.0));
  header.mounting.reset();
  EXPECT_TRUE(replay_needs_rig(header));
  const RigDescription rig = gimbal();
  const ReadoutSetup fallback = replay_setup(header, true, &rig);
  EXPECT_FALSE(fallback.pipeline.calibrated());
  EXPECT_TRUE(fallback.pipeline.mounting().q_humerus_imu.is_near(rig.q_humerus_imu, 0.0));
  EXPECT_TRUE(fallback.pipeline.mounting().q_world_thorax.is_near(Rotation::identity(), 0.0));
  EXPECT_TRUE(fallback.pipeline.mounting().q_thorax_thorax_imu.has_value());
  EXPECT_NE(fallback.calibration_text.find("world Y up"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::rig
