// A server that accepts connections and drops them without a reply: the
// client retries (a connection reset is transient) and then reports
// model_unavailable.
#include <catch2/catch.hpp>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "vireskill/models/models.hpp"

using namespace vireskill;

namespace {
// Accepts on 127.0.0.1 and closes every connection at once, counting them.
class DroppingServer {
 public:
  DroppingServer() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    ::listen(fd_, 16);
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] {
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c < 0) continue;
        ++accepted_;
        // Read the request first so the client sees "nothing received", not a send error.
        char buf[4096];
        pollfd q{c, POLLIN, 0};
        if (::poll(&q, 1, 500) > 0) (void)::recv(c, buf, sizeof buf, 0);
        ::close(c);
      }
    });
  }
  ~DroppingServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] int accepted() const { return accepted_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> accepted_{0};
  std::thread thread_;
};
}  // namespace

TEST_CASE("faults: a dropped connection is retried, then model_unavailable", "[models][openai][faults]") {
  DroppingServer server;
  ModelConfig cfg;
  cfg.base_url = "http://127.0.0.1:" + std::to_string(server.port()) + "/v1";
  cfg.max_retries = 2;
  cfg.initial_backoff = std::chrono::milliseconds(1);
  cfg.max_backoff = std::chrono::milliseconds(2);
  auto ep = OpenAiEndpoint::create(cfg);
  REQUIRE(ep.ok());
  OpenAiClient client(*ep);
  ChatRequest req;
  req.messages = {{"user", "ping"}};
  auto c = client.complete(req);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::model_unavailable);
  CHECK(c.error().message.find("connection failed") != std::string::npos);
  CHECK(server.accepted() == 3);
  CHECK((*ep)->usage().retries == 2);
}
