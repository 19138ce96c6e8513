// Shared pieces of the rig commands' output: angles of a pose for people
// (ISB angles, swing and spin relative to a start) and for machines (JSON).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/isb.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::app {

/// The swing of the long axis and the spin about it that take `start` to
/// `now` (both q_thorax_humerus), relative to the long axis at the start.
SwingSpin relative_to_start(const Rotation& start, const Rotation& now);

/// "plane elev axial" in degrees, fixed width, '*' after a singular pose.
std::string isb_columns(const Rotation& q_thorax_humerus);

nlohmann::json isb_json(const Rotation& q_thorax_humerus);
nlohmann::json quaternion_json(const Rotation& q);

/// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace swingspin::app
