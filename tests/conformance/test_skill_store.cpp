// SkillStore conformance: the contract in include/vireskill/core/skill_store.hpp.
#include <catch2/catch.hpp>
#include <thread>

#include "conformance/fixtures.hpp"

using namespace vireskill;

namespace {
Skill make_skill(const std::string& task, const std::string& variant) {
  Skill s;
  s.task_id = task;
  s.task_description = "put the " + variant + " block on the plate";
  s.plan.steps = {{"grasp the " + variant + " block"}, {"move to 5cm on top of the plate"}, {"open gripper"}};
  s.code[{LmpKind::composer, s.plan.steps[0].instruction}] = "movable = parse_query_obj('gripper')\n# " + variant;
  s.provenance.planner = "test";
  s.provenance.strategy = "vireskill";
  return s;
}
}  // namespace

TEMPLATE_LIST_TEST_CASE("SkillStore: empty store", "[conformance][skill_store]", conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  auto got = store->get("nothing");
  REQUIRE(got.ok());
  CHECK_FALSE(got->has_value());
  REQUIRE(store->tasks().ok());
  CHECK(store->tasks()->empty());
  REQUIRE(store->history("nothing").ok());
  CHECK(store->history("nothing")->empty());
  REQUIRE(store->snapshot(3).ok());
  CHECK(store->snapshot(3)->empty());
}

TEMPLATE_LIST_TEST_CASE("SkillStore: put and get keep the skill intact", "[conformance][skill_store]",
                        conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  Skill s = make_skill("task/a", "red");
  s.provenance.round = 1;
  s.provenance.iteration = 2;
  s.provenance.seed = 77;
  auto v = store->put(s, 2);
  REQUIRE(v.ok());
  CHECK(v->version == 1);
  CHECK(v->iterations == std::vector<int>{2});
  CHECK(v->content_hash == s.content_hash());
  auto got = store->get("task/a");
  REQUIRE(got.ok());
  REQUIRE(got->has_value());
  CHECK(**got == s);
}

TEMPLATE_LIST_TEST_CASE("SkillStore: unchanged content records the iteration without a new version",
                        "[conformance][skill_store]", conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  const Skill s = make_skill("task/a", "red");
  REQUIRE(store->put(s, 1).ok());
  Skill replayed = s;
  replayed.provenance.iteration = 2;  // provenance does not make new content
  auto v = store->put(replayed, 2);
  REQUIRE(v.ok());
  CHECK(v->version == 1);
  CHECK(v->iterations == std::vector<int>{1, 2});
  auto h = store->history("task/a");
  REQUIRE(h.ok());
  CHECK(h->size() == 1);
  // Putting the same iteration again is idempotent.
  REQUIRE(store->put(s, 2).ok());
  CHECK(store->history("task/a")->front().iterations == std::vector<int>{1, 2});
}

TEMPLATE_LIST_TEST_CASE("SkillStore: snapshots follow Algorithm 1", "[conformance][skill_store]",
                        conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  const Skill a1 = make_skill("task/a", "red");
  const Skill a2 = make_skill("task/a", "green");
  const Skill b1 = make_skill("task/b", "blue");
  REQUIRE(store->put(a1, 1).ok());
  REQUIRE(store->put(b1, 4).ok());
  auto v2 = store->put(a2, 6);
  REQUIRE(v2.ok());
  CHECK(v2->version == 2);

  auto as_of = [&](const std::string& t, std::optional<int> k) {
    auto r = store->get(t, k);
    REQUIRE(r.ok());
    return *r;
  };
  CHECK_FALSE(as_of("task/a", 0).has_value());
  CHECK(*as_of("task/a", 1) == a1);
  CHECK(*as_of("task/a", 5) == a1);
  CHECK(*as_of("task/a", 6) == a2);
  CHECK(*as_of("task/a", 10) == a2);
  CHECK(*as_of("task/a", std::nullopt) == a2);
  CHECK_FALSE(as_of("task/b", 3).has_value());
  CHECK(*as_of("task/b", 4) == b1);

  auto snap3 = store->snapshot(3);
  REQUIRE(snap3.ok());
  REQUIRE(snap3->size() == 1);
  CHECK(snap3->front() == a1);
  auto snap6 = store->snapshot(6);
  REQUIRE(snap6.ok());
  REQUIRE(snap6->size() == 2);
  CHECK((*snap6)[0] == a2);  // ordered by task id
  CHECK((*snap6)[1] == b1);
  CHECK(*store->tasks() == std::vector<TaskId>{"task/a", "task/b"});

  auto h = store->history("task/a");
  REQUIRE(h.ok());
  REQUIRE(h->size() == 2);
  CHECK((*h)[0].version == 1);
  CHECK((*h)[1].version == 2);
  CHECK((*h)[1].iterations == std::vector<int>{6});
}

TEMPLATE_LIST_TEST_CASE("SkillStore: a different skill at the same iteration wins it, nothing is lost",
                        "[conformance][skill_store]", conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  const Skill a1 = make_skill("task/a", "red");
  const Skill a2 = make_skill("task/a", "green");
  REQUIRE(store->put(a1, 3).ok());
  REQUIRE(store->put(a2, 3).ok());
  CHECK(**store->get("task/a", 3) == a2);
  CHECK(store->history("task/a")->size() == 2);
}

TEMPLATE_LIST_TEST_CASE("SkillStore: bad arguments are typed errors", "[conformance][skill_store]",
                        conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  Skill s = make_skill("task/a", "red");
  CHECK(store->put(s, 0).error().code == ErrorCode::invalid_argument);
  Skill no_id = s;
  no_id.task_id.clear();
  CHECK(store->put(no_id, 1).error().code == ErrorCode::invalid_argument);
  Skill empty_plan = s;
  empty_plan.plan.steps.clear();
  CHECK(store->put(empty_plan, 1).error().code == ErrorCode::invalid_argument);
  REQUIRE(store->put(s, 5).ok());
  auto back = store->put(make_skill("task/a", "green"), 4);
  REQUIRE_FALSE(back.ok());
  CHECK(back.error().code == ErrorCode::out_of_range);
  CHECK(store->get("task/a", -1).error().code == ErrorCode::invalid_argument);
  CHECK(store->get("").error().code == ErrorCode::invalid_argument);
  // The failed puts changed nothing.
  CHECK(store->history("task/a")->size() == 1);
}

TEMPLATE_LIST_TEST_CASE("SkillStore: trial counters", "[conformance][skill_store]", conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  REQUIRE(store->put(make_skill("task/a", "red"), 1).ok());
  REQUIRE(store->record_trial("task/a", 1, true).ok());
  REQUIRE(store->record_trial("task/a", 1, false).ok());
  REQUIRE(store->record_trial("task/a", 1, true).ok());
  auto h = store->history("task/a");
  REQUIRE(h.ok());
  CHECK(h->front().trials == 3);
  CHECK(h->front().successes == 2);
  CHECK(store->record_trial("task/a", 2, true).error().code == ErrorCode::not_found);
  CHECK(store->record_trial("task/x", 1, true).error().code == ErrorCode::not_found);
}

TEMPLATE_LIST_TEST_CASE("SkillStore: a keyed trial counts once", "[conformance][skill_store]",
                        conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  REQUIRE(store->put(make_skill("task/a", "red"), 1).ok());
  REQUIRE(store->put(make_skill("task/a", "blue"), 2).ok());
  for (int pass = 0; pass < 3; ++pass) {  // a resumed evaluation records the same trials again
    REQUIRE(store->record_trial("task/a", 1, true, "seed:7").ok());
    REQUIRE(store->record_trial("task/a", 1, false, "seed:8").ok());
  }
  // The same key on another version is another trial.
  REQUIRE(store->record_trial("task/a", 2, true, "seed:7").ok());
  // Unkeyed trials always count.
  REQUIRE(store->record_trial("task/a", 1, true).ok());
  REQUIRE(store->record_trial("task/a", 1, true).ok());
  auto h = store->history("task/a");
  REQUIRE(h.ok());
  REQUIRE(h->size() == 2);
  CHECK((*h)[0].trials == 4);
  CHECK((*h)[0].successes == 3);
  CHECK((*h)[1].trials == 1);
  CHECK((*h)[1].successes == 1);
  CHECK(store->record_trial("task/a", 3, true, "seed:7").error().code == ErrorCode::not_found);
  CHECK(store->record_trial("task/a", 1, true, std::string(300, 'k')).error().code == ErrorCode::invalid_argument);
}

TEMPLATE_LIST_TEST_CASE("SkillStore: concurrent writers lose nothing", "[conformance][skill_store]",
                        conformance::SkillStoreFixtures) {
  TestType fx;
  auto store = fx.make();
  constexpr int kThreads = 4, kPerThread = 25;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 1; i <= kPerThread; ++i) {
        auto s = make_skill("task/" + std::to_string(t), "v" + std::to_string(i));
        if (!store->put(s, i).ok()) ++failures;
        if (!store->get("task/" + std::to_string(t)).ok()) ++failures;
      }
    });
  for (auto& th : threads) th.join();
  CHECK(failures == 0);
  for (int t = 0; t < kThreads; ++t) {
    auto h = store->history("task/" + std::to_string(t));
    REQUIRE(h.ok());
    CHECK(h->size() == kPerThread);
    CHECK(**store->get("task/" + std::to_string(t)) == make_skill("task/" + std::to_string(t), "v25"));
  }
}
