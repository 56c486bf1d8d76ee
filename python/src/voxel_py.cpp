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
  static const OptimiserConfig kDefaults{};
  py::class_<OptimiserConfig>(m, "OptimiserConfig", "The optimiser's settings (VoxPoser's defaults; docs/voxel.md).")
      // Every setting a keyword with its default (help() and the stubs show them all).
      .def(py::init([](const std::string& mode, double target_map_weight, double obstacle_map_weight, double obstacle_map_gaussian_sigma, int max_steps, double stop_threshold, int savgol_window_size, int savgol_polyorder, double max_curvature, double target_spacing, int pushing_skip_per_k, int threads, double hard_obstacle_threshold, double improved_cost_weight, double improved_free_obstacle_cost, double improved_waypoint_spacing, long max_expansions) {
             OptimiserConfig c;
             if (mode == "voxposer") c.mode = OptimiserMode::voxposer;
             else if (mode == "improved") c.mode = OptimiserMode::improved;
             else throw py::value_error("mode must be 'voxposer' or 'improved'");
             c.target_map_weight = target_map_weight;
             c.obstacle_map_weight = obstacle_map_weight;
             c.obstacle_map_gaussian_sigma = obstacle_map_gaussian_sigma;
             c.max_steps = max_steps;
             c.stop_threshold = stop_threshold;
             c.savgol_window_size = savgol_window_size;
             c.savgol_polyorder = savgol_polyorder;
             c.max_curvature = max_curvature;
             c.target_spacing = target_spacing;
             c.pushing_skip_per_k = pushing_skip_per_k;
             c.threads = threads;
             c.hard_obstacle_threshold = hard_obstacle_threshold;
             c.improved_cost_weight = improved_cost_weight;
             c.improved_free_obstacle_cost = improved_free_obstacle_cost;
             c.improved_waypoint_spacing = improved_waypoint_spacing;
             c.max_expansions = max_expansions;
             return c;
           }),
           py::arg("mode") = "voxposer", py::kw_only(), py::arg("target_map_weight") = kDefaults.target_map_weight, py::arg("obstacle_map_weight") = kDefaults.obstacle_map_weight, py::arg("obstacle_map_gaussian_sigma") = kDefaults.obstacle_map_gaussian_sigma, py::arg("max_steps") = kDefaults.max_steps, py::arg("stop_threshold") = kDefaults.stop_threshold, py::arg("savgol_window_size") = kDefaults.savgol_window_size, py::arg("savgol_polyorder") = kDefaults.savgol_polyorder, py::arg("max_curvature") = kDefaults.max_curvature, py::arg("target_spacing") = kDefaults.target_spacing, py::arg("pushing_skip_per_k") = kDefaults.pushing_skip_per_k, py::arg("threads") = kDefaults.threads, py::arg("hard_obstacle_threshold") = kDefaults.hard_obstacle_threshold, py::arg("improved_cost_weight") = kDefaults.improved_cost_weight, py::arg("improved_free_obstacle_cost") = kDefaults.improved_free_obstacle_cost, py::arg("improved_waypoint_spacing") = kDefaults.improved_waypoint_spacing, py::arg("max_expansions") = kDefaults.max_expansions)
      .def_property(
          "mode", [](const OptimiserConfig& c) { return c.mode == OptimiserMode::voxposer ? "voxposer" : "improved"; },
          [](OptimiserConfig& c, const std::string& name) {
            if (name == "voxposer") c.mode = OptimiserMode::voxposer;
            else if (name == "improved") c.mode = OptimiserMode::improved;
            else throw py::value_error("mode must be 'voxposer' or 'improved'");
          },
          "'voxposer' (VoxPoser's greedy walk, bit for bit) or 'improved' (A* search, for speed and path quality);\n"
          "another value is a ValueError. Every setting's range is checked when a ValueMapOptimiser is made\n"
          "(InvalidArgumentError).")
      .def_readwrite("target_map_weight", &OptimiserConfig::target_map_weight,
                     "The weight of the target distance field T in the cost C, finite (default 2.0).")
      .def_readwrite("obstacle_map_weight", &OptimiserConfig::obstacle_map_weight,
                     "The weight of the obstacle field O in the cost C, finite (default 1.0).")
      .def_readwrite("obstacle_map_gaussian_sigma", &OptimiserConfig::obstacle_map_gaussian_sigma,
                     "The Gaussian sigma of the obstacle field in voxels (not scaled with the map size), > 0 "
                     "(default 10).")
      .def_readwrite("max_steps", &OptimiserConfig::max_steps,
                     "voxposer mode: greedy walk steps, in [1, 1e6] (default 300).")
      .def_readwrite("stop_threshold", &OptimiserConfig::stop_threshold,
                     "voxposer mode: stop when no neighbour costs less than the current voxel + this (C is in [0, "
                     "1]); finite (default 0.001).")
      .def_readwrite("savgol_window_size", &OptimiserConfig::savgol_window_size,
                     "The Savitzky-Golay smoothing window in path points, >= 1 (default 20).")
      .def_readwrite("savgol_polyorder", &OptimiserConfig::savgol_polyorder,
                     "The Savitzky-Golay polynomial order, >= 0 (default 3).")
      .def_readwrite("max_curvature", &OptimiserConfig::max_curvature,
                     "Cut the smoothed path at its first point (index >= 5) with a sharper curvature than this, >= 0 "
                     "(default 3.0).")
      .def_readwrite("target_spacing", &OptimiserConfig::target_spacing,
                     "The thinning spacing in voxels, scaled by map_size / 100 and truncated, >= 0 (default 1.0).")
      .def_readwrite("pushing_skip_per_k", &OptimiserConfig::pushing_skip_per_k,
                     "Object-centric (pushing) paths keep every k-th point, >= 1 (default 5).")
      .def_readwrite("threads", &OptimiserConfig::threads,
                     "Filter threads inside one call, in [0, 1024]: 1 = the caller only, 0 = all cores (results are "
                     "identical for any count).")
      .def_readwrite("hard_obstacle_threshold", &OptimiserConfig::hard_obstacle_threshold,
                     "improved mode: avoidance values >= this are impassable (the start voxel exempt); finite "
                     "(default 0.5).")
      .def_readwrite("improved_cost_weight", &OptimiserConfig::improved_cost_weight,
                     "improved mode: a step costs |step| * (1 + weight * O) where O > improved_free_obstacle_cost; "
                     ">= 0 (default 4.0).")
      .def_readwrite("improved_free_obstacle_cost", &OptimiserConfig::improved_free_obstacle_cost,
                     "improved mode: an obstacle cost O (in [0, 1]) at or below this costs nothing extra; finite "
                     "(default 0.2).")
      .def_readwrite("improved_waypoint_spacing", &OptimiserConfig::improved_waypoint_spacing,
                     "improved mode: voxels between kept points after smoothing, >= 0 (default 2.0).")
      .def_readwrite("max_expansions", &OptimiserConfig::max_expansions,
                     "improved mode: voxel expansions per search, >= 0 (0 = no limit besides the grid); spending it "
                     "is a PlanningError (no_path).");

  py::class_<VoxelPath>(m, "VoxelPath", "An optimised path: path (N, 3) fractional voxels, raw_path (M, 3) voxels.")
      .def_property_readonly("path", [](const VoxelPath& p) { return path_array(p.path); },
                             "The post-processed path: (N, 3) float64 fractional voxel coordinates, clipped to the grid\n"
                             "(a new array per access).")
      .def_property_readonly("raw_path", [](const VoxelPath& p) {
        std::vector<Eigen::Vector3d> raw;
        for (const auto& v : p.raw_path) raw.push_back(v.cast<double>());
        return path_array(raw);
      }, "The walk's or search's voxels, start included: (M, 3) float64 whole voxel indices (a new array).")
      .def_readonly("reached_target", &VoxelPath::reached_target,
                    "True when the raw path ends on a target voxel (affordance == 1).")
      .def_readonly("target_gap", &VoxelPath::target_gap,
                    "Voxels from the raw path's end to the nearest target voxel (0.0 when reached_target).")
      .def_readonly("stopped", &VoxelPath::stopped, "voxposer mode: the stop rule fired before max_steps.")
      .def_readonly("expansions", &VoxelPath::expansions,
                    "improved mode: cells and voxels the searches expanded (0 in voxposer mode).")
      .def("__repr__", [](const VoxelPath& p) {
        return "VoxelPath(" + std::to_string(p.path.size()) + " points, reached_target=" +
               (p.reached_target ? "True" : "False") + ")";
      });

  py::class_<ValueMapOptimiser>(m, "ValueMapOptimiser",
                                "VoxPoser's path optimiser. One per thread; the GIL is released while it runs.")
      .def(py::init([](const OptimiserConfig& c) { return unwrap(ValueMapOptimiser::create(c)); }),
           py::arg("config") = OptimiserConfig{})
      .def_property_readonly("config", &ValueMapOptimiser::config, "The OptimiserConfig the optimiser was made with.")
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
