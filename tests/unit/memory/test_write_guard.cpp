// check_write_destination: no write may land on a database file this
// process has open (nor its -wal, -shm or -journal file), whatever the
// destination's spelling: compared by device and inode, in both SQLite
// journal modes; a PostgreSQL memory has no file to protect.
#include <catch2/catch.hpp>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>

#include "memory_test_support.hpp"
#include "support/postgres_test_server.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::TempDir;
namespace fs = std::filesystem;

namespace {

void set_journal_mode(const std::string& path, const char* mode) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  const std::string sql = std::string("PRAGMA journal_mode=") + mode;
  REQUIRE(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
}

void require_refused(const std::string& destination, const std::string& database) {
  auto r = check_write_destination(destination);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(r.error().message, Catch::Contains(destination));
  CHECK_THAT(r.error().message, Catch::Contains(database));
}

}  // namespace

TEST_CASE("write guard: an open database is never a write's destination", "[memory][sqlite][guard]") {
  TempDir dir;
  const auto path = dir.file("skills.db");
  {
    auto s = SqliteSkillStore::open({.path = path});
    REQUIRE(s.ok());
    REQUIRE((*s)->put(make_skill("a", {"grasp the cup"}), 1).ok());
  }
  const bool wal = GENERATE(true, false);
  const bool read_only = GENERATE(true, false);
  INFO((wal ? "WAL" : "rollback journal") << (read_only ? ", read-only" : ", read-write"));
  if (!wal) set_journal_mode(path, "DELETE");
  fs::create_symlink(path, dir.file("link.db"));
  fs::create_hard_link(path, dir.file("hard.db"));
  const auto other = dir.file("other.jsonl");
  { std::ofstream(other) << "{}\n"; }

  // Nothing open: every file may be written.
  CHECK(check_write_destination(path).ok());

  {
    auto s = SqliteSkillStore::open({.path = path, .read_only = read_only});
    REQUIRE(s.ok());
    require_refused(path, path);
    require_refused(dir.file("link.db"), path);
    require_refused(dir.file("hard.db"), path);
    // Another spelling of the same path.
    const fs::path p(path);
    require_refused((p.parent_path() / ".." / p.parent_path().filename() / "." / "skills.db").string(), path);
    if (wal && !read_only) {
      REQUIRE((*s)->put(make_skill("b", {"open the drawer"}), 1).ok());
      REQUIRE(fs::exists(path + "-wal"));
      require_refused(path + "-wal", path);
    }
    CHECK(check_write_destination(other).ok());
    CHECK(check_write_destination(dir.file("does-not-exist.jsonl")).ok());
  }
  // Closed: the guard forgets it.
  CHECK(check_write_destination(path).ok());
  CHECK(check_write_destination(dir.file("link.db")).ok());
}

TEST_CASE("write guard: a PostgreSQL memory open beside a SQLite one", "[memory][postgres][guard]") {
  TempDir dir;
  const auto path = dir.file("skills.db");
  auto pg = open_skill_memory(to_string(StoreLocator{.kind = StoreLocator::Kind::postgresql,
                                                     .connection = vireskill::test::postgres_url(),
                                                     .schema = vireskill::test::unique_schema("guard")}));
  REQUIRE(pg.ok());
  REQUIRE((*pg)->put(make_skill("a", {"grasp the cup"}), 1).ok());
  // A file is only refused for being an open SQLite database: the server's memory has none here.
  const auto out = dir.file("export.jsonl");
  { std::ofstream(out) << "\n"; }
  CHECK(check_write_destination(out).ok());
  auto sqlite = open_skill_memory(path);
  REQUIRE(sqlite.ok());
  require_refused(path, path);
  CHECK(check_write_destination(out).ok());
}
