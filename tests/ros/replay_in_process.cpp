// replay_in_process: the stored skill of a task replayed on the MuJoCo world
// in-process, one rollout per seed: what the ROS bridge's overhead is
// measured against (tests/bench/ros_bridge_overhead.py).
//
//   replay_in_process DB TASK_ID SEED...      prints one JSON line per rollout
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/vireskill.hpp"

using namespace vireskill;

int main(int argc, char** argv) {
  if (argc < 4) return std::fprintf(stderr, "usage: replay_in_process DB TASK_ID SEED...\n"), 2;
  auto store = SqliteSkillStore::open({.path = argv[1]});
  if (!store) return std::fprintf(stderr, "%s\n", store.error().describe().c_str()), 1;
  auto skill = (*store)->get(argv[2]);
  if (!skill || !*skill) return std::fprintf(stderr, "no skill for %s\n", argv[2]), 1;
  sim::MujocoEnvironmentOptions o;
  o.image_width = o.image_height = 128;
  // Frames where motions end only, as the bridge records them (its images
  // come from the robot's camera stream, not from periodic renders).
  o.frame_rate_hz = 0.0;
  auto env = sim::MujocoEnvironment::create(o);
  auto executor = lmp::VoxelExecutor::create(sim::executor_config("panda"));
  if (!env || !executor) return std::fprintf(stderr, "cannot create the world or the executor\n"), 1;
  Task task;
  task.id = argv[2];
  task.description = (*skill)->task_description;
  for (int i = 3; i < argc; ++i) {
    ExecOptions run;
    run.seed = std::strtoull(argv[i], nullptr, 10);
    const auto t0 = std::chrono::steady_clock::now();
    auto rollout = (*executor)->run(**skill, task, **env, run);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!rollout) return std::fprintf(stderr, "%s\n", rollout.error().describe().c_str()), 1;
    std::printf("{\"seed\": %llu, \"success\": %s, \"steps\": %zu, \"seconds\": %.4f}\n", static_cast<unsigned long long>(run.seed),
                rollout->success ? "true" : "false", rollout->steps.size(), s);
  }
  return 0;
}
