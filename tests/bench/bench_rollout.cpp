// Library overhead per rollout on the MuJoCo world: the time a replayed skill
// spends outside the Environment (LMP programs, value maps, the optimiser,
// motion planning, the envelope, bookkeeping) versus inside it (physics
// stepping, rendering, perception). Target (issue #9): overhead <= 5 % of
// the rollout's wall time. Counters per task: env_s, library_s, overhead_pct.
//
//   scripts/bench rollout

#include <benchmark/benchmark.h>

#include <malloc.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <string>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"

using namespace vireskill;

namespace {

using Seconds = std::chrono::duration<double>;

/// Forwards to the world and adds up the time spent inside it.
class TimedEnvironment final : public Environment {
 public:
  explicit TimedEnvironment(Environment& inner) : inner_(inner) {}
  double seconds = 0.0;
  double robot_seconds = 0.0;             ///< summed durations of the followed trajectories
  std::map<std::string, double> by_call;  ///< seconds per Environment method

  template <class F>
  auto timed(const char* what, F&& f) -> decltype(f()) {
    const auto t0 = Clock::now();
    auto r = f();
    const double dt = Seconds(Clock::now() - t0).count();
    seconds += dt;
    by_call[what] += dt;
    return r;
  }

  Result<SceneInfo> reset(const Task& t, std::uint64_t s) override { return timed("reset", [&] { return inner_.reset(t, s); }); }
  std::vector<std::string> object_names() const override { return inner_.object_names(); }
  Aabb workspace() const override { return inner_.workspace(); }
  Result<ObjectObservation> detect(std::string_view n) override { return timed("detect", [&] { return inner_.detect(n); }); }
  PointCloud scene_points() override { return timed("scene_points", [&] { return inner_.scene_points(); }); }
  EndEffectorState end_effector() const override {
    return const_cast<TimedEnvironment*>(this)->timed("end_effector", [&] { return inner_.end_effector(); });
  }
  Result<FollowReport> follow(const Trajectory& t, int i) override {
    // The motion's own duration: what it takes a robot following it at real speed.
    if (!t.waypoints.empty()) robot_seconds += t.waypoints.back().time_from_start;
    return timed("follow", [&] { return inner_.follow(t, i); });
  }
  std::vector<Frame> frames() const override {
    return const_cast<TimedEnvironment*>(this)->timed("frames", [&] { return inner_.frames(); });
  }
  std::size_t frame_count() const override { return inner_.frame_count(); }
  bool success() override { return timed("success", [&] { return inner_.success(); }); }
  std::optional<SceneState> state() const override {
    return const_cast<TimedEnvironment*>(this)->timed("state", [&] { return inner_.state(); });
  }

 private:
  Environment& inner_;
};

void rollout(benchmark::State& state, const std::string& id) {
  auto suite = sim::load_builtin_suite();
  sim::MujocoEnvironmentOptions o;
  o.image_width = o.image_height = 128;
  o.frame_rate_hz = 2;
  auto world = sim::MujocoEnvironment::create(o);
  auto planner = planning::OfflinePlanner::create();
  auto config = sim::executor_config();
  // BENCH_OPTIMISER_THREADS=N: the optimiser's filters on N threads (0 = all cores).
  if (const char* t = std::getenv("BENCH_OPTIMISER_THREADS")) config.optimiser.threads = std::atoi(t);
  // BENCH_OPTIMISER_MODE=improved: the coarse-to-fine planner instead of VoxPoser's exact one.
  if (const char* m = std::getenv("BENCH_OPTIMISER_MODE"); m && std::string(m) == "improved")
    config.optimiser.mode = OptimiserMode::improved;
  auto executor = lmp::VoxelExecutor::create(config);
  if (!suite || !world || !planner || !executor) {
    state.SkipWithError("set-up failed");
    return;
  }
  const sim::TaskDefinition* def = nullptr;
  for (const auto& d : *suite)
    if (d.task.id == id) def = &d;
  TimedEnvironment env(**world);
  auto info = env.reset(def->task, 1);
  PlanContext ctx;
  ctx.object_names = info->object_names;
  ctx.seed = 1;
  auto plan = (*planner)->plan(def->task, ctx);
  Skill skill;
  skill.task_id = id;
  skill.plan = plan->plan;
  // Generate the code once; the measured rollouts are replays (no model, no planner).
  ExecOptions gen;
  gen.seed = 1;
  gen.code_generator = planner->get();
  auto first = (*executor)->run(skill, def->task, env, gen);
  if (!first) {
    state.SkipWithError(first.error().describe().c_str());
    return;
  }
  skill.code = first->generated_code;
  double env_s = 0.0, total_s = 0.0, robot_s = 0.0;
  std::map<std::string, double> phases;
  std::uint64_t seed = 2;
  for (auto _ : state) {
    env.seconds = 0.0;
    env.robot_seconds = 0.0;
    env.by_call.clear();
    ExecOptions opts;
    opts.seed = seed++;
    const auto t0 = Clock::now();
    auto r = (*executor)->run(skill, def->task, env, opts);
    total_s += Seconds(Clock::now() - t0).count();
    env_s += env.seconds;
    robot_s += env.robot_seconds;
    if (r)
      for (const auto& [k, v] : r->timings) phases[k] += v;
    for (const auto& [k, v] : env.by_call) phases["env_" + k] += v;
    benchmark::DoNotOptimize(r);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["env_s"] = env_s / n;
  state.counters["library_s"] = (total_s - env_s) / n;
  state.counters["overhead_pct"] = 100.0 * (total_s - env_s) / total_s;
  // On a robot the motions take their real duration: the library's share of
  // that rollout (perception not counted, so this share is an upper bound).
  state.counters["robot_s"] = robot_s / n;
  state.counters["overhead_robot_pct"] = 100.0 * (total_s - env_s) / (robot_s + total_s - env_s);
  // The rollout's own phase timings (wall, both sides of the Environment line).
  for (const auto& [k, v] : phases)
    if (k != "total" && k != "execute") state.counters[k + "_s"] = v / n;
}

}  // namespace

BENCHMARK_CAPTURE(rollout, red_block_in_basket, std::string("object/red_block_in_basket"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(rollout, both_cups_on_tray, std::string("long/both_cups_on_tray"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(rollout, push_plate_to_front, std::string("goal/push_plate_to_front"))->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(rollout, open_top_drawer, std::string("goal/open_top_drawer"))->Unit(benchmark::kMillisecond)->Iterations(3);

int main(int argc, char** argv) {
  // BENCH_MALLOC_TUNED=1: keep freed 100^3 maps in the heap instead of
  // returning them to the kernel (see docs/benchmarks.md, rollout).
  if (std::getenv("BENCH_MALLOC_TUNED")) {
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
