#pragma once
// The OpenAI chat/embeddings wire format, as pure functions: request bodies
// and response parsing without any transport. OpenAiClient uses them; a host
// with its own HTTP stack (or a fuzz target) can use them directly.
// Untrusted input: every parse function returns a typed error for any body,
// never throws and never crashes.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/language_model.hpp"
#include "vireskill/export.hpp"

namespace vireskill::openai {

struct ChatWireOptions {
  std::string model;                             ///< the resolved model name (never empty)
  std::string max_tokens_field = "max_tokens";   ///< or "max_completion_tokens"
};

/// The /chat/completions body. temperature is always present; images become
/// base64 data URLs (the only form Ollama accepts); response_format becomes
/// {"type":"json_schema","json_schema":{"name":..,"schema":..}}.
/// invalid_argument when response_format.schema_json is not a JSON object.
VIRESKILL_EXPORT Result<std::string> chat_request_body(const ChatRequest& request, const ChatWireOptions& options);

/// Parses a /chat/completions reply (choices[0].message.content, usage,
/// finish_reason, model). bad_response for malformed or truncated JSON, no
/// choices, null content, a refusal, or - when `expect_json_reply` - a reply
/// that is not valid JSON.
VIRESKILL_EXPORT Result<Completion> parse_chat_response(std::string_view body, bool expect_json_reply = false);

/// The /embeddings body: {"model":..,"input":[..],"encoding_format":..}. `input` is always a list.
VIRESKILL_EXPORT std::string embedding_request_body(std::span<const std::string> texts, std::string_view model,
                                                    std::string_view encoding = "float");

/// Parses an /embeddings reply (float arrays or base64 float32), ordered by
/// "index". bad_response when the count differs from `expected_count`, an
/// index is missing/duplicated, vectors differ in length, or a value is not finite.
VIRESKILL_EXPORT Result<std::vector<Embedding>> parse_embedding_response(std::string_view body,
                                                                         std::size_t expected_count);

/// The server's error text from an error body: OpenAI/vLLM/llama.cpp
/// {"error":{"message":..}}, Ollama {"error":".."}, FastAPI {"detail":..};
/// otherwise the start of the body (at most 300 bytes, never the whole page).
VIRESKILL_EXPORT std::string server_error_message(std::string_view body);

}  // namespace vireskill::openai
