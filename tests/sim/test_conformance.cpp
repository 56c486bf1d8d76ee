// The core interfaces' conformance suites over the MuJoCo world: the
// Environment contract, and the offline planner + VoxelExecutor + reflector
// stack running on it.
#include <stop_token>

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

namespace {

/// Writes programs with another planner and requests `stop` at the n-th one.
class StopAfterPrograms final : public Planner {
 public:
  StopAfterPrograms(Planner& inner, std::stop_source& stop, int n) : inner_(inner), stop_(stop), n_(n) {}
  [[nodiscard]] std::string name() const override { return "stop after programs"; }
  int calls = 0;

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override { return inner_.plan(task, context); }
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& d, const PlanContext& c) override {
    return inner_.replan(task, failed, d, c);
  }
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override {
    if (++calls == n_) stop_.request_stop();
    return inner_.generate_lmp(kind, query, context);
  }

 private:
  Planner& inner_;
  std::stop_source& stop_;
  int n_;
};

}  // namespace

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
  // failed rollout: the stop is polled between steps and inside motions. It
  // is requested from inside the run (when the second program is written,
  // the first step under way), so no timing decides whether it lands.
  std::stop_source stop;
  StopAfterPrograms generator(**planner, stop, 2);
  ExecOptions o;
  o.seed = 3;
  o.code_generator = &generator;
  o.control.stop = stop.get_token();
  auto r = (*executor)->run(skill, task, *env, o);
  CHECK(generator.calls >= 2);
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
