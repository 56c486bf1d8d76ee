// Value types, part 2: the world's observations (objects, the end
// effector, scene state) and trajectories.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include "core/json_internal.hpp"
#include "python/src/bindings.hpp"
#include "python/src/value_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill::python {
namespace {

namespace jd = json_detail;

std::string outcome_name(WaypointOutcome o) {
  switch (o) {
    case WaypointOutcome::reached: return "reached";
    case WaypointOutcome::stalled: return "stalled";
    case WaypointOutcome::collided: return "collided";
  }
  return "reached";
}
WaypointOutcome outcome_of(const std::string& s) {
  if (s == "reached") return WaypointOutcome::reached;
  if (s == "stalled") return WaypointOutcome::stalled;
  if (s == "collided") return WaypointOutcome::collided;
  throw py::value_error("waypoint outcome must be 'reached', 'stalled' or 'collided', not '" + s + "'");
}

SceneState scene_state_of(const std::string& text) {
  auto j = unwrap(jd::parse(text));
  return unwrap(jd::read([&]() -> Result<SceneState> { return jd::scene_state_from(j, "$"); }, "scene state"));
}

}  // namespace

void define_observations(py::module_& m) {
  // ---- the world's observations ----
  py::class_<ObjectObservation>(m, "ObjectObservation", "What perception gives for one object.")
      .def(py::init([](std::string name, const Eigen::Vector3d& position, const Aabb& aabb, const Eigen::Vector3d& normal,
                       const py::array_t<double, py::array::c_style | py::array::forcecast>& points) {
             ObjectObservation o;
             o.name = std::move(name);
             o.position = position;
             o.aabb = aabb;
             o.normal = normal;
             o.points.points = points_of(points);
             return o;
           }),
           py::arg("name"), py::arg("position"), py::arg("aabb"), py::arg("normal") = Eigen::Vector3d::UnitZ(),
           py::arg("points") = py::array_t<double>())
      .def_readwrite("name", &ObjectObservation::name, "The object's name, as given to detect().")
      .def_readwrite("position", &ObjectObservation::position,
                     "The mean of the object's points in metres, a read-only float64 (3,) view.")
      .def_readwrite("aabb", &ObjectObservation::aabb, "The object's axis-aligned box (an Aabb, metres).")
      .def_readwrite("normal", &ObjectObservation::normal,
                     "The dominant surface normal, a unit vector (read-only float64 (3,) view).")
      .def_readwrite("points", &ObjectObservation::points,
                     "The object's points (a PointCloud in metres; may be empty).")
      .def("__repr__", [](const ObjectObservation& o) { return "ObjectObservation(" + repr_of(o.name) + ")"; });

  py::class_<EndEffectorState>(m, "EndEffectorState", "The gripper: pose, opening in [0, 1], held object.")
      .def(py::init([](const Pose& pose, double opening, std::optional<std::string> holding) {
             return EndEffectorState{pose, opening, std::move(holding)};
           }),
           py::arg("pose") = Pose{}, py::arg("gripper_opening") = 1.0, py::arg("holding") = std::nullopt)
      .def_readwrite("pose", &EndEffectorState::pose,
                     "The tool centre point's Pose in the world (metres; unit quaternion w, x, y, z).")
      .def_readwrite("gripper_opening", &EndEffectorState::gripper_opening,
                     "The measured jaw gap as a fraction of the maximum opening, in [0, 1]: 1 fully open, 0 closed "
                     "on nothing, > 0 while an object is between the closed fingers.")
      .def_readwrite("holding", &EndEffectorState::holding,
                     "The name of the object the world says is held, or None (simulators know; perception never "
                     "reads it).")
      .def("__repr__", [](const EndEffectorState& e) {
        return "EndEffectorState(opening=" + std::to_string(e.gripper_opening) +
               ", holding=" + (e.holding ? repr_of(*e.holding) : std::string("None")) + ")";
      });

  py::class_<SceneInfo>(m, "SceneInfo", "What reset() returns: the objects' names and the workspace.")
      .def(py::init([](std::vector<std::string> names, const Aabb& workspace) { return SceneInfo{std::move(names), workspace}; }),
           py::arg("object_names"), py::arg("workspace"))
      .def_readwrite("object_names", &SceneInfo::object_names, "Names usable with detect(), a list of str (a copy).")
      .def_readwrite("workspace", &SceneInfo::workspace, "The reachable workspace, an Aabb in metres.")
      .def("__repr__", [](const SceneInfo& s) { return "SceneInfo(" + std::to_string(s.object_names.size()) + " objects)"; });

  py::class_<SceneState>(m, "SceneState", "Privileged simulator state (objects' poses, contacts, joints, predicates).")
      .def(py::init<>())
      .def_readwrite("contacts", &SceneState::contacts,
                     "Pairs (name, name) of objects in contact, a list of tuples (a copy).")
      .def_readwrite("held", &SceneState::held, "The name of the object in the gripper, or None.")
      .def_readwrite("joints", &SceneState::joints,
                     "Articulated fixtures' joint positions by name (drawer slide in metres, hinge in radians), a "
                     "dict copy.")
      .def_readwrite("predicates", &SceneState::predicates,
                     "Goal predicates by their text (e.g. 'On(cup, plate)'): whether each holds now, a dict copy.")
      .def_readwrite("end_effector", &SceneState::end_effector, "The gripper's EndEffectorState.")
      .def_property_readonly("object_names",
                             [](const SceneState& s) {
                               std::vector<std::string> n;
                               for (const auto& o : s.objects) n.push_back(o.name);
                               return n;
                             },
                             "The objects' names, in order (a list of str).")
      .def("add_object", [](SceneState& s, std::string name, const Pose& pose, const Aabb& aabb) {
        s.objects.push_back({std::move(name), pose, aabb});
      }, py::arg("name"), py::arg("pose"), py::arg("aabb"),
           "Appends an object: its name, Pose and box (an Aabb), in metres. Returns None.")
      .def_property_readonly("objects",
                             [](const SceneState& s) {
                               std::vector<std::tuple<std::string, Pose, Aabb>> o;
                               for (const auto& x : s.objects) o.emplace_back(x.name, x.pose, x.aabb);
                               return o;
                             },
                             "[(name, pose, aabb)] (copies)")
      .def("to_json", [](const SceneState& s) { return jd::scene_state_to_value(s).dump(); },
           "The scene state as JSON text (docs/schema.md \"Scene state\"; no \"schema\" member).")
      .def_static("from_json", [](const std::string& text) { return scene_state_of(text); }, py::arg("text"))
      .def("__eq__", [](const SceneState& a, const SceneState& b) {
        return jd::scene_state_to_value(a) == jd::scene_state_to_value(b);
      })
      .def("__repr__", [](const SceneState& s) { return "SceneState(" + std::to_string(s.objects.size()) + " objects)"; })
      .def(py::pickle([](const SceneState& s) { return py::make_tuple(jd::scene_state_to_value(s).dump()); },
                      [](const py::tuple& t) { return scene_state_of(t[0].cast<std::string>()); }));

  // ---- trajectories ----
  py::class_<Waypoint>(m, "Waypoint", "A pose, a gripper command in [0, 1], a speed scale in (0, 1], a time.")
      .def(py::init([](const Pose& pose, double gripper, double speed_scale, double time_from_start) {
             return Waypoint{pose, gripper, speed_scale, time_from_start};
           }),
           py::arg("pose"), py::arg("gripper") = 1.0, py::arg("speed_scale") = 1.0, py::arg("time_from_start") = 0.0)
      .def_readwrite("pose", &Waypoint::pose,
                     "The target Pose of the tool centre point (metres; unit quaternion w, x, y, z).")
      .def_readwrite("gripper", &Waypoint::gripper, "The gripper command in [0, 1]: 1 = open, 0 = closed.")
      .def_readwrite("speed_scale", &Waypoint::speed_scale,
                     "The fraction of the configured maximum speed, in (0, 1].")
      .def_readwrite("time_from_start", &Waypoint::time_from_start,
                     "Seconds from the trajectory's start, set by time_parametrise (0 if untimed).")
      .def("__repr__", [](const Waypoint& w) {
        return "Waypoint(" + py::repr(py::cast(w.pose.position)).cast<std::string>() + ", gripper=" + std::to_string(w.gripper) + ")";
      });
  py::class_<Trajectory>(m, "Trajectory", "Waypoints the world follows.")
      .def(py::init([](std::vector<Waypoint> w) { return Trajectory{std::move(w)}; }),
           py::arg("waypoints") = std::vector<Waypoint>{})
      .def_property("waypoints", [](const Trajectory& t) { return t.waypoints; },
                    [](Trajectory& t, std::vector<Waypoint> w) { t.waypoints = std::move(w); }, "A copy of the waypoints (a list).")
      .def("__len__", &Trajectory::size)
      .def("__repr__", [](const Trajectory& t) { return "Trajectory(" + std::to_string(t.size()) + " waypoints)"; });
  py::class_<FollowReport>(m, "FollowReport", "How following went: one outcome per waypoint followed.")
      .def(py::init([](const std::vector<std::string>& outcomes, bool completed) {
             FollowReport r;
             for (const auto& o : outcomes) r.outcomes.push_back(outcome_of(o));
             r.completed = completed;
             return r;
           }),
           py::arg("outcomes") = std::vector<std::string>{}, py::arg("completed") = true)
      .def_property(
          "outcomes",
          [](const FollowReport& r) {
            std::vector<std::string> o;
            for (auto x : r.outcomes) o.push_back(outcome_name(x));
            return o;
          },
          [](FollowReport& r, const std::vector<std::string>& o) {
            r.outcomes.clear();
            for (const auto& x : o) r.outcomes.push_back(outcome_of(x));
          },
          "One outcome per waypoint followed: 'reached', 'stalled' or 'collided' (a list copy; another name is a\n"
          "ValueError).")
      .def_readwrite("completed", &FollowReport::completed,
                     "False if following stopped early, before the last waypoint.");
}

}  // namespace vireskill::python
