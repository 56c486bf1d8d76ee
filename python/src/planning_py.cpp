// Planners: the rule-based offline planner and the LLM planner (VoxPoser's prompts).
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"

namespace vireskill::python {

void define_planning(py::module_& m) {
  py::class_<planning::OfflinePlanner, Planner, std::shared_ptr<planning::OfflinePlanner>>(
      m, "OfflinePlanner", "Rule-based plans and programs, no model: the offline stand-in for the LLM.")
      .def(py::init([](bool transfer) {
             planning::OfflinePlannerConfig c;
             c.transfer = transfer;
             return std::shared_ptr<planning::OfflinePlanner>(unwrap(planning::OfflinePlanner::create(c)));
           }),
           py::arg("transfer") = true);
  py::class_<planning::LlmPlanner, Planner, std::shared_ptr<planning::LlmPlanner>>(
      m, "LlmPlanner", "Plans and programs from a language model with VoxPoser's prompts.")
      .def(py::init([](std::shared_ptr<LanguageModel> model) {
             return std::shared_ptr<planning::LlmPlanner>(unwrap(planning::LlmPlanner::create(std::move(model))));
           }),
           py::arg("model"), py::keep_alive<1, 2>());
}

}  // namespace vireskill::python
