// The core: rotations, the essay's operations (as `swingspin frames` does
// them: the same requests, answers and messages), and the readouts of
// arrays of quaternions, looped in C++.
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bindings.hpp"
#include "frames_cmd.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/core/swing_spin.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/parse_json.hpp"

namespace swingspin::python {
namespace {

using nlohmann::json;

// Python values (numbers, bools, strings, None, sequences, numpy arrays,
// dicts with string keys) as JSON, for the command line's requests.
json to_json(const py::handle& h) {
  if (h.is_none()) {
    return nullptr;
  }
  if (py::isinstance<py::bool_>(h)) {
    return h.cast<bool>();
  }
  if (py::isinstance<py::int_>(h)) {
    return h.cast<double>();
  }
  if (py::isinstance<py::float_>(h)) {
    return h.cast<double>();
  }
  if (py::isinstance<py::str>(h)) {
    return h.cast<std::string>();
  }
  if (py::isinstance<py::array>(h)) {
    return to_json(h.attr("tolist")());
  }
  if (py::hasattr(h, "dtype") && py::hasattr(h, "item")) {  // a numpy scalar
    return to_json(h.attr("item")());
  }
  if (py::isinstance<py::dict>(h)) {
    json out = json::object();
    for (const auto& [k, v] : h.cast<py::dict>()) {
      out[py::str(k).cast<std::string>()] = to_json(v);
    }
    return out;
  }
  if (py::isinstance<py::sequence>(h)) {
    json out = json::array();
    for (const auto& v : h.cast<py::sequence>()) {
      out.push_back(to_json(v));
    }
    return out;
  }
  raise(Error{ErrorCode::parse, "cannot pass a " +
                                    py::str(py::type::of(h).attr("__name__")).cast<std::string>() +
                                    " to swingspin (numbers, lists, arrays, dicts)"});
}

py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return py::none();
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    case json::value_t::string:
      return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list out;
      for (const json& v : j) {
        out.append(to_python(v));
      }
      return out;
    }
    case json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : j.items()) {
        out[py::str(k)] = to_python(v);
      }
      return out;
    }
    default:
      return py::none();
  }
}

py::object frames_call(cli::FramesOp op, const json& request) {
  return to_python(value_or_raise(cli::frames_request(op, request, cli::FramesOptions{})));
}

json rotation_request(const Rotation& r) {
  const auto q = r.wxyz();
  return json{{"quaternion", {q[0], q[1], q[2], q[3]}}};
}

Rotation rotation_of(const json& j) {
  return value_or_raise(swingspin::json::rotation_from_json(j, "rotation"));
}

std::string repr(const Rotation& r) {
  const auto q = r.wxyz();
  return "swingspin.Rotation(" + std::to_string(q[0]) + ", " + std::to_string(q[1]) + ", " +
         std::to_string(q[2]) + ", " + std::to_string(q[3]) + ")";
}

double nan() {
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

py::dict readout_columns(const std::vector<AnatomicalReadout>& rs, bool with_time) {
  const auto n = static_cast<py::ssize_t>(rs.size());
  auto t = new_array(n);
  auto plane = new_array(n);
  auto elevation = new_array(n);
  auto axial = new_array(n);
  auto swing = new_array(n);
  auto spin = new_array(n);
  auto globe_plane = new_array(n);
  auto globe_elevation = new_array(n);
  auto helical = new_array(n);
  auto helical_axis = new_array(n, 3);
  auto canonical = new_array(n, 4);
  py::array_t<bool> spin_defined(n);
  double* pt = t.mutable_data();
  double* pp = plane.mutable_data();
  double* pe = elevation.mutable_data();
  double* pa = axial.mutable_data();
  double* psw = swing.mutable_data();
  double* psp = spin.mutable_data();
  double* pgp = globe_plane.mutable_data();
  double* pge = globe_elevation.mutable_data();
  double* ph = helical.mutable_data();
  double* pha = helical_axis.mutable_data();
  double* pq = canonical.mutable_data();
  bool* pd = spin_defined.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const AnatomicalReadout& r = rs[static_cast<std::size_t>(i)];
    pt[i] = r.t_s;
    pp[i] = rad_to_deg(r.isb.plane_rad);
    pe[i] = rad_to_deg(r.isb.elevation_rad);
    pa[i] = rad_to_deg(r.isb.axial_rad);
    psw[i] = rad_to_deg(r.swing_spin.swing_rad);
    psp[i] = r.swing_spin.spin_defined ? rad_to_deg(r.swing_spin.spin_rad) : nan();
    pd[i] = r.swing_spin.spin_defined;
    pgp[i] = r.globe.plane_defined ? rad_to_deg(r.globe.plane_rad) : nan();
    pge[i] = rad_to_deg(r.globe.elevation_rad);
    ph[i] = rad_to_deg(r.helical.angle_rad);
    for (int k = 0; k < 3; ++k) {
      pha[3 * i + k] = r.helical.axis_thorax ? (*r.helical.axis_thorax)[k] : nan();
    }
    const auto w = r.q_thorax_humerus.wxyz();
    for (std::size_t k = 0; k < 4; ++k) {
      pq[4 * i + static_cast<py::ssize_t>(k)] = w[k];
    }
  }
  py::dict out;
  if (with_time) {
    out["t_s"] = t;
  }
  out["q_thorax_humerus"] = canonical;
  out["plane_deg"] = plane;
  out["elevation_deg"] = elevation;
  out["axial_deg"] = axial;
  out["swing_deg"] = swing;
  out["spin_deg"] = spin;
  out["spin_defined"] = spin_defined;
  out["globe_plane_deg"] = globe_plane;
  out["globe_elevation_deg"] = globe_elevation;
  out["helical_angle_deg"] = helical;
  out["helical_axis"] = helical_axis;
  return out;
}

void bind_core(py::module_& m) {
  py::class_<Rotation>(m, "Rotation",
                       "A rotation, as a unit quaternion w, x, y, z. R * v turns a vector by "
                       "Euler's formula R v R^-1; R2 * R1 is R1 then R2.")
      .def(py::init([](double w, double x, double y, double z) {
             // Unit to rounding: kept to the bit (as the arrays are);
             // otherwise normalised, or refused, as `frames` does.
             const std::array<double, 4> q{w, x, y, z};
             const QuaternionRows one{q.data(), 1, true};
             const double norm = std::sqrt(w * w + x * x + y * y + z * z);
             if (std::abs(norm - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()) {
               return rotation_row(one, 0, "rotation");
             }
             return rotation_of(json{{"quaternion", {w, x, y, z}}});
           }),
           py::arg("w"), py::arg("x"), py::arg("y"), py::arg("z"),
           "From a quaternion w, x, y, z (normalised; a zero or non-finite one raises "
           "swingspin.Error, as `swingspin frames` refuses it).")
      .def_static("identity", &Rotation::identity, "The identity rotation.")
      .def_static(
          "from_wxyz",
          [](const DoubleArray& q) {
            const QuaternionRows rows = quaternion_rows(q, "rotation");
            if (!rows.single) {
              raise(Error{ErrorCode::parse, "rotation: expected one quaternion of 4 numbers"});
            }
            return rotation_row(rows, 0, "rotation");
          },
          py::arg("q"), "From an array of 4 numbers w, x, y, z (normalised).")
      .def_static(
          "from_axis_angle",
          [](const DoubleArray& axis, double angle_deg) {
            return rotation_of(json{{"axis", to_json(axis)}, {"angle_deg", angle_deg}});
          },
          py::arg("axis"), py::arg("angle_deg"),
          "angle_deg about axis (normalised; right-hand rule).")
      .def_static(
          "from_matrix",
          [](const DoubleArray& m3) {
            return value_or_raise(Rotation::from_matrix(matrix3(m3, "matrix")));
          },
          py::arg("matrix"), "From a 3 x 3 rotation matrix (orthonormal, determinant +1).")
      .def_static(
          "between",
          [](const DoubleArray& a, const DoubleArray& b) {
            return value_or_raise(Rotation::between(vector3(a, "from"), vector3(b, "to")));
          },
          py::arg("from_vector"), py::arg("to_vector"),
          "The smallest rotation carrying the direction of one vector onto another's.")
      .def_static(
          "from_isb",
          [](double plane_deg, double elevation_deg, double axial_deg) {
            check_or_raise(check_isb_deg(plane_deg, elevation_deg, axial_deg));
            return rotation_from_isb(deg_to_rad(plane_deg), deg_to_rad(elevation_deg),
                                     deg_to_rad(axial_deg));
          },
          py::arg("plane_deg"), py::arg("elevation_deg"), py::arg("axial_deg"),
          "q_thorax_humerus from the ISB humerothoracic angles (Y-X'-Y'': plane of elevation, "
          "elevation positive raised, axial rotation positive internal).")
      .def_property_readonly("w", &Rotation::w)
      .def_property_readonly("x", &Rotation::x)
      .def_property_readonly("y", &Rotation::y)
      .def_property_readonly("z", &Rotation::z)
      .def_property_readonly(
          "wxyz", [](const Rotation& r) { return to_array(r.wxyz()); },
          "The quaternion as an array w, x, y, z.")
      .def(
          "matrix", [](const Rotation& r) { return to_array(r.matrix()); },
          "The 3 x 3 rotation matrix (v' = M v).")
      .def(
          "apply",
          [](const Rotation& r, const DoubleArray& v) {
            return to_array(r.apply(vector3(v, "vector")));
          },
          py::arg("vector"), "The vector turned by the rotation.")
      .def("__mul__", [](const Rotation& a, const Rotation& b) { return a * b; })
      .def("__mul__", [](const Rotation& r,
                         const DoubleArray& v) { return to_array(r.apply(vector3(v, "vector"))); })
      .def("inverse", &Rotation::inverse)
      .def("canonical", &Rotation::canonical, "The same rotation with w >= 0.")
      .def_property_readonly(
          "angle_deg", [](const Rotation& r) { return rad_to_deg(r.angle_rad()); },
          "The rotation's angle in [0, 180].")
      .def_property_readonly(
          "axis",
          [](const Rotation& r) -> py::object {
            const auto a = r.axis();
            if (!a) {
              return py::none();
            }
            return to_array(*a);
          },
          "The unit axis (right-handed with angle_deg), or None for the identity.")
      .def(
          "angular_distance_deg",
          [](const Rotation& a, const Rotation& b) {
            return rad_to_deg(a.angular_distance_rad(b));
          },
          py::arg("other"), "The angle of the rotation between the two, in [0, 180].")
      .def("slerp", &Rotation::slerp, py::arg("t"), py::arg("to"),
           "Spherical linear interpolation: t = 0 is this rotation, 1 is `to`.")
      .def(
          "isb",
          [](const Rotation& r) {
            const IsbAngles a = isb_from_rotation(r);
            return py::make_tuple(rad_to_deg(a.plane_rad), rad_to_deg(a.elevation_rad),
                                  rad_to_deg(a.axial_rad));
          },
          "The ISB angles (plane_deg, elevation_deg, axial_deg) of this rotation as "
          "q_thorax_humerus.")
      .def("__repr__", &repr);

  // --- the essay's operations, as `swingspin frames` -------------------------
  m.def(
      "rotate",
      [](const Rotation& rotation, const py::dict& framed_vector, const py::object& center) {
        json req{{"rotation", rotation_request(rotation)},
                 {"framed_vector", to_json(framed_vector)}};
        if (!center.is_none()) {
          req["center"] = to_json(center);
        }
        return frames_call(cli::FramesOp::rotate, req)["framed_vector"];
      },
      py::arg("rotation"), py::arg("framed_vector"), py::arg("center") = py::none(),
      "Euler's formula on a framed vector {'L', 'E', 'F1', 'F2', 'F3'} (as `swingspin frames "
      "rotate`); with `center`, about the axis through it. Returns the rotated framed vector.");
  m.def(
      "ratio",
      [](const py::object& beta, const py::object& alpha) {
        return frames_call(cli::FramesOp::ratio,
                           json{{"beta", to_json(beta)}, {"alpha", to_json(alpha)}});
      },
      py::arg("beta"), py::arg("alpha"),
      "The quaternion beta * alpha^-1 of two vectors (as `swingspin frames ratio`): "
      "{'quaternion', 'tensor', 'angle_deg', 'axis'}.");
  m.def(
      "decompose",
      [](const Rotation& rotation, const py::object& axis) {
        return frames_call(cli::FramesOp::decompose,
                           json{{"rotation", rotation_request(rotation)}, {"axis", to_json(axis)}});
      },
      py::arg("rotation"), py::arg("axis"),
      "Swing then spin relative to `axis`, rotation = spin * swing (as `swingspin frames "
      "decompose`): {'rotation', 'swing', 'spin', 'kind'}.");
  m.def(
      "solve_frames",
      [](const py::object& from, const py::object& to, const std::string& axis) {
        return frames_call(cli::FramesOp::solve,
                           json{{"from", to_json(from)}, {"to", to_json(to)}, {"axis", axis}});
      },
      py::arg("from_frame"), py::arg("to_frame"), py::arg("axis") = "F1",
      "The rotation carrying one frame {'F1', 'F2', 'F3'} onto another (as `swingspin frames "
      "solve`): exact for congruent frames, else the least-squares best fit ('exact' False, "
      "'residual_rms').");

  // --- readouts of arrays, looped here ----------------------------------------
  m.def(
      "isb_angles",
      [](const DoubleArray& q) {
        const QuaternionRows rows = quaternion_rows(q, "q_thorax_humerus");
        auto out = new_array(rows.rows, 3);
        double* p = out.mutable_data();
        for (py::ssize_t i = 0; i < rows.rows; ++i) {
          const IsbAngles a = isb_from_rotation(rotation_row(rows, i, "q_thorax_humerus"));
          p[3 * i] = rad_to_deg(a.plane_rad);
          p[3 * i + 1] = rad_to_deg(a.elevation_rad);
          p[3 * i + 2] = rad_to_deg(a.axial_rad);
        }
        return out;
      },
      py::arg("q_thorax_humerus"),
      "ISB angles of N x 4 quaternions (w first): an N x 3 array plane_deg, elevation_deg, "
      "axial_deg.");
  m.def(
      "rotations_from_isb",
      [](const DoubleArray& angles_deg) {
        if (angles_deg.ndim() != 2 || angles_deg.shape(1) != 3) {
          raise(Error{ErrorCode::parse,
                      "angles_deg: expected an N x 3 array plane_deg, elevation_deg, axial_deg"});
        }
        const double* a = angles_deg.data();
        const py::ssize_t n = angles_deg.shape(0);
        auto out = new_array(n, 4);
        double* p = out.mutable_data();
        for (py::ssize_t i = 0; i < n; ++i) {
          check_or_raise(check_isb_deg(a[3 * i], a[3 * i + 1], a[3 * i + 2]));
          const auto q = rotation_from_isb(deg_to_rad(a[3 * i]), deg_to_rad(a[3 * i + 1]),
                                           deg_to_rad(a[3 * i + 2]))
                             .canonical()
                             .wxyz();
          for (std::size_t k = 0; k < 4; ++k) {
            p[4 * i + static_cast<py::ssize_t>(k)] = q[k];
          }
        }
        return out;
      },
      py::arg("angles_deg"), "N x 4 quaternions (w first, canonical) from N x 3 ISB angles.");
  m.def(
      "readout",
      [](const DoubleArray& q, const py::object& reference) {
        const QuaternionRows rows = quaternion_rows(q, "q_thorax_humerus");
        AnatomicalOptions options;
        if (!reference.is_none()) {
          options.q_thorax_humerus_reference = reference.cast<Rotation>();
        }
        std::vector<AnatomicalReadout> readouts;
        readouts.reserve(static_cast<std::size_t>(rows.rows));
        for (py::ssize_t i = 0; i < rows.rows; ++i) {
          readouts.push_back(
              anatomical_readout(rotation_row(rows, i, "q_thorax_humerus"), options));
        }
        return readout_columns(readouts, false);
      },
      py::arg("q_thorax_humerus"), py::arg("reference") = py::none(),
      "Every readout of N x 4 quaternions q_thorax_humerus (w first), each on its own (no "
      "plane held through singular poses: replay() does that as the live readout does): a dict "
      "of arrays plane_deg, elevation_deg, axial_deg (ISB), swing_deg, spin_deg (NaN where "
      "undefined, spin_defined), globe_plane_deg (NaN at the poles), globe_elevation_deg, "
      "helical_angle_deg, helical_axis (N x 3, NaN for the identity) and the canonical "
      "q_thorax_humerus. `reference`: the reference pose of swing and spin (default hanging).");
}

}  // namespace swingspin::python
