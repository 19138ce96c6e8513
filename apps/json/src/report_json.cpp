#include "swingspin/json/report_json.hpp"

#include <string>

#include "swingspin/core/angles.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/sample_json.hpp"

namespace swingspin::json {

using nlohmann::json;

namespace {

json split_json(const SwingSpin& s) {
  return {{"swing_deg", clean(rad_to_deg(s.swing_angle_rad))},
          {"spin_deg", clean(rad_to_deg(s.spin_angle_rad))}};
}

}  // namespace

json event_json(std::string_view event) {
  return {{"schema", kSchema}, {"event", std::string(event)}};
}

json move_report_json(std::string_view event, const MoveReport& m) {
  json j = event_json(event);
  j["label"] = m.label;
  if (m.mode) {
    j["mode"] = std::string(to_string(*m.mode));
  }
  if (m.index) {
    j["index"] = *m.index;
  }
  j["target"] = pose_json(m.target);
  j["reached"] = pose_json(m.reached);
  j["error_deg"] = clean(rad_to_deg(m.error_rad));
  if (m.planned) {
    j["planned"] = split_json(*m.planned);
  }
  if (m.from_start) {
    j["from_start"] = split_json(*m.from_start);
  }
  j["time_s"] = m.time_s;
  j["peak_speed_deg_s"] =
      json::array({rad_to_deg(m.peak_speed_rad_s[0]), rad_to_deg(m.peak_speed_rad_s[1]),
                   rad_to_deg(m.peak_speed_rad_s[2])});
  return j;
}

}  // namespace swingspin::json
