// vireskill._core._bench: C++ loops that time the binding itself, for
// scripts/bench_python (not API). Each returns seconds per call.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <chrono>

#include "python/src/bindings.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

namespace vireskill::python {

void define_bench(py::module_& root) {
  py::module_ m = root.def_submodule("_bench", "Timing loops for scripts/bench_python (not API).");
  using Clock = std::chrono::steady_clock;
  m.def("success_calls", [](Environment& env, int n) {
    bool any = false;
    const auto t0 = Clock::now();
    {
      py::gil_scoped_release release;  // as in a rollout: each call takes the GIL itself
      for (int i = 0; i < n; ++i) any ^= env.success();
    }
    (void)any;
    return std::chrono::duration<double>(Clock::now() - t0).count() / n;
  }, py::arg("environment"), py::arg("calls"), "Seconds per Environment.success() called from C++.");
  m.def("optimise_calls", [](const py::array_t<double>& affordance, const py::array_t<double>& avoidance,
                             const Eigen::Vector3i& start, int n) {
    auto opt = unwrap(ValueMapOptimiser::create({}));
    PlanRequest r;
    r.start = start;
    r.affordance = ConstVoxelMap{GridShape{static_cast<int>(affordance.shape(0)), static_cast<int>(affordance.shape(1)),
                                           static_cast<int>(affordance.shape(2))}, affordance.data()};
    r.avoidance = ConstVoxelMap{r.affordance.shape, avoidance.data()};
    (void)opt.optimise(r);  // warm, as the Python side's optimiser is
    const auto t0 = Clock::now();
    {
      py::gil_scoped_release release;
      for (int i = 0; i < n; ++i) (void)opt.optimise(r);
    }
    return std::chrono::duration<double>(Clock::now() - t0).count() / n;
  }, py::arg("affordance"), py::arg("avoidance"), py::arg("start"), py::arg("calls"),
        "Seconds per ValueMapOptimiser::optimise on the same maps, from C++ (no binding in the loop).");
}

}  // namespace vireskill::python
