// The executor and the lifelong loop: run a skill on an environment, train
// and evaluate (Algorithms 1 and 2) as `vireskill train` does, reports.
// Every long call releases the GIL, so the loop's worker threads can call
// Python environments and models (each call takes the GIL itself).
#include <pybind11/functional.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "python/src/bindings.hpp"
#include "python/src/interfaces.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/report.hpp"
#include "vireskill/loop/study.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/planning/offline_planner.hpp"

#if VIRESKILL_HAVE_MUJOCO
#include "vireskill/sim/executor_config.hpp"
#endif

namespace vireskill::python {
namespace {

lmp::VoxelExecutorConfig executor_config(const std::string& preset, std::optional<double> table_height,
                                         std::optional<int> map_size) {
  lmp::VoxelExecutorConfig c;
  // "mujoco": the world's default robot, the Panda; "mujoco-floating": its floating gripper.
  if (preset == "mujoco" || preset == "mujoco-panda" || preset == "mujoco-floating") {
#if VIRESKILL_HAVE_MUJOCO
    c = sim::executor_config(preset == "mujoco-floating" ? "floating" : "panda");
#else
    raise(Error{ErrorCode::unsupported, "this vireskill was built without MuJoCo"});
#endif
  } else if (preset != "default") {
    throw py::value_error("preset must be 'default', 'mujoco', 'mujoco-panda' or 'mujoco-floating'");
  }
  if (table_height) c.api.table_height = *table_height;
  if (map_size) c.api.map_size = *map_size;
  return c;
}

/// A Python callback run from the loop's worker threads (serialised by the
/// loop); its exceptions are logged, never thrown into the loop.
template <class... Args>
std::function<void(Args...)> callback(std::optional<py::function> f, const char* who) {
  if (!f) return {};
  auto holder = held_under_gil(std::move(*f));
  return [holder, who](Args... args) {
    py::gil_scoped_acquire gil;
    try {
      (*holder)(args...);
    } catch (py::error_already_set& e) {
      log(LogLevel::warning, "python", std::string(who) + " raised " + e.what());
    }
  };
}

}  // namespace

void define_loop(py::module_& m) {
  py::class_<Cancel>(m, "Cancel", "A stop request for a running train / evaluate / run, from any thread.")
      .def(py::init<>())
      .def("cancel", [](Cancel& c) { c.source.request_stop(); }, "Stops the calls given this token at their next check.")
      .def_property_readonly("cancelled", [](const Cancel& c) { return c.source.stop_requested(); },
                             "True once cancel() has been called.");

  py::class_<lmp::VoxelExecutorConfig>(m, "ExecutorConfig", "The VoxPoser executor's settings.")
      .def(py::init(&executor_config), py::arg("preset") = "default", py::arg("table_height") = std::nullopt,
           py::arg("map_size") = std::nullopt)
      .def_property("table_height", [](const lmp::VoxelExecutorConfig& c) { return c.api.table_height; },
                    [](lmp::VoxelExecutorConfig& c, double z) { c.api.table_height = z; },
                    "The z of the table top in metres (for detect('table')); None (the default): the workspace's min z.")
      .def_property("map_size", [](const lmp::VoxelExecutorConfig& c) { return c.api.map_size; },
                    [](lmp::VoxelExecutorConfig& c, int n) { c.api.map_size = n; },
                    "Voxels per axis of the value maps, 2..512 (VoxPoser: 100; checked when a VoxelExecutor is made).")
      .def_property("remember_hidden_parts", [](const lmp::VoxelExecutorConfig& c) { return c.api.remember_hidden_parts; },
                    [](lmp::VoxelExecutorConfig& c, bool b) { c.api.remember_hidden_parts = b; },
                    "Whether detect() keeps, within a rollout, the points it saw of an object that has not moved and\n"
                    "that the cameras no longer see (the hand above it); True by default (docs/executor.md).")
      .def_readwrite("optimiser", &lmp::VoxelExecutorConfig::optimiser,
                     "The value-map optimiser's settings (an OptimiserConfig; mode 'voxposer' by default).")
      .def_property(
          "arm", [](const lmp::VoxelExecutorConfig& c) { return std::const_pointer_cast<RobotModel>(c.arm); },
          [](lmp::VoxelExecutorConfig& c, std::shared_ptr<RobotModel> model) { c.arm = std::move(model); },
          "The host's arm (a RobotModel), or None: with it every motion is checked against the arm (reach, joint "
          "speeds, self-collision, links against the scene) from the environment's arm_reading(), and a world "
          "without one or with another joint count is refused at the rollout's start. Presets 'mujoco' and "
          "'mujoco-panda' set the Panda; 'mujoco-floating' leaves it None.");

  py::class_<Executor, std::shared_ptr<Executor>>(m, "Executor", "Runs a skill on an environment.")
      .def("name", &Executor::name, "The executor's name, for logs.")
      .def(
          "run",
          [](Executor& ex, const Skill& skill, const Task& task, Environment& env, std::uint64_t seed,
             std::shared_ptr<Planner> code_generator, bool reset, const Cancel* cancel) {
            ExecOptions o;
            o.seed = seed;
            o.reset = reset;
            o.code_generator = code_generator.get();
            return unwrap(interruptible(cancel, [&](std::stop_token stop) {
              o.control.stop = stop;
              return ex.run(skill, task, env, o);
            }));
          },
          py::arg("skill"), py::arg("task"), py::arg("environment"), py::arg("seed") = 0,
          py::arg("code_generator") = nullptr, py::arg("reset") = true, py::arg("cancel") = nullptr,
          "Runs the skill (missing programs come from code_generator, or fail the step without one).");
  py::class_<lmp::VoxelExecutor, Executor, std::shared_ptr<lmp::VoxelExecutor>>(
      m, "VoxelExecutor", "VoxPoser's executor: LMP programs -> value maps -> optimised paths -> motion.")
      .def(py::init([](const lmp::VoxelExecutorConfig& c) {
             return std::shared_ptr<lmp::VoxelExecutor>(unwrap(lmp::VoxelExecutor::create(c)));
           }),
           py::arg("config") = lmp::VoxelExecutorConfig{});

  py::class_<loop::IterationRecord>(m, "IterationRecord", "What one training iteration did.")
      .def_readonly("task", &loop::IterationRecord::task, "The task's id.")
      .def_readonly("round", &loop::IterationRecord::round, "The training round, 1-based.")
      .def_readonly("iteration", &loop::IterationRecord::iteration,
                    "The global training iteration, 1-based: (round - 1) * iterations per round + k.")
      .def_readonly("seed", &loop::IterationRecord::seed,
                    "The environment seed (non-negative int) of the iteration's rollout.")
      .def_readonly("success", &loop::IterationRecord::success, "Whether the rollout succeeded.")
      .def_readonly("skill_hash", &loop::IterationRecord::skill_hash,
                    "The content_hash of the skill that was executed ('' if there was none).")
      .def_readonly("stored_version", &loop::IterationRecord::stored_version,
                    "The store's version number of the skill after a success, else 0.")
      .def_readonly("k", &loop::IterationRecord::k, "The iteration within its round (1-based).")
      .def_readonly("from_memory", &loop::IterationRecord::from_memory,
                    "The round started from a stored skill and this is still it.")
      .def_readonly("diagnosis", &loop::IterationRecord::diagnosis,
                    "The failure's Diagnosis as the strategy was given it (fields its information contract withholds "
                    "are at their defaults), or None.")
      .def_readonly("seconds", &loop::IterationRecord::seconds, "The iteration's wall time in seconds.")
      .def_readonly("planner_calls", &loop::IterationRecord::planner_calls,
                    "What the planner did in the iteration: plan and replan calls plus the programs it wrote during "
                    "the rollout.")
      .def_readonly("examples", &loop::IterationRecord::examples, "Retrieved examples given to the planner.")
      .def_property_readonly("evidence", [](const loop::IterationRecord& r) { return r.evidence; },
                             "Frames the diagnosis cites (copies).")
      .def_property_readonly("action", [](const loop::IterationRecord& r) { return std::string(loop::to_string(r.action)); },
                             "What the iteration did: 'stored', 'kept', 'regenerated', 'replanned', 'no_replan' or\n"
                             "'error' (nothing could run).")
      .def_property_readonly("error", [](const loop::IterationRecord& r) -> std::optional<std::pair<std::string, std::string>> {
        if (!r.error) return std::nullopt;
        return std::pair{std::string(to_string(r.error->code)), r.error->message};
      }, "(code, message) of the rollout's terminal error, or of why nothing ran; None without one.")
      .def_property_readonly(
          "response_error",
          [](const loop::IterationRecord& r) -> std::optional<std::pair<std::string, std::string>> {
            if (!r.response_error) return std::nullopt;
            return std::pair{std::string(to_string(r.response_error->code)), r.response_error->message};
          },
          "(code, message) when the failure could not be diagnosed or repaired (the iteration kept its skill).")
      .def("__repr__", [](const loop::IterationRecord& r) {
        return "IterationRecord(" + r.task + ", iteration " + std::to_string(r.iteration) + ", " +
               (r.success ? "success" : "failure") + ", " + std::string(loop::to_string(r.action)) + ")";
      });
  py::class_<loop::SnapshotScore>(m, "SnapshotScore", "A task's skill at one snapshot, scored over N trials.")
      .def_readonly("task", &loop::SnapshotScore::task, "The task's id.")
      .def_readonly("snapshot", &loop::SnapshotScore::snapshot,
                    "The snapshot k, 1-based: the skill memory as of training iteration k.")
      .def_readonly("has_skill", &loop::SnapshotScore::has_skill,
                    "Whether the snapshot held a skill for the task (without one the rate is 0).")
      .def_readonly("successes", &loop::SnapshotScore::successes, "Trials that succeeded.")
      .def_readonly("trials", &loop::SnapshotScore::trials,
                    "Trials run (N); trials that could not run count as failures.")
      .def_readonly("model_calls", &loop::SnapshotScore::model_calls,
                    "Model calls during the trials (should be 0: evaluation replays).")
      .def_property_readonly("rate", &loop::SnapshotScore::rate,
                             "The success rate successes / trials, in [0, 1] (0 with no trials).")
      .def("__repr__", [](const loop::SnapshotScore& s) {
        return "SnapshotScore(" + s.task + ", snapshot " + std::to_string(s.snapshot) + ", " + std::to_string(s.successes) +
               "/" + std::to_string(s.trials) + ")";
      });
  py::class_<loop::EvaluationResult>(m, "EvaluationResult", "Algorithm 2's scores.")
      .def_property_readonly("scores", [](const loop::EvaluationResult& r) { return r.scores; },
                             "One SnapshotScore per (task, snapshot), by task in input order, then snapshot (a list "
                             "of copies).")
      .def_readonly("complete", &loop::EvaluationResult::complete,
                    "False when the evaluation was stopped before every (task, snapshot) was scored.")
      .def("learning_curve", &loop::EvaluationResult::learning_curve, py::arg("task_ids") = std::vector<TaskId>{},
           "Mean success rate over tasks at each snapshot (index 0 = snapshot 1).");
  py::class_<loop::StrategyRun>(m, "StrategyRun", "One strategy's training records and evaluation.")
      .def_readonly("strategy", &loop::StrategyRun::strategy, "The strategy's name, e.g. 'vireskill', 'retry'.")
      .def_readonly("label", &loop::StrategyRun::label,
                    "What the report's column is (planner and reflector), e.g. 'offline planner + perception\n"
                    "reflector'.")
      .def_property_readonly("training_planner_calls", &loop::StrategyRun::training_planner_calls,
                             "Planner use in training: the sum of the records' planner_calls.")
      .def_readonly("evaluation_planner_calls", &loop::StrategyRun::evaluation_planner_calls,
                    "Calls that reached the planner during evaluation (replays, so 0 unless the strategy writes "
                    "programs as it goes).")
      .def_property_readonly("failures_not_diagnosed", &loop::StrategyRun::failures_not_diagnosed,
                             "Failed rollouts the strategy could not diagnose or repair.")
      .def_property_readonly("records", [](const loop::StrategyRun& r) { return r.training.records; },
                             "Every training IterationRecord, in order (a list of copies).")
      .def_readonly("evaluation", &loop::StrategyRun::evaluation, "The EvaluationResult of the strategy's snapshots.")
      .def_readonly("training_seconds", &loop::StrategyRun::training_seconds,
                    "The wall time of training, in seconds.")
      .def_readonly("evaluation_seconds", &loop::StrategyRun::evaluation_seconds,
                    "The wall time of evaluation, in seconds.");
  py::class_<loop::ReportInput>(m, "Report", "A study's results: runs per strategy, the table, JSON and HTML.")
      .def_readonly("title", &loop::ReportInput::title, "The study's title, shown at the top of the report.")
      .def_property_readonly("tasks", [](const loop::ReportInput& r) { return r.tasks; },
                             "The study's Tasks; their group fields are the table's rows (a list of copies).")
      .def_property_readonly("runs", [](const loop::ReportInput& r) { return r.runs; },
                             "One StrategyRun per strategy, in column order (a list of copies).")
      .def_readonly("notes", &loop::ReportInput::notes,
                    "Free text shown at the top (e.g. which world, planner and reflector ran).")
      .def("run", [](const loop::ReportInput& r, const std::string& strategy) {
        for (const auto& run : r.runs)
          if (run.strategy == strategy) return run;
        throw py::key_error(strategy);
      }, py::arg("strategy"), "The StrategyRun of the named strategy (a copy); KeyError when the study has none.")
      .def("table", [](const loop::ReportInput& r) { return loop::format_table(loop::last_iteration_table(r)); },
           "The last-iteration success table as text.")
      .def(
          "to_json", [](const loop::ReportInput& r, int indent) { return loop::report_json(r, indent); },
          py::arg("indent") = -1,
          "The report as JSON text (schema vireskill.report/1, docs/report.md): compact like every to_json(),\n"
          "or indented by `indent` spaces (report.json on disk uses 1).")
      .def("to_html", &loop::report_html,
           "The report as one self-contained HTML page (table, learning curves, failure gallery; docs/report.md).");

  m.def(
      "_train",
      [](const std::vector<Task>& tasks, py::object make_environment, std::vector<std::string> strategies,
         const std::string& out, int rounds, int iterations, int trials, int jobs, std::uint64_t seed, bool fresh,
         bool wait, std::shared_ptr<LanguageModel> model, std::optional<ModelConfig> models,
         const lmp::VoxelExecutorConfig& executor, std::optional<py::function> on_iteration,
         std::optional<py::function> on_snapshot, const std::string& title, const Cancel* cancel,
         const std::string& offline_reflector, const std::string& store, int train_until, bool evaluate,
         py::object planner, py::object reflector, py::object make_store) {
        loop::StudyOptions so;
        so.offline_reflector = offline_reflector;
        so.store = store;
        // A host's own parts: owned through their Python objects, so a
        // subclass's overrides live as long as the run uses them.
        if (!planner.is_none()) so.planner = python_owned<Planner>(planner);
        if (!reflector.is_none()) so.reflector = python_owned<Reflector>(reflector);
        if (!make_store.is_none()) {
          auto factory = held_under_gil(py::function(make_store));
          so.make_store = [factory](const std::string& strategy) -> Result<std::shared_ptr<SkillStore>> {
            return from_python<std::shared_ptr<SkillStore>>("train(store=...)", [&] {
              py::object made = (*factory)(strategy);
              if (!py::isinstance<SkillStore>(made))
                throw py::type_error("returned " + std::string(Py_TYPE(made.ptr())->tp_name) + " for strategy '" +
                                     strategy + "', expected a vireskill.SkillStore");
              return python_owned<SkillStore>(made);
            });
          };
        }
        so.train_until = train_until;
        so.evaluate = evaluate;
        so.strategies = std::move(strategies);
        so.out = out;
        so.rounds = rounds;
        so.iterations = iterations;
        so.trials = trials;
        so.jobs = jobs;
        so.seed = seed;
        so.fresh = fresh;
        so.wait = wait;
        so.wait_hint = "wait=True";
        so.title = title;
        so.model = std::move(model);
        so.models = std::move(models);
        so.executor = executor;
        so.notes = "World: a Python host.";
        so.on_iteration = callback<const std::string&, const loop::IterationRecord&>(on_iteration, "on_iteration");
        so.on_snapshot = callback<const std::string&, const TaskId&, int, int, int>(on_snapshot, "on_snapshot");
        auto factory = environment_factory(std::move(make_environment));
        return unwrap(interruptible(cancel, [&](std::stop_token stop) {
          so.control.stop = stop;
          return loop::run_study(tasks, factory, so);
        }));
      },
      // Keywords only: train() in vireskill/__init__.py names each one.
      py::arg("tasks"), py::arg("make_environment"), py::kw_only(), py::arg("strategies"), py::arg("out"),
      py::arg("rounds"), py::arg("iterations"), py::arg("trials"), py::arg("jobs"), py::arg("seed"), py::arg("fresh"),
      py::arg("wait"), py::arg("model"), py::arg("models"), py::arg("executor"), py::arg("on_iteration"),
      py::arg("on_snapshot"), py::arg("title"), py::arg("cancel"), py::arg("offline_reflector") = "perception",
      py::arg("store") = "",
      py::arg("train_until") = 0, py::arg("evaluate") = true, py::arg("planner") = py::none(),
      py::arg("reflector") = py::none(), py::arg("make_store") = py::none());

  m.def(
      "study_store_for",
      [](const std::string& store, const std::string& out, const std::string& strategy, std::size_t strategies) {
        return unwrap(loop::study_store_for(store, out, strategy, strategies));
      },
      py::arg("store"), py::arg("out"), py::arg("strategy"), py::arg("strategies"),
      "The store locator of one strategy of a study (a postgresql:// URL without schema=: the strategy's schema).");

  m.def(
      "_evaluate",
      [](const std::vector<Task>& tasks, py::object make_environment, const std::string& store_path, int snapshots,
         int trials, int jobs, std::uint64_t seed, const std::string& journal, const lmp::VoxelExecutorConfig& executor,
         const Cancel* cancel) {
        auto store = unwrap(open_skill_memory(store_path, {.create_if_missing = false}));
        auto planner = unwrap(planning::OfflinePlanner::create());
        auto exec = unwrap(lmp::VoxelExecutor::create(executor));
        loop::EvaluatorOptions eo;
        eo.snapshots = snapshots;
        eo.trials = trials;
        eo.jobs = jobs;
        eo.seed = seed;
        eo.journal = journal;
        loop::LoopComponents parts{planner.get(), exec.get(), store.get(), environment_factory(std::move(make_environment))};
        auto result = unwrap(interruptible(cancel, [&](std::stop_token stop) {
          eo.control.stop = stop;
          return loop::Evaluator(parts, eo).run(tasks);
        }));
        if (!result.complete) raise(Error{ErrorCode::cancelled, "the evaluation was stopped (rerun with its journal to resume)"});
        return result;
      },
      py::arg("tasks"), py::arg("make_environment"), py::kw_only(), py::arg("store"), py::arg("snapshots"),
      py::arg("trials"), py::arg("jobs"), py::arg("seed"), py::arg("journal"), py::arg("executor"), py::arg("cancel"));
}

}  // namespace vireskill::python
