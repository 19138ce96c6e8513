// `swingspin jog` as a builder runs it: the real binary on a pseudo-terminal
// (80x24), on the in-process simulated rig, driven with keys. Every step
// waits for the screen to show the state it expects (never for a time);
// the deadlines only bound a failure. Checked: joint selection, single
// steps, a burst of repeats (one step, not fifteen), set zero on a joint
// whose limits fill the servo's range (the limit comes in, and is said),
// reverse, typed targets in degrees and servo units (and one refused), the
// rig file written, and the positions the simulated servos reached.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>

#include "swingspin/core/angles.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::app {
namespace {

/// A program on the slave side of a new pseudo-terminal.
class PtyProgram {
 public:
  PtyProgram(const std::vector<std::string>& argv, unsigned short cols, unsigned short rows) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
      return;
    }
    winsize ws{};
    ws.ws_col = cols;
    ws.ws_row = rows;
    ioctl(master_, TIOCSWINSZ, &ws);
    const std::string slave = ptsname(master_);
    pid_ = fork();
    if (pid_ == 0) {
      setsid();
      const int fd = open(slave.c_str(), O_RDWR);
      if (fd < 0) {
        _exit(127);
      }
      ioctl(fd, TIOCSCTTY, 0);
      dup2(fd, 0);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> args;
      for (const std::string& a : argv) {
        args.push_back(const_cast<char*>(a.c_str()));
      }
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  PtyProgram(const PtyProgram&) = delete;
  PtyProgram& operator=(const PtyProgram&) = delete;
  PtyProgram(PtyProgram&&) = delete;
  PtyProgram& operator=(PtyProgram&&) = delete;
  ~PtyProgram() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (master_ >= 0) {
      close(master_);
    }
  }
  [[nodiscard]] bool started() const { return master_ >= 0 && pid_ > 0; }

  void send(const std::string& keys) const {
    ASSERT_EQ(write(master_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  /// Reads until `done` holds of the output so far (true), the program
  /// closed the terminal or the deadline passed (false).
  bool wait_for(const std::function<bool()>& done, double deadline_s = 60.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(deadline_s);
    while (!done()) {
      if (std::chrono::steady_clock::now() > end) {
        return false;
      }
      pollfd p{master_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) {
        continue;
      }
      char buf[4096];
      const ssize_t n = read(master_, buf, sizeof buf);
      if (n <= 0) {
        return done();  // the slave closed (EIO)
      }
      out_.append(buf, static_cast<std::size_t>(n));
    }
    return true;
  }
  /// The status line shown last: the text after the last line start
  /// (newline, or the carriage return and clear of a redraw).
  [[nodiscard]] std::string status() const {
    std::size_t from = 0;
    for (const char* start : {"\n", "\r\x1b[K"}) {
      const std::size_t at = out_.rfind(start);
      if (at != std::string::npos) {
        from = std::max(from, at + std::string(start).size());
      }
    }
    return out_.substr(from);
  }
  [[nodiscard]] const std::string& output() const { return out_; }
  /// Waits for the program to end; its exit status (-1 if it did not).
  int wait_exit() {
    wait_for([] { return false; }, 0.0);
    for (int i = 0; i < 600; ++i) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      wait_for([] { return false; }, 0.1);  // keep the terminal drained
    }
    return -1;
  }

 private:
  int master_ = -1;
  pid_t pid_ = -1;
  bool exited_ = false;
  std::string out_;
};

/// The status line's numbers: joint, command angle and units, the servo's
/// units, still or moving.
struct Status {
  int joint = 0;
  double deg = 0.0;
  double units = 0.0;
  double servo = 0.0;
  bool still = false;
};
std::optional<Status> parse_status(const std::string& line) {
  static const std::regex re(
      R"(^joint (\d) \S+\s+(-?[\d.]+) deg =\s+(-?[\d.]+) us  servo\s+(-?[\d.]+) us  (still|moving))");
  std::smatch m;
  if (!std::regex_search(line, m, re)) {
    return std::nullopt;
  }
  return Status{std::stoi(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4]),
                m[5] == "still"};
}

class JogPty : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::path(::testing::TempDir()) / ("swingspin_jog_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    rig_ = (dir_ / "rig.toml").string();
    std::filesystem::copy_file(std::string(SWINGSPIN_SOURCE_DIR) + "/rigs/gimbal_yxy.toml", rig_,
                               std::filesystem::copy_options::overwrite_existing);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// Waits until the joint is still at `deg` (its command) with the
  /// simulated servo within its 5 us deadband of `units`.
  static ::testing::AssertionResult still_at(PtyProgram& p, int joint, double deg, double units) {
    const bool ok = p.wait_for([&] {
      auto s = parse_status(p.status());
      return s && s->joint == joint && s->still && std::abs(s->deg - deg) < 0.05 &&
             std::abs(s->units - units) < 0.05 && std::abs(s->servo - units) <= 5.0 + 1e-9;
    });
    if (ok) {
      return ::testing::AssertionSuccess();
    }
    return ::testing::AssertionFailure()
           << "joint " << joint << " never still at " << deg << " deg = " << units
           << " us; the screen shows \"" << p.status() << "\"";
  }
  static ::testing::AssertionResult shows(PtyProgram& p, const std::string& text) {
    if (p.wait_for([&] { return p.output().find(text) != std::string::npos; })) {
      return ::testing::AssertionSuccess();
    }
    return ::testing::AssertionFailure() << "never showed \"" << text << "\"; the output:\n"
                                         << p.output();
  }

  std::filesystem::path dir_;
  std::string rig_;
};

TEST_F(JogPty, KeysMoveTheServosAndWriteTheRigFile) {
  PtyProgram p({SWINGSPIN_BIN, "jog", "--rig", rig_}, 80, 24);
  ASSERT_TRUE(p.started());
  ASSERT_TRUE(still_at(p, 1, 0.0, 1100.0));
  // Select joint 2 (elevation: zero 700 us, direction -1, 10 us/deg).
  p.send("2");
  ASSERT_TRUE(still_at(p, 2, 0.0, 700.0));
  // One press, one step (1 deg), each.
  p.send("-");
  ASSERT_TRUE(still_at(p, 2, -1.0, 710.0));
  p.send("-");
  ASSERT_TRUE(still_at(p, 2, -2.0, 720.0));
  // Fifteen big steps arriving at once, as a held key's repeats on a busy
  // machine: one step (10 deg), not fifteen (to the 20 deg limit).
  p.send(std::string(15, ']'));
  ASSERT_TRUE(p.wait_for([&] {
    auto s = parse_status(p.status());
    return s && s->still && std::abs(s->deg - -2.0) > 0.05;
  }));
  ASSERT_TRUE(still_at(p, 2, 8.0, 620.0));
  // Set zero here: 620 us. The servo's 500 us end is then 12 deg: the
  // joint's max_deg (20) comes in to 12, and jog says so.
  p.send("z");
  ASSERT_TRUE(shows(p, "zero set: joint 2 servo zero 620.0 us"));
  ASSERT_TRUE(shows(p, "max_deg 20.0 -> 12.0 (by -8.0)"));
  ASSERT_TRUE(still_at(p, 2, 0.0, 620.0));
  // Joint 3 reversed, then one step: +1 deg is now 1490 us.
  p.send("3");
  ASSERT_TRUE(still_at(p, 3, 0.0, 1500.0));
  p.send("r");
  ASSERT_TRUE(shows(p, "direction reversed: joint 3 servo zero 1500.0 us, direction -1"));
  p.send("+");
  ASSERT_TRUE(still_at(p, 3, 1.0, 1490.0));
  // Joint 1: typed targets, in degrees and in servo units; one refused.
  p.send("1");
  ASSERT_TRUE(still_at(p, 1, 0.0, 1100.0));
  p.send("g45\r");
  ASSERT_TRUE(still_at(p, 1, 45.0, 1550.0));
  p.send("g900u\r");
  ASSERT_TRUE(still_at(p, 1, -20.0, 900.0));
  p.send("g150\r");
  ASSERT_TRUE(shows(p, "150.0 deg is outside joint 1's limits (min_deg = -60.0, max_deg = 140.0)"));
  ASSERT_TRUE(still_at(p, 1, -20.0, 900.0));
  p.send("w");
  ASSERT_TRUE(shows(p, "written to " + rig_));
  p.send("q");
  EXPECT_EQ(p.wait_exit(), 0) << p.output();

  // The simulated servos, where jog left them (their 5 us deadband).
  static const std::regex at_re(
      R"(servos at: 1 plane_of_elevation (-?[\d.]+) deg = ([\d.]+) us; 2 elevation (-?[\d.]+) deg = ([\d.]+) us; 3 axial_rotation (-?[\d.]+) deg = ([\d.]+) us)");
  std::smatch m;
  const std::string out = p.output();
  ASSERT_TRUE(std::regex_search(out, m, at_re)) << out;
  EXPECT_NEAR(std::stod(m[2]), 900.0, 5.0);
  EXPECT_NEAR(std::stod(m[4]), 620.0, 5.0);
  EXPECT_NEAR(std::stod(m[6]), 1490.0, 5.0);

  // The rig file: the new zero and limit of joint 2, the direction of
  // joint 3, the rest as shipped; and it still loads.
  auto rig = rigfile::load_rig_file(rig_);
  ASSERT_TRUE(rig.has_value()) << rig.error().message;
  EXPECT_DOUBLE_EQ(rig->joints[1].servo.zero_units, 620.0);
  EXPECT_NEAR(rad_to_deg(rig->joints[1].max_rad), 12.0, 1e-9);
  EXPECT_NEAR(rad_to_deg(rig->joints[1].min_rad), -180.0, 1e-9);
  EXPECT_EQ(rig->joints[1].servo.direction, -1);
  EXPECT_EQ(rig->joints[2].servo.direction, -1);
  EXPECT_DOUBLE_EQ(rig->joints[2].servo.zero_units, 1500.0);
  EXPECT_DOUBLE_EQ(rig->joints[0].servo.zero_units, 1100.0);
  EXPECT_EQ(rig->joints[0].servo.direction, 1);
  std::ifstream in(rig_);
  std::stringstream whole;
  whole << in.rdbuf();
  const std::string text = whole.str();
  EXPECT_NE(text.find("max_deg = 12.0\n"), std::string::npos);
  EXPECT_NE(text.find("zero = 620.0 "), std::string::npos);
}

TEST_F(JogPty, ABurstOfSmallStepsMovesOneStepAndAtMostOnePiece) {
  PtyProgram p({SWINGSPIN_BIN, "jog", "--rig", rig_}, 80, 24);
  ASSERT_TRUE(p.started());
  ASSERT_TRUE(p.wait_for([&] {
    auto s = parse_status(p.status());
    return s && s->still;
  }));
  p.send("3");
  ASSERT_TRUE(still_at(p, 3, 0.0, 1500.0));
  p.send(std::string(20, '+'));
  ASSERT_TRUE(p.wait_for([&] {
    auto s = parse_status(p.status());
    return s && s->still && s->deg > 0.05;
  }));
  auto s = parse_status(p.status());
  ASSERT_TRUE(s.has_value());
  // One 1 deg step; the repeats add at most one piece at the 30 deg/s jog
  // speed (30 * 0.04 = 1.2 deg), never 20 steps.
  EXPECT_GE(s->deg, 1.0 - 0.05);
  EXPECT_LE(s->deg, 1.0 + 1.2 + 0.05);
  p.send("q");
  EXPECT_EQ(p.wait_exit(), 0) << p.output();
}

}  // namespace
}  // namespace swingspin::app
