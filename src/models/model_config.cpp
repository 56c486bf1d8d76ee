// ModelConfig: validation and loading from JSON files and the environment.
#include "vireskill/models/model_config.hpp"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "models/json_text.hpp"

namespace vireskill {
namespace {
using nlohmann::json;

Error invalid(std::string msg) { return make_error(ErrorCode::invalid_argument, "model config: " + std::move(msg)); }

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

}  // namespace

std::string ModelConfig::describe() const {
  std::ostringstream s;
  s << "base_url=" << base_url << " api_key=" << (api_key.empty() ? "(none)" : "***") << " code_model=" << code_model
    << " vision_model=" << vision_model << " embedding_model=" << embedding_model
    << " embedding_base_url=" << (embedding_base_url.empty() ? std::string("(base_url)") : embedding_base_url)
    << " connect_timeout_ms=" << connect_timeout.count() << " read_timeout_ms=" << read_timeout.count()
    << " request_timeout_ms=" << request_timeout.count() << " max_retries=" << max_retries
    << " budget.max_calls=" << budget.max_calls << " budget.max_tokens=" << budget.max_tokens;
  return s.str();
}

Result<void> validate(const ModelConfig& c) {
  if (c.base_url.rfind("http://", 0) != 0 && c.base_url.rfind("https://", 0) != 0)
    return invalid("base_url must start with http:// or https:// (got '" + c.base_url + "')");
  if (!c.embedding_base_url.empty() && c.embedding_base_url.rfind("http://", 0) != 0 &&
      c.embedding_base_url.rfind("https://", 0) != 0)
    return invalid("embedding_base_url must be empty or start with http:// or https://");
  if (c.code_model.empty()) return invalid("code_model is empty");
  if (c.vision_model.empty()) return invalid("vision_model is empty");
  if (c.embedding_model.empty()) return invalid("embedding_model is empty");
  if (c.embedding_dimension < 0) return invalid("embedding_dimension must be >= 0");
  if (c.embedding_encoding != "float" && c.embedding_encoding != "base64")
    return invalid("embedding_encoding must be \"float\" or \"base64\"");
  if (c.max_tokens_field != "max_tokens" && c.max_tokens_field != "max_completion_tokens")
    return invalid("max_tokens_field must be \"max_tokens\" or \"max_completion_tokens\"");
  using ms = std::chrono::milliseconds;
  if (c.connect_timeout <= ms::zero() || c.read_timeout <= ms::zero() || c.request_timeout <= ms::zero())
    return invalid("timeouts must be > 0 ms");
  if (c.max_retries < 0 || c.max_retries > 100) return invalid("max_retries must be in [0, 100]");
  if (c.initial_backoff < ms::zero() || c.max_backoff < ms::zero() || c.max_retry_after < ms::zero())
    return invalid("backoff durations must be >= 0 ms");
  if (c.budget.max_calls < 0 || c.budget.max_tokens < 0) return invalid("budget limits must be >= 0 (0 = none)");
  for (const auto& [k, v] : c.extra_headers) {
    if (k.empty() || k.find_first_of(":\r\n") != std::string::npos || v.find_first_of("\r\n") != std::string::npos)
      return invalid("extra header '" + k + "' has an invalid name or value");
  }
  return ok();
}

Result<ModelConfig> model_config_from_json(std::string_view text, const ModelConfig& base) {
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) return make_error(ErrorCode::parse_error, "model config: not valid JSON");
  if (!j.is_object()) return make_error(ErrorCode::parse_error, "model config: expected a JSON object");
  ModelConfig c = base;
  // Per-field readers; a wrong type names the field.
  auto str = [&](const json& v, const std::string& key, std::string& out) -> std::optional<Error> {
    if (!v.is_string()) return invalid(key + " must be a string");
    out = v.get<std::string>();
    return std::nullopt;
  };
  auto integer = [&](const json& v, const std::string& key, long long& out) -> std::optional<Error> {
    if (!v.is_number_integer() && !v.is_number_unsigned()) return invalid(key + " must be an integer");
    out = v.get<long long>();
    return std::nullopt;
  };
  auto millis = [&](const json& v, const std::string& key, std::chrono::milliseconds& out) -> std::optional<Error> {
    long long n = 0;
    if (auto e = integer(v, key, n)) return e;
    out = std::chrono::milliseconds(n);
    return std::nullopt;
  };
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const json& v = it.value();
    std::optional<Error> e;
    long long n = 0;
    if (key == "schema") {
      std::string s;
      e = str(v, key, s);
      if (!e && s != "vireskill.model_config/1") {
        if (s.rfind("vireskill.model_config/", 0) == 0)
          return make_error(ErrorCode::version_mismatch, "model config: schema '" + s + "' is newer than this build");
        e = invalid("schema must be \"vireskill.model_config/1\"");
      }
    } else if (key == "base_url") e = str(v, key, c.base_url);
    else if (key == "api_key") e = str(v, key, c.api_key);
    else if (key == "api_key_env") {
      std::string var;
      e = str(v, key, var);
      if (!e) {
        const std::string value = env(var.c_str());
        if (value.empty()) e = invalid("api_key_env names '" + var + "', which is not set");
        else c.api_key = value;
      }
    } else if (key == "code_model") e = str(v, key, c.code_model);
    else if (key == "vision_model") e = str(v, key, c.vision_model);
    else if (key == "embedding_model") e = str(v, key, c.embedding_model);
    else if (key == "embedding_base_url") e = str(v, key, c.embedding_base_url);
    else if (key == "embedding_encoding") e = str(v, key, c.embedding_encoding);
    else if (key == "max_tokens_field") e = str(v, key, c.max_tokens_field);
    else if (key == "call_log_path") e = str(v, key, c.call_log_path);
    else if (key == "embedding_dimension") {
      e = integer(v, key, n);
      if (!e) {
        if (n < 0 || n > 1'000'000) e = invalid("embedding_dimension out of range");
        else c.embedding_dimension = static_cast<int>(n);
      }
    } else if (key == "max_retries") {
      e = integer(v, key, n);
      if (!e) {
        if (n < 0 || n > 100) e = invalid("max_retries must be in [0, 100]");
        else c.max_retries = static_cast<int>(n);
      }
    } else if (key == "connect_timeout_ms") e = millis(v, key, c.connect_timeout);
    else if (key == "read_timeout_ms") e = millis(v, key, c.read_timeout);
    else if (key == "request_timeout_ms") e = millis(v, key, c.request_timeout);
    else if (key == "initial_backoff_ms") e = millis(v, key, c.initial_backoff);
    else if (key == "max_backoff_ms") e = millis(v, key, c.max_backoff);
    else if (key == "max_retry_after_ms") e = millis(v, key, c.max_retry_after);
    else if (key == "budget") {
      if (!v.is_object()) e = invalid("budget must be an object");
      for (auto b = v.begin(); !e && v.is_object() && b != v.end(); ++b) {
        if (b.key() == "max_calls") e = integer(b.value(), "budget.max_calls", c.budget.max_calls);
        else if (b.key() == "max_tokens") e = integer(b.value(), "budget.max_tokens", c.budget.max_tokens);
        else e = invalid("unknown key budget." + b.key());
      }
    } else if (key == "extra_headers") {
      if (!v.is_object()) e = invalid("extra_headers must be an object of strings");
      for (auto h = v.begin(); !e && v.is_object() && h != v.end(); ++h) {
        std::string value;
        e = str(h.value(), "extra_headers." + h.key(), value);
        if (!e) c.extra_headers[h.key()] = value;
      }
    } else {
      e = invalid("unknown key '" + key + "'");
    }
    if (e) return *e;
  }
  if (auto r = validate(c); !r) return r.error();
  return c;
}

Result<ModelConfig> model_config_from_file(const std::string& path, const ModelConfig& base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "model config: cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  auto r = model_config_from_json(s.str(), base);
  if (!r) return make_error(r.error().code, r.error().message + " (in " + path + ")");
  return r;
}

ModelConfig model_config_from_env(const ModelConfig& base) {
  ModelConfig c = base;
  auto take = [](const char* name, std::string& out) {
    std::string v = env(name);
    if (!v.empty()) out = std::move(v);
  };
  take("OPENAI_BASE_URL", c.base_url);
  take("OPENAI_API_KEY", c.api_key);
  take("VIRESKILL_MODEL", c.code_model);
  take("VIRESKILL_VISION_MODEL", c.vision_model);
  take("VIRESKILL_EMBED_MODEL", c.embedding_model);
  take("VIRESKILL_EMBED_BASE_URL", c.embedding_base_url);
  return c;
}

bool model_configured_in_env() {
  return !env("OPENAI_BASE_URL").empty() || !env("OPENAI_API_KEY").empty() || !env("VIRESKILL_MODEL").empty();
}

}  // namespace vireskill
