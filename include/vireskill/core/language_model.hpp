#pragma once
// LanguageModel and Embedder: the model endpoints a host plugs in.
//
// Threading: implementations must be safe to call from several threads at
// once (rollouts run in parallel over tasks).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct Image {
  std::string mime_type = "image/png";  ///< image/png or image/jpeg
  std::vector<std::uint8_t> bytes;      ///< the encoded file
};

struct ChatMessage {
  std::string role;     ///< "system", "user" or "assistant"
  std::string content;  ///< text
  std::vector<Image> images;
};

/// A JSON schema the reply must follow (OpenAI's response_format json_schema).
struct ResponseSchema {
  std::string name;         ///< always sent (vLLM requires it)
  std::string schema_json;  ///< the schema document as JSON text
};

struct ChatRequest {
  std::vector<ChatMessage> messages;
  std::string model;              ///< "" = the implementation's configured model
  double temperature = 0.0;       ///< always sent (Ollama defaults to 1 when omitted)
  int max_tokens = 512;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> stop;
  std::optional<ResponseSchema> response_format;
  std::string phase;              ///< accounting label ("plan", "composer", "reflect", ...)
  CallControl control;
};

struct Completion {
  std::string text;
  std::string model;
  std::string finish_reason;
  long long prompt_tokens = 0;
  long long completion_tokens = 0;
  double latency_seconds = 0.0;
  int retries = 0;
};

/// One chat call. Non-virtual complete() validates the request and then
/// calls do_complete(); implementations override do_complete().
class VIRESKILL_EXPORT LanguageModel : public Interface {
 public:
  /// invalid_argument for an empty message list, a bad role, non-finite
  /// temperature or max_tokens < 1; cancelled when the stop token is set.
  Result<Completion> complete(const ChatRequest& request);
  /// A short name for logs and provenance, e.g. "openai:gpt-4.1-mini".
  [[nodiscard]] virtual std::string name() const = 0;

 protected:
  virtual Result<Completion> do_complete(const ChatRequest& request) = 0;
};

using Embedding = std::vector<float>;

/// Text embeddings. Vectors from different embedders are never mixed: the
/// skill store records name() and dimension() with every stored vector.
class VIRESKILL_EXPORT Embedder : public Interface {
 public:
  /// One vector per text, each of length dimension(). invalid_argument for no texts.
  Result<std::vector<Embedding>> embed(std::span<const std::string> texts);
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual int dimension() const = 0;

 protected:
  virtual Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) = 0;
};

}  // namespace vireskill
