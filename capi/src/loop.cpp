// Planners, the executor and the lifelong loop (vsk_train).
#include <mutex>

#include "capi/src/json_forms.hpp"
#include "core/json_internal.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/study.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/planning/offline_planner.hpp"

struct vsk_executor {
  std::unique_ptr<vireskill::lmp::VoxelExecutor> executor;
};

using namespace vireskill;
using namespace vireskill::capi;

namespace {

/// "arm": "panda" or {"urdf": path, "base_link": name, "tip_link": name}; throws ReadError.
std::shared_ptr<const RobotModel> arm_from(const json& v, const std::string& p) {
  if (v.is_string()) {
    if (v != "panda") jd::fail(p, "expected \"panda\" or {\"urdf\", \"base_link\", \"tip_link\"}");
    return std::make_shared<const RobotModel>(RobotModel::panda());
  }
  jd::object(v, p);
  std::string urdf, base, tip;
  read_members(v, p, "urdf, base_link, tip_link", [&](const std::string& key, const json& x, const std::string& q) {
    if (key == "urdf") urdf = jd::str(x, q);
    else if (key == "base_link") base = jd::str(x, q);
    else if (key == "tip_link") tip = jd::str(x, q);
    else return false;
    return true;
  });
  if (urdf.empty() || base.empty() || tip.empty()) jd::fail(p, "needs \"urdf\", \"base_link\" and \"tip_link\"");
  auto model = RobotModel::from_urdf_file(urdf, base, tip);
  if (!model) throw jd::ReadError(p + ": " + model.error().message);
  return std::make_shared<const RobotModel>(std::move(*model));
}

/// The robot a "mujoco..." preset plans for: "mujoco" the world's default
/// (the Panda), "mujoco-panda", "mujoco-floating"; nullptr for other names.
const char* mujoco_preset_robot(std::string_view name) {
  if (name == "mujoco") return "auto";
  if (name == "mujoco-panda") return "panda";
  if (name == "mujoco-floating") return "floating";
  return nullptr;
}

/// {"preset": "default"|"mujoco"|"mujoco-panda"|"mujoco-floating", "table_height": z, "map_size": n,
///  "remember_hidden_parts": bool, "arm": ...}:
/// the executor settings a host's world needs, starting from `c` (or the preset).
Result<lmp::VoxelExecutorConfig> executor_config(const jd::json* j, const std::string& path,
                                                 lmp::VoxelExecutorConfig c = {}) {
  if (!j) return c;
  if (j->is_object())
    if (auto preset = j->find("preset"); preset != j->end() && preset->is_string()) {
      if (const char* robot = mujoco_preset_robot(preset->get<std::string>()); robot && !mujoco_executor_preset(c, robot))
        return make_error(ErrorCode::unsupported, path + ".preset: this library was built without MuJoCo");
      if (*preset == "default") c = {};
    }
  return jd::read([&]() -> Result<lmp::VoxelExecutorConfig> {
    read_members(*j, path, "preset, table_height, map_size, remember_hidden_parts, arm", [&](const std::string& key, const json& v, const std::string& p) {
      if (key == "preset") {
        const std::string name = jd::str(v, p);
        if (name != "default" && !mujoco_preset_robot(name))
          jd::fail(p, "expected \"default\", \"mujoco\", \"mujoco-panda\" or \"mujoco-floating\"");
      } else if (key == "table_height") c.api.table_height = jd::num_in(v, p, -10.0, 10.0, "metres");
      else if (key == "map_size") c.api.map_size = static_cast<int>(jd::num_in(v, p, 8, 400));
      else if (key == "remember_hidden_parts") c.api.remember_hidden_parts = jd::boolean(v, p);
      else if (key == "arm") c.arm = v.is_null() ? nullptr : arm_from(v, p);
      else return false;
      return true;
    });
    return c;
  });
}

/// The executor settings a run starts from: the MuJoCo world's when the
/// factory is ours (a host using it need not know its table and gripper).
lmp::VoxelExecutorConfig base_executor_config(vsk_environment_factory make, void* user_data) {
  lmp::VoxelExecutorConfig base;
  // The world's own robot option: the executor plans for what carries its gripper.
  if (make == &vsk_mujoco_environment_factory)
    mujoco_executor_preset(base, mujoco_robot_option(static_cast<const char*>(user_data)));
  return base;
}

/// A run config's "executor" object over `base`; throws ReadError (inside jd::read).
lmp::VoxelExecutorConfig read_executor_config(const jd::json& v, const std::string& path,
                                              const lmp::VoxelExecutorConfig& base) {
  auto c = executor_config(&v, path, base);
  if (!c) throw jd::ReadError(c.error().message);
  return *c;
}

std::vector<Task> tasks_from(const jd::json& v, const std::string& path) {
  std::vector<Task> tasks;
  const jd::json& ts = jd::array(v, path);
  for (std::size_t i = 0; i < ts.size(); ++i) {
    auto t = jd::task_from_value(ts[i]);
    if (!t) jd::fail(jd::element_path(path, i), t.error().message);
    tasks.push_back(std::move(*t));
  }
  return tasks;
}

/// The host's run options, grown to the current struct (0.1.0 had no `model`).
int run_options_of(vsk_run_options& into, const vsk_run_options* host) {
  if (int rc = read_grown(into, host, "options", offsetof(vsk_run_options, model))) return rc;
  if (!into.make_environment) return set_error(ErrorCode::invalid_argument, "options->make_environment is NULL");
  return VSK_OK;
}

/// Host progress callbacks, serialised: the loop's workers report from their threads.
class Progress {
 public:
  explicit Progress(const vsk_run_options& o) : o_(o) {}
  void operator()(const jd::json& event) {
    if (!o_.progress) return;
    const std::string text = dump(event);
    std::lock_guard lock(mutex_);
    o_.progress(o_.progress_user_data, text.c_str());
  }

 private:
  const vsk_run_options& o_;
  std::mutex mutex_;
};

/// One host environment per worker; the handle's vtable owns its world.
loop::EnvironmentFactory factory_of(const vsk_run_options& options) {
  return [make = options.make_environment, data = options.environment_user_data]() -> Result<std::unique_ptr<Environment>> {
    vsk_environment* made = nullptr;
    if (int rc = make(data, &made)) {
      std::unique_ptr<vsk_environment> partial(made);
      return make_error(ErrorCode::user, "the host's environment factory failed with code " + std::to_string(rc));
    }
    if (!made || !made->env) return make_error(ErrorCode::user, "the host's environment factory returned no environment");
    std::unique_ptr<Environment> env = std::move(made->env);
    vsk_environment_destroy(made);
    return env;
  };
}

}  // namespace

namespace {
Result<std::vector<std::string>> object_names_from(const char* object_names_json) {
  auto names = jd::parse(object_names_json);
  if (!names) return std::move(names).error();
  std::vector<std::string> out;
  auto read = jd::read([&]() -> Result<void> {
    const auto& a = jd::array(*names, "$");
    for (std::size_t i = 0; i < a.size(); ++i) out.push_back(jd::str(a[i], jd::element_path("$", i)));
    return ok();
  }, "object names");
  if (!read) return std::move(read).error();
  return out;
}
}  // namespace

extern "C" {

int vsk_planner_create_offline(vsk_planner** out) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    auto p = planning::OfflinePlanner::create();
    if (!p) return set_error(p.error());
    *out = new vsk_planner{std::move(*p)};
    return VSK_OK;
  });
}

void vsk_planner_destroy(vsk_planner* planner) { delete planner; }

int vsk_planner_plan(char** out_plan_json, vsk_planner* planner, const char* task_json, const char* object_names_json,
                     uint64_t seed) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_plan_json);
    *out_plan_json = nullptr;
    VSK_REQUIRE(planner);
    VSK_REQUIRE(task_json);
    VSK_REQUIRE(object_names_json);
    auto task = task_from_json(task_json);
    if (!task) return set_error(task.error());
    auto names = object_names_from(object_names_json);
    if (!names) return set_error(names.error());
    PlanContext ctx;
    ctx.seed = seed;
    ctx.object_names = std::move(*names);
    auto plan = planner->planner->plan(*task, ctx);
    if (!plan) return set_error(plan.error());
    *out_plan_json = duplicate(to_json(plan->plan));
    return VSK_OK;
  });
}

int vsk_planner_replan(char** out_plan_json, vsk_planner* planner, const char* task_json, const char* failed_plan_json,
                       const char* diagnosis_json, const char* object_names_json, uint64_t seed, int32_t attempt) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_plan_json);
    *out_plan_json = nullptr;
    VSK_REQUIRE(planner);
    VSK_REQUIRE(task_json);
    VSK_REQUIRE(failed_plan_json);
    VSK_REQUIRE(diagnosis_json);
    VSK_REQUIRE(object_names_json);
    if (attempt < 1) return set_error(ErrorCode::invalid_argument, "attempt must be >= 1 (the first replan is 1)");
    auto task = task_from_json(task_json);
    if (!task) return set_error(task.error());
    auto failed = plan_from_json(failed_plan_json);
    if (!failed) return set_error(failed.error());
    auto diagnosis = diagnosis_from_json(diagnosis_json);
    if (!diagnosis) return set_error(diagnosis.error());
    auto names = object_names_from(object_names_json);
    if (!names) return set_error(names.error());
    PlanContext ctx;
    ctx.seed = seed;
    ctx.attempt = attempt;
    ctx.object_names = std::move(*names);
    auto plan = planner->planner->replan(*task, *failed, *diagnosis, ctx);
    if (!plan) return set_error(plan.error());
    *out_plan_json = duplicate(to_json(plan->plan));
    return VSK_OK;
  });
}

int vsk_executor_create(vsk_executor** out, const char* config_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    std::optional<jd::json> doc;
    if (config_json) {
      auto j = jd::parse(config_json);
      if (!j) return set_error(j.error());
      doc = std::move(*j);
    }
    auto cfg = executor_config(doc ? &*doc : nullptr, "$");
    if (!cfg) return set_error(cfg.error());
    auto e = lmp::VoxelExecutor::create(*cfg);
    if (!e) return set_error(e.error());
    *out = new vsk_executor{std::move(*e)};
    return VSK_OK;
  });
}

void vsk_executor_destroy(vsk_executor* executor) { delete executor; }

int vsk_executor_run_rollout(vsk_rollout** out, vsk_executor* executor, const char* skill_json, const char* task_json,
                             vsk_environment* environment, uint64_t seed, vsk_planner* code_generator,
                             vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(executor);
    VSK_REQUIRE(skill_json);
    VSK_REQUIRE(task_json);
    VSK_REQUIRE(environment);
    auto skill = skill_from_json(skill_json);
    if (!skill) return set_error(skill.error());
    auto task = task_from_json(task_json);
    if (!task) return set_error(task.error());
    ExecOptions o;
    o.seed = seed;
    o.code_generator = code_generator ? code_generator->planner.get() : nullptr;
    o.control = control_of(cancel);
    auto r = executor->executor->run(*skill, *task, *environment->env, o);
    if (!r) return set_error(r.error());
    *out = new vsk_rollout{std::move(*r)};
    return VSK_OK;
  });
}

int vsk_executor_run(char** out_rollout_json, vsk_executor* executor, const char* skill_json, const char* task_json,
                     vsk_environment* environment, uint64_t seed, vsk_planner* code_generator, vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_rollout_json);
    *out_rollout_json = nullptr;
    vsk_rollout* rollout = nullptr;
    if (int rc = vsk_executor_run_rollout(&rollout, executor, skill_json, task_json, environment, seed, code_generator,
                                          cancel))
      return rc;
    std::unique_ptr<vsk_rollout> owned(rollout);
    *out_rollout_json = duplicate(to_json(owned->rollout));
    return VSK_OK;
  });
}

int vsk_train(char** out_report_json, const char* config_json, const vsk_run_options* host_options) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_report_json);
    *out_report_json = nullptr;
    VSK_REQUIRE(config_json);
    vsk_run_options options;
    if (int rc = run_options_of(options, host_options)) return rc;
    auto doc = jd::parse(config_json);
    if (!doc) return set_error(doc.error());
    loop::StudyOptions so;
    const lmp::VoxelExecutorConfig base = base_executor_config(options.make_environment, options.environment_user_data);
    so.executor = base;
    std::vector<Task> tasks;
    const jd::json& j = *doc;
    auto read = jd::read([&]() -> Result<void> {
      bool strategies = false, have_tasks = false, out = false;
      read_members(j, "$", "strategies, tasks, out, rounds, iterations, trials, jobs, seed, fresh, wait, title, executor, models, reflector",
                   [&](const std::string& key, const json& v, const std::string& p) {
        if (key == "strategies") {
          const json& names = jd::array(v, p);
          so.strategies.clear();
          for (std::size_t i = 0; i < names.size(); ++i) so.strategies.push_back(jd::str(names[i], jd::element_path(p, i)));
          strategies = true;
        } else if (key == "tasks") tasks = tasks_from(v, p), have_tasks = true;
        else if (key == "out") so.out = jd::str(v, p), out = true;
        else if (key == "rounds") so.rounds = static_cast<int>(jd::num_in(v, p, 1, 100));
        else if (key == "iterations") so.iterations = static_cast<int>(jd::num_in(v, p, 1, 100));
        else if (key == "trials") so.trials = static_cast<int>(jd::num_in(v, p, 1, 1000));
        else if (key == "jobs") so.jobs = static_cast<int>(jd::num_in(v, p, 1, 64));
        else if (key == "seed") so.seed = static_cast<std::uint64_t>(jd::num_in(v, p, 0, 9.0e15));
        else if (key == "fresh") so.fresh = jd::boolean(v, p);
        else if (key == "wait") so.wait = jd::boolean(v, p);
        else if (key == "title") so.title = jd::str(v, p);
        else if (key == "reflector") {
          so.offline_reflector = jd::str(v, p);
          if (so.offline_reflector != "perception" && so.offline_reflector != "oracle" && so.offline_reflector != "auto")
            jd::fail(p, "expected \"perception\", \"oracle\" or \"auto\", got '" + printable(so.offline_reflector, 40) + "'");
        } else if (key == "executor") so.executor = read_executor_config(v, p, base);
        else if (key == "models") {
          auto c = model_config_from_json(dump(v));
          if (!c) jd::fail(p, c.error().message);
          so.models = *c;
        } else return false;
        return true;
      });
      if (!strategies) jd::fail("$.strategies", "missing (required)");
      if (!have_tasks) jd::fail("$.tasks", "missing (required)");
      if (!out) jd::fail("$.out", "missing (required)");
      return ok();
    }, "run config");
    if (!read) return set_error(read.error());
    so.control = control_of(options.cancel);
    so.wait_hint = "\"wait\": true in the run config";
    if (options.model) so.model = options.model->model;
    if (options.planner) so.planner = options.planner->planner;
    if (options.reflector) so.reflector = options.reflector->reflector;
    if (options.make_store)
      so.make_store = [make = options.make_store,
                       data = options.store_user_data](const std::string& strategy) -> Result<std::shared_ptr<SkillStore>> {
        vsk_skill_store* made = nullptr;
        const int rc = make(data, strategy.c_str(), &made);
        std::unique_ptr<vsk_skill_store> owned(made);  // the run owns what the factory made, even on failure
        if (rc) return make_error(ErrorCode::user, "the host's store factory failed with code " + std::to_string(rc));
        if (!owned || !owned->store) return make_error(ErrorCode::user, "the host's store factory returned no store");
        return owned->store;
      };
    so.notes = std::string("World: a host environment (C ABI).") +
               (options.model ? " Model: " + options.model->model->name() + " (a host model)."
                              : so.models ? " Model: " + so.models->describe() + "." : "") +
               (options.make_store ? " Skill stores: the host's." : "");
    Progress progress(options);
    so.on_iteration = [&](const std::string& strategy, const loop::IterationRecord& r) {
      progress({{"phase", "train"}, {"strategy", strategy}, {"task", r.task}, {"iteration", r.iteration},
                {"success", r.success}, {"action", std::string(to_string(r.action))}});
    };
    so.on_snapshot = [&](const std::string& strategy, const TaskId& t, int k, int s, int n) {
      progress({{"phase", "eval"}, {"strategy", strategy}, {"task", t}, {"snapshot", k}, {"successes", s}, {"trials", n}});
    };
    auto report = loop::run_study(tasks, factory_of(options), so);
    if (!report) return set_error(report.error());
    *out_report_json = duplicate(loop::report_json(*report));
    return VSK_OK;
  });
}

int vsk_evaluate(char** out_result_json, const char* config_json, const vsk_run_options* host_options) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_result_json);
    *out_result_json = nullptr;
    VSK_REQUIRE(config_json);
    vsk_run_options options;
    if (int rc = run_options_of(options, host_options)) return rc;
    auto doc = jd::parse(config_json);
    if (!doc) return set_error(doc.error());
    std::string store_path;
    std::vector<Task> tasks;
    const lmp::VoxelExecutorConfig base = base_executor_config(options.make_environment, options.environment_user_data);
    lmp::VoxelExecutorConfig executor = base;
    loop::EvaluatorOptions eo;
    eo.snapshots = 0;
    auto read = jd::read([&]() -> Result<void> {
      bool have_tasks = false;
      read_members(*doc, "$", "store, tasks, snapshots, trials, jobs, seed, journal, executor",
                   [&](const std::string& key, const json& v, const std::string& p) {
        if (key == "store") store_path = jd::str(v, p);
        else if (key == "tasks") tasks = tasks_from(v, p), have_tasks = true;
        else if (key == "snapshots") eo.snapshots = static_cast<int>(jd::num_in(v, p, 1, 10000));
        else if (key == "trials") eo.trials = static_cast<int>(jd::num_in(v, p, 1, 1000));
        else if (key == "jobs") eo.jobs = static_cast<int>(jd::num_in(v, p, 1, 64));
        else if (key == "seed") eo.seed = static_cast<std::uint64_t>(jd::num_in(v, p, 0, 9.0e15));
        else if (key == "journal") eo.journal = jd::str(v, p);
        else if (key == "executor") executor = read_executor_config(v, p, base);
        else return false;
        return true;
      });
      if (store_path.empty()) jd::fail("$.store", "missing (required: the skill store's path)");
      if (!have_tasks) jd::fail("$.tasks", "missing (required)");
      return ok();
    }, "evaluation config");
    if (!read) return set_error(read.error());

    auto store = open_skill_memory(store_path, {.create_if_missing = false});
    if (!store) return set_error(store.error());
    if (eo.snapshots == 0) {  // default: every iteration the store has seen
      for (const auto& t : tasks) {
        auto h = (*store)->history(t.id);
        if (!h) return set_error(h.error());
        for (const auto& v : *h)
          for (int k : v.iterations) eo.snapshots = std::max(eo.snapshots, k);
      }
      eo.snapshots = std::max(eo.snapshots, 1);
    }
    auto planner = planning::OfflinePlanner::create();
    if (!planner) return set_error(planner.error());
    auto exec = lmp::VoxelExecutor::create(executor);
    if (!exec) return set_error(exec.error());
    eo.control = control_of(options.cancel);
    Progress progress(options);
    eo.on_snapshot = [&](const TaskId& t, int k, int s, int n) {
      progress({{"phase", "eval"}, {"task", t}, {"snapshot", k}, {"successes", s}, {"trials", n}});
    };
    loop::LoopComponents parts{planner->get(), exec->get(), store->get(), factory_of(options)};
    auto result = loop::Evaluator(parts, eo).run(tasks);
    if (!result) return set_error(result.error());
    json scores = json::array();
    for (const auto& sc : result->scores)
      scores.push_back({{"task", sc.task}, {"snapshot", sc.snapshot}, {"has_skill", sc.has_skill},
                        {"skill_hash", sc.skill_hash}, {"successes", sc.successes}, {"trials", sc.trials},
                        {"reused", sc.reused}, {"model_calls", sc.model_calls}, {"failure_kinds", sc.failure_kinds}});
    if (!result->complete) return set_error(ErrorCode::cancelled, "the evaluation was stopped (rerun with its journal to resume)");
    *out_result_json = duplicate(
        dump({{"complete", result->complete}, {"learning_curve", result->learning_curve()}, {"scores", scores}}));
    return VSK_OK;
  });
}

}  // extern "C"
