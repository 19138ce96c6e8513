// The readout's terminal frame and text line (readout_view.hpp): redrawn
// in place line by line, saying what a person must know (uncalibrated,
// stale, what is defined at the side).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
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

#include "readout_view.hpp"

namespace swingspin::app {
namespace {

using namespace rig::test;  // NOLINT(google-build-using-namespace): the tests' helpers
using rig::nominal_mounting;
using rig::open_replay_source;
using rig::SimSourceOptions;
using rig::SourceSample;

constexpr double kPi = std::numbers::pi;

FrameView a_view() {
  FrameView v;
  v.source = "simulated rig";
  v.calibration = "UNCALIBRATED: the nominal mounting";
  SourceSample s;
  s.t_s = 2.0;
  s.q_world_imu = Rotation::from_axis_angle(Eigen::Vector3d::UnitY(), -kPi / 2).value();
  ReadoutPipeline pipeline;
  v.readout = pipeline.update({s.t_s, s.q_world_imu, std::nullopt});
  v.sample = s;
  v.status.now_s = 2.5;
  v.status.age_s = 0.5;
  v.rate_hz = 100.0;
  v.nominal_rate_hz = 100.0;
  return v;
}

// In place: cursor home first, every line cleared to its end, the rest of
// the screen cleared last; no carriage-return tricks, no full clears.
TEST(ReadoutFrame, RedrawsInPlaceLineByLine) {
  const std::string f = render_frame(a_view());
  ASSERT_TRUE(f.starts_with("\x1b[H"));
  ASSERT_TRUE(f.ends_with("\x1b[J"));
  EXPECT_EQ(f.find("\x1b[2J"), std::string::npos);
  std::istringstream lines(f.substr(3, f.size() - 6));
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_TRUE(line.ends_with("\x1b[K")) << "line " << n << ": " << line;
    EXPECT_LT(line.size(), 130U) << line;
    ++n;
  }
  EXPECT_GE(n, 12);
  // Same number of lines before the first sample, so nothing is left over.
  FrameView empty;
  const std::string e = render_frame(empty);
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), std::count(f.begin(), f.end(), '\n'));
}

TEST(ReadoutFrame, SaysUncalibratedStaleAndWhatIsDefinedAtTheSide) {
  FrameView v = a_view();
  v.status.stale = true;
  const std::string f = render_frame(v);
  EXPECT_NE(f.find("UNCALIBRATED"), std::string::npos);
  EXPECT_NE(f.find("STALE"), std::string::npos);
  EXPECT_NE(f.find("only plane + axial = -90.0 deg is defined"), std::string::npos) << f;
  EXPECT_NE(f.find("age  0.500 s"), std::string::npos) << f;
  const std::string line = render_line(v);
  EXPECT_NE(line.find("STALE"), std::string::npos);
  EXPECT_NE(line.find("UNCALIBRATED"), std::string::npos);
  EXPECT_TRUE(line.ends_with("\n"));
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1);
}
}  // namespace
}  // namespace swingspin::app
