// Executor timings: one whole execute() (composer + low-level programs, maps,
// avoidance pre-processing, value-map optimisation, motion planning, timing,
// safety envelope, follow) on FakeEnvironment at map size 100. VOXPOSER.md
// gives the original's execute() without model or simulator as ~320-360 ms.

#include <benchmark/benchmark.h>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/testing/fake_environment.hpp"

using namespace vireskill;
using namespace vireskill::lmp;
using vireskill::testing::FakeEnvironment;
using vireskill::testing::FakeObject;
using vireskill::testing::FakeSceneConfig;

namespace {

Aabb block_at(double x, double y) {
  return Aabb{Eigen::Vector3d(x - 0.02, y - 0.02, 0.0), Eigen::Vector3d(x + 0.02, y + 0.02, 0.04)};
}

Skill grasp_skill() {
  Skill s;
  s.task_id = "bench/grasp";
  s.plan.steps = {{"grasp the red block"}};
  s.code[{LmpKind::composer, "grasp the red block"}] =
      "movable = parse_query_obj('gripper')\n"
      "affordance_map = get_affordance_map('a point at the center of the red block')\n"
      "gripper_map = get_gripper_map('open everywhere except 1cm around the red block')\n"
      "execute(movable, affordance_map=affordance_map, gripper_map=gripper_map)\n";
  s.code[{LmpKind::parse_query_obj, "gripper"}] = "gripper = detect('gripper')\nret_val = gripper\n";
  s.code[{LmpKind::parse_query_obj, "red block"}] = "red_block = detect('red block')\nret_val = red_block\n";
  s.code[{LmpKind::affordance, "a point at the center of the red block"}] =
      "affordance_map = get_empty_affordance_map()\nred_block = parse_query_obj('red block')\n"
      "x, y, z = red_block.position\naffordance_map[x, y, z] = 1\nret_val = affordance_map\n";
  s.code[{LmpKind::gripper, "open everywhere except 1cm around the red block"}] =
      "gripper_map = get_empty_gripper_map()\ngripper_map[:, :, :] = 1\nred_block = parse_query_obj('red block')\n"
      "set_voxel_by_radius(gripper_map, red_block.position, radius_cm=1, value=0)\nret_val = gripper_map\n";
  return s;
}

void run_execute(benchmark::State& state, OptimiserMode mode) {
  FakeSceneConfig scene;
  scene.objects = {FakeObject{"red block", block_at(0.1, -0.2), true}, FakeObject{"blue block", block_at(0.1, 0.2), true},
                   FakeObject{"mug", block_at(0.05, -0.05), false}};
  FakeEnvironment env(scene);
  VoxelExecutorConfig cfg;
  cfg.api.table_height = 0.0;
  cfg.optimiser.mode = mode;
  auto exec = VoxelExecutor::create(cfg);
  if (!exec) {
    state.SkipWithError(exec.error().message.c_str());
    return;
  }
  const Skill skill = grasp_skill();
  const Task task{"bench/grasp", "grasp the red block"};
  std::map<std::string, double> phases;
  for (auto _ : state) {
    auto r = (*exec)->run(skill, task, env, ExecOptions{});
    if (!r || !r->errors.empty()) {
      state.SkipWithError("execute failed");
      return;
    }
    for (const auto& [k, v] : r->timings) phases[k] += v;
  }
  for (const auto& [k, v] : phases)
    state.counters[k + "_ms"] = benchmark::Counter(1000.0 * v / static_cast<double>(state.iterations()));
}

void BM_ExecuteVoxposerMode(benchmark::State& state) { run_execute(state, OptimiserMode::voxposer); }
void BM_ExecuteImprovedMode(benchmark::State& state) { run_execute(state, OptimiserMode::improved); }

}  // namespace

BENCHMARK(BM_ExecuteVoxposerMode)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ExecuteImprovedMode)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
