#include "swingspin/rig/mirror_loop.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "swingspin/core/angles.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"

namespace swingspin::rig {
namespace {

nlohmann::json arm_json(const AnatomicalReadout& r) {
  return {{"q_thorax_humerus", json::rotation_json(r.q_thorax_humerus)},
          {"isb", json::isb_json(r.isb)},
          {"swing_spin", json::swing_spin_json(r.swing_spin)}};
}

nlohmann::json optional_number(const std::optional<double>& v, double scale = 1.0) {
  return v ? nlohmann::json(json::clean(*v * scale)) : nlohmann::json(nullptr);
}

}  // namespace

Result<MirrorSummary> run_mirror_loop(RigSession& session, Mirror& mirror, SampleSource& source,
                                      ReadoutPipeline& pipeline, const MirrorLoopConfig& config,
                                      const std::function<bool(const MirrorReport&)>& report) {
  MirrorSummary summary;
  std::vector<SourceSample> batch;
  batch.reserve(64);
  std::optional<SourceSample> newest;
  std::optional<AnatomicalReadout> newest_readout;
  const double t0 = session.time_s();
  const double report_every_s = 1.0 / std::max(config.report_hz, 0.1);
  double next_report_s = t0;
  const double view_every_s = 1.0 / std::max(config.view_hz, 0.1);
  double next_view_s = t0;
  double sum_sq = 0.0;
  std::size_t n_err = 0;
  MirrorState last_state = mirror.state();
  auto make_report = [&]() {
    MirrorReport r;
    r.status = mirror.status();
    r.student = newest_readout ? &*newest_readout : nullptr;
    r.sample = newest ? &*newest : nullptr;
    r.model = anatomical_readout(r.status.model);
    r.source = source.status();
    return r;
  };
  for (;;) {
    batch.clear();
    if (Status st = source.poll(batch); !st) {
      return st.error();
    }
    for (const SourceSample& s : batch) {
      const AnatomicalReadout a = pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu});
      mirror.on_sample(a.q_thorax_humerus, s.t_s, s.stale, s.age_s);
      newest = s;
      newest_readout = a;
      if (config.on_sample) {
        if (Status st = config.on_sample(s, a); !st) {
          return st.error();
        }
      }
      ++summary.samples;
    }
    const SourceStatus src = source.status();
    mirror.set_link_lost(src.fault == DeviceFault::link_lost);
    mirror.tick();
    ++summary.ticks;
    const MirrorState state = mirror.state();
    if (state == MirrorState::holding && last_state != MirrorState::holding) {
      ++summary.holds;
    }
    last_state = state;
    const double now = session.time_s();
    const bool halted = state == MirrorState::stopped || state == MirrorState::fault;
    const bool done = config.duration_s > 0.0 && now - t0 >= config.duration_s;
    const bool last = halted || done || src.finished || RigSession::stop_requested();
    if (config.on_view && (now >= next_view_s || last)) {
      next_view_s = now + view_every_s;
      config.on_view(make_report());
    }
    if (now >= next_report_s || halted || done || src.finished) {
      next_report_s = now + report_every_s;
      const MirrorReport r = make_report();
      if (r.status.state == MirrorState::following && r.status.error_rad) {
        sum_sq += *r.status.error_rad * *r.status.error_rad;
        summary.max_error_rad = std::max(summary.max_error_rad, *r.status.error_rad);
        ++n_err;
      }
      summary.clamped_reports += r.status.clamped ? 1U : 0U;
      if (report && !report(r)) {
        summary.end_reason = "report";
        break;
      }
      if (config.key_pressed && state == MirrorState::waiting_for_key && config.key_pressed()) {
        mirror.resume();
      }
    }
    if (RigSession::stop_requested()) {
      summary.end_reason = "ctrl-c";
      break;
    }
    if (halted) {
      summary.end_reason = state == MirrorState::stopped ? "stopped" : "fault";
      break;
    }
    if (done) {
      summary.end_reason = "duration";
      break;
    }
    if (src.finished) {
      summary.end_reason = "end of the recording";
      break;
    }
  }
  summary.duration_s = session.time_s() - t0;
  summary.rms_error_rad = n_err > 0 ? std::sqrt(sum_sq / static_cast<double>(n_err)) : 0.0;
  summary.final_state = mirror.state();
  return summary;
}

nlohmann::json mirror_json(const MirrorReport& r) {
  const MirrorStatus& s = r.status;
  nlohmann::json j = json::event_json("mirror");
  j.update({
      {"t_s", json::clean(s.t_s)},
      {"state", std::string(to_string(s.state))},
      {"hold_reason", std::string(to_string(s.hold_reason))},
      {"controller", std::string(to_string(s.controller))},
      {"clamped", s.clamped},
      {"clamp_distance_deg", json::clean(rad_to_deg(s.clamp_distance_rad))},
      {"damped_ik", s.damped},
      {"error_deg", optional_number(s.error_rad, rad_to_deg(1.0))},
      {"lag_s", optional_number(s.lag_s)},
      {"age_s", optional_number(s.age_s)},
  });
  j["student"] = r.student != nullptr ? arm_json(*r.student) : nlohmann::json(nullptr);
  nlohmann::json model = arm_json(r.model);
  model["joints_deg"] = {json::clean(rad_to_deg(s.command_rad[0])),
                         json::clean(rad_to_deg(s.command_rad[1])),
                         json::clean(rad_to_deg(s.command_rad[2]))};
  j["model"] = std::move(model);
  return j;
}

}  // namespace swingspin::rig
