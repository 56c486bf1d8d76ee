// vireskill.testing: the fakes for users' tests (a scripted model, a small
// fake world, an in-memory store), the same ones the C++ tests use.
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/testing/fake_environment.hpp"
#include "vireskill/testing/in_memory_skill_store.hpp"
#include "vireskill/testing/scripted_model.hpp"

namespace vireskill::python {

void define_testing(py::module_& root) {
  py::module_ m = root.def_submodule("testing", "Fakes for tests: no model, no simulator.");
  py::class_<testing::ScriptedModel, LanguageModel, std::shared_ptr<testing::ScriptedModel>>(
      m, "ScriptedModel", "Replies chosen by substrings of the last user message; records every request.")
      .def(py::init<>())
      .def("when_contains",
           [](testing::ScriptedModel& s, std::string needle, std::vector<std::string> replies) -> testing::ScriptedModel& {
             return s.when_contains(std::move(needle), std::move(replies));
           },
           py::arg("needle"), py::arg("replies"), py::return_value_policy::reference_internal,
           "Answers with replies in turn (the last one repeats) whenever any message's text contains needle; rules\n"
           "are tried in the order added. Returns the model, for chaining.")
      .def("otherwise", [](testing::ScriptedModel& s, std::string reply) -> testing::ScriptedModel& {
        return s.otherwise(std::move(reply));
      }, py::arg("reply"), py::return_value_policy::reference_internal,
         "The reply when no rule matches (without one, an unmatched request is a ModelError, bad_response).\n"
         "Returns the model, for chaining.")
      .def_property_readonly("requests", &testing::ScriptedModel::requests,
                             "Every ChatRequest received, in order (a list of copies).");

  py::class_<testing::InMemorySkillStore, SkillStore, std::shared_ptr<testing::InMemorySkillStore>>(
      m, "InMemorySkillStore", "The skill store's semantics in memory.")
      .def(py::init<>());

  py::class_<testing::FakeEnvironment, Environment, std::shared_ptr<testing::FakeEnvironment>>(
      m, "FakeEnvironment",
      "A box world: objects are boxes, grasping takes what is within reach, success when `goal` holds\n"
      "(goal = ('on', a, b) or ('held', a)).")
      .def(py::init([](std::vector<std::pair<std::string, Aabb>> objects, std::vector<std::string> fixtures,
                       std::optional<std::vector<std::string>> goal, double position_jitter) {
             testing::FakeSceneConfig c;
             for (auto& [name, box] : objects) {
               const bool fixed = std::find(fixtures.begin(), fixtures.end(), name) != fixtures.end();
               c.objects.push_back({name, box, !fixed});
             }
             c.position_jitter = position_jitter;
             if (goal) {
               const auto& g = *goal;
               if (g.size() == 3 && g[0] == "on") c.success = testing::FakeEnvironment::on(g[1], g[2]);
               else if (g.size() == 2 && g[0] == "held") c.success = testing::FakeEnvironment::held(g[1]);
               else throw py::value_error("goal must be ('on', a, b) or ('held', a)");
             }
             return std::make_shared<testing::FakeEnvironment>(std::move(c));
           }),
           py::arg("objects"), py::arg("fixtures") = std::vector<std::string>{}, py::arg("goal") = std::nullopt,
           py::arg("position_jitter") = 0.0)
      .def_property_readonly("reset_count", &testing::FakeEnvironment::reset_count,
                             "How many times reset() has been called.")
      .def_property_readonly("follow_count", &testing::FakeEnvironment::follow_count,
                             "How many times follow() has been called.");
}

}  // namespace vireskill::python
