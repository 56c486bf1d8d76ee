// JSON-lines export/import between stores.
#include <catch2/catch.hpp>
#include <sqlite3.h>

#include <sstream>

#include "memory_test_support.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::TempDir;

namespace {
std::unique_ptr<SqliteSkillStore> mem() { return SqliteSkillStore::open({.path = ":memory:"}).value(); }

// A memory with history: task a has two versions over iterations 1..4, b one.
std::unique_ptr<SqliteSkillStore> sample() {
  auto s = mem();
  REQUIRE(s->put(make_skill("a", {"grasp the cup", "open gripper"}), 1).ok());
  REQUIRE(s->put(make_skill("a", {"grasp the cup", "open gripper"}), 2).ok());
  REQUIRE(s->put(make_skill("a", {"grasp the mug", "lift", "open gripper"}), 3).ok());
  REQUIRE(s->put(make_skill("b", {"push the drawer"}), 2).ok());
  REQUIRE(s->put(make_skill("a", {"grasp the mug", "lift", "open gripper"}), 4).ok());
  REQUIRE(s->record_trial("a", 2, true).ok());
  REQUIRE(s->record_trial("a", 2, false).ok());
  return s;
}

std::string export_text(SkillStore& s, ExportOptions o = {}) {
  std::ostringstream out;
  auto r = export_skills(s, out, o);
  REQUIRE(r.ok());
  return out.str();
}
}  // namespace

TEST_CASE("skill io: a history export rebuilds every snapshot in another store", "[memory][io]") {
  auto src = sample();
  const std::string text = export_text(*src);
  auto dst = mem();
  std::istringstream in(text);
  auto r = import_skills(*dst, in);
  REQUIRE(r.ok());
  CHECK(r->records == 5);
  CHECK(r->problems.empty());
  for (int k = 0; k <= 5; ++k) CHECK(dst->snapshot(k).value() == src->snapshot(k).value());
  auto hs = src->history("a").value(), hd = dst->history("a").value();
  REQUIRE(hd.size() == hs.size());
  for (std::size_t i = 0; i < hs.size(); ++i) {
    CHECK(hd[i].iterations == hs[i].iterations);
    CHECK(hd[i].content_hash == hs[i].content_hash);
    CHECK(hd[i].trials == hs[i].trials);
    CHECK(hd[i].successes == hs[i].successes);
  }
}

TEST_CASE("skill io: latest scope and task selection", "[memory][io]") {
  auto src = sample();
  const std::string latest = export_text(*src, {.tasks = {"a"}, .scope = ExportOptions::Scope::latest});
  CHECK(std::count(latest.begin(), latest.end(), '\n') == 1);
  auto dst = mem();
  std::istringstream in(latest);
  REQUIRE(import_skills(*dst, in).ok());
  CHECK(*dst->get("a").value() == *src->get("a").value());
  CHECK(dst->history("a")->at(0).iterations == std::vector<int>{4});
  CHECK_FALSE(dst->get("b")->has_value());

  std::ostringstream out;
  CHECK(export_skills(*src, out, {.tasks = {"missing"}}).error().code == ErrorCode::not_found);

  auto only_b = mem();
  std::istringstream all(export_text(*src));
  auto r = import_skills(*only_b, all, {.tasks = {"b"}});
  REQUIRE(r.ok());
  CHECK(r->records == 1);
  CHECK(r->skipped == 4);
  CHECK(only_b->tasks().value() == std::vector<TaskId>{"b"});
}

TEST_CASE("skill io: a malformed line names its line number and imports nothing", "[memory][io]") {
  auto src = sample();
  std::string text = export_text(*src);
  // Break the third record (line 4 after a blank line is inserted at 2).
  std::vector<std::string> lines;
  std::istringstream split(text);
  for (std::string l; std::getline(split, l);) lines.push_back(l);
  REQUIRE(lines.size() == 5);
  lines.insert(lines.begin() + 1, "");
  lines[3] = lines[3].substr(0, lines[3].size() / 2);
  std::string broken;
  for (const auto& l : lines) broken += l + "\n";

  auto dst = mem();
  std::istringstream in(broken);
  auto r = import_skills(*dst, in);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::parse_error);
  CHECK_THAT(r.error().message, Catch::StartsWith("line 4: "));
  CHECK(dst->tasks()->empty());

  SECTION("partial import keeps the good lines and lists the bad one") {
    std::istringstream again(broken);
    auto p = import_skills(*dst, again, {.partial = true});
    REQUIRE(p.ok());
    CHECK(p->records == 4);
    REQUIRE(p->problems.size() == 1);
    CHECK(p->problems[0].line == 4);
    CHECK(p->problems[0].error.code == ErrorCode::parse_error);
  }
}

TEST_CASE("skill io: bad records are typed errors", "[memory][io]") {
  auto dst = mem();
  auto import_one = [&](const std::string& line, ImportOptions o = {}) {
    std::istringstream in(line + "\n");
    return import_skills(*dst, in, o);
  };
  const std::string skill = to_json(make_skill("a", {"x"}));
  CHECK(import_one("[1,2]").error().code == ErrorCode::parse_error);
  CHECK(import_one(R"({"schema":"vireskill.skill_record/9","iteration":1,"skill":)" + skill + "}").error().code ==
        ErrorCode::version_mismatch);
  CHECK(import_one(R"({"schema":"vireskill.skill_record/1","skill":)" + skill + "}").error().code ==
        ErrorCode::parse_error);  // no iteration
  CHECK(import_one(R"({"schema":"vireskill.skill_record/1","iteration":0,"skill":)" + skill + "}").error().code ==
        ErrorCode::parse_error);
  CHECK(import_one(R"({"schema":"vireskill.skill_record/1","iteration":1,"trials":1,"successes":2,"skill":)" + skill +
                   "}")
            .error()
            .code == ErrorCode::parse_error);
  CHECK(import_one(R"({"schema":"vireskill.skill_record/1","iteration":1,"skill":{"task_id":"a","plan":[]}})")
            .error()
            .code == ErrorCode::parse_error);
  CHECK(import_one(skill, {.default_iteration = 0}).error().code == ErrorCode::invalid_argument);
  CHECK(dst->tasks()->empty());

  // A bare skill document goes in at default_iteration.
  auto bare = import_one(skill, {.default_iteration = 3});
  REQUIRE(bare.ok());
  CHECK(dst->history("a")->at(0).iterations == std::vector<int>{3});
  // Going back in iterations is refused before anything is written.
  std::istringstream two(R"({"schema":"vireskill.skill_record/1","iteration":5,"skill":)" + to_json(make_skill("c", {"y"})) +
                         "}\n" + R"({"schema":"vireskill.skill_record/1","iteration":2,"skill":)" +
                         to_json(make_skill("a", {"z"})) + "}\n");
  auto back = import_skills(*dst, two);
  REQUIRE_FALSE(back.ok());
  CHECK(back.error().code == ErrorCode::out_of_range);
  CHECK_THAT(back.error().message, Catch::StartsWith("line 2: "));
  CHECK_FALSE(dst->get("c")->has_value());
}

TEST_CASE("skill io: a damaged row fails the export unless partial, which writes the rest and lists it",
          "[memory][io]") {
  TempDir dir;
  const auto path = dir.file("damaged_row.db");
  {
    auto s = SqliteSkillStore::open({.path = path}).value();
    REQUIRE(s->put(make_skill("a", {"grasp the cup", "open gripper"}), 1).ok());
    REQUIRE(s->put(make_skill("b", {"push the drawer"}), 1).ok());
    REQUIRE(s->put(make_skill("b", {"pull the drawer"}), 2).ok());
  }
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, "UPDATE skill_versions SET plan_json = '[oops' WHERE task_id = 'b' AND version = 1",
                       nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  auto store = SqliteSkillStore::open({.path = path}).value();

  std::ostringstream all_or_nothing;
  auto strict = export_skills(*store, all_or_nothing);
  REQUIRE_FALSE(strict.ok());
  CHECK(strict.error().code == ErrorCode::corrupt_data);

  std::ostringstream out;
  auto r = export_skills(*store, out, {.partial = true});
  REQUIRE(r.ok());
  CHECK(r->records == 2);  // a@1 and b@2; b@1 unreadable
  CHECK(r->tasks == 2);
  REQUIRE(r->problems.size() == 1);
  CHECK(r->problems[0].task == "b");
  CHECK(r->problems[0].iteration == 1);
  CHECK(r->problems[0].error.code == ErrorCode::corrupt_data);

  // What was written imports as it is: the readable history survives.
  auto dst = mem();
  std::istringstream in(out.str());
  auto imported = import_skills(*dst, in);
  REQUIRE(imported.ok());
  CHECK(imported->records == 2);
  CHECK((*dst->get("b"))->plan.steps.front().instruction == "pull the drawer");
  CHECK(dst->get("a")->has_value());

  SECTION("a task that is asked for and has no skill is listed too") {
    std::ostringstream again;
    auto missing = export_skills(*store, again, {.tasks = {"a", "zzz"}, .partial = true});
    REQUIRE(missing.ok());
    CHECK(missing->records == 1);
    REQUIRE(missing->problems.size() == 1);
    CHECK(missing->problems[0].task == "zzz");
    CHECK(missing->problems[0].error.code == ErrorCode::not_found);
  }
}
