// MuJoCo world speed: physics, rendering, perception and a whole rollout.
//   ./build/default/tests/bench/bench_sim
#include <benchmark/benchmark.h>

#include <memory>

#include "vireskill/sim/mujoco_environment.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

std::unique_ptr<MujocoEnvironment> make(bool rendering, int size, double frame_rate) {
  MujocoEnvironmentOptions o;
  o.rendering = rendering;
  o.image_width = o.image_height = size;
  o.frame_rate_hz = frame_rate;
  auto env = MujocoEnvironment::create(o);
  if (!env) return nullptr;
  Task t;
  t.id = "object/red_block_in_basket";
  if (!(*env)->reset(t, 0).ok()) return nullptr;
  return std::move(env).value();
}

Waypoint at(const Eigen::Vector3d& p, double gripper, double speed = 1.0) {
  Waypoint w;
  w.pose.position = p;
  w.gripper = gripper;
  w.speed_scale = speed;
  return w;
}

void BM_PhysicsSecond(benchmark::State& state) {
  auto env = make(false, 64, 0);
  if (!env) return state.SkipWithError("environment");
  for (auto _ : state) {
    if (!env->idle(1.0).ok()) return state.SkipWithError("idle");
  }
  const double steps = 1.0 / 0.002;
  state.counters["steps_per_s"] = benchmark::Counter(steps * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["x_real_time"] = benchmark::Counter(1.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsSecond)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Render(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const bool segmentation = state.range(1) != 0;
  auto env = make(true, size, 0);
  if (!env) return state.SkipWithError("environment");
  for (auto _ : state) {
    auto v = env->render("front", segmentation);
    if (!v) return state.SkipWithError("render");
    benchmark::DoNotOptimize(v->color.rgb.data());
  }
  state.counters["fps"] = benchmark::Counter(1.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Render)->ArgNames({"px", "seg"})->Args({256, 0})->Args({128, 0})->Args({256, 1})->Args({128, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Detect(benchmark::State& state) {
  auto env = make(true, static_cast<int>(state.range(0)), 0);
  if (!env) return state.SkipWithError("environment");
  const bool after_step = state.range(1) != 0;
  for (auto _ : state) {
    if (after_step) {  // one physics step (2 ms simulated): the perception renders are stale
      state.PauseTiming();
      if (!env->idle(0.002).ok()) return state.SkipWithError("idle");
      state.ResumeTiming();
    }
    auto obs = env->detect("red block");
    if (!obs) return state.SkipWithError("detect");
    benchmark::DoNotOptimize(obs->points.points.data());
  }
}
// fresh:1 = the first detect after the world changed (renders the two cameras);
// fresh:0 = a later one in the same state (reads the shared renders).
BENCHMARK(BM_Detect)
    ->ArgNames({"px", "fresh"})
    ->Args({256, 1})
    ->Args({128, 1})
    ->Args({128, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// reset + a pick-and-place (about 6 s simulated) recording frames at 5 Hz (~30 frames at 256x256).
void BM_PickAndPlaceRollout(benchmark::State& state) {
  MujocoEnvironmentOptions o;
  o.frame_rate_hz = 5.0;
  auto created = MujocoEnvironment::create(o);
  if (!created) return state.SkipWithError("environment");
  auto& env = **created;
  Task t;
  t.id = "object/red_block_in_basket";
  double frames = 0;
  for (auto _ : state) {
    if (!env.reset(t, 0).ok()) return state.SkipWithError("reset");
    const auto st = *env.state();
    const Eigen::Vector3d c = st.find("red block")->aabb.center();
    const Eigen::Vector3d d = st.find("basket")->aabb.center();
    const double z = st.find("red block")->aabb.min.z() + 0.024;
    Trajectory pick, place;
    pick.waypoints = {at({c.x(), c.y(), 0.25}, 1), at({c.x(), c.y(), z}, 1, 0.6), at({c.x(), c.y(), z}, 0),
                      at({c.x(), c.y(), 0.25}, 0, 0.6)};
    place.waypoints = {at({d.x(), d.y(), 0.25}, 0), at({d.x(), d.y(), 0.06}, 0, 0.5), at({d.x(), d.y(), 0.06}, 1),
                       at({d.x(), d.y(), 0.25}, 1)};
    if (!env.follow(pick, 0).ok() || !env.follow(place, 1).ok()) return state.SkipWithError("follow");
    if (!env.success()) return state.SkipWithError("rollout failed");
    frames = static_cast<double>(env.frame_count());
  }
  state.counters["frames"] = frames;
}
BENCHMARK(BM_PickAndPlaceRollout)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
