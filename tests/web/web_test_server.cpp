// A browser view fed by a known motion, for the browser test
// (browser_test.mjs): Codman's three swings, over and over, through the
// readout pipeline the real commands use.
//
//   web_test_server [--port N] [--rate HZ] [--log FILE]
//
// Prints "web_test_server: serving URL" once it listens, then publishes
// at the rate (default 60 Hz) on the wall clock. Every published sample
// goes to the log as one JSON line. SIGUSR1 pauses and resumes the
// samples (the heartbeats go on: the page should say STALE); SIGTERM and
// SIGINT stop it.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "swingspin/core/readout.hpp"
#include "swingspin/json/sample_json.hpp"
#include "swingspin/web/web_view.hpp"

namespace {

using swingspin::Rotation;

std::atomic<bool> g_stop{false};
std::atomic<bool> g_paused{false};

extern "C" void on_stop(int) {
  g_stop = true;
}
extern "C" void on_pause(int) {
  g_paused = !g_paused;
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
  std::signal(SIGTERM, on_stop);
  std::signal(SIGINT, on_stop);
  std::signal(SIGUSR1, on_pause);
  std::cout << "web_test_server: serving " << (*view)->url() << std::endl;

  swingspin::json::SampleInfo info;
  info.source = "replay";
  info.source_description = "synthetic Codman sequence";
  swingspin::ReadoutPipeline pipeline;
  pipeline.set_mounting(swingspin::SensorMounting{});  // the sensor is the humerus
  const auto t0 = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  auto next = t0;
  while (!g_stop) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    if (g_paused) {
      continue;
    }
    const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    swingspin::ReadoutInput input;
    input.t_s = t_s;
    input.q_world_imu = codman(t_s);
    const swingspin::AnatomicalReadout r = pipeline.update(input);
    const nlohmann::json sample = swingspin::json::sample_json(t_s, r, info);
    (*view)->publish(sample);
    if (log) {
      log << sample.dump() << '\n' << std::flush;
    }
  }
  (*view)->stop();
  return 0;
}
