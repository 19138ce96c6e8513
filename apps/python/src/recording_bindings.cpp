// Recordings (readout --record's CSV) in and out as numpy arrays, replayed
// through the readout as `swingspin replay` does, and calibration files.
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/readout_io/recording_export.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::python {
namespace {

using readout_io::Recording;
using readout_io::RecordingRow;

double nan() {
  return std::numeric_limits<double>::quiet_NaN();
}

py::object mounting_dict(const SensorMounting& m) {
  py::dict d;
  d["q_humerus_imu"] = to_array(m.q_humerus_imu.wxyz());
  d["q_world_thorax"] = to_array(m.q_world_thorax.wxyz());
  d["q_thorax_thorax_imu"] =
      m.q_thorax_thorax_imu ? py::object(to_array(m.q_thorax_thorax_imu->wxyz())) : py::none();
  d["q_thorax_humerus_reference"] = to_array(m.q_thorax_humerus_reference.wxyz());
  return d;
}

Rotation one_rotation(const py::handle& h, const std::string& what) {
  const QuaternionRows q = quaternion_rows(h.cast<DoubleArray>(), what);
  if (!q.single) {
    raise(Error{ErrorCode::parse, what + ": expected one quaternion w, x, y, z"});
  }
  return rotation_row(q, 0, what);
}

SensorMounting mounting_from(const py::dict& d) {
  SensorMounting m;
  for (const auto& [k, v] : d) {
    const auto key = py::str(k).cast<std::string>();
    const std::string what = "mounting." + key;
    if (key == "q_humerus_imu") {
      m.q_humerus_imu = one_rotation(v, what);
    } else if (key == "q_world_thorax") {
      m.q_world_thorax = one_rotation(v, what);
    } else if (key == "q_thorax_thorax_imu") {
      if (!v.is_none()) {
        m.q_thorax_thorax_imu = one_rotation(v, what);
      }
    } else if (key == "q_thorax_humerus_reference") {
      m.q_thorax_humerus_reference = one_rotation(v, what);
    } else {
      raise(Error{ErrorCode::parse, "header " + what + ": unknown mounting key"});
    }
  }
  return m;
}

// A recording as Python sees it: the parsed file, and where it came from.
struct PyRecording {
  Recording recording;
  std::string name;
};

PyRecording read(const std::string& path) {
  return PyRecording{value_or_raise(readout_io::read_recording(path)), path};
}

// The readout pipeline the recording was made with (as replay builds it).
std::vector<AnatomicalReadout> replayed(const PyRecording& r, const std::string& rig_path) {
  std::optional<RigDescription> rig;
  if (rig::replay_needs_rig(r.recording.header)) {
    rig = value_or_raise(rigfile::load_rig_file(rig_path.empty() ? default_rig_file() : rig_path));
  }
  const bool thorax =
      !r.recording.rows.empty() && r.recording.rows.front().q_world_thorax_imu.has_value();
  const rig::ReadoutSetup setup =
      rig::replay_setup(r.recording.header, thorax, rig ? &*rig : nullptr);
  return readout_io::replay_readouts(r.recording, setup.pipeline);
}

// Column `group` (q_world_imu, q_world_thorax_imu, angles) as an array, NaN
// where a row lacks it.
py::array_t<double> quaternions(const Recording& r, bool thorax) {
  const auto n = static_cast<py::ssize_t>(r.rows.size());
  auto out = new_array(n, 4);
  double* p = out.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const RecordingRow& row = r.rows[static_cast<std::size_t>(i)];
    const std::optional<Rotation> q =
        thorax ? row.q_world_thorax_imu : std::optional<Rotation>(row.q_world_imu);
    const auto w = q ? q->wxyz() : std::array<double, 4>{nan(), nan(), nan(), nan()};
    for (std::size_t k = 0; k < 4; ++k) {
      p[4 * i + static_cast<py::ssize_t>(k)] = w[k];
    }
  }
  return out;
}

void write(const std::string& path, const DoubleArray& t_s, const DoubleArray& q_world_imu,
           const py::object& q_world_thorax_imu, const py::object& angles_deg,
           const std::string& source, const std::string& calibration, const py::object& mounting,
           bool overwrite) {
  if (t_s.ndim() != 1) {
    raise(Error{ErrorCode::parse, "t_s: expected a one-dimensional array of times (s)"});
  }
  const py::ssize_t n = t_s.shape(0);
  const QuaternionRows imu = quaternion_rows(q_world_imu, "q_world_imu");
  if (imu.rows != n || imu.single) {
    raise(Error{ErrorCode::parse, "q_world_imu: expected one quaternion per time (N x 4)"});
  }
  std::optional<DoubleArray> thorax_array;
  std::optional<QuaternionRows> thorax;
  if (!q_world_thorax_imu.is_none()) {
    thorax_array = q_world_thorax_imu.cast<DoubleArray>();
    thorax = quaternion_rows(*thorax_array, "q_world_thorax_imu");
    if (thorax->rows != n || thorax->single) {
      raise(
          Error{ErrorCode::parse, "q_world_thorax_imu: expected one quaternion per time (N x 4)"});
    }
  }
  std::optional<DoubleArray> angles;
  if (!angles_deg.is_none()) {
    angles = angles_deg.cast<DoubleArray>();
    if (angles->ndim() != 2 || angles->shape(0) != n || angles->shape(1) != 5) {
      raise(Error{ErrorCode::parse,
                  "angles_deg: expected N x 5 (plane, elevation, axial, swing, spin, degrees)"});
    }
  }
  if (!overwrite && std::filesystem::exists(path)) {
    raise(Error{ErrorCode::io, path + " exists: pass overwrite=True to replace it"});
  }
  readout_io::RecordingHeader header;
  header.created_utc = readout_io::utc_timestamp_now();
  header.source = source;
  header.calibration = calibration;
  if (!mounting.is_none()) {
    header.mounting = mounting_from(mounting.cast<py::dict>());
  }
  auto writer = value_or_raise(readout_io::RecordingWriter::create(path, header));
  const double* t = t_s.data();
  for (py::ssize_t i = 0; i < n; ++i) {
    RecordingRow row;
    row.t_s = t[i];
    row.q_world_imu = rotation_row(imu, i, "q_world_imu");
    if (thorax) {
      row.q_world_thorax_imu = rotation_row(*thorax, i, "q_world_thorax_imu");
    }
    if (angles) {
      const double* a = angles->data() + 5 * i;
      row.angles = readout_io::RecordedAngles{deg_to_rad(a[0]), deg_to_rad(a[1]), deg_to_rad(a[2]),
                                              deg_to_rad(a[3]), deg_to_rad(a[4])};
    }
    check_or_raise(writer.write(row));
  }
  check_or_raise(writer.close());
}

}  // namespace

void bind_recordings(py::module_& m) {
  py::class_<PyRecording>(m, "Recording",
                          "A recording of `swingspin readout --record` (read_recording()).")
      .def_property_readonly(
          "t_s",
          [](const PyRecording& r) {
            auto out = new_array(static_cast<py::ssize_t>(r.recording.rows.size()));
            double* p = out.mutable_data();
            for (std::size_t i = 0; i < r.recording.rows.size(); ++i) {
              p[i] = r.recording.rows[i].t_s;
            }
            return out;
          },
          "The rows' times (s), an array of N.")
      .def_property_readonly(
          "q_world_imu", [](const PyRecording& r) { return quaternions(r.recording, false); },
          "The humerus sensor's orientations (sensor -> world), N x 4, w first.")
      .def_property_readonly(
          "q_world_thorax_imu",
          [](const PyRecording& r) -> py::object {
            for (const RecordingRow& row : r.recording.rows) {
              if (row.q_world_thorax_imu) {
                return quaternions(r.recording, true);
              }
            }
            return py::none();
          },
          "The sternum sensor's orientations, N x 4 (NaN rows where a row lacks it), or None "
          "for a one-sensor recording.")
      .def_property_readonly(
          "recorded_angles_deg",
          [](const PyRecording& r) {
            const auto n = static_cast<py::ssize_t>(r.recording.rows.size());
            auto out = new_array(n, 5);
            double* p = out.mutable_data();
            for (py::ssize_t i = 0; i < n; ++i) {
              const auto& a = r.recording.rows[static_cast<std::size_t>(i)].angles;
              const std::array<double, 5> v =
                  a ? std::array<double, 5>{rad_to_deg(a->plane_rad), rad_to_deg(a->elevation_rad),
                                            rad_to_deg(a->axial_rad), rad_to_deg(a->swing_rad),
                                            rad_to_deg(a->spin_rad)}
                    : std::array<double, 5>{nan(), nan(), nan(), nan(), nan()};
              for (std::size_t k = 0; k < 5; ++k) {
                p[5 * i + static_cast<py::ssize_t>(k)] = v[k];
              }
            }
            return out;
          },
          "The angles as recorded, N x 5: plane, elevation, axial (ISB), swing, spin, degrees "
          "(NaN where a row has none).")
      .def_property_readonly(
          "lines",
          [](const PyRecording& r) {
            std::vector<std::size_t> out;
            out.reserve(r.recording.rows.size());
            for (const RecordingRow& row : r.recording.rows) {
              out.push_back(row.line);
            }
            return out;
          },
          "Each row's line in the file (1-based).")
      .def_property_readonly(
          "header",
          [](const PyRecording& r) {
            const auto& h = r.recording.header;
            py::dict d;
            d["created_utc"] = h.created_utc;
            d["source"] = h.source;
            d["calibration"] = h.calibration;
            d["mounting"] = h.mounting ? mounting_dict(*h.mounting) : py::none();
            return d;
          },
          "created_utc, source, calibration (empty: none) and the mounting (or None).")
      .def_property_readonly(
          "warnings", [](const PyRecording& r) { return r.recording.warnings; },
          "What the reader tolerated (a cut-short last row), as file:line: what.")
      .def("__len__", [](const PyRecording& r) { return r.recording.rows.size(); })
      .def(
          "replay",
          [](const PyRecording& r, const std::string& rig) {
            return readout_columns(replayed(r, rig), true);
          },
          py::arg("rig") = "",
          "The readout of every row as `swingspin replay` computes it (the header's mounting "
          "and calibration; `rig`: the rig file for a recording without a mounting, default the "
          "gimbal): a dict of arrays t_s, q_thorax_humerus (N x 4), plane_deg, elevation_deg, "
          "axial_deg, swing_deg, spin_deg, spin_defined, globe_plane_deg, globe_elevation_deg.")
      .def(
          "check",
          [](const PyRecording& r, const std::string& rig) {
            return readout_io::check_recording(r.recording, replayed(r, rig), r.name);
          },
          py::arg("rig") = "",
          "The warnings `swingspin replay` prints (time going backwards, recorded angles that "
          "disagree with the recomputed ones), each naming file:line.")
      .def(
          "opensense_orientations",
          [](const PyRecording& r) { return readout_io::opensense_orientations(r.recording); },
          "The text of `replay --export-sto`: an OpenSense orientations file.")
      .def(
          "motion_file",
          [](const PyRecording& r, const std::string& rig) {
            return readout_io::motion_file(replayed(r, rig),
                                           std::filesystem::path(r.name).filename().string());
          },
          py::arg("rig") = "", "The text of `replay --export-mot`: an OpenSim motion file.")
      .def(
          "svg_plot",
          [](const PyRecording& r, const std::string& rig) {
            return readout_io::svg_plot(replayed(r, rig),
                                        std::filesystem::path(r.name).filename().string(),
                                        r.recording.header.source);
          },
          py::arg("rig") = "", "The text of `replay --plot`: an SVG plot.");

  m.def("read_recording", &read, py::arg("path"),
        "Reads a recording (swingspin.Error naming file:line and column for a bad one).");
  m.def("write_recording", &write, py::arg("path"), py::arg("t_s"), py::arg("q_world_imu"),
        py::arg("q_world_thorax_imu") = py::none(), py::arg("angles_deg") = py::none(),
        py::arg("source") = "python", py::arg("calibration") = "", py::arg("mounting") = py::none(),
        py::arg("overwrite") = false,
        "Writes a recording swingspin replay reads: times (N), the humerus sensor's "
        "orientations (N x 4, w first), optionally the sternum sensor's and the angles (N x 5, "
        "degrees), and the mounting the readout used (a dict like Recording.header['mounting']). "
        "An existing file is replaced only with overwrite=True.");
  m.def(
      "read_calibration",
      [](const std::string& path) {
        const readout_io::CalibrationFile f = value_or_raise(readout_io::load_calibration(path));
        const SegmentCalibration& c = f.calibration;
        py::dict d;
        d["created_utc"] = f.created_utc;
        d["pose_name"] = c.pose_name;
        d["heading_source"] = std::string(to_string(c.heading_source));
        d["up_world"] = to_array(c.up_world);
        d["mounting"] = mounting_dict(c.mounting);
        d["t_start_s"] = c.t_start_s;
        d["t_end_s"] = c.t_end_s;
        d["q_world_imu_static"] = to_array(c.q_world_imu_static.wxyz());
        d["static_rms_deviation_deg"] = rad_to_deg(c.quality.static_rms_deviation_rad);
        return d;
      },
      py::arg("path"),
      "Reads a calibration file of `swingspin calibrate`: the mounting (quaternions w first), "
      "the world's vertical, the pose, the static window and its stillness.");
}

}  // namespace swingspin::python
