// The calibration procedure (swingspin/rig/calibration.hpp) in process: on
// the simulated rig with a deliberately mis-mounted sensor (the model
// performs the pose and the flexion itself), the mounting found against the
// injected one; the saved file loads back and calibrates the readout; the
// person's path (restart on movement, never still, too small a flexion)
// through recorded samples; what the observer is told; a stop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/rig/calibration.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/replay_source.hpp"
#include "swingspin/rig/sample_loop.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

/// What the procedure told its observer.
struct EventLog final : CalibrationObserver {
  std::vector<CalibrationStep> started;
  std::vector<CalibrationStep> finished;
  bool rig_performs = false;
  std::vector<int> countdowns;
  double max_held_fraction = 0.0;
  std::vector<double> moved_rad;
  double limit_rad = 0.0;
  std::size_t spread_restarts = 0;
  std::size_t held_still_count = 0;
  double peak_flexion_rad = 0.0;
  std::size_t movements_done = 0;
  /// Asks to stop once this many events have come (0: never).
  std::size_t stop_after = 0;
  std::size_t events = 0;

  void step_started(CalibrationStep step, const CalibrationProcedure& /*p*/,
                    bool performs) override {
    ++events;
    started.push_back(step);
    rig_performs = performs;
  }
  void countdown(int seconds_left) override {
    ++events;
    countdowns.push_back(seconds_left);
  }
  void holding(double held_s, double static_s) override {
    ++events;
    max_held_fraction = std::max(max_held_fraction, held_s / static_s);
  }
  void sensor_moved(double moved, double limit) override {
    ++events;
    moved_rad.push_back(moved);
    limit_rad = limit;
  }
  void spread_too_large(const std::string& /*why*/) override {
    ++events;
    ++spread_restarts;
  }
  void held_still(std::size_t /*samples*/, double /*held_s*/) override {
    ++events;
    ++held_still_count;
  }
  void flexing(double /*now_rad*/, double peak_rad, bool /*raised*/) override {
    ++events;
    peak_flexion_rad = std::max(peak_flexion_rad, peak_rad);
  }
  void movement_done(std::size_t /*samples*/, double /*peak_rad*/) override {
    ++events;
    ++movements_done;
  }
  void step_finished(CalibrationStep step) override {
    ++events;
    finished.push_back(step);
  }
  [[nodiscard]] bool stop_requested() override { return stop_after > 0 && events >= stop_after; }
};

CalibrationProcedure quick(bool functional) {
  CalibrationProcedure p;
  p.static_s = 2.0;
  p.countdown_s = 0.0;
  p.timeout_s = 30.0;
  p.functional = functional;
  return p;
}

struct RigRun {
  Result<CalibrationOutcome> outcome = Error{ErrorCode::parse, "not run"};
  EventLog log;
  Rotation truth = Rotation::identity();
};

void calibrate_on_rig(SimSourceOptions o, bool functional, RigRun& run) {
  const RigDescription rig = gimbal();
  o.pace = 0.0;
  o.motion = "still";
  auto source = open_simulated_source(rig, o);
  if (!source) {
    ADD_FAILURE() << source.error().message;
    return;
  }
  run.truth = *(*source)->true_q_humerus_imu();
  CalibrationProcedure p = quick(functional);
  p.core.q_humerus_imu_nominal = rig.q_humerus_imu;
  run.outcome = run_calibration(**source, p, run.log);
}

// The sensor strapped 15 deg off about an oblique axis (which turns it
// about the arm's long axis too): the static pose and the flexion together
// recover the mounting, on hobby servos with their 5 us deadband.
TEST(CalibrateOnTheRig, RecoversAnInjectedMisMountingWithTheFunctionalMovement) {
  SimSourceOptions o;
  o.mount_error_deg = 15.0;
  RigRun run;
  calibrate_on_rig(o, true, run);
  ASSERT_TRUE(run.outcome.has_value()) << run.outcome.error().message;
  const SegmentCalibration& cal = run.outcome->calibration;
  EXPECT_EQ(cal.heading_source, HeadingSource::flexion_axis);
  ASSERT_TRUE(cal.quality.flexion.has_value());
  EXPECT_NEAR(cal.quality.flexion->range_rad, 90 * kDeg, 2 * kDeg);
  const double error = cal.mounting.q_humerus_imu.angular_distance_rad(run.truth);
  figure("calibrate.sim_functional.mounting_error_deg", error / kDeg, "deg");
  EXPECT_LT(error, 1.0 * kDeg);
  ASSERT_TRUE(run.outcome->true_mounting_error_rad.has_value());
  EXPECT_DOUBLE_EQ(*run.outcome->true_mounting_error_rad, error);
  EXPECT_EQ(run.outcome->static_restarts, 0U);
  // What the person (here the rig) was told: the reference pose, then the
  // flexion, each step closed; the still window held to its full length.
  EXPECT_EQ(run.log.started, (std::vector<CalibrationStep>{CalibrationStep::reference_pose,
                                                           CalibrationStep::flexion}));
  EXPECT_EQ(run.log.finished, run.log.started);
  EXPECT_TRUE(run.log.rig_performs);
  EXPECT_GE(run.log.max_held_fraction, 1.0);
  EXPECT_EQ(run.log.held_still_count, 1U);
  EXPECT_EQ(run.log.movements_done, 1U);
  EXPECT_GT(run.log.peak_flexion_rad, 85 * kDeg);

  // Saved, loaded back, and used: the readout then matches the rig.
  const std::string path = ::testing::TempDir() + "swingspin_calibrate_app.toml";
  ASSERT_TRUE(readout_io::save_calibration(path, cal, "2025-01-01T00:00:00Z").ok());
  auto loaded = readout_io::load_calibration(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_LT(
      loaded->calibration.mounting.q_humerus_imu.angular_distance_rad(cal.mounting.q_humerus_imu),
      1e-12);
  std::remove(path.c_str());

  const RigDescription rig = gimbal();
  SimSourceOptions live = o;
  live.pace = 0.0;
  live.motion = "codman";
  auto source = open_simulated_source(rig, live);
  ASSERT_TRUE(source.has_value());
  ReadoutPipeline pipeline(nominal_mounting(rig, (*source)->up_world(), false));
  pipeline.set_calibration(loaded->calibration);
  LoopOptions loop;
  loop.duration_s = 13.0;
  auto result = run_sample_loop(**source, pipeline, loop, {});
  ASSERT_TRUE(result.has_value());
  EXPECT_GT(result->truth_samples, 1250U);
  figure("readout.sim_calibrated.rms_deg", result->truth_rms_rad / kDeg, "deg");
  figure("readout.sim_calibrated.max_deg", result->truth_max_rad / kDeg, "deg");
  EXPECT_LT(result->truth_max_rad, 1.5 * kDeg);
}

// A turn about the long axis is what the arm hanging cannot show: without
// the movement the calibration keeps it (it shows as a turned plane).
TEST(CalibrateOnTheRig, TheStaticPoseAloneCannotSeeATurnAboutTheLongAxis) {
  SimSourceOptions o;
  o.mount_error_deg = 10.0;
  o.mount_error_axis = Eigen::Vector3d::UnitY();
  RigRun still;
  calibrate_on_rig(o, false, still);
  ASSERT_TRUE(still.outcome.has_value()) << still.outcome.error().message;
  EXPECT_EQ(still.outcome->calibration.heading_source, HeadingSource::humerus_nominal_mounting);
  EXPECT_NEAR(*still.outcome->true_mounting_error_rad, 10 * kDeg, 0.5 * kDeg);
  RigRun moved;
  calibrate_on_rig(o, true, moved);
  ASSERT_TRUE(moved.outcome.has_value()) << moved.outcome.error().message;
  EXPECT_LT(*moved.outcome->true_mounting_error_rad, 1.0 * kDeg);
}

TEST(CalibrateOnTheRig, TwoSensorsRecoverBothMountings) {
  SimSourceOptions o;
  o.two_sensors = true;
  o.mount_error_deg = 20.0;
  RigRun run;
  calibrate_on_rig(o, true, run);
  ASSERT_TRUE(run.outcome.has_value()) << run.outcome.error().message;
  const SegmentCalibration& cal = run.outcome->calibration;
  ASSERT_TRUE(cal.mounting.q_thorax_thorax_imu.has_value());
  EXPECT_LT(cal.mounting.q_thorax_thorax_imu->angular_distance_rad(Rotation::identity()),
            0.5 * kDeg);
  EXPECT_LT(*run.outcome->true_mounting_error_rad, 1.0 * kDeg);
}

TEST(CalibrateOnTheRig, TypicalSensorErrorsThroughTheAhrsStayWithinTwoDegrees) {
  SimSourceOptions o;
  o.raw = true;
  o.typical_errors = true;
  o.mount_error_deg = 10.0;
  const RigDescription rig = gimbal();
  o.pace = 0.0;
  o.motion = "still";
  auto source = open_simulated_source(rig, o);
  ASSERT_TRUE(source.has_value());
  // The AHRS converges first (3 s start-up).
  std::vector<SourceSample> batch;
  while ((*source)->status().now_s < 5.0) {
    ASSERT_TRUE((*source)->poll(batch).ok());
  }
  CalibrationProcedure p = quick(true);
  EventLog log;
  auto outcome = run_calibration(**source, p, log);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().message;
  figure("calibrate.sim_raw_typical.mounting_error_deg", *outcome->true_mounting_error_rad / kDeg,
         "deg");
  EXPECT_LT(*outcome->true_mounting_error_rad, 2.0 * kDeg);
}

// --- a person: the same procedure on recorded samples --------------------------------

/// A row of the humerus sensor alone (built in place: a copied
/// RecordingRow's empty optionals upset GCC's maybe-uninitialized).
void add_row(readout_io::Recording& rec, double t_s, const Rotation& q) {
  readout_io::RecordingRow& r = rec.rows.emplace_back();
  r.t_s = t_s;
  r.q_world_imu = q;
}

Rotation about(const Eigen::Vector3d& axis, double angle_deg) {
  return Rotation::from_axis_angle(axis, angle_deg * kDeg).value();
}

std::unique_ptr<SampleSource> replay(readout_io::Recording rec) {
  auto s = open_replay_source(std::move(rec), 0.0, "person");
  EXPECT_TRUE(s.has_value());
  return s ? std::move(s).value() : nullptr;
}

// The person fidgets 1 s into the window (a 12 deg turn in 3 deg steps,
// against the 4 deg limit), then keeps still: the window starts again,
// saying so, and the calibration uses only the still part.
TEST(CalibrateAPerson, TheWindowStartsAgainWhenTheArmMoves) {
  const Rotation mount = about(Eigen::Vector3d(1, 0, 1), 12.0);
  readout_io::Recording rec;
  double t = 0.0;
  for (; t < 1.0; t += 0.01) {
    add_row(rec, t, mount);
  }
  for (int i = 1; i < 4; ++i, t += 0.01) {
    add_row(rec, t, about(Eigen::Vector3d::UnitZ(), 3.0 * i) * mount);
  }
  for (; t < 5.0; t += 0.01) {
    add_row(rec, t, about(Eigen::Vector3d::UnitZ(), 12.0) * mount);
  }
  auto source = replay(std::move(rec));
  ASSERT_TRUE(source);
  EventLog log;
  auto outcome = run_calibration(*source, quick(false), log);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().message;
  EXPECT_GE(outcome->static_restarts, 1U);
  // Each restart was told, with the turn past the 4 deg limit.
  EXPECT_EQ(log.moved_rad.size() + log.spread_restarts, outcome->static_restarts);
  ASSERT_FALSE(log.moved_rad.empty());
  for (const double moved : log.moved_rad) {
    EXPECT_GT(moved, log.limit_rad);
  }
  EXPECT_NEAR(log.limit_rad, 4 * kDeg, 1e-12);
  EXPECT_FALSE(log.rig_performs);
  EXPECT_GT(outcome->calibration.t_start_s, 1.0);
  // What the still part says: the sensor as it was held after the turn.
  EXPECT_LT(outcome->calibration.q_world_imu_static.angular_distance_rad(
                about(Eigen::Vector3d::UnitZ(), 12.0) * mount),
            1e-9);
  EXPECT_NEAR(outcome->calibration.quality.static_duration_s, 2.0, 0.011);
  EXPECT_FALSE(outcome->true_mounting_error_rad.has_value());
}

TEST(CalibrateAPerson, AnArmNeverStillGivesUpSayingWhy) {
  readout_io::Recording rec;
  for (int i = 0; i < 4000; ++i) {
    const double t = 0.01 * i;
    add_row(rec, t, about(Eigen::Vector3d::UnitY(), 10.0 * std::sin(3.0 * t)));
  }
  auto source = replay(std::move(rec));
  ASSERT_TRUE(source);
  CalibrationProcedure p = quick(false);
  p.timeout_s = 10.0;
  EventLog log;
  auto outcome = run_calibration(*source, p, log);
  ASSERT_FALSE(outcome.has_value());
  EXPECT_EQ(outcome.error().code, ErrorCode::out_of_range);
  EXPECT_NE(outcome.error().message.find("not held still"), std::string::npos)
      << outcome.error().message;
}

// Still for 3 s, then only 20 deg of flexion and back: not enough to find
// the axis.
TEST(CalibrateAPerson, TooSmallAFlexionIsRefusedWithTheAngleReached) {
  readout_io::Recording rec;
  double t = 0.0;
  for (; t < 3.0; t += 0.01) {
    add_row(rec, t, Rotation::identity());
  }
  for (int i = 0; i < 3000; ++i, t += 0.01) {
    add_row(rec, t, about(Eigen::Vector3d::UnitZ(), 20.0 * std::sin(0.01 * i)));
  }
  auto source = replay(std::move(rec));
  ASSERT_TRUE(source);
  CalibrationProcedure p = quick(true);
  p.timeout_s = 8.0;
  EventLog log;
  auto outcome = run_calibration(*source, p, log);
  ASSERT_FALSE(outcome.has_value());
  EXPECT_NE(outcome.error().message.find("raised only 20"), std::string::npos)
      << outcome.error().message;
}

TEST(CalibrateAPerson, ARecordingThatEndsTooSoonIsAnError) {
  readout_io::Recording rec;
  for (int i = 0; i < 50; ++i) {
    add_row(rec, 0.01 * i, Rotation::identity());
  }
  auto source = replay(std::move(rec));
  ASSERT_TRUE(source);
  EventLog log;
  auto outcome = run_calibration(*source, quick(false), log);
  ASSERT_FALSE(outcome.has_value());
  EXPECT_NE(outcome.error().message.find("ended"), std::string::npos);
}

// Ctrl-C in the middle: the procedure stops with the interrupted error,
// the step it was in closed.
TEST(CalibrateControl, AStopEndsTheProcedureAsInterrupted) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("still");
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  EventLog log;
  log.stop_after = 3;
  auto outcome = run_calibration(*source, quick(true), log);
  ASSERT_FALSE(outcome.has_value());
  EXPECT_EQ(outcome.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(outcome.error().message, kCalibrationInterrupted);
  EXPECT_EQ(log.started, std::vector<CalibrationStep>{CalibrationStep::reference_pose});
  EXPECT_EQ(log.finished, log.started);
}

// A countdown before each step: the whole seconds left, each once, down
// to 1 (the first is 2 unless the machine stalled for a second).
TEST(CalibrateControl, TheCountdownCountsTheWholeSecondsDown) {
  readout_io::Recording rec;
  for (int i = 0; i < 2000; ++i) {
    readout_io::RecordingRow& r = rec.rows.emplace_back();
    r.t_s = 0.01 * i;
    r.q_world_imu = Rotation::identity();
  }
  auto source = open_replay_source(std::move(rec), 1.0, "still person");
  ASSERT_TRUE(source.has_value());
  CalibrationProcedure p = quick(false);
  p.countdown_s = 2.0;
  p.static_s = 0.5;
  EventLog log;
  auto outcome = run_calibration(**source, p, log);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().message;
  ASSERT_FALSE(log.countdowns.empty());
  EXPECT_LE(log.countdowns.front(), 2);
  EXPECT_EQ(log.countdowns.back(), 1);
  for (std::size_t i = 1; i < log.countdowns.size(); ++i) {
    EXPECT_EQ(log.countdowns[i], log.countdowns[i - 1] - 1);
  }
}

}  // namespace
}  // namespace swingspin::rig
