// plan_and_repair: one task of the built-in MuJoCo suite, planned with the
// OfflinePlanner, executed by the VoxelExecutor, diagnosed by the
// StateReflector and repaired until it succeeds (or the attempts run out).
// Prints every plan, each step's outcome, and each diagnosis.
//
//   vireskill_plan_and_repair TASK_ID [SEED] [ATTEMPTS]
//
// Environment switches for digging into a failure: PROBE_DETECT=1 prints the
// perceived and true boxes of every object, PROBE_CODE=1 every generated
// program, PROBE_TIMINGS=1 the rollout's phase timings (docs/benchmarks.md).

#include <cstdio>
#include <cstdlib>
#include <string>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"

using namespace vireskill;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s TASK_ID [SEED] [ATTEMPTS]\n", argv[0]);
    return 2;
  }
  const std::string id = argv[1];
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  const int attempts = argc > 3 ? std::atoi(argv[3]) : 5;
  auto suite = sim::load_builtin_suite();
  if (!suite) return std::fprintf(stderr, "%s\n", suite.error().describe().c_str()), 1;
  const sim::TaskDefinition* def = nullptr;
  for (const auto& d : *suite)
    if (d.task.id == id) def = &d;
  if (!def) return std::fprintf(stderr, "unknown task '%s'\n", id.c_str()), 2;

  sim::MujocoEnvironmentOptions eo;
  eo.frame_rate_hz = 2;
  auto env = sim::MujocoEnvironment::create(eo);
  if (!env) return std::fprintf(stderr, "%s\n", env.error().describe().c_str()), 1;
  auto info = (*env)->reset(*def, seed);
  if (!info) return std::fprintf(stderr, "%s\n", info.error().describe().c_str()), 1;

  if (std::getenv("PROBE_DETECT")) {
    const auto st = (*env)->state();
    for (const auto& name : info->object_names) {
      auto d = (*env)->detect(name);
      const auto* o = st ? st->find(name) : nullptr;
      if (d && o)
        std::printf("  %-14s seen x %.3f..%.3f z %.3f..%.3f | true x %.3f..%.3f z %.3f..%.3f\n", name.c_str(),
                    d->aabb.min.x(), d->aabb.max.x(), d->aabb.min.z(), d->aabb.max.z(), o->aabb.min.x(), o->aabb.max.x(),
                    o->aabb.min.z(), o->aabb.max.z());
    }
  }
  auto planner = planning::OfflinePlanner::create();
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  if (!planner || !executor) return 1;
  auto reflector = std::move(reflect::StateReflector::create()).value();  // default options are valid

  PlanContext ctx;
  ctx.object_names = info->object_names;
  ctx.seed = seed;
  std::printf("task %s: \"%s\" (seed %llu)\n", id.c_str(), def->task.description.c_str(),
              static_cast<unsigned long long>(seed));
  auto planned = (*planner)->plan(def->task, ctx);
  if (!planned) return std::fprintf(stderr, "plan: %s\n", planned.error().describe().c_str()), 1;
  Skill skill;
  skill.task_id = id;
  skill.task_description = def->task.description;
  skill.plan = planned->plan;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    std::printf("\nattempt %d:\n", attempt + 1);
    ExecOptions opts;
    opts.seed = seed;
    opts.code_generator = planner->get();
    auto rollout = (*executor)->run(skill, def->task, **env, opts);
    if (!rollout) return std::fprintf(stderr, "run: %s\n", rollout.error().describe().c_str()), 1;
    for (const auto& st : rollout->steps) {
      std::string held = "-";
      if (st.end_state && st.end_state->held) held = *st.end_state->held;
      const auto& ee = st.end_state ? st.end_state->end_effector.pose.position : Eigen::Vector3d::Zero().eval();
      std::printf("  %2d %-72s ee (%.3f %.3f %.3f) held %-12s %s\n", st.step_index + 1, st.instruction.c_str(), ee.x(),
                  ee.y(), ee.z(), held.c_str(), st.error ? st.error->describe().c_str() : "");
    }
    if (std::getenv("PROBE_CODE"))
      for (const auto& [k, code] : rollout->generated_code)
        std::printf("--- %s '%s'\n%s", std::string(to_string(k.kind)).c_str(), k.query.c_str(), code.c_str());
    if (std::getenv("PROBE_TIMINGS")) {
      std::printf("  timings:");
      for (const auto& [phase, sec] : rollout->timings) std::printf(" %s %.3f s", phase.c_str(), sec);
      std::printf("\n");
    }
    if (rollout->success) {
      std::printf("  SUCCESS (%.1f s)\n", rollout->timings["total"]);
      return 0;
    }
    if (const auto& last = rollout->steps.back().end_state)
      for (const auto& o : last->objects)
        std::printf("    %-14s centre (%.3f %.3f %.3f) bottom %.3f\n", o.name.c_str(), o.aabb.center().x(),
                    o.aabb.center().y(), o.aabb.center().z(), o.aabb.min.z());
    auto d = reflector->diagnose(def->task, skill, *rollout);
    if (!d) return std::fprintf(stderr, "reflect: %s\n", d.error().describe().c_str()), 1;
    std::printf("  diagnosis: %s/%s at step %d: %s\n", std::string(to_string(d->diagnosis.kind)).c_str(),
                std::string(to_string(d->diagnosis.cause)).c_str(), d->diagnosis.step_index + 1,
                d->diagnosis.explanation.c_str());
    ctx.attempt = attempt + 1;
    auto repaired = (*planner)->replan(def->task, skill.plan, d->diagnosis, ctx);
    if (!repaired) return std::fprintf(stderr, "replan: %s\n", repaired.error().describe().c_str()), 1;
    skill.plan = repaired->plan;
    skill.code.clear();
  }
  std::printf("  FAILED after %d attempts\n", attempts);
  return 3;
}
