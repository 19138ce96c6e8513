// A browser view fed by a known motion, for the browser test
// (browser_test.mjs): Codman's three swings, over and over, through the
// readout pipeline the real commands use.
//
//   web_test_server [--port N] [--rate HZ] [--log FILE]
//
// Prints "web_test_server: serving URL" once it listens, then publishes
// the motion at the rate (default 60 Hz) on the wall clock, the motion's
// time t_s going on with the wall clock. Every sample goes to the log as
// one JSON line before it is published (a sample a page received is in
// the log). The test steers it with commands on standard input, one a
// line, each answered by one line on standard output once it is done:
//
//   pause         stop publishing; answers "paused <t_s> <count>", the
//                 last sample's time and how many were published so far:
//                 nothing more is published until told
//   publish T...  while paused: publish the motion at each time T (in
//                 order, in one go); answers "published <t_s> <count>"
//   run           publish at the rate again, the motion going on from
//                 the last sample's time; answers "running <t_s> <count>"
//   mirror T...   while paused: publish, at each time T, the report of a
//                 mirror (`swingspin mirror --web`: rig::mirror_json, the
//                 encoder the command uses) whose student moves through
//                 the motion and whose model follows 0.25 s behind it;
//                 answers "published <t_s> <count>"
//
// A bad command is answered "error: ..." and changes nothing. The end of
// standard input, SIGTERM and SIGINT stop it.
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "swingspin/core/readout.hpp"
#include "swingspin/json/sample_json.hpp"
#include "swingspin/rig/mirror_loop.hpp"
#include "swingspin/web/web_view.hpp"

namespace {

using swingspin::Rotation;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop(int) {
  g_stop = 1;
}

constexpr double kPi = 3.14159265358979323846;

Rotation about(const Eigen::Vector3d& axis, double angle_deg) {
  return Rotation::from_unit_axis_angle(axis, angle_deg * kPi / 180.0);
}

double smooth(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

// Codman's paradox (sequences/codman.seq): forwards, round to the side,
// down again, each a pure swing; then back to the start by a pure spin.
// Period 8 s.
Rotation codman(double t_s) {
  const double t = std::fmod(t_s, 8.0);
  const Rotation flexed = about(Eigen::Vector3d::UnitZ(), 90.0);
  const Rotation abducted = about(Eigen::Vector3d::UnitY(), -90.0) * flexed;
  const Rotation lowered = about(Eigen::Vector3d::UnitX(), 90.0) * abducted;
  if (t < 2.0) {
    return about(Eigen::Vector3d::UnitZ(), 90.0 * smooth(t / 2.0));
  }
  if (t < 4.0) {
    return about(Eigen::Vector3d::UnitY(), -90.0 * smooth((t - 2.0) / 2.0)) * flexed;
  }
  if (t < 6.0) {
    return about(Eigen::Vector3d::UnitX(), 90.0 * smooth((t - 4.0) / 2.0)) * abducted;
  }
  if (t < 7.0) {
    return lowered;
  }
  return lowered.slerp(smooth(t - 7.0), Rotation::identity());
}

int usage() {
  std::cerr << "usage: web_test_server [--port N] [--rate HZ] [--log FILE]\n";
  return 2;
}

constexpr double kMirrorLag_s = 0.25;

class Producer {
 public:
  Producer(swingspin::web::WebView& view, std::ofstream& log) : view_(view), log_(log) {
    info_.source = "replay";
    info_.source_description = "synthetic Codman sequence";
    pipeline_.set_mounting(swingspin::SensorMounting{});  // the sensor is the humerus
  }

  void publish(double t_s) {
    swingspin::ReadoutInput input;
    input.t_s = t_s;
    input.q_world_imu = codman(t_s);
    const swingspin::AnatomicalReadout r = pipeline_.update(input);
    const nlohmann::json sample = swingspin::json::sample_json(t_s, r, info_);
    if (log_.is_open()) {
      log_ << sample.dump() << '\n' << std::flush;
    }
    view_.publish(sample);
    last_t_s_ = t_s;
    ++count_;
  }

  // A mirror's report: the student at t_s, the model where the student
  // was kMirrorLag_s before, following.
  void publish_mirror(double t_s) {
    const swingspin::Rotation student = codman(t_s);
    const swingspin::Rotation model = codman(std::max(0.0, t_s - kMirrorLag_s));
    swingspin::rig::MirrorReport report;
    swingspin::rig::MirrorStatus& s = report.status;
    s.state = swingspin::rig::MirrorState::following;
    s.t_s = t_s;
    s.age_s = 0.01;
    s.student = student;
    s.model = model;
    s.error_rad = student.angular_distance_rad(model);
    s.lag_s = kMirrorLag_s;
    const swingspin::AnatomicalReadout student_readout = swingspin::anatomical_readout(student);
    report.student = &student_readout;
    report.model = swingspin::anatomical_readout(model);
    const nlohmann::json event = swingspin::rig::mirror_json(report);
    if (log_.is_open()) {
      log_ << event.dump() << '\n' << std::flush;
    }
    view_.publish(event);
    last_t_s_ = t_s;
    ++count_;
  }

  [[nodiscard]] double last_t_s() const { return last_t_s_; }
  [[nodiscard]] long long count() const { return count_; }

 private:
  swingspin::web::WebView& view_;
  std::ofstream& log_;
  swingspin::json::SampleInfo info_;
  swingspin::ReadoutPipeline pipeline_;
  double last_t_s_ = 0.0;
  long long count_ = 0;
};

void answer(const std::string& word, const Producer& p) {
  std::printf("%s %.17g %lld\n", word.c_str(), p.last_t_s(), p.count());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  swingspin::web::WebViewOptions options;
  options.port = 0;
  double rate_hz = 60.0;
  std::string log_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) {
      return usage();
    }
    const std::string value = argv[++i];
    if (arg == "--port") {
      options.port = std::atoi(value.c_str());
    } else if (arg == "--rate") {
      rate_hz = std::atof(value.c_str());
    } else if (arg == "--log") {
      log_path = value;
    } else {
      return usage();
    }
  }
  if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) {
    return usage();
  }
  std::ofstream log;
  if (!log_path.empty()) {
    log.open(log_path);
    if (!log) {
      std::cerr << "web_test_server: cannot write " << log_path << "\n";
      return 1;
    }
  }
  auto view = swingspin::web::WebView::start(options);
  if (!view) {
    std::cerr << "web_test_server: " << view.error().message << "\n";
    return 1;
  }
  // No SA_RESTART: a signal ends the poll() below at once.
  struct sigaction stop_action = {};
  stop_action.sa_handler = on_stop;
  sigemptyset(&stop_action.sa_mask);
  sigaction(SIGTERM, &stop_action, nullptr);
  sigaction(SIGINT, &stop_action, nullptr);
  std::printf("web_test_server: serving %s\n", (*view)->url().c_str());
  std::fflush(stdout);

  Producer producer(**view, log);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  bool running = true;
  // The motion's time while running: run_t_s at run_wall, then the wall clock.
  double run_t_s = 0.0;
  Clock::time_point run_wall = Clock::now();
  Clock::time_point next = run_wall + period;
  std::string input;
  bool input_open = true;

  auto execute = [&](const std::string& line) {
    std::istringstream words(line);
    std::string command;
    words >> command;
    if (command == "pause") {
      running = false;
      answer("paused", producer);
    } else if (command == "run") {
      running = true;
      run_t_s = producer.last_t_s();
      run_wall = Clock::now();
      next = run_wall + period;
      answer("running", producer);
    } else if (command == "publish" || command == "mirror") {
      std::vector<double> times;
      std::string word;
      while (words >> word) {
        char* end = nullptr;
        const double t = std::strtod(word.c_str(), &end);
        if (end == word.c_str() || *end != '\0' || !std::isfinite(t)) {
          std::printf("error: %s: '%s' is not a time in seconds\n", command.c_str(), word.c_str());
          std::fflush(stdout);
          return;
        }
        times.push_back(t);
      }
      if (running) {
        std::printf("error: %s: pause first\n", command.c_str());
      } else if (times.empty()) {
        std::printf("error: %s: no time given\n", command.c_str());
      } else {
        for (const double t : times) {
          if (command == "mirror") {
            producer.publish_mirror(t);
          } else {
            producer.publish(t);
          }
        }
        answer("published", producer);
        return;
      }
      std::fflush(stdout);
    } else if (!command.empty()) {
      std::printf("error: unknown command '%s' (pause, run, publish T..., mirror T...)\n",
                  command.c_str());
      std::fflush(stdout);
    }
  };

  while (g_stop == 0 && input_open) {
    int timeout_ms = -1;
    if (running) {
      const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next - Clock::now());
      timeout_ms = static_cast<int>(std::max<std::chrono::milliseconds::rep>(0, wait.count()));
    }
    pollfd in{STDIN_FILENO, POLLIN, 0};
    const int ready = ::poll(&in, 1, timeout_ms);
    if (ready < 0 && errno != EINTR) {
      break;
    }
    if (ready > 0) {
      char buf[4096];
      const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      if (n <= 0) {
        input_open = false;  // the test has gone: stop
      } else {
        input.append(buf, static_cast<std::size_t>(n));
        for (std::size_t eol = input.find('\n'); eol != std::string::npos; eol = input.find('\n')) {
          execute(input.substr(0, eol));
          input.erase(0, eol + 1);
        }
      }
    }
    if (running && Clock::now() >= next) {
      const double t_s = run_t_s + std::chrono::duration<double>(Clock::now() - run_wall).count();
      producer.publish(t_s);
      next += period;
      if (next < Clock::now()) {
        next = Clock::now() + period;  // fell behind (a loaded machine): no burst to catch up
      }
    }
  }
  (*view)->stop();
  return 0;
}
