// A recording (readout_io/recording.hpp) as a sample source, for
// `swingspin replay`: its rows at their recorded pace (or faster), each with
// the angles as they were recorded, so the readout can be compared.
#pragma once

#include <memory>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::rig {

/// Plays `recording`'s rows at `speed` times their recorded pace (0: as
/// fast as poll() is called). out_of_range for a negative or non-finite
/// speed or a recording without rows. up_world is the recording's mounting's
/// world (Y up unless the mounting says otherwise; the readout only needs
/// the mounting). The pace counts against `wall` (nullptr: the system's
/// steady clock; tests pass a clock they move by hand), which must outlive
/// the source.
Result<std::unique_ptr<SampleSource>> open_replay_source(readout_io::Recording recording,
                                                         double speed, const std::string& name,
                                                         const Clock* wall = nullptr);

}  // namespace swingspin::rig
