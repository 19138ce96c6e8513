// The sample loop (swingspin/rig/sample_loop.hpp) with sinks written here:
// every sample reaches every sink in order, the loop ends with the source,
// at the duration, on a stop or when a sink gives up; the truth and the
// recorded-angle figures against sums done here; the rate meter; the
// recording sink.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rig_test_support.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/replay_source.hpp"
#include "swingspin/rig/sample_loop.hpp"

namespace swingspin::rig {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace): the tests' helpers

/// Keeps what it is given.
class Keeper final : public SampleSink {
 public:
  Status on_sample(const SourceSample& s, const AnatomicalReadout& r,
                   const SourceStatus& /*status*/) override {
    if (fail_at && samples.size() == *fail_at) {
      return Error{ErrorCode::io, "keeper: full"};
    }
    samples.push_back(s);
    readouts.push_back(r);
    return {};
  }
  bool on_iteration(const LoopIteration& it) override {
    iterations.push_back(it);
    return !give_up_after || iterations.size() < *give_up_after;
  }
  std::vector<SourceSample> samples;
  std::vector<AnatomicalReadout> readouts;
  std::vector<LoopIteration> iterations;
  std::optional<std::size_t> fail_at;
  std::optional<std::size_t> give_up_after;
};

Rotation about_z(double angle_deg) {
  return Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), angle_deg * kDeg).value();
}

/// `n` rows 10 ms apart, the arm swinging forwards 1 deg a row.
readout_io::Recording swinging(int n) {
  readout_io::Recording rec;
  for (int i = 0; i < n; ++i) {
    readout_io::RecordingRow& r = rec.rows.emplace_back();
    r.t_s = 5.0 + 0.01 * i;
    r.q_world_imu = about_z(i);
  }
  return rec;
}

TEST(SampleLoop, EverySampleReachesEverySinkInOrderAndTheLoopEndsWithTheSource) {
  auto source = open_replay_source(swinging(120), 0.0, "rows");
  ASSERT_TRUE(source.has_value());
  ReadoutPipeline pipeline;
  Keeper a;
  Keeper b;
  SampleSink* sinks[] = {&a, &b};
  auto result = run_sample_loop(**source, pipeline, {}, sinks);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  EXPECT_FALSE(result->interrupted);
  EXPECT_EQ(result->samples, 120U);
  EXPECT_NEAR(result->source_s, 1.19, 1e-12);
  ASSERT_EQ(a.samples.size(), 120U);
  ASSERT_EQ(b.samples.size(), 120U);
  for (std::size_t i = 0; i < 120; ++i) {
    EXPECT_EQ(a.samples[i].t_s, 5.0 + 0.01 * static_cast<double>(i));
    EXPECT_EQ(b.samples[i].t_s, a.samples[i].t_s);
    // The pipeline's readout of the row: the swing forwards, in degrees.
    EXPECT_NEAR(a.readouts[i].swing_spin.swing_rad, static_cast<double>(i) * kDeg, 1e-9);
  }
  ASSERT_FALSE(a.iterations.empty());
  EXPECT_TRUE(a.iterations.back().last);
  EXPECT_TRUE(a.iterations.back().status.finished);
  EXPECT_EQ(a.iterations.back().samples, 120U);
  for (std::size_t i = 0; i + 1 < a.iterations.size(); ++i) {
    EXPECT_FALSE(a.iterations[i].last);
  }
  // Over its last second the replay gave 100 samples (rows 20..119; the
  // one at the second's edge counts or not by rounding).
  ASSERT_TRUE(a.iterations.back().rate_hz.has_value());
  EXPECT_NEAR(*a.iterations.back().rate_hz, 100.0, 1.0);
}

// The duration is of source time: no sample past start + duration reaches
// a sink, and the last iteration says it is the last.
TEST(SampleLoop, TheDurationIsCountedInSourceTime) {
  const RigDescription rig = gimbal();
  auto source = simulated(rig, unpaced("still"));
  ASSERT_TRUE(source);
  const double start = source->status().now_s;
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  Keeper k;
  SampleSink* sinks[] = {&k};
  LoopOptions o;
  o.duration_s = 1.5;
  auto result = run_sample_loop(*source, pipeline, o, sinks);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  ASSERT_FALSE(k.samples.empty());
  for (const SourceSample& s : k.samples) {
    EXPECT_LE(s.t_s, start + 1.5);
  }
  EXPECT_GT(k.samples.back().t_s, start + 1.45);  // 100 Hz: the last within 10 ms
  EXPECT_TRUE(k.iterations.back().last);
  EXPECT_GE(k.iterations.back().status.now_s - start, 1.5);
  EXPECT_FALSE(result->interrupted);
}

// The truth figures are the rms and the largest angle between readout and
// truth over the samples: here the sensor is mis-mounted by exactly 7 deg.
TEST(SampleLoop, TheTruthFiguresAreTheRmsAndTheLargestErrorOverTheSamples) {
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("flexion");
  o.mount_error_deg = 7.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  Keeper k;
  SampleSink* sinks[] = {&k};
  LoopOptions lo;
  lo.duration_s = 2.0;
  auto result = run_sample_loop(*source, pipeline, lo, sinks);
  ASSERT_TRUE(result.has_value());
  double sum_sq = 0.0;
  double max = 0.0;
  for (std::size_t i = 0; i < k.samples.size(); ++i) {
    const double e =
        k.readouts[i].q_thorax_humerus.angular_distance_rad(*k.samples[i].truth_q_thorax_humerus);
    sum_sq += e * e;
    max = std::max(max, e);
  }
  EXPECT_EQ(result->truth_samples, k.samples.size());
  EXPECT_DOUBLE_EQ(result->truth_max_rad, max);
  EXPECT_NEAR(result->truth_rms_rad, std::sqrt(sum_sq / static_cast<double>(k.samples.size())),
              1e-15);
  EXPECT_NEAR(result->truth_max_rad, 7.0 * kDeg, 1e-9);
}

// A replay's recorded angles against the recomputed ones: the largest
// difference, here one row's plane recorded 0.25 deg off.
TEST(SampleLoop, TheRecordedAnglesAreComparedWithTheRecomputedOnes) {
  readout_io::Recording rec = swinging(50);
  ReadoutPipeline reference;
  for (readout_io::RecordingRow& r : rec.rows) {
    r.angles = displayed_angles(reference.update({r.t_s, r.q_world_imu, std::nullopt}));
  }
  rec.rows[30].angles->plane_rad += 0.25 * kDeg;
  auto source = open_replay_source(std::move(rec), 0.0, "rows");
  ASSERT_TRUE(source.has_value());
  ReadoutPipeline pipeline;
  auto result = run_sample_loop(**source, pipeline, {}, {});
  ASSERT_TRUE(result.has_value());
  ASSERT_TRUE(result->recorded_max_diff_rad.has_value());
  EXPECT_NEAR(*result->recorded_max_diff_rad, 0.25 * kDeg, 1e-12);
}

TEST(SampleLoop, AStopRequestEndsTheLoopAsInterrupted) {
  const RigDescription rig = gimbal();
  auto source = simulated(rig, unpaced("codman"));
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  Keeper k;
  SampleSink* sinks[] = {&k};
  int asked = 0;
  LoopOptions o;
  o.stop_requested = [&asked] { return ++asked > 4; };
  auto result = run_sample_loop(*source, pipeline, o, sinks);
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE(result->interrupted);
  EXPECT_EQ(k.iterations.size(), 4U);
  EXPECT_EQ(result->samples, k.samples.size());
  EXPECT_GT(result->samples, 0U);
}

TEST(SampleLoop, ASinkThatGivesUpInterruptsAndASinkErrorIsTheLoopsError) {
  auto source = open_replay_source(swinging(500), 0.0, "rows");
  ASSERT_TRUE(source.has_value());
  ReadoutPipeline pipeline;
  Keeper quitter;
  quitter.give_up_after = 2;
  Keeper other;
  SampleSink* sinks[] = {&quitter, &other};
  auto result = run_sample_loop(**source, pipeline, {}, sinks);
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE(result->interrupted);
  EXPECT_EQ(quitter.iterations.size(), 2U);
  EXPECT_EQ(other.iterations.size(), 2U);  // every sink sees the last iteration
  EXPECT_LT(result->samples, 500U);

  auto again = open_replay_source(swinging(500), 0.0, "rows");
  ASSERT_TRUE(again.has_value());
  Keeper full;
  full.fail_at = 7;
  SampleSink* one[] = {&full};
  auto failed = run_sample_loop(**again, pipeline, {}, one);
  ASSERT_FALSE(failed.has_value());
  EXPECT_EQ(failed.error().code, ErrorCode::io);
  EXPECT_EQ(failed.error().message, "keeper: full");
  EXPECT_EQ(full.samples.size(), 7U);
}

// Before two events there is no rate; over the first second the rate is
// that of the span seen; after a second, the count of the last second; it
// falls to 0 when the events stop.
TEST(RateMeter, CountsTheLastSecondAndFallsToZero) {
  // Times in eighths of a second: exact in binary.
  RateMeter m;
  EXPECT_FALSE(m.rate_hz(0.0).has_value());
  m.add(10.0);
  EXPECT_FALSE(m.rate_hz(10.0).has_value());
  m.add(10.125);
  m.add(10.25);
  ASSERT_TRUE(m.rate_hz(10.25).has_value());
  EXPECT_DOUBLE_EQ(*m.rate_hz(10.25), 8.0);  // 2 intervals over 0.25 s
  for (int i = 3; i <= 24; ++i) {
    m.add(10.0 + 0.125 * i);
  }
  EXPECT_DOUBLE_EQ(*m.rate_hz(13.0), 8.0);  // (12, 13]: 12.125 .. 13.0
  EXPECT_DOUBLE_EQ(*m.rate_hz(14.5), 0.0);
}

TEST(RecordingSink, WritesEverySampleWithItsAnglesAsDisplayed) {
  const std::string path = ::testing::TempDir() + "swingspin_recording_sink.csv";
  readout_io::RecordingHeader header;
  header.source = "rows";
  auto writer = readout_io::RecordingWriter::create(path, header);
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  auto source = open_replay_source(swinging(40), 0.0, "rows");
  ASSERT_TRUE(source.has_value());
  ReadoutPipeline pipeline;
  RecordingSink sink(*writer);
  Keeper k;
  SampleSink* sinks[] = {&sink, &k};
  ASSERT_TRUE(run_sample_loop(**source, pipeline, {}, sinks).has_value());
  ASSERT_TRUE(writer->close().ok());
  auto back = readout_io::read_recording(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  ASSERT_EQ(back->rows.size(), 40U);
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_EQ(back->rows[i].t_s, k.samples[i].t_s);
    EXPECT_TRUE(back->rows[i].q_world_imu.is_near(k.samples[i].q_world_imu, 0.0));
    ASSERT_TRUE(back->rows[i].angles.has_value());
    const readout_io::RecordedAngles want = displayed_angles(k.readouts[i]);
    // Written in degrees, read back in radians: equal to rounding.
    EXPECT_NEAR(back->rows[i].angles->swing_rad, want.swing_rad, 1e-15);
    EXPECT_NEAR(back->rows[i].angles->plane_rad, want.plane_rad, 1e-15);
    EXPECT_NEAR(back->rows[i].angles->elevation_rad, want.elevation_rad, 1e-15);
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace swingspin::rig
