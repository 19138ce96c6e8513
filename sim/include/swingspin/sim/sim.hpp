// The in-process simulated rig (swingspin::sim), all in one include.
#pragma once

#include "swingspin/sim/shoulder_model.hpp"  // IWYU pragma: export
#include "swingspin/sim/sim_clock.hpp"       // IWYU pragma: export
#include "swingspin/sim/sim_imu.hpp"         // IWYU pragma: export
#include "swingspin/sim/sim_rig.hpp"         // IWYU pragma: export
#include "swingspin/sim/sim_servo_bus.hpp"   // IWYU pragma: export
