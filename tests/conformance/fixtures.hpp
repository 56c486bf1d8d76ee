#pragma once
// Implementations each conformance suite runs over. When a real
// implementation lands, add its fixture to the list here: the same suite then
// checks it against the same contract.

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <tuple>

#include "support/postgres_test_server.hpp"
#include "vireskill/memory/postgres_skill_store.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/testing/testing.hpp"

namespace conformance {

struct InMemoryStoreFixture {
  static constexpr const char* name = "InMemorySkillStore";
  std::unique_ptr<vireskill::SkillStore> make() { return std::make_unique<vireskill::testing::InMemorySkillStore>(); }
};
// A file-backed store in a fresh temporary directory, removed afterwards
// (the store is destroyed before the fixture: declare the fixture first).
struct SqliteStoreFixture {
  static constexpr const char* name = "SqliteSkillStore";
  SqliteStoreFixture() {
    static std::atomic<int> counter{0};
    dir = std::filesystem::temp_directory_path() /
          ("vireskill_conformance_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~SqliteStoreFixture() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  SqliteStoreFixture(const SqliteStoreFixture&) = delete;
  SqliteStoreFixture& operator=(const SqliteStoreFixture&) = delete;
  std::unique_ptr<vireskill::SkillStore> make() {
    auto s = vireskill::SqliteSkillStore::open({.path = (dir / "skills.db").string()});
    return s ? std::move(s).value() : nullptr;
  }
  std::filesystem::path dir;
};
// A fresh schema on the test server (ctest's "postgres" fixture).
struct PostgresStoreFixture {
  static constexpr const char* name = "PostgresSkillStore";
  std::unique_ptr<vireskill::SkillStore> make() {
    vireskill::PostgresStoreOptions o;
    o.connection = vireskill::test::postgres_url();
    o.schema = vireskill::test::unique_schema("conformance");
    auto s = vireskill::PostgresSkillStore::open(o);
    if (!s) throw std::runtime_error("PostgresSkillStore::open: " + s.error().describe());
    return std::move(s).value();
  }
};
using SkillStoreFixtures = std::tuple<InMemoryStoreFixture, SqliteStoreFixture, PostgresStoreFixture>;

struct ScriptedModelFixture {
  static constexpr const char* name = "ScriptedModel";
  // A model that answers "pong" to "ping" and echoes nothing else.
  std::unique_ptr<vireskill::LanguageModel> make() {
    auto m = std::make_unique<vireskill::testing::ScriptedModel>();
    m->when_contains("ping", "pong").otherwise("unmatched");
    return m;
  }
};
using LanguageModelFixtures = std::tuple<ScriptedModelFixture>;

}  // namespace conformance
