// Value types: tasks, plans, skills, rollouts, diagnoses, geometry and the
// world's observations, as Python classes with __repr__, equality,
// to_json() / from_json() (the schema of docs/schema.md) and pickling.
// Frames expose their pixels as numpy arrays without a copy.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <cstring>

#include <tuple>

#include "core/json_internal.hpp"
#include "python/src/bindings.hpp"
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

/// to_json / from_json / __eq__ / pickling for a type with a JSON form.
template <class T, class Cls, class To, class From>
void json_form(Cls& cls, To to, From from) {
  cls.def("to_json", [to](const T& v) { return to(v); }, "The JSON text (docs/schema.md).");
  cls.def_static("from_json", [from](const std::string& text) { return unwrap(from(text)); }, py::arg("text"),
                 "Parses and validates JSON text; raises vireskill.DataError naming the bad path.");
  cls.def(py::pickle([to](const T& v) { return py::make_tuple(to(v)); },
                     [from](const py::tuple& t) { return unwrap(from(t[0].cast<std::string>())); }));
}

template <class T>
std::string repr_of(const T& s) {
  return py::repr(py::str(s)).template cast<std::string>();
}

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

/// (H, W, 3) uint8 view of a frame's pixels, alive as long as `owner`.
py::array_t<std::uint8_t> rgb_view(Frame& f, py::handle owner) {
  return py::array_t<std::uint8_t>({f.height, f.width, 3}, {f.width * 3, 3, 1}, f.rgb.data(), owner);
}

/// A uint8 (H, W, 3) array into a frame (copied: the frame owns its pixels).
/// Another dtype is a TypeError: casting floats in [0, 1] to uint8 would
/// silently give a black image.
void set_rgb(Frame& f, const py::array& any) {
  if (!py::isinstance<py::array_t<std::uint8_t>>(any))
    throw py::type_error("rgb must be a uint8 array of shape (height, width, 3), not " +
                         py::str(any.dtype()).cast<std::string>());
  auto a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
  if (a.ndim() != 3 || a.shape(2) != 3 || a.shape(0) < 1 || a.shape(1) < 1)
    throw py::value_error("rgb must have shape (height, width, 3), not " +
                          py::repr(py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))))
                              .cast<std::string>());
  f.height = static_cast<int>(a.shape(0));
  f.width = static_cast<int>(a.shape(1));
  f.rgb.assign(a.data(), a.data() + a.size());
}

/// (N, 3) float64 view of a cloud's points (Eigen::Vector3d is three packed
/// doubles), alive as long as `owner`.
py::array_t<double> points_view(std::vector<Eigen::Vector3d>& pts, py::handle owner) {
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double));
  return py::array_t<double>({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}},
                             {static_cast<py::ssize_t>(sizeof(Eigen::Vector3d)), static_cast<py::ssize_t>(sizeof(double))},
                             pts.empty() ? nullptr : pts.front().data(), owner);
}

/// Points as an (N, 3) float64 array (copied) and back.
std::vector<Eigen::Vector3d> points_of(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("points must have shape (N, 3)");
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2)};
  return out;
}

Eigen::Vector4d wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

SceneState scene_state_of(const std::string& text) {
  auto j = unwrap(jd::parse(text));
  return unwrap(jd::read([&]() -> Result<SceneState> { return jd::scene_state_from(j, "$"); }, "scene state"));
}

}  // namespace

void define_core(py::module_& m) {
  // ---- geometry ----
  py::class_<Pose>(m, "Pose", "A position (metres) and an orientation (unit quaternion, w x y z).")
      .def(py::init([](const Eigen::Vector3d& position, const Eigen::Vector4d& orientation) {
             Pose p;
             p.position = position;
             p.orientation = Eigen::Quaterniond(orientation[0], orientation[1], orientation[2], orientation[3]);
             return p;
           }),
           py::arg("position") = Eigen::Vector3d::Zero(), py::arg("orientation") = Eigen::Vector4d(1, 0, 0, 0))
      .def_readwrite("position", &Pose::position,
                     "Position in metres (world frame: x back to front, y left to right, z up), a read-only float64 "
                     "(3,) view; assign the attribute to change it.")
      .def_property(
          "orientation", [](const Pose& p) { return wxyz(p.orientation); },
          [](Pose& p, const Eigen::Vector4d& q) { p.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]); },
          "w, x, y, z")
      .def("__eq__", [](const Pose& a, const Pose& b) {
        return a.position == b.position && a.orientation.coeffs() == b.orientation.coeffs();
      })
      .def("__repr__", [](const Pose& p) {
        return "Pose(position=" + py::repr(py::cast(p.position)).cast<std::string>() +
               ", orientation=" + py::repr(py::cast(Eigen::Vector4d(wxyz(p.orientation)))).cast<std::string>() + ")";
      })
      .def(py::pickle([](const Pose& p) { return py::make_tuple(p.position, wxyz(p.orientation)); },
                      [](const py::tuple& t) {
                        Pose p;
                        p.position = t[0].cast<Eigen::Vector3d>();
                        const auto q = t[1].cast<Eigen::Vector4d>();
                        p.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
                        return p;
                      }));

  py::class_<Aabb>(m, "Aabb", "An axis-aligned box in metres.")
      .def(py::init([](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) { return Aabb{lo, hi}; }), py::arg("min"),
           py::arg("max"))
      .def_readwrite("min", &Aabb::min,
                     "The low corner (x, y, z) in metres, a read-only float64 (3,) view; a box with min > max on an "
                     "axis is empty.")
      .def_readwrite("max", &Aabb::max, "The high corner (x, y, z) in metres, a read-only float64 (3,) view.")
      .def_property_readonly("center", &Aabb::center, "The centre (min + max) / 2 in metres, float64 (3,) (a copy).")
      .def_property_readonly("extent", &Aabb::extent,
                             "The size max - min per axis in metres, float64 (3,) (a copy; negative on an axis where "
                             "the box is empty).")
      .def("contains", &Aabb::contains, py::arg("point"), py::arg("margin") = 0.0,
           "Whether point (x, y, z in metres) lies in the box grown by margin metres on every side (faces included; "
           "a negative margin shrinks it).")
      .def("__eq__", [](const Aabb& a, const Aabb& b) { return a.min == b.min && a.max == b.max; })
      .def("__repr__", [](const Aabb& b) {
        return "Aabb(min=" + py::repr(py::cast(b.min)).cast<std::string>() +
               ", max=" + py::repr(py::cast(b.max)).cast<std::string>() + ")";
      })
      .def(py::pickle([](const Aabb& b) { return py::make_tuple(b.min, b.max); },
                      [](const py::tuple& t) { return Aabb{t[0].cast<Eigen::Vector3d>(), t[1].cast<Eigen::Vector3d>()}; }));

  py::class_<PointCloud>(m, "PointCloud", "Scene points (metres) with optional normals, as (N, 3) arrays.")
      .def(py::init([](const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
                       const py::array_t<double, py::array::c_style | py::array::forcecast>& normals) {
             PointCloud c;
             c.points = points_of(points);
             c.normals = points_of(normals);
             if (!c.normals.empty() && c.normals.size() != c.points.size())
               throw py::value_error("normals must be empty or one per point");
             return c;
           }),
           py::arg("points") = py::array_t<double>(), py::arg("normals") = py::array_t<double>())
      .def_property(
          "points", [](py::object self) { return points_view(self.cast<PointCloud&>().points, self); },
          [](PointCloud& c, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) { c.points = points_of(a); },
          "The points in metres (world frame), an (N, 3) float64 view that keeps the cloud alive; assigning copies\n"
          "(any numeric dtype; a shape other than (N, 3) is a ValueError).")
      .def_property(
          "normals", [](py::object self) { return points_view(self.cast<PointCloud&>().normals, self); },
          [](PointCloud& c, const py::array_t<double, py::array::c_style | py::array::forcecast>& a) { c.normals = points_of(a); },
          "Unit surface normals, one per point or none, an (N, 3) float64 view (empty: no normals); assigning copies.")
      .def("__len__", &PointCloud::size)
      .def("__repr__", [](const PointCloud& c) { return "PointCloud(" + std::to_string(c.size()) + " points)"; });

  // ---- tasks, plans, skills ----
  auto task = py::class_<Task>(m, "Task", "A task: id, the language instruction (description), suite, group.")
                  .def(py::init([](std::string id, std::string description, std::string suite, std::string group,
                                   std::map<std::string, std::string> metadata) {
                         return Task{std::move(id), std::move(description), std::move(suite), std::move(group),
                                     std::move(metadata)};
                       }),
                       py::arg("id"), py::arg("description"), py::arg("suite") = "", py::arg("group") = "",
                       py::arg("metadata") = std::map<std::string, std::string>{})
                  .def_readwrite("id", &Task::id,
                                 "Stable identifier (str), e.g. 'libero_object/alphabet_soup_in_basket'.")
                  .def_readwrite("description", &Task::description, "The language instruction (the paper's D), str.")
                  .def_readwrite("suite", &Task::suite, "The suite it belongs to, e.g. 'builtin' ('' if none).")
                  .def_readwrite("group", &Task::group,
                                 "The group (a row of the report's table), e.g. 'object', 'spatial', 'goal', 'long' "
                                 "('' if none).")
                  .def_readwrite("metadata", &Task::metadata,
                                 "Free-form metadata, a dict of str to str (a copy: assign a dict to change it); LIBERO "
                                 "tasks keep 'libero_source'.")
                  .def(py::self == py::self)
                  .def("__hash__", [](const Task& t) { return py::hash(py::str(t.id)); })
                  .def("__repr__", [](const Task& t) { return "Task(" + repr_of(t.id) + ", " + repr_of(t.description) + ")"; });
  json_form<Task>(task, [](const Task& t) { return to_json(t); }, [](const std::string& s) { return task_from_json(s); });

  auto plan_cls = py::class_<Plan>(m, "Plan", "A plan: the steps' instructions, in order.")
                  .def(py::init([](const std::vector<std::string>& steps) {
                         Plan p;
                         for (const auto& s : steps) p.steps.push_back(Step{s});
                         return p;
                       }),
                       py::arg("steps") = std::vector<std::string>{})
                  .def_property(
                      "steps",
                      [](const Plan& p) {
                        std::vector<std::string> s;
                        for (const auto& x : p.steps) s.push_back(x.instruction);
                        return s;
                      },
                      [](Plan& p, const std::vector<std::string>& steps) {
                        p.steps.clear();
                        for (const auto& s : steps) p.steps.push_back(Step{s});
                      },
                      "The steps' instructions in order, a list of str, e.g. ['grasp the red block', 'open gripper']\n"
                      "(a copy: assign a list to replace them).")
                  .def("__len__", [](const Plan& p) { return p.steps.size(); })
                  .def(py::self == py::self)
                  .def("__repr__", [](const Plan& p) {
                    std::string r = "Plan([";
                    for (std::size_t i = 0; i < p.steps.size(); ++i) r += (i ? ", " : "") + repr_of(p.steps[i].instruction);
                    return r + "])";
                  });
  json_form<Plan>(plan_cls, [](const Plan& p) { return to_json(p); }, [](const std::string& s) { return plan_from_json(s); });

  py::class_<Provenance>(m, "Provenance", "Who made a skill: planner, strategy, prompt version, round, iteration, seed.")
      .def(py::init<>())
      .def_readwrite("planner", &Provenance::planner,
                     "The planner that made the skill, e.g. 'offline', 'llm:gpt-4.1-mini'.")
      .def_readwrite("strategy", &Provenance::strategy,
                     "The training strategy that stored it, e.g. 'vireskill', 'retry'.")
      .def_readwrite("prompt_version", &Provenance::prompt_version,
                     "Version of the prompt templates that made it ('' for planners without prompts).")
      .def_readwrite("round", &Provenance::round, "The training round that produced it, 1-based (0 = unknown).")
      .def_readwrite("iteration", &Provenance::iteration,
                     "The training iteration that produced it, global and 1-based (0 = unknown).")
      .def_readwrite("seed", &Provenance::seed,
                     "The environment seed (non-negative int) of the training rollout that produced it (0 if not "
                     "set).")
      .def(py::self == py::self)
      .def("__repr__", [](const Provenance& p) {
        return "Provenance(planner=" + repr_of(p.planner) + ", strategy=" + repr_of(p.strategy) +
               ", iteration=" + std::to_string(p.iteration) + ")";
      });

  auto skill =
      py::class_<Skill>(m, "Skill", "A stored skill: the plan and every generated program, replayable with no model call.")
          .def(py::init([](std::string task_id, Plan plan, std::string task_description) {
                 Skill s;
                 s.task_id = std::move(task_id);
                 s.plan = std::move(plan);
                 s.task_description = std::move(task_description);
                 return s;
               }),
               py::arg("task_id"), py::arg("plan"), py::arg("task_description") = "")
          .def_readwrite("task_id", &Skill::task_id, "The id of the task the skill is for.")
          .def_readwrite("task_description", &Skill::task_description,
                         "The task's instruction when the skill was made ('' if not given).")
          .def_readwrite("plan", &Skill::plan, "The Plan the skill runs, step by step.")
          .def_readwrite("provenance", &Skill::provenance,
                         "Where the skill came from (a Provenance); not part of content_hash.")
          .def_property(
              "code",
              [](const Skill& s) {
                py::dict d;
                for (const auto& [key, text] : s.code) d[py::make_tuple(std::string(to_string(key.kind)), key.query)] = text;
                return d;
              },
              [](Skill& s, const py::dict& d) {
                std::map<LmpKey, std::string> code;
                for (auto [k, v] : d) {
                  auto key = k.cast<std::pair<std::string, std::string>>();
                  auto kind = lmp_kind_from_string(key.first);
                  if (!kind) throw py::value_error("unknown LMP kind '" + key.first + "'");
                  code[LmpKey{*kind, key.second}] = v.cast<std::string>();
                }
                s.code = std::move(code);
              },
              "{(kind, query): program}: kind is 'composer', 'parse_query_obj', 'get_affordance_map', 'get_avoidance_map', ...")
          .def_property_readonly("content_hash", &Skill::content_hash,
                                 "A hash of plan and code, not provenance (FNV-1a 64 bit, 16 hex digits): equal "
                                 "content, equal hash.")
          .def(py::self == py::self)
          .def("__repr__", [](const Skill& s) {
            return "Skill(" + repr_of(s.task_id) + ", " + std::to_string(s.plan.steps.size()) + " steps, " +
                   std::to_string(s.code.size()) + " programs)";
          });
  json_form<Skill>(skill, [](const Skill& s) { return to_json(s); }, [](const std::string& s) { return skill_from_json(s); });

  py::class_<SkillVersion>(m, "SkillVersion", "One stored version of a task's skill, with its trial counts.")
      .def_readonly("task_id", &SkillVersion::task_id, "The task's id.")
      .def_readonly("version", &SkillVersion::version, "The version number, 1-based per task.")
      .def_readonly("iterations", &SkillVersion::iterations,
                    "Training iterations (1-based) at which this version was stored, a list of int.")
      .def_readonly("content_hash", &SkillVersion::content_hash, "The stored skill's content_hash (16 hex digits).")
      .def_readonly("provenance", &SkillVersion::provenance, "The stored skill's Provenance.")
      .def_readonly("trials", &SkillVersion::trials,
                    "Evaluation or replay trials recorded for this version by record_trial().")
      .def_readonly("successes", &SkillVersion::successes, "Of trials, those that succeeded.")
      .def(py::self == py::self)
      .def("__repr__", [](const SkillVersion& v) {
        return "SkillVersion(" + repr_of(v.task_id) + ", version=" + std::to_string(v.version) +
               ", trials=" + std::to_string(v.trials) + ", successes=" + std::to_string(v.successes) + ")";
      });

  // ---- diagnoses ----
  py::class_<ObjectProperty>(m, "ObjectProperty", "An object involved in a failure, as the reflector saw it: name and box.")
      .def(py::init([](std::string name, const Aabb& box) { return ObjectProperty{std::move(name), box}; }),
           py::arg("name"), py::arg("box"))
      .def_readwrite("name", &ObjectProperty::name, "The object's name, as in the world's object_names().")
      .def_readwrite("box", &ObjectProperty::box, "The object's box (an Aabb, metres) as the reflector perceived it.")
      .def("__repr__", [](const ObjectProperty& o) { return "ObjectProperty(" + repr_of(o.name) + ")"; });
  auto diagnosis =
      py::class_<Diagnosis>(m, "Diagnosis", "Why a rollout failed: the failing chunk / step, an explanation, a cause.")
          .def(py::init<>())
          .def_property(
              "kind", [](const Diagnosis& d) { return std::string(to_string(d.kind)); },
              [](Diagnosis& d, const std::string& k) {
                if (k == "execution_failure") d.kind = DiagnosisKind::execution_failure;
                else if (k == "logic_error") d.kind = DiagnosisKind::logic_error;
                else if (k == "code_error") d.kind = DiagnosisKind::code_error;
                else throw py::value_error("kind must be execution_failure, logic_error or code_error");
              },
              "What failed: 'execution_failure', 'logic_error' or 'code_error' (another value is a ValueError).")
          .def_readwrite("chunk_index", &Diagnosis::chunk_index,
                         "The failing chunk (the plan split after each 'open gripper' step), 0-based; -1 if none.")
          .def_readwrite("step_index", &Diagnosis::step_index, "The failing plan step, 0-based; -1 if none.")
          .def_readwrite("explanation", &Diagnosis::explanation,
                         "The grounded explanation the repair is given (plain text).")
          .def_readwrite("evidence_frames", &Diagnosis::evidence_frames,
                         "Indices into Rollout.frames that show the failure (a list copy).")
          .def_readwrite("objects", &Diagnosis::objects, "Properties of the objects involved (a copy).")
          .def_readwrite("error_message", &Diagnosis::error_message,
                         "The message of the error that ended the rollout, as the executor reported it (\"\" if none).")
          .def_readwrite("expected", &Diagnosis::expected, "What the failing step (or the task) should have achieved.")
          .def_readwrite("observed", &Diagnosis::observed, "What was seen instead.")
          .def_readwrite("measured", &Diagnosis::measured,
                         "Quantities the reflector measured, in metres, by name (a copy; docs/reflect.md lists them).")
          .def_readwrite("earlier_reflections", &Diagnosis::earlier_reflections,
                         "The reflector's memory of earlier reflections on this task, newest first (a copy).")
          .def_property(
              "cause", [](const Diagnosis& d) { return std::string(to_string(d.cause)); },
              [](Diagnosis& d, const std::string& c) {
                auto cause = failure_cause_from_string(c);
                if (!cause) throw py::value_error("unknown failure cause '" + c + "'");
                d.cause = *cause;
              },
              "What physically went wrong: 'unknown', 'grasp_missed', 'slipped', 'placed_off_target', 'not_released',\n"
              "'collision', 'unreachable', 'articulation', 'goal_unmet' or 'code' (another value is a ValueError).")
          .def_property_readonly("error_code",
                                 [](const Diagnosis& d) -> std::optional<std::string> {
                                   if (!d.error_code) return std::nullopt;
                                   return std::string(to_string(*d.error_code));
                                 },
                                 "The ErrorCode name of a code, motion or envelope failure (e.g. 'no_path'), else None.")
          .def(py::self == py::self)
          .def("__repr__", [](const Diagnosis& d) {
            return "Diagnosis(" + std::string(to_string(d.kind)) + ", step " + std::to_string(d.step_index) + ", " +
                   std::string(to_string(d.cause)) + ": " + repr_of(d.explanation) + ")";
          });
  json_form<Diagnosis>(diagnosis, [](const Diagnosis& d) { return to_json(d); },
                       [](const std::string& s) { return diagnosis_from_json(s); });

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

  // ---- frames and rollouts ----
  py::class_<FrameCamera>(m, "FrameCamera",
                          "A pinhole camera when a frame was taken: position, rotation (columns: the camera's x right, "
                          "y up, z axes; it looks along -z) and the vertical field of view in degrees.")
      .def(py::init([](const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation, double fovy_degrees) {
             return FrameCamera{position, rotation, fovy_degrees};
           }),
           py::arg("position"), py::arg("rotation"), py::arg("fovy_degrees") = 45.0)
      .def_readwrite("position", &FrameCamera::position,
                     "The camera's position in the world in metres, a read-only float64 (3,) view.")
      .def_readwrite("rotation", &FrameCamera::rotation,
                     "A 3x3 rotation whose columns are the camera's x (right in the image), y (up) and z axes in the "
                     "world; it looks along -z.")
      .def_readwrite("fovy_degrees", &FrameCamera::fovy_degrees,
                     "The vertical field of view in degrees, in (0, 180) (square pixels, principal point at the "
                     "centre).");

  py::class_<Frame>(m, "Frame",
                    "A camera frame: rgb is a (height, width, 3) uint8 numpy view (no copy); with perception, "
                    "depth_mm (height, width) uint16 and segments (height, width) uint8 views, segment_labels and camera.")
      .def(py::init([](const py::array& rgb, int step_index,
                       double timestamp) {
             Frame f;
             set_rgb(f, rgb);
             f.step_index = step_index;
             f.timestamp = timestamp;
             return f;
           }),
           py::arg("rgb"), py::arg("step_index") = -1, py::arg("timestamp") = 0.0)
      .def_readonly("width", &Frame::width, "The image width in pixels (set with rgb).")
      .def_readonly("height", &Frame::height, "The image height in pixels (set with rgb).")
      .def_readwrite("step_index", &Frame::step_index,
                     "The plan step (0-based) executing when the frame was taken; -1 outside any step.")
      .def_readwrite("timestamp", &Frame::timestamp, "Seconds since the environment's reset.")
      .def_property(
          "rgb", [](py::object self) { return rgb_view(self.cast<Frame&>(), self); },
          [](Frame& f, const py::array& a) { set_rgb(f, a); },
          "The pixels, top row first: a (height, width, 3) uint8 view (no copy; keeps the frame alive). Assigning\n"
          "copies a uint8 (H, W, 3) array and sets width and height (another dtype: TypeError; another shape:\n"
          "ValueError).")
      .def_property_readonly(
          "depth_mm",
          [](py::object self) -> py::object {
            Frame& f = self.cast<Frame&>();
            if (f.depth_mm.empty()) return py::none();
            return py::array_t<std::uint16_t>({f.height, f.width}, {f.width * 2, 2}, f.depth_mm.data(), self);
          },
          "Depth in millimetres (0 = no reading), a view; None without perception.")
      .def_property_readonly(
          "segments",
          [](py::object self) -> py::object {
            Frame& f = self.cast<Frame&>();
            if (f.segments.empty()) return py::none();
            return py::array_t<std::uint8_t>({f.height, f.width}, {f.width, 1}, f.segments.data(), self);
          },
          "Instance masks (0 = nothing, k = segment_labels[k - 1]), a view; None without perception.")
      .def_property_readonly("segment_labels", [](const Frame& f) { return f.segment_labels; },
                             "The segments' object names: value k in segments is segment_labels[k - 1] (at most 255; "
                             "a list copy; [] without perception).")
      .def_readonly("camera", &Frame::camera,
                    "The FrameCamera when the frame was taken, or None (needed to lift depth into the world).")
      .def_property_readonly("has_perception", &Frame::has_perception,
                             "True when the frame has depth_mm, segments of its size and a camera: what "
                             "PerceptionReflector needs.")
      .def(
          "set_perception",
          [](Frame& f, const py::array& depth, const py::array& segments, std::vector<std::string> labels,
             const FrameCamera& camera) {
            if (!py::isinstance<py::array_t<std::uint16_t>>(depth) || !py::isinstance<py::array_t<std::uint8_t>>(segments))
              throw py::type_error("depth_mm must be uint16 and segments uint8 arrays of shape (height, width)");
            auto d = py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>::ensure(depth);
            auto s = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(segments);
            for (const py::array* a : {static_cast<const py::array*>(&d), static_cast<const py::array*>(&s)})
              if (a->ndim() != 2 || a->shape(0) != f.height || a->shape(1) != f.width)
                throw py::value_error("depth_mm and segments must have shape (" + std::to_string(f.height) + ", " +
                                      std::to_string(f.width) + ")");
            if (labels.size() > 255) throw py::value_error("at most 255 segment labels");
            for (py::ssize_t i = 0; i < s.size(); ++i)
              if (s.data()[i] > labels.size())
                throw py::value_error("segments name label " + std::to_string(s.data()[i]) + " but there are " +
                                      std::to_string(labels.size()) + " labels");
            f.depth_mm.assign(d.data(), d.data() + d.size());
            f.segments.assign(s.data(), s.data() + s.size());
            f.segment_labels = std::move(labels);
            f.camera = camera;
          },
          py::arg("depth_mm"), py::arg("segments"), py::arg("labels"), py::arg("camera"),
          "Adds what an RGB-D camera with a segmenter gives (copied), for PerceptionReflector.")
      .def("__repr__", [](const Frame& f) {
        return "Frame(" + std::to_string(f.width) + "x" + std::to_string(f.height) + ", step " + std::to_string(f.step_index) +
               (f.has_perception() ? ", with perception" : "") + ")";
      })
      .def(py::pickle(
          [](const Frame& f) {
            py::object cam = py::none();
            if (f.camera) cam = py::make_tuple(f.camera->position, f.camera->rotation, f.camera->fovy_degrees);
            return py::make_tuple(f.width, f.height, f.step_index, f.timestamp,
                                  py::bytes(reinterpret_cast<const char*>(f.rgb.data()), f.rgb.size()),
                                  py::bytes(reinterpret_cast<const char*>(f.depth_mm.data()), f.depth_mm.size() * 2),
                                  py::bytes(reinterpret_cast<const char*>(f.segments.data()), f.segments.size()),
                                  f.segment_labels, cam);
          },
          [](const py::tuple& t) {
            Frame f;
            f.width = t[0].cast<int>();
            f.height = t[1].cast<int>();
            f.step_index = t[2].cast<int>();
            f.timestamp = t[3].cast<double>();
            const std::string bytes = t[4].cast<std::string>();
            f.rgb.assign(bytes.begin(), bytes.end());
            if (t.size() >= 9) {
              const std::string depth = t[5].cast<std::string>(), seg = t[6].cast<std::string>();
              if (depth.size() % sizeof(std::uint16_t) != 0)
                throw py::value_error("frame pickle: the depth buffer has " + std::to_string(depth.size()) +
                                      " bytes, not a whole number of uint16 pixels");
              f.depth_mm.resize(depth.size() / sizeof(std::uint16_t));
              // No depth (a frame without perception): nothing to copy, and an empty vector's data() may be null.
              if (!depth.empty()) std::memcpy(f.depth_mm.data(), depth.data(), depth.size());
              f.segments.assign(seg.begin(), seg.end());
              f.segment_labels = t[7].cast<std::vector<std::string>>();
              if (!t[8].is_none()) {
                auto c = t[8].cast<py::tuple>();
                f.camera = FrameCamera{c[0].cast<Eigen::Vector3d>(), c[1].cast<Eigen::Matrix3d>(), c[2].cast<double>()};
              }
            }
            if (!f.well_formed()) throw py::value_error("frame pickle: pixels do not match the size");
            return f;
          }));

  py::class_<StepRecord>(m, "StepRecord", "What one plan step did in a rollout.")
      .def_readonly("step_index", &StepRecord::step_index, "The plan step, 0-based.")
      .def_readonly("instruction", &StepRecord::instruction, "The plan line that ran.")
      .def_readonly("frame_begin", &StepRecord::frame_begin,
                    "The index into Rollout.frames of the step's first frame.")
      .def_readonly("frame_end", &StepRecord::frame_end,
                    "One past the index of the step's last frame (equal to frame_begin: no frames).")
      .def_readonly("seconds", &StepRecord::seconds, "The step's wall time in seconds.")
      .def_property_readonly("error",
                             [](const StepRecord& s) -> std::optional<std::pair<std::string, std::string>> {
                               if (!s.error) return std::nullopt;
                               return std::pair{std::string(to_string(s.error->code)), s.error->message};
                             },
                             "(code, message) when the step failed, else None")
      .def_readonly("end_state", &StepRecord::end_state,
                    "Environment.state() when the step ended (a SceneState), or None when the world has no "
                    "privileged state.")
      .def_readonly("end_effector", &StepRecord::end_effector, "The gripper's pose and opening when the step ended.")
      .def("__repr__", [](const StepRecord& s) {
        return "StepRecord(" + std::to_string(s.step_index) + ", " + repr_of(s.instruction) +
               (s.error ? ", error=" + std::string(to_string(s.error->code)) : std::string()) + ")";
      });

  auto to_rollout_state = [](const Rollout& r) {
    py::list frames;
    for (const auto& f : r.frames) frames.append(py::cast(f));
    return py::make_tuple(to_json(r), frames);
  };
  py::class_<Rollout>(m, "Rollout", "One execution of a skill: success, the steps, the trajectory and the frames.")
      .def(py::init<>())
      .def_readwrite("success", &Rollout::success, "Whether the task's goal held at the end.")
      .def_readwrite("seed", &Rollout::seed,
                     "The environment seed (the stochastic factor xi, a non-negative int) given to reset.")
      .def_readwrite("trajectory", &Rollout::trajectory,
                     "Everything sent to Environment.follow, in order (a Trajectory).")
      // Lists of copies: a reference into the vector would dangle once it grows.
      .def_property_readonly("steps", [](const Rollout& r) { return r.steps; },
                             "One StepRecord per plan step run, in order (a list of copies).")
      .def_property("frames", [](const Rollout& r) { return r.frames; },
                    [](Rollout& r, std::vector<Frame> f) { r.frames = std::move(f); }, "A copy of the frames (a list).")
      .def("add_frame", [](Rollout& r, const Frame& f) { r.frames.push_back(f); }, py::arg("frame"),
           "Appends a copy of the Frame to the rollout's frames. Returns None.")
      .def_property_readonly("errors",
                             [](const Rollout& r) {
                               std::vector<std::pair<std::string, std::string>> e;
                               for (const auto& x : r.errors) e.emplace_back(std::string(to_string(x.code)), x.message);
                               return e;
                             },
                             "Every error met, in order, as (code, message) tuples; code is an ErrorCode name (e.g.\n"
                             "'no_path').")
      .def_property_readonly("model_calls", &Rollout::model_calls,
                             "Model calls made during the rollout over every phase, failed ones included (0 for a "
                             "pure replay).")
      .def_readonly("timings", &Rollout::timings,
                    "Seconds spent by phase ('execute', 'optimise', 'motion', ...), a dict copy.")
      .def("to_json", [](const Rollout& r) { return to_json(r); }, "JSON without the pixels (docs/schema.md).")
      .def_static("from_json", [](const std::string& s) { return unwrap(rollout_from_json(s)); }, py::arg("text"))
      .def("__eq__", [](const Rollout& a, const Rollout& b) { return to_json(a) == to_json(b) && a.frames.size() == b.frames.size(); })
      .def("__repr__", [](const Rollout& r) {
        return std::string("Rollout(success=") + (r.success ? "True" : "False") + ", " + std::to_string(r.steps.size()) +
               " steps, " + std::to_string(r.frames.size()) + " frames)";
      })
      .def(py::pickle(to_rollout_state, [](const py::tuple& t) {
        Rollout r = unwrap(rollout_from_json(t[0].cast<std::string>()));
        for (auto f : t[1]) r.frames.push_back(f.cast<Frame>());
        return r;
      }));

  // ---- model calls ----
  py::class_<Image>(m, "Image", "An encoded image in a chat message (PNG or JPEG bytes).")
      .def(py::init([](py::bytes data, std::string mime) {
             Image i;
             const std::string s = data;
             i.bytes.assign(s.begin(), s.end());
             i.mime_type = std::move(mime);
             return i;
           }),
           py::arg("data"), py::arg("mime_type") = "image/png")
      .def_readwrite("mime_type", &Image::mime_type, "'image/png' or 'image/jpeg'.")
      .def_property_readonly("data", [](const Image& i) {
        return py::bytes(reinterpret_cast<const char*>(i.bytes.data()), i.bytes.size());
      }, "The encoded image file (bytes, a copy).");
  py::class_<ChatMessage>(m, "ChatMessage", "role ('system', 'user', 'assistant'), content, images.")
      .def(py::init([](std::string role, std::string content, std::vector<Image> images) {
             return ChatMessage{std::move(role), std::move(content), std::move(images)};
           }),
           py::arg("role"), py::arg("content"), py::arg("images") = std::vector<Image>{})
      .def_readwrite("role", &ChatMessage::role, "'system', 'user' or 'assistant'.")
      .def_readwrite("content", &ChatMessage::content, "The message's text.")
      .def_property("images", [](const ChatMessage& c) { return c.images; },
                    [](ChatMessage& c, std::vector<Image> i) { c.images = std::move(i); },
                    "Images attached to the message (a list of Image copies; assign a list to replace them).")
      .def("__repr__", [](const ChatMessage& c) { return "ChatMessage(" + repr_of(c.role) + ", " + std::to_string(c.content.size()) + " chars)"; });
  py::class_<ChatRequest>(m, "ChatRequest", "One chat call as the library makes it.")
      .def(py::init<>())
      .def_property("messages", [](const ChatRequest& r) { return r.messages; },
                    [](ChatRequest& r, std::vector<ChatMessage> messages) { r.messages = std::move(messages); },
                    "The conversation, a list of ChatMessage (copies; assign a list to replace it); must not be empty.")
      .def_readwrite("model", &ChatRequest::model, "The model to ask; '' = the implementation's configured model.")
      .def_readwrite("temperature", &ChatRequest::temperature,
                     "The sampling temperature, a finite number (0 = the most deterministic; always sent).")
      .def_readwrite("max_tokens", &ChatRequest::max_tokens,
                     "The most tokens the reply may have, >= 1 (default 512).")
      .def_readwrite("seed", &ChatRequest::seed, "The sampling seed (a non-negative int), or None.")
      .def_readwrite("stop", &ChatRequest::stop, "Stop sequences, a list of str (a copy).")
      .def_readwrite("phase", &ChatRequest::phase, "The accounting label: 'plan', 'composer', 'reflect', ...")
      .def_property_readonly("response_schema",
                             [](const ChatRequest& r) -> std::optional<std::string> {
                               if (!r.response_format) return std::nullopt;
                               return r.response_format->schema_json;
                             },
                             "The JSON schema the reply must follow, if any (JSON text).")
      .def("__repr__", [](const ChatRequest& r) {
        return "ChatRequest(phase=" + repr_of(r.phase) + ", " + std::to_string(r.messages.size()) + " messages)";
      });
  py::class_<Completion>(m, "Completion", "A model's reply: text, model, finish reason, token counts.")
      .def(py::init([](std::string text, std::string model, long long prompt_tokens, long long completion_tokens) {
             Completion c;
             c.text = std::move(text);
             c.model = std::move(model);
             c.finish_reason = "stop";
             c.prompt_tokens = prompt_tokens;
             c.completion_tokens = completion_tokens;
             return c;
           }),
           py::arg("text"), py::arg("model") = "", py::arg("prompt_tokens") = 0, py::arg("completion_tokens") = 0)
      .def_readwrite("text", &Completion::text, "The reply's text.")
      .def_readwrite("model", &Completion::model,
                     "The model that answered, as the server names it ('' if not reported).")
      .def_readwrite("finish_reason", &Completion::finish_reason,
                     "Why generation ended, as the server says: 'stop', 'length', ...")
      .def_readwrite("prompt_tokens", &Completion::prompt_tokens,
                     "Prompt tokens, as reported by the server (0 if not reported).")
      .def_readwrite("completion_tokens", &Completion::completion_tokens,
                     "Completion tokens, as reported by the server (0 if not reported).")
      .def("__repr__", [](const Completion& c) { return "Completion(" + repr_of(c.text.substr(0, 60)) + ")"; });
  py::class_<ModelUsage>(m, "ModelUsage", "Model calls, tokens and seconds spent.")
      .def_readonly("calls", &ModelUsage::calls,
                    "Logical model calls (one per LanguageModel.complete), failed ones included.")
      .def_readonly("failed", &ModelUsage::failed, "Of calls, those that returned an error.")
      .def_readonly("prompt_tokens", &ModelUsage::prompt_tokens,
                    "Prompt tokens over the calls, as the server reported them.")
      .def_readonly("completion_tokens", &ModelUsage::completion_tokens,
                    "Completion tokens over the calls, as the server reported them.")
      .def_readonly("seconds", &ModelUsage::seconds, "Wall time spent in the calls, in seconds.")
      .def("__repr__", [](const ModelUsage& u) { return "ModelUsage(calls=" + std::to_string(u.calls) + ")"; });
}

}  // namespace vireskill::python
