// The README's C++ example: one built-in task planned offline, executed on
// the MuJoCo world (perception -> value maps -> collision-free motion), and,
// when it succeeds, stored as a skill that replays with no model calls.
//
//   vireskill_cpp_quickstart [SKILLS_DB]     (default: skills.db)
#include <cstdio>

#include <vireskill/sim/executor_config.hpp>
#include <vireskill/sim/mujoco_environment.hpp>
#include <vireskill/sim/task_suite.hpp>
#include <vireskill/vireskill.hpp>

using namespace vireskill;

static int fail(const Error& e) { return std::fprintf(stderr, "%s\n", e.describe().c_str()), 1; }

int main(int argc, char** argv) {
  auto suite = sim::load_builtin_suite();
  if (!suite) return fail(suite.error());
  const sim::TaskDefinition& def = suite->front();
  auto env = sim::MujocoEnvironment::create({});
  if (!env) return fail(env.error());
  auto scene = (*env)->reset(def, /*seed=*/1);
  if (!scene) return fail(scene.error());

  auto planner = planning::OfflinePlanner::create();  // or planning::LlmPlanner over a model endpoint
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  if (!planner) return fail(planner.error());
  if (!executor) return fail(executor.error());
  PlanContext context;
  context.object_names = scene->object_names;
  auto planned = (*planner)->plan(def.task, context);
  if (!planned) return fail(planned.error());

  Skill skill{.task_id = def.task.id, .task_description = def.task.description, .plan = planned->plan};
  ExecOptions run;
  run.code_generator = planner->get();  // writes each line's program on first use
  auto rollout = (*executor)->run(skill, def.task, **env, run);
  if (!rollout) return fail(rollout.error());
  std::printf("%s: %s\n", def.task.description.c_str(), rollout->success ? "succeeded" : "failed");
  if (!rollout->success) return 0;

  skill.code = rollout->generated_code;  // the plan and every program: replayed later with no model calls
  auto store = SqliteSkillStore::open({.path = argc > 1 ? argv[1] : "skills.db"});
  if (!store) return fail(store.error());
  auto stored = (*store)->put(skill, /*iteration=*/1);
  if (!stored) return fail(stored.error());
  std::printf("stored as version %d\n", stored->version);
  return 0;
}
