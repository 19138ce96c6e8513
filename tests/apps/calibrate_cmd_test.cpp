// `swingspin calibrate`'s printing (calibrate_cmd.hpp): the prompts and the
// progress bars of the rig layer's procedure as a person reads them, on the
// simulated rig and on a fidgeting person's recording; the report of the
// mounting found; the command's exit statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "calibrate_cmd.hpp"
#include "rig/rig_test_support.hpp"
#include "swingspin/rig/calibration.hpp"
#include "swingspin/rig/replay_source.hpp"
#include "swingspin/rig/simulated_source.hpp"

namespace swingspin::app {
namespace {

using namespace rig::test;  // NOLINT(google-build-using-namespace): the tests' helpers

rig::CalibrationProcedure quick(bool functional) {
  rig::CalibrationProcedure p;
  p.static_s = 2.0;
  p.countdown_s = 0.0;
  p.timeout_s = 30.0;
  p.functional = functional;
  return p;
}

/// Runs the procedure on `source` with the printer writing to a temporary
/// file (not a terminal); the transcript.
std::string transcript_of(rig::SampleSource& source, const rig::CalibrationProcedure& p,
                          Result<rig::CalibrationOutcome>& outcome) {
  std::FILE* f = std::tmpfile();
  CalibrationPrinter printer(f, false);
  outcome = rig::run_calibration(source, p, printer);
  std::rewind(f);
  std::string text;
  char buf[4096];
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  std::fclose(f);
  return text;
}

Rotation about(const Eigen::Vector3d& axis, double angle_deg) {
  return Rotation::from_axis_angle(axis, angle_deg * kDeg).value();
}

// The simulated rig performs both steps: the prompts say what a person
// would do, and each still window's bar reaches 100%.
TEST(CalibratePrinter, ThePromptsAndTheBarsOnTheSimulatedRig) {
  const RigDescription rig = gimbal();
  rig::SimSourceOptions o = unpaced("still");
  o.mount_error_deg = 15.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  rig::CalibrationProcedure p = quick(true);
  p.core.q_humerus_imu_nominal = rig.q_humerus_imu;
  Result<rig::CalibrationOutcome> outcome = Error{ErrorCode::parse, "not run"};
  const std::string transcript = transcript_of(*source, p, outcome);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().message << "\n" << transcript;
  EXPECT_NE(transcript.find("arm hang at the side with the palm facing in"), std::string::npos);
  EXPECT_NE(transcript.find("(simulated rig: the model takes the pose itself)"), std::string::npos);
  EXPECT_NE(transcript.find("forward flexion"), std::string::npos);
  EXPECT_NE(transcript.find("100%"), std::string::npos) << transcript;
  EXPECT_NE(transcript.find("held still: "), std::string::npos);
  EXPECT_NE(transcript.find("movement: "), std::string::npos);
  EXPECT_LT(transcript.find("Step 1"), transcript.find("Step 2"));
}

// A person who fidgets: the window starts again, and says why.
TEST(CalibratePrinter, AMovementStartsTheWindowAgainSayingSo) {
  const Rotation mount = about(Eigen::Vector3d(1, 0, 1), 12.0);
  readout_io::Recording rec;
  double t = 0.0;
  auto add = [&rec](double t_s, const Rotation& q) {
    readout_io::RecordingRow& r = rec.rows.emplace_back();
    r.t_s = t_s;
    r.q_world_imu = q;
  };
  for (; t < 1.0; t += 0.01) {
    add(t, mount);
  }
  for (int i = 1; i < 4; ++i, t += 0.01) {
    add(t, about(Eigen::Vector3d::UnitZ(), 3.0 * i) * mount);
  }
  for (; t < 5.0; t += 0.01) {
    add(t, about(Eigen::Vector3d::UnitZ(), 12.0) * mount);
  }
  auto source = rig::open_replay_source(std::move(rec), 0.0, "person");
  ASSERT_TRUE(source.has_value());
  Result<rig::CalibrationOutcome> outcome = Error{ErrorCode::parse, "not run"};
  const std::string transcript = transcript_of(**source, quick(false), outcome);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().message;
  EXPECT_GE(outcome->static_restarts, 1U);
  EXPECT_NE(transcript.find("the window starts again"), std::string::npos) << transcript;
  EXPECT_NE(transcript.find("(the limit is 4.0)"), std::string::npos) << transcript;
  EXPECT_EQ(transcript.find("simulated rig"), std::string::npos);
}

TEST(CalibrateReport, NamesTheMountingTheTurnFromNominalAndTheQuality) {
  rig::CalibrationOutcome o;
  o.calibration.mounting.q_humerus_imu = about(Eigen::Vector3d::UnitX(), 30.0);
  o.calibration.quality.static_samples = 200;
  o.calibration.quality.static_duration_s = 2.0;
  o.true_mounting_error_rad = 0.1 * kDeg;
  const std::string s = describe_calibration(o, Rotation::identity());
  EXPECT_NE(s.find("[0.965926, 0.258819, 0.000000, 0.000000]"), std::string::npos) << s;
  EXPECT_NE(s.find("turned 30.00 deg about [1.000, 0.000, 0.000]"), std::string::npos) << s;
  EXPECT_NE(s.find("200 samples over 2.00 s"), std::string::npos);
  EXPECT_NE(s.find("No functional movement"), std::string::npos);
  EXPECT_NE(s.find("0.100 deg from the true one"), std::string::npos);
}

TEST(CalibrateCommand, ConflictingOptionsExitWithStatusTwoAndBadRigsWithOne) {
  CalibrateOptions o;
  o.source.port = "/dev/ttyUSB0";
  o.source.sim_options_given = true;
  EXPECT_EQ(run_calibrate(o), 2);
  CalibrateOptions bad;
  bad.rig_path = ::testing::TempDir() + "no-such-rig.toml";
  EXPECT_EQ(run_calibrate(bad), 1);
}

}  // namespace
}  // namespace swingspin::app
