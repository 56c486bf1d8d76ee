// The PostgreSQL skill store beside the SQLite one, in one run:
// put (fsync on both), snapshot of 1,000 tasks, the change-feed sync after
// another connection's put, and formula (R) retrieval over a memory kept
// current by that sync (100,000 skills by default).
//
//   scripts/bench postgres
//
// The server: $VIRESKILL_BENCH_POSTGRES (a URL), else a private one started
// here with fsync on (tests/support/postgres_server.sh --durable), on a Unix
// socket, stopped at exit. $VIRESKILL_BENCH_PG_SKILLS sets the retrieval
// memory's size.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "bench_skills.hpp"
#include "vireskill/memory/postgres_skill_store.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;
using vireskill::bench::realistic_skill;

namespace {

std::string g_url;
std::string g_server_dir;

std::unique_ptr<PostgresSkillStore> pg(const std::string& schema) {
  PostgresStoreOptions o;
  o.connection = g_url;
  o.schema = schema;
  auto s = PostgresSkillStore::open(o);
  if (!s) {
    std::fprintf(stderr, "bench_postgres: %s\n", s.error().describe().c_str());
    std::exit(1);
  }
  return std::move(s).value();
}

std::string sqlite_file(const char* name) {
  return (std::filesystem::temp_directory_path() /
          ("vireskill_bench_pg_" + std::to_string(::getpid()) + "_" + name + ".db"))
      .string();
}
void remove_db(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
}
std::string unique(const char* prefix) {
  static int n = 0;
  return std::string(prefix) + "_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
}

constexpr int kSnapshotTasks = 1000;

void run_puts(benchmark::State& state, SkillStore& store) {
  std::mt19937 rng(5);
  int i = 0;
  for (auto _ : state) {
    auto r = store.put(realistic_skill(rng, i++, false), 1);
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.SetItemsProcessed(state.iterations());
}

void run_snapshots(benchmark::State& state, SkillStore& store) {
  for (auto _ : state) {
    auto r = store.snapshot();
    if (!r || r->size() != kSnapshotTasks) state.SkipWithError("snapshot failed");
    benchmark::DoNotOptimize(r);
  }
  state.counters["tasks"] = kSnapshotTasks;
}

std::unique_ptr<SkillMemory> filled(std::unique_ptr<SkillMemory> s) {
  std::mt19937 rng(6);
  for (int i = 0; i < kSnapshotTasks; ++i) (void)s->put(realistic_skill(rng, i, false), 1);
  return s;
}

void BM_PostgresPut(benchmark::State& state) { run_puts(state, *pg(unique("put"))); }
BENCHMARK(BM_PostgresPut)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SqlitePutFull(benchmark::State& state) {
  const std::string path = sqlite_file("put");
  remove_db(path);
  auto store = SqliteSkillStore::open({.path = path}).value();
  run_puts(state, *store);
  store.reset();
  remove_db(path);
}
BENCHMARK(BM_SqlitePutFull)->Unit(benchmark::kMillisecond)->UseRealTime();


void BM_PostgresSnapshot(benchmark::State& state) {
  static auto store = filled(pg(unique("snapshot")));
  run_snapshots(state, *store);
}
BENCHMARK(BM_PostgresSnapshot)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SqliteSnapshot(benchmark::State& state) {
  static const std::string path = sqlite_file("snapshot");
  static auto store = [] {
    remove_db(path);
    return filled(SqliteSkillStore::open({.path = path, .durability = SqliteStoreOptions::Durability::normal}).value());
  }();
  run_snapshots(state, *store);
}
BENCHMARK(BM_SqliteSnapshot)->Unit(benchmark::kMillisecond)->UseRealTime();

// A memory of N skills in each store, with a retriever following it.
struct Shared {
  std::unique_ptr<SkillMemory> reader, writer;  // two connections (two hosts, as the server sees them)
  std::unique_ptr<LexicalEmbedder> embedder;
  std::unique_ptr<Retriever> retriever;
  int next = 0;
};

int memory_size() {
  const char* n = std::getenv("VIRESKILL_BENCH_PG_SKILLS");
  return n ? std::max(1000, std::atoi(n)) : 100000;
}

Shared& shared(bool postgres) {
  static std::map<bool, Shared> cache;
  Shared& m = cache[postgres];
  if (m.reader) return m;
  const int n = memory_size();
  if (postgres) {
    const std::string schema = unique("retrieval");
    m.writer = pg(schema);
    m.reader = pg(schema);
  } else {
    const std::string path = sqlite_file("retrieval");
    remove_db(path);
    m.writer = SqliteSkillStore::open({.path = path, .durability = SqliteStoreOptions::Durability::normal}).value();
    m.reader = SqliteSkillStore::open({.path = path, .durability = SqliteStoreOptions::Durability::normal}).value();
  }
  std::mt19937 rng(1234);
  for (int i = 0; i < n; ++i) (void)m.writer->put(realistic_skill(rng, i, false), 1);
  m.next = n;
  m.embedder = LexicalEmbedder::create().value();
  RetrieverOptions ro;
  ro.changes = m.reader.get();
  m.retriever = Retriever::create(*m.reader, *m.embedder, ro).value();
  return m;
}

// Another host puts a skill; this one's retriever syncs (one task read).
void BM_SyncAfterOnePut(benchmark::State& state) {
  Shared& m = shared(state.range(0) != 0);
  std::mt19937 rng(77);
  for (auto _ : state) {
    state.PauseTiming();
    (void)m.writer->put(realistic_skill(rng, m.next++, false), 1);
    state.ResumeTiming();
    auto r = m.retriever->sync();
    if (!r) state.SkipWithError(r.error().describe().c_str());
  }
  state.counters["skills"] = static_cast<double>(m.retriever->size());
}
BENCHMARK(BM_SyncAfterOnePut)->ArgName("postgres")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Formula (R) with 8 failed lines, k = 4, over the synced index.
void BM_RetrieveSynced(benchmark::State& state) {
  Shared& m = shared(state.range(0) != 0);
  std::mt19937 rng(99);
  std::vector<RetrievalQuery> queries;
  for (int i = 0; i < 64; ++i) {
    Skill failed = realistic_skill(rng, 10'000'000 + i, false);
    failed.plan.steps.resize(8);
    queries.push_back({.task_id = failed.task_id, .task_description = failed.task_description,
                       .failed_plan = failed.plan, .k = 4});
  }
  std::size_t q = 0;
  for (auto _ : state) {
    auto r = m.retriever->retrieve(queries[q++ % queries.size()]);
    if (!r) state.SkipWithError(r.error().describe().c_str());
    benchmark::DoNotOptimize(r);
  }
  state.counters["skills"] = static_cast<double>(m.retriever->size());
}
BENCHMARK(BM_RetrieveSynced)->ArgName("postgres")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void stop_server() {
  if (g_server_dir.empty()) return;
  const std::string line = std::string(VIRESKILL_POSTGRES_SERVER_SCRIPT) + " stop " + g_server_dir;
  if (std::system(line.c_str()) != 0) std::fprintf(stderr, "bench_postgres: could not stop %s\n", g_server_dir.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (const char* url = std::getenv("VIRESKILL_BENCH_POSTGRES"); url && *url) {
    g_url = url;
  } else {
    g_server_dir = "/tmp/vireskill-bench-pg-" + std::to_string(::getpid());
    const std::string line =
        std::string(VIRESKILL_POSTGRES_SERVER_SCRIPT) + " start " + g_server_dir + " --durable >/dev/null";
    if (std::system(line.c_str()) != 0) {
      std::fprintf(stderr, "bench_postgres: could not start a PostgreSQL server (set VIRESKILL_BENCH_POSTGRES)\n");
      return 1;
    }
    std::atexit(stop_server);
    g_url = "postgresql:///vireskill_test?host=" + g_server_dir + "/socket&user=vireskill";
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
