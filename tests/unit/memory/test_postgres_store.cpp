// PostgresSkillStore against a real server (ctest's "postgres" fixture):
// schemas and migrations, bad servers and URLs, the change feed, embeddings,
// JSON lines interchangeable with SQLite, and several processes at once.
// The conformance suite (tests/conformance/) checks the SkillStore contract.
#include <catch2/catch.hpp>
#include <libpq-fe.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <sstream>
#include <thread>

#include "memory_test_support.hpp"
#include "support/postgres_test_server.hpp"
#include "vireskill/memory/postgres_skill_store.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::postgres_url;
using vireskill::test::TempDir;
using vireskill::test::unique_schema;

namespace {

PostgresStoreOptions options_for(const std::string& schema) {
  PostgresStoreOptions o;
  o.connection = postgres_url();
  o.schema = schema;
  return o;
}

std::unique_ptr<PostgresSkillStore> open_ok(const PostgresStoreOptions& o) {
  auto s = PostgresSkillStore::open(o);
  INFO((s ? "" : s.error().describe()));
  REQUIRE(s.ok());
  return std::move(s).value();
}

// Runs SQL on the test server directly (what another program, or a later
// vireskill, might leave in a database).
void psql(const std::string& sql) {
  PGconn* c = PQconnectdb(postgres_url().c_str());
  REQUIRE(PQstatus(c) == CONNECTION_OK);
  PGresult* r = PQexec(c, sql.c_str());
  const auto st = PQresultStatus(r);
  INFO(sql << ": " << PQresultErrorMessage(r));
  CHECK((st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK));
  PQclear(r);
  PQfinish(c);
}

std::string psql_value(const std::string& sql) {
  PGconn* c = PQconnectdb(postgres_url().c_str());
  REQUIRE(PQstatus(c) == CONNECTION_OK);
  PGresult* r = PQexec(c, sql.c_str());
  std::string v = PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) > 0 ? PQgetvalue(r, 0, 0) : "<none>";
  PQclear(r);
  PQfinish(c);
  return v;
}

std::string exported(SkillStore& store) {
  std::ostringstream out;
  REQUIRE(export_skills(store, out).ok());
  return out.str();
}

}  // namespace

TEST_CASE("postgres store: a new memory, reopened by another connection", "[memory][postgres]") {
  const auto schema = unique_schema("open");
  {
    auto store = open_ok(options_for(schema));
    CHECK(store->schema_version() == PostgresSkillStore::kSchemaVersion);
    CHECK(store->schema() == schema);
    CHECK(store->location().find("?schema=" + schema) != std::string::npos);
    REQUIRE(store->put(make_skill("t/a", {"grasp the cup", "open gripper"}), 1).ok());
    Task t{.id = "t/a", .description = "do t/a", .suite = "s", .group = "g", .metadata = {{"k", "v"}}};
    REQUIRE(store->put_task(t).ok());
    REQUIRE(store->set_metadata("model", "offline").ok());
  }
  auto again = open_ok(options_for(schema));
  auto got = again->get("t/a");
  REQUIRE(got.ok());
  REQUIRE(got->has_value());
  CHECK(**got == make_skill("t/a", {"grasp the cup", "open gripper"}));
  auto task = again->task("t/a");
  REQUIRE(task.ok());
  REQUIRE(task->has_value());
  CHECK((*task)->metadata.at("k") == "v");
  CHECK((*task)->group == "g");
  CHECK(*again->metadata("model") == std::optional<std::string>("offline"));
  CHECK(again->task("nothing")->has_value() == false);
}

TEST_CASE("postgres store: the schema's version guards the data", "[memory][postgres][schema]") {
  SECTION("a memory from a newer vireskill is refused and left untouched") {
    const auto schema = unique_schema("future");
    {
      auto store = open_ok(options_for(schema));
      REQUIRE(store->put(make_skill("t", {"open gripper"}), 1).ok());
    }
    psql("UPDATE " + schema + ".schema_info SET version = " + std::to_string(PostgresSkillStore::kSchemaVersion + 1));
    auto r = PostgresSkillStore::open(options_for(schema));
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::version_mismatch);
    CHECK(r.error().message.find("newer vireskill") != std::string::npos);
    CHECK(psql_value("SELECT version FROM " + schema + ".schema_info") ==
          std::to_string(PostgresSkillStore::kSchemaVersion + 1));
    CHECK(psql_value("SELECT count(*) FROM " + schema + ".puts") == "1");
  }
  SECTION("a schema holding something else's tables is not taken over") {
    const auto schema = unique_schema("foreign");
    psql("CREATE SCHEMA " + schema + "; CREATE TABLE " + schema + ".orders(id int)");
    auto r = PostgresSkillStore::open(options_for(schema));
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::corrupt_data);
    CHECK(psql_value("SELECT count(*) FROM pg_tables WHERE schemaname = '" + schema + "'") == "1");
  }
  SECTION("an empty schema someone made for us is used") {
    const auto schema = unique_schema("empty");
    psql("CREATE SCHEMA " + schema);
    auto store = open_ok(options_for(schema));
    CHECK(store->schema_version() == PostgresSkillStore::kSchemaVersion);
  }
  SECTION("two processes creating one memory at once") {
    const auto schema = unique_schema("race");
    pid_t kids[3];
    for (pid_t& k : kids) {
      k = ::fork();
      REQUIRE(k >= 0);
      if (k == 0) {
        auto s = PostgresSkillStore::open(options_for(schema));
        ::_exit(s && (*s)->put(make_skill("t", {"open gripper"}), 1).ok() ? 0 : 1);
      }
    }
    for (pid_t k : kids) CHECK(test::exited_cleanly(k));
    auto store = open_ok(options_for(schema));
    CHECK(store->history("t")->size() == 1);  // the same content thrice: one version
  }
}

TEST_CASE("postgres store: missing memories, read-only use and bad arguments", "[memory][postgres]") {
  const auto schema = unique_schema("missing");
  SECTION("create_if_missing = false") {
    auto o = options_for(schema);
    o.create_if_missing = false;
    auto r = PostgresSkillStore::open(o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::not_found);
    CHECK(psql_value("SELECT count(*) FROM pg_namespace WHERE nspname = '" + schema + "'") == "0");
  }
  SECTION("read-only: no memory is created, and nothing can be written") {
    auto o = options_for(schema);
    o.read_only = true;
    CHECK(PostgresSkillStore::open(o).error().code == ErrorCode::not_found);
    REQUIRE(open_ok(options_for(schema))->put(make_skill("t", {"open gripper"}), 1).ok());
    auto ro = open_ok(o);
    CHECK(ro->get("t")->has_value());
    CHECK(ro->put(make_skill("t", {"close gripper"}), 2).error().code == ErrorCode::unsupported);
    CHECK(ro->record_trial("t", 1, true, "k").error().code == ErrorCode::unsupported);
    CHECK(ro->history("t")->size() == 1);
  }
  SECTION("a schema name that is not a plain identifier") {
    for (const char* bad : {"", "1abc", "a-b", "x\"; DROP TABLE y; --", "with space"}) {
      auto o = options_for(bad);
      INFO(bad);
      CHECK(PostgresSkillStore::open(o).error().code == ErrorCode::invalid_argument);
    }
  }
  SECTION("a text PostgreSQL cannot hold is a typed error, and nothing is half-stored") {
    auto store = open_ok(options_for(schema));
    Skill s = make_skill("t", {std::string("grasp\0the cup", 13)});
    auto r = store->put(s, 1);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::invalid_argument);
    CHECK(store->tasks()->empty());
    CHECK(*store->changes_since(0) == StoreChanges{});
  }
}

TEST_CASE("postgres store: unreachable servers and databases", "[memory][postgres]") {
  TempDir dir;  // a socket directory with no server in it
  SECTION("no server: io_error, quickly") {
    PostgresStoreOptions o;
    o.connection = "postgresql:///vireskill_test?host=" + dir.file("") + "&user=vireskill";
    const auto t0 = std::chrono::steady_clock::now();
    auto r = PostgresSkillStore::open(o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::io_error);
    CHECK(r.error().message.find("cannot connect") != std::string::npos);
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));
  }
  SECTION("no such database: not_found") {
    PostgresStoreOptions o;
    o.connection = postgres_url();
    o.connection.replace(o.connection.find("vireskill_test"), 14, "no_such_db");
    auto r = PostgresSkillStore::open(o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::not_found);
  }
  SECTION("a password never appears in messages") {
    PostgresStoreOptions o;
    o.connection = "postgresql://someone:s3cret@/vireskill_test?host=" + dir.file("");
    auto r = PostgresSkillStore::open(o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("s3cret") == std::string::npos);
  }
}

TEST_CASE("store locators", "[memory][postgres][locator]") {
  auto pg = parse_store_locator("postgresql://u@h:5/db?sslmode=disable&schema=lab_1&connect_timeout=3");
  REQUIRE(pg.ok());
  CHECK(pg->kind == StoreLocator::Kind::postgresql);
  CHECK(pg->schema == "lab_1");
  CHECK(pg->connection == "postgresql://u@h:5/db?sslmode=disable&connect_timeout=3");
  CHECK(to_string(*pg) == "postgresql://u@h:5/db?sslmode=disable&connect_timeout=3&schema=lab_1");
  CHECK(parse_store_locator("postgres:///db")->schema.empty());
  CHECK(parse_store_locator("postgresql:///db?schema=a-b").error().code == ErrorCode::invalid_argument);
  CHECK(parse_store_locator("sqlite:/tmp/x.db")->path == "/tmp/x.db");
  CHECK(parse_store_locator("out/run/vireskill.db")->kind == StoreLocator::Kind::sqlite);
  CHECK(parse_store_locator("").error().code == ErrorCode::invalid_argument);
  CHECK(parse_store_locator("sqlite:").error().code == ErrorCode::invalid_argument);
  CHECK(schema_name_for("vireskill-no-transfer") == "vireskill_no_transfer");
  CHECK(schema_name_for("9 Lives") == "_9_lives");

  const auto schema = unique_schema("locator");
  auto store = open_skill_memory(test::with_schema(postgres_url(), schema));
  REQUIRE(store.ok());
  CHECK(dynamic_cast<PostgresSkillStore*>(store->get()) != nullptr);
  TempDir dir;
  auto file = open_skill_memory("sqlite:" + dir.file("m.db"));
  REQUIRE(file.ok());
  CHECK(dynamic_cast<SqliteSkillStore*>(file->get()) != nullptr);
}

TEST_CASE("postgres store: the change feed, and a retriever that follows it", "[memory][postgres][retriever]") {
  const auto schema = unique_schema("feed");
  auto writer = open_ok(options_for(schema));
  auto reader = open_ok(options_for(schema));  // another connection: another host, as far as the server knows
  CHECK(reader->changes_since(0)->sequence == 0);
  REQUIRE(writer->put(make_skill("a", {"grasp the apple"}), 1).ok());
  REQUIRE(writer->put(make_skill("b", {"grasp the bowl"}), 1).ok());
  REQUIRE(writer->put(make_skill("a", {"grasp the apple"}), 2).ok());  // same content: a put all the same
  auto c = reader->changes_since(0);
  REQUIRE(c.ok());
  CHECK(c->sequence == 3);
  CHECK(c->tasks == std::vector<TaskId>{"a", "b"});
  CHECK(reader->changes_since(2)->tasks == std::vector<TaskId>{"a"});
  CHECK(reader->changes_since(3)->tasks.empty());
  REQUIRE(writer->put(make_skill("c", {"x"}), 1).ok());
  REQUIRE_FALSE(writer->put(make_skill("a", {"y"}), 1).ok());  // out_of_range: rolled back, no number used
  CHECK(reader->changes_since(3)->sequence == 4);

  // The retriever reads only what changed.
  struct CountingStore final : SkillStore {
    SkillStore& inner;
    int histories = 0;
    explicit CountingStore(SkillStore& s) : inner(s) {}
    Result<SkillVersion> do_put(const Skill& s, int k) override { return inner.put(s, k); }
    Result<std::optional<Skill>> do_get(const TaskId& t, std::optional<int> k) override { return inner.get(t, k); }
    Result<std::vector<Skill>> do_snapshot(std::optional<int> k) override { return inner.snapshot(k); }
    Result<std::vector<SkillVersion>> do_history(const TaskId& t) override {
      ++histories;
      return inner.history(t);
    }
    Result<void> do_record_trial(const TaskId& t, int v, bool s, const std::string& key) override {
      return inner.record_trial(t, v, s, key);
    }
    Result<std::vector<TaskId>> do_tasks() override { return inner.tasks(); }
  } counting(*reader);
  auto embedder = LexicalEmbedder::create().value();
  RetrieverOptions ro;
  ro.changes = reader.get();
  ro.cache = reader.get();
  auto retriever = Retriever::create(counting, *embedder, ro).value();
  CHECK(retriever->size() == 3);
  CHECK(counting.histories == 3);
  REQUIRE(retriever->sync().ok());
  CHECK(counting.histories == 3);  // nothing changed: nothing read
  REQUIRE(writer->put(make_skill("d", {"grasp the drawer handle"}, "open the drawer"), 1).ok());
  REQUIRE(retriever->sync().ok());
  CHECK(counting.histories == 4);  // only task d
  CHECK(retriever->size() == 4);
  RetrievalQuery q;
  q.task_description = "open the drawer";
  q.k = 1;
  auto hits = retriever->retrieve(q);
  REQUIRE(hits.ok());
  REQUIRE(hits->size() == 1);
  CHECK((*hits)[0].skill->task_id == "d");
  // The embeddings were saved in the database, for the next process.
  CHECK(reader->embedders()->size() == 1);
  CHECK(std::stoi(psql_value("SELECT count(*) FROM " + schema + ".embeddings")) >= 5);
}

TEST_CASE("postgres store: embeddings are kept per embedder, never mixed", "[memory][postgres][embeddings]") {
  auto store = open_ok(options_for(unique_schema("emb")));
  const std::vector<std::string> texts{"open gripper", "grasp \"the\" {cup}, \\ ok", "open gripper"};
  const std::vector<Embedding> v{{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  REQUIRE(store->save_embeddings("lexical", 3, texts, v).ok());
  auto got = store->load_embeddings("lexical", 3, std::vector<std::string>{"grasp \"the\" {cup}, \\ ok", "nope", "open gripper"});
  REQUIRE(got.ok());
  REQUIRE(got->size() == 3);
  CHECK((*got)[0] == Embedding{4, 5, 6});
  CHECK_FALSE((*got)[1].has_value());
  CHECK((*got)[2] == Embedding{7, 8, 9});  // the last vector given for a text wins
  CHECK(store->load_embeddings("other", 3, texts)->at(0).has_value() == false);
  CHECK(store->load_embeddings("lexical", 4, texts).error().code == ErrorCode::version_mismatch);
  CHECK(store->save_embeddings("lexical", 4, texts, std::vector<Embedding>(3, Embedding(4))).error().code ==
        ErrorCode::version_mismatch);
  CHECK(*store->embedders() == std::vector<std::string>{"lexical"});
}

TEST_CASE("postgres store: JSON lines move a memory between SQLite and PostgreSQL", "[memory][postgres][io]") {
  TempDir dir;
  auto sqlite = SqliteSkillStore::open({.path = dir.file("laptop.db")}).value();
  REQUIRE(sqlite->put(make_skill("t/1", {"grasp the cup", "open gripper"}), 1).ok());
  REQUIRE(sqlite->put(make_skill("t/1", {"grasp the mug", "open gripper"}), 3).ok());
  REQUIRE(sqlite->put(make_skill("t/2", {"push the button"}), 2).ok());
  REQUIRE(sqlite->record_trial("t/1", 2, true, "eval:1").ok());
  REQUIRE(sqlite->record_trial("t/1", 2, false, "eval:2").ok());
  const std::string from_sqlite = exported(*sqlite);

  auto fleet = open_ok(options_for(unique_schema("io")));
  std::istringstream in(from_sqlite);
  REQUIRE(import_skills(*fleet, in).ok());
  CHECK(exported(*fleet) == from_sqlite);
  for (int k = 0; k <= 4; ++k) CHECK(*fleet->snapshot(k) == *sqlite->snapshot(k));

  auto back = SqliteSkillStore::open({.path = dir.file("back.db")}).value();
  std::istringstream again(exported(*fleet));
  REQUIRE(import_skills(*back, again).ok());
  CHECK(exported(*back) == from_sqlite);
}

TEST_CASE("postgres store: 4 processes x 200 puts and trials on the same tasks", "[memory][postgres][multiprocess]") {
  const auto schema = unique_schema("fleet");
  REQUIRE(open_ok(options_for(schema))->put(make_skill("shared", {"open gripper"}), 1).ok());  // created before fork
  constexpr int kProcs = 4, kOps = 200, kTasks = 4;
  pid_t kids[kProcs];
  for (int c = 0; c < kProcs; ++c) {
    kids[c] = ::fork();
    REQUIRE(kids[c] >= 0);
    if (kids[c] == 0) {
      auto store = PostgresSkillStore::open(options_for(schema));
      if (!store) ::_exit(2);
      for (int i = 0; i < kOps; ++i) {
        const std::string task = "task/" + std::to_string(i % kTasks);
        const std::string line = "grasp item " + std::to_string(i) + " of process " + std::to_string(c);
        auto put = (*store)->put(make_skill(task, {line}), 1);
        auto keyed = (*store)->record_trial("shared", 1, i % 2 == 0, "p" + std::to_string(c) + ":" + std::to_string(i));
        auto same_key = (*store)->record_trial("shared", 1, true, "everyone:" + std::to_string(i));
        auto unkeyed = (*store)->record_trial(task, 1, true);
        if (!put || !keyed || !same_key || !unkeyed) {
          const Error& e = !put ? put.error() : !keyed ? keyed.error() : !same_key ? same_key.error() : unkeyed.error();
          std::fprintf(stderr, "process %d op %d: %s\n", c, i, e.describe().c_str());
          ::_exit(3);
        }
      }
      ::_exit(0);
    }
  }
  for (pid_t k : kids) CHECK(test::exited_cleanly(k));
  auto store = open_ok(options_for(schema));
  for (int t = 0; t < kTasks; ++t) {
    auto h = store->history("task/" + std::to_string(t));
    REQUIRE(h.ok());
    REQUIRE(h->size() == kProcs * kOps / kTasks);
    for (std::size_t v = 0; v < h->size(); ++v) CHECK((*h)[v].version == static_cast<int>(v) + 1);  // no gap, no duplicate
    CHECK((*h)[0].trials == kProcs * kOps / kTasks);  // unkeyed trials: none lost
  }
  auto shared = store->history("shared").value();
  CHECK(shared[0].trials == kProcs * kOps + kOps);  // each keyed trial once, the shared keys once in all
  CHECK(shared[0].successes == kProcs * kOps / 2 + kOps);
  CHECK(store->changes_since(0)->sequence == 1 + kProcs * kOps);
  // Every put is exactly one version: as many distinct contents as puts.
  CHECK(psql_value("SELECT count(DISTINCT content_hash) FROM " + schema + ".skill_versions WHERE task_id <> 'shared'") ==
        std::to_string(kProcs * kOps));
}

TEST_CASE("postgres store: a writer killed mid-transaction loses no committed skill", "[memory][postgres][crash]") {
  const auto schema = unique_schema("kill");
  open_ok(options_for(schema));
  std::vector<int> acked;
  for (int round = 0; round < 6; ++round) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::close(fds[0]);
      auto store = PostgresSkillStore::open(options_for(schema));
      if (!store) ::_exit(2);
      for (int n = round * 100000;; ++n) {
        if (!(*store)->put(make_skill("k/" + std::to_string(n % 5), {"step " + std::to_string(n)}), 1 + n / 5).ok())
          ::_exit(3);
        if (::write(fds[1], &n, sizeof n) != sizeof n) ::_exit(4);
      }
    }
    ::close(fds[1]);
    int n = 0, seen = 0;
    while (seen < 5 + round * 7 && ::read(fds[0], &n, sizeof n) == sizeof n) acked.push_back(n), ++seen;
    std::this_thread::sleep_for(std::chrono::microseconds(500 * round));
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    while (::read(fds[0], &n, sizeof n) == sizeof n) acked.push_back(n);
    ::close(fds[0]);
  }
  auto store = open_ok(options_for(schema));
  for (int n : acked) {
    auto got = store->get("k/" + std::to_string(n % 5), 1 + n / 5);
    REQUIRE(got.ok());
    REQUIRE(got->has_value());
    // A later put at the same iteration may have replaced it; an earlier-committed
    // one is never gone: it is in the task's history.
    bool found = false;
    const auto history = store->history("k/" + std::to_string(n % 5)).value();
    for (const auto& v : history)
      found = found || std::find(v.iterations.begin(), v.iterations.end(), 1 + n / 5) != v.iterations.end();
    INFO("put " << n << " at iteration " << 1 + n / 5);
    CHECK(found);
  }
  CHECK(acked.size() >= 6 * 5);
  // The killed backends' locks are gone: a put goes through at once.
  REQUIRE(store->put(make_skill("k/0", {"after the kills"}), 1000000).ok());
}

TEST_CASE("postgres store: the server restarted under a writer", "[memory][postgres][restart]") {
  test::PrivatePostgres server;
  PostgresStoreOptions o;
  o.connection = server.url();
  o.schema = "restart";
  o.reconnect_timeout_ms = 20000;
  auto store = open_ok(o);
  int stored = 0;
  for (int i = 1; i <= 10; ++i) stored += store->put(make_skill("r", {"step " + std::to_string(i)}), i).ok();
  REQUIRE(stored == 10);
  REQUIRE(server.restart() == 0);
  // The next operations reconnect and go on.
  for (int i = 11; i <= 20; ++i) {
    auto r = store->put(make_skill("r", {"step " + std::to_string(i)}), i);
    INFO((r ? "" : r.error().describe()));
    CHECK(r.ok());
  }
  CHECK(store->history("r")->size() == 20);
  SECTION("a server that stays away: a typed error, no crash, and the store works once it is back") {
    PostgresStoreOptions quick = o;
    quick.reconnect_timeout_ms = 300;
    auto second = open_ok(quick);
    REQUIRE(server.kill() == 0);
    auto r = second->get("r");
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::io_error);
    INFO(r.error().message);
    CHECK(r.error().message.find("could not reconnect") != std::string::npos);
    CHECK(second->put(make_skill("r", {"while away"}), 30).error().code == ErrorCode::io_error);
    REQUIRE(server.resume() == 0);
    auto back = second->get("r");
    INFO((back ? "" : back.error().describe()));
    REQUIRE(back.ok());
    CHECK((*back)->plan.steps[0].instruction == "step 20");
  }
}
