// libcurl transport: the multi interface drives one easy handle so the call
// can notice a stop request or an idle connection within 20 ms.
#include "models/http_transport.hpp"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <ctime>
#include <optional>

#include "vireskill/core/encoding.hpp"

namespace vireskill::models_detail {
namespace {

void global_init_once() {
  // curl_global_init is not thread-safe: run it exactly once.
  static std::once_flag flag;
  std::call_once(flag, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

struct Exchange {
  HttpResponse* response = nullptr;
  const CallControl* control = nullptr;
  Clock::time_point last_activity;
  curl_off_t last_down = 0, last_up = 0;
  bool too_large = false;
};

std::string trim(std::string s) {
  auto not_space = [](unsigned char ch) { return !std::isspace(ch); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

size_t on_body(char* data, size_t size, size_t count, void* user) {
  auto* ex = static_cast<Exchange*>(user);
  const size_t n = size * count;
  if (ex->response->body.size() + n > HttpTransport::kMaxBodyBytes) {
    ex->too_large = true;
    return 0;  // makes libcurl stop with CURLE_WRITE_ERROR
  }
  ex->response->body.append(data, n);
  ex->last_activity = Clock::now();
  return n;
}

size_t on_header(char* data, size_t size, size_t count, void* user) {
  auto* ex = static_cast<Exchange*>(user);
  const size_t n = size * count;
  std::string line(data, n);
  ex->last_activity = Clock::now();
  if (line.rfind("HTTP/", 0) == 0) {
    // A new response (after a 100 Continue, say): forget earlier headers.
    ex->response->retry_after.clear();
    ex->response->retry_after_ms.clear();
    return n;
  }
  const auto colon = line.find(':');
  if (colon == std::string::npos) return n;
  const std::string name = ascii_lower(line.substr(0, colon));
  if (name == "retry-after") ex->response->retry_after = trim(line.substr(colon + 1));
  if (name == "retry-after-ms") ex->response->retry_after_ms = trim(line.substr(colon + 1));
  return n;
}

int on_progress(void* user, curl_off_t dltotal, curl_off_t dlnow, curl_off_t ultotal, curl_off_t ulnow) {
  (void)dltotal;
  (void)ultotal;
  auto* ex = static_cast<Exchange*>(user);
  if (dlnow != ex->last_down || ulnow != ex->last_up) {
    ex->last_down = dlnow;
    ex->last_up = ulnow;
    ex->last_activity = Clock::now();
  }
  // Non-zero aborts the transfer (CURLE_ABORTED_BY_CALLBACK).
  return ex->control->stop_requested() ? 1 : 0;
}

long clamp_ms(std::chrono::milliseconds ms) {
  return static_cast<long>(std::clamp<long long>(ms.count(), 1, 24LL * 3600 * 1000));
}

}  // namespace

struct HttpTransport::Connection {
  CURLM* multi = nullptr;
  CURL* easy = nullptr;
  ~Connection() {
    if (easy) curl_easy_cleanup(easy);
    if (multi) curl_multi_cleanup(multi);
  }
};

HttpTransport::HttpTransport() { global_init_once(); }
HttpTransport::~HttpTransport() = default;

std::unique_ptr<HttpTransport::Connection> HttpTransport::acquire() {
  {
    std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      auto c = std::move(idle_.back());
      idle_.pop_back();
      return c;
    }
  }
  auto c = std::make_unique<Connection>();
  c->multi = curl_multi_init();
  c->easy = curl_easy_init();
  if (!c->multi || !c->easy) return nullptr;
  return c;
}

void HttpTransport::release(std::unique_ptr<Connection> c) {
  curl_easy_reset(c->easy);  // keeps the multi handle's connection cache
  std::lock_guard lock(mutex_);
  if (idle_.size() < 8) idle_.push_back(std::move(c));
}

HttpOutcome HttpTransport::post(const HttpRequest& request) {
  HttpOutcome out;
  auto conn = acquire();
  if (!conn) {
    out.failure = TransportFailure::other;
    out.detail = "libcurl could not create a handle";
    return out;
  }
  CURL* e = conn->easy;
  Exchange ex;
  ex.response = &out.response;
  ex.control = &request.control;
  ex.last_activity = Clock::now();
  char error_buffer[CURL_ERROR_SIZE] = {0};

  curl_slist* headers = nullptr;
  headers = curl_slist_append(headers, "Content-Type: application/json");
  headers = curl_slist_append(headers, "Accept: application/json");
  headers = curl_slist_append(headers, "Expect:");  // no 100-continue round trip for large (image) bodies
  for (const auto& h : request.headers) headers = curl_slist_append(headers, h.c_str());

  // The whole attempt may not outlive the caller's deadline.
  auto total = request.request_timeout;
  bool deadline_bound = false;
  if (request.control.deadline != Clock::time_point::max()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(request.control.deadline - Clock::now());
    if (left < total) {
      total = std::max(left, std::chrono::milliseconds(1));
      deadline_bound = true;
    }
  }

  curl_easy_setopt(e, CURLOPT_URL, request.url.c_str());
  curl_easy_setopt(e, CURLOPT_POST, 1L);
  curl_easy_setopt(e, CURLOPT_POSTFIELDS, request.body.data());
  curl_easy_setopt(e, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(request.body.size()));
  curl_easy_setopt(e, CURLOPT_HTTPHEADER, headers);
  curl_easy_setopt(e, CURLOPT_NOSIGNAL, 1L);  // signals and threads do not mix
  curl_easy_setopt(e, CURLOPT_CONNECTTIMEOUT_MS, clamp_ms(request.connect_timeout));
  curl_easy_setopt(e, CURLOPT_TIMEOUT_MS, clamp_ms(total));
  curl_easy_setopt(e, CURLOPT_ACCEPT_ENCODING, "");  // whatever this libcurl can decode
  curl_easy_setopt(e, CURLOPT_WRITEFUNCTION, on_body);
  curl_easy_setopt(e, CURLOPT_WRITEDATA, &ex);
  curl_easy_setopt(e, CURLOPT_HEADERFUNCTION, on_header);
  curl_easy_setopt(e, CURLOPT_HEADERDATA, &ex);
  curl_easy_setopt(e, CURLOPT_NOPROGRESS, 0L);
  curl_easy_setopt(e, CURLOPT_XFERINFOFUNCTION, on_progress);
  curl_easy_setopt(e, CURLOPT_XFERINFODATA, &ex);
  curl_easy_setopt(e, CURLOPT_ERRORBUFFER, error_buffer);

  enum class Abort { none, cancelled, idle } abort = Abort::none;
  bool connected = false;
  CURLcode result = CURLE_OK;
  curl_multi_add_handle(conn->multi, e);
  int running = 0;
  CURLMcode mc = curl_multi_perform(conn->multi, &running);
  while (mc == CURLM_OK && running) {
    if (request.control.stop_requested()) {
      abort = Abort::cancelled;
      break;
    }
    if (!connected) {
      // A fresh connection has a connect time; a reused keep-alive one has
      // none (0) but reaches "pre-transfer" as soon as the request goes out.
      curl_off_t connect_us = 0, pretransfer_us = 0;
      const bool fresh = curl_easy_getinfo(e, CURLINFO_CONNECT_TIME_T, &connect_us) == CURLE_OK && connect_us > 0;
      const bool reused =
          curl_easy_getinfo(e, CURLINFO_PRETRANSFER_TIME_T, &pretransfer_us) == CURLE_OK && pretransfer_us > 0;
      if (fresh || reused || ex.last_up > 0) {
        connected = true;
        ex.last_activity = Clock::now();  // the idle clock starts once connected
      }
    } else if (Clock::now() - ex.last_activity > request.read_timeout) {
      abort = Abort::idle;
      break;
    }
    mc = curl_multi_poll(conn->multi, nullptr, 0, 20, nullptr);
    if (mc != CURLM_OK) break;
    mc = curl_multi_perform(conn->multi, &running);
  }
  if (abort == Abort::none) {
    if (mc != CURLM_OK) {
      result = CURLE_FAILED_INIT;
      std::snprintf(error_buffer, sizeof error_buffer, "%s", curl_multi_strerror(mc));
    } else {
      int queued = 0;
      while (CURLMsg* msg = curl_multi_info_read(conn->multi, &queued))
        if (msg->msg == CURLMSG_DONE && msg->easy_handle == e) result = msg->data.result;
    }
  }
  curl_multi_remove_handle(conn->multi, e);
  curl_easy_getinfo(e, CURLINFO_RESPONSE_CODE, &out.response.status);
  char* content_type = nullptr;
  if (curl_easy_getinfo(e, CURLINFO_CONTENT_TYPE, &content_type) == CURLE_OK && content_type)
    out.response.content_type = content_type;
  curl_slist_free_all(headers);

  // The transfer may have connected between the last poll and its end.
  if (!connected) {
    curl_off_t connect_us = 0, pretransfer_us = 0;
    connected = (curl_easy_getinfo(e, CURLINFO_CONNECT_TIME_T, &connect_us) == CURLE_OK && connect_us > 0) ||
                (curl_easy_getinfo(e, CURLINFO_PRETRANSFER_TIME_T, &pretransfer_us) == CURLE_OK && pretransfer_us > 0);
  }
  const std::string detail = error_buffer[0] ? std::string(error_buffer) : std::string(curl_easy_strerror(result));
  if (abort == Abort::cancelled) {
    out.failure = TransportFailure::cancelled;
    out.detail = "cancelled by the caller";
  } else if (abort == Abort::idle) {
    out.failure = TransportFailure::timeout;
    out.detail = "no data for " + std::to_string(request.read_timeout.count()) + " ms (read timeout)";
  } else {
    switch (result) {
      case CURLE_OK: out.failure = TransportFailure::none; break;
      case CURLE_COULDNT_CONNECT:
      case CURLE_COULDNT_RESOLVE_HOST:
      case CURLE_COULDNT_RESOLVE_PROXY: out.failure = TransportFailure::connect; break;
      case CURLE_OPERATION_TIMEDOUT:
        out.failure = (deadline_bound && request.control.expired()) ? TransportFailure::deadline
                                                                    : (connected ? TransportFailure::timeout
                                                                                 : TransportFailure::connect);
        break;
      case CURLE_SEND_ERROR:
      case CURLE_RECV_ERROR:
      case CURLE_GOT_NOTHING:
      case CURLE_HTTP2:
      case CURLE_HTTP2_STREAM:
      case CURLE_WEIRD_SERVER_REPLY: out.failure = TransportFailure::reset; break;
      case CURLE_PARTIAL_FILE: out.failure = TransportFailure::truncated; break;
      case CURLE_WRITE_ERROR: out.failure = ex.too_large ? TransportFailure::too_large : TransportFailure::other; break;
      case CURLE_ABORTED_BY_CALLBACK: out.failure = TransportFailure::cancelled; break;
      default: out.failure = TransportFailure::other; break;
    }
    if (out.failure != TransportFailure::none) out.detail = detail;
    if (result == CURLE_OPERATION_TIMEDOUT && out.failure == TransportFailure::timeout)
      out.detail = "the request took longer than " + std::to_string(total.count()) + " ms (request timeout)";
    if (result == CURLE_OPERATION_TIMEDOUT && out.failure == TransportFailure::connect)
      out.detail = "no connection within " + std::to_string(request.connect_timeout.count()) + " ms (connect timeout)";
    if (out.failure == TransportFailure::too_large)
      out.detail = "reply larger than " + std::to_string(kMaxBodyBytes >> 20) + " MiB";
  }
  if (out.failure == TransportFailure::none || out.failure == TransportFailure::connect) {
    release(std::move(conn));
  }
  // Otherwise drop the handle: a half-read connection must not be reused.
  return out;
}

std::optional<std::chrono::milliseconds> parse_retry_after(const std::string& retry_after,
                                                           const std::string& retry_after_ms) {
  auto number = [](const std::string& s) -> std::optional<double> {
    if (s.empty()) return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !std::isfinite(v) || v < 0) return std::nullopt;
    return v;
  };
  if (auto ms = number(retry_after_ms)) return std::chrono::milliseconds(static_cast<long long>(std::min(*ms, 1e9)));
  if (auto s = number(retry_after)) return std::chrono::milliseconds(static_cast<long long>(std::min(*s, 1e6) * 1000));
  if (!retry_after.empty()) {
    const time_t when = curl_getdate(retry_after.c_str(), nullptr);
    if (when != -1) {
      const double wait = std::difftime(when, std::time(nullptr));
      return std::chrono::milliseconds(static_cast<long long>(std::clamp(wait, 0.0, 1e6) * 1000));
    }
  }
  return std::nullopt;
}

}  // namespace vireskill::models_detail
