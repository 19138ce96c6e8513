// Everything of the quaternion core in one include.
#pragma once

#include "swingspin/core/angles.hpp"         // IWYU pragma: export
#include "swingspin/core/box.hpp"            // IWYU pragma: export
#include "swingspin/core/error.hpp"          // IWYU pragma: export
#include "swingspin/core/frame_solve.hpp"    // IWYU pragma: export
#include "swingspin/core/framed_vector.hpp"  // IWYU pragma: export
#include "swingspin/core/quaternion.hpp"     // IWYU pragma: export
#include "swingspin/core/result.hpp"         // IWYU pragma: export
#include "swingspin/core/rotation.hpp"       // IWYU pragma: export
#include "swingspin/core/swing_spin.hpp"     // IWYU pragma: export
