// Retriever: formula (R) checked against a brute-force reference, rules,
// options and embedding storage.
#include <catch2/catch.hpp>

#include "support/cosine.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <random>
#include <set>

#include "memory_test_support.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::TempDir;

namespace {

// Wraps a LexicalEmbedder, counts texts, and can pose under another name.
class CountingEmbedder final : public Embedder {
 public:
  explicit CountingEmbedder(LexicalEmbedderOptions o = {}, std::string name = "")
      : inner_(LexicalEmbedder::create(o).value()), name_(std::move(name)) {}
  std::string name() const override { return name_.empty() ? inner_->name() : name_; }
  int dimension() const override { return inner_->dimension(); }
  std::size_t texts = 0;

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> t) override {
    texts += t.size();
    return inner_->embed(t);
  }

 private:
  std::unique_ptr<LexicalEmbedder> inner_;
  std::string name_;
};

using test_support::cosine;

struct RefHit {
  std::string task;
  RetrievalRule rule;
  double score;
};

// Formula (R) written out directly from the paper, O(everything).
std::vector<RefHit> reference(const std::vector<Skill>& skills, const RetrievalQuery& q, const LexicalEmbedder& e) {
  const auto qd = e.embed_one(q.task_description);
  std::vector<std::pair<double, std::string>> by_task, by_line;
  for (const auto& s : skills) {
    const bool own = s.task_id == q.task_id;
    if ((own && q.exclude_current_task) || (!own && !q.skill_transfer)) continue;
    by_task.emplace_back(cosine(qd, e.embed_one(s.task_description)), s.task_id);
    if (!q.failed_plan.steps.empty()) {
      double sum = 0;
      for (const auto& d : q.failed_plan.steps) {
        double best = -2;
        for (const auto& dj : s.plan.steps)
          best = std::max(best, cosine(e.embed_one(d.instruction), e.embed_one(dj.instruction)));
        sum += best;
      }
      by_line.emplace_back(sum / double(q.failed_plan.steps.size()), s.task_id);
    }
  }
  auto order = [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; };
  std::sort(by_task.begin(), by_task.end(), order);
  std::sort(by_line.begin(), by_line.end(), order);
  std::vector<RefHit> out;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < by_task.size() && i < std::size_t((q.k + 1) / 2); ++i)
    if (by_task[i].first >= q.task_threshold) {
      out.push_back({by_task[i].second, RetrievalRule::task_similarity, by_task[i].first});
      seen.insert(by_task[i].second);
    }
  for (std::size_t i = 0; i < by_line.size() && i < std::size_t(q.k / 2); ++i)
    if (!seen.count(by_line[i].second)) out.push_back({by_line[i].second, RetrievalRule::line_similarity, by_line[i].first});
  return out;
}

const std::vector<std::string> kColours = {"red", "blue", "green", "yellow", "black"};
const std::vector<std::string> kObjects = {"cup", "bowl", "block", "plate", "sponge", "mug"};
const std::vector<std::string> kPlaces = {"basket", "drawer", "tray", "shelf", "box"};

Skill random_skill(std::mt19937& rng, int i) {
  auto pick = [&](const std::vector<std::string>& v) { return v[rng() % v.size()]; };
  const std::string obj = pick(kColours) + " " + pick(kObjects), place = pick(kPlaces);
  std::vector<std::string> lines = {"grasp the " + obj, "move the " + obj + " above the " + place, "open gripper"};
  if (rng() % 2) lines.insert(lines.begin(), "open the " + place);
  if (rng() % 3 == 0) lines.push_back("close the " + place);
  return make_skill("task/" + std::to_string(i), lines, "put the " + obj + " in the " + place);
}

}  // namespace

TEST_CASE("retriever: matches a brute-force formula (R) on random memories", "[memory][retriever]") {
  auto store = SqliteSkillStore::open({.path = ":memory:"}).value();
  auto lex = LexicalEmbedder::create().value();
  std::mt19937 rng(7);
  std::vector<Skill> skills;
  for (int i = 0; i < 60; ++i) {
    skills.push_back(random_skill(rng, i));
    REQUIRE(store->put(skills.back(), 1).ok());
  }
  auto retriever = Retriever::create(*store, *lex);
  REQUIRE(retriever.ok());
  CHECK((*retriever)->size() == 60);
  for (int trial = 0; trial < 25; ++trial) {
    const Skill failed = random_skill(rng, 1000 + trial);
    RetrievalQuery q{.task_id = skills[trial].task_id,
                     .task_description = failed.task_description,
                     .failed_plan = failed.plan,
                     .k = 2 + trial % 5,
                     .task_threshold = trial % 2 ? 0.5 : 0.3,
                     .exclude_current_task = trial % 3 == 0,
                     .skill_transfer = trial % 7 != 0};
    auto hits = (*retriever)->retrieve(q);
    REQUIRE(hits.ok());
    const auto expected = reference(skills, q, *lex);
    INFO("trial " << trial);
    REQUIRE(hits->size() == expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      CHECK((*hits)[i].skill->task_id == expected[i].task);
      CHECK((*hits)[i].rule == expected[i].rule);
      CHECK((*hits)[i].score == Approx(expected[i].score).margin(1e-4));
    }
  }
}

TEST_CASE("retriever: the two rules, the threshold and deduplication", "[memory][retriever]") {
  auto store = SqliteSkillStore::open({.path = ":memory:"}).value();
  auto lex = LexicalEmbedder::create().value();
  REQUIRE(store->put(make_skill("cup", {"grasp the blue cup", "open gripper"}, "put the blue cup in the basket"), 1).ok());
  REQUIRE(store->put(make_skill("drawer", {"grasp the drawer handle", "pull the drawer handle backwards"},
                                "open the top drawer of the cabinet"), 1).ok());
  REQUIRE(store->put(make_skill("stack", {"grasp the red block", "move above the green block", "open gripper"},
                                "stack the red block on the green block"), 1).ok());
  auto r = Retriever::create(*store, *lex).value();

  SECTION("task rule only: similar description above the threshold") {
    auto hits = r->retrieve({.task_description = "put the blue cup in the tray", .k = 2});
    REQUIRE(hits.ok());
    REQUIRE(hits->size() == 1);
    CHECK((*hits)[0].skill->task_id == "cup");
    CHECK((*hits)[0].rule == RetrievalRule::task_similarity);
    CHECK((*hits)[0].score >= 0.5);
    CHECK((*hits)[0].score == Approx((*hits)[0].task_score));
  }
  SECTION("a threshold of -1 keeps dissimilar tasks") {
    auto hits = r->retrieve({.task_description = "put the blue cup in the tray", .k = 6, .task_threshold = -1.0});
    REQUIRE(hits->size() == 3);
    CHECK((*hits)[0].score >= (*hits)[1].score);
    CHECK((*hits)[1].score >= (*hits)[2].score);
  }
  SECTION("line rule: a different task with matching plan lines") {
    Plan failed{{{"grasp the red block"}, {"move above the blue block"}, {"open gripper"}}};
    auto hits = r->retrieve({.task_description = "clean the table", .failed_plan = failed, .k = 2});
    REQUIRE(hits->size() == 1);
    CHECK((*hits)[0].skill->task_id == "stack");
    CHECK((*hits)[0].rule == RetrievalRule::line_similarity);
    CHECK((*hits)[0].line_score == Approx((*hits)[0].score));
    CHECK((*hits)[0].score > 0.8);
  }
  SECTION("a task selected by both rules appears once, under the task rule") {
    Plan failed{{{"grasp the blue cup"}, {"open gripper"}}};
    auto hits = r->retrieve({.task_description = "put the blue cup in the basket", .failed_plan = failed, .k = 2});
    REQUIRE(hits->size() == 1);
    CHECK((*hits)[0].skill->task_id == "cup");
    CHECK((*hits)[0].rule == RetrievalRule::task_similarity);
    CHECK((*hits)[0].line_score == Approx(1.0).margin(1e-5));
  }
  SECTION("exclude the current task; without skill transfer only the own task") {
    Plan failed{{{"grasp the blue cup"}, {"open gripper"}}};
    auto excl = r->retrieve({.task_id = "cup", .task_description = "put the blue cup in the basket",
                             .failed_plan = failed, .k = 4, .exclude_current_task = true});
    REQUIRE(excl.ok());
    for (const auto& h : *excl) CHECK(h.skill->task_id != "cup");
    CHECK_FALSE(excl->empty());
    auto own = r->retrieve({.task_id = "drawer", .task_description = "put the blue cup in the basket",
                            .failed_plan = failed, .k = 4, .skill_transfer = false});
    REQUIRE(own.ok());
    REQUIRE(own->size() == 1);  // below the threshold by task, but the line rule keeps its own skill
    CHECK((*own)[0].skill->task_id == "drawer");
    auto none = r->retrieve({.task_id = "drawer", .task_description = "x", .k = 4, .exclude_current_task = true,
                             .skill_transfer = false});
    CHECK(none->empty());
  }
  SECTION("planner examples keep the rule and score") {
    auto hits = r->retrieve({.task_description = "put the blue cup in the tray", .k = 2}).value();
    auto ex = to_examples(hits);
    REQUIRE(ex.size() == 1);
    CHECK(ex[0].skill.task_id == "cup");
    CHECK(ex[0].rule == RetrievalRule::task_similarity);
    CHECK(ex[0].score == hits[0].score);
  }
  SECTION("bad queries") {
    CHECK(r->retrieve({.task_description = "x", .k = -1}).error().code == ErrorCode::invalid_argument);
    CHECK(r->retrieve({.task_description = "x", .task_threshold = 2.0}).error().code == ErrorCode::invalid_argument);
    CHECK(r->retrieve({.task_description = "x", .task_threshold = NAN}).error().code == ErrorCode::invalid_argument);
    CHECK(r->retrieve({.task_description = "x", .exclude_current_task = true}).error().code ==
          ErrorCode::invalid_argument);
    CHECK(r->retrieve({.task_description = "x", .k = 0})->empty());
  }
}

TEST_CASE("retriever: refresh_task picks up a new version", "[memory][retriever]") {
  auto store = SqliteSkillStore::open({.path = ":memory:"}).value();
  auto lex = LexicalEmbedder::create().value();
  REQUIRE(store->put(make_skill("a", {"grasp the cup"}, "put the cup in the sink"), 1).ok());
  auto r = Retriever::create(*store, *lex).value();
  REQUIRE(store->put(make_skill("a", {"grasp the mug", "open gripper"}, "put the cup in the sink"), 2).ok());
  REQUIRE(store->put(make_skill("b", {"wipe the table"}, "wipe the table"), 1).ok());
  CHECK(r->size() == 1);  // the index does not follow the store by itself
  REQUIRE(r->refresh_task("a").ok());
  REQUIRE(r->refresh_task("b").ok());
  CHECK(r->size() == 2);
  auto hits = r->retrieve({.task_description = "put the cup in the sink", .k = 1}).value();
  REQUIRE(hits.size() == 1);
  CHECK(hits[0].skill->plan.steps.size() == 2);
  REQUIRE(r->refresh_task("unknown").ok());
  CHECK(r->size() == 2);
}

TEST_CASE("retriever: stored embeddings are reused, never mixed across embedders", "[memory][retriever]") {
  TempDir dir;
  const auto path = dir.file("m.db");
  std::size_t first_texts = 0;
  {
    auto store = SqliteSkillStore::open({.path = path}).value();
    for (int i = 0; i < 10; ++i)
      REQUIRE(store->put(make_skill("t" + std::to_string(i), {"grasp item " + std::to_string(i), "open gripper"},
                                    "put item " + std::to_string(i) + " away"), 1).ok());
    CountingEmbedder e;
    auto r = Retriever::create(*store, e, {.cache = store.get()});
    REQUIRE(r.ok());
    first_texts = e.texts;
    CHECK(first_texts == 10 + 11);  // 10 descriptions + 11 distinct lines
  }
  auto store = SqliteSkillStore::open({.path = path}).value();
  SECTION("same embedder in a new process: nothing re-embedded") {
    CountingEmbedder e;
    auto r = Retriever::create(*store, e, {.cache = store.get()});
    REQUIRE(r.ok());
    CHECK(e.texts == 0);
    auto hits = (*r)->retrieve({.task_description = "put item 3 away", .k = 1});
    REQUIRE(hits.ok());
    CHECK(hits->at(0).skill->task_id == "t3");
    CHECK(e.texts == 1);  // only the query
  }
  SECTION("another embedder re-embeds and is stored beside the first") {
    CountingEmbedder e({.dimension = 128});
    auto r = Retriever::create(*store, e, {.cache = store.get()});
    REQUIRE(r.ok());
    CHECK(e.texts == first_texts);
    CHECK(store->embedders()->size() == 2);
  }
  SECTION("another embedder with require_stored fails clearly") {
    CountingEmbedder e({.dimension = 128});
    auto r = Retriever::create(*store, e,
                               {.cache = store.get(), .missing_vectors = RetrieverOptions::MissingVectors::require_stored});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::version_mismatch);
    CHECK_THAT(r.error().message, Catch::Contains("lexical-v1:d=256"));
  }
  SECTION("an embedder reusing a stored name with another dimension is refused") {
    CountingEmbedder impostor({.dimension = 128}, LexicalEmbedder::create().value()->name());
    auto r = Retriever::create(*store, impostor, {.cache = store.get()});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::version_mismatch);
    CHECK_THAT(r.error().message, Catch::Contains("dimension"));
  }
}

TEST_CASE("retriever: other tasks as of an iteration, own task latest", "[memory][retriever]") {
  auto store = SqliteSkillStore::open({.path = ":memory:"}).value();
  auto lex = LexicalEmbedder::create().value();
  const std::string desc = "put the blue cup in the basket";
  // Task "other": v1 at iterations 1-2, v2 from 3 (3 lines), v3 replaced at its own iteration 5.
  REQUIRE(store->put(make_skill("other", {"grasp the blue cup"}, desc), 1).ok());
  REQUIRE(store->put(make_skill("other", {"grasp the blue cup", "lift", "open gripper"}, desc), 3).ok());
  REQUIRE(store->put(make_skill("other", {"grasp the red cup"}, desc), 5).ok());
  REQUIRE(store->put(make_skill("other", {"grasp the green cup", "open gripper"}, desc), 5).ok());
  // Task "late" only has a skill from iteration 4.
  REQUIRE(store->put(make_skill("late", {"grasp the blue mug"}, desc), 4).ok());
  // The own task's latest is used whatever the iteration.
  REQUIRE(store->put(make_skill("own", {"a"}, desc), 1).ok());
  REQUIRE(store->put(make_skill("own", {"a", "b"}, desc), 9).ok());
  auto r = Retriever::create(*store, *lex).value();
  CHECK(r->size() == 3);

  auto lines_of = [&](std::optional<int> k) {
    auto hits = r->retrieve({.task_id = "own", .task_description = desc, .k = 6, .other_tasks_as_of = k}).value();
    std::map<std::string, std::size_t> out;
    for (const auto& h : hits) out[h.skill->task_id] = h.skill->plan.steps.size();
    return out;
  };
  CHECK(lines_of(1) == std::map<std::string, std::size_t>{{"other", 1}, {"own", 2}});
  CHECK(lines_of(2) == std::map<std::string, std::size_t>{{"other", 1}, {"own", 2}});
  CHECK(lines_of(4) == std::map<std::string, std::size_t>{{"late", 1}, {"other", 3}, {"own", 2}});
  CHECK(lines_of(5) == std::map<std::string, std::size_t>{{"late", 1}, {"other", 2}, {"own", 2}});
  CHECK(lines_of(std::nullopt) == std::map<std::string, std::size_t>{{"late", 1}, {"other", 2}, {"own", 2}});
  CHECK(lines_of(0) == std::map<std::string, std::size_t>{{"own", 2}});
  auto v5 = r->retrieve({.task_id = "own", .task_description = desc, .k = 6, .other_tasks_as_of = 5}).value();
  for (const auto& h : v5)
    if (h.skill->task_id == "other") CHECK(h.skill->plan.steps[0].instruction == "grasp the green cup");
}

TEST_CASE("retriever: the compressed description screen gives the exact index's hits", "[memory][retriever]") {
  auto store = SqliteSkillStore::open({.path = ":memory:"}).value();
  auto lex = LexicalEmbedder::create().value();
  std::mt19937 rng(11);
  for (int i = 0; i < 300; ++i) REQUIRE(store->put(random_skill(rng, i), 1).ok());
  auto exact = Retriever::create(*store, *lex).value();
  auto compressed = Retriever::create(*store, *lex, {.compressed_descriptions = true}).value();
  int hits_seen = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Skill failed = random_skill(rng, 5000 + trial);
    // Thresholds from "everything passes" to "almost nothing does", where the screen must keep
    // every row that can reach the threshold and nothing else changes.
    const double thresholds[] = {-1.0, 0.0, 0.3, 0.5, 0.7, 0.9, 0.99};
    RetrievalQuery q{.task_id = "task/" + std::to_string(trial % 300),
                     .task_description = failed.task_description,
                     .failed_plan = trial % 4 == 0 ? Plan{} : failed.plan,
                     .k = 1 + trial % 8,
                     .task_threshold = thresholds[trial % 7],
                     .exclude_current_task = trial % 3 == 0};
    auto a = exact->retrieve(q);
    auto b = compressed->retrieve(q);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    INFO("trial " << trial << ", threshold " << q.task_threshold);
    REQUIRE(a->size() == b->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
      CHECK((*a)[i].skill->task_id == (*b)[i].skill->task_id);
      CHECK((*a)[i].rule == (*b)[i].rule);
      CHECK((*a)[i].score == (*b)[i].score);  // the same kernel: bit-identical
      CHECK((*a)[i].task_score == (*b)[i].task_score);
      CHECK((*a)[i].line_score == (*b)[i].line_score);
    }
    hits_seen += static_cast<int>(a->size());
  }
  CHECK(hits_seen > 300);  // the comparison had hits to compare
}
