// The OfflinePlanner and StateReflector on the MuJoCo world: plans execute,
// first attempts fail for physical reasons, and diagnosis-driven repair
// recovers most of them.

#include <cstdio>
#include <cstdlib>

#include "sim_fixtures.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/state_reflector.hpp"

using namespace vireskill;
using namespace vireskill::sim;
using namespace vireskill::sim::testing;

namespace {

// Sanitizer builds run physics and rendering ~10x slower: fewer seeds there.
#if defined(__SANITIZE_ADDRESS__)
constexpr std::uint64_t kSeeds = 1;
#else
constexpr std::uint64_t kSeeds = 3;
#endif

// What docs/planning.md reports ("Measured on the MuJoCo world"), measured
// with this test, minus a stated margin: the runs are deterministic on one
// machine, and the margin allows for another CPU's floating-point paths
// (one task either way). A change that makes the planner worse fails here.
// On the Panda, the built-in suite's default robot since session 17; the
// floating gripper's figures then were 13 / 12 / 3 of 3.
// Seed 1's first attempts went 14 -> 12 in session 18: the approach over the
// grasp point left the bowl left of the plate resting on the plate's rim, and
// object permanence in detect() changed the yellow bottle's grasp (it fell on
// the way); over seeds 0-2 the built-in suite's first plans went 37 -> 35 of
// 54 while LIBERO's went 73 -> 79 of 120 (docs/benchmarks.md).
constexpr int kMeasuredFirstAttemptSuccesses = 12;  // of 18, seed 1 (floating: 11 before placements kept over the target)
constexpr int kMeasuredEpisodeFirstSuccesses = 11;  // of 15 episodes (5 tasks x 3 seeds); floating: 11 before pushes came
                                                    // down where there is room, 9 before placements kept over the
                                                    // target, 6 before grasps from perception
constexpr int kMeasuredRecovered = 4;               // of the 4 first-attempt failures (floating: 3 of 4, 5 of 6, 8 of 9 before)
constexpr int kMargin = 1;

struct Episode {
  bool first_success = false;
  bool success = false;
  int attempts = 0;
  std::vector<std::string> causes;
  std::vector<ErrorCode> errors;  // terminal errors of every attempt
};

Episode run_episode(MujocoEnvironment& env, const TaskDefinition& def, std::uint64_t seed, int max_attempts) {
  auto planner = planning::OfflinePlanner::create();
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  REQUIRE(planner.ok());
  REQUIRE(executor.ok());
  auto reflector_made = reflect::StateReflector::create();
  REQUIRE(reflector_made.ok());
  auto& reflector = **reflector_made;
  auto info = env.reset(def, seed);
  REQUIRE(info.ok());
  PlanContext ctx;
  ctx.object_names = info->object_names;
  ctx.seed = seed;
  auto planned = (*planner)->plan(def.task, ctx);
  INFO(def.task.id << ": " << (planned ? "" : planned.error().describe()));
  REQUIRE(planned.ok());
  Skill skill = testing::skill_of(def, planned->plan);
  Episode ep;
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    ExecOptions opts;
    opts.seed = seed;
    opts.code_generator = planner->get();
    auto rollout = (*executor)->run(skill, def.task, env, opts);
    REQUIRE(rollout.ok());
    ++ep.attempts;
    if (const Error* e = rollout->terminal_error()) ep.errors.push_back(e->code);
    if (rollout->success) {
      ep.success = true;
      ep.first_success = attempt == 0;
      break;
    }
    auto d = reflector.diagnose(def.task, skill, *rollout);
    REQUIRE(d.ok());
    ep.causes.emplace_back(to_string(d->diagnosis.cause));
    ctx.attempt = attempt + 1;
    auto repaired = (*planner)->replan(def.task, skill.plan, d->diagnosis, ctx);
    REQUIRE(repaired.ok());
    skill.plan = repaired->plan;
  }
  return ep;
}

}  // namespace

TEST_CASE("offline planner: every built-in task gets a plan that executes", "[sim][planner]") {
  auto env = make_env(true, 0.0, 128);
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  int successes = 0;
  for (const auto& def : *suite) {
    const Episode ep = run_episode(*env, def, 1, 1);
    INFO(def.task.id);
    // Executes: no generated-code failure; physical failures are allowed.
    for (ErrorCode e : ep.errors) {
      CHECK(e != ErrorCode::code_error);
      CHECK(e != ErrorCode::cache_miss);
      CHECK(e != ErrorCode::unsupported_instruction);
    }
    successes += ep.success;
    if (!ep.success) std::printf("  first attempt failed: %s\n", def.task.id.c_str());
  }
  std::printf("offline planner, first attempts, seed 1: %d/%zu tasks succeed\n", successes, suite->size());
  CHECK(successes >= kMeasuredFirstAttemptSuccesses - kMargin);
}

TEST_CASE("offline planner: first attempts fail for physical reasons and repairs recover most", "[sim][planner]") {
  auto env = make_env(true, 0.0, 128);
  const std::vector<std::string> ids = {"long/both_cups_on_tray", "goal/cup_in_bowl", "object/yellow_bottle_in_basket",
                                        "rlbench/rubbish_in_bin", "goal/push_plate_to_front"};
  int episodes = 0, first = 0, failed_first = 0, recovered = 0;
  std::map<std::string, int> causes;
  for (const auto& id : ids) {
    const TaskDefinition def = builtin(id);
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      const Episode ep = run_episode(*env, def, seed, 5);  // the first plan and at most four replans
      ++episodes;
      first += ep.first_success;
      if (!ep.first_success) {
        ++failed_first;
        recovered += ep.success;
      }
      for (const auto& c : ep.causes) ++causes[c];
    }
  }
  std::printf("offline planner: %d episodes, first-attempt success %d, recovered %d of %d within 4 replans\n", episodes,
              first, recovered, failed_first);
  for (const auto& [c, n] : causes) std::printf("  cause %-18s %d\n", c.c_str(), n);
  CHECK(first < episodes);  // failures are real
  CHECK(causes.count("unknown") == 0);  // the reflector names a cause for each
  if (kSeeds == 3) {
    CHECK(std::abs(first - kMeasuredEpisodeFirstSuccesses) <= kMargin);
    CHECK(recovered >= kMeasuredRecovered - kMargin);
  } else {  // the sanitizer build's single seed: the same properties, scaled
    CHECK(failed_first >= 1);
    CHECK(2 * recovered >= failed_first);
  }
}

TEST_CASE("a rollout without recorded frames is the same rollout", "[sim][planner]") {
  // Evaluation turns frames off (ExecOptions::record_frames): it must change
  // nothing but the frames, and recording must come back on afterwards.
  auto env = make_env(true, 2.0, 64);
  const TaskDefinition def = builtin("object/red_block_in_basket");
  auto planner = planning::OfflinePlanner::create();
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  REQUIRE(planner.ok());
  REQUIRE(executor.ok());
  auto info = env->reset(def, 3);
  REQUIRE(info.ok());
  PlanContext ctx;
  ctx.object_names = info->object_names;
  ctx.seed = 3;
  auto planned = (*planner)->plan(def.task, ctx);
  REQUIRE(planned.ok());
  Skill skill;
  skill.task_id = def.task.id;
  skill.plan = planned->plan;
  ExecOptions opts;
  opts.seed = 3;
  opts.code_generator = planner->get();
  auto with = (*executor)->run(skill, def.task, *env, opts);
  REQUIRE(with.ok());
  for (const auto& [key, code] : with->generated_code) skill.code[key] = code;
  opts.code_generator = nullptr;  // replay, as evaluation does
  opts.record_frames = false;
  auto without = (*executor)->run(skill, def.task, *env, opts);
  REQUIRE(without.ok());
  CHECK_FALSE(with->frames.empty());
  CHECK(without->frames.empty());
  CHECK(env->frame_count() == 0);
  CHECK(without->success == with->success);
  REQUIRE(without->trajectory.size() == with->trajectory.size());
  for (std::size_t i = 0; i < with->trajectory.size(); ++i)
    CHECK(without->trajectory.waypoints[i].pose.position == with->trajectory.waypoints[i].pose.position);
  opts.record_frames = true;
  auto again = (*executor)->run(skill, def.task, *env, opts);
  REQUIRE(again.ok());
  CHECK(again->frames.size() == with->frames.size());
}
