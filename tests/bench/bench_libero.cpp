// LIBERO's task files in the MuJoCo world: import, scene build and a scripted
// pick-and-place rollout (issue #20: import + build <= 200 ms per task, a
// pick-and-place rollout <= 2 s wall).
//   scripts/bench libero
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>
#include <regex>
#include <set>

#include "../sim/libero_solver.hpp"
#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

const std::filesystem::path kLibero = std::filesystem::path(VIRESKILL_BENCH_LIBERO_DIR);
const std::filesystem::path kPickPlace = kLibero / "libero_object" / "pick_up_the_alphabet_soup_and_place_it_in_the_basket.bddl";
const std::filesystem::path kKitchen = kLibero / "libero_goal" / "open_the_top_drawer_and_put_the_bowl_inside.bddl";

/// robot: "auto" (LIBERO's tasks on the Panda), "floating" or "panda"; image: square frames.
std::unique_ptr<MujocoEnvironment> world(bool rendering, const char* robot = "auto", int image = 128) {
  MujocoEnvironmentOptions o;
  o.rendering = rendering;
  o.robot = robot;
  o.image_width = o.image_height = image;
  o.frame_rate_hz = rendering ? 2.0 : 0.0;
  auto env = MujocoEnvironment::create(o);
  return env ? std::move(env).value() : nullptr;
}

void BM_LiberoImport(benchmark::State& state) {
  const auto& file = state.range(0) == 0 ? kPickPlace : kKitchen;
  for (auto _ : state) {
    auto def = import_bddl_file(file);
    if (!def) return state.SkipWithError(def.error().describe().c_str());
    benchmark::DoNotOptimize(def->source_json.data());
  }
}
BENCHMARK(BM_LiberoImport)->ArgName("kitchen")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Import and build: what `reset()` of a LIBERO task costs from its file.
void BM_LiberoImportAndBuild(benchmark::State& state) {
  const auto& file = state.range(0) == 0 ? kPickPlace : kKitchen;
  auto env = world(state.range(1) != 0);
  if (!env) return state.SkipWithError("environment");
  std::uint64_t seed = 0;
  for (auto _ : state) {
    auto def = import_bddl_file(file);
    if (!def) return state.SkipWithError(def.error().describe().c_str());
    if (!env->reset(*def, seed++)) return state.SkipWithError("reset");
  }
}
BENCHMARK(BM_LiberoImportAndBuild)->ArgNames({"kitchen", "render"})->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

/// The scripted solution of a LIBERO-Object task, frames and perception recorded as in a run:
/// on the floating gripper or the Panda, at 128 px or LIBERO's 256.
void BM_LiberoPickPlaceRollout(benchmark::State& state) {
  auto env = world(state.range(0) != 0, state.range(1) != 0 ? "panda" : "floating", static_cast<int>(state.range(2)));
  if (!env) return state.SkipWithError("environment");
  auto def = import_bddl_file(kPickPlace);
  if (!def) return state.SkipWithError(def.error().describe().c_str());
  std::uint64_t seed = 0, solved = 0, runs = 0;
  double sim_seconds = 0;
  for (auto _ : state) {
    if (!env->reset(*def, seed++)) return state.SkipWithError("reset");
    scripted::LiberoSolver solver(*env);
    solver.solve();
    solved += env->success() ? 1 : 0;
    ++runs;
    sim_seconds += env->sim_time();
  }
  state.counters["success"] = static_cast<double>(solved) / static_cast<double>(std::max<std::uint64_t>(runs, 1));
  state.counters["sim_s"] = sim_seconds / static_cast<double>(std::max<std::uint64_t>(runs, 1));
}
BENCHMARK(BM_LiberoPickPlaceRollout)
    ->ArgNames({"render", "panda", "px"})
    ->Args({0, 0, 128})
    ->Args({1, 0, 128})
    ->Args({0, 1, 128})
    ->Args({1, 1, 128})
    ->Args({1, 1, 256})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

/// A joint-space plan for the Panda in a real LIBERO kitchen (issue 35: <= 50 ms
/// median): the collision world from the scene as the executor builds it
/// (detected boxes and the voxelised scene points), the arm from above its home
/// pose to a pose 12 cm above the wooden cabinet's top, past the wine rack.
void BM_LiberoKitchenArmPlan(benchmark::State& state) {
  auto env = world(true, "panda");
  if (!env) return state.SkipWithError("environment");
  auto def = import_bddl_file(kKitchen);
  if (!def) return state.SkipWithError(def.error().describe().c_str());
  if (!env->reset(*def, 0)) return state.SkipWithError("reset");
  CollisionWorldOptions copts = sim::executor_config("panda").collision;
  copts.table_height = 0.0;
  auto scene = CollisionWorld::from_environment(*env, copts);
  if (!scene) return state.SkipWithError(scene.error().describe().c_str());
  const auto arm = env->arm();
  const auto cabinet = env->detect("wooden cabinet");
  if (!arm || !cabinet) return state.SkipWithError("no arm or no cabinet");
  ArmPlannerOptions o;
  o.mount = arm->base;
  // From 15 cm above the home pose: at home the hand is a few centimetres
  // from the wine bottle, within the plan checks' safety margin.
  auto lifted = ArmPlanner::create(*arm->model, *scene, o);
  if (!lifted) return state.SkipWithError(lifted.error().describe().c_str());
  Pose above = lifted->tool_pose(arm->joints);
  above.position.z() += 0.15;
  const auto start = lifted->configuration_for(above, arm->joints);
  if (!start) return state.SkipWithError(start.error().describe().c_str());
  Pose goal;
  goal.position = cabinet->aabb.center();
  goal.position.z() = cabinet->aabb.max.z() + 0.12;
  std::uint64_t seed = 0, solved = 0, runs = 0;
  for (auto _ : state) {
    o.seed = ++seed;
    auto planner = ArmPlanner::create(*arm->model, *scene, o);
    if (!planner) return state.SkipWithError(planner.error().describe().c_str());
    auto path = planner->plan_to_pose(*start, goal);
    if (!path) return state.SkipWithError(path.error().describe().c_str());  // a plan that fails measures nothing
    solved += 1;
    ++runs;
    benchmark::DoNotOptimize(path);
  }
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(std::max<std::uint64_t>(runs, 1));
}
BENCHMARK(BM_LiberoKitchenArmPlan)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);

/// The offline planner on LIBERO's 40 tasks (issue 36: a plan and its
/// programs <= 5 ms per task): per iteration, for every task, the plan, every
/// line's composer program and every low-level program those name. Object
/// names come from one scene build per task, outside the timing.
void BM_LiberoOfflinePlanAndPrograms(benchmark::State& state) {
  auto env = world(false);
  if (!env) return state.SkipWithError("environment");
  std::vector<std::pair<Task, std::vector<std::string>>> tasks;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(kLibero)) {
    if (entry.path().extension() != ".bddl") continue;
    auto def = import_bddl_file(entry.path());
    if (!def) return state.SkipWithError(def.error().describe().c_str());
    auto info = env->reset(*def, 0);
    if (!info) return state.SkipWithError(info.error().describe().c_str());
    tasks.emplace_back(def->task, info->object_names);
  }
  auto planner = planning::OfflinePlanner::create();
  if (!planner) return state.SkipWithError("planner");
  static const std::regex call("(parse_query_obj|get_affordance_map|get_velocity_map|get_gripper_map|get_rotation_map)\\('([^']*)'\\)");
  const std::map<std::string, LmpKind> kinds = {{"parse_query_obj", LmpKind::parse_query_obj},
                                                {"get_affordance_map", LmpKind::affordance},
                                                {"get_velocity_map", LmpKind::velocity},
                                                {"get_gripper_map", LmpKind::gripper},
                                                {"get_rotation_map", LmpKind::rotation}};
  std::size_t programs = 0, planned = 0;
  for (auto _ : state) {
    for (const auto& [task, names] : tasks) {
      PlanContext ctx;
      ctx.object_names = names;
      auto plan = (*planner)->plan(task, ctx);
      if (!plan) continue;  // an instruction the planner cannot read costs what it costs
      ++planned;
      std::vector<std::pair<LmpKind, std::string>> todo;
      for (const auto& step : plan->plan.steps) todo.emplace_back(LmpKind::composer, step.instruction);
      std::set<std::pair<LmpKind, std::string>> seen;
      while (!todo.empty()) {
        auto item = todo.back();
        todo.pop_back();
        if (!seen.insert(item).second) continue;
        auto code = (*planner)->generate_lmp(item.first, item.second, LmpContext{});
        if (!code) continue;
        ++programs;
        for (std::sregex_iterator it(code->code.begin(), code->code.end(), call), end; it != end; ++it)
          todo.emplace_back(kinds.at((*it)[1]), (*it)[2]);
      }
    }
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["tasks"] = static_cast<double>(tasks.size());
  state.counters["planned"] = static_cast<double>(planned) / runs;
  state.counters["programs"] = static_cast<double>(programs) / runs;
  state.counters["tasks_per_s"] = benchmark::Counter(static_cast<double>(tasks.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LiberoOfflinePlanAndPrograms)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
