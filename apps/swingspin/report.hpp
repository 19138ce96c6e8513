// Shared pieces of the rig commands' output for people: the angles of a
// pose (ISB angles in columns), and the swing and spin relative to a start.
// (For machines: swingspin/json/report_json.hpp.)
#pragma once

#include <string>

#include "swingspin/core/rotation.hpp"
#include "swingspin/core/swing_spin.hpp"

namespace swingspin::app {

/// The swing of the long axis and the spin about it that take `start` to
/// `now` (both q_thorax_humerus), relative to the long axis at the start.
SwingSpin relative_to_start(const Rotation& start, const Rotation& now);

/// "plane elev axial" in degrees, fixed width, '*' after a pose within
/// 5 deg of a singular one (hanging or overhead).
std::string isb_columns(const Rotation& q_thorax_humerus);

}  // namespace swingspin::app
