// The loop's example source over the real Retriever (formula R) and LexicalEmbedder.
#include <catch2/catch.hpp>
#include <set>

#include "vireskill/loop/retrieval_source.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::loop;

namespace {
Skill skill(const std::string& id, const std::string& description, const std::string& item) {
  Skill s;
  s.task_id = id;
  s.task_description = description;
  s.plan.steps = {{"grasp the " + item}, {"move to 10cm on top of the basket"}, {"open gripper"}};
  return s;
}
}  // namespace

TEST_CASE("retriever_examples feeds formula R into the loop, with and without transfer", "[loop][retrieval]") {
  testing::InMemorySkillStore store;
  REQUIRE(store.put(skill("a", "pick up the red block and place it in the basket", "red block"), 1).ok());
  REQUIRE(store.put(skill("b", "pick up the green can and place it in the basket", "green can"), 6).ok());
  auto embedder = LexicalEmbedder::create();
  REQUIRE(embedder.ok());
  auto retriever = Retriever::create(store, **embedder);
  REQUIRE(retriever.ok());
  ExampleSource source = retriever_examples(**retriever, 4);

  const Task task{"c", "pick up the yellow bottle and place it in the basket", "test", "object", {}};
  const Plan failed{{{"grasp the yellow bottle"}, {"move to 10cm on top of the basket"}, {"open gripper"}}};
  RetrievalRequest req{&task, &failed, true, std::nullopt};
  auto all = source(req);
  REQUIRE(all.ok());
  std::set<TaskId> ids;
  for (const auto& e : *all) ids.insert(e.skill.task_id);
  CHECK(ids == std::set<TaskId>{"a", "b"});

  // As of iteration 5, task b's skill (stored at 6) is not visible.
  req.other_tasks_as_of = 5;
  auto early = source(req);
  REQUIRE(early.ok());
  for (const auto& e : *early) CHECK(e.skill.task_id == "a");
  CHECK_FALSE(early->empty());

  // Without transfer nothing comes from other tasks.
  req.transfer = false;
  req.other_tasks_as_of.reset();
  auto none = source(req);
  REQUIRE(none.ok());
  CHECK(none->empty());

  RetrievalRequest bad{nullptr, nullptr, true, std::nullopt};
  CHECK(source(bad).error().code == ErrorCode::invalid_argument);
}
