// LlmPlanner over the real OpenAiClient against the loopback server of
// tests/unit/models: the request JSON the planner's calls produce, the
// compile repair as a multi-turn conversation, and endpoint faults surfacing
// through the planner as their typed errors.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

// vireskill headers (with Eigen) before httplib: glibc's <resolv.h>, which
// httplib pulls in, defines a macro `_res` that breaks Eigen's headers.
#include "vireskill/models/models.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "unit/models/loopback_server.hpp"

using namespace vireskill;
using namespace vireskill::planning;
using loopback::Reply;
using nlohmann::json;

namespace {

ModelConfig loopback_config(const std::string& base_url) {
  ModelConfig c;
  c.base_url = base_url;
  c.api_key = "sk-planner-test-0000";
  c.code_model = "code-model";
  c.connect_timeout = std::chrono::milliseconds(500);
  c.read_timeout = std::chrono::milliseconds(2000);
  c.request_timeout = std::chrono::milliseconds(3000);
  c.max_retries = 1;
  c.initial_backoff = std::chrono::milliseconds(1);
  c.max_backoff = std::chrono::milliseconds(2);
  return c;
}

std::unique_ptr<LlmPlanner> planner_for(loopback::Server& server, std::shared_ptr<OpenAiEndpoint>* out = nullptr) {
  auto e = OpenAiEndpoint::create(loopback_config(server.base_url()));
  REQUIRE(e);
  if (out) *out = *e;
  auto p = LlmPlanner::create(std::make_shared<OpenAiClient>(*e));
  REQUIRE(p);
  return std::move(p).value();
}

Task basket_task() { return Task{"demo/basket", "put the red block in the basket", "test", "g", {}}; }

}  // namespace

TEST_CASE("llm planner over http: plan, then a composer program repaired once", "[planning][llm][http]") {
  loopback::Server server;
  const std::string bad = "movable = parse_query_obj('gripper')\nlambda: execute(movable)\n";
  const std::string good = "movable = parse_query_obj('gripper')\nexecute(movable)\n";
  server.script({
      Reply{.body = loopback::chat_body("```python\ncomposer(\"grasp the red block\")\ncomposer(\"open gripper\")\n"
                                        "# done\n```",
                                        900, 20)},
      Reply{.body = loopback::chat_body("```python\n" + bad + "```", 1200, 30)},
      Reply{.body = loopback::chat_body(good, 1300, 25)},
  });
  std::shared_ptr<OpenAiEndpoint> endpoint;
  auto planner = planner_for(server, &endpoint);
  CHECK(planner->name() == "llm:openai:code-model");

  PlanContext ctx;
  ctx.object_names = {"red block", "basket"};
  ctx.seed = 5;
  auto plan = planner->plan(basket_task(), ctx);
  REQUIRE(plan);
  CHECK(plan->plan == Plan{{{"grasp the red block"}, {"open gripper"}}});
  CHECK(plan->usage.at("plan") == ModelUsage{1, 900, 20, plan->usage.at("plan").seconds});

  LmpContext lctx;
  lctx.object_names = ctx.object_names;
  auto code = planner->generate_lmp(LmpKind::composer, "open gripper", lctx);
  REQUIRE(code);
  CHECK(code->code == good);
  CHECK(code->usage.at("compose").prompt_tokens == 1200);
  CHECK(code->usage.at("repair_code").completion_tokens == 25);

  const auto got = server.received();
  REQUIRE(got.size() == 3);
  for (const auto& r : got) CHECK(r.path == "/v1/chat/completions");
  const json first = json::parse(got[0].body);
  CHECK(first.at("model") == "code-model");
  CHECK(first.at("temperature") == 0.0);
  CHECK(first.at("max_tokens") == 512);
  CHECK(first.at("seed") == 5);
  CHECK(first.at("stop") == json::array({"# Query: ", "objects ="}));
  REQUIRE(first.at("messages").size() == 2);
  CHECK(first["messages"][0]["role"] == "system");
  const std::string prompt = first["messages"][1]["content"];
  CHECK_THAT(prompt, Catch::EndsWith("objects = ['red block', 'basket']\n# Query: put the red block in the basket.\n"));

  const json repair = json::parse(got[2].body);
  REQUIRE(repair.at("messages").size() == 4);
  CHECK(repair["messages"][2]["role"] == "assistant");
  CHECK(repair["messages"][2]["content"] == bad);
  CHECK(repair["messages"][3]["role"] == "user");
  const std::string ask = repair["messages"][3]["content"];
  CHECK_THAT(ask, Catch::Contains("lambda"));
  CHECK_THAT(ask, Catch::Contains("line 2"));

  const EndpointUsage u = endpoint->usage();
  CHECK(u.calls == 3);
  CHECK(u.by_phase.at("plan").calls == 1);
  CHECK(u.by_phase.at("compose").calls == 1);
  CHECK(u.by_phase.at("repair_code").calls == 1);
}

TEST_CASE("llm planner over http: endpoint faults surface as typed errors", "[planning][llm][http]") {
  PlanContext ctx;
  ctx.object_names = {"red block", "basket"};
  const std::vector<std::tuple<std::string, Reply, ErrorCode>> faults = {
      {"500s", Reply{.status = 500, .body = loopback::error_body("overloaded", "server_error")},
       ErrorCode::model_unavailable},
      {"429", Reply{.status = 429, .body = loopback::error_body("slow down", "rate_limit"),
                    .headers = {{"Retry-After", "0"}}},
       ErrorCode::rate_limited},
      {"garbage JSON", Reply{.body = "{\"choices\": [ not json"}, ErrorCode::bad_response},
      {"prose instead of a plan", Reply{.body = loopback::chat_body("Sure! First, (carefully) grasp it = done")},
       ErrorCode::bad_response},
  };
  for (const auto& [what, reply, code] : faults) {
    INFO(what);
    loopback::Server server;
    server.script({reply});
    auto planner = planner_for(server);
    auto r = planner->plan(basket_task(), ctx);
    REQUIRE_FALSE(r);
    CHECK(r.error().code == code);
    CHECK(r.error().message.find("sk-planner-test-0000") == std::string::npos);
  }
  // A dead endpoint during code generation.
  ModelConfig dead = loopback_config("http://127.0.0.1:" + std::to_string(loopback::closed_port()) + "/v1");
  dead.max_retries = 0;
  auto e = OpenAiEndpoint::create(dead);
  REQUIRE(e);
  auto planner = LlmPlanner::create(std::make_shared<OpenAiClient>(*e));
  REQUIRE(planner);
  auto r = (*planner)->generate_lmp(LmpKind::affordance, "a point above the basket", {});
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::model_unavailable);
}
