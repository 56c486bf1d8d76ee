// Value types, part 1: geometry, tasks, plans, skills and diagnoses, as
// Python classes with __repr__, equality, to_json() / from_json() (the
// schema of docs/schema.md) and pickling.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <tuple>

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

void define_values(py::module_& m) {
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
}

}  // namespace vireskill::python
