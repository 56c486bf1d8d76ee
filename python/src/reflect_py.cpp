// The reflectors: privileged state (offline), the paper's video reflector,
// Reflexion's last frame and REFLECT's scene summary (over a Python or
// built-in model).
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

namespace vireskill::python {

void define_reflect(py::module_& m) {
  using namespace reflect;
  py::class_<StateReflector, Reflector, std::shared_ptr<StateReflector>>(
      m, "StateReflector", "Diagnoses from the rollout's privileged scene states (simulators); no model.")
      .def(py::init([] { return std::shared_ptr<StateReflector>(unwrap(StateReflector::create())); }));
  py::class_<VideoReflector, Reflector, std::shared_ptr<VideoReflector>>(
      m, "VideoReflector", "The paper's reflector: the first failing chunk in the video, then why (a VLM).")
      .def(py::init([](std::shared_ptr<LanguageModel> llm, std::shared_ptr<LanguageModel> vlm) {
             if (!vlm) vlm = llm;
             return std::shared_ptr<VideoReflector>(unwrap(VideoReflector::create(std::move(llm), std::move(vlm))));
           }),
           py::arg("llm"), py::arg("vlm") = nullptr, py::keep_alive<1, 2>(), py::keep_alive<1, 3>());
  py::class_<LastFrameReflector, Reflector, std::shared_ptr<LastFrameReflector>>(
      m, "LastFrameReflector", "Reflexion: a verbal reflection on the last frame (a VLM), remembered per task.")
      .def(py::init([](std::shared_ptr<LanguageModel> vlm) {
             return std::shared_ptr<LastFrameReflector>(unwrap(LastFrameReflector::create(std::move(vlm))));
           }),
           py::arg("vlm"), py::keep_alive<1, 2>());
  py::class_<SceneSummaryReflector, Reflector, std::shared_ptr<SceneSummaryReflector>>(
      m, "SceneSummaryReflector", "REFLECT: a text model over scene relations before and after each step.")
      .def(py::init([](std::shared_ptr<LanguageModel> llm) {
             return std::shared_ptr<SceneSummaryReflector>(unwrap(SceneSummaryReflector::create(std::move(llm))));
           }),
           py::arg("llm"), py::keep_alive<1, 2>());
}

}  // namespace vireskill::python
