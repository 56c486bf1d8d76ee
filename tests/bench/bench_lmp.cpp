// Interpreter overhead of typical VoxPoser-style programs (map operations are
// a trivial fake here, so the time measured is the interpreter's own). The
// same programs and host behaviour under CPython: tests/bench/lmp_cpython.py
// (scripts/lmp_vs_cpython prints both).
// Target (issue 6): <= 50 us for a typical 10-line program from the cache.

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "vireskill/lmp/interpreter.hpp"

using namespace vireskill;
using namespace vireskill::lmp;

namespace {

// A map that accepts writes and counts them: it costs almost nothing.
class NullMap final : public HostObject {
 public:
  std::string type_name() const override { return "voxel map"; }
  Result<void> set_item(const Value& key, const Value&, CallContext&) override {
    auto parts = split_index(key);
    if (!parts) return std::move(parts).error();
    ++writes;
    return ok();
  }
  long writes = 0;
};

// Its attributes are built once and shared (a copy is a reference count), as
// CPython's property returns a constant tuple: the run measures the interpreter.
class Obj final : public HostObject {
 public:
  std::string type_name() const override { return "object observation"; }
  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    if (name == "aabb") return aabb_;
    if (name == "position") return position_;
    return HostObject::get_attr(name, ctx);
  }

 private:
  const Value aabb_ = Value::tuple({Value::tuple({10, 20, 0}), Value::tuple({30, 40, 12})});
  const Value position_ = Value::tuple({20.0, 30.0, 6.0});
};

Globals make_globals() {
  Globals g;
  auto map = std::make_shared<NullMap>();
  auto obj = std::make_shared<Obj>();
  (void)g.set_function("get_empty_affordance_map", [map](const CallArgs&) -> Result<Value> {
    return Value(std::shared_ptr<HostObject>(map));
  });
  (void)g.set_function("parse_query_obj", [obj](const CallArgs&) -> Result<Value> {
    return Value(std::shared_ptr<HostObject>(obj));
  });
  (void)g.set_function("cm2index", [](const CallArgs& a) -> Result<Value> {
    return Value(static_cast<std::int64_t>(a.positional[0].as_double()));
  });
  return g;
}

// The affordance LMP from VOXPOSER.md, 10 lines.
const char* kTenLine = R"(# Query: a point 5cm above the blue cup.
affordance_map = get_empty_affordance_map()
cup = parse_query_obj('blue cup')
(min_x, min_y, min_z), (max_x, max_y, max_z) = cup.aabb
center_x, center_y, center_z = cup.position
z = max_z + cm2index(5, 'z')
affordance_map[center_x, center_y, z] = 1
label = f'target at ({center_x:.0f}, {center_y:.0f}, {z})'
ret_val = affordance_map
)";

// A heavier composer-like program with a loop and list building.
const char* kLoop = R"(points = []
for i in range(20):
    x = i * 2 + 1
    if x % 3 == 0:
        continue
    points.append((x, x + 1, 5))
total = 0
for (a, b, c) in points:
    total += a * b - c
ret_val = total
)";

void BM_ParseCompile(benchmark::State& state) {
  for (auto _ : state) {
    auto p = compile(kTenLine);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_ParseCompile);

void BM_RunCachedTenLine(benchmark::State& state) {
  ProgramCache cache;
  const Globals g = make_globals();
  for (auto _ : state) {
    auto r = run_source(cache, kTenLine, g);
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_RunCachedTenLine);

void BM_RunCompiledTenLine(benchmark::State& state) {
  const Globals g = make_globals();
  auto p = compile(kTenLine);
  for (auto _ : state) {
    auto r = run(**p, g);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_RunCompiledTenLine);

void BM_RunCachedLoop(benchmark::State& state) {
  ProgramCache cache;
  const Globals g = make_globals();
  for (auto _ : state) {
    auto r = run_source(cache, kLoop, g);
    if (!r) state.SkipWithError(r.error().message.c_str());
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_RunCachedLoop);

}  // namespace

BENCHMARK_MAIN();
