// ModelConfig: defaults, JSON files, the environment, validation, masking.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <optional>

#include "vireskill/models/model_config.hpp"

using namespace vireskill;

namespace {
// Sets (or unsets) an environment variable for one scope.
struct ScopedEnv {
  std::string name;
  std::optional<std::string> old;
  ScopedEnv(std::string n, const char* value) : name(std::move(n)) {
    if (const char* o = std::getenv(name.c_str())) old = o;
    if (value) ::setenv(name.c_str(), value, 1);
    else ::unsetenv(name.c_str());
  }
  ~ScopedEnv() {
    if (old) ::setenv(name.c_str(), old->c_str(), 1);
    else ::unsetenv(name.c_str());
  }
};
}  // namespace

TEST_CASE("config: the defaults are valid and point at OpenAI", "[models][config]") {
  ModelConfig c;
  CHECK(validate(c).ok());
  CHECK(c.base_url == "https://api.openai.com/v1");
  CHECK(c.code_model == "gpt-4.1-mini");
  CHECK(c.vision_model == "gpt-4o-mini");
}

TEST_CASE("config: a JSON document overrides the fields it names", "[models][config]") {
  auto c = model_config_from_json(R"({
    "schema": "vireskill.model_config/1",
    "base_url": "http://localhost:11434/v1",
    "code_model": "qwen2.5-coder:7b", "vision_model": "llava:7b", "embedding_model": "nomic-embed-text",
    "embedding_base_url": "http://localhost:8081/v1", "embedding_dimension": 768, "embedding_encoding": "base64",
    "connect_timeout_ms": 1500, "read_timeout_ms": 2500, "request_timeout_ms": 90000,
    "max_retries": 5, "initial_backoff_ms": 100, "max_backoff_ms": 1000, "max_retry_after_ms": 5000,
    "budget": {"max_calls": 200, "max_tokens": 100000},
    "max_tokens_field": "max_completion_tokens",
    "call_log_path": "run/calls.jsonl",
    "extra_headers": {"OpenAI-Organization": "org-1"}
  })");
  REQUIRE(c.ok());
  CHECK(c->base_url == "http://localhost:11434/v1");
  CHECK(c->code_model == "qwen2.5-coder:7b");
  CHECK(c->vision_model == "llava:7b");
  CHECK(c->embedding_model == "nomic-embed-text");
  CHECK(c->embedding_dimension == 768);
  CHECK(c->embedding_base_url == "http://localhost:8081/v1");
  CHECK(c->embedding_encoding == "base64");
  CHECK(c->connect_timeout.count() == 1500);
  CHECK(c->read_timeout.count() == 2500);
  CHECK(c->request_timeout.count() == 90000);
  CHECK(c->max_retries == 5);
  CHECK(c->initial_backoff.count() == 100);
  CHECK(c->max_backoff.count() == 1000);
  CHECK(c->max_retry_after.count() == 5000);
  CHECK(c->budget.max_calls == 200);
  CHECK(c->budget.max_tokens == 100000);
  CHECK(c->max_tokens_field == "max_completion_tokens");
  CHECK(c->call_log_path == "run/calls.jsonl");
  CHECK(c->extra_headers.at("OpenAI-Organization") == "org-1");
  CHECK(c->api_key.empty());
}

TEST_CASE("config: bad documents are typed errors naming the field", "[models][config]") {
  auto code = [](std::string_view text) { return model_config_from_json(text).error().code; };
  CHECK(code("{not json") == ErrorCode::parse_error);
  CHECK(code("[1,2]") == ErrorCode::parse_error);
  CHECK(code(R"({"base_urll": "http://x"})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"max_retries": "three"})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"max_retries": -1})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"base_url": "localhost:8000"})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"budget": {"max_calls": 1, "max_cost": 3}})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"embedding_encoding": "int8"})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"request_timeout_ms": 0})") == ErrorCode::invalid_argument);
  CHECK(code(R"({"schema": "vireskill.model_config/2"})") == ErrorCode::version_mismatch);
  auto typo = model_config_from_json(R"({"code_modle": "x"})");
  CHECK(typo.error().message.find("code_modle") != std::string::npos);
  // The key and the value, not "timeouts"; why the JSON is not JSON; a key given twice.
  auto negative = model_config_from_json(R"({"read_timeout_ms": -5})");
  CHECK(negative.error().message.find("read_timeout_ms") != std::string::npos);
  auto huge = model_config_from_json(R"({"read_timeout_ms": 1e400})");
  CHECK(huge.error().code == ErrorCode::parse_error);
  CHECK(huge.error().message.find("not valid JSON: ") != std::string::npos);
  CHECK(huge.error().message.size() > std::string("model config: not valid JSON: ").size() + 5);
  auto twice = model_config_from_json(R"({"code_model": "a", "code_model": "b"})");
  CHECK(twice.error().code == ErrorCode::invalid_argument);
  CHECK(twice.error().message.find("code_model: duplicate key") != std::string::npos);
}

TEST_CASE("config: api_key_env reads the key from a named variable", "[models][config]") {
  ScopedEnv key("VIRESKILL_TEST_KEY_VAR", "sk-from-env");
  auto c = model_config_from_json(R"({"api_key_env": "VIRESKILL_TEST_KEY_VAR"})");
  REQUIRE(c.ok());
  CHECK(c->api_key == "sk-from-env");
  ScopedEnv unset("VIRESKILL_TEST_KEY_UNSET", nullptr);
  auto missing = model_config_from_json(R"({"api_key_env": "VIRESKILL_TEST_KEY_UNSET"})");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().code == ErrorCode::invalid_argument);
}

TEST_CASE("config: files", "[models][config]") {
  const std::string path = "vireskill_test_model_config.json";
  {
    std::ofstream out(path);
    out << R"({"base_url": "http://127.0.0.1:8000/v1", "code_model": "Qwen/Qwen2.5-7B-Instruct"})";
  }
  auto c = model_config_from_file(path);
  REQUIRE(c.ok());
  CHECK(c->base_url == "http://127.0.0.1:8000/v1");
  CHECK(c->code_model == "Qwen/Qwen2.5-7B-Instruct");
  CHECK(c->vision_model == "gpt-4o-mini");  // untouched fields keep the base's values
  std::remove(path.c_str());
  auto missing = model_config_from_file("/nonexistent/vireskill.json");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().code == ErrorCode::io_error);
}

TEST_CASE("config: the conventional environment variables override", "[models][config]") {
  ScopedEnv a("OPENAI_BASE_URL", "http://gpu-box:8000/v1");
  ScopedEnv b("OPENAI_API_KEY", "sk-env-secret-9876");
  ScopedEnv c("VIRESKILL_MODEL", "code-env");
  ScopedEnv d("VIRESKILL_VISION_MODEL", "vision-env");
  ScopedEnv e("VIRESKILL_EMBED_MODEL", "");  // empty: keep the base value
  ModelConfig base;
  base.embedding_model = "embed-base";
  auto cfg = model_config_from_env(base);
  CHECK(cfg.base_url == "http://gpu-box:8000/v1");
  CHECK(cfg.api_key == "sk-env-secret-9876");
  CHECK(cfg.code_model == "code-env");
  CHECK(cfg.vision_model == "vision-env");
  CHECK(cfg.embedding_model == "embed-base");
  CHECK(model_configured_in_env());
  // describe() is for logs: the key never appears in it.
  CHECK(cfg.describe().find("sk-env-secret-9876") == std::string::npos);
  CHECK(cfg.describe().find("api_key=***") != std::string::npos);
}

TEST_CASE("config: nothing in the environment means no endpoint was asked for", "[models][config]") {
  ScopedEnv a("OPENAI_BASE_URL", nullptr);
  ScopedEnv b("OPENAI_API_KEY", nullptr);
  ScopedEnv c("VIRESKILL_MODEL", nullptr);
  CHECK_FALSE(model_configured_in_env());
  CHECK(model_config_from_env().base_url == ModelConfig{}.base_url);
}
