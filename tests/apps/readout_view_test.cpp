// The readout's terminal frame and text line (readout_view.hpp): redrawn
// in place line by line, saying what a person must know (uncalibrated,
// stale, what is defined at the side).
#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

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

// The frame's lines without the control sequences (home, clear line,
// clear rest), and each one's width in columns (code points).
std::vector<std::string> frame_lines(const std::string& f) {
  std::vector<std::string> out;
  std::string body = f;
  for (const std::string& seq :
       {std::string("\x1b[H"), std::string("\x1b[K"), std::string("\x1b[J")}) {
    for (std::size_t at = body.find(seq); at != std::string::npos; at = body.find(seq, at)) {
      body.erase(at, seq.size());
    }
  }
  std::istringstream in(body);
  for (std::string line; std::getline(in, line);) {
    out.push_back(line);
  }
  return out;
}
std::size_t columns_of(const std::string& line) {
  return static_cast<std::size_t>(std::count_if(line.begin(), line.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U;
  }));
}

// Views a class sees: at the side (singular), overhead, on the simulated
// rig (its truth line), a replay (the recorded angles), recording and
// serving the browser view, with a long source name.
std::vector<FrameView> many_views() {
  std::vector<FrameView> views;
  FrameView side = a_view();
  side.status.stale = true;
  views.push_back(side);
  FrameView overhead = a_view();
  {
    ReadoutPipeline pipeline;
    const Rotation up = Rotation::from_axis_angle(Eigen::Vector3d::UnitX(), kPi - 0.001).value();
    overhead.readout = pipeline.update({2.0, up, std::nullopt});
    overhead.sample->truth_q_thorax_humerus = up;
  }
  views.push_back(overhead);
  FrameView raised = a_view();
  {
    ReadoutPipeline pipeline;
    const Rotation q =
        Rotation::from_axis_angle(Eigen::Vector3d(0.3, -0.2, 0.9).normalized(), -1.9).value();
    raised.readout = pipeline.update({2.0, q, std::nullopt});
    readout_io::RecordedAngles a;
    a.plane_rad = -1.23456;
    a.elevation_rad = 2.3456;
    a.axial_rad = -2.98765;
    a.swing_rad = 2.5;
    a.spin_rad = -3.1;
    raised.sample->recorded_angles = a;
    raised.recording = "a-rather-long-recording-name-for-the-lesson-of-today.csv: 123456 rows";
    raised.web_url = "http://127.0.0.1:8765/";
    raised.source =
        "BNO055 on /dev/serial/by-id/usb-FTDI_FT232R_USB_UART_A10K4XYZ-if00-port0 "
        "at 115200 baud, NDOF fusion, placement P1";
    raised.display_hz = 30.0;
  }
  views.push_back(raised);
  views.emplace_back();  // before the first sample
  return views;
}

// An 80 x 24 terminal (a projector font): every line within 79 columns
// (none wraps), at most 23 lines (none scrolls), the values still there.
TEST(ReadoutFrame, FitsAnEightyByTwentyFourTerminal) {
  for (FrameView v : many_views()) {
    v.columns = 80;
    v.rows = 24;
    const std::string f = render_frame(v);
    ASSERT_TRUE(f.starts_with("\x1b[H"));
    ASSERT_TRUE(f.ends_with("\x1b[J"));
    const auto lines = frame_lines(f);
    EXPECT_LE(lines.size(), 23U) << f;
    EXPECT_GE(lines.size(), 12U) << f;
    for (const std::string& l : lines) {
      EXPECT_LE(columns_of(l), 79U) << "\"" << l << "\"";
    }
    EXPECT_EQ(static_cast<std::size_t>(std::count(f.begin(), f.end(), '\n')), lines.size());
    EXPECT_NE(f.find("Ctrl-C quits"), std::string::npos) << f;
  }
  const auto views = many_views();
  FrameView side = views[0];
  side.columns = 80;
  side.rows = 24;
  const std::string f = render_frame(side);
  EXPECT_NE(f.find("UNCALIBRATED"), std::string::npos);
  EXPECT_NE(f.find("STALE"), std::string::npos);
  EXPECT_NE(f.find("only plane + axial = -90.0 deg is defined"), std::string::npos) << f;
  EXPECT_NE(f.find("age  0.500 s"), std::string::npos) << f;
  EXPECT_NE(f.find("axial   -90.0*"), std::string::npos) << f;
  EXPECT_NE(f.find("(at the pole)   elevation     0.0  (arm direction)"), std::string::npos) << f;
  FrameView raised = views[2];
  raised.columns = 80;
  raised.rows = 24;
  const std::string r = render_frame(raised);
  EXPECT_NE(r.find("recorded  plane   -70.7   elevation   134.4   axial  -171.2"),
            std::string::npos)
      << r;
  EXPECT_NE(r.find("swing  143.2   spin -177.6"), std::string::npos) << r;
  EXPECT_NE(r.find("browser   http://127.0.0.1:8765/"), std::string::npos) << r;
}

// A short terminal: the frame keeps to rows - 1 lines, the last one (how
// to quit) kept.
TEST(ReadoutFrame, KeepsToAShortTerminal) {
  FrameView v = many_views()[2];
  v.columns = 80;
  v.rows = 10;
  const auto lines = frame_lines(render_frame(v));
  ASSERT_EQ(lines.size(), 9U);
  EXPECT_NE(lines.back().find("Ctrl-C quits"), std::string::npos);
}

// Wide (from 115 columns): the wide layout, one line for swing and spin,
// each line within the width.
TEST(ReadoutFrame, UsesTheWideLayoutOnAWideTerminal) {
  for (FrameView v : many_views()) {
    v.columns = 160;
    v.rows = 50;
    const std::string f = render_frame(v);
    for (const std::string& l : frame_lines(f)) {
      EXPECT_LE(columns_of(l), 159U) << l;
    }
    if (v.readout) {
      EXPECT_NE(f.find("swing/spin    swing"), std::string::npos) << f;
      EXPECT_NE(f.find("quaternion    w"), std::string::npos) << f;
    }
  }
  FrameView narrow = many_views()[0];
  narrow.columns = 114;
  narrow.rows = 50;
  EXPECT_EQ(render_frame(narrow).find("swing/spin    swing"), std::string::npos);
}

// The size: the terminal's own (a pseudo-terminal set to 80 x 24), else
// $COLUMNS and $LINES, else 80 x 24.
TEST(TerminalSize, FromTheTerminalElseTheEnvironmentElseEightyByTwentyFour) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const int slave = open(ptsname(master), O_RDWR | O_NOCTTY);
  ASSERT_GE(slave, 0);
  winsize ws{};
  ws.ws_col = 80;
  ws.ws_row = 24;
  ASSERT_EQ(ioctl(master, TIOCSWINSZ, &ws), 0);
  setenv("COLUMNS", "200", 1);
  setenv("LINES", "60", 1);
  TerminalSize t = terminal_size(slave);
  EXPECT_EQ(t.columns, 80U);
  EXPECT_EQ(t.rows, 24U);
  ws.ws_col = 132;
  ws.ws_row = 43;
  ASSERT_EQ(ioctl(master, TIOCSWINSZ, &ws), 0);
  t = terminal_size(slave);
  EXPECT_EQ(t.columns, 132U);
  EXPECT_EQ(t.rows, 43U);
  close(slave);
  close(master);
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  t = terminal_size(pipe_fds[1]);
  EXPECT_EQ(t.columns, 200U);
  EXPECT_EQ(t.rows, 60U);
  setenv("COLUMNS", "wide", 1);
  unsetenv("LINES");
  t = terminal_size(pipe_fds[1]);
  EXPECT_EQ(t.columns, 80U);
  EXPECT_EQ(t.rows, 24U);
  unsetenv("COLUMNS");
  close(pipe_fds[0]);
  close(pipe_fds[1]);
}
}  // namespace
}  // namespace swingspin::app
