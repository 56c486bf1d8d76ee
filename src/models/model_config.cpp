// ModelConfig: validation and loading from JSON files and the environment.
#include "vireskill/models/model_config.hpp"

#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/json_internal.hpp"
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
  for (const auto& [key, value] : {std::pair{"connect_timeout_ms", c.connect_timeout},
                                   std::pair{"read_timeout_ms", c.read_timeout},
                                   std::pair{"request_timeout_ms", c.request_timeout}})
    if (value <= ms::zero())
      return invalid(std::string(key) + " must be > 0 ms (got " + std::to_string(value.count()) + ")");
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

namespace {
namespace jd = json_detail;

std::chrono::milliseconds millis(const json& v, const std::string& path) {
  return std::chrono::milliseconds(jd::integer(v, path));
}

int bounded_int(const json& v, const std::string& path, long long lo, long long hi) {
  const long long n = jd::integer(v, path);
  if (n < lo || n > hi) jd::fail(path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(n);
}

// One member of the document; a wrong type or value names its path.
void read_member(const std::string& key, const json& v, ModelConfig& c) {
  const std::string path = jd::member_path("$", key);
  std::map<std::string, std::string*> strings = {
      {"base_url", &c.base_url},         {"api_key", &c.api_key},
      {"code_model", &c.code_model},     {"vision_model", &c.vision_model},
      {"embedding_model", &c.embedding_model}, {"embedding_base_url", &c.embedding_base_url},
      {"embedding_encoding", &c.embedding_encoding}, {"max_tokens_field", &c.max_tokens_field},
      {"call_log_path", &c.call_log_path}};
  std::map<std::string, std::chrono::milliseconds*> durations = {
      {"connect_timeout_ms", &c.connect_timeout}, {"read_timeout_ms", &c.read_timeout},
      {"request_timeout_ms", &c.request_timeout}, {"initial_backoff_ms", &c.initial_backoff},
      {"max_backoff_ms", &c.max_backoff},         {"max_retry_after_ms", &c.max_retry_after}};
  if (auto s = strings.find(key); s != strings.end()) {
    *s->second = jd::str(v, path);
  } else if (auto d = durations.find(key); d != durations.end()) {
    *d->second = millis(v, path);
  } else if (key == "api_key_env") {
    const std::string var = jd::str(v, path);
    const std::string value = env(var.c_str());
    if (value.empty()) jd::fail(path, "names '" + var + "', which is not set");
    c.api_key = value;
  } else if (key == "embedding_dimension") {
    c.embedding_dimension = bounded_int(v, path, 0, 1'000'000);
  } else if (key == "max_retries") {
    c.max_retries = bounded_int(v, path, 0, 100);
  } else if (key == "budget") {
    jd::object(v, path);
    for (auto b = v.begin(); b != v.end(); ++b) {
      const std::string bp = jd::member_path(path, b.key());
      if (b.key() == "max_calls") c.budget.max_calls = jd::integer(b.value(), bp);
      else if (b.key() == "max_tokens") c.budget.max_tokens = jd::integer(b.value(), bp);
      else jd::fail(bp, "unknown key budget." + b.key());
    }
  } else if (key == "extra_headers") {
    jd::object(v, path);
    for (auto h = v.begin(); h != v.end(); ++h) c.extra_headers[h.key()] = jd::str(h.value(), jd::member_path(path, h.key()));
  } else {
    jd::fail(path, "unknown key '" + key + "'");
  }
}
}  // namespace

Result<ModelConfig> model_config_from_json(std::string_view text, const ModelConfig& base) {
  auto parsed = jd::parse(text);  // says where and why (a number that overflows, a stray comma)
  if (!parsed) return make_error(ErrorCode::parse_error, "model config: not valid JSON: " + parsed.error().message);
  json j = std::move(*parsed);
  if (auto twice = jd::duplicate_key(text))
    return invalid("model config: " + *twice + ": duplicate key (a key may be given once)");
  if (!j.is_object()) return make_error(ErrorCode::parse_error, "model config: expected a JSON object");
  ModelConfig c = base;
  if (const json* schema = jd::optional_field(j, "schema")) {
    const std::string s = schema->is_string() ? schema->get<std::string>() : std::string();
    if (s != "vireskill.model_config/1") {
      if (s.rfind("vireskill.model_config/", 0) == 0)
        return make_error(ErrorCode::version_mismatch, "model config: schema '" + s + "' is newer than this build");
      return invalid("$.schema: must be \"vireskill.model_config/1\"");
    }
  }
  // A wrong type or value in a config is the caller's argument: invalid_argument, naming the path.
  try {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "schema") read_member(it.key(), it.value(), c);
  } catch (const jd::ReadError& e) {
    return invalid(e.what());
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
