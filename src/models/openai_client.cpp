// OpenAiEndpoint (retries, backoff, budget, usage, call log) and the
// OpenAiClient / OpenAiEmbedder built on it.
#include "vireskill/models/openai_client.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <condition_variable>
#include <random>

#include "models/http_transport.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/models/call_log.hpp"
#include "vireskill/models/openai_wire.hpp"

namespace vireskill {
namespace {
using models_detail::HttpOutcome;
using models_detail::TransportFailure;
using std::chrono::milliseconds;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool has_images(const ChatRequest& r) {
  return std::any_of(r.messages.begin(), r.messages.end(), [](const ChatMessage& m) { return !m.images.empty(); });
}

// A failed attempt: its error, whether trying again can help, and how long the server asked us to wait.
struct AttemptError {
  Error error;
  bool retryable = false;
  std::optional<milliseconds> retry_after;
};

AttemptError classify(const HttpOutcome& out, const std::string& what) {
  using F = TransportFailure;
  switch (out.failure) {
    case F::none: break;
    case F::connect: return {make_error(ErrorCode::model_unavailable, what + ": cannot connect: " + out.detail), true};
    case F::timeout: return {make_error(ErrorCode::model_unavailable, what + ": timed out: " + out.detail), true};
    case F::reset: return {make_error(ErrorCode::model_unavailable, what + ": connection failed: " + out.detail), true};
    case F::truncated:
      return {make_error(ErrorCode::bad_response, what + ": reply body truncated: " + out.detail), true};
    case F::too_large: return {make_error(ErrorCode::bad_response, what + ": " + out.detail), false};
    case F::cancelled: return {make_error(ErrorCode::cancelled, what + ": cancelled by the caller"), false};
    case F::deadline: return {make_error(ErrorCode::deadline_exceeded, what + ": the caller's deadline passed"), false};
    case F::other: return {make_error(ErrorCode::model_unavailable, what + ": " + out.detail), false};
  }
  const long s = out.response.status;
  const std::string status = what + ": HTTP " + std::to_string(s);
  auto server = [&] { return openai::server_error_message(out.response.body); };
  auto wait = models_detail::parse_retry_after(out.response.retry_after, out.response.retry_after_ms);
  if (s == 429) return {make_error(ErrorCode::rate_limited, status + ": " + server()), true, wait};
  if (s == 408 || s == 409 || s >= 500)
    return {make_error(ErrorCode::model_unavailable, status + ": " + server()), true, wait};
  if (s == 400 || s == 413 || s == 422)
    return {make_error(ErrorCode::invalid_argument, status + " (the server rejected the request): " + server()), false};
  if (s == 401 || s == 403)
    return {make_error(ErrorCode::model_unavailable, status + " (check the API key): " + server()), false};
  if (s == 404)
    return {make_error(ErrorCode::model_unavailable, status + " (check base_url and the model name): " + server()),
            false};
  return {make_error(ErrorCode::model_unavailable, status + ": " + server()), false};
}

}  // namespace

struct OpenAiEndpoint::Impl {
  ModelConfig config;
  std::shared_ptr<CallLog> log;
  models_detail::HttpTransport http;
  mutable std::mutex mutex;  // guards usage and rng
  EndpointUsage usage;
  std::mt19937_64 rng{std::random_device{}()};

  [[nodiscard]] std::string redact(std::string text) const {
    // A server may echo the key back (e.g. "Incorrect API key provided: sk-...").
    const std::string& key = config.api_key;
    if (key.size() < 4) return text;
    for (auto pos = text.find(key); pos != std::string::npos; pos = text.find(key, pos + 3)) text.replace(pos, key.size(), "***");
    return text;
  }

  [[nodiscard]] std::string url(std::string_view path) const {
    std::string base =
        (path == "/embeddings" && !config.embedding_base_url.empty()) ? config.embedding_base_url : config.base_url;
    while (!base.empty() && base.back() == '/') base.pop_back();
    return base + std::string(path);
  }

  // Reserves one call of the budget, or says why not.
  std::optional<Error> reserve(const std::string& phase) {
    std::lock_guard lock(mutex);
    const auto& b = config.budget;
    if (b.max_calls > 0 && usage.calls >= b.max_calls)
      return make_error(ErrorCode::budget_exceeded,
                        "model call budget spent: " + std::to_string(usage.calls) + " of " + std::to_string(b.max_calls) + " calls");
    if (b.max_tokens > 0 && usage.total_tokens() >= b.max_tokens)
      return make_error(ErrorCode::budget_exceeded, "model token budget spent: " + std::to_string(usage.total_tokens()) +
                                                        " of " + std::to_string(b.max_tokens) + " tokens");
    ++usage.calls;
    ++usage.by_phase[phase].calls;
    return std::nullopt;
  }

  void account(const std::string& phase, bool failed, int retries, long long prompt, long long completion,
               double seconds) {
    std::lock_guard lock(mutex);
    if (failed) ++usage.failed_calls;
    usage.retries += retries;
    usage.prompt_tokens += prompt;
    usage.completion_tokens += completion;
    auto& p = usage.by_phase[phase];
    p.prompt_tokens += prompt;
    p.completion_tokens += completion;
    p.seconds += seconds;
  }

  milliseconds backoff(int retry) {
    const double base = std::min(static_cast<double>(config.initial_backoff.count()) * std::pow(2.0, retry),
                                 static_cast<double>(config.max_backoff.count()));
    std::lock_guard lock(mutex);
    // "Equal jitter": half fixed, half random, so parallel workers spread out.
    std::uniform_real_distribution<double> u(0.5, 1.0);
    return milliseconds(static_cast<long long>(base * u(rng)));
  }

  // Sleeps `d` unless the caller stops first. False when stopped.
  static bool wait(milliseconds d, const CallControl& control) {
    std::mutex m;
    std::condition_variable_any cv;
    std::unique_lock lock(m);
    return !cv.wait_for(lock, control.stop, d, [] { return false; }) && !control.stop_requested();
  }

  // POSTs `body` to `path` with retries. On success returns the body of a 2xx JSON reply.
  Result<std::string> post(std::string_view path, const std::string& body, const CallControl& control, int& retries) {
    models_detail::HttpRequest req;
    req.url = url(path);
    req.body = body;
    if (!config.api_key.empty()) req.headers.push_back("Authorization: Bearer " + config.api_key);
    for (const auto& [k, v] : config.extra_headers) req.headers.push_back(k + ": " + v);
    req.connect_timeout = config.connect_timeout;
    req.read_timeout = config.read_timeout;
    req.request_timeout = config.request_timeout;
    req.control = control;
    const std::string what = "POST " + req.url;
    retries = 0;
    for (int attempt = 0;; ++attempt) {
      if (control.stop_requested()) return make_error(ErrorCode::cancelled, what + ": cancelled by the caller");
      if (control.expired()) return make_error(ErrorCode::deadline_exceeded, what + ": the caller's deadline passed");
      HttpOutcome out = http.post(req);
      if (out.failure == TransportFailure::none && out.response.status >= 200 && out.response.status < 300) {
        const auto& ct = out.response.content_type;
        if (ct.find("json") == std::string::npos)
          return make_error(ErrorCode::bad_response,
                            redact(what + ": expected an application/json reply, got '" +
                                   (ct.empty() ? std::string("no content type") : ct) +
                                   "': " + openai::server_error_message(out.response.body)));
        return std::move(out.response.body);
      }
      AttemptError failure = classify(out, what);
      failure.error.message = redact(std::move(failure.error.message));
      const int attempts = attempt + 1;
      if (!failure.retryable || attempt >= config.max_retries) {
        if (attempts > 1) failure.error.message += " (after " + std::to_string(attempts) + " attempts)";
        return failure.error;
      }
      milliseconds delay = backoff(attempt);
      if (failure.retry_after) {
        if (*failure.retry_after > config.max_retry_after) {
          failure.error.message += " (the server asked to retry after " + std::to_string(failure.retry_after->count()) +
                                   " ms, more than max_retry_after " + std::to_string(config.max_retry_after.count()) +
                                   " ms)";
          return failure.error;
        }
        delay = std::max(delay, *failure.retry_after);
      }
      if (control.deadline != Clock::time_point::max() && Clock::now() + delay >= control.deadline)
        return make_error(ErrorCode::deadline_exceeded,
                          "the caller's deadline leaves no time to retry after: " + failure.error.describe());
      vireskill::log(LogLevel::info, "models.openai",
          failure.error.describe() + "; retrying in " + std::to_string(delay.count()) + " ms");
      if (!wait(delay, control))
        return make_error(ErrorCode::cancelled, "cancelled while waiting to retry after: " + failure.error.describe());
      {
        std::lock_guard lock(mutex);
        usage.backoff_seconds += std::chrono::duration<double>(delay).count();
      }
      ++retries;
    }
  }
};

OpenAiEndpoint::OpenAiEndpoint(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OpenAiEndpoint::~OpenAiEndpoint() = default;

Result<std::shared_ptr<OpenAiEndpoint>> OpenAiEndpoint::create(const ModelConfig& config,
                                                               std::shared_ptr<CallLog> call_log) {
  if (auto v = validate(config); !v) return v.error();
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  if (call_log) {
    impl->log = std::move(call_log);
  } else if (!config.call_log_path.empty()) {
    auto opened = CallLog::open(config.call_log_path);
    if (!opened) return opened.error();
    impl->log = std::move(*opened);
  }
  log(LogLevel::debug, "models.openai", "endpoint: " + config.describe());
  return std::shared_ptr<OpenAiEndpoint>(new OpenAiEndpoint(std::move(impl)));
}

const ModelConfig& OpenAiEndpoint::config() const { return impl_->config; }
EndpointUsage OpenAiEndpoint::usage() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->usage;
}
void OpenAiEndpoint::reset_usage() {
  std::lock_guard lock(impl_->mutex);
  impl_->usage = EndpointUsage{};
}
std::shared_ptr<CallLog> OpenAiEndpoint::call_log() const { return impl_->log; }

// ---------------------------------------------------------------------------

OpenAiClient::OpenAiClient(std::shared_ptr<OpenAiEndpoint> endpoint) : endpoint_(std::move(endpoint)) {
  assert(endpoint_ && "OpenAiClient needs an endpoint");
}

std::string OpenAiClient::name() const { return "openai:" + endpoint_->config().code_model; }

Result<Completion> OpenAiClient::do_complete(const ChatRequest& request) {
  auto& impl = endpoint_->impl();
  const auto& cfg = impl.config;
  const auto t0 = Clock::now();
  int retries = 0;
  auto finish = [&](Result<Completion> r) -> Result<Completion> {
    if (r) {
      r->latency_seconds = seconds_since(t0);
      r->retries = retries;
    }
    if (impl.log) {
      auto written = impl.log->record_chat(name(), request, r, seconds_since(t0), retries);
      if (!written) log(LogLevel::warning, "models.openai", "call log: " + written.error().describe());
    }
    return r;
  };
  const std::string model = !request.model.empty() ? request.model
                            : has_images(request) ? cfg.vision_model
                                                  : cfg.code_model;
  auto body = openai::chat_request_body(request, {.model = model, .max_tokens_field = cfg.max_tokens_field});
  if (!body) return finish(std::move(body).error());
  if (auto refused = impl.reserve(request.phase)) return finish(*refused);
  auto reply = impl.post("/chat/completions", *body, request.control, retries);
  if (!reply) {
    impl.account(request.phase, true, retries, 0, 0, seconds_since(t0));
    return finish(std::move(reply).error());
  }
  auto completion = openai::parse_chat_response(*reply, request.response_format.has_value());
  if (!completion) {
    impl.account(request.phase, true, retries, 0, 0, seconds_since(t0));
    return finish(make_error(completion.error().code, impl.redact(completion.error().message)));
  }
  if (completion->model.empty()) completion->model = model;
  impl.account(request.phase, false, retries, completion->prompt_tokens, completion->completion_tokens,
               seconds_since(t0));
  return finish(std::move(completion));
}

// ---------------------------------------------------------------------------

/// What changes after construction: the dimension (fixed by the first reply
/// when the config left it open) and the control for the next calls.
struct OpenAiEmbedder::State {
  mutable std::mutex mutex;
  int dimension = 0;
  CallControl control;
};

OpenAiEmbedder::OpenAiEmbedder(std::shared_ptr<OpenAiEndpoint> endpoint)
    : endpoint_(std::move(endpoint)), state_(std::make_unique<State>()) {
  state_->dimension = endpoint_->config().embedding_dimension;
}
OpenAiEmbedder::~OpenAiEmbedder() = default;

std::string OpenAiEmbedder::name() const { return "openai:" + endpoint_->config().embedding_model; }

int OpenAiEmbedder::dimension() const {
  std::lock_guard lock(state_->mutex);
  return state_->dimension;
}

void OpenAiEmbedder::set_control(const CallControl& control) {
  std::lock_guard lock(state_->mutex);
  state_->control = control;
}

Result<std::vector<Embedding>> OpenAiEmbedder::do_embed(std::span<const std::string> texts) {
  auto& impl = endpoint_->impl();
  const auto& cfg = impl.config;
  CallControl control;
  {
    std::lock_guard lock(state_->mutex);
    control = state_->control;
  }
  const auto t0 = Clock::now();
  int retries = 0;
  auto finish = [&](Result<std::vector<Embedding>> r) {
    if (impl.log) {
      auto written = impl.log->record_embedding(name(), texts, r, seconds_since(t0), retries);
      if (!written) log(LogLevel::warning, "models.openai", "call log: " + written.error().describe());
    }
    return r;
  };
  if (control.stop_requested()) return finish(make_error(ErrorCode::cancelled, "embedding cancelled before the call"));
  if (control.expired()) return finish(make_error(ErrorCode::deadline_exceeded, "embedding deadline already passed"));
  if (auto refused = impl.reserve("embed")) return finish(*refused);
  const std::string body = openai::embedding_request_body(texts, cfg.embedding_model, cfg.embedding_encoding);
  auto reply = impl.post("/embeddings", body, control, retries);
  if (!reply) {
    impl.account("embed", true, retries, 0, 0, seconds_since(t0));
    return finish(std::move(reply).error());
  }
  auto vectors = openai::parse_embedding_response(*reply, texts.size());
  if (!vectors) {
    impl.account("embed", true, retries, 0, 0, seconds_since(t0));
    return finish(std::move(vectors).error());
  }
  impl.account("embed", false, retries, 0, 0, seconds_since(t0));
  {
    std::lock_guard lock(state_->mutex);
    const int got = static_cast<int>(vectors->front().size());
    // The first reply fixes the dimension when the config left it open.
    if (state_->dimension == 0) state_->dimension = got;
  }
  return finish(std::move(vectors));
}

}  // namespace vireskill
