#include "track_report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "swingspin/core/angles.hpp"
#include "swingspin/rig/sim_devices.hpp"

namespace swingspin::app {
namespace {

/// The student's pose at `t_s` (slerp between the samples around it);
/// `hint` is the index to search from (moves forward with t_s).
Rotation student_at(const std::vector<TrackPoseSample>& s, double t_s, std::size_t& hint) {
  while (hint + 1 < s.size() && s[hint + 1].t_s <= t_s) {
    ++hint;
  }
  while (hint > 0 && s[hint].t_s > t_s) {
    --hint;
  }
  if (hint + 1 >= s.size() || t_s <= s[hint].t_s) {
    return s[hint].student;
  }
  const double span = s[hint + 1].t_s - s[hint].t_s;
  const double u = span > 0.0 ? (t_s - s[hint].t_s) / span : 0.0;
  return s[hint].student.slerp(std::clamp(u, 0.0, 1.0), s[hint + 1].student);
}

}  // namespace

std::optional<TrackFigures> track_figures(const std::vector<TrackPoseSample>& samples,
                                          double settle_s, double max_lag_s) {
  std::optional<std::size_t> first;
  std::size_t last = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (samples[k].driven) {
      if (!first) {
        first = k;
      }
      last = k;
    }
  }
  if (!first) {
    return std::nullopt;
  }
  const double t0 = samples.front().t_s;
  const double start = samples[*first].t_s + settle_s;
  const double end = samples[last].t_s;
  if (end <= start) {
    return std::nullopt;
  }
  TrackFigures f;
  f.window_start_s = start - t0;
  f.window_end_s = end - t0;
  double sum = 0.0;
  for (const TrackPoseSample& s : samples) {
    if (s.t_s >= start && s.t_s <= end) {
      const double e = s.model.angular_distance_rad(s.student);
      sum += e * e;
      f.max_error_deg = std::max(f.max_error_deg, rad_to_deg(e));
      ++f.samples;
    }
  }
  if (f.samples == 0) {
    return std::nullopt;
  }
  f.rms_error_deg = rad_to_deg(std::sqrt(sum / static_cast<double>(f.samples)));
  // The lag: the shift of the student's path (interpolated between its
  // samples) that lines it up best with the model's, 1 ms steps.
  double best = -1.0;
  const int steps = static_cast<int>(std::lround(max_lag_s * 1000.0));
  for (int ms = 0; ms <= steps; ++ms) {
    const double lag = ms * 1e-3;
    double s2 = 0.0;
    std::size_t hint = 0;
    for (const TrackPoseSample& s : samples) {
      if (s.t_s >= start && s.t_s <= end) {
        const double e = s.model.angular_distance_rad(student_at(samples, s.t_s - lag, hint));
        s2 += e * e;
      }
    }
    if (best < 0.0 || s2 < best) {
      best = s2;
      f.lag_s = lag;
    }
  }
  f.rms_at_lag_deg = rad_to_deg(std::sqrt(best / static_cast<double>(f.samples)));
  return f;
}

std::string track_report_json(const std::optional<TrackFigures>& figures,
                              std::size_t samples_taken) {
  nlohmann::json j;
  j["schema"] = 1;
  j["event"] = "track_report";
  j["samples_taken"] = samples_taken;
  j["following"] = figures.has_value();
  if (figures) {
    j["samples"] = figures->samples;
    j["window_s"] = {figures->window_start_s, figures->window_end_s};
    j["rms_error_deg"] = figures->rms_error_deg;
    j["max_error_deg"] = figures->max_error_deg;
    j["lag_s"] = figures->lag_s;
    j["rms_error_at_lag_deg"] = figures->rms_at_lag_deg;
  }
  return j.dump();
}

TrackRecorder::TrackRecorder(const Mechanism& mechanism, rig::SimDevices& model,
                             rig::SimDevices& student, double period_s)
    : mechanism_(mechanism), model_(model), student_(student), period_s_(period_s) {
  thread_ = std::thread([this] { run(); });
}

TrackRecorder::~TrackRecorder() {
  stop();
}

void TrackRecorder::stop() {
  stop_.store(true);
  if (thread_.joinable()) {
    thread_.join();
  }
}

std::vector<TrackPoseSample> TrackRecorder::samples() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return samples_;
}

void TrackRecorder::run() {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s_));
  const sim::wire::DeviceId servos = model_.devices().front().id;
  std::uint64_t bytes = model_.fault_counters(servos).bytes_to_device;
  Clock::time_point next = Clock::now();
  while (!stop_.load()) {
    TrackPoseSample s;
    s.t_s = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
    s.model = forward_kinematics(mechanism_, model_.rig_state().second);
    s.student = forward_kinematics(mechanism_, student_.rig_state().second);
    const std::uint64_t now_bytes = model_.fault_counters(servos).bytes_to_device;
    s.driven = now_bytes != bytes;
    bytes = now_bytes;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      samples_.push_back(s);
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
}

std::string write_report_file(const std::string& path, const std::string& json) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::trunc);
    out << json << '\n';
    out.flush();
    if (!out) {
      return "cannot write " + partial;
    }
  }
  if (std::rename(partial.c_str(), path.c_str()) != 0) {
    std::remove(partial.c_str());
    return "cannot write " + path;
  }
  return {};
}

}  // namespace swingspin::app
