// The reflectors: privileged state (offline), the paper's video reflector,
// Reflexion's last frame and REFLECT's scene summary (over a Python or
// built-in model).
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

namespace vireskill::python {

void define_reflect(py::module_& m) {
  using namespace reflect;
  py::class_<StateReflector, Reflector, std::shared_ptr<StateReflector>>(
      m, "StateReflector", "Diagnoses from the rollout's privileged scene states (simulators); no model.")
      .def(py::init([] { return std::shared_ptr<StateReflector>(unwrap(StateReflector::create())); }));
  py::class_<PerceptionReflector, Reflector, std::shared_ptr<PerceptionReflector>>(
      m, "PerceptionReflector",
      "The offline, vision-grounded reflector: object boxes from the frames' depth and instance masks and the "
      "gripper's own pose and opening; never privileged state. mode: 'hierarchical' (ViReSkill), 'step_summaries' "
      "(REFLECT) or 'last_frame' (Reflexion).")
      .def(py::init([](const std::string& mode, int mask_erosion_px, double depth_noise_mm, double depth_noise_per_m,
                       double missed_detection, int frames, int evidence_frames, int memory_size) {
             PerceptionReflectorOptions o;
             if (mode == "hierarchical") o.mode = PerceptionMode::hierarchical;
             else if (mode == "step_summaries") o.mode = PerceptionMode::step_summaries;
             else if (mode == "last_frame") o.mode = PerceptionMode::last_frame;
             else throw py::value_error("mode must be 'hierarchical', 'step_summaries' or 'last_frame', not '" + mode + "'");
             o.noise.mask_erosion_px = mask_erosion_px;
             o.noise.depth_noise_mm = depth_noise_mm;
             o.noise.depth_noise_per_m = depth_noise_per_m;
             o.noise.missed_detection = missed_detection;
             o.frames = frames;
             o.evidence_frames = evidence_frames;
             o.memory_size = memory_size;
             return std::shared_ptr<PerceptionReflector>(unwrap(PerceptionReflector::create(o)));
           }),
           py::arg("mode") = "hierarchical", py::arg("mask_erosion_px") = 1, py::arg("depth_noise_mm") = 1.5,
           py::arg("depth_noise_per_m") = 2.0, py::arg("missed_detection") = 0.03, py::arg("frames") = 30,
           py::arg("evidence_frames") = 4, py::arg("memory_size") = 3)
      .def("memory", &PerceptionReflector::memory, py::arg("task"), "last_frame mode: the remembered reflections.");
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
