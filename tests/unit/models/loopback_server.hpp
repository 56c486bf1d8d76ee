#pragma once
// A loopback OpenAI-compatible server for the client tests: it serves a
// script of replies (status, body, headers, delays, truncation) in order, the
// last one repeating, and records every request it receives.
// Include it after any header that pulls in Eigen: httplib brings in glibc's
// <resolv.h>, whose `_res` macro breaks Eigen's declarations.
#include <httplib.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace loopback {

struct Reply {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
  std::map<std::string, std::string> headers;
  int delay_ms = 0;                ///< wait before answering (released early at teardown)
  long truncate_to = -1;           ///< >= 0: announce the full length, send this many bytes, drop the connection
  int stall_after_first_byte_ms = 0;  ///< chunked: send one byte, then go silent this long
};

struct Received {
  std::string path;
  std::string body;
  std::multimap<std::string, std::string> headers;  // httplib's names as sent
  int remote_port = 0;  ///< the client's port: equal for requests on one (kept-alive) connection
  [[nodiscard]] std::string header(const std::string& name) const {
    for (const auto& [k, v] : headers)
      if (strcasecmp(k.c_str(), name.c_str()) == 0) return v;
    return {};
  }
};

inline std::string chat_body(const std::string& text, int prompt_tokens = 11, int completion_tokens = 7) {
  nlohmann::json j{{"id", "chatcmpl-1"},
                   {"object", "chat.completion"},
                   {"model", "served-model"},
                   {"choices", {{{"index", 0},
                                 {"message", {{"role", "assistant"}, {"content", text}}},
                                 {"finish_reason", "stop"}}}},
                   {"usage", {{"prompt_tokens", prompt_tokens}, {"completion_tokens", completion_tokens},
                              {"total_tokens", prompt_tokens + completion_tokens}}}};
  return j.dump();
}

inline std::string error_body(const std::string& message, const std::string& type = "invalid_request_error") {
  return nlohmann::json{{"error", {{"message", message}, {"type", type}, {"code", nullptr}}}}.dump();
}

class Server {
 public:
  Server() {
    auto handler = [this](const httplib::Request& req, httplib::Response& res) { serve(req, res); };
    server_.Post(R"(/.*)", handler);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    for (int i = 0; i < 500 && !server_.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ~Server() {
    {
      std::lock_guard lock(mutex_);
      released_ = true;
    }
    cv_.notify_all();
    server_.stop();
    if (thread_.joinable()) thread_.join();
  }
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  void script(std::vector<Reply> replies) {
    std::lock_guard lock(mutex_);
    replies_ = std::move(replies);
    next_ = 0;
  }
  [[nodiscard]] std::vector<Received> received() const {
    std::lock_guard lock(mutex_);
    return received_;
  }
  [[nodiscard]] std::size_t count() const {
    std::lock_guard lock(mutex_);
    return received_.size();
  }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

 private:
  // Waits up to `ms`, or less if the server is shutting down.
  void pause(int ms) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return released_; });
  }

  void serve(const httplib::Request& req, httplib::Response& res) {
    Reply reply;
    {
      std::lock_guard lock(mutex_);
      received_.push_back({req.path, req.body, {req.headers.begin(), req.headers.end()}, req.remote_port});
      if (!replies_.empty()) {
        reply = replies_[std::min(next_, replies_.size() - 1)];
        ++next_;
      } else {
        reply.status = 500;
        reply.body = error_body("no reply scripted");
      }
    }
    if (reply.delay_ms > 0) pause(reply.delay_ms);
    res.status = reply.status;
    for (const auto& [k, v] : reply.headers) res.set_header(k, v);
    if (reply.truncate_to >= 0) {
      auto body = std::make_shared<std::string>(reply.body);
      const auto cut = static_cast<std::size_t>(reply.truncate_to);
      res.set_content_provider(body->size(), reply.content_type,
                               [body, cut](std::size_t offset, std::size_t, httplib::DataSink& sink) {
                                 if (offset < cut) sink.write(body->data() + offset, cut - offset);
                                 return false;  // drop the connection before the announced length
                               });
    } else if (reply.stall_after_first_byte_ms > 0) {
      auto body = std::make_shared<std::string>(reply.body);
      const int stall = reply.stall_after_first_byte_ms;
      res.set_chunked_content_provider(reply.content_type, [this, body, stall](std::size_t offset, httplib::DataSink& sink) {
        if (offset == 0) {
          sink.write(body->data(), 1);
          return true;
        }
        pause(stall);
        sink.write(body->data() + 1, body->size() - 1);
        sink.done();
        return true;
      });
    } else {
      res.set_content(reply.body, reply.content_type);
    }
  }

  httplib::Server server_;
  std::thread thread_;
  int port_ = -1;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool released_ = false;
  std::vector<Reply> replies_;
  std::size_t next_ = 0;
  std::vector<Received> received_;
};

/// A loopback port nothing listens on (bound, then closed).
inline int closed_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

}  // namespace loopback
