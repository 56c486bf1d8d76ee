// The core interfaces' conformance suites over the MuJoCo world: the
// Environment contract, and the offline planner + VoxelExecutor + reflector
// stack running on it.
#include <thread>

#include "conformance/environment_suite.hpp"
#include "sim_fixtures.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/sim/executor_config.hpp"

using namespace vireskill;

TEST_CASE("Environment conformance: MujocoEnvironment", "[sim][conformance][environment]") {
  for (const char* id : {"rlbench/push_button", "goal/open_top_drawer", "object/red_block_in_basket"}) {
    INFO(id);
    auto env = sim::testing::make_env(true, 5.0, 96);  // frames recorded: the contract checks them
    Task task;
    task.id = id;
    conformance::check_environment_contract(*env, task);
  }
}

TEST_CASE("Executor conformance: VoxelExecutor on the MuJoCo world stops on request", "[sim][conformance][executor]") {
  auto env = sim::testing::make_env(true);
  auto planner = planning::OfflinePlanner::create();
  REQUIRE(planner.ok());
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  REQUIRE(executor.ok());
  Task task;
  task.id = "rlbench/push_button";
  task.description = "push the red button";
  auto info = env->reset(task, 3);
  REQUIRE(info.ok());
  PlanContext ctx;
  ctx.object_names = info->object_names;
  auto plan = (*planner)->plan(task, ctx);
  REQUIRE(plan.ok());
  Skill skill{task.id, task.description, plan->plan, {}, {}};
  // A stop requested while the rollout runs ends it as cancelled, not as a
  // failed rollout: the stop is polled between steps and inside motions.
  std::stop_source stop;
  ExecOptions o;
  o.seed = 3;
  o.code_generator = planner->get();
  o.control.stop = stop.get_token();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop.request_stop();
  });
  auto r = (*executor)->run(skill, task, *env, o);
  stopper.join();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::cancelled);
  // The world is usable after the stop.
  ExecOptions again;
  again.seed = 3;
  again.code_generator = planner->get();
  auto ok_run = (*executor)->run(skill, task, *env, again);
  REQUIRE(ok_run.ok());
  CHECK_FALSE(ok_run->steps.empty());
}
