// What the binding files share: the module's exception (swingspin.Error, a
// ValueError carrying the project's error code), and numpy arrays of
// quaternions (N x 4, w first) and vectors (N x 3) read and made in C++.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>

#include "swingspin/core/readout.hpp"
#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::python {

namespace py = pybind11;

/// A C-contiguous array of doubles (numpy converts a list or another dtype).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Creates swingspin.Error on `m` (once, at import).
void register_error(py::module_& m);
/// Raises swingspin.Error(message) with .code = the error code's name.
[[noreturn]] void raise(const Error& e);

/// The value of a Result, or swingspin.Error.
template <class T>
T value_or_raise(Result<T> r) {
  if (!r) {
    raise(r.error());
  }
  return std::move(r).value();
}
inline void check_or_raise(const Status& s) {
  if (!s) {
    raise(s.error());
  }
}

/// The rows of an (N, 4) array (or one (4,) quaternion: N = 1), checked:
/// parse naming `what` for another shape.
struct QuaternionRows {
  const double* data = nullptr;
  py::ssize_t rows = 0;
  bool single = false;  ///< given as one (4,) quaternion
};
QuaternionRows quaternion_rows(const DoubleArray& a, std::string_view what);

/// Row i as a rotation: normalised as the command line normalises
/// {"quaternion": [w, x, y, z]} (zero_length / non_finite otherwise, naming
/// `what` and the row).
Rotation rotation_row(const QuaternionRows& q, py::ssize_t i, std::string_view what);

/// A (3,) vector (parse naming `what` for another shape).
Eigen::Vector3d vector3(const DoubleArray& a, std::string_view what);
/// A 3 x 3 matrix (row-major in numpy).
Eigen::Matrix3d matrix3(const DoubleArray& a, std::string_view what);

py::array_t<double> to_array(const Eigen::Vector3d& v);
py::array_t<double> to_array(const Eigen::Matrix3d& m);
py::array_t<double> to_array(const std::array<double, 4>& wxyz);
/// A new (rows, cols) array.
py::array_t<double> new_array(py::ssize_t rows, py::ssize_t cols);
py::array_t<double> new_array(py::ssize_t rows);

/// The readouts as a dict of numpy columns, one row each, the names the
/// JSON encoder gives them: q_thorax_humerus (canonical, w first),
/// plane_deg, elevation_deg, axial_deg (ISB), swing_deg, spin_deg (NaN where
/// undefined) and spin_defined, globe_plane_deg (NaN at the poles),
/// globe_elevation_deg, helical_angle_deg, helical_axis (N x 3, NaN for the
/// identity); with `with_time` also t_s.
py::dict readout_columns(const std::vector<AnatomicalReadout>& rs, bool with_time);

/// The rig file used when none is given: $SWINGSPIN_RIG, the one installed
/// beside the module, else the command line's default.
std::string default_rig_file();

void bind_core(py::module_& m);
void bind_recordings(py::module_& m);
void bind_rig(py::module_& m);

}  // namespace swingspin::python
