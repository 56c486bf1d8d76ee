// vireskill.sim: the MuJoCo tabletop world and its task suite (when built
// with MuJoCo; otherwise the submodule says so).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"

#if VIRESKILL_HAVE_MUJOCO
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"
#endif

namespace vireskill::python {

void define_sim(py::module_& root) {
  py::module_ m = root.def_submodule("sim", "The MuJoCo world and its task suite.");
#if VIRESKILL_HAVE_MUJOCO
  m.attr("available") = true;
  py::class_<sim::RenderedView>(m, "RenderedView",
                                "One camera render: color (Frame), depth (H, W) float32 metres (inf: background),\n"
                                "item (H, W) int32 index into object_names() (-1: table, gripper, background).\n"
                                "depth and item are views that keep the render alive.")
      .def_readonly("color", &sim::RenderedView::color, "The RGB image, a Frame.")
      .def_property_readonly("depth", [](py::object self) {
        auto& v = self.cast<sim::RenderedView&>();
        const auto h = static_cast<py::ssize_t>(v.color.height), w = static_cast<py::ssize_t>(v.color.width);
        return py::array_t<float>({h, w}, {w * static_cast<py::ssize_t>(sizeof(float)), static_cast<py::ssize_t>(sizeof(float))},
                                  v.depth.data(), self);
      }, "Metric depth along the optical axis, an (H, W) float32 view in metres (inf: background).")
      .def_property_readonly("item", [](py::object self) -> py::object {
        auto& v = self.cast<sim::RenderedView&>();
        if (v.item.empty()) return py::none();
        const auto h = static_cast<py::ssize_t>(v.color.height), w = static_cast<py::ssize_t>(v.color.width);
        return py::array_t<int>({h, w}, {w * static_cast<py::ssize_t>(sizeof(int)), static_cast<py::ssize_t>(sizeof(int))},
                                v.item.data(), self);
      }, "The object per pixel, an (H, W) int32 view: an index into object_names() (-1: table, gripper or\n"
         "background); None when rendered without segmentation.");
  py::class_<sim::MujocoEnvironment, Environment, std::shared_ptr<sim::MujocoEnvironment>>(
      m, "MujocoEnvironment",
      "The MuJoCo tabletop world (software rendering). One thread at a time. robot: 'auto' (each task's\n"
      "own: LIBERO's tasks the Panda, the built-in suite the floating gripper), 'floating' (a free\n"
      "gripper, 10 cm jaws) or 'panda' (the Franka Panda at the table's near edge, 8 cm jaws).")
      .def(py::init([](int image_width, int image_height, double frame_rate_hz, bool rendering,
                       bool ground_truth_perception, bool wrist_camera, const std::string& tasks_directory,
                       bool record_perception, const std::string& libero_directory, const std::string& robot) {
             sim::MujocoEnvironmentOptions o;
             o.robot = robot;
             o.image_width = image_width;
             o.image_height = image_height;
             o.frame_rate_hz = frame_rate_hz;
             o.rendering = rendering;
             o.ground_truth_perception = ground_truth_perception;
             o.wrist_camera = wrist_camera;
             o.tasks_directory = tasks_directory;
             o.record_perception = record_perception;
             o.libero_directory = libero_directory;
             return std::shared_ptr<sim::MujocoEnvironment>(unwrap(sim::MujocoEnvironment::create(o)));
           }),
           py::arg("image_width") = 256, py::arg("image_height") = 256, py::arg("frame_rate_hz") = 10.0,
           py::arg("rendering") = true, py::arg("ground_truth_perception") = false, py::arg("wrist_camera") = false,
           py::arg("tasks_directory") = "", py::arg("record_perception") = true, py::arg("libero_directory") = "",
           py::arg("robot") = "auto")
      .def("idle", [](sim::MujocoEnvironment& e, double s) { unwrap(without_gil([&] { return e.idle(s); })); },
           py::arg("seconds"),
           "Lets physics run for seconds (in [0, 600]) with the gripper held where it is. InvalidArgumentError\n"
           "before reset() or for seconds out of range; EnvironmentError when MuJoCo fails.")
      .def("render",
           [](sim::MujocoEnvironment& e, const std::string& camera, bool segmentation) {
             return unwrap(without_gil([&] { return e.render(camera, segmentation); }));
           },
           py::arg("camera") = "front", py::arg("segmentation") = true,
           "Renders a camera now: RGB, metric depth and (with segmentation) the object per pixel.")
      .def("set_object_pose", [](sim::MujocoEnvironment& e, const std::string& n, const Pose& p) {
        unwrap(e.set_object_pose(n, p));
      }, py::arg("name"), py::arg("pose"),
         "Teleports a movable object to pose (metres; the quaternion is normalised) and zeroes its velocity.\n"
         "InvalidArgumentError before reset() or for a non-finite pose; NotFoundError for an unknown name;\n"
         "UnsupportedError for a fixture.");
  m.def("task_suite", [](std::optional<std::string> directory, std::optional<std::string> libero) {
    auto defs = unwrap(sim::load_task_sources(directory.value_or(""), libero.value_or("")));
    std::vector<Task> tasks;
    for (auto& d : defs) tasks.push_back(std::move(d.task));
    return tasks;
  }, py::arg("directory") = std::nullopt, py::arg("libero") = std::nullopt,
     "The task suite: the built-in 18 tasks, or every task file under a directory, and/or LIBERO's BDDL files under libero.");
#else
  m.attr("available") = false;
  m.def("task_suite", [](py::args, py::kwargs) {
    raise(Error{ErrorCode::unsupported, "this vireskill was built without MuJoCo"});
  });
#endif
}

}  // namespace vireskill::python
