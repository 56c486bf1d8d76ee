// The trainer counts every model request of an iteration, failed ones and
// code repairs included, and its counts equal the call log's.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "vireskill/loop/trainer.hpp"
#include "vireskill/models/call_log.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::loop;
using namespace vireskill::testing;

namespace {
FakeSceneConfig scene() {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  return cfg;
}
bool is(const ChatRequest& r, const char* phase) { return r.phase == phase; }
// The query of a program prompt: its last "# Query:" line (the few-shot examples have others).
bool asks_for(const ChatRequest& r, const std::string& query_start) {
  const std::string& p = r.messages.back().content;
  const auto at = p.rfind("# Query: ");
  return at != std::string::npos && p.compare(at + 9, query_start.size(), query_start) == 0;
}
}  // namespace

TEST_CASE("Trainer: usage counts every model request, equal to the call log", "[loop][trainer][usage]") {
  ScriptedModel brain;
  const std::string good = "movable = parse_query_obj('gripper')\nexecute(movable)\n";
  // Plans: two lines; then a repair with a third line that makes the rollout succeed.
  brain.when([](const ChatRequest& r) { return is(r, "plan"); },
             {"composer(\"grasp the red block\")\ncomposer(\"open gripper\")\n# done\n"})
      .when([](const ChatRequest& r) { return is(r, "replan"); },
            {"composer(\"grasp the red block\")\ncomposer(\"move to the plate\")\ncomposer(\"open gripper\")\n# done\n"})
      // The first program written for "grasp" does not compile: one repair call.
      .when([](const ChatRequest& r) { return is(r, "compose") && asks_for(r, "grasp"); },
            {"while True:\n    pass\n", good})
      .when([](const ChatRequest& r) { return is(r, "repair_code"); }, {"```python\n" + good + "```"})
      // "move to the plate" fails once at the endpoint (counted, then the iteration errors).
      .fail_when([](const ChatRequest& r) { return is(r, "compose") && asks_for(r, "move to"); },
                 make_error(ErrorCode::model_unavailable, "HTTP 503"))
      .when([](const ChatRequest& r) { return is(r, "compose"); }, {good});
  auto log = CallLog::in_memory();
  RecordingModel recorded(brain, log);
  std::shared_ptr<LanguageModel> model(&recorded, [](LanguageModel*) {});
  auto planner = planning::LlmPlanner::create(model);
  REQUIRE(planner.ok());
  RecordingExecutor executor;  // scripted: resolves each step's composer program through the planner
  executor.set_outcome([](const Skill& s, const Task&, std::uint64_t) { return s.plan.steps.size() == 3; });
  RecordingReflector reflector;
  InMemorySkillStore store;
  LoopComponents parts{planner->get(), &executor, &store,
                       []() -> Result<std::unique_ptr<Environment>> { return std::make_unique<FakeEnvironment>(scene()); }};
  Strategy strategy{"vireskill", FailureResponse::reflect_and_replan, &reflector, {}, true};
  Trainer trainer(parts, strategy, TrainerOptions{.rounds = 1, .iterations_per_round = 4, .seed = 3});
  auto r = trainer.run({Task{"t/block", "put the red block on the plate", "test", "g", {}}});
  REQUIRE(r.ok());

  // The call log, by phase.
  std::map<std::string, int> logged, logged_failed;
  for (const auto& line : log->lines()) {
    const auto j = nlohmann::json::parse(line);
    ++logged[j.at("phase").get<std::string>()];
    if (!j.at("error").is_null()) ++logged_failed[j.at("phase").get<std::string>()];
  }
  std::map<std::string, int> counted, counted_failed;
  for (const auto& rec : r->records)
    for (const auto& [phase, u] : rec.usage) {
      counted[phase] += u.calls;
      if (u.failed) counted_failed[phase] += u.failed;
    }
  CHECK(counted == logged);
  CHECK(counted_failed == logged_failed);
  // What the script makes happen, so the test cannot pass by counting nothing.
  CHECK(logged["plan"] == 1);
  CHECK(logged["repair_code"] == 1);
  CHECK(logged_failed["compose"] >= 1);
  CHECK(logged["replan"] >= 1);
  // The iteration whose code generation failed still reports its calls.
  const auto failed = std::find_if(r->records.begin(), r->records.end(), [](const IterationRecord& x) {
    return x.usage.count("compose") && x.usage.at("compose").failed > 0;
  });
  REQUIRE(failed != r->records.end());
  CHECK_FALSE(failed->success);
}

TEST_CASE("UsageMeter: a wrapping model is counted once; failures count as calls", "[loop][usage]") {
  ScriptedModel inner;
  inner.when([](const ChatRequest& r) { return is(r, "ok"); }, {"fine"})
      .fail_when([](const ChatRequest& r) { return is(r, "bad"); }, make_error(ErrorCode::rate_limited, "429"));
  RecordingModel outer(inner, CallLog::in_memory());
  auto meter = std::make_shared<UsageMeter>();
  ChatRequest q;
  q.messages = {{"user", "hi", {}}};
  q.control.usage = meter;
  q.phase = "ok";
  REQUIRE(outer.complete(q).ok());
  q.phase = "bad";
  REQUIRE_FALSE(outer.complete(q).ok());
  const auto t = meter->totals();
  REQUIRE(t.size() == 2);
  CHECK(t.at("ok").calls == 1);
  CHECK(t.at("ok").failed == 0);
  CHECK(t.at("ok").completion_tokens > 0);
  CHECK(t.at("bad").calls == 1);
  CHECK(t.at("bad").failed == 1);
  CHECK(meter->calls() == 2);
  // A call refused before it reaches the model (a cancelled control) is not a model call.
  std::stop_source stop;
  stop.request_stop();
  q.control.stop = stop.get_token();
  CHECK(outer.complete(q).error().code == ErrorCode::cancelled);
  CHECK(meter->calls() == 2);
}
