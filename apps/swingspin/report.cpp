#include "report.hpp"

#include <cstdio>
#include <iostream>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/report_json.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::app {

SwingSpin relative_to_start(const Rotation& start, const Rotation& now) {
  // The long axis is a unit vector, so decompose cannot fail.
  return decompose(now * start.inverse(), start.apply(humerus_long_axis())).value();
}

namespace {

bool near_singular(const IsbAngles& a) {
  return a.singular || a.elevation_rad < deg_to_rad(5.0) || a.elevation_rad > deg_to_rad(175.0);
}

}  // namespace

std::string isb_columns(const Rotation& q_thorax_humerus) {
  const IsbAngles a = isb_from_rotation(q_thorax_humerus);
  return rig::format("%6.1f %6.1f %6.1f%s", rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                     rad_to_deg(a.axial_rad), near_singular(a) ? "*" : " ");
}

nlohmann::json loop_stats_json(const drivers::LoopStats& stats, bool paced) {
  const auto us_or_null = [paced](double s) { return paced ? nlohmann::json(1e6 * s) : nullptr; };
  return {{"ticks", stats.ticks},
          {"overruns", stats.overruns},
          {"tick_median_us", 1e6 * stats.tick_median_s},
          {"tick_p99_us", 1e6 * stats.tick_p99_s},
          {"tick_max_us", 1e6 * stats.tick_max_s},
          {"wake_latency_median_us", us_or_null(stats.wake_latency_median_s)},
          {"wake_latency_p99_us", us_or_null(stats.wake_latency_p99_s)},
          {"wake_latency_max_us", us_or_null(stats.wake_latency_max_s)}};
}

std::string loop_stats_text(const drivers::LoopStats& stats, bool paced) {
  std::string text =
      rig::format("tick median %.1f us, p99 %.1f us, max %.1f us", 1e6 * stats.tick_median_s,
                  1e6 * stats.tick_p99_s, 1e6 * stats.tick_max_s);
  if (paced) {
    text += rig::format("; woke median %.0f us, p99 %.0f us, max %.0f us late",
                        1e6 * stats.wake_latency_median_s, 1e6 * stats.wake_latency_p99_s,
                        1e6 * stats.wake_latency_max_s);
  }
  return text;
}

nlohmann::json joint_degrees_json(const JointAngles& a_rad) {
  return nlohmann::json::array({rad_to_deg(a_rad[0]), rad_to_deg(a_rad[1]), rad_to_deg(a_rad[2])});
}

void add_motion_summary_json(nlohmann::json& summary, const JointAngles& peak_rad_s,
                             const JointAngles& commanded_peak_rad_s,
                             const drivers::LoopStats& stats, bool paced) {
  summary["peak_speed_deg_s"] = joint_degrees_json(peak_rad_s);
  summary["commanded_peak_speed_deg_s"] = joint_degrees_json(commanded_peak_rad_s);
  summary["overruns"] = stats.overruns;
  summary["loop"] = loop_stats_json(stats, paced);
}

void print_motion_summary(const RigDescription& rig, const JointAngles& peak_rad_s,
                          const JointAngles& commanded_peak_rad_s, bool measured,
                          const drivers::LoopStats& stats, bool paced) {
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf("  joint %zu %-20s peak %6.1f deg/s commanded, %6.1f %s (limit %.0f)\n", i + 1,
                rig.joints[i].name.c_str(), rad_to_deg(commanded_peak_rad_s[i]),
                rad_to_deg(peak_rad_s[i]), measured ? "measured" : "shown",
                rad_to_deg(rig.joints[i].max_speed_rad_s));
  }
  std::printf(
      "  loop: %llu ticks, %llu overruns; %s\n", static_cast<unsigned long long>(stats.ticks),
      static_cast<unsigned long long>(stats.overruns), loop_stats_text(stats, paced).c_str());
}

int report_error(const char* command, bool json, int exit_status, const std::string& message,
                 std::optional<ErrorCode> code) {
  std::cerr << "swingspin " << command << ": " << message << "\n";
  if (json) {
    nlohmann::json j = swingspin::json::event_json("error");
    j["message"] = message;
    j["code"] = code ? nlohmann::json(std::string(to_string(*code))) : nlohmann::json(nullptr);
    j["exit_status"] = exit_status;
    std::cout << j.dump() << '\n' << std::flush;
  }
  return exit_status;
}

}  // namespace swingspin::app
