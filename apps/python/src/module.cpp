// The Python module `swingspin`: the quaternion core, recordings and
// calibration files, and the simulated rig, for researchers who work in
// Python (docs/PYTHON.md). Quaternions are w first, angles in degrees at
// this edge as at the command line, and errors are swingspin.Error with the
// command line's messages.
#include <cmath>
#include <limits>
#include <string>

#include "bindings.hpp"

namespace swingspin::python {
namespace {

PyObject* g_error = nullptr;

}  // namespace

void register_error(py::module_& m) {
  g_error = PyErr_NewExceptionWithDoc(
      "swingspin.Error",
      "An error of the swingspin library: the message is the command line's, and .code is the "
      "error's kind (e.g. 'zero_length', 'parse', 'not_found').",
      PyExc_ValueError, nullptr);
  if (g_error == nullptr) {
    throw py::error_already_set();
  }
  m.add_object("Error", py::handle(g_error));
}

void raise(const Error& e) {
  auto instance =
      py::reinterpret_steal<py::object>(PyObject_CallFunction(g_error, "s", e.message.c_str()));
  if (!instance) {
    throw py::error_already_set();
  }
  instance.attr("code") = std::string(to_string(e.code));
  PyErr_SetObject(g_error, instance.ptr());
  throw py::error_already_set();
}

QuaternionRows quaternion_rows(const DoubleArray& a, std::string_view what) {
  QuaternionRows q;
  q.data = a.data();
  if (a.ndim() == 1 && a.shape(0) == 4) {
    q.rows = 1;
    q.single = true;
    return q;
  }
  if (a.ndim() == 2 && a.shape(1) == 4) {
    q.rows = a.shape(0);
    return q;
  }
  raise(Error{ErrorCode::parse, std::string(what) +
                                    ": expected quaternions w, x, y, z as an N x 4 array (or "
                                    "one of 4 numbers)"});
}

Rotation rotation_row(const QuaternionRows& q, py::ssize_t i, std::string_view what) {
  const double* p = q.data + 4 * i;
  // Unit to rounding (as a Rotation writes it): its bits are kept, so that
  // what is read from a file or an array goes back unchanged.
  const double norm = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
  if (std::abs(norm - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()) {
    return Rotation::from_unit(Eigen::Quaterniond(p[0], p[1], p[2], p[3]));
  }
  auto r = Rotation::from_quaternion(Quaternion::from_wxyz(p[0], p[1], p[2], p[3]));
  if (!r) {
    std::string where(what);
    if (!q.single) {
      where += " row " + std::to_string(i);
    }
    raise(Error{r.error().code, where + ": " + r.error().message});
  }
  return *r;
}

Eigen::Vector3d vector3(const DoubleArray& a, std::string_view what) {
  if (a.ndim() != 1 || a.shape(0) != 3) {
    raise(Error{ErrorCode::parse, std::string(what) + ": expected a vector of 3 numbers"});
  }
  const double* p = a.data();
  return {p[0], p[1], p[2]};
}

Eigen::Matrix3d matrix3(const DoubleArray& a, std::string_view what) {
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) {
    raise(Error{ErrorCode::parse, std::string(what) + ": expected a 3 x 3 array"});
  }
  const double* p = a.data();
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      m(r, c) = p[3 * r + c];
    }
  }
  return m;
}

py::array_t<double> new_array(py::ssize_t rows, py::ssize_t cols) {
  return py::array_t<double>({rows, cols});
}
py::array_t<double> new_array(py::ssize_t rows) {
  return py::array_t<double>(rows);
}

py::array_t<double> to_array(const Eigen::Vector3d& v) {
  auto out = new_array(3);
  double* p = out.mutable_data();
  for (int i = 0; i < 3; ++i) {
    p[i] = v[i];
  }
  return out;
}

py::array_t<double> to_array(const Eigen::Matrix3d& m) {
  auto out = new_array(3, 3);
  double* p = out.mutable_data();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      p[3 * r + c] = m(r, c);
    }
  }
  return out;
}

py::array_t<double> to_array(const std::array<double, 4>& wxyz) {
  auto out = new_array(4);
  double* p = out.mutable_data();
  for (std::size_t i = 0; i < 4; ++i) {
    p[i] = wxyz[i];
  }
  return out;
}

}  // namespace swingspin::python

PYBIND11_MODULE(swingspin, m) {
  namespace sp = swingspin::python;
  m.doc() =
      "swingspin: quaternion analysis of anatomical movement (the shoulder's ISB angles, swing "
      "and spin, the essay's operations), recordings and calibration files, and a simulated rig.\n"
      "\n"
      "Quaternions are w first (w, x, y, z) everywhere; arrays of them are N x 4. Angles are in "
      "degrees (suffix _deg). Errors raise swingspin.Error (a ValueError) with the command "
      "line's message and .code.";
  m.attr("__version__") = SWINGSPIN_VERSION;
  sp::register_error(m);
  sp::bind_core(m);
  sp::bind_recordings(m);
  sp::bind_rig(m);
}
