#include "swingspin/json/core_json.hpp"

#include <string>

#include "swingspin/core/angles.hpp"

namespace swingspin::json {

using nlohmann::json;

double clean(double v) noexcept {
  return v == 0.0 ? 0.0 : v;
}

json vector_json(const Eigen::Vector3d& v) {
  return json::array({clean(v.x()), clean(v.y()), clean(v.z())});
}

json optional_vector_json(const std::optional<Eigen::Vector3d>& v) {
  return v ? vector_json(*v) : json(nullptr);
}

json quaternion_json(const Quaternion& q) {
  return json::array({clean(q.w()), clean(q.x()), clean(q.y()), clean(q.z())});
}

json rotation_json(const Rotation& r) {
  return quaternion_json(r.canonical().quaternion());
}

json isb_json(const HumerothoracicAngles& a) {
  return {{"plane_deg", clean(rad_to_deg(a.plane_rad))},
          {"elevation_deg", clean(rad_to_deg(a.elevation_rad))},
          {"axial_deg", clean(rad_to_deg(a.axial_rad))},
          {"raw_b_deg", clean(rad_to_deg(a.raw_b_rad))},
          {"singular", a.singularity != IsbSingularity::none},
          {"singularity", std::string(to_string(a.singularity))},
          {"defined_deg", clean(rad_to_deg(a.defined_rad))}};
}

json swing_spin_json(const SwingSpinReadout& s) {
  return {{"swing_deg", clean(rad_to_deg(s.swing_rad))},
          {"swing_axis_thorax", optional_vector_json(s.swing_axis_thorax)},
          {"spin_deg", clean(rad_to_deg(s.spin_rad))},
          {"spin_defined", s.spin_defined}};
}

json globe_json(const GlobeReadout& g) {
  return {{"plane_deg", g.plane_defined ? json(clean(rad_to_deg(g.plane_rad))) : json(nullptr)},
          {"elevation_deg", clean(rad_to_deg(g.elevation_rad))},
          {"long_axis_thorax", vector_json(g.long_axis_thorax)}};
}

json helical_json(const HelicalReadout& h) {
  return {{"angle_deg", clean(rad_to_deg(h.angle_rad))},
          {"axis_thorax", optional_vector_json(h.axis_thorax)}};
}

json humerus_axes_json(const Eigen::Matrix3d& axes_thorax) {
  return {{"x", vector_json(axes_thorax.col(0))},
          {"y", vector_json(axes_thorax.col(1))},
          {"z", vector_json(axes_thorax.col(2))}};
}

json pose_json(const Rotation& q_thorax_humerus) {
  return {{"q_thorax_humerus", rotation_json(q_thorax_humerus)},
          {"isb", isb_json(humerothoracic_angles(q_thorax_humerus, kDefaultSingularToleranceRad,
                                                 std::nullopt))}};
}

json frame_json(const Frame& f) {
  return json{{"F1", vector_json(f.F1)}, {"F2", vector_json(f.F2)}, {"F3", vector_json(f.F3)}};
}

json framed_vector_json(const FramedVector& fv) {
  return json{{"L", vector_json(fv.L)},
              {"E", vector_json(fv.E)},
              {"F1", vector_json(fv.F.F1)},
              {"F2", vector_json(fv.F.F2)},
              {"F3", vector_json(fv.F.F3)}};
}

json swing_json(const SwingSpin& s) {
  json out{{"quaternion", rotation_json(s.swing)},
           {"angle_deg", clean(rad_to_deg(s.swing_angle_rad))}};
  if (s.swing_axis) {
    out["axis"] = vector_json(*s.swing_axis);
  }
  return out;
}

json spin_json(const SwingSpin& s) {
  return json{{"quaternion", rotation_json(s.spin)},
              {"axis", vector_json(s.axis_to)},
              {"angle_deg", clean(rad_to_deg(s.spin_angle_rad))}};
}

}  // namespace swingspin::json
