#pragma once
// The OpenAI-compatible client: one OpenAiEndpoint (HTTP transport, retries,
// budget, usage, call log) shared by an OpenAiClient (LanguageModel) and an
// OpenAiEmbedder (Embedder). Works against OpenAI, vLLM, Ollama and the
// llama.cpp server (docs/models.md lists their differences).
//
//   auto cfg = vireskill::model_config_from_env();
//   auto endpoint = vireskill::OpenAiEndpoint::create(cfg);   // Result<shared_ptr>
//   vireskill::OpenAiClient llm(*endpoint);
//   vireskill::OpenAiEmbedder embedder(*endpoint);
//
// Threading: every class here is safe to call from several threads at once.
// Each call blocks its calling thread; cancellation comes through the
// request's CallControl (checked every 20 ms while a request is in flight,
// and while waiting between retries).

#include <map>
#include <memory>
#include <string>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/models/model_config.hpp"

namespace vireskill {

class CallLog;

/// What an endpoint has spent since it was created or reset_usage() was called.
struct EndpointUsage {
  long long calls = 0;               ///< logical calls that reached the network (success or not)
  long long failed_calls = 0;        ///< of those, calls that ended in an error
  long long retries = 0;             ///< extra attempts over all calls
  long long prompt_tokens = 0;
  long long completion_tokens = 0;
  double backoff_seconds = 0.0;      ///< time spent waiting between attempts (computed, incl. Retry-After)
  /// Keyed by ChatRequest::phase ("embed" for embeddings), in the Rollout's
  /// form (seconds = wall time of the calls, retries included).
  std::map<std::string, ModelUsage> by_phase;
  [[nodiscard]] long long total_tokens() const { return prompt_tokens + completion_tokens; }
};

class VIRESKILL_EXPORT OpenAiEndpoint {
 public:
  /// invalid_argument for a config validate() rejects; io_error when
  /// config.call_log_path cannot be opened. `call_log` (optional) overrides
  /// config.call_log_path.
  static Result<std::shared_ptr<OpenAiEndpoint>> create(const ModelConfig& config,
                                                        std::shared_ptr<CallLog> call_log = nullptr);
  ~OpenAiEndpoint();
  OpenAiEndpoint(const OpenAiEndpoint&) = delete;
  OpenAiEndpoint& operator=(const OpenAiEndpoint&) = delete;

  [[nodiscard]] const ModelConfig& config() const;
  [[nodiscard]] EndpointUsage usage() const;
  /// Starts a new run: zeroes the usage, and with it the budget's count.
  void reset_usage();
  /// The call log in use, or null.
  [[nodiscard]] std::shared_ptr<CallLog> call_log() const;

  struct Impl;
  /// Internal: used by OpenAiClient and OpenAiEmbedder.
  [[nodiscard]] Impl& impl() const { return *impl_; }

 private:
  explicit OpenAiEndpoint(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// LanguageModel over POST {base_url}/chat/completions.
/// Model choice: request.model when set, else the vision model when any
/// message has images, else the code model.
/// Errors: model_unavailable (unreachable, timed out, 5xx after retries,
/// 401/403/404), rate_limited (429 after retries, or Retry-After over
/// max_retry_after), invalid_argument (the server rejected the request: 400,
/// 413, 422), bad_response (malformed/truncated body, wrong content type, no
/// content, not JSON though a schema was requested), budget_exceeded,
/// cancelled, deadline_exceeded. Server messages are included, the key masked.
class VIRESKILL_EXPORT OpenAiClient final : public LanguageModel {
 public:
  explicit OpenAiClient(std::shared_ptr<OpenAiEndpoint> endpoint);
  /// "openai:<code model>"
  [[nodiscard]] std::string name() const override;
  [[nodiscard]] const std::shared_ptr<OpenAiEndpoint>& endpoint() const { return endpoint_; }

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override;

 private:
  std::shared_ptr<OpenAiEndpoint> endpoint_;
};

/// Embedder over POST {base_url}/embeddings. dimension() is
/// config.embedding_dimension, or 0 until the first successful reply when
/// that is 0. Same error codes as OpenAiClient.
class VIRESKILL_EXPORT OpenAiEmbedder final : public Embedder {
 public:
  explicit OpenAiEmbedder(std::shared_ptr<OpenAiEndpoint> endpoint);
  ~OpenAiEmbedder() override;
  /// "openai:<embedding model>"
  [[nodiscard]] std::string name() const override;
  [[nodiscard]] int dimension() const override;
  /// The embedder's own stop token / deadline for the next calls (Embedder::embed takes none).
  void set_control(const CallControl& control);

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) override;

 private:
  std::shared_ptr<OpenAiEndpoint> endpoint_;
  struct State;  // the dimension and the control, under a lock
  std::unique_ptr<State> state_;
};

}  // namespace vireskill
