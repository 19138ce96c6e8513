// A simulated rig session through the rig library (swingspin::rig), as
// `swingspin drive` opens one without --port: move to ISB targets or run a
// sequence file, and read the pose the simulated sensor measures.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/planner.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sequence/sequence.hpp"

namespace swingspin::python {
namespace {

using rig::MoveResult;
using rig::RigSession;

}  // namespace

// The default rig file: $SWINGSPIN_RIG, else the one installed beside the
// module (PREFIX/share/swingspin/rigs, the module being in
// PREFIX/lib/pythonX/...-packages), else the command line's default (the
// source tree's, for the module in the build tree).
std::string default_rig_file() {
  if (const char* env = std::getenv("SWINGSPIN_RIG"); env != nullptr && *env != '\0') {
    return env;
  }
  static const int anchor = 0;  // an address inside the module
  Dl_info info{};
  if (dladdr(&anchor, &info) != 0 && info.dli_fname != nullptr) {
    const std::filesystem::path module(info.dli_fname);
    const std::filesystem::path installed = module.parent_path().parent_path().parent_path() /
                                            ".." / "share" / "swingspin" / "rigs" /
                                            "gimbal_yxy.toml";
    std::error_code ec;
    if (std::filesystem::is_regular_file(installed, ec)) {
      return installed.lexically_normal().string();
    }
  }
  return rigfile::default_rig_path();
}

namespace {

class SimulatedRig {
 public:
  explicit SimulatedRig(const std::string& rig_file)
      : path_(rig_file.empty() ? default_rig_file() : rig_file),
        rig_(value_or_raise(rigfile::load_rig_file(path_))),
        session_(value_or_raise(RigSession::open_simulated(rig_, rig::SessionOptions{}))) {}

  py::dict move_to(const Rotation& target, const std::string& mode) {
    const PlanMode m = value_or_raise(parse_plan_mode(mode));
    return result(value_or_raise(session_->move_to(target, m)));
  }

  py::dict move_to_isb(double plane_deg, double elevation_deg, double axial_deg,
                       const std::string& mode) {
    check_or_raise(check_isb_deg(plane_deg, elevation_deg, axial_deg));
    return move_to(
        rotation_from_isb(deg_to_rad(plane_deg), deg_to_rad(elevation_deg), deg_to_rad(axial_deg)),
        mode);
  }

  py::list run_sequence(const std::string& path) {
    const sequence::Sequence seq =
        value_or_raise(sequence::load_sequence_file(path, session_->measured_orientation()));
    py::list out;
    for (const sequence::Step& step : seq.steps) {
      if (step.kind == sequence::StepKind::wait) {
        session_->hold(step.wait_s);
        continue;
      }
      auto moved = session_->move_to(step.target, step.mode);
      if (!moved) {
        raise(Error{moved.error().code,
                    path + ":" + std::to_string(step.line) + ": " + moved.error().message});
      }
      py::dict d = result(*moved);
      d["line"] = step.line;
      d["label"] = step.label.empty() ? step.text : step.label;
      out.append(d);
    }
    return out;
  }

  [[nodiscard]] Rotation pose() const { return session_->measured_orientation().canonical(); }
  void hold(double seconds) {
    if (!(seconds >= 0.0 && seconds <= 3600.0)) {
      raise(Error{ErrorCode::out_of_range, "hold: seconds must be within 0..3600"});
    }
    session_->hold(seconds);
  }
  [[nodiscard]] double time_s() const { return session_->time_s(); }
  [[nodiscard]] const std::string& rig_file() const { return path_; }
  [[nodiscard]] const std::string& name() const { return rig_.name; }

 private:
  static py::tuple isb_tuple(const Rotation& r) {
    const IsbAngles a = isb_from_rotation(r);
    return py::make_tuple(rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                          rad_to_deg(a.axial_rad));
  }
  static py::dict result(const MoveResult& m) {
    py::dict d;
    d["target"] = m.target.canonical();
    d["reached"] = m.reached.canonical();
    d["target_isb_deg"] = isb_tuple(m.target);
    d["reached_isb_deg"] = isb_tuple(m.reached);
    d["error_deg"] = rad_to_deg(m.error_rad);
    d["time_s"] = m.time_taken_s;
    d["swing_deg"] = rad_to_deg(m.swing_spin.swing_angle_rad);
    d["spin_deg"] = rad_to_deg(m.swing_spin.spin_angle_rad);
    return d;
  }

  std::string path_;
  RigDescription rig_;
  std::unique_ptr<RigSession> session_;
};

}  // namespace

void bind_rig(py::module_& m) {
  py::class_<SimulatedRig>(m, "SimulatedRig",
                           "The simulated rig (servos, model and sensor in process, on a "
                           "simulated clock), as `swingspin drive` runs it without --port.")
      .def(py::init<const std::string&>(), py::arg("rig_file") = "",
           "Opens a session on a rig file (default: the shipped gimbal); the arm starts "
           "hanging.")
      .def("move_to", &SimulatedRig::move_to, py::arg("target"),
           py::arg("mode") = "swing_then_spin",
           "Plans, runs and settles a move to q_thorax_humerus `target` (mode: "
           "swing_then_spin, direct or joint). Returns target, reached (measured), their ISB "
           "angles, error_deg, time_s, swing_deg and spin_deg of the planned rotation.")
      .def("move_to_isb", &SimulatedRig::move_to_isb, py::arg("plane_deg"),
           py::arg("elevation_deg"), py::arg("axial_deg"), py::arg("mode") = "swing_then_spin",
           "move_to() an ISB target in degrees.")
      .def("run_sequence", &SimulatedRig::run_sequence, py::arg("path"),
           "Runs a sequence file from where the arm is: one result per move (with its line and "
           "label); an error names the file and line.")
      .def("pose", &SimulatedRig::pose, "Where the simulated sensor measures the arm.")
      .def(
          "isb",
          [](const SimulatedRig& r) {
            const IsbAngles a = isb_from_rotation(r.pose());
            return py::make_tuple(rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                                  rad_to_deg(a.axial_rad));
          },
          "The measured pose's ISB angles (plane_deg, elevation_deg, axial_deg).")
      .def("hold", &SimulatedRig::hold, py::arg("seconds"), "Holds the pose for rig time.")
      .def_property_readonly("time_s", &SimulatedRig::time_s, "Rig time (s).")
      .def_property_readonly("rig_file", &SimulatedRig::rig_file)
      .def_property_readonly("name", &SimulatedRig::name);
}

}  // namespace swingspin::python
