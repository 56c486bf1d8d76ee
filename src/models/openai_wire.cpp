// The OpenAI wire format: request bodies and defensive response parsing.
#include "vireskill/models/openai_wire.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/json_internal.hpp"
#include "models/json_text.hpp"
#include "vireskill/core/encoding.hpp"

namespace vireskill::openai {
namespace {
using nlohmann::json;

Error bad(std::string msg) { return make_error(ErrorCode::bad_response, std::move(msg)); }

// Servers differ in what they leave out: absent and null members read the same.
using json_detail::optional_field;
const json* member(const json& j, const char* key) { return optional_field(j, key); }

long long token_count(const json* usage, const char* key) {
  if (!usage) return 0;
  const json* v = member(*usage, key);
  if (!v || !v->is_number()) return 0;
  const double d = v->get<double>();
  return (std::isfinite(d) && d >= 0 && d < 1e15) ? static_cast<long long>(d) : 0;
}

// message.content is a string on every server we know, but the API also
// allows an array of parts: join the text parts.
std::optional<std::string> content_text(const json& content) {
  if (content.is_string()) return content.get<std::string>();
  if (!content.is_array()) return std::nullopt;
  std::string out;
  for (const auto& part : content) {
    const json* text = member(part, "text");
    if (text && text->is_string()) out += text->get<std::string>();
  }
  return out;
}

Result<Embedding> embedding_vector(const json& value, std::size_t item) {
  const std::string where = "embeddings reply: data[" + std::to_string(item) + "].embedding";
  Embedding v;
  if (value.is_array()) {
    v.reserve(value.size());
    for (const auto& x : value) {
      if (!x.is_number()) return bad(where + " holds a non-number");
      const double d = x.get<double>();
      if (!std::isfinite(d)) return bad(where + " holds a non-finite number");
      v.push_back(static_cast<float>(d));
    }
  } else if (value.is_string()) {
    auto bytes = base64_decode(value.get_ref<const std::string&>());
    if (!bytes || bytes->size() % 4 != 0) return bad(where + " is not base64 float32 data");
    v.resize(bytes->size() / 4);
    for (std::size_t k = 0; k < v.size(); ++k) {
      // The wire order is little-endian, as is every platform we build for.
      std::uint32_t u = 0;
      for (int b = 3; b >= 0; --b) u = (u << 8) | (*bytes)[k * 4 + static_cast<std::size_t>(b)];
      float f;
      std::memcpy(&f, &u, sizeof f);
      if (!std::isfinite(f)) return bad(where + " holds a non-finite number");
      v[k] = f;
    }
  } else {
    return bad(where + " is neither a list of numbers nor a base64 string");
  }
  if (v.empty()) return bad(where + " is empty");
  return v;
}

Result<json> parse_body(std::string_view body, const char* what) {
  json j = json::parse(body.begin(), body.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    return bad(std::string(what) + " is not valid JSON (" + std::to_string(body.size()) +
               " bytes; truncated or garbled?): " + models_detail::snippet(body, 120));
  }
  if (!j.is_object()) return bad(std::string(what) + " is JSON but not an object");
  return j;
}
}  // namespace


Result<std::string> chat_request_body(const ChatRequest& request, const ChatWireOptions& options) {
  json body = json::object();
  body["model"] = options.model;
  json messages = json::array();
  for (const auto& m : request.messages) {
    json msg{{"role", m.role}};
    if (m.images.empty()) {
      // Plain string content: the form every server accepts.
      msg["content"] = m.content;
    } else {
      json parts = json::array();
      if (!m.content.empty()) parts.push_back({{"type", "text"}, {"text", m.content}});
      for (const auto& img : m.images) {
        parts.push_back({{"type", "image_url"},
                         {"image_url", {{"url", "data:" + img.mime_type + ";base64," + base64_encode(img.bytes)}}}});
      }
      msg["content"] = std::move(parts);
    }
    messages.push_back(std::move(msg));
  }
  body["messages"] = std::move(messages);
  // Always sent: Ollama's default is 1, which would make plans non-deterministic.
  body["temperature"] = request.temperature;
  body[options.max_tokens_field.empty() ? std::string("max_tokens") : options.max_tokens_field] = request.max_tokens;
  if (request.seed) body["seed"] = *request.seed;
  if (!request.stop.empty()) body["stop"] = request.stop;
  if (request.response_format) {
    const auto& schema_text = request.response_format->schema_json;
    json schema = json::parse(schema_text, nullptr, false);
    if (schema.is_discarded() || !schema.is_object())
      return make_error(ErrorCode::invalid_argument,
                        "response_format '" + request.response_format->name + "': schema_json is not a JSON object");
    body["response_format"] = {{"type", "json_schema"},
                               {"json_schema", {{"name", request.response_format->name}, {"schema", std::move(schema)}}}};
  }
  body["stream"] = false;
  return json_detail::dump(body);
}

Result<Completion> parse_chat_response(std::string_view body, bool expect_json_reply) {
  try {
    auto parsed = parse_body(body, "chat reply");
    if (!parsed) return std::move(parsed).error();
    const json& j = *parsed;
    if (member(j, "error")) return bad("chat reply carries an error: " + server_error_message(body));
    const json* choices = member(j, "choices");
    if (!choices || !choices->is_array() || choices->empty()) return bad("chat reply has no choices");
    const json& choice = (*choices)[0];
    const json* message = member(choice, "message");
    if (!message || !message->is_object()) return bad("chat reply: choices[0] has no message");
    Completion c;
    if (const json* fr = member(choice, "finish_reason"); fr && fr->is_string()) c.finish_reason = fr->get<std::string>();
    if (const json* model = member(j, "model"); model && model->is_string()) c.model = model->get<std::string>();
    const json* usage = member(j, "usage");
    c.prompt_tokens = token_count(usage, "prompt_tokens");
    c.completion_tokens = token_count(usage, "completion_tokens");
    const json* content = member(*message, "content");
    std::optional<std::string> text = content ? content_text(*content) : std::nullopt;
    if (!text) {
      if (const json* refusal = member(*message, "refusal"); refusal && refusal->is_string())
        return bad("the model refused: " + models_detail::snippet(refusal->get<std::string>(), 300));
      if (member(*message, "tool_calls")) return bad("chat reply holds tool calls, not text");
      return bad("chat reply: choices[0].message.content is missing or not text");
    }
    c.text = std::move(*text);
    if (expect_json_reply) {
      json reply = json::parse(c.text, nullptr, false);
      if (reply.is_discarded())
        return bad("reply is not JSON though a json_schema was requested (finish_reason '" + c.finish_reason +
                   "'): " + models_detail::snippet(c.text, 120));
    }
    return c;
  } catch (const std::exception& e) {
    // nlohmann accessors are guarded above; this is the last line of defence.
    return bad(std::string("chat reply could not be read: ") + e.what());
  }
}

std::string embedding_request_body(std::span<const std::string> texts, std::string_view model,
                                   std::string_view encoding) {
  json body{{"model", std::string(model)}, {"input", json::array()}, {"encoding_format", std::string(encoding)}};
  for (const auto& t : texts) body["input"].push_back(t);
  return json_detail::dump(body);
}

Result<std::vector<Embedding>> parse_embedding_response(std::string_view body, std::size_t expected_count) {
  try {
    auto parsed = parse_body(body, "embeddings reply");
    if (!parsed) return std::move(parsed).error();
    const json* data = member(*parsed, "data");
    if (!data || !data->is_array()) return bad("embeddings reply has no data list");
    if (data->size() != expected_count)
      return bad("embeddings reply has " + std::to_string(data->size()) + " vectors for " +
                 std::to_string(expected_count) + " texts");
    std::vector<Embedding> out(expected_count);
    std::vector<bool> seen(expected_count, false);
    for (std::size_t k = 0; k < data->size(); ++k) {
      const json& item = (*data)[k];
      std::size_t index = k;  // servers that omit "index" answer in input order
      if (const json* idx = member(item, "index")) {
        if (!idx->is_number_integer() && !idx->is_number_unsigned()) return bad("embeddings reply: bad index");
        const long long i = idx->get<long long>();
        if (i < 0 || static_cast<std::size_t>(i) >= expected_count)
          return bad("embeddings reply: index " + std::to_string(i) + " out of range");
        index = static_cast<std::size_t>(i);
      }
      if (seen[index]) return bad("embeddings reply: index " + std::to_string(index) + " appears twice");
      seen[index] = true;
      const json* vec = member(item, "embedding");
      if (!vec) return bad("embeddings reply: data[" + std::to_string(k) + "] has no embedding");
      auto v = embedding_vector(*vec, k);
      if (!v) return std::move(v).error();
      out[index] = std::move(*v);
    }
    for (const auto& v : out)
      if (v.size() != out.front().size()) return bad("embeddings reply: vectors differ in length");
    return out;
  } catch (const std::exception& e) {
    return bad(std::string("embeddings reply could not be read: ") + e.what());
  }
}

std::string server_error_message(std::string_view body) {
  try {
    json j = json::parse(body.begin(), body.end(), nullptr, false);
    if (!j.is_discarded()) {
      const json* err = member(j, "error");
      if (err && err->is_string()) return models_detail::snippet(err->get<std::string>(), 500);
      if (err && err->is_object()) {
        if (const json* m = member(*err, "message"); m && m->is_string())
          return models_detail::snippet(m->get<std::string>(), 500);
      }
      if (const json* d = member(j, "detail")) {
        if (d->is_string()) return models_detail::snippet(d->get<std::string>(), 500);
        return models_detail::snippet(json_detail::dump(*d), 300);
      }
      if (const json* m = member(j, "message"); m && m->is_string())
        return models_detail::snippet(m->get<std::string>(), 500);
    }
  } catch (const std::exception&) {
    // fall through to the raw snippet
  }
  if (body.empty()) return "(empty body)";
  return models_detail::snippet(body, 300);
}

}  // namespace vireskill::openai
