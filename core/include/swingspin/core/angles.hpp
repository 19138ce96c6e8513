// Degrees at the user-facing edge, radians inside: the only converters.
#pragma once

#include <numbers>

namespace swingspin {

constexpr double deg_to_rad(double angle_deg) noexcept {
  return angle_deg * (std::numbers::pi / 180.0);
}
constexpr double rad_to_deg(double angle_rad) noexcept {
  return angle_rad * (180.0 / std::numbers::pi);
}

}  // namespace swingspin
