// The interfaces a Python host implements — Environment, LanguageModel,
// Embedder, Planner, Reflector, SkillStore — through trampolines, so a
// Python subclass runs under the C++ executor, trainer and evaluator exactly
// like a C++ one. Each override is called with the GIL held; a Python
// exception in a Result-returning method becomes a `user` error for C++ and
// re-raises as itself at the library call that met it (errors_py.cpp).
// Methods with no error channel (object_names(), success(), ...) log the
// exception and return an empty answer, as the C ABI's host world does.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "python/src/interfaces.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/planning/offline_planner.hpp"

namespace vireskill::python {
namespace {

/// The Python override of `name`, or a null function (GIL held by the caller).
template <class Base>
py::function override_of(const Base* self, const char* name) {
  return py::get_override(self, name);
}

[[noreturn]] void missing(const char* cls, const char* name) {
  throw py::type_error(std::string(cls) + " subclass must implement " + name + "()");
}

/// For methods without an error channel: log a Python failure, keep it as the
/// likely cause of what fails next (defer_failure) and fall back.
template <class T, class F>
T or_default(const char* who, T fallback, F&& body) {
  py::gil_scoped_acquire gil;
  try {
    return body();
  } catch (py::error_already_set& e) {
    log(LogLevel::warning, "python", std::string(who) + " raised " + e.what());
    defer_failure(python_failure(who, e));
  } catch (const std::exception& e) {
    log(LogLevel::warning, "python", std::string(who) + ": " + e.what());
    defer_failure(make_error(ErrorCode::user, std::string(who) + ": " + e.what()));
  }
  return fallback;
}

class PyEnvironment : public Environment {
 public:
  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override {
    return from_python<SceneInfo>("Environment.reset", [&] {
      auto f = override_of<Environment>(this, "reset");
      if (!f) missing("Environment", "reset");
      return returned<SceneInfo>(f(task, seed));
    });
  }
  [[nodiscard]] std::vector<std::string> object_names() const override {
    return or_default<std::vector<std::string>>("Environment.object_names", {}, [&] {
      auto f = override_of<Environment>(this, "object_names");
      if (!f) missing("Environment", "object_names");
      return returned<std::vector<std::string>>(f());
    });
  }
  [[nodiscard]] Aabb workspace() const override {
    return or_default<Aabb>("Environment.workspace", {}, [&] {
      auto f = override_of<Environment>(this, "workspace");
      if (!f) missing("Environment", "workspace");
      return returned<Aabb>(f());
    });
  }
  Result<ObjectObservation> detect(std::string_view name) override {
    return from_python<ObjectObservation>("Environment.detect", [&] {
      auto f = override_of<Environment>(this, "detect");
      if (!f) missing("Environment", "detect");
      py::object r = f(std::string(name));
      if (r.is_none()) return Result<ObjectObservation>(make_error(ErrorCode::not_found, "no object '" + std::string(name) + "'"));
      return Result<ObjectObservation>(returned<ObjectObservation>(r));
    });
  }
  PointCloud scene_points() override {
    return or_default<PointCloud>("Environment.scene_points", {}, [&] {
      auto f = override_of<Environment>(this, "scene_points");
      return f ? returned<PointCloud>(f()) : PointCloud{};
    });
  }
  [[nodiscard]] EndEffectorState end_effector() const override {
    return or_default<EndEffectorState>("Environment.end_effector", {}, [&] {
      auto f = override_of<Environment>(this, "end_effector");
      if (!f) missing("Environment", "end_effector");
      return returned<EndEffectorState>(f());
    });
  }
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override {
    return from_python<FollowReport>("Environment.follow", [&] {
      auto f = override_of<Environment>(this, "follow");
      if (!f) missing("Environment", "follow");
      return returned<FollowReport>(f(trajectory, step_index));
    });
  }
  [[nodiscard]] std::vector<Frame> frames() const override {
    return or_default<std::vector<Frame>>("Environment.frames", {}, [&] {
      auto f = override_of<Environment>(this, "frames");
      return f ? returned<std::vector<Frame>>(f()) : std::vector<Frame>{};
    });
  }
  [[nodiscard]] std::size_t frame_count() const override {
    return or_default<std::size_t>("Environment.frame_count", 0, [&]() -> std::size_t {
      if (auto f = override_of<Environment>(this, "frame_count")) return returned<std::size_t>(f());
      auto all = override_of<Environment>(this, "frames");
      return all ? py::len(all()) : 0;
    });
  }
  bool success() override {
    return or_default<bool>("Environment.success", false, [&] {
      auto f = override_of<Environment>(this, "success");
      if (!f) missing("Environment", "success");
      return returned<bool>(f());
    });
  }
  [[nodiscard]] std::optional<SceneState> state() const override {
    return or_default<std::optional<SceneState>>("Environment.state", std::nullopt, [&]() -> std::optional<SceneState> {
      auto f = override_of<Environment>(this, "state");
      if (!f) return std::nullopt;
      py::object s = f();
      if (s.is_none()) return std::nullopt;
      return returned<SceneState>(s);
    });
  }
  [[nodiscard]] std::optional<Sensors> sensors() const override {
    return or_default<std::optional<Sensors>>("Environment.sensors", std::nullopt, [&]() -> std::optional<Sensors> {
      auto f = override_of<Environment>(this, "sensors");
      if (!f) return std::nullopt;
      py::object s = f();
      if (s.is_none()) return std::nullopt;
      return returned<Sensors>(s);
    });
  }
  [[nodiscard]] std::optional<ArmReading> arm_reading() const override {
    return or_default<std::optional<ArmReading>>("Environment.arm_reading", std::nullopt, [&]() -> std::optional<ArmReading> {
      auto f = override_of<Environment>(this, "arm_reading");
      if (!f) return std::nullopt;
      py::object a = f();
      if (a.is_none()) return std::nullopt;
      return returned<ArmReading>(a);
    });
  }
  void set_frame_recording(bool wanted) override {
    or_default<bool>("Environment.set_frame_recording", false, [&] {
      if (auto f = override_of<Environment>(this, "set_frame_recording")) f(wanted);
      return false;
    });
  }
};

class PyLanguageModel : public LanguageModel {
 public:
  [[nodiscard]] std::string name() const override {
    return or_default<std::string>("LanguageModel.name", "python-model", [&] {
      auto f = override_of<LanguageModel>(this, "name");
      return f ? returned<std::string>(f()) : std::string("python-model");
    });
  }

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override {
    return from_python<Completion>("LanguageModel.do_complete", [&] {
      auto f = override_of<LanguageModel>(this, "do_complete");
      if (!f) missing("LanguageModel", "do_complete");
      py::object r = f(request);
      if (py::isinstance<py::str>(r)) {
        Completion c;
        c.text = returned<std::string>(r);
        c.finish_reason = "stop";
        return c;
      }
      return returned<Completion>(r);
    });
  }
};

class PyEmbedder : public Embedder {
 public:
  [[nodiscard]] std::string name() const override {
    return or_default<std::string>("Embedder.name", "python-embedder", [&] {
      auto f = override_of<Embedder>(this, "name");
      if (!f) missing("Embedder", "name");
      return returned<std::string>(f());
    });
  }
  [[nodiscard]] int dimension() const override {
    return or_default<int>("Embedder.dimension", 0, [&] {
      auto f = override_of<Embedder>(this, "dimension");
      if (!f) missing("Embedder", "dimension");
      return returned<int>(f());
    });
  }

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) override {
    return from_python<std::vector<Embedding>>("Embedder.do_embed", [&] {
      auto f = override_of<Embedder>(this, "do_embed");
      if (!f) missing("Embedder", "do_embed");
      auto a = f(std::vector<std::string>(texts.begin(), texts.end()))
                   .cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
      if (a.ndim() != 2 || static_cast<std::size_t>(a.shape(0)) != texts.size())
        return Result<std::vector<Embedding>>(
            make_error(ErrorCode::bad_response, "Embedder.do_embed must return one vector per text (shape (n, dimension))"));
      std::vector<Embedding> out(texts.size());
      for (std::size_t i = 0; i < texts.size(); ++i) out[i].assign(a.data(static_cast<py::ssize_t>(i), 0), a.data(static_cast<py::ssize_t>(i), 0) + a.shape(1));
      return Result<std::vector<Embedding>>(std::move(out));
    });
  }
};

PlanResult plan_result(py::object r) {
  PlanResult p;
  p.plan = returned<Plan>(r);
  return p;
}

/// Writes the programs of a Python planner that does not (thread-safe).
Planner& program_writer() {
  static const std::unique_ptr<Planner> writer = [] {
    auto p = planning::OfflinePlanner::create();
    if (!p) throw std::runtime_error("the offline planner: " + p.error().describe());
    return std::unique_ptr<Planner>(std::move(*p));
  }();
  return *writer;
}

class PyPlanner : public Planner {
 public:
  [[nodiscard]] std::string name() const override {
    return or_default<std::string>("Planner.name", "python-planner", [&] {
      auto f = override_of<Planner>(this, "name");
      return f ? returned<std::string>(f()) : std::string("python-planner");
    });
  }

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override {
    return from_python<PlanResult>("Planner.do_plan", [&] {
      auto f = override_of<Planner>(this, "do_plan");
      if (!f) missing("Planner", "do_plan");
      return plan_result(f(task, context));
    });
  }
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override {
    return from_python<PlanResult>("Planner.do_replan", [&] {
      auto f = override_of<Planner>(this, "do_replan");
      if (!f) missing("Planner", "do_replan");
      return plan_result(f(task, failed, diagnosis, context));
    });
  }
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override {
    return from_python<LmpResult>("Planner.do_generate_lmp", [&] {
      auto f = override_of<Planner>(this, "do_generate_lmp");
      if (!f) {  // a planner that only plans: the offline planner writes the programs (as for a C host's)
        py::gil_scoped_release release;
        return program_writer().generate_lmp(kind, query, context);
      }
      LmpResult r;
      r.code = returned<std::string>(f(std::string(to_string(kind)), std::string(query), context));
      return Result<LmpResult>(std::move(r));
    });
  }
};

class PyReflector : public Reflector {
 public:
  [[nodiscard]] std::string name() const override {
    return or_default<std::string>("Reflector.name", "python-reflector", [&] {
      auto f = override_of<Reflector>(this, "name");
      return f ? returned<std::string>(f()) : std::string("python-reflector");
    });
  }
  /// needs() -> Sensors: what the reflector reads, checked against the world's.
  [[nodiscard]] ReflectorNeeds needs() const override {
    const Sensors s = or_default<Sensors>("Reflector.needs", Sensors{}, [&] {
      auto f = override_of<Reflector>(this, "needs");
      return f ? returned<Sensors>(f()) : Sensors{};
    });
    return {.frames = s.frames || s.perception, .perception = s.perception, .state = s.state};
  }

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                 const CallControl&) override {
    return from_python<Reflection>("Reflector.do_diagnose", [&] {
      auto f = override_of<Reflector>(this, "do_diagnose");
      if (!f) missing("Reflector", "do_diagnose");
      Reflection r;
      r.diagnosis = returned<Diagnosis>(f(task, skill, rollout));
      return r;
    });
  }
};

class PySkillStore : public SkillStore {
 protected:
  Result<SkillVersion> do_put(const Skill& skill, int iteration) override {
    return from_python<SkillVersion>("SkillStore.do_put", [&] {
      auto f = override_of<SkillStore>(this, "do_put");
      if (!f) missing("SkillStore", "do_put");
      return returned<SkillVersion>(f(skill, iteration));
    });
  }
  Result<std::optional<Skill>> do_get(const TaskId& task, std::optional<int> as_of) override {
    return from_python<std::optional<Skill>>("SkillStore.do_get", [&] {
      auto f = override_of<SkillStore>(this, "do_get");
      if (!f) missing("SkillStore", "do_get");
      return returned<std::optional<Skill>>(f(task, as_of));
    });
  }
  Result<std::vector<Skill>> do_snapshot(std::optional<int> as_of) override {
    return from_python<std::vector<Skill>>("SkillStore.do_snapshot", [&] {
      auto f = override_of<SkillStore>(this, "do_snapshot");
      if (!f) missing("SkillStore", "do_snapshot");
      return returned<std::vector<Skill>>(f(as_of));
    });
  }
  Result<std::vector<SkillVersion>> do_history(const TaskId& task) override {
    return from_python<std::vector<SkillVersion>>("SkillStore.do_history", [&] {
      auto f = override_of<SkillStore>(this, "do_history");
      if (!f) missing("SkillStore", "do_history");
      return returned<std::vector<SkillVersion>>(f(task));
    });
  }
  Result<void> do_record_trial(const TaskId& task, int version, bool success, const std::string& key) override {
    return from_python<void>("SkillStore.do_record_trial", [&] {
      auto f = override_of<SkillStore>(this, "do_record_trial");
      if (!f) missing("SkillStore", "do_record_trial");
      f(task, version, success, key);
      return ok();
    });
  }
  Result<std::vector<TaskId>> do_tasks() override {
    return from_python<std::vector<TaskId>>("SkillStore.do_tasks", [&] {
      auto f = override_of<SkillStore>(this, "do_tasks");
      if (!f) missing("SkillStore", "do_tasks");
      return returned<std::vector<TaskId>>(f());
    });
  }
};

}  // namespace

void define_interfaces(py::module_& m) {
  py::class_<PlanContext>(m, "PlanContext", "What a planner is told: the objects, retrieved examples, seed, attempt.")
      .def(py::init<>())
      .def_readwrite("object_names", &PlanContext::object_names,
                     "The scene's object names, as the prompt's objects = [...] (a list copy).")
      .def_readwrite("seed", &PlanContext::seed, "A seed (non-negative int) for planners that sample choices.")
      .def_readwrite("attempt", &PlanContext::attempt, "0 for the first plan, n for the n-th replan.")
      .def_property_readonly("examples", [](const PlanContext& c) {
        py::list l;
        for (const auto& e : c.examples)
          l.append(py::make_tuple(e.skill, e.score, e.rule == RetrievalRule::task_similarity ? "task_similarity" : "line_similarity"));
        return l;
      }, "[(skill, score, rule)]");
  py::class_<LmpContext>(m, "LmpContext", "What a program writer is told: the objects, the composer line, seed.")
      .def(py::init<>())
      .def_readwrite("object_names", &LmpContext::object_names, "The scene's object names (a list copy).")
      .def_readwrite("parent_query", &LmpContext::parent_query,
                     "The composer line this low-level call came from ('' for a composer program).")
      .def_readwrite("seed", &LmpContext::seed, "A seed (non-negative int) for program writers that sample.");

  py::class_<Environment, PyEnvironment, std::shared_ptr<Environment>>(
      m, "Environment",
      "A world (simulator or robot). Subclass it and implement reset, object_names, workspace, detect,\n"
      "end_effector, follow, success (and optionally scene_points, frames, frame_count, state).")
      .def(py::init<>())
      .def("reset", [](Environment& e, const Task& t, std::uint64_t seed) { return unwrap(without_gil([&] { return e.reset(t, seed); })); },
           py::arg("task"), py::arg("seed"),
           "Builds the task's scene and returns a SceneInfo. seed is the stochastic factor xi (a non-negative int):\n"
           "the same task and seed must give the same scene. Override it; raises what the world's reset raises.")
      .def("object_names", &Environment::object_names,
           "The names usable with detect(), as planners are shown them (objects = [...]): a list of str. Override "
           "it.")
      .def("workspace", &Environment::workspace,
           "The reachable workspace, an Aabb in metres (the voxel maps cover exactly this box). Override it.")
      .def("detect", [](Environment& e, const std::string& n) { return unwrap(without_gil([&] { return e.detect(n); })); },
           py::arg("name"),
           "Observes one object by name and returns its ObjectObservation (metres). An override returns None for an\n"
           "unknown name, which raises NotFoundError here. Override it.")
      .def("scene_points", &Environment::scene_points,
           "Scene points for collision checking (a PointCloud in metres, without the robot). Optional override "
           "(default: an empty cloud).")
      .def("end_effector", &Environment::end_effector,
           "The gripper as the robot's own sensors report it: an EndEffectorState (pose, measured opening in [0, "
           "1]). Override it.")
      .def("follow", [](Environment& e, const Trajectory& t, int s) { return unwrap(without_gil([&] { return e.follow(t, s); })); },
           py::arg("trajectory"),
           py::arg("step_index"),
           "Follows a Trajectory that has passed the SafetyEnvelope and returns a FollowReport; frames recorded\n"
           "meanwhile are tagged with step_index (the plan step, 0-based). Override it.")
      .def("frames", &Environment::frames,
           "Every Frame recorded since reset, in order (a list). Optional override (default: []).")
      .def("frame_count", &Environment::frame_count,
           "The number of frames recorded since reset (default: len(frames())); override it when frames() is costly.")
      .def("success", &Environment::success,
           "Whether the task's goal holds now (bool). Override it; an exception is logged and counts as False.")
      .def("state", &Environment::state,
           "Privileged simulator state (a SceneState), or None when the world has none (the default, e.g. a real "
           "robot).")
      .def("set_frame_recording", &Environment::set_frame_recording, py::arg("wanted"),
           "A hint: whether the next rollouts' frames will be used (evaluation says False). Default: ignored.")
      .def("sensors", &Environment::sensors,
           "What this world's sensors give reflection: a Sensors(frames, perception, state), or None (not declared; "
           "the default). Declare it so that a reflector that cannot work with this world is refused before training.")
      .def("arm_reading", &Environment::arm_reading,
           "The arm carrying the gripper as the robot reports it: an ArmReading(joints, base), or None (the default: "
           "no arm). An executor given a robot model (ExecutorConfig.arm) checks every motion against the arm from "
           "it, and refuses a world whose reading does not fit the model.");

  py::class_<ArmReading>(m, "ArmReading",
                         "The arm as the robot reports it: joints (its encoders, rad, in the robot model's order) and "
                         "base (where its base stands in the world frame, a Pose).")
      .def(py::init([](std::vector<double> joints, const Pose& base) { return ArmReading{std::move(joints), base}; }),
           py::arg("joints"), py::arg("base") = Pose{})
      .def_readwrite("joints", &ArmReading::joints, "The joints' positions (a list of floats).")
      .def_readwrite("base", &ArmReading::base, "The base frame in the world frame (a Pose).")
      .def("__repr__", [](const ArmReading& a) { return "ArmReading(" + std::to_string(a.joints.size()) + " joints)"; });

  py::class_<Sensors>(m, "Sensors",
                      "What an Environment's sensors give reflection: frames (camera frames), perception (frames with "
                      "depth_mm, segments and camera: what the perception reflector needs), state (privileged state).")
      .def(py::init([](bool frames, bool perception, bool state) { return Sensors{frames, perception, state}; }),
           py::arg("frames") = false, py::arg("perception") = false, py::arg("state") = false)
      .def_readwrite("frames", &Sensors::frames,
                     "True when frames() returns the camera frames recorded since reset (RGB at least).")
      .def_readwrite("perception", &Sensors::perception,
                     "True when those frames also carry depth_mm, segments and camera (Frame.has_perception).")
      .def_readwrite("state", &Sensors::state, "True when state() gives privileged simulator state.")
      .def(py::self == py::self)
      .def("__repr__", [](const Sensors& s) {
        return std::string("Sensors(frames=") + (s.frames ? "True" : "False") + ", perception=" +
               (s.perception ? "True" : "False") + ", state=" + (s.state ? "True" : "False") + ")";
      });

  py::class_<LanguageModel, PyLanguageModel, std::shared_ptr<LanguageModel>>(
      m, "LanguageModel",
      "A chat model. Subclass it and implement name() and do_complete(request) -> Completion | str.")
      .def(py::init<>())
      .def("name", &LanguageModel::name,
           "A short name for logs and provenance, e.g. 'openai:gpt-4.1-mini' (a Python subclass without it: "
           "'python-model').")
      .def("complete", [](LanguageModel& lm, const ChatRequest& r) { return unwrap(without_gil([&] { return lm.complete(r); })); },
           py::arg("request"), "Validates the request, then calls do_complete.");

  py::class_<Embedder, PyEmbedder, std::shared_ptr<Embedder>>(
      m, "Embedder",
      "Text embeddings. Subclass it and implement name(), dimension() and do_embed(texts) -> (n, d) array.")
      .def(py::init<>())
      .def("name", &Embedder::name,
           "The embedder's name, stored with every vector so that vectors of two embedders are never mixed. Override "
           "it.")
      .def("dimension", &Embedder::dimension, "The length of every vector embed() returns (an int > 0). Override it.")
      .def("embed",
           [](Embedder& e, const std::vector<std::string>& texts) {
             std::vector<Embedding> v = unwrap(without_gil([&] { return e.embed(texts); }));
             const std::size_t d = v.empty() ? 0 : v.front().size();
             py::array_t<float> a({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(d)});
             for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), a.mutable_data(static_cast<py::ssize_t>(i), 0));
             return a;
           },
           py::arg("texts"), "One float32 vector per text: an (n, dimension) array.");

  py::class_<Planner, PyPlanner, std::shared_ptr<Planner>>(
      m, "Planner",
      "A planner. Subclass it and implement name(), do_plan(task, context) -> Plan,\n"
      "do_replan(task, failed_plan, diagnosis, context) -> Plan and, to write programs,\n"
      "do_generate_lmp(kind, query, context) -> str (without it the offline planner writes them).")
      .def(py::init<>())
      .def("name", &Planner::name,
           "A short name for logs, provenance and the report's labels (a Python subclass without it: "
           "'python-planner').")
      .def("plan",
           [](Planner& p, const Task& t, const PlanContext& c) {
             return unwrap(without_gil([&] { return p.plan(t, c); })).plan;
           },
           py::arg("task"), py::arg("context") = PlanContext{},
           "A fresh Plan for the task (calls do_plan). InvalidArgumentError for an empty description; the\n"
           "planner's own errors otherwise (e.g. ModelError).")
      .def("replan",
           [](Planner& p, const Task& t, const Plan& failed, const Diagnosis& d, const PlanContext& c) {
             return unwrap(without_gil([&] { return p.replan(t, failed, d, c); })).plan;
           },
           py::arg("task"), py::arg("failed_plan"), py::arg("diagnosis"), py::arg("context") = PlanContext{},
           "A repaired Plan from the failed one and its Diagnosis (calls do_replan); raises the planner's errors.")
      .def("generate_lmp",
           [](Planner& p, const std::string& kind, const std::string& query, const LmpContext& c) {
             auto k = lmp_kind_from_string(kind);
             if (!k) throw py::value_error("unknown LMP kind '" + kind + "'");
             return unwrap(without_gil([&] { return p.generate_lmp(*k, query, c); })).code;
           },
           py::arg("kind"), py::arg("query"), py::arg("context") = LmpContext{},
           "The program text (str) for one (kind, query): kind is 'composer', 'parse_query_obj',\n"
           "'get_affordance_map', 'get_avoidance_map', 'get_rotation_map', 'get_velocity_map' or 'get_gripper_map'\n"
           "(another is a ValueError); InvalidArgumentError for an empty query.");

  py::class_<Reflector, PyReflector, std::shared_ptr<Reflector>>(
      m, "Reflector",
      "A failure diagnoser. Subclass it and implement do_diagnose(task, skill, rollout) -> Diagnosis;\n"
      "optionally name() -> str and needs() -> Sensors (what it reads: frames, perception = depth and\n"
      "masks, state), which train() checks against the world's sensors before the first rollout.")
      .def(py::init<>())
      .def("name", &Reflector::name,
           "A short name for logs and the report's labels (a Python subclass without it: 'python-reflector').")
      .def(
          "needs",
          [](const Reflector& r) {
            const ReflectorNeeds n = r.needs();
            return Sensors{n.frames, n.perception, n.state};
          },
          "What the reflector reads of a rollout, as Sensors.")
      .def("diagnose",
           [](Reflector& r, const Task& t, const Skill& s, const Rollout& ro) {
             return unwrap(without_gil([&] { return r.diagnose(t, s, ro); })).diagnosis;
           },
           py::arg("task"), py::arg("skill"), py::arg("rollout"),
           "Where and why a failed rollout failed: a Diagnosis (calls do_diagnose). InvalidArgumentError when the\n"
           "rollout succeeded; the reflector's own errors otherwise.");

  py::class_<SkillStore, PySkillStore, std::shared_ptr<SkillStore>>(
      m, "SkillStore",
      "Skill memory. Subclass it (do_put, do_get, do_snapshot, do_history, do_record_trial, do_tasks)\n"
      "or use SqliteSkillStore.")
      .def(py::init<>())
      .def("put", [](SkillStore& s, const Skill& k, int it) { return unwrap(without_gil([&] { return s.put(k, it); })); },
           py::arg("skill"), py::arg("iteration"),
           "Records the skill as its task's skill at training iteration (>= 1, non-decreasing per task) and returns\n"
           "the SkillVersion it was stored as (unchanged content: the latest version). InvalidArgumentError for an\n"
           "empty task id, iteration < 1 or an iteration below the task's latest.")
      .def("get", [](SkillStore& s, const TaskId& t, std::optional<int> as_of) { return unwrap(without_gil([&] { return s.get(t, as_of); })); },
           py::arg("task_id"), py::arg("as_of") = std::nullopt,
           "The task's Skill as of training iteration as_of (the version current after the last put with\n"
           "iteration <= as_of), or its latest with None; None when there is none.")
      .def("snapshot", [](SkillStore& s, std::optional<int> as_of) { return unwrap(without_gil([&] { return s.snapshot(as_of); })); },
           py::arg("as_of") = std::nullopt,
           "Every task's Skill as of training iteration as_of (None: the latest), ordered by task id (a list).")
      .def("history", [](SkillStore& s, const TaskId& t) { return unwrap(without_gil([&] { return s.history(t); })); }, py::arg("task_id"),
           "All SkillVersions of a task, oldest first ([] if it has none).")
      .def("record_trial",
           [](SkillStore& s, const TaskId& t, int v, bool ok_, const std::string& key) {
             unwrap(without_gil([&] { return s.record_trial(t, v, ok_, key); }));
           },
           py::arg("task_id"), py::arg("version"), py::arg("success"), py::arg("trial_key") = "",
           "Adds one evaluation or replay outcome to a version's trial counters. With a non-empty trial_key (e.g.\n"
           "the trial's seed) it counts once per (version, key). NotFoundError for an unknown version.")
      .def("tasks", [](SkillStore& s) { return unwrap(without_gil([&] { return s.tasks(); })); },
           "The ids of all tasks with at least one skill, sorted (a list of str).");
}

// ---- environments owned by C++ (interfaces.hpp) ----

namespace {
/// Forwards every call to an Environment kept alive by a Python reference.
class OwnedEnvironment final : public Environment {
 public:
  explicit OwnedEnvironment(std::shared_ptr<Environment> inner) : inner_(std::move(inner)) {}
  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override { return inner_->reset(task, seed); }
  [[nodiscard]] std::vector<std::string> object_names() const override { return inner_->object_names(); }
  [[nodiscard]] Aabb workspace() const override { return inner_->workspace(); }
  Result<ObjectObservation> detect(std::string_view name) override { return inner_->detect(name); }
  PointCloud scene_points() override { return inner_->scene_points(); }
  [[nodiscard]] EndEffectorState end_effector() const override { return inner_->end_effector(); }
  Result<FollowReport> follow(const Trajectory& t, int step_index) override { return inner_->follow(t, step_index); }
  [[nodiscard]] std::vector<Frame> frames() const override { return inner_->frames(); }
  [[nodiscard]] std::size_t frame_count() const override { return inner_->frame_count(); }
  bool success() override { return inner_->success(); }
  [[nodiscard]] std::optional<SceneState> state() const override { return inner_->state(); }
  [[nodiscard]] std::optional<Sensors> sensors() const override { return inner_->sensors(); }
  [[nodiscard]] std::optional<ArmReading> arm_reading() const override { return inner_->arm_reading(); }
  void set_frame_recording(bool wanted) override { inner_->set_frame_recording(wanted); }

 private:
  std::shared_ptr<Environment> inner_;
};
}  // namespace

loop::EnvironmentFactory environment_factory(py::object make) {
  auto holder = held_under_gil(std::move(make));
  return [holder]() -> Result<std::unique_ptr<Environment>> {
    return from_python<std::unique_ptr<Environment>>("the environment factory", [&] {
      py::object env = (*holder)();
      if (!py::isinstance<Environment>(env))
        throw py::type_error("the environment factory must return a vireskill.Environment, not " +
                             py::repr(py::type::of(env)).cast<std::string>());
      return Result<std::unique_ptr<Environment>>(std::make_unique<OwnedEnvironment>(python_owned<Environment>(env)));
    });
  };
}

}  // namespace vireskill::python
