#pragma once
// Private: what the value-type binding files (values_py, observations_py,
// rollouts_py) share: the JSON-form methods, repr, and numpy views of points.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "python/src/bindings.hpp"

namespace vireskill::python {

/// to_json / from_json / __eq__ / pickling for a type with a JSON form.
template <class T, class Cls, class To, class From>
void json_form(Cls& cls, To to, From from) {
  cls.def("to_json", [to](const T& v) { return to(v); }, "The JSON text (docs/schema.md).");
  cls.def_static("from_json", [from](const std::string& text) { return unwrap(from(text)); }, py::arg("text"),
                 "Parses and validates JSON text; raises vireskill.DataError naming the bad path.");
  cls.def(py::pickle([to](const T& v) { return py::make_tuple(to(v)); },
                     [from](const py::tuple& t) { return unwrap(from(t[0].cast<std::string>())); }));
}

template <class T>
std::string repr_of(const T& s) {
  return py::repr(py::str(s)).template cast<std::string>();
}

/// doubles), alive as long as `owner`.
inline py::array_t<double> points_view(std::vector<Eigen::Vector3d>& pts, py::handle owner) {
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double));
  return py::array_t<double>({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}},
                             {static_cast<py::ssize_t>(sizeof(Eigen::Vector3d)), static_cast<py::ssize_t>(sizeof(double))},
                             pts.empty() ? nullptr : pts.front().data(), owner);
}

/// Points as an (N, 3) float64 array (copied) and back.
inline std::vector<Eigen::Vector3d> points_of(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("points must have shape (N, 3)");
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2)};
  return out;
}

inline Eigen::Vector4d wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace vireskill::python
