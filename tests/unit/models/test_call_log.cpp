// CallLog, RecordingModel and ReplayModel: record a run, replay it offline.
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

// vireskill headers (with Eigen) before httplib: see test_openai_client.cpp.
#include "vireskill/models/models.hpp"
#include "vireskill/testing/scripted_model.hpp"
#include "unit/models/loopback_server.hpp"

using namespace vireskill;
using nlohmann::json;

namespace {
ChatRequest ask(std::string text, std::string phase = "plan") {
  ChatRequest r;
  r.messages = {{"system", "You write robot plans."}, {"user", std::move(text)}};
  r.phase = std::move(phase);
  return r;
}

std::string temp_path(const std::string& name) { return "vireskill_test_" + name + ".jsonl"; }
}  // namespace

TEST_CASE("request_key depends on content, not on phase or control", "[models][call_log]") {
  auto a = ask("put the block in the bowl");
  auto b = ask("put the block in the bowl", "composer");
  std::stop_source s;
  b.control.stop = s.get_token();
  CHECK(request_key(a) == request_key(b));
  auto c = a;
  c.temperature = 0.5;
  CHECK(request_key(a) != request_key(c));
  auto d = a;
  d.messages[1].images.push_back(Image{"image/png", {1, 2, 3}});
  auto e = a;
  e.messages[1].images.push_back(Image{"image/png", {1, 2, 4}});
  CHECK(request_key(d) != request_key(e));
  CHECK(request_key(a) != request_key(d));
  auto f = a;
  f.seed = 7;
  CHECK(request_key(a) != request_key(f));
}

TEST_CASE("fnv1a64 matches the reference vectors", "[models][call_log]") {
  CHECK(fnv1a64_hex({}) == "cbf29ce484222325");
  const std::uint8_t a[] = {'a'};
  CHECK(fnv1a64_hex(a) == "af63dc4c8601ec8c");
  const std::uint8_t foobar[] = {'f', 'o', 'o', 'b', 'a', 'r'};
  CHECK(fnv1a64_hex(foobar) == "85944171f73967e8");
}

TEST_CASE("RecordingModel + ReplayModel: a recorded run replays offline, deterministically", "[models][call_log]") {
  testing::ScriptedModel scripted;
  scripted.when_contains("block", std::vector<std::string>{"plan A", "plan B"})
      .fail_when([](const ChatRequest& r) { return testing::ScriptedModel::contains(r, "explode"); },
                 make_error(ErrorCode::rate_limited, "429 from upstream"))
      .otherwise("other");
  const std::string path = temp_path("replay_roundtrip");
  {
    auto log = CallLog::open(path, /*append=*/false);
    REQUIRE(log.ok());
    RecordingModel recorder(scripted, *log);
    CHECK(recorder.name() == "scripted");
    REQUIRE(recorder.complete(ask("put the block in the bowl")).value().text == "plan A");
    REQUIRE(recorder.complete(ask("put the block in the bowl")).value().text == "plan B");
    REQUIRE(recorder.complete(ask("open the drawer")).value().text == "other");
    CHECK(recorder.complete(ask("explode")).error().code == ErrorCode::rate_limited);
    CHECK((*log)->size() == 4);
  }
  auto replay = ReplayModel::open(path);
  REQUIRE(replay.ok());
  ReplayModel& model = **replay;
  CHECK(model.recorded_calls() == 4);
  CHECK(model.name() == "replay:scripted");
  // Identical requests get their replies in recorded order; order of other requests does not matter.
  CHECK(model.complete(ask("open the drawer")).value().text == "other");
  CHECK(model.complete(ask("put the block in the bowl")).value().text == "plan A");
  CHECK(model.complete(ask("put the block in the bowl")).value().text == "plan B");
  CHECK(model.complete(ask("put the block in the bowl")).value().text == "plan B");  // repeat_last
  auto err = model.complete(ask("explode"));
  REQUIRE_FALSE(err.ok());
  CHECK(err.error() == make_error(ErrorCode::rate_limited, "429 from upstream"));
  auto miss = model.complete(ask("stack the cups"));
  REQUIRE_FALSE(miss.ok());
  CHECK(miss.error().code == ErrorCode::not_found);
  CHECK(miss.error().message.find("stack the cups") != std::string::npos);
  CHECK(miss.error().message.find("phase 'plan'") != std::string::npos);
  CHECK(scripted.call_count() == 4);  // replay never called the recorded model
  std::remove(path.c_str());
}

TEST_CASE("ReplayModel: strict mode fails once the recorded answers are used up", "[models][call_log]") {
  testing::ScriptedModel scripted;
  scripted.otherwise("only once");
  auto log = CallLog::in_memory();
  RecordingModel recorder(scripted, log);
  REQUIRE(recorder.complete(ask("x")).ok());
  auto lines = log->lines();
  auto replay = ReplayModel::from_lines(lines, ReplayOptions{.repeat_last = false, .name = "strict"});
  REQUIRE(replay.ok());
  CHECK((*replay)->name() == "strict");
  CHECK((*replay)->complete(ask("x")).ok());
  auto again = (*replay)->complete(ask("x"));
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().code == ErrorCode::not_found);
  CHECK((*replay)->served_calls() == 1);
}

TEST_CASE("ReplayModel: malformed logs are typed errors naming the line", "[models][call_log]") {
  std::vector<std::string> lines = {"", "{\"schema\":\"vireskill.model_call/1\",\"kind\":\"embedding\"}", "{broken"};
  auto r = ReplayModel::from_lines(lines);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::parse_error);
  CHECK(r.error().message.find("line 3") != std::string::npos);
  std::vector<std::string> newer = {R"({"schema":"vireskill.model_call/9","request":{}})"};
  CHECK(ReplayModel::from_lines(newer).error().code == ErrorCode::version_mismatch);
  std::vector<std::string> no_answer = {R"({"schema":"vireskill.model_call/1","request":{"messages":[]}})"};
  CHECK(ReplayModel::from_lines(no_answer).error().code == ErrorCode::parse_error);
  std::vector<std::string> bad_code = {
      R"({"schema":"vireskill.model_call/1","request":{},"response":null,"error":{"code":"nope","message":""}})"};
  CHECK(ReplayModel::from_lines(bad_code).error().code == ErrorCode::parse_error);
  CHECK(ReplayModel::open("/nonexistent/calls.jsonl").error().code == ErrorCode::io_error);
}

TEST_CASE("a run against the loopback server replays offline from its call log", "[models][call_log][openai]") {
  loopback::Server server;
  server.script({loopback::Reply{.body = loopback::chat_body("move_to(bowl)", 30, 6)},
                 loopback::Reply{.body = loopback::chat_body("open_gripper()", 31, 4)}});
  const std::string path = temp_path("openai_run");
  std::remove(path.c_str());
  ModelConfig cfg;
  cfg.base_url = server.base_url();
  cfg.api_key = "sk-never-logged-5555";
  cfg.call_log_path = path;
  std::vector<std::string> live;
  {
    auto ep = OpenAiEndpoint::create(cfg);
    REQUIRE(ep.ok());
    OpenAiClient client(*ep);
    auto img = ask("what failed?", "reflect");
    img.messages[1].images.push_back(Image{"image/jpeg", {0xff, 0xd8, 0xff, 9, 9}});
    live.push_back(client.complete(ask("put the block in the bowl")).value().text);
    live.push_back(client.complete(img).value().text);
  }
  std::ifstream in(path);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(all.find("sk-never-logged-5555") == std::string::npos);
  auto replay = ReplayModel::open(path);
  REQUIRE(replay.ok());
  CHECK((*replay)->name() == "replay:openai:gpt-4.1-mini");
  auto img = ask("what failed?", "reflect");
  img.messages[1].images.push_back(Image{"image/jpeg", {0xff, 0xd8, 0xff, 9, 9}});
  auto second = (*replay)->complete(img);
  REQUIRE(second.ok());
  CHECK(second->text == live[1]);
  CHECK(second->prompt_tokens == 31);
  CHECK((*replay)->complete(ask("put the block in the bowl")).value().text == live[0]);
  // The same prompt with a different image is a different request.
  auto other = ask("what failed?", "reflect");
  other.messages[1].images.push_back(Image{"image/jpeg", {0xff, 0xd8, 0xff, 9, 8}});
  CHECK((*replay)->complete(other).error().code == ErrorCode::not_found);
  CHECK(server.count() == 2);
  std::remove(path.c_str());
}
