// What a researcher takes out of a recording (recording.hpp): its readout
// recomputed, the checks `swingspin replay` reports, the OpenSim/OpenSense
// files and a plot for a lab report (docs/EXPORTS.md describes the files).
//
//  - replay_readouts(): every row through a readout pipeline, as the
//    readout that made the recording ran it (the caller builds the
//    pipeline from the header: rig::replay_setup()).
//  - check_recording(): time that goes backwards, and recorded angles that
//    disagree with the recomputed ones by more than rounding
//    (kRecordedAngleToleranceDeg), each a warning naming file:line.
//  - opensense_orientations(): an OpenSense orientations file (.sto): a
//    header (DataRate, DataType=Quaternion, version, OpenSimVersion,
//    endheader), then tab-separated rows: time, one column per sensor
//    (humerus_imu, and thorax_imu with a sternum sensor), each cell
//    "w,x,y,z", the sensor's orientation in the world (sensor -> world), as
//    OpenSense's IMU placer and inverse kinematics read them.
//  - motion_file(): the ISB angles and swing/spin as an OpenSim motion file
//    (.mot): name, version=1, nRows, nColumns, inDegrees=yes, endheader, then
//    tab-separated rows, time in seconds, angles in degrees.
//  - svg_plot(): one self-contained SVG (written here, no library): the ISB
//    angles against time, the swing and spin against time, and the elbow's
//    path on the globe (azimuthal: the centre is the arm hanging, the
//    distance from it the elevation, the direction the plane of elevation),
//    with labelled axes whose ticks cover the data.
//
// Threading: pure functions (they allocate); write_text_file does file I/O.
#pragma once

#include <string>
#include <vector>

#include "swingspin/core/readout.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::readout_io {

/// How far a recorded angle may be from the recomputed one (degrees): the
/// writer's numbers read back to the bit, so this only allows for files
/// written with fewer digits (two decimals and more).
inline constexpr double kRecordedAngleToleranceDeg = 0.01;
/// check_recording names at most this many rows per kind of defect (then
/// how many more).
inline constexpr std::size_t kMaxWarningsPerKind = 5;

/// Each row's readout through `pipeline` (copied: the caller's is left as
/// it was), in row order.
std::vector<AnatomicalReadout> replay_readouts(const Recording& recording,
                                               ReadoutPipeline pipeline);

/// Warnings "NAME:LINE: what" for rows whose time is before the previous
/// row's, and rows with recorded angles more than tolerance_deg from
/// `readouts` (replay_readouts of the same recording; angles compared
/// modulo a turn). Empty for a recording without defects.
std::vector<std::string> check_recording(const Recording& recording,
                                         const std::vector<AnatomicalReadout>& readouts,
                                         const std::string& name,
                                         double tolerance_deg = kRecordedAngleToleranceDeg);

/// The sensors' orientations as an OpenSense orientations file (.sto). The
/// data rate is the mean over the recording (rows - 1 over its span; 0 for
/// one row). A row without the sternum sensor in a two-sensor recording
/// repeats the last one seen (as the readout holds it).
std::string opensense_orientations(const Recording& recording);

/// The readouts as an OpenSim motion file (.mot) named `name` (its first
/// line): time, plane_of_elevation, elevation, axial_rotation, swing, spin
/// (degrees).
std::string motion_file(const std::vector<AnatomicalReadout>& readouts, const std::string& name);

/// The plot of `readouts` (svg_plot's layout above); `title` is shown at
/// the top and `subtitle` (e.g. the recording's source) below it, smaller
/// (both XML-escaped here; a subtitle over 120 characters is cut with "...").
std::string svg_plot(const std::vector<AnatomicalReadout>& readouts, const std::string& title,
                     const std::string& subtitle = "");

/// Writes `text` to `path` (created or truncated). io, naming the path and
/// what failed.
Status write_text_file(const std::string& path, const std::string& text);

}  // namespace swingspin::readout_io
