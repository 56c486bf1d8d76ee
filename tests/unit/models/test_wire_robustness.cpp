// The response parsers against many mutated and hostile bodies: each one is
// either parsed or a bad_response, never a crash, exception or other code.
// (A libFuzzer target over the same functions belongs in tests/fuzz/.)
#include <catch2/catch.hpp>
#include <random>

#include "vireskill/models/openai_wire.hpp"

using namespace vireskill;

namespace {
const std::string kChat =
    R"J({"id":"c1","object":"chat.completion","model":"m","choices":[{"index":0,"message":{"role":"assistant","content":"move_to(\"bowl\")\nopen_gripper()"},"finish_reason":"stop"}],"usage":{"prompt_tokens":12,"completion_tokens":5,"total_tokens":17}})J";
const std::string kEmbed =
    R"({"object":"list","data":[{"object":"embedding","index":0,"embedding":[0.1,-0.2,0.3]},{"object":"embedding","index":1,"embedding":"AACAPwAAAMAAAAAA"}],"model":"e","usage":{"prompt_tokens":4,"total_tokens":4}})";

std::string mutate(const std::string& base, std::mt19937_64& rng) {
  std::string s = base;
  std::uniform_int_distribution<int> kind(0, 5);
  std::uniform_int_distribution<int> byte(0, 255);
  const int edits = 1 + static_cast<int>(rng() % 4);
  static const char* tokens[] = {"{", "}", "[", "]", ",", ":", "\"", "null", "true", "-1e999", "1e400", "\\u0000",
                                 "\\ud800", "\xff\xfe", "0", "\"choices\"", "\"content\"", "\"index\"", "{}", "[]"};
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const std::size_t at = rng() % s.size();
    switch (kind(rng)) {
      case 0: s.resize(at); break;                                          // truncate
      case 1: s[at] = static_cast<char>(byte(rng)); break;                  // flip a byte
      case 2: s.insert(at, tokens[rng() % std::size(tokens)]); break;       // splice a token
      case 3: s.erase(at, 1 + rng() % 8); break;                            // delete a run
      case 4: s.insert(at, s.substr(rng() % s.size(), rng() % 16)); break;  // duplicate a run
      default: std::swap(s[at], s[rng() % s.size()]); break;                // swap two bytes
    }
  }
  return s;
}
}  // namespace

TEST_CASE("wire: the unmutated bodies parse", "[models][wire]") {
  auto c = openai::parse_chat_response(kChat);
  REQUIRE(c.ok());
  CHECK(c->text == "move_to(\"bowl\")\nopen_gripper()");
  CHECK(c->prompt_tokens == 12);
  auto e = openai::parse_embedding_response(kEmbed, 2);
  REQUIRE(e.ok());
  CHECK((*e)[1] == Embedding{1.0f, -2.0f, 0.0f});
}

TEST_CASE("wire: every prefix of a reply is handled", "[models][wire]") {
  int parsed = 0;
  for (std::size_t n = 0; n < kChat.size(); ++n) {
    auto r = openai::parse_chat_response(std::string_view(kChat).substr(0, n));
    REQUIRE_FALSE(r.ok());  // no proper prefix of a JSON object is a JSON object
    REQUIRE(r.error().code == ErrorCode::bad_response);
  }
  for (std::size_t n = 0; n < kEmbed.size(); ++n) {
    auto r = openai::parse_embedding_response(std::string_view(kEmbed).substr(0, n), 2);
    REQUIRE_FALSE(r.ok());
    REQUIRE(r.error().code == ErrorCode::bad_response);
    ++parsed;
  }
  CHECK(parsed == static_cast<int>(kEmbed.size()));
}

TEST_CASE("wire: 20000 mutated bodies are parsed or bad_response", "[models][wire]") {
  std::mt19937_64 rng(20261214);
  int ok_chat = 0, bad_chat = 0, ok_embed = 0, bad_embed = 0;
  for (int i = 0; i < 10000; ++i) {
    const std::string body = mutate(kChat, rng);
    auto r = openai::parse_chat_response(body, /*expect_json_reply=*/(i % 2) == 0);
    if (r.ok()) ++ok_chat;
    else {
      REQUIRE(r.error().code == ErrorCode::bad_response);
      ++bad_chat;
    }
    (void)openai::server_error_message(body);
  }
  for (int i = 0; i < 10000; ++i) {
    const std::string body = mutate(kEmbed, rng);
    auto r = openai::parse_embedding_response(body, 2);
    if (r.ok()) {
      ++ok_embed;
      REQUIRE(r->size() == 2);
      REQUIRE((*r)[0].size() == (*r)[1].size());
    } else {
      REQUIRE(r.error().code == ErrorCode::bad_response);
      ++bad_embed;
    }
  }
  // Both outcomes occur: the mutator neither always breaks nor never breaks the body.
  CHECK(ok_chat > 0);
  CHECK(bad_chat > 0);
  CHECK(ok_embed > 0);
  CHECK(bad_embed > 0);
}

TEST_CASE("wire: type confusion and hostile shapes are bad_response", "[models][wire]") {
  const char* chat_bodies[] = {
      "",
      "null",
      "[]",
      "42",
      R"({"choices":{}})",
      R"({"choices":[1]})",
      R"({"choices":[{"message":"hi"}]})",
      R"({"choices":[{"message":{"content":42}}]})",
      R"({"choices":[{"message":{"content":{"text":"x"}}}]})",
      R"({"choices":[{"message":{"tool_calls":[{"id":"1"}]}}]})",
      R"({"error":{"message":"upstream failed"},"choices":[]})",
  };
  for (const char* body : chat_bodies) {
    auto r = openai::parse_chat_response(body);
    INFO(body);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
  }
  // Odd but usable: usage with wrong types counts as zero tokens; content parts are joined.
  auto odd = openai::parse_chat_response(
      R"({"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text","text":"b"}]}}],"usage":{"prompt_tokens":"9","completion_tokens":-3}})");
  REQUIRE(odd.ok());
  CHECK(odd->text == "ab");
  CHECK(odd->prompt_tokens == 0);
  CHECK(odd->completion_tokens == 0);

  const char* embed_bodies[] = {
      R"({"data":{}})",
      R"({"data":[{"index":0,"embedding":[1]},{"index":0,"embedding":[1]}]})",
      R"({"data":[{"index":0,"embedding":[1]},{"index":5,"embedding":[1]}]})",
      R"({"data":[{"index":0,"embedding":[1,2]},{"index":1,"embedding":[1]}]})",
      R"({"data":[{"index":0,"embedding":["a"]},{"index":1,"embedding":[1]}]})",
      R"({"data":[{"index":0,"embedding":[]},{"index":1,"embedding":[]}]})",
      R"({"data":[{"index":0,"embedding":"!!!"},{"index":1,"embedding":"AAA="}]})",
      R"({"data":[{"index":0,"embedding":"AACAfw=="},{"index":1,"embedding":"AACAPw=="}]})",  // +inf
      R"({"data":[{"index":-1,"embedding":[1]},{"index":1,"embedding":[1]}]})",
      R"({"data":[{"index":0.5,"embedding":[1]},{"index":1,"embedding":[1]}]})",
  };
  for (const char* body : embed_bodies) {
    auto r = openai::parse_embedding_response(body, 2);
    INFO(body);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
  }
}

TEST_CASE("wire: deeply nested and huge bodies do not crash", "[models][wire]") {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  CHECK(openai::parse_chat_response(deep).error().code == ErrorCode::bad_response);
  const std::string deep_obj = R"({"choices":[{"message":{"content":)" + std::string(50000, '[') + "]";
  CHECK(openai::parse_chat_response(deep_obj).error().code == ErrorCode::bad_response);
  const std::string big = R"({"choices":[{"message":{"content":")" + std::string(5'000'000, 'x') + R"("}}]})";
  auto r = openai::parse_chat_response(big);
  REQUIRE(r.ok());
  CHECK(r->text.size() == 5'000'000);
}

TEST_CASE("wire: server error messages from each server family", "[models][wire]") {
  CHECK(openai::server_error_message(R"({"error":{"message":"Rate limit reached","type":"requests"}})") ==
        "Rate limit reached");
  CHECK(openai::server_error_message(R"({"error":"model not found"})") == "model not found");  // Ollama
  CHECK(openai::server_error_message(R"({"detail":"Not Found"})") == "Not Found");                // FastAPI (vLLM)
  CHECK(openai::server_error_message(R"({"object":"error","message":"bad schema","code":400})") == "bad schema");
  CHECK(openai::server_error_message("") == "(empty body)");
  const std::string page(2000, 'h');
  CHECK(openai::server_error_message(page).size() <= 303);
}

TEST_CASE("wire: invalid UTF-8 in a prompt is sent replaced, not thrown", "[models][wire]") {
  ChatRequest r;
  r.messages = {{"user", std::string("caf\xc3") + "\xff"}};
  auto body = openai::chat_request_body(r, {.model = "m"});
  REQUIRE(body.ok());
  CHECK(body->find("\"temperature\"") != std::string::npos);
}
