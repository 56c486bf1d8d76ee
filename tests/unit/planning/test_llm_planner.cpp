// LlmPlanner with ScriptedModel: what the prompts contain, how replies are
// cleaned and checked, the one compile repair, the repair prompts chosen by
// diagnosis, usage by phase, template overrides, the few-shot examples
// against the real VoxPoser API, and generation through the VoxelExecutor.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include <unistd.h>

#include "vireskill/core/plan_line.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/testing/testing.hpp"
#include "planning_test_support.hpp"

using namespace vireskill;
using namespace vireskill::planning;
using namespace planning_test;
using vireskill::testing::FakeEnvironment;
using vireskill::testing::ScriptedModel;

namespace {

Task cup_task() { return Task{"demo/cup", "put the red block in the basket", "test", "g", {}}; }

PlanContext scene_context() {
  PlanContext c;
  c.object_names = {"red block", "basket", "green can"};
  return c;
}

RetrievedExample example(std::string description, std::vector<std::string> lines, double score) {
  RetrievedExample e;
  e.skill.task_id = "ex/" + description;
  e.skill.task_description = std::move(description);
  for (auto& l : lines) e.skill.plan.steps.push_back({std::move(l)});
  e.score = score;
  return e;
}

const char* kGoodPlan =
    "composer(\"grasp the red block\")\n"
    "composer(\"back to default pose\")\n"
    "composer(\"move to 10cm on top of the basket\")\n"
    "composer(\"open gripper\")\n"
    "# done\n";

Plan plan_of(std::initializer_list<const char*> lines) {
  Plan p;
  for (const char* l : lines) p.steps.push_back({l});
  return p;
}

}  // namespace

TEST_CASE("llm planner: create checks its arguments, name and prompt version", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  CHECK(LlmPlanner::create(nullptr).error().code == ErrorCode::invalid_argument);
  LlmPlannerConfig bad;
  bad.temperature = std::nan("");
  CHECK(LlmPlanner::create(model, bad).error().code == ErrorCode::invalid_argument);
  bad = {};
  bad.max_plan_lines = 0;
  CHECK(LlmPlanner::create(model, bad).error().code == ErrorCode::invalid_argument);
  bad = {};
  bad.stop = {"a", "b", "c", "d", "e"};
  CHECK(LlmPlanner::create(model, bad).error().code == ErrorCode::invalid_argument);

  auto p = make_planner(model);
  CHECK(p->name() == "llm:scripted");
  CHECK(p->prompt_version() == std::string(LlmPlanner::kPromptVersion));
  CHECK(p->prompt_version() == "vireskill-prompts/2");
  LlmPlannerConfig named;
  named.model = "gpt-4.1-mini";
  CHECK(make_planner(model, named)->name() == "llm:gpt-4.1-mini");
  // Planners without prompts report none.
  vireskill::testing::RecordingPlanner recording;
  CHECK(recording.prompt_version().empty());
  vireskill::testing::RecordingPlanner wrapping(p.get());
  CHECK(wrapping.prompt_version() == p->prompt_version());
}

TEST_CASE("llm planner: every built-in template is embedded, states the axes and ends with its query",
          "[planning][llm]") {
  auto p = make_planner(std::make_shared<ScriptedModel>());
  REQUIRE(LlmPlanner::template_names().size() == 11);
  for (std::string_view name : LlmPlanner::template_names()) {
    INFO(name);
    const std::string text(LlmPlanner::builtin_template(name));
    REQUIRE_FALSE(text.empty());
    CHECK(p->template_text(name) == text);
    if (name == "repair_code") {
      CHECK(text.find("{{error}}") != std::string::npos);
      continue;
    }
    CHECK(text.find("x runs from the back of the table to the front, y from left to right, z from the table upwards") !=
          std::string::npos);
    CHECK(text.find("objects = {{objects}}") != std::string::npos);
    const bool repair = name.substr(0, 7) == "repair_";
    CHECK(text.find(repair ? "# Query: {{task}}.\n" : "# Query: {{query}}.\n") != std::string::npos);
    if (repair || name == "planner") CHECK(text.find("{{examples}}") != std::string::npos);
    // Few-shot examples in the # Query: format (one worked repair in the repair prompts).
    CHECK(examples_of(text).size() >= (repair ? 1u : 2u));
  }
  CHECK(LlmPlanner::builtin_template("no_such_template").empty());
  CHECK(p->template_text("no_such_template").empty());
}

TEST_CASE("llm planner: the planner's few-shot examples are valid plans in the line vocabulary", "[planning][llm]") {
  const auto examples = examples_of(std::string(LlmPlanner::builtin_template("planner")));
  REQUIRE(examples.size() >= 5);
  for (const auto& ex : examples) {
    INFO(ex.query);
    auto model = std::make_shared<ScriptedModel>();
    model->otherwise(ex.code);
    auto p = make_planner(model);
    PlanContext ctx;
    ctx.object_names = ex.objects;
    auto r = p->plan(Task{"t", ex.query, "", "", {}}, ctx);
    REQUIRE(r);
    CHECK_FALSE(r->plan.steps.empty());
    for (const auto& s : r->plan.steps) {
      CHECK(parse_plan_line(s.instruction).kind != PlanLine::Kind::other);
      // Every object a line names is in the example's objects.
      const PlanLine pl = parse_plan_line(s.instruction);
      if (!pl.object.empty()) CHECK(resolve_object(pl.object, ex.objects).has_value());
      if (!pl.target.empty()) CHECK(resolve_object(pl.target, ex.objects).has_value());
    }
  }
}

TEST_CASE("llm planner: the plan prompt holds the objects, the query and the retrieved examples", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  LlmPlannerConfig cfg;
  cfg.max_examples = 2;
  auto p = make_planner(model, cfg);
  PlanContext ctx = scene_context();
  ctx.seed = 42;
  ctx.examples = {example("put the blue can in the bin", {"grasp the blue can", "open gripper"}, 0.6),
                  example("put the yellow cube in the basket", {"grasp the yellow cube", "move into the basket",
                                                                 "open gripper"},
                          0.9),
                  example("stack the two plates", {"grasp the top plate"}, 0.3)};
  auto r = p->plan(cup_task(), ctx);
  REQUIRE(r);
  CHECK(r->plan == plan_of({"grasp the red block", "back to default pose", "move to 10cm on top of the basket",
                            "open gripper"}));
  REQUIRE(model->call_count() == 1);
  const ChatRequest req = model->requests()[0];
  CHECK(req.phase == "plan");
  CHECK(req.temperature == 0.0);
  CHECK(req.seed == std::optional<std::uint64_t>(42));
  CHECK(req.stop == std::vector<std::string>{"# Query: ", "objects ="});
  REQUIRE(req.messages.size() == 2);
  CHECK(req.messages[0].role == "system");
  const std::string& prompt = req.messages[1].content;
  // The task comes last, after the objects of this scene.
  CHECK(ends_with(prompt, "objects = ['red block', 'basket', 'green can']\n# Query: put the red block in the basket.\n"));
  // Two examples (max_examples), most similar first, in the # Query: format with their plan lines.
  const auto yellow = prompt.find("# Query: put the yellow cube in the basket.\ncomposer(\"grasp the yellow cube\")\n"
                                  "composer(\"move into the basket\")\ncomposer(\"open gripper\")\n# done\n");
  const auto blue = prompt.find("# Query: put the blue can in the bin.\ncomposer(\"grasp the blue can\")\n");
  REQUIRE(yellow != std::string::npos);
  REQUIRE(blue != std::string::npos);
  CHECK(yellow < blue);
  CHECK(prompt.find("stack the two plates") == std::string::npos);
  // The examples come after the built-in few-shot and before the query.
  CHECK(prompt.find("# Query: put the green block in the yellow bowl.") < yellow);
  CHECK(blue < prompt.rfind("objects = ['red block'"));
  CHECK(r->usage.count("plan") == 1);
  CHECK(r->usage.at("plan").calls == 1);

  // Without examples the prompt has none; a character bound drops the ones that do not fit.
  model->clear_requests();
  REQUIRE(p->plan(cup_task(), scene_context()));
  CHECK(model->requests()[0].messages[1].content.find("from the skill memory") == std::string::npos);
  LlmPlannerConfig tight;
  tight.max_example_chars = 60;  // only the 53 characters of "short one" fit
  auto small = make_planner(model, tight);
  model->clear_requests();
  ctx.examples.push_back(example("short one", {"grasp the cup"}, 0.1));
  REQUIRE(small->plan(cup_task(), ctx));
  const std::string bounded = model->requests()[0].messages[1].content;
  CHECK(bounded.find("# Query: short one.") != std::string::npos);
  CHECK(bounded.find("yellow cube") == std::string::npos);
  CHECK(bounded.find("blue can") == std::string::npos);
  CHECK(bounded.find("two plates") == std::string::npos);
}

TEST_CASE("llm planner: a retry's fresh plan is not the identical request (temperature and seed)", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  LlmPlannerConfig cfg;
  cfg.retry_temperature = 0.8;
  auto p = make_planner(model, cfg);
  PlanContext first = scene_context();
  first.seed = 1;
  PlanContext retry = first;
  retry.attempt = 2;  // Retry's second fresh plan
  retry.seed = 2;
  REQUIRE(p->plan(cup_task(), first));
  REQUIRE(p->plan(cup_task(), retry));
  const auto reqs = model->requests();
  REQUIRE(reqs.size() == 2);
  CHECK(reqs[0].temperature == 0.0);
  CHECK(reqs[1].temperature == 0.8);
  CHECK(reqs[1].seed == std::optional<std::uint64_t>(2));
  LlmPlannerConfig bad;
  bad.retry_temperature = -1;
  CHECK(LlmPlanner::create(model, bad).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("llm planner: plan replies are cleaned: fences, bare lines, list markers, # done", "[planning][llm]") {
  const Plan expected = plan_of({"grasp the red block", "move to 10cm on top of the basket", "open gripper"});
  const std::vector<std::string> replies = {
      "```python\ncomposer(\"grasp the red block\")\ncomposer(\"move to 10cm on top of the basket\")\n"
      "composer(\"open gripper\")\n# done\n```\n",
      "Here is the plan:\n```\ncomposer('grasp the red block')\ncomposer('move to 10cm on top of the basket')\n"
      "composer('open gripper')\n```\nThis should work.",
      "grasp the red block\nmove to 10cm on top of the basket.\nopen gripper\n",
      "1. grasp the red block\n2. move to 10cm on top of the basket\n3. open gripper\n",
      "# Query: put the red block in the basket.\ncomposer(\"grasp the red block\")\n\n"
      "composer(\"move to 10cm on top of the basket\")\ncomposer(\"open gripper\")\n# done\ncomposer(\"ignored\")\n",
      "composer(\"grasp the red block\")\r\ncomposer(\"move to 10cm on top of the basket\")\r\ncomposer(\"open gripper\")\r\n"
      "objects = ['a']\ncomposer(\"the next example\")\n",
  };
  for (const auto& reply : replies) {
    INFO(reply);
    auto model = std::make_shared<ScriptedModel>();
    model->otherwise(reply);
    auto r = make_planner(model)->plan(cup_task(), scene_context());
    REQUIRE(r);
    CHECK(r->plan == expected);
  }
}

TEST_CASE("llm planner: replies that are not plans are bad_response with an excerpt", "[planning][llm]") {
  std::string long_plan;
  for (int i = 0; i < 31; ++i) long_plan += "composer(\"grasp block " + std::to_string(i) + "\")\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no plan lines"},
      {"# done\n", "no plan lines"},
      {"movable = parse_query_obj('gripper')\nexecute(movable)\n", "belongs to code"},
      {"import os\n", "Python code"},
      {long_plan, "more than 30 plan lines"},
      {"composer(\"" + std::string(250, 'a') + "\")\n", "250 characters long"},
      {"composer(\"grasp the red block\")\nopen gripper\n", "mixes bare lines"},
      {"composer(grasp the red block)\n", "one quoted string"},
      {"composer(\"grasp the red block\"\n", "does not end with ')'"},
      {"composer(\"   \")\n", "it is empty"},
      {"composer(\"123 456\")\n", "no words"},
      {"I'm sorry, I can't do that: the instructions are unclear (see above)\n", "belongs to code"},
  };
  for (const auto& [reply, why] : cases) {
    INFO(reply);
    auto model = std::make_shared<ScriptedModel>();
    model->otherwise(reply);
    auto r = make_planner(model)->plan(cup_task(), scene_context());
    REQUIRE_FALSE(r);
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK_THAT(r.error().message, Catch::Contains(why));
    CHECK_THAT(r.error().message, Catch::Contains("Reply: \"" + reply.substr(0, 20 < reply.size() ? 20 : reply.size())
                                                                          .substr(0, reply.find('\n'))));
  }
  // The model's own errors pass through unchanged.
  auto failing = std::make_shared<ScriptedModel>();
  failing->fail_when([](const ChatRequest&) { return true; }, make_error(ErrorCode::rate_limited, "429 slow down"));
  auto r = make_planner(failing)->plan(cup_task(), scene_context());
  REQUIRE_FALSE(r);
  CHECK(r.error() == make_error(ErrorCode::rate_limited, "429 slow down"));
}

TEST_CASE("llm planner: each LMP kind gets its template, the objects and the query", "[planning][llm]") {
  const std::vector<std::tuple<LmpKind, std::string, std::string, std::string>> kinds = {
      {LmpKind::composer, "compose", "You are the composer", "movable = parse_query_obj('gripper')\n"},
      {LmpKind::parse_query_obj, "parse_query_obj", "parse_query_obj(query)", "ret_val = detect('basket')\n"},
      {LmpKind::affordance, "get_affordance_map", "get_affordance_map(query)",
       "affordance_map = get_empty_affordance_map()\nret_val = affordance_map\n"},
      {LmpKind::avoidance, "get_avoidance_map", "get_avoidance_map(query)", "ret_val = get_empty_avoidance_map()\n"},
      {LmpKind::rotation, "get_rotation_map", "get_rotation_map(query)", "ret_val = get_empty_rotation_map()\n"},
      {LmpKind::velocity, "get_velocity_map", "get_velocity_map(query)", "ret_val = get_empty_velocity_map()\n"},
      {LmpKind::gripper, "get_gripper_map", "get_gripper_map(query)", "ret_val = get_empty_gripper_map()\n"},
  };
  for (const auto& [kind, phase, marker, code] : kinds) {
    INFO(phase);
    auto model = std::make_shared<ScriptedModel>();
    model->otherwise("```python\n" + code + "```\nThe map is ready.");
    auto p = make_planner(model);
    LmpContext ctx;
    ctx.object_names = {"red block", "basket"};
    ctx.seed = 7;
    auto r = p->generate_lmp(kind, "a point 5cm above the basket", ctx);
    REQUIRE(r);
    CHECK(r->code == code);  // fences and the trailing prose stripped
    REQUIRE(model->call_count() == 1);
    const ChatRequest req = model->requests()[0];
    CHECK(req.phase == phase);
    CHECK(req.max_tokens == 512);
    CHECK(req.seed == std::optional<std::uint64_t>(7));
    const std::string& prompt = req.messages.at(1).content;
    CHECK(prompt.find(marker) != std::string::npos);
    CHECK(ends_with(prompt, "objects = ['red block', 'basket']\n# Query: a point 5cm above the basket.\n"));
    REQUIRE(r->usage.size() == 1);
    CHECK(r->usage.at(phase).calls == 1);
    CHECK(r->usage.at(phase).prompt_tokens > 100);
    CHECK(r->usage.at(phase).completion_tokens > 0);
  }
  auto model = std::make_shared<ScriptedModel>();
  auto r = make_planner(model)->generate_lmp(LmpKind::planner, "put the cup away", {});
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::invalid_argument);
  CHECK(model->call_count() == 0);
}

TEST_CASE("llm planner: a compile error gets exactly one repair call, then the repaired code", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  const std::string bad = "movable = parse_query_obj('gripper')\nwhile True:\n    execute(movable)\n";
  const std::string good = "movable = parse_query_obj('gripper')\nexecute(movable)\n";
  model->when([](const ChatRequest& r) { return r.phase == "compose"; }, {"```\n" + bad + "```"})
      .when([](const ChatRequest& r) { return r.phase == "repair_code"; }, {"```python\n" + good + "```"});
  auto p = make_planner(model);
  LmpContext ctx;
  ctx.object_names = {"red block"};
  auto r = p->generate_lmp(LmpKind::composer, "open gripper", ctx);
  REQUIRE(r);
  CHECK(r->code == good);
  CHECK(model->call_count() == 2);
  CHECK(model->call_count("compose") == 1);
  CHECK(model->call_count("repair_code") == 1);
  const ChatRequest repair = model->requests()[1];
  // The repair continues the conversation: the first prompt, the bad code, the interpreter's message.
  REQUIRE(repair.messages.size() == 4);
  CHECK(repair.messages[1].content == model->requests()[0].messages[1].content);
  CHECK(repair.messages[2].role == "assistant");
  CHECK(repair.messages[2].content == bad);
  CHECK(repair.messages[3].role == "user");
  const std::string& ask = repair.messages[3].content;
  CHECK_THAT(ask, Catch::Contains("composer program you wrote for \"open gripper\""));
  // The interpreter's own message (line and hint), as comment lines.
  auto compiled = lmp::compile(bad);
  REQUIRE_FALSE(compiled);
  CHECK_THAT(ask, Catch::Contains("# " + compiled.error().message.substr(0, compiled.error().message.find('\n'))));
  CHECK_THAT(ask, Catch::Contains("while"));
  CHECK(r->usage.at("compose").calls == 1);
  CHECK(r->usage.at("repair_code").calls == 1);

  // An empty program is repaired the same way.
  auto empty = std::make_shared<ScriptedModel>();
  empty->when([](const ChatRequest& q) { return q.phase == "get_gripper_map"; }, {"```python\n# nothing\n```"})
      .when([](const ChatRequest& q) { return q.phase == "repair_code"; }, {"ret_val = get_empty_gripper_map()\n"});
  auto e = make_planner(empty)->generate_lmp(LmpKind::gripper, "open everywhere", ctx);
  REQUIRE(e);
  CHECK(e->code == "ret_val = get_empty_gripper_map()\n");
  CHECK_THAT(empty->requests()[1].messages[3].content, Catch::Contains("no code"));
}

TEST_CASE("llm planner: a second compile failure is code_error with the interpreter's message", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise("import os\nret_val = os.getcwd()\n");
  auto r = make_planner(model)->generate_lmp(LmpKind::affordance, "a point above the basket", {});
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::code_error);
  CHECK_THAT(r.error().message, Catch::Contains("get_affordance_map program for 'a point above the basket'"));
  CHECK_THAT(r.error().message, Catch::Contains("after one repair call"));
  auto compiled = lmp::compile("import os\nret_val = os.getcwd()\n");
  REQUIRE_FALSE(compiled);
  CHECK_THAT(r.error().message, Catch::Contains(compiled.error().message));
  CHECK(model->call_count() == 2);  // never a second repair
  CHECK(model->call_count("repair_code") == 1);

  // A model error during the repair passes through.
  auto flaky = std::make_shared<ScriptedModel>();
  flaky->when([](const ChatRequest& q) { return q.phase == "get_affordance_map"; }, {"import os\n"})
      .fail_when([](const ChatRequest& q) { return q.phase == "repair_code"; },
                 make_error(ErrorCode::model_unavailable, "connection refused"));
  auto f = make_planner(flaky)->generate_lmp(LmpKind::affordance, "a point above the basket", {});
  REQUIRE_FALSE(f);
  CHECK(f.error().code == ErrorCode::model_unavailable);
}

TEST_CASE("llm planner: execution failures get the execution repair prompt with the failing chunk", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  auto p = make_planner(model);
  const Plan failed = plan_of({"grasp the green can", "move to 5cm on top of the basket", "open gripper",
                               "grasp the red block", "move to 2cm on top of the basket", "open gripper",
                               "back to default pose"});
  PlanContext ctx = scene_context();
  ctx.examples = {example("put the pink block in the box", {"grasp the pink block", "move into the box"}, 0.8)};
  Diagnosis d;
  d.kind = DiagnosisKind::execution_failure;
  d.chunk_index = 1;
  d.step_index = 4;
  d.cause = FailureCause::placed_off_target;
  d.explanation = "The red block landed 6 cm left of the basket.\nThe basket is 16 cm wide.";
  auto r = p->replan(cup_task(), failed, d, ctx);
  REQUIRE(r);
  CHECK(r->plan.steps.size() == 4);
  CHECK(r->usage.at("replan").calls == 1);
  CHECK(r->usage.count("plan") == 0);
  REQUIRE(model->call_count("replan") == 1);
  const std::string prompt = model->requests()[0].messages.at(1).content;
  CHECK_THAT(prompt, Catch::Contains("A plan you wrote failed while the robot carried it out"));
  CHECK_THAT(prompt, Catch::Contains("objects = ['red block', 'basket', 'green can']\n# Task: put the red block in the basket."));
  CHECK_THAT(prompt, Catch::Contains("# The plan that failed:\n# [0] composer(\"grasp the green can\")\n"));
  CHECK_THAT(prompt, Catch::Contains("# [6] composer(\"back to default pose\")\n"));
  CHECK_THAT(prompt, Catch::Contains("# The failing chunk (steps [3] to [5]):\n# [3] composer(\"grasp the red block\")\n"
                                     "# [4] composer(\"move to 2cm on top of the basket\")\n# [5] composer(\"open gripper\")\n"));
  CHECK_THAT(prompt, Catch::Contains("# The failing step: [4] composer(\"move to 2cm on top of the basket\")"));
  CHECK_THAT(prompt, Catch::Contains("# Failure: execution_failure; cause: placed_off_target; error: none"));
  CHECK_THAT(prompt, Catch::Contains("# Explanation: The red block landed 6 cm left of the basket.\n"
                                     "# The basket is 16 cm wide."));
  CHECK_THAT(prompt, Catch::Contains("# Query: put the pink block in the box.\ncomposer(\"grasp the pink block\")"));
  CHECK(ends_with(prompt, "# Query: put the red block in the basket.\n"));
  CHECK(prompt.find("Every step of a plan you wrote did what it said") == std::string::npos);

  // Without a chunk index the chunk is found from the step; without either it is "not known".
  model->clear_requests();
  d.chunk_index = -1;
  d.step_index = 1;
  REQUIRE(p->replan(cup_task(), failed, d, ctx));
  CHECK_THAT(model->requests()[0].messages[1].content, Catch::Contains("# The failing chunk (steps [0] to [2]):"));
  model->clear_requests();
  d.step_index = -1;
  REQUIRE(p->replan(cup_task(), failed, d, ctx));
  CHECK_THAT(model->requests()[0].messages[1].content, Catch::Contains("# The failing chunk: not known"));
  CHECK_THAT(model->requests()[0].messages[1].content, Catch::Contains("# The failing step: not known"));
}

TEST_CASE("llm planner: the repair prompt follows the diagnosis kind", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  auto p = make_planner(model);
  const Plan failed = plan_of({"grasp the red block", "grasp the green can", "move into the basket", "open gripper"});
  Diagnosis logic;
  logic.kind = DiagnosisKind::logic_error;
  logic.cause = FailureCause::goal_unmet;
  logic.step_index = 1;
  logic.explanation = "step [1] grasps the green can while the red block is held";
  REQUIRE(p->replan(cup_task(), failed, logic, scene_context()));
  const std::string lp = model->requests().back().messages[1].content;
  CHECK_THAT(lp, Catch::Contains("Every step of a plan you wrote did what it said"));
  CHECK_THAT(lp, Catch::Contains("# Failure: logic_error; cause: goal_unmet\n# Explanation: step [1] grasps the green can"));
  CHECK_THAT(lp, Catch::Contains("# [1] composer(\"grasp the green can\")"));
  CHECK(lp.find("failed while the robot carried it out") == std::string::npos);

  Diagnosis code;
  code.kind = DiagnosisKind::code_error;
  code.cause = FailureCause::code;
  code.step_index = 2;
  code.error_code = ErrorCode::code_error;
  code.explanation = "The step [2] ('move into the basket') failed: code_error: line 2, column 1: unknown name 'bsket'";
  REQUIRE(p->replan(cup_task(), failed, code, scene_context()));
  const std::string cp = model->requests().back().messages[1].content;
  CHECK_THAT(cp, Catch::Contains("failed while the robot carried it out"));
  CHECK_THAT(cp, Catch::Contains("# Failure: code_error; cause: code; error: code_error"));
  CHECK_THAT(cp, Catch::Contains("unknown name 'bsket'"));
  CHECK(model->call_count("replan") == 2);

  // A bad repair reply is bad_response too.
  auto bad = std::make_shared<ScriptedModel>();
  bad->otherwise("x = composer('grasp')");
  auto r = make_planner(bad)->replan(cup_task(), failed, logic, scene_context());
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::bad_response);
}

TEST_CASE("llm planner: usage is counted per phase with the model's tokens", "[planning][llm]") {
  auto model = std::make_shared<ScriptedModel>();
  model->when([](const ChatRequest& r) { return r.phase == "plan" || r.phase == "replan"; }, {kGoodPlan})
      .when([](const ChatRequest& r) { return r.phase == "parse_query_obj"; }, {"ret_val = detect('basket')\n"})
      .when([](const ChatRequest& r) { return r.phase == "compose"; }, {"import sys\n"})
      .when([](const ChatRequest& r) { return r.phase == "repair_code"; }, {"reset_to_default_pose()\n"});
  auto p = make_planner(model);
  std::map<std::string, ModelUsage> total;
  auto add = [&](const std::map<std::string, ModelUsage>& u) {
    for (const auto& [k, v] : u) total[k] += v;
  };
  auto plan = p->plan(cup_task(), scene_context());
  REQUIRE(plan);
  add(plan->usage);
  auto re = p->replan(cup_task(), plan->plan, Diagnosis{}, scene_context());
  REQUIRE(re);
  add(re->usage);
  for (int i = 0; i < 2; ++i) {
    auto q = p->generate_lmp(LmpKind::parse_query_obj, "basket", {});
    REQUIRE(q);
    add(q->usage);
  }
  auto c = p->generate_lmp(LmpKind::composer, "back to default pose", {});
  REQUIRE(c);
  add(c->usage);
  CHECK(total.size() == 5);
  CHECK(total.at("plan").calls == 1);
  CHECK(total.at("replan").calls == 1);
  CHECK(total.at("parse_query_obj").calls == 2);
  CHECK(total.at("compose").calls == 1);
  CHECK(total.at("repair_code").calls == 1);
  // ScriptedModel counts about 4 characters per token: the usage is the model's, not made up.
  const auto reqs = model->requests();
  REQUIRE(reqs.size() == 6);
  long long prompt_chars = 0;
  for (const auto& m : reqs[0].messages) prompt_chars += static_cast<long long>(m.content.size());
  CHECK(total.at("plan").prompt_tokens == (prompt_chars + 3) / 4);
  CHECK(total.at("plan").completion_tokens == static_cast<long long>((std::string(kGoodPlan).size() + 3) / 4));
}

TEST_CASE("llm planner: a template directory overrides templates and changes the prompt version", "[planning][llm]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("vireskill_prompts_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; };
  write("planner.txt", "# my planner\n{{examples}}objects = {{objects}}\n# Query: {{query}}.\n");
  write("README.md", "not a template");  // other files are ignored
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  LlmPlannerConfig cfg;
  cfg.template_directory = dir.string();
  auto p = make_planner(model, cfg);
  CHECK(p->prompt_version().rfind("vireskill-prompts/2+custom-", 0) == 0);
  CHECK(p->prompt_version().size() == std::string("vireskill-prompts/2+custom-").size() + 16);
  CHECK(p->template_text("planner") == "# my planner\n{{examples}}objects = {{objects}}\n# Query: {{query}}.\n");
  CHECK(p->template_text("composer") == LlmPlanner::builtin_template("composer"));
  REQUIRE(p->plan(cup_task(), scene_context()));
  CHECK(model->requests()[0].messages[1].content ==
        "# my planner\nobjects = ['red block', 'basket', 'green can']\n# Query: put the red block in the basket.\n");
  // Same files, same version; other files, another version.
  CHECK(make_planner(model, cfg)->prompt_version() == p->prompt_version());
  write("planner.txt", "# my other planner\nobjects = {{objects}}\n# Query: {{query}}.\n");
  const std::string v2 = make_planner(model, cfg)->prompt_version();
  CHECK(v2 != p->prompt_version());
  CHECK(v2.rfind("vireskill-prompts/2+custom-", 0) == 0);

  write("planner.txt", "objects = {{objects}}\n# Query: {{query}}. {{colour}}\n");
  auto unknown_placeholder = LlmPlanner::create(model, cfg);
  REQUIRE_FALSE(unknown_placeholder);
  CHECK(unknown_placeholder.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(unknown_placeholder.error().message, Catch::Contains("{{colour}}"));
  write("planner.txt", "objects = {{objects}}\n");
  auto missing = LlmPlanner::create(model, cfg);
  REQUIRE_FALSE(missing);
  CHECK_THAT(missing.error().message, Catch::Contains("lacks the placeholder {{query}}"));
  fs::remove(dir / "planner.txt");
  write("planer.txt", "typo");
  auto typo = LlmPlanner::create(model, cfg);
  REQUIRE_FALSE(typo);
  CHECK(typo.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(typo.error().message, Catch::Contains("planer.txt"));
  fs::remove_all(dir);
  CHECK(LlmPlanner::create(model, cfg).error().code == ErrorCode::not_found);
  // An empty directory changes nothing.
  fs::create_directories(dir);
  CHECK(make_planner(model, cfg)->prompt_version() == "vireskill-prompts/2");
  fs::remove_all(dir);
}

TEST_CASE("llm planner: the few-shot programs compile and use only the executor's API", "[planning][llm]") {
  for (std::string_view name : LlmPlanner::template_names()) {
    const bool composer = name == "composer";
    if (!composer && name.substr(0, 4) != "get_" && name != "parse_query_obj") continue;
    const auto examples = examples_of(std::string(LlmPlanner::builtin_template(name)));
    REQUIRE(examples.size() >= 3);
    for (const auto& ex : examples) {
      INFO(name << ": " << ex.query << "\n" << ex.code);
      // The scene of the example, so that detect() finds its objects.
      ExampleScene scene(ex.objects);
      auto compiled = lmp::compile(ex.code);
      REQUIRE(compiled);
      const auto& globals = composer ? scene.api->composer_globals() : scene.api->low_level_globals();
      CHECK(lmp::check_names(**compiled, globals));
      if (composer) continue;  // composer programs move the robot: the executor test runs those
      auto run = scene.api->run_low_level(ex.code);
      REQUIRE(run);
      CHECK(run->result_assigned);
      if (name == "parse_query_obj") {
        const lmp::Value* r = &run->result;
        CHECK(r->host() != nullptr);  // an observation
      } else if (name == "get_rotation_map") {
        CHECK(lmp::as_rotation_map(run->result) != nullptr);
      } else {
        CHECK(lmp::as_scalar_map(run->result) != nullptr);
      }
    }
  }
}

TEST_CASE("llm planner: the VoxelExecutor generates every program through it, replay makes no call",
          "[planning][llm][executor]") {
  const Skill full = red_on_blue();
  auto model = std::make_shared<ScriptedModel>();
  model->when([](const ChatRequest& r) { return r.phase == "plan"; }, {plan_reply(full.plan)});
  for (const auto& [key, code] : full.code) {
    const std::string phase = key.kind == LmpKind::composer ? "compose" : std::string(to_string(key.kind));
    const std::string query = key.query;
    // Fenced, as chat models answer.
    model->when([phase, query](const ChatRequest& r) { return r.phase == phase && last_query(r) == query; },
                {"```python\n" + code + "```"});
  }
  auto planner = make_planner(model);
  FakeEnvironment env(blocks_scene());
  auto exec = lmp::VoxelExecutor::create(fake_executor_config());
  REQUIRE(exec);

  PlanContext ctx;
  ctx.object_names = env.object_names();
  auto plan = planner->plan(blocks_task(), ctx);
  REQUIRE(plan);
  CHECK(plan->plan == full.plan);
  Skill skill{full.task_id, full.task_description, plan->plan, {}, {}};
  ExecOptions opts;
  opts.seed = 3;
  opts.code_generator = planner.get();
  auto r = (*exec)->run(skill, blocks_task(), env, opts);
  REQUIRE(r);
  std::string errors;
  for (const auto& e : r->errors) errors += e.describe() + "\n";
  INFO(errors);
  CHECK(r->success);
  CHECK(r->generated_code == full.code);
  CHECK(r->model_usage.at("compose").calls == 4);
  CHECK(r->model_usage.at("parse_query_obj").calls == 3);
  CHECK(r->model_usage.at("get_affordance_map").calls == 2);
  CHECK(r->model_usage.at("get_gripper_map").calls == 2);
  CHECK(r->model_calls() == static_cast<int>(full.code.size()));
  CHECK(model->call_count() == 1 + static_cast<int>(full.code.size()));
  // Every low-level request saw the scene's objects.
  for (const auto& req : model->requests())
    CHECK_THAT(req.messages.at(1).content, Catch::Contains("objects = ['red block', 'blue block']"));

  // The learned skill replays with no model call, with or without the generator.
  skill.code = r->generated_code;
  const int calls = model->call_count();
  for (Planner* gen : {static_cast<Planner*>(nullptr), static_cast<Planner*>(planner.get())}) {
    ExecOptions replay;
    replay.seed = 9;
    replay.code_generator = gen;
    auto again = (*exec)->run(skill, blocks_task(), env, replay);
    REQUIRE(again);
    CHECK(again->success);
    CHECK(again->model_calls() == 0);
    CHECK(again->generated_code.empty());
  }
  CHECK(model->call_count() == calls);
}

TEST_CASE("llm planner: the trainer stores the planner's prompt version with the skill", "[planning][llm][loop]") {
  auto model = std::make_shared<ScriptedModel>();
  model->otherwise(kGoodPlan);
  auto planner = make_planner(model);
  vireskill::testing::RecordingExecutor executor;
  executor.set_outcome([](const Skill&, const Task&, std::uint64_t) { return true; });
  vireskill::testing::InMemorySkillStore store;
  auto envs = []() -> Result<std::unique_ptr<Environment>> { return std::make_unique<FakeEnvironment>(blocks_scene()); };
  loop::Trainer trainer(loop::LoopComponents{planner.get(), &executor, &store, envs},
                        loop::Strategy{"vireskill", loop::FailureResponse::keep, nullptr, {}, true},
                        loop::TrainerOptions{.rounds = 1, .iterations_per_round = 2});
  auto r = trainer.run({cup_task()});
  REQUIRE(r);
  auto stored = store.get(cup_task().id);
  REQUIRE(stored);
  REQUIRE(stored->has_value());
  CHECK((*stored)->provenance.prompt_version == "vireskill-prompts/2");
  CHECK((*stored)->provenance.planner == "llm:scripted");
  CHECK(model->call_count("plan") == 1);
}
