#include "report.hpp"

#include <cstdarg>
#include <cstdio>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/planner.hpp"

namespace swingspin::app {

SwingSpin relative_to_start(const Rotation& start, const Rotation& now) {
  // The long axis is a unit vector, so decompose cannot fail.
  return decompose(now * start.inverse(), start.apply(humerus_long_axis())).value();
}

// va_list is an array type on x86-64; its decay into the v*printf calls is
// how the C interface is meant to be used.
// NOLINTBEGIN(cppcoreguidelines-pro-bounds-array-to-pointer-decay)
std::string format(const char* fmt, ...) {
  std::va_list args;
  va_start(args, fmt);
  std::va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, copy);
  va_end(copy);
  std::string out(static_cast<std::size_t>(n > 0 ? n : 0), '\0');
  std::vsnprintf(out.data(), out.size() + 1, fmt, args);
  va_end(args);
  return out;
}
// NOLINTEND(cppcoreguidelines-pro-bounds-array-to-pointer-decay)

namespace {

bool near_singular(const IsbAngles& a) {
  return a.singular || a.elevation_rad < deg_to_rad(5.0) || a.elevation_rad > deg_to_rad(175.0);
}

}  // namespace

std::string isb_columns(const Rotation& q_thorax_humerus) {
  const IsbAngles a = isb_from_rotation(q_thorax_humerus);
  return format("%6.1f %6.1f %6.1f%s", rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                rad_to_deg(a.axial_rad), near_singular(a) ? "*" : " ");
}

nlohmann::json isb_json(const Rotation& q_thorax_humerus) {
  const IsbAngles a = isb_from_rotation(q_thorax_humerus);
  return {{"plane_deg", rad_to_deg(a.plane_rad)},
          {"elevation_deg", rad_to_deg(a.elevation_rad)},
          {"axial_deg", rad_to_deg(a.axial_rad)},
          {"singular", a.singular}};
}

nlohmann::json quaternion_json(const Rotation& q) {
  const Rotation c = q.canonical();
  return nlohmann::json::array({c.w(), c.x(), c.y(), c.z()});
}

}  // namespace swingspin::app
