// Two real sensors as one source: a humerus sensor and a sternum sensor on
// their own devices (two BNO055 ports, two HID sensors, or one of each),
// so the humerothoracic angles stay right when the student's trunk moves
// (`readout`, `calibrate`, `mirror` with --sternum-port / --sternum-hid).
//
// Each humerus sample carries the sternum sensor's newest orientation as
// its q_world_thorax_imu (the two devices are read on their own threads and
// never at quite the same instant: at a teaching pace, half a 10 ms period
// of the trunk's motion). Humerus samples that come before the sternum's
// first are dropped: without the trunk they would be read against the
// world's vertical. The pair is stale when either sensor is, and shows
// either one's fault (the sternum's prefixed "sternum sensor: ").
//
// Both sensors must report in the same world (a BNO055 and a HID sensor
// both report the earth's, Z up): their relative orientation is what the
// readout uses, so the world cancels.
#pragma once

#include <memory>

#include "swingspin/core/result.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// The pair, or out_of_range when the two worlds' verticals differ or the
/// humerus source already has a sternum sensor. Setup-time.
Result<std::unique_ptr<SampleSource>> pair_with_sternum(std::unique_ptr<SampleSource> humerus,
                                                        std::unique_ptr<SampleSource> sternum);

}  // namespace swingspin::rig
