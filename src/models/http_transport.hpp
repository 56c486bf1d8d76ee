#pragma once
// Private: one HTTP POST over libcurl, cancellable every 20 ms, with a read
// (idle) timeout. No retries and no API knowledge here: OpenAiEndpoint adds those.
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/control.hpp"

namespace vireskill::models_detail {

struct HttpRequest {
  std::string url;
  std::string body;
  std::vector<std::string> headers;  ///< "Name: value"
  std::chrono::milliseconds connect_timeout{10'000};
  std::chrono::milliseconds read_timeout{60'000};
  std::chrono::milliseconds request_timeout{180'000};
  CallControl control;
};

enum class TransportFailure {
  none,           ///< a complete HTTP response arrived (any status)
  connect,        ///< refused, unresolvable, or connect timed out
  timeout,        ///< request or read timeout
  reset,          ///< connection dropped, nothing or garbage received
  truncated,      ///< the body ended before its announced length
  too_large,      ///< the body exceeded the size cap
  cancelled,      ///< the caller's stop token
  deadline,       ///< the caller's deadline
  other,          ///< TLS or another libcurl failure (not retried)
};

struct HttpResponse {
  long status = 0;
  std::string body;
  std::string content_type;
  std::string retry_after;     ///< Retry-After header, if any
  std::string retry_after_ms;  ///< retry-after-ms header (OpenAI), if any
};

struct HttpOutcome {
  TransportFailure failure = TransportFailure::none;
  std::string detail;  ///< libcurl's message for a failure
  HttpResponse response;
};

/// Thread-safe. Keeps a few idle connections for reuse (keep-alive).
class HttpTransport {
 public:
  HttpTransport();
  ~HttpTransport();
  HttpTransport(const HttpTransport&) = delete;
  HttpTransport& operator=(const HttpTransport&) = delete;

  HttpOutcome post(const HttpRequest& request);

  /// The largest body accepted; larger replies are too_large.
  static constexpr std::size_t kMaxBodyBytes = 64u << 20;

 private:
  struct Connection;
  std::unique_ptr<Connection> acquire();
  void release(std::unique_ptr<Connection> c);
  std::mutex mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

/// Seconds to wait from Retry-After / retry-after-ms values ("" -> none).
/// Accepts delta-seconds (also fractional) and HTTP dates.
std::optional<std::chrono::milliseconds> parse_retry_after(const std::string& retry_after,
                                                           const std::string& retry_after_ms);

}  // namespace vireskill::models_detail
