#include "report.hpp"

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/planner.hpp"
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

}  // namespace swingspin::app
