// Degrees at the user-facing edge, radians inside: the only converters.
#pragma once

#include <cmath>
#include <numbers>

namespace swingspin {

constexpr double deg_to_rad(double angle_deg) noexcept {
  return angle_deg * (std::numbers::pi / 180.0);
}
constexpr double rad_to_deg(double angle_rad) noexcept {
  return angle_rad * (180.0 / std::numbers::pi);
}

/// An angle wrapped into (-pi, pi].
inline double wrap_angle_rad(double angle_rad) noexcept {
  double a = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) {
    a += 2.0 * std::numbers::pi;
  }
  return a;
}

}  // namespace swingspin
