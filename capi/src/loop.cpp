// Planners, the executor and the lifelong loop (vsk_train).
#include <mutex>

#include "capi/src/internal.hpp"
#include "core/json_internal.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/study.hpp"
#include "vireskill/planning/offline_planner.hpp"

struct vsk_executor {
  std::unique_ptr<vireskill::lmp::VoxelExecutor> executor;
};

using namespace vireskill;
using namespace vireskill::capi;
namespace jd = vireskill::json_detail;

namespace {

std::string dump(const jd::json& j) { return j.dump(-1, ' ', false, jd::json::error_handler_t::replace); }

/// {"table_height": z, "map_size": n}: the executor settings a host's world needs.
Result<lmp::VoxelExecutorConfig> executor_config(const jd::json* j, const std::string& path) {
  lmp::VoxelExecutorConfig c;
  if (!j) return c;
  return jd::read([&]() -> Result<lmp::VoxelExecutorConfig> {
    jd::object(*j, path);
    for (auto it = j->begin(); it != j->end(); ++it) {
      const std::string p = jd::member_path(path, it.key());
      if (it.key() == "table_height") c.api.table_height = jd::num_in(*it, p, -10.0, 10.0, "metres");
      else if (it.key() == "map_size") c.api.map_size = static_cast<int>(jd::num_in(*it, p, 8, 400));
      else jd::fail(p, "unknown key (table_height, map_size)");
    }
    return c;
  });
}

CallControl control_of(const vsk_cancel* cancel) {
  CallControl c;
  if (cancel) c.stop = cancel->source.get_token();
  return c;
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
    auto names = jd::parse(object_names_json);
    if (!names) return set_error(names.error());
    PlanContext ctx;
    ctx.seed = seed;
    auto read = jd::read([&]() -> Result<void> {
      const auto& a = jd::array(*names, "$");
      for (std::size_t i = 0; i < a.size(); ++i) ctx.object_names.push_back(jd::str(a[i], jd::element_path("$", i)));
      return ok();
    }, "object names");
    if (!read) return set_error(read.error());
    auto plan = planner->planner->plan(*task, ctx);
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

int vsk_executor_run(char** out_rollout_json, vsk_executor* executor, const char* skill_json, const char* task_json,
                     vsk_environment* environment, uint64_t seed, vsk_planner* code_generator, vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_rollout_json);
    *out_rollout_json = nullptr;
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
    *out_rollout_json = duplicate(to_json(*r));
    return VSK_OK;
  });
}

int vsk_train(char** out_report_json, const char* config_json, const vsk_run_options* host_options) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_report_json);
    *out_report_json = nullptr;
    VSK_REQUIRE(config_json);
    // 0.1.0 had no `model`: a host built against that header passes the shorter struct.
    vsk_run_options copy;
    if (int rc = read_grown(copy, host_options, "options", offsetof(vsk_run_options, model))) return rc;
    const vsk_run_options* options = &copy;
    VSK_REQUIRE(options->make_environment);
    auto doc = jd::parse(config_json);
    if (!doc) return set_error(doc.error());
    loop::StudyOptions so;
    std::vector<Task> tasks;
    const jd::json& j = *doc;
    auto read = jd::read([&]() -> Result<void> {
      jd::object(j, "$");
      const jd::json& names = jd::array(jd::field(j, "strategies", "$"), "$.strategies");
      so.strategies.clear();
      for (std::size_t i = 0; i < names.size(); ++i) so.strategies.push_back(jd::str(names[i], jd::element_path("$.strategies", i)));
      const jd::json& ts = jd::array(jd::field(j, "tasks", "$"), "$.tasks");
      for (std::size_t i = 0; i < ts.size(); ++i) {
        auto t = jd::task_from_value(ts[i]);
        if (!t) jd::fail(jd::element_path("$.tasks", i), t.error().message);
        tasks.push_back(std::move(*t));
      }
      so.out = jd::str_field(j, "out", "$");
      auto count = [&](const char* key, int fallback, int lo, int hi) {
        const jd::json* v = jd::optional_field(j, key);
        return v ? static_cast<int>(jd::num_in(*v, jd::member_path("$", key), lo, hi)) : fallback;
      };
      so.rounds = count("rounds", 2, 1, 100);
      so.iterations = count("iterations", 5, 1, 100);
      so.trials = count("trials", 5, 1, 1000);
      so.jobs = count("jobs", 1, 1, 64);
      so.seed = jd::int_or<std::uint64_t>(j, "seed", "$", 0);
      if (const jd::json* f = jd::optional_field(j, "fresh")) so.fresh = jd::boolean(*f, "$.fresh");
      if (const jd::json* w = jd::optional_field(j, "wait")) so.wait = jd::boolean(*w, "$.wait");
      if (const jd::json* t = jd::optional_field(j, "title")) so.title = jd::str(*t, "$.title");
      return ok();
    }, "run config");
    if (!read) return set_error(read.error());
    auto cfg = executor_config(jd::optional_field(j, "executor"), "$.executor");
    if (!cfg) return set_error(cfg.error());
    so.executor = *cfg;
    so.control = control_of(options->cancel);
    if (options->model) so.model = options->model->model;
    so.notes = std::string("World: a host environment (C ABI).") +
               (options->model ? " Model: " + options->model->model->name() + " (a host model)." : "");

    // Host callbacks are serialised: the loop's workers report from their threads.
    std::mutex progress_mutex;
    auto progress = [&](const jd::json& event) {
      if (!options->progress) return;
      const std::string text = dump(event);
      std::lock_guard lock(progress_mutex);
      options->progress(options->progress_user_data, text.c_str());
    };
    so.on_iteration = [&](const std::string& strategy, const loop::IterationRecord& r) {
      progress({{"phase", "train"}, {"strategy", strategy}, {"task", r.task}, {"iteration", r.iteration},
                {"success", r.success}, {"action", std::string(to_string(r.action))}});
    };
    so.on_snapshot = [&](const std::string& strategy, const TaskId& t, int k, int s, int n) {
      progress({{"phase", "eval"}, {"strategy", strategy}, {"task", t}, {"snapshot", k}, {"successes", s}, {"trials", n}});
    };
    // One host environment per worker; the handle's vtable owns its world.
    auto factory = [options]() -> Result<std::unique_ptr<Environment>> {
      vsk_environment* made = nullptr;
      if (int rc = options->make_environment(options->environment_user_data, &made))
        return make_error(ErrorCode::user, "the host's environment factory failed with code " + std::to_string(rc));
      if (!made) return make_error(ErrorCode::user, "the host's environment factory returned no environment");
      std::unique_ptr<Environment> env = std::move(made->env);
      vsk_environment_destroy(made);
      return env;
    };
    auto report = loop::run_study(tasks, factory, so);
    if (!report) return set_error(report.error());
    *out_report_json = duplicate(loop::report_json(*report));
    return VSK_OK;
  });
}

}  // extern "C"
