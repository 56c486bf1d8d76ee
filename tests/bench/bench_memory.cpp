// Skill memory benchmarks: SqliteSkillStore put/get, and formula (R)
// retrieval latency at 1k / 10k / 100k stored skills.
//
//   build/default/tests/bench/bench_memory --benchmark_filter=Retrieve
//
// Plans are 4-12 lines drawn from templated manipulation sentences
// (8 colours x 12 objects x 8 places), as a trained memory looks.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <unistd.h>

#include "bench_skills.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;
using vireskill::bench::realistic_skill;

namespace {

struct Memory {
  std::unique_ptr<SqliteSkillStore> store;
  std::unique_ptr<LexicalEmbedder> embedder;
  std::unique_ptr<Retriever> retriever;
};

// Built once per size and kept for the whole run (building 100k takes a while).
Memory& memory(int size, bool unique_descriptions) {
  static std::map<std::pair<int, bool>, Memory> cache;
  auto& m = cache[{size, unique_descriptions}];
  if (!m.store) {
    m.store = SqliteSkillStore::open({.path = ":memory:", .durability = SqliteStoreOptions::Durability::normal}).value();
    std::mt19937 rng(1234);
    for (int i = 0; i < size; ++i) (void)m.store->put(realistic_skill(rng, i, unique_descriptions), 1);
    m.embedder = LexicalEmbedder::create().value();
    m.retriever = Retriever::create(*m.store, *m.embedder).value();
  }
  return m;
}

void BM_Retrieve(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const bool unique = state.range(1) != 0;
  Memory& m = memory(size, unique);
  std::mt19937 rng(99);
  std::vector<RetrievalQuery> queries;
  for (int i = 0; i < 64; ++i) {
    Skill failed = realistic_skill(rng, size + i, false);
    failed.plan.steps.resize(8);  // a typical failed plan: 8 lines
    queries.push_back({.task_id = failed.task_id, .task_description = failed.task_description,
                       .failed_plan = failed.plan, .k = 4});
  }
  std::size_t q = 0, hits = 0;
  for (auto _ : state) {
    auto r = m.retriever->retrieve(queries[q++ % queries.size()]);
    if (!r) state.SkipWithError(r.error().describe().c_str());
    hits += r->size();
    benchmark::DoNotOptimize(r);
  }
  state.counters["hits_per_query"] = static_cast<double>(hits) / static_cast<double>(state.iterations());
  state.counters["skills"] = static_cast<double>(m.retriever->size());
}
BENCHMARK(BM_Retrieve)
    ->ArgNames({"skills", "unique_desc"})
    ->Args({1000, 0})
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({10000, 1})
    ->Args({100000, 1})
    ->Unit(benchmark::kMillisecond);

void BM_RetrieverBuild(benchmark::State& state) {
  Memory& m = memory(static_cast<int>(state.range(0)), false);
  for (auto _ : state) {
    auto r = Retriever::create(*m.store, *m.embedder);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_RetrieverBuild)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(3);

std::string bench_file(const char* name) {
  return (std::filesystem::temp_directory_path() /
          ("vireskill_bench_" + std::to_string(::getpid()) + "_" + name + ".db"))
      .string();
}

void remove_db(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}

void BM_SqlitePut(benchmark::State& state) {
  const auto durability =
      state.range(0) ? SqliteStoreOptions::Durability::full : SqliteStoreOptions::Durability::normal;
  const std::string path = bench_file(state.range(0) ? "put_full" : "put_normal");
  remove_db(path);
  auto store = SqliteSkillStore::open({.path = path, .durability = durability}).value();
  std::mt19937 rng(5);
  int i = 0;
  for (auto _ : state) {
    auto r = store->put(realistic_skill(rng, i++, false), 1);
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.SetItemsProcessed(state.iterations());
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_SqlitePut)->ArgName("fsync_every_commit")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_SqliteGet(benchmark::State& state) {
  const std::string path = bench_file("get");
  remove_db(path);
  auto store = SqliteSkillStore::open({.path = path, .durability = SqliteStoreOptions::Durability::normal}).value();
  std::mt19937 rng(6);
  constexpr int kTasks = 10000;
  for (int i = 0; i < kTasks; ++i) (void)store->put(realistic_skill(rng, i, false), 1);
  int i = 0;
  for (auto _ : state) {
    auto r = store->get("bench/" + std::to_string((i++ * 7919) % kTasks));
    if (!r || !*r) state.SkipWithError("get failed");
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(state.iterations());
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_SqliteGet)->Unit(benchmark::kMicrosecond);

void BM_SqliteSnapshot(benchmark::State& state) {
  Memory& m = memory(10000, false);
  for (auto _ : state) {
    auto r = m.store->snapshot();
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SqliteSnapshot)->Unit(benchmark::kMillisecond);

// ---- the workload of tests/bench/retrieval_numpy.py ----------------------
// Dense random unit embeddings, d = 512; N skills with distinct descriptions
// and 4-12 lines drawn from a vocabulary of max(200, N/10) lines; a query of
// one description and 8 vocabulary lines, k = 6. Texts name their vectors
// ("d17", "l42", "q3"), which a table embedder looks up.
constexpr int kDenseDim = 512;

class TableEmbedder final : public Embedder {
 public:
  TableEmbedder(int descriptions, int lines, int queries) {
    std::mt19937 rng(0);
    std::normal_distribution<float> normal;
    auto fill = [&](std::vector<Embedding>& table, int n) {
      table.resize(static_cast<std::size_t>(n));
      for (auto& v : table) {
        v.resize(kDenseDim);
        double n2 = 0;
        for (auto& x : v) x = normal(rng), n2 += static_cast<double>(x) * x;
        for (auto& x : v) x = static_cast<float>(x / std::sqrt(n2));
      }
    };
    fill(desc_, descriptions);
    fill(line_, lines);
    fill(query_, queries);
  }
  [[nodiscard]] std::string name() const override { return "table"; }
  [[nodiscard]] int dimension() const override { return kDenseDim; }

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) override {
    std::vector<Embedding> out;
    out.reserve(texts.size());
    for (const auto& t : texts) {
      const auto& table = t[0] == 'd' ? desc_ : t[0] == 'l' ? line_ : query_;
      out.push_back(table.at(static_cast<std::size_t>(std::stoi(t.substr(1)))));
    }
    return out;
  }

 private:
  std::vector<Embedding> desc_, line_, query_;
};

struct DenseMemory {
  std::unique_ptr<SqliteSkillStore> store;
  std::unique_ptr<TableEmbedder> embedder;
  std::unique_ptr<Retriever> retriever, compressed;
  int vocabulary = 0;
  std::size_t line_refs = 0;
};

DenseMemory& dense_memory(int n) {
  static std::map<int, DenseMemory> cache;
  DenseMemory& m = cache[n];
  if (m.store) return m;
  m.vocabulary = std::max(200, n / 10);
  m.embedder = std::make_unique<TableEmbedder>(n, m.vocabulary, 64);
  m.store = SqliteSkillStore::open({.path = ":memory:", .durability = SqliteStoreOptions::Durability::normal}).value();
  std::mt19937 rng(1);
  for (int i = 0; i < n; ++i) {
    Skill s;
    s.task_id = "dense/" + std::to_string(i);
    s.task_description = "d" + std::to_string(i);
    const int lines = 4 + static_cast<int>(rng() % 9);
    for (int k = 0; k < lines; ++k) s.plan.steps.push_back({"l" + std::to_string(rng() % m.vocabulary)});
    m.line_refs += static_cast<std::size_t>(lines);
    (void)m.store->put(s, 1);
  }
  m.retriever = Retriever::create(*m.store, *m.embedder).value();
  m.compressed = Retriever::create(*m.store, *m.embedder, {.compressed_descriptions = true}).value();
  return m;
}

// bytes_per_query: what a query must read at least (every description vector,
// every vocabulary vector, every skill's line ids), for the bandwidth floor.
void BM_RetrieveDense(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  DenseMemory& m = dense_memory(n);
  Retriever& retriever = state.range(1) ? *m.compressed : *m.retriever;
  std::mt19937 rng(7);
  std::vector<RetrievalQuery> queries;
  for (int q = 0; q < 64; ++q) {
    RetrievalQuery query{.task_id = "query", .task_description = "q" + std::to_string(q), .k = 6};
    for (int i = 0; i < 8; ++i) query.failed_plan.steps.push_back({"l" + std::to_string(rng() % m.vocabulary)});
    queries.push_back(std::move(query));
  }
  std::size_t q = 0;
  for (auto _ : state) {
    auto r = retriever.retrieve(queries[q++ % queries.size()]);
    if (!r) state.SkipWithError(r.error().describe().c_str());
    benchmark::DoNotOptimize(r);
  }
  state.counters["bytes_per_query"] = static_cast<double>(
      (static_cast<std::size_t>(n) + static_cast<std::size_t>(m.vocabulary)) * kDenseDim * sizeof(float) +
      m.line_refs * sizeof(std::uint32_t));
  state.counters["vocabulary"] = m.vocabulary;
}
BENCHMARK(BM_RetrieveDense)
    ->ArgNames({"skills", "compressed"})
    ->ArgsProduct({{1000, 10000, 100000}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
// The 1M point of the scaling plot: building it takes minutes and ~6 GB, so
// it runs only when asked for (VIRESKILL_BENCH_1M=1 scripts/bench memory ...).
const bool kMillion = [] {
  const char* e = std::getenv("VIRESKILL_BENCH_1M");
  if (e && std::string(e) == "1")
    benchmark::RegisterBenchmark("BM_RetrieveDense", BM_RetrieveDense)
        ->ArgNames({"skills", "compressed"})
        ->ArgsProduct({{1000000}, {0, 1}})
        ->Unit(benchmark::kMillisecond);
  return true;
}();

// This machine's single-thread read bandwidth: an integer sum over 512 MB
// (far bigger than any cache; integer adds vectorise without reassociation
// concerns). bytes_per_second is the floor's divisor.
void BM_ReadBandwidth(benchmark::State& state) {
  static std::vector<std::uint64_t> buffer(std::size_t{64} << 20, 1);
  for (auto _ : state) {
    std::uint64_t a = 0, b = 0, c = 0, d = 0;
    const std::uint64_t* p = buffer.data();
    for (std::size_t i = 0; i < buffer.size(); i += 4) a += p[i], b += p[i + 1], c += p[i + 2], d += p[i + 3];
    benchmark::DoNotOptimize(a + b + c + d);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(buffer.size() * sizeof(std::uint64_t)));
}
BENCHMARK(BM_ReadBandwidth)->Unit(benchmark::kMillisecond);

void BM_LexicalEmbed(benchmark::State& state) {
  auto e = LexicalEmbedder::create().value();
  const std::string line = "move the blue cup above the basket";
  for (auto _ : state) benchmark::DoNotOptimize(e->embed_one(line));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LexicalEmbed);

}  // namespace

BENCHMARK_MAIN();
