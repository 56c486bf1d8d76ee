// vireskill._core: the C++ library for Python. One define_<area>() per
// *_py.cpp, in dependency order (value types before the parts that use them).
#include "python/src/bindings.hpp"
#include "vireskill/version.hpp"

PYBIND11_MODULE(_core, m) {
  namespace vp = vireskill::python;
  m.doc() = "vireskill's C++ core (use the `vireskill` package).";
  m.attr("__version__") = vireskill::version_string();
  vp::define_logging(m);
  vp::define_errors(m);
  vp::define_values(m);
  vp::define_observations(m);
  vp::define_rollouts(m);
  vp::define_interfaces(m);
  vp::define_voxel(m);
  vp::define_motion(m);
  vp::define_memory(m);
  vp::define_models(m);
  vp::define_planning(m);
  vp::define_reflect(m);
  vp::define_loop(m);
  vp::define_sim(m);
  vp::define_testing(m);
  vp::define_bench(m);
}
