// SqliteSkillStore: snapshot semantics, persistence, schema and bad files.
#include <catch2/catch.hpp>

#include <sqlite3.h>

#include <fstream>
#include <thread>

#include "memory_test_support.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::TempDir;

namespace {
std::unique_ptr<SqliteSkillStore> open_ok(const std::string& path, SqliteStoreOptions o = {}) {
  o.path = path;
  auto s = SqliteSkillStore::open(o);
  INFO((s ? "" : s.error().describe()));
  REQUIRE(s.ok());
  return std::move(s).value();
}

// Bytes 60..63 of a SQLite file header hold PRAGMA user_version (big-endian).
void write_user_version(const std::string& path, std::uint32_t v) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  REQUIRE(f.good());
  f.seekp(60);
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
  f.write(bytes, 4);
  REQUIRE(f.good());
}
std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void set_journal_mode(const std::string& path, const char* mode) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, (std::string("PRAGMA journal_mode=") + mode).c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
}
}  // namespace

TEST_CASE("sqlite store: put/get round-trips a skill with its code and provenance", "[memory][sqlite]") {
  TempDir dir;
  auto store = open_ok(dir.file("m.db"));
  CHECK(store->schema_version() == SqliteSkillStore::kSchemaVersion);
  Skill s = make_skill("t/cup", {"grasp the blue cup", "move to the basket", "open gripper"}, "put the blue cup in the basket");
  s.code[{LmpKind::gripper, "close ünïcode"}] = "x = 1\n\ty = 'quote\"'";
  auto v = store->put(s, 1);
  REQUIRE(v.ok());
  CHECK(v->version == 1);
  CHECK(v->iterations == std::vector<int>{1});
  CHECK(v->content_hash == s.content_hash());
  CHECK(v->provenance == s.provenance);
  auto g = store->get("t/cup");
  REQUIRE(g.ok());
  REQUIRE(g->has_value());
  CHECK(**g == s);
  auto missing = store->get("t/none");
  REQUIRE(missing.ok());
  CHECK_FALSE(missing->has_value());
}

TEST_CASE("sqlite store: snapshots follow Algorithm 1 and unchanged skills are not duplicated", "[memory][sqlite]") {
  TempDir dir;
  auto store = open_ok(dir.file("m.db"));
  const Skill a1 = make_skill("a", {"grasp the cup", "open gripper"});
  Skill a2 = make_skill("a", {"grasp the cup", "lift the cup", "open gripper"});
  a2.provenance.iteration = 3;
  const Skill b1 = make_skill("b", {"push the drawer"});
  REQUIRE(store->put(a1, 1).ok());
  auto again = store->put(a1, 2);  // a successful replay of unchanged code
  REQUIRE(again.ok());
  CHECK(again->version == 1);
  CHECK(again->iterations == std::vector<int>{1, 2});
  REQUIRE(store->put(b1, 2).ok());
  auto v2 = store->put(a2, 3);
  REQUIRE(v2.ok());
  CHECK(v2->version == 2);

  CHECK_FALSE(store->get("a", 0)->has_value());
  CHECK(*store->get("a", 1).value() == a1);
  CHECK(*store->get("a", 2).value() == a1);
  CHECK(*store->get("a", 3).value() == a2);
  CHECK(*store->get("a", 99).value() == a2);
  CHECK(*store->get("a").value() == a2);

  auto snap1 = store->snapshot(1);
  REQUIRE(snap1.ok());
  REQUIRE(snap1->size() == 1);
  CHECK((*snap1)[0] == a1);
  auto snap2 = store->snapshot(2);
  REQUIRE(snap2->size() == 2);
  CHECK((*snap2)[0] == a1);
  CHECK((*snap2)[1] == b1);
  auto latest = store->snapshot();
  REQUIRE(latest->size() == 2);
  CHECK((*latest)[0] == a2);

  auto hist = store->history("a");
  REQUIRE(hist.ok());
  REQUIRE(hist->size() == 2);
  CHECK((*hist)[0].iterations == std::vector<int>{1, 2});
  CHECK((*hist)[1].iterations == std::vector<int>{3});
  CHECK((*hist)[1].provenance.iteration == 3);
  CHECK(store->history("nobody")->empty());
  CHECK(store->tasks().value() == std::vector<TaskId>{"a", "b"});

  // Going back to older content makes a new version (only the latest is compared).
  auto v3 = store->put(a1, 4);
  REQUIRE(v3.ok());
  CHECK(v3->version == 3);
}

TEST_CASE("sqlite store: argument and ordering errors are typed", "[memory][sqlite]") {
  TempDir dir;
  auto store = open_ok(dir.file("m.db"));
  REQUIRE(store->put(make_skill("a", {"x"}), 5).ok());
  auto back = store->put(make_skill("a", {"y"}), 4);
  REQUIRE_FALSE(back.ok());
  CHECK(back.error().code == ErrorCode::out_of_range);
  CHECK(store->put(make_skill("a", {"y"}), 0).error().code == ErrorCode::invalid_argument);
  CHECK(store->put(make_skill("", {"y"}), 1).error().code == ErrorCode::invalid_argument);
  CHECK(store->record_trial("a", 7, true).error().code == ErrorCode::not_found);
  CHECK(store->get("").error().code == ErrorCode::invalid_argument);
  // The rejected put left nothing behind.
  CHECK(store->history("a")->size() == 1);
}

TEST_CASE("sqlite store: trials, tasks, metadata persist across reopen", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("m.db");
  {
    auto store = open_ok(path);
    REQUIRE(store->put(make_skill("a", {"x"}), 1).ok());
    REQUIRE(store->record_trial("a", 1, true).ok());
    REQUIRE(store->record_trial("a", 1, false).ok());
    REQUIRE(store->record_trial("a", 1, true).ok());
    REQUIRE(store->put_task(Task{.id = "a", .description = "stack the blocks", .suite = "builtin", .group = "long",
                                 .metadata = {{"objects", "3"}}})
                .ok());
    REQUIRE(store->set_metadata("model", "offline").ok());
  }
  auto store = open_ok(path);
  auto h = store->history("a");
  REQUIRE(h->size() == 1);
  CHECK((*h)[0].trials == 3);
  CHECK((*h)[0].successes == 2);
  auto t = store->task("a");
  REQUIRE(t.ok());
  REQUIRE(t->has_value());
  CHECK((*t)->description == "stack the blocks");
  CHECK((*t)->group == "long");
  CHECK((*t)->metadata.at("objects") == "3");
  CHECK_FALSE(store->task("zzz")->has_value());
  CHECK(store->metadata("model").value() == std::optional<std::string>("offline"));
  CHECK_FALSE(store->metadata("none")->has_value());
  CHECK(store->check_integrity().ok());
}

TEST_CASE("sqlite store: read-only stores refuse writes", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("m.db");
  { REQUIRE(open_ok(path)->put(make_skill("a", {"x"}), 1).ok()); }
  auto ro = open_ok(path, SqliteStoreOptions{.path = "", .read_only = true});
  CHECK(ro->get("a")->has_value());
  auto w = ro->put(make_skill("a", {"y"}), 2);
  REQUIRE_FALSE(w.ok());
  CHECK(w.error().code == ErrorCode::unsupported);
}

TEST_CASE("sqlite store: open errors are clear", "[memory][sqlite]") {
  TempDir dir;
  SECTION("empty path") { CHECK(SqliteSkillStore::open({}).error().code == ErrorCode::invalid_argument); }
  SECTION("missing file without create") {
    auto r = SqliteSkillStore::open({.path = dir.file("nope.db"), .create_if_missing = false});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::not_found);
  }
  SECTION("garbage file") {
    const auto path = dir.file("garbage.db");
    {
      std::ofstream f(path, std::ios::binary);
      for (int i = 0; i < 8192; ++i) f.put(static_cast<char>((i * 7919) % 251));
    }
    auto r = SqliteSkillStore::open({.path = path});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::corrupt_data);
    CHECK_THAT(r.error().message, Catch::Contains("garbage.db"));
  }
  SECTION("truncated file") {
    const auto path = dir.file("trunc.db");
    {
      auto store = open_ok(path);
      for (int i = 0; i < 300; ++i)
        REQUIRE(store->put(make_skill("task/" + std::to_string(i), {"grasp object " + std::to_string(i), "open gripper"}), 1).ok());
    }
    const auto size = std::filesystem::file_size(path);
    REQUIRE(size > 16384);
    std::filesystem::resize_file(path, size / 2);
    auto r = SqliteSkillStore::open({.path = path});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::corrupt_data);
  }
  SECTION("header-only fragment") {
    const auto path = dir.file("frag.db");
    {
      std::ofstream f(path, std::ios::binary);
      f << "SQLite format 3";
    }
    auto r = SqliteSkillStore::open({.path = path});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::corrupt_data);
  }
  SECTION("newer schema is refused and the file left untouched") {
    const auto path = dir.file("newer.db");
    { REQUIRE(open_ok(path)->put(make_skill("a", {"x"}), 1).ok()); }
    write_user_version(path, SqliteSkillStore::kSchemaVersion + 1);
    const auto before = std::filesystem::file_size(path);
    auto r = SqliteSkillStore::open({.path = path});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::version_mismatch);
    CHECK_THAT(r.error().message, Catch::Contains("newer"));
    CHECK(std::filesystem::file_size(path) == before);
    // Back to our version: the data is still there.
    write_user_version(path, SqliteSkillStore::kSchemaVersion);
    CHECK(open_ok(path)->get("a")->has_value());
  }
  SECTION("a SQLite file of another application") {
    const auto path = dir.file("other.db");
    { REQUIRE(open_ok(path).get() != nullptr); }
    // application_id lives at header bytes 68..71.
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(68);
    f.write("ABCD", 4);
    f.close();
    auto r = SqliteSkillStore::open({.path = path});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::corrupt_data);
    CHECK_THAT(r.error().message, Catch::Contains("another application"));
  }
}

TEST_CASE("sqlite store: a schema-1 file is migrated and keeps its versions and counters", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("v1.db");
  {
    auto store = open_ok(path);
    REQUIRE(store->put(make_skill("a", {"x"}), 1).ok());
    REQUIRE(store->record_trial("a", 1, true).ok());
  }
  {  // Make it what schema 1 wrote: no trials table, user_version 1.
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
    REQUIRE(sqlite3_exec(db, "DROP TABLE trials; PRAGMA user_version=1;", nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(db);
  }
  auto store = open_ok(path);
  CHECK(store->schema_version() == SqliteSkillStore::kSchemaVersion);
  REQUIRE(store->record_trial("a", 1, false, "seed:1").ok());
  REQUIRE(store->record_trial("a", 1, false, "seed:1").ok());
  auto h = store->history("a");
  REQUIRE(h->size() == 1);
  CHECK(h->front().trials == 2);
  CHECK(h->front().successes == 1);
  SECTION("read-only opening of an old schema is refused, the file untouched") {
    store.reset();
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
    REQUIRE(sqlite3_exec(db, "DROP TABLE trials; PRAGMA user_version=1;", nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(db);
    auto r = SqliteSkillStore::open({.path = path, .read_only = true});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::unsupported);
    CHECK_THAT(r.error().message, Catch::Contains("migrate"));
  }
}

TEST_CASE("sqlite store: a file it refuses is left byte for byte as it was", "[memory][sqlite][untouched]") {
  TempDir dir;
  const auto path = dir.file("m.db");
  {
    auto store = open_ok(path, SqliteStoreOptions{.durability = SqliteStoreOptions::Durability::normal});
    for (int i = 0; i < 200; ++i)
      REQUIRE(store->put(make_skill("task/" + std::to_string(i), {"grasp object " + std::to_string(i), "open gripper"}), 1).ok());
  }
  const bool wal = GENERATE(true, false);
  if (!wal) set_journal_mode(path, "DELETE");
  REQUIRE(file_bytes(path)[18] == (wal ? 2 : 1));  // header bytes 18-19: 2 = WAL, 1 = rollback journal
  const std::string kind = GENERATE(as<std::string>{}, "damaged", "newer", "foreign");
  INFO(kind << " file, " << (wal ? "WAL" : "rollback journal"));
  ErrorCode expected = ErrorCode::corrupt_data;
  if (kind == "damaged") {
    // Garbage over the head of every third page after the first: the header
    // still reads, quick_check does not pass.
    const auto size = std::filesystem::file_size(path);
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    for (std::uintmax_t page = 2; page * 4096 < size; page += 3) {
      f.seekp(static_cast<std::streamoff>(page * 4096));
      for (int i = 0; i < 64; ++i) f.put(static_cast<char>(0xA5 ^ i));
    }
    REQUIRE(f.good());
  } else if (kind == "newer") {
    write_user_version(path, SqliteSkillStore::kSchemaVersion + 1);
    expected = ErrorCode::version_mismatch;
  } else {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(68);  // application_id
    f.write("ABCD", 4);
  }
  const std::string before = file_bytes(path);
  const bool read_only = GENERATE(false, true);
  auto r = SqliteSkillStore::open({.path = path, .read_only = read_only});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == expected);
  CHECK_THAT(r.error().message, Catch::Contains(path));
  const std::string after = file_bytes(path);
  CHECK(after.size() == before.size());
  CHECK(after == before);  // not a byte changed: journal mode (18-19), change counter (24-27), pages
  CHECK_FALSE(std::filesystem::exists(path + "-journal"));
}

TEST_CASE("sqlite store: a 0-byte file is no store to read", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("empty.db");
  { std::ofstream f(path); }
  for (const SqliteStoreOptions& o : {SqliteStoreOptions{.path = path, .create_if_missing = false},
                                      SqliteStoreOptions{.path = path, .read_only = true}}) {
    auto r = SqliteSkillStore::open(o);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::not_found);
    CHECK_THAT(r.error().message, Catch::Contains(path) && Catch::Contains("0 bytes"));
    CHECK(std::filesystem::file_size(path) == 0);
  }
}

TEST_CASE("sqlite store: an empty existing file becomes a new store", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("empty.db");
  { std::ofstream f(path); }
  auto store = open_ok(path);
  CHECK(store->schema_version() == SqliteSkillStore::kSchemaVersion);
  CHECK(store->tasks()->empty());
}

TEST_CASE("sqlite store: embeddings are kept per embedder name and dimension", "[memory][sqlite]") {
  TempDir dir;
  auto store = open_ok(dir.file("m.db"));
  const std::vector<std::string> texts = {"open gripper", "grasp the cup"};
  const std::vector<Embedding> vecs = {{1.0f, 0.0f, 0.5f}, {-0.25f, 2.0f, 0.0f}};
  REQUIRE(store->save_embeddings("e1", 3, texts, vecs).ok());
  auto got = store->load_embeddings("e1", 3, std::vector<std::string>{"grasp the cup", "unknown"});
  REQUIRE(got.ok());
  REQUIRE((*got)[0].has_value());
  CHECK(*(*got)[0] == vecs[1]);
  CHECK_FALSE((*got)[1].has_value());
  // Another embedder never sees e1's vectors.
  auto other = store->load_embeddings("e2", 3, texts);
  REQUIRE(other.ok());
  CHECK_FALSE((*other)[0].has_value());
  // Same name, other dimension: refused both ways.
  auto mismatch = store->load_embeddings("e1", 4, texts);
  REQUIRE_FALSE(mismatch.ok());
  CHECK(mismatch.error().code == ErrorCode::version_mismatch);
  CHECK(store->save_embeddings("e1", 4, {texts.data(), 1}, std::vector<Embedding>{{1, 2, 3, 4}}).error().code ==
        ErrorCode::version_mismatch);
  CHECK(store->save_embeddings("e1", 3, texts, {vecs.data(), 1}).error().code == ErrorCode::invalid_argument);
  CHECK(store->embedders().value() == std::vector<std::string>{"e1"});
}

TEST_CASE("sqlite store: safe to use from several threads", "[memory][sqlite]") {
  TempDir dir;
  auto store = open_ok(dir.file("m.db"), SqliteStoreOptions{.path = "", .durability = SqliteStoreOptions::Durability::normal});
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 25; ++i) {
        const auto task = "thread" + std::to_string(t) + "/" + std::to_string(i);
        if (!store->put(make_skill(task, {"line " + std::to_string(i)}), 1).ok()) ++failures;
        auto g = store->get(task);
        if (!g.ok() || !g->has_value()) ++failures;
      }
    });
  for (auto& th : threads) th.join();
  CHECK(failures == 0);
  CHECK(store->tasks()->size() == 100);
}

TEST_CASE("sqlite store: in-memory path works without a file", "[memory][sqlite]") {
  auto store = open_ok(":memory:");
  REQUIRE(store->put(make_skill("a", {"x"}), 1).ok());
  CHECK(store->get("a")->has_value());
}

TEST_CASE("sqlite store: a damaged row's error names the task and the database", "[memory][sqlite]") {
  TempDir dir;
  const auto path = dir.file("damaged_row.db");
  { REQUIRE(open_ok(path)->put(make_skill("task/a", {"grasp the cup", "open gripper"}), 1).ok()); }
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, "UPDATE skill_versions SET plan_json = '[oops'", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  auto store = open_ok(path);
  auto r = store->get("task/a");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::corrupt_data);
  CHECK_THAT(r.error().message, Catch::Contains("task/a") && Catch::Contains("damaged_row.db"));
}
