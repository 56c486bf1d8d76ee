// The C ABI's own cost: a handle call that does no work (the guard, the
// thread-local error reset, the handle dereference) next to the same C++
// virtual call, and vsk_optimiser_run on caller buffers next to
// ValueMapOptimiser::optimise on the same maps (the C call must add <= 2 %).
// Run through scripts/bench capi, which prints the comparison table.
#include <benchmark/benchmark.h>

#include <vector>

#include "../support/voxel_scene.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/vireskill.h"
#include "vireskill/voxel/value_map_optimiser.hpp"

using namespace vireskill;

namespace {

void BM_CppVirtualCall(benchmark::State& state) {
  auto made = LexicalEmbedder::create();
  std::unique_ptr<Embedder> e = std::move(*made);
  for (auto _ : state) {
    int d = e->dimension();
    benchmark::DoNotOptimize(d);
  }
}

void BM_CHandleCall(benchmark::State& state) {
  vsk_embedder* e = nullptr;
  if (vsk_embedder_create_lexical(&e, 0) != VSK_OK) {
    state.SkipWithError(vsk_last_error_message());
    return;
  }
  for (auto _ : state) {
    int32_t d = 0;
    int rc = vsk_embedder_dimension(&d, e);
    benchmark::DoNotOptimize(rc);
    benchmark::DoNotOptimize(d);
  }
  vsk_embedder_destroy(e);
}

void BM_CppOptimise(benchmark::State& state) {
  const auto s = testing_scene::make_scene(static_cast<int>(state.range(0)), 0);
  auto opt = ValueMapOptimiser::create({});
  const PlanRequest req{.start = s.start, .affordance = &s.affordance, .avoidance = &s.avoidance};
  for (auto _ : state) {
    auto r = opt->optimise(req);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      break;
    }
    benchmark::DoNotOptimize(r->path.data());
  }
}

void BM_COptimise(benchmark::State& state) {
  const auto s = testing_scene::make_scene(static_cast<int>(state.range(0)), 0);
  vsk_optimiser* opt = nullptr;
  if (vsk_optimiser_create(&opt, nullptr) != VSK_OK) {
    state.SkipWithError(vsk_last_error_message());
    return;
  }
  const auto n = static_cast<int32_t>(state.range(0));
  vsk_optimise_request req = VSK_OPTIMISE_REQUEST_INIT;
  req.start[0] = s.start.x(), req.start[1] = s.start.y(), req.start[2] = s.start.z();
  req.affordance = {n, n, n, s.affordance.data().data(), s.affordance.size()};
  req.avoidance = {n, n, n, s.avoidance.data().data(), s.avoidance.size()};
  std::vector<double> path(3 * 4096);
  vsk_optimise_result res = VSK_OPTIMISE_RESULT_INIT;
  for (auto _ : state) {
    if (vsk_optimiser_run(&res, path.data(), 4096, opt, &req, nullptr) != VSK_OK) {
      state.SkipWithError(vsk_last_error_message());
      break;
    }
    benchmark::DoNotOptimize(path.data());
  }
  vsk_optimiser_destroy(opt);
}

}  // namespace

BENCHMARK(BM_CppVirtualCall)->Name("capi/cpp_virtual_call");
BENCHMARK(BM_CHandleCall)->Name("capi/c_handle_call");
// Alternated C++ / C at each size, so drift on a shared machine hits both alike.
BENCHMARK(BM_CppOptimise)->Name("capi/optimise_cpp")->Arg(100)->ArgName("map")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_COptimise)->Name("capi/optimise_c")->Arg(100)->ArgName("map")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CppOptimise)->Name("capi/optimise_cpp")->Arg(50)->ArgName("map")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_COptimise)->Name("capi/optimise_c")->Arg(50)->ArgName("map")->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
