// The readout's display loop (readout_loop.hpp) on the simulated rig and on
// recordings: JSON lines, one per sample, to the duration; record and replay
// reproducing the angles to the bit; the replay's pace; a terminal display
// that restores the cursor and refreshes at its rate.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rig/rig_test_support.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/replay_source.hpp"
#include "swingspin/rig/simulated_source.hpp"
#include "swingspin/sim/sim_clock.hpp"

#include "readout_loop.hpp"

namespace swingspin::app {
namespace {

using namespace rig::test;  // NOLINT(google-build-using-namespace): the tests' helpers
using rig::nominal_mounting;
using rig::open_replay_source;
using rig::SimSourceOptions;
using rig::SourceSample;

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "swingspin_readout_app_" + name;
}

std::string slurp(std::FILE* f) {
  std::string text;
  char buf[8192];
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  return text;
}

std::string read_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return {};
  }
  std::string text = slurp(f);
  std::fclose(f);
  return text;
}

struct Recorded {
  std::vector<nlohmann::json> lines;
  DisplayResult result;
};

/// The loop in JSON mode into a temporary file, recording to `path`.
Recorded record_run(const std::string& path, double seconds, bool raw) {
  Recorded out;
  const RigDescription rig = gimbal();
  SimSourceOptions o = unpaced("codman");
  o.raw = raw;
  auto source = simulated(rig, o);
  if (!source) {
    return out;
  }
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  readout_io::RecordingHeader header;
  header.source = source->description();
  header.mounting = pipeline.mounting();
  auto writer = readout_io::RecordingWriter::create(path, header);
  EXPECT_TRUE(writer.has_value()) << writer.error().message;
  LoopConfig config;
  config.json = true;
  config.duration_s = seconds;
  config.recorder = &*writer;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(*source, pipeline, config, f);
  EXPECT_TRUE(result.has_value()) << result.error().message;
  EXPECT_TRUE(writer->close().ok());
  std::rewind(f);
  char buf[8192];
  std::string text;
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  std::fclose(f);
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    out.lines.push_back(nlohmann::json::parse(line));
  }
  out.result = *result;
  return out;
}

TEST(ReadoutLoop, JsonGivesOneParsableObjectPerSampleAndStopsAtTheDuration) {
  const std::string path = temp_path("json.csv");
  const Recorded r = record_run(path, 2.0, false);
  EXPECT_EQ(r.lines.size(), r.result.samples);
  EXPECT_NEAR(static_cast<double>(r.lines.size()), 200.0, 2.0);
  for (const nlohmann::json& j : r.lines) {
    ASSERT_TRUE(j.contains("isb"));
    ASSERT_TRUE(j.contains("truth"));
  }
  EXPECT_LT(r.result.truth_max_rad, 1e-6 * kDeg);
  EXPECT_EQ(r.result.frames, 0U);
  std::remove(path.c_str());
}

// Record, then replay through the same readout: the angles come out as
// they went in (the recording keeps every sample's quaternion to the bit
// and the mounting the readout used).
TEST(RecordAndReplay, ReplayReproducesTheRecordedAnglesSampleForSample) {
  const std::string path = temp_path("replay.csv");
  const Recorded live = record_run(path, 3.0, true);
  auto rec = readout_io::read_recording(path);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  EXPECT_TRUE(rec->warnings.empty());
  ASSERT_EQ(rec->rows.size(), live.lines.size());
  ASSERT_TRUE(rec->rows.front().raw.has_value());
  ASSERT_TRUE(rec->header.mounting.has_value());
  ReadoutPipeline pipeline(*rec->header.mounting);
  auto source = open_replay_source(std::move(rec).value(), 0.0, path);
  ASSERT_TRUE(source.has_value()) << source.error().message;
  const Collected c = collect(**source, pipeline, 1e9);
  ASSERT_EQ(c.readouts.size(), live.lines.size());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < c.readouts.size(); ++i) {
    const nlohmann::json& j = live.lines[i];
    EXPECT_DOUBLE_EQ(c.samples[i].t_s, j.at("t_s").get<double>());
    max_diff = std::max(
        {max_diff,
         std::abs(c.readouts[i].isb.plane_rad / kDeg - j.at("isb").at("plane_deg").get<double>()),
         std::abs(c.readouts[i].isb.elevation_rad / kDeg -
                  j.at("isb").at("elevation_deg").get<double>()),
         std::abs(c.readouts[i].isb.axial_rad / kDeg - j.at("isb").at("axial_deg").get<double>()),
         std::abs(c.readouts[i].swing_spin.spin_rad / kDeg -
                  j.at("swing_spin").at("spin_deg").get<double>())});
  }
  EXPECT_LT(max_diff, 1e-9);
  EXPECT_TRUE((*source)->status().finished);
  std::remove(path.c_str());
}

// A recording cut off mid-row (the program was killed): the complete rows
// replay, the cut one is skipped with a warning naming the line.
TEST(RecordAndReplay, ATruncatedRecordingReplaysItsCompleteRowsWithAWarning) {
  const std::string path = temp_path("cut.csv");
  const Recorded live = record_run(path, 1.0, false);
  std::string text = read_file(path);
  ASSERT_GT(text.size(), 100U);
  const std::size_t last_row = text.rfind('\n', text.size() - 2) + 1;
  text.resize(last_row + 10);  // ten characters into the last row
  auto rec = readout_io::parse_recording(text, path);
  ASSERT_TRUE(rec.has_value()) << rec.error().message;
  ASSERT_EQ(rec->warnings.size(), 1U);
  EXPECT_NE(rec->warnings[0].find(path + ":"), std::string::npos) << rec->warnings[0];
  EXPECT_EQ(rec->rows.size(), live.lines.size() - 1);
  ReadoutPipeline pipeline(*rec->header.mounting);
  auto source = open_replay_source(std::move(rec).value(), 0.0, path);
  ASSERT_TRUE(source.has_value());
  LoopConfig config;
  config.json = true;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(**source, pipeline, config, f);
  std::fclose(f);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  EXPECT_EQ(result->samples, live.lines.size() - 1);
  ASSERT_TRUE(result->recorded_max_diff_rad.has_value());
  EXPECT_LT(*result->recorded_max_diff_rad, 1e-9 * kDeg);
  std::remove(path.c_str());
}

TEST(RecordAndReplay, ReplayKeepsTheRecordedPace) {
  readout_io::Recording rec;
  for (int i = 0; i <= 50; ++i) {
    rec.rows.emplace_back().t_s = 10.0 + 0.02 * i;  // 1 s at 50 Hz
  }
  ReadoutPipeline pipeline;
  auto source = open_replay_source(std::move(rec), 4.0, "paced");
  ASSERT_TRUE(source.has_value());
  LoopConfig config;
  config.json = true;
  std::FILE* f = std::tmpfile();
  const auto w0 = std::chrono::steady_clock::now();
  auto result = run_display_loop(**source, pipeline, config, f);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  std::fclose(f);
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->samples, 51U);
  // 1 s of recording at 4x: never faster (the replay time is computed from
  // the wall clock). How much slower depends on the machine's load, so no
  // upper bound: the pace itself is asserted on a hand-moved clock below.
  EXPECT_GT(wall, 0.22);
}

TEST(RecordAndReplay, EachPollGivesTheRowsUpToTheWallTimeTimesTheSpeed) {
  readout_io::Recording rec;
  for (int i = 0; i <= 50; ++i) {
    rec.rows.emplace_back().t_s = 10.0 + 0.02 * i;  // 1 s at 50 Hz
  }
  sim::SimClock wall;
  auto source = open_replay_source(std::move(rec), 4.0, "paced", &wall);
  ASSERT_TRUE(source.has_value());
  std::vector<rig::SourceSample> out;
  ASSERT_TRUE((*source)->poll(out));
  ASSERT_EQ(out.size(), 1U) << "at once: the first row only";
  EXPECT_DOUBLE_EQ(out[0].t_s, 10.0);
  // 0.051 s of wall time at 4x: the rows up to 10.204 s of recording time.
  out.clear();
  ASSERT_TRUE(wall.advance(0.051));
  ASSERT_TRUE((*source)->poll(out));
  ASSERT_FALSE(out.empty());
  EXPECT_NEAR(out.front().t_s, 10.02, 1e-9);
  EXPECT_NEAR(out.back().t_s, 10.2, 1e-9);
  EXPECT_NEAR((*source)->status().now_s, 10.204, 1e-9);
  EXPECT_FALSE((*source)->status().finished);
  // Nothing more until wall time passes.
  out.clear();
  ASSERT_TRUE((*source)->poll(out));
  EXPECT_TRUE(out.empty());
  // The rest: 0.2 s of wall time more covers the last 0.8 s of recording.
  ASSERT_TRUE(wall.advance(0.2));
  ASSERT_TRUE((*source)->poll(out));
  ASSERT_FALSE(out.empty());
  EXPECT_NEAR(out.front().t_s, 10.22, 1e-9);
  EXPECT_NEAR(out.back().t_s, 11.0, 1e-9);
  EXPECT_TRUE((*source)->status().finished);
}

TEST(RecordAndReplay, AnEmptyRecordingOrANegativeSpeedIsRefused) {
  EXPECT_FALSE(open_replay_source(readout_io::Recording{}, 1.0, "empty").has_value());
  readout_io::Recording one;
  one.rows.emplace_back();
  auto s = open_replay_source(std::move(one), -1.0, "x");
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("--speed"), std::string::npos);
}

// A frame display into a file: one frame per write, the cursor hidden
// first and shown again last.
TEST(ReadoutLoop, ATerminalDisplayRestoresTheCursorAndRefreshesAtItsRate) {
  const RigDescription rig = gimbal();
  SimSourceOptions o;
  o.motion = "codman";
  o.pace = 1.0;
  auto source = simulated(rig, o);
  ASSERT_TRUE(source);
  ReadoutPipeline pipeline(nominal_mounting(rig, source->up_world(), false));
  LoopConfig config;
  config.tty = true;
  config.rate_hz = 30.0;
  config.duration_s = 1.0;
  std::FILE* f = std::tmpfile();
  auto result = run_display_loop(*source, pipeline, config, f);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  std::rewind(f);
  std::string text;
  char buf[8192];
  for (std::size_t n = 0; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) {
    text.append(buf, n);
  }
  std::fclose(f);
  EXPECT_TRUE(text.starts_with("\x1b[?25l\x1b[2J"));
  EXPECT_TRUE(text.ends_with("\x1b[?25h"));
  std::size_t frames = 0;
  for (std::size_t p = text.find("\x1b[H"); p != std::string::npos;
       p = text.find("\x1b[H", p + 1)) {
    ++frames;
  }
  EXPECT_EQ(frames, result->frames);
  const double hz = static_cast<double>(result->frames) / result->wall_s;
  figure("readout.display_refresh_hz", hz, "Hz");
  EXPECT_GT(hz, 20.0);
  EXPECT_LT(hz, 36.0);
}
}  // namespace
}  // namespace swingspin::app
