// Voxel module benchmarks: EDT, Gaussian, and the full optimise() in both
// modes at map sizes 50/100/150, point and 5^3 blob targets, 3 obstacle
// boxes (VOXPOSER.md's scene: start near an upper corner, target near the
// opposite lower corner), single-threaded and with all cores; plus every
// golden case. Run through scripts/bench voxel.
#include <benchmark/benchmark.h>

#include <optional>
#include <string>
#include <vector>

#include "../support/voxel_golden.hpp"
#include "../support/voxel_scene.hpp"
#include "vireskill/voxel/buffer_pool.hpp"
#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/gaussian_filter.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

using namespace vireskill;
using vireskill::testing_scene::make_scene;
using vireskill::testing_scene::Scene;

namespace {

// tests/data, found from this file's path (the bench CMake defines no data dir).
std::string data_dir() {
  std::string f = __FILE__;
  const auto slash = f.find_last_of('/');
  f = slash == std::string::npos ? std::string(".") : f.substr(0, slash);
  return f + "/../data";
}

int threads_arg(int64_t t) { return static_cast<int>(t); }  // 0 = all cores

void BM_Edt(benchmark::State& state) {
  const Scene s = make_scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  VoxelGrid<std::int32_t> out;
  for (auto _ : state) {
    auto r = squared_distance_transform(s.targets, out);
    benchmark::DoNotOptimize(out.data().data());
    if (!r) state.SkipWithError("edt failed");
  }
}

void BM_Gaussian(benchmark::State& state) {
  const Scene s = make_scene(static_cast<int>(state.range(0)), 0);
  VoxelGrid<double> out;
  const GaussianOptions opt{.sigma = 10.0, .truncate = 4.0, .threads = threads_arg(state.range(1))};
  for (auto _ : state) {
    auto r = gaussian_filter(s.avoidance, out, opt);
    benchmark::DoNotOptimize(out.data().data());
    if (!r) state.SkipWithError("gaussian failed");
  }
}

void BM_Optimise(benchmark::State& state, OptimiserMode mode) {
  const Scene s = make_scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto opt = ValueMapOptimiser::create({.mode = mode, .threads = threads_arg(state.range(2))});
  const PlanRequest req{.start = s.start, .affordance = &s.affordance, .avoidance = &s.avoidance};
  std::size_t raw = 0;
  (void)opt->optimise(req);  // warm calls only: first calls are BM_OptimiseFirstCall's
  for (auto _ : state) {
    auto r = opt->optimise(req);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      break;
    }
    raw = r->raw_path.size();
    state.counters["expansions"] = static_cast<double>(r->expansions);
    benchmark::DoNotOptimize(r->path.data());
  }
  state.counters["raw_path"] = static_cast<double>(raw);
}

// The first optimise of a new optimiser, apart from the warm calls above:
// `fresh:1` empties the process-wide buffer pool first (as in a new
// process: every buffer is new memory the kernel must map and zero),
// `fresh:0` leaves it warm (a new optimiser in a process that has used one).
void BM_OptimiseFirstCall(benchmark::State& state, OptimiserMode mode) {
  const Scene s = make_scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const bool fresh = state.range(2) != 0;
  const PlanRequest req{.start = s.start, .affordance = &s.affordance, .avoidance = &s.avoidance};
  {  // warm the pool once, so fresh:0 measures reuse
    auto warm = ValueMapOptimiser::create({.mode = mode, .threads = 1});
    (void)warm->optimise(req);
  }
  for (auto _ : state) {
    state.PauseTiming();
    if (fresh) voxel_pool::trim();
    std::optional<ValueMapOptimiser> opt(ValueMapOptimiser::create({.mode = mode, .threads = 1}).value());
    state.ResumeTiming();
    auto r = opt->optimise(req);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      break;
    }
    benchmark::DoNotOptimize(r->path.data());
    state.PauseTiming();
    opt.reset();  // its buffers go back to the pool outside the timing
    state.ResumeTiming();
  }
}

void BM_Golden(benchmark::State& state, const testing_golden::GoldenCase& g) {
  VoxelGrid<double> affordance, avoidance;
  testing_golden::build_maps(g, affordance, avoidance);
  auto opt = ValueMapOptimiser::create({});
  const PlanRequest req{.start = g.start, .affordance = &affordance, .avoidance = &avoidance,
                        .object_centric = g.object_centric};
  for (auto _ : state) {
    auto r = opt->optimise(req);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      break;
    }
    benchmark::DoNotOptimize(r->path.data());
  }
}

void register_all() {
  for (int n : {50, 100, 150}) {
    for (int blob : {0, 5}) benchmark::RegisterBenchmark("voxel/edt", BM_Edt)->Args({n, blob})->ArgNames({"map", "blob"});
    for (int t : {1, 0})
      benchmark::RegisterBenchmark("voxel/gaussian", BM_Gaussian)->Args({n, t})->ArgNames({"map", "threads"});
  }
  for (auto [name, mode] : {std::pair{"voxel/optimise_voxposer", OptimiserMode::voxposer},
                            std::pair{"voxel/optimise_improved", OptimiserMode::improved}})
    for (int n : {50, 100, 150})
      for (int blob : {0, 5})
        for (int t : {1, 0})
          benchmark::RegisterBenchmark(name, BM_Optimise, mode)->Args({n, blob, t})->ArgNames({"map", "blob", "threads"});
  for (auto [name, mode] : {std::pair{"voxel/optimise_voxposer", OptimiserMode::voxposer},
                            std::pair{"voxel/optimise_improved", OptimiserMode::improved}})
    benchmark::RegisterBenchmark(name, BM_Optimise, mode)->Args({200, 0, 1})->ArgNames({"map", "blob", "threads"});
  for (auto [name, mode] : {std::pair{"voxel/first_call_voxposer", OptimiserMode::voxposer},
                            std::pair{"voxel/first_call_improved", OptimiserMode::improved}})
    for (int n : {50, 100, 150, 200})
      for (int fresh : {1, 0})
        benchmark::RegisterBenchmark(name, BM_OptimiseFirstCall, mode)
            ->Args({n, 0, fresh})
            ->ArgNames({"map", "blob", "fresh"})
            ->Unit(benchmark::kMillisecond);
  try {
    static const auto cases = testing_golden::load_golden_cases(testing_golden::golden_path(data_dir()));
    for (const auto& g : cases)
      benchmark::RegisterBenchmark(("voxel/golden/seed:" + std::to_string(g.seed)).c_str(), BM_Golden, g);
  } catch (const std::exception& e) {
    fprintf(stderr, "bench_voxel: golden cases not loaded: %s\n", e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
