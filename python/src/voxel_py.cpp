// The value-map optimiser over numpy arrays: float64 (X, Y, Z) maps in C
// order are read in place (ConstVoxelMap), never copied. Anything else is a
// TypeError naming what is expected: converting silently would hide a copy
// of up to a gigabyte per call.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

namespace vireskill::python {
namespace {

using MapArray = py::array;

ConstVoxelMap map_of(const MapArray& a, const char* name) {
  const std::string hint = " (np.ascontiguousarray(" + std::string(name) + ", dtype=np.float64) makes one)";
  if (!py::isinstance<py::array_t<double>>(a))  // an equivalent dtype, not only numpy's float64 singleton
    throw py::type_error(std::string(name) + " must be a float64 array of shape (X, Y, Z), not " +
                         py::str(a.dtype()).cast<std::string>() + hint);
  if (!(a.flags() & py::array::c_style))
    throw py::type_error(std::string(name) + " must be C-contiguous (row-major, numpy's default), not a strided or "
                                             "Fortran-order view" + hint);
  if (a.ndim() != 3)
    throw py::value_error(std::string(name) + " must have shape (X, Y, Z), not " + std::to_string(a.ndim()) + " dimensions");
  return ConstVoxelMap{GridShape{static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(2))},
                       static_cast<const double*>(a.data())};
}

py::array_t<double> path_array(const std::vector<Eigen::Vector3d>& path) {
  py::array_t<double> out({static_cast<py::ssize_t>(path.size()), py::ssize_t{3}});
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < path.size(); ++i)
    for (int k = 0; k < 3; ++k) m(static_cast<py::ssize_t>(i), k) = path[i][k];
  return out;
}

}  // namespace

void define_voxel(py::module_& m) {
  py::class_<OptimiserConfig>(m, "OptimiserConfig", "The optimiser's settings (VoxPoser's defaults; docs/voxel.md).")
      .def(py::init([](const std::string& mode, py::kwargs kwargs) {
             OptimiserConfig c;
             if (mode == "voxposer") c.mode = OptimiserMode::voxposer;
             else if (mode == "improved") c.mode = OptimiserMode::improved;
             else throw py::value_error("mode must be 'voxposer' or 'improved'");
             py::object self = py::cast(c);
             for (auto [k, v] : kwargs) {
               const auto key = k.cast<std::string>();
               if (!py::hasattr(self, key.c_str())) throw py::type_error("OptimiserConfig has no setting '" + key + "'");
               self.attr(key.c_str()) = v;
             }
             return self.cast<OptimiserConfig>();
           }),
           py::arg("mode") = "voxposer")
      .def_property(
          "mode", [](const OptimiserConfig& c) { return c.mode == OptimiserMode::voxposer ? "voxposer" : "improved"; },
          [](OptimiserConfig& c, const std::string& name) {
            if (name == "voxposer") c.mode = OptimiserMode::voxposer;
            else if (name == "improved") c.mode = OptimiserMode::improved;
            else throw py::value_error("mode must be 'voxposer' or 'improved'");
          })
      .def_readwrite("target_map_weight", &OptimiserConfig::target_map_weight)
      .def_readwrite("obstacle_map_weight", &OptimiserConfig::obstacle_map_weight)
      .def_readwrite("obstacle_map_gaussian_sigma", &OptimiserConfig::obstacle_map_gaussian_sigma)
      .def_readwrite("max_steps", &OptimiserConfig::max_steps)
      .def_readwrite("stop_threshold", &OptimiserConfig::stop_threshold)
      .def_readwrite("savgol_window_size", &OptimiserConfig::savgol_window_size)
      .def_readwrite("savgol_polyorder", &OptimiserConfig::savgol_polyorder)
      .def_readwrite("max_curvature", &OptimiserConfig::max_curvature)
      .def_readwrite("target_spacing", &OptimiserConfig::target_spacing)
      .def_readwrite("pushing_skip_per_k", &OptimiserConfig::pushing_skip_per_k)
      .def_readwrite("threads", &OptimiserConfig::threads)
      .def_readwrite("hard_obstacle_threshold", &OptimiserConfig::hard_obstacle_threshold)
      .def_readwrite("improved_cost_weight", &OptimiserConfig::improved_cost_weight)
      .def_readwrite("improved_free_obstacle_cost", &OptimiserConfig::improved_free_obstacle_cost)
      .def_readwrite("improved_waypoint_spacing", &OptimiserConfig::improved_waypoint_spacing)
      .def_readwrite("max_expansions", &OptimiserConfig::max_expansions);

  py::class_<VoxelPath>(m, "VoxelPath", "An optimised path: path (N, 3) fractional voxels, raw_path (M, 3) voxels.")
      .def_property_readonly("path", [](const VoxelPath& p) { return path_array(p.path); })
      .def_property_readonly("raw_path", [](const VoxelPath& p) {
        std::vector<Eigen::Vector3d> raw;
        for (const auto& v : p.raw_path) raw.push_back(v.cast<double>());
        return path_array(raw);
      })
      .def_readonly("reached_target", &VoxelPath::reached_target)
      .def_readonly("stopped", &VoxelPath::stopped)
      .def_readonly("expansions", &VoxelPath::expansions)
      .def("__repr__", [](const VoxelPath& p) {
        return "VoxelPath(" + std::to_string(p.path.size()) + " points, reached_target=" +
               (p.reached_target ? "True" : "False") + ")";
      });

  py::class_<ValueMapOptimiser>(m, "ValueMapOptimiser",
                                "VoxPoser's path optimiser. One per thread; the GIL is released while it runs.")
      .def(py::init([](const OptimiserConfig& c) { return unwrap(ValueMapOptimiser::create(c)); }),
           py::arg("config") = OptimiserConfig{})
      .def_property_readonly("config", &ValueMapOptimiser::config)
      .def(
          "optimise",
          [](ValueMapOptimiser& o, const MapArray& affordance, const Eigen::Vector3i& start,
             std::optional<MapArray> avoidance, bool object_centric) {
            PlanRequest r;
            r.affordance = map_of(affordance, "affordance");
            if (avoidance) r.avoidance = map_of(*avoidance, "avoidance");
            r.start = start;
            r.object_centric = object_centric;
                        return unwrap(without_gil([&] { return o.optimise(r); }));
          },
          py::arg("affordance"), py::arg("start"), py::arg("avoidance") = std::nullopt, py::arg("object_centric") = false,
          "Plans a path from `start` (a voxel) to the voxels where affordance == 1. The maps must be\n"
          "C-contiguous float64 arrays of shape (X, Y, Z); they are read in place, never copied.")
      .def("cost_map", [](const ValueMapOptimiser& o) {
        VoxelGrid<double> g;
        unwrap(o.copy_cost_map(g));
        const auto s = g.shape();
        py::array_t<double> a({s.nx, s.ny, s.nz});
        std::copy(g.data().begin(), g.data().end(), a.mutable_data());
        return a;
      }, "The cost field C of the last call, (X, Y, Z) float64 (a copy, for display).");
}

}  // namespace vireskill::python
