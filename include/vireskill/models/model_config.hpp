#pragma once
// ModelConfig: where the OpenAI-compatible endpoint is and how to call it.
//
// Load order (each layer overrides the one before): the struct's defaults,
// then a JSON config file (model_config_from_file), then the environment
// (model_config_from_env). The API key is never written to logs, errors or
// call logs; describe() masks it.

#include <chrono>
#include <map>
#include <string>
#include <string_view>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// A per-run ceiling on model use. 0 means "no limit". Counted by the
/// OpenAiEndpoint over chat and embedding calls alike.
struct ModelBudget {
  long long max_calls = 0;   ///< logical calls (a call and its retries count once)
  long long max_tokens = 0;  ///< prompt + completion tokens as reported by the server
};

struct ModelConfig {
  /// The API root, up to and including the version segment. OpenAI:
  /// https://api.openai.com/v1; vLLM: http://host:8000/v1; Ollama:
  /// http://host:11434/v1; llama.cpp server: http://host:8080/v1.
  std::string base_url = "https://api.openai.com/v1";
  /// Sent as "Authorization: Bearer <key>". Empty: no Authorization header
  /// (local servers usually need none).
  std::string api_key;
  std::string code_model = "gpt-4.1-mini";     ///< text-only chat requests (planner, composer, LMPs)
  std::string vision_model = "gpt-4o-mini";    ///< chat requests that carry images (reflection)
  std::string embedding_model = "text-embedding-3-small";
  /// Where /embeddings goes when it is another server (vLLM and llama.cpp
  /// serve one model each); "" = base_url. Same key.
  std::string embedding_base_url;
  /// Expected embedding length; 0 = learn it from the first reply (every later
  /// reply must match).
  int embedding_dimension = 0;
  /// "float" or "base64" (float32 little-endian; smaller replies).
  std::string embedding_encoding = "float";
  /// Name of the token-limit field: "max_tokens" (every server) or
  /// "max_completion_tokens" (OpenAI's newer reasoning models).
  std::string max_tokens_field = "max_tokens";

  std::chrono::milliseconds connect_timeout{10'000};   ///< TCP + TLS connect
  std::chrono::milliseconds read_timeout{60'000};      ///< longest silence while waiting for bytes
  std::chrono::milliseconds request_timeout{180'000};  ///< whole attempt, connect to last byte

  /// Retries after the first attempt, for 408/409/429/5xx and connection
  /// failures (refused, reset, timed out, truncated). Other 4xx never retry.
  int max_retries = 3;
  std::chrono::milliseconds initial_backoff{500};  ///< first wait; doubles per retry, with jitter
  std::chrono::milliseconds max_backoff{20'000};   ///< ceiling of the computed wait
  /// A server's Retry-After is honoured up to this; a longer request ends the
  /// call at once with rate_limited instead of sleeping for minutes.
  std::chrono::milliseconds max_retry_after{60'000};

  ModelBudget budget{};
  /// When not empty, every call is appended to this JSON-lines file (see CallLog).
  std::string call_log_path;
  /// Extra HTTP headers sent with every request (e.g. an organisation id).
  std::map<std::string, std::string> extra_headers;

  /// One line for logs and reports with the key masked ("sk-...abcd" -> "***").
  [[nodiscard]] VIRESKILL_EXPORT std::string describe() const;
};

/// invalid_argument naming the field for an empty/non-http(s) base URL, empty
/// model names, negative timeouts/retries/budgets, or an unknown encoding or
/// token field.
VIRESKILL_EXPORT Result<void> validate(const ModelConfig& config);

/// Reads a config document (format in docs/models.md) over `base`. Unknown
/// keys are invalid_argument (a typo never silently falls back to a default);
/// malformed JSON is parse_error. "api_key_env" names a variable to read the key from.
VIRESKILL_EXPORT Result<ModelConfig> model_config_from_json(std::string_view text, const ModelConfig& base = {});
/// io_error when the file cannot be read; otherwise as model_config_from_json.
VIRESKILL_EXPORT Result<ModelConfig> model_config_from_file(const std::string& path, const ModelConfig& base = {});
/// Overrides `base` with OPENAI_BASE_URL, OPENAI_API_KEY, VIRESKILL_MODEL,
/// VIRESKILL_VISION_MODEL, VIRESKILL_EMBED_MODEL and VIRESKILL_EMBED_BASE_URL
/// where set and non-empty.
VIRESKILL_EXPORT ModelConfig model_config_from_env(const ModelConfig& base = {});
/// True when OPENAI_BASE_URL, OPENAI_API_KEY or VIRESKILL_MODEL is set: the
/// caller asked for a real endpoint (DESIGN.md §7).
VIRESKILL_EXPORT bool model_configured_in_env();

}  // namespace vireskill
