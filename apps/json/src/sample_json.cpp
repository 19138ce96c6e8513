#include "swingspin/json/sample_json.hpp"

#include <algorithm>

#include "swingspin/core/angles.hpp"
#include "swingspin/json/core_json.hpp"

namespace swingspin::json {

using nlohmann::json;

json sample_json(double t_s, const AnatomicalReadout& r, const SampleInfo& info) {
  json j = {
      {"schema", kSchema},
      {"t_s", t_s},
      {"source", info.source},
      {"source_description", info.source_description},
      {"stale", info.stale},
      {"age_s", std::max(0.0, info.age_s)},
      {"sensor_calibration",
       info.sensor_calibration ? json(*info.sensor_calibration) : json(nullptr)},
      {"calibrated", r.calibrated},
      {"thorax_source", std::string(to_string(r.thorax_source))},
      {"q_thorax_humerus", rotation_json(r.q_thorax_humerus)},
      {"humerus_axes_thorax", humerus_axes_json(r.axes_thorax)},
      {"isb", isb_json(r.isb)},
      {"swing_spin", swing_spin_json(r.swing_spin)},
      {"globe", globe_json(r.globe)},
      {"helical", helical_json(r.helical)},
  };
  if (info.q_world_imu) {
    j["q_world_imu"] = rotation_json(*info.q_world_imu);
  }
  if (info.q_world_thorax_imu) {
    j["q_world_thorax_imu"] = rotation_json(*info.q_world_thorax_imu);
  }
  if (info.q_world_thorax) {
    j["q_world_thorax"] = rotation_json(*info.q_world_thorax);
  }
  if (info.raw) {
    j["raw"] = {{"accel_mps2", vector_json(info.raw->accel_mps2)},
                {"gyro_rad_s", vector_json(info.raw->gyro_rad_s)},
                {"mag_uT", optional_vector_json(info.raw->mag_uT)}};
  }
  if (info.truth_q_thorax_humerus) {
    // The true pose's ISB angles with the readout's plane as the hint, so
    // the two split a singular pose alike.
    const HumerothoracicAngles t = humerothoracic_angles(
        *info.truth_q_thorax_humerus, kDefaultSingularToleranceRad, r.isb.plane_rad);
    j["truth"] = {
        {"q_thorax_humerus", rotation_json(*info.truth_q_thorax_humerus)},
        {"isb", isb_json(t)},
        {"error_deg",
         clean(rad_to_deg(r.q_thorax_humerus.angular_distance_rad(*info.truth_q_thorax_humerus)))}};
  }
  if (info.recorded) {
    const readout_io::RecordedAngles& a = *info.recorded;
    j["recorded"] = {{"plane_deg", clean(rad_to_deg(a.plane_rad))},
                     {"elevation_deg", clean(rad_to_deg(a.elevation_rad))},
                     {"axial_deg", clean(rad_to_deg(a.axial_rad))},
                     {"swing_deg", clean(rad_to_deg(a.swing_rad))},
                     {"spin_deg", clean(rad_to_deg(a.spin_rad))}};
  }
  return j;
}

}  // namespace swingspin::json
