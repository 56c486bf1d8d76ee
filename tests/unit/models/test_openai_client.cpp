// OpenAiClient / OpenAiEmbedder against a loopback server: the request JSON
// the client sends, and every fault surfacing as its typed error.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <stop_token>
#include <thread>

// vireskill headers (with Eigen) before httplib: glibc's <resolv.h>, which
// httplib pulls in, defines a macro `_res` that breaks Eigen's headers.
#include "vireskill/models/models.hpp"
#include "unit/models/loopback_server.hpp"

using namespace vireskill;
using loopback::Reply;
using nlohmann::json;

namespace {

constexpr const char* kKey = "sk-test-SECRET-1234567890";

// Tiny waits so the fault tests run in milliseconds.
ModelConfig fast_config(const std::string& base_url) {
  ModelConfig c;
  c.base_url = base_url;
  c.api_key = kKey;
  c.code_model = "code-model";
  c.vision_model = "vision-model";
  c.embedding_model = "embed-model";
  c.connect_timeout = std::chrono::milliseconds(500);
  c.read_timeout = std::chrono::milliseconds(2000);
  c.request_timeout = std::chrono::milliseconds(3000);
  c.max_retries = 3;
  c.initial_backoff = std::chrono::milliseconds(1);
  c.max_backoff = std::chrono::milliseconds(4);
  return c;
}

std::shared_ptr<OpenAiEndpoint> endpoint(const ModelConfig& c, std::shared_ptr<CallLog> log = nullptr) {
  auto e = OpenAiEndpoint::create(c, std::move(log));
  REQUIRE(e.ok());
  return *e;
}

ChatRequest ping(std::string text = "ping") {
  ChatRequest r;
  r.messages = {{"system", "You answer pings."}, {"user", std::move(text)}};
  r.phase = "test";
  return r;
}

std::vector<std::uint8_t> png_bytes() {
  // The PNG signature and a few bytes: the client never decodes images.
  return {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13, 'I', 'H', 'D', 'R', 0xff, 0x00};
}

bool contains(const std::string& haystack, const std::string& needle) { return haystack.find(needle) != std::string::npos; }

}  // namespace

TEST_CASE("chat: the request JSON carries every documented field", "[models][openai]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("pong", 12, 3)}});
  OpenAiClient client(endpoint(fast_config(server.base_url())));

  auto req = ping();
  req.temperature = 0.0;
  req.max_tokens = 77;
  req.seed = 42;
  req.stop = {"# end", "\n\n"};
  req.response_format = ResponseSchema{"plan", R"({"type":"object","properties":{"steps":{"type":"array"}}})"};
  server.script({Reply{.body = loopback::chat_body(R"({"steps":[]})", 12, 3)}});
  auto c = client.complete(req);
  REQUIRE(c.ok());
  CHECK(c->text == R"({"steps":[]})");
  CHECK(c->prompt_tokens == 12);
  CHECK(c->completion_tokens == 3);
  CHECK(c->finish_reason == "stop");
  CHECK(c->model == "served-model");
  CHECK(c->retries == 0);

  auto got = server.received();
  REQUIRE(got.size() == 1);
  CHECK(got[0].path == "/v1/chat/completions");
  CHECK(got[0].header("Authorization") == std::string("Bearer ") + kKey);
  CHECK(contains(got[0].header("Content-Type"), "application/json"));
  json body = json::parse(got[0].body);
  CHECK(body["model"] == "code-model");
  REQUIRE(body.contains("temperature"));  // always sent, even at 0 (Ollama defaults to 1)
  CHECK(body["temperature"].get<double>() == 0.0);
  CHECK(body["max_tokens"] == 77);
  CHECK(body["seed"] == 42);
  CHECK(body["stop"] == json::array({"# end", "\n\n"}));
  CHECK(body["stream"] == false);
  REQUIRE(body["messages"].size() == 2);
  CHECK(body["messages"][0]["role"] == "system");
  CHECK(body["messages"][1]["content"] == "ping");  // text-only content stays a plain string
  CHECK(body["response_format"]["type"] == "json_schema");
  CHECK(body["response_format"]["json_schema"]["name"] == "plan");  // vLLM requires the name
  CHECK(body["response_format"]["json_schema"]["schema"]["type"] == "object");
}

TEST_CASE("chat: optional fields are left out when unset", "[models][openai]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("pong")}});
  auto cfg = fast_config(server.base_url());
  cfg.api_key.clear();
  cfg.max_tokens_field = "max_completion_tokens";
  OpenAiClient client(endpoint(cfg));
  auto req = ping();
  req.temperature = 0.4;
  REQUIRE(client.complete(req).ok());
  auto got = server.received();
  REQUIRE(got.size() == 1);
  json body = json::parse(got[0].body);
  CHECK_FALSE(body.contains("seed"));
  CHECK_FALSE(body.contains("stop"));
  CHECK_FALSE(body.contains("response_format"));
  CHECK_FALSE(body.contains("max_tokens"));
  CHECK(body["max_completion_tokens"] == 512);
  CHECK(body["temperature"].get<double>() == Approx(0.4));
  CHECK(got[0].header("Authorization").empty());  // local servers: no key, no header
}

TEST_CASE("chat: images go to the vision model as base64 data URLs", "[models][openai]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("a red block")}});
  OpenAiClient client(endpoint(fast_config(server.base_url())));
  auto req = ping("What is on the table?");
  req.messages[1].images.push_back(Image{"image/png", png_bytes()});
  req.messages[1].images.push_back(Image{"image/jpeg", {0xff, 0xd8, 0xff, 0xe0, 1, 2, 3}});
  REQUIRE(client.complete(req).ok());
  json body = json::parse(server.received().at(0).body);
  CHECK(body["model"] == "vision-model");
  const json& content = body["messages"][1]["content"];
  REQUIRE(content.is_array());
  REQUIRE(content.size() == 3);
  CHECK(content[0]["type"] == "text");
  CHECK(content[0]["text"] == "What is on the table?");
  CHECK(content[1]["type"] == "image_url");
  const auto png = png_bytes();
  CHECK(content[1]["image_url"]["url"] == "data:image/png;base64," + base64_encode(png));
  CHECK(content[2]["image_url"]["url"].get<std::string>().rfind("data:image/jpeg;base64,/9j/", 0) == 0);
}

TEST_CASE("chat: an explicit request model wins over the configured ones", "[models][openai]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("pong")}});
  OpenAiClient client(endpoint(fast_config(server.base_url())));
  auto req = ping();
  req.model = "special-model";
  REQUIRE(client.complete(req).ok());
  CHECK(json::parse(server.received().at(0).body)["model"] == "special-model");
  CHECK(client.name() == "openai:code-model");
}

TEST_CASE("base64 matches RFC 4648 test vectors", "[models][openai]") {
  auto enc = [](std::string s) {
    return base64_encode(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  };
  CHECK(enc("") == "");
  CHECK(enc("f") == "Zg==");
  CHECK(enc("fo") == "Zm8=");
  CHECK(enc("foo") == "Zm9v");
  CHECK(enc("foob") == "Zm9vYg==");
  CHECK(enc("fooba") == "Zm9vYmE=");
  CHECK(enc("foobar") == "Zm9vYmFy");
}

TEST_CASE("faults: 500s then success is retried and counted", "[models][openai][faults]") {
  loopback::Server server;
  server.script({Reply{.status = 500, .body = loopback::error_body("boom", "server_error")},
                 Reply{.status = 502, .body = "<html>bad gateway</html>", .content_type = "text/html"},
                 Reply{.body = loopback::chat_body("pong")}});
  auto ep = endpoint(fast_config(server.base_url()));
  OpenAiClient client(ep);
  auto c = client.complete(ping());
  REQUIRE(c.ok());
  CHECK(c->text == "pong");
  CHECK(c->retries == 2);
  CHECK(server.count() == 3);
  CHECK(ep->usage().retries == 2);
  CHECK(ep->usage().calls == 1);
}

TEST_CASE("faults: 5xx after every retry is model_unavailable with the server's message", "[models][openai][faults]") {
  loopback::Server server;
  server.script({Reply{.status = 503, .body = loopback::error_body("overloaded, try later", "server_error")}});
  auto cfg = fast_config(server.base_url());
  cfg.max_retries = 2;
  OpenAiClient client(endpoint(cfg));
  auto c = client.complete(ping());
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::model_unavailable);
  CHECK(contains(c.error().message, "overloaded, try later"));
  CHECK(contains(c.error().message, "HTTP 503"));
  CHECK(contains(c.error().message, "3 attempts"));
  CHECK(server.count() == 3);
}

TEST_CASE("faults: 429 honours retry-after-ms and Retry-After", "[models][openai][faults]") {
  loopback::Server server;
  auto ep_config = fast_config(server.base_url());
  SECTION("retry-after-ms (OpenAI)") {
    server.script({Reply{.status = 429, .body = loopback::error_body("slow down", "rate_limit"),
                         .headers = {{"retry-after-ms", "250"}}},
                   Reply{.body = loopback::chat_body("pong")}});
    auto ep = endpoint(ep_config);
    OpenAiClient client(ep);
    auto c = client.complete(ping());
    REQUIRE(c.ok());
    CHECK(c->retries == 1);
    // The computed backoff is 1-4 ms; only Retry-After explains >= 250 ms.
    CHECK(ep->usage().backoff_seconds >= 0.25);
  }
  SECTION("Retry-After in seconds") {
    server.script({Reply{.status = 429, .body = loopback::error_body("slow down", "rate_limit"),
                         .headers = {{"Retry-After", "1"}}},
                   Reply{.body = loopback::chat_body("pong")}});
    auto ep = endpoint(ep_config);
    OpenAiClient client(ep);
    REQUIRE(client.complete(ping()).ok());
    CHECK(ep->usage().backoff_seconds >= 1.0);
  }
  SECTION("a Retry-After beyond max_retry_after ends the call at once") {
    server.script({Reply{.status = 429, .body = loopback::error_body("quota", "rate_limit"),
                         .headers = {{"Retry-After", "120"}}}});
    ep_config.max_retry_after = std::chrono::milliseconds(1000);
    OpenAiClient client(endpoint(ep_config));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::rate_limited);
    CHECK(contains(c.error().message, "120000 ms"));
    CHECK(contains(c.error().message, "quota"));
    CHECK(server.count() == 1);
  }
  SECTION("429 on every attempt is rate_limited") {
    server.script({Reply{.status = 429, .body = loopback::error_body("slow down", "rate_limit")}});
    ep_config.max_retries = 2;
    OpenAiClient client(endpoint(ep_config));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::rate_limited);
    CHECK(contains(c.error().message, "slow down"));
    CHECK(server.count() == 3);
  }
}

TEST_CASE("faults: other 4xx are not retried", "[models][openai][faults]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  SECTION("400 is invalid_argument with the server's message") {
    server.script({Reply{.status = 400, .body = loopback::error_body("maximum context length is 8192 tokens")}});
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::invalid_argument);
    CHECK(contains(c.error().message, "maximum context length"));
  }
  SECTION("401 is model_unavailable and never shows the key, even when the server echoes it") {
    server.script({Reply{.status = 401, .body = loopback::error_body(std::string("Incorrect API key provided: ") + kKey)}});
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::model_unavailable);
    CHECK(contains(c.error().message, "Incorrect API key provided"));
    CHECK_FALSE(contains(c.error().message, kKey));
  }
  SECTION("404 (Ollama style error string) is model_unavailable") {
    server.script({Reply{.status = 404, .body = R"({"error":"model 'code-model' not found, try pulling it first"})"}});
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::model_unavailable);
    CHECK(contains(c.error().message, "try pulling it first"));
  }
  CHECK(server.count() == 1);
}

TEST_CASE("faults: malformed replies are bad_response", "[models][openai][faults]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  cfg.max_retries = 1;
  OpenAiClient client(endpoint(cfg));
  auto expect_bad = [&](Reply reply, const std::string& fragment, std::size_t requests = 1) {
    server.script({std::move(reply)});
    const auto before = server.count();
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::bad_response);
    CHECK(contains(c.error().message, fragment));
    CHECK(server.count() - before == requests);
  };
  SECTION("garbage JSON") { expect_bad(Reply{.body = "{\"choices\": [ {\"message\": "}, "not valid JSON"); }
  SECTION("not JSON at all") { expect_bad(Reply{.body = "hello"}, "not valid JSON"); }
  SECTION("wrong content type") {
    expect_bad(Reply{.body = "<html><body>captive portal</body></html>", .content_type = "text/html"}, "text/html");
  }
  SECTION("no choices") { expect_bad(Reply{.body = R"({"choices":[]})"}, "no choices"); }
  SECTION("null content") {
    expect_bad(Reply{.body = R"({"choices":[{"message":{"role":"assistant","content":null}}]})"}, "content");
  }
  SECTION("a refusal") {
    expect_bad(Reply{.body = R"({"choices":[{"message":{"role":"assistant","content":null,"refusal":"I cannot"}}]})"},
               "I cannot");
  }
  SECTION("truncated body: retried as a broken connection, then bad_response") {
    expect_bad(Reply{.body = loopback::chat_body("a reply that will be cut in half"), .truncate_to = 30}, "truncated", 2);
  }
}

TEST_CASE("faults: a schema-constrained reply must be JSON", "[models][openai][faults]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("Sure! Here is the plan: {steps: ...", 5, 5)}});
  OpenAiClient client(endpoint(fast_config(server.base_url())));
  auto req = ping();
  req.response_format = ResponseSchema{"plan", R"({"type":"object"})"};
  auto c = client.complete(req);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::bad_response);
  CHECK(contains(c.error().message, "json_schema"));

  auto bad_schema = ping();
  bad_schema.response_format = ResponseSchema{"plan", "{not json"};
  auto b = client.complete(bad_schema);
  REQUIRE_FALSE(b.ok());
  CHECK(b.error().code == ErrorCode::invalid_argument);
  CHECK(server.count() == 1);  // a bad schema never reaches the server
}

TEST_CASE("faults: timeouts", "[models][openai][faults]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  cfg.max_retries = 0;
  SECTION("a slow response hits the request timeout") {
    server.script({Reply{.body = loopback::chat_body("late"), .delay_ms = 5000}});
    cfg.request_timeout = std::chrono::milliseconds(200);
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::model_unavailable);
    CHECK(contains(c.error().message, "timed out"));
  }
  SECTION("a stalled body hits the read timeout") {
    server.script({Reply{.body = loopback::chat_body("stalled"), .stall_after_first_byte_ms = 5000}});
    cfg.read_timeout = std::chrono::milliseconds(200);
    cfg.request_timeout = std::chrono::milliseconds(10000);
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::model_unavailable);
    CHECK(contains(c.error().message, "read timeout"));
  }
  SECTION("a timeout is retried") {
    server.script({Reply{.body = loopback::chat_body("late"), .delay_ms = 5000}, Reply{.body = loopback::chat_body("pong")}});
    cfg.request_timeout = std::chrono::milliseconds(200);
    cfg.max_retries = 1;
    OpenAiClient client(endpoint(cfg));
    auto c = client.complete(ping());
    REQUIRE(c.ok());
    CHECK(c->retries == 1);
  }
}

TEST_CASE("faults: timeouts hold on a reused keep-alive connection", "[models][openai][faults]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  cfg.max_retries = 0;
  cfg.read_timeout = std::chrono::milliseconds(200);
  cfg.request_timeout = std::chrono::milliseconds(20000);
  auto check_second_call = [&](Reply second) {
    server.script({Reply{.body = loopback::chat_body("first")}, std::move(second)});
    OpenAiClient client(endpoint(cfg));
    REQUIRE(client.complete(ping()).ok());
    // The stalled reply would arrive after 3 s and be accepted if the idle
    // clock did not run on the reused connection.
    auto c = client.complete(ping());
    const auto got = server.received();
    REQUIRE(got.size() == 2);
    CHECK(got[0].remote_port == got[1].remote_port);  // the connection was reused
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::model_unavailable);
    CHECK(contains(c.error().message, "no data for 200 ms (read timeout)"));
    CHECK_FALSE(contains(c.error().message, "cannot connect"));
  };
  SECTION("no reply at all") { check_second_call(Reply{.body = loopback::chat_body("late"), .delay_ms = 3000}); }
  SECTION("a body that stalls") {
    check_second_call(Reply{.body = loopback::chat_body("stalled"), .stall_after_first_byte_ms = 3000});
  }
  SECTION("the request timeout says so") {
    cfg.read_timeout = std::chrono::milliseconds(10000);
    cfg.request_timeout = std::chrono::milliseconds(300);
    server.script({Reply{.body = loopback::chat_body("first")}, Reply{.body = loopback::chat_body("late"), .delay_ms = 3000}});
    OpenAiClient client(endpoint(cfg));
    REQUIRE(client.complete(ping()).ok());
    auto c = client.complete(ping());
    REQUIRE_FALSE(c.ok());
    CHECK(contains(c.error().message, "the request took longer than 300 ms (request timeout)"));
  }
}

TEST_CASE("faults: a server that never accepts is a connect timeout", "[models][openai][faults]") {
  // A listening socket whose accept queue is full: the kernel drops further
  // SYNs, so a connect hangs until the client's connect timeout.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  REQUIRE(::listen(fd, 0) == 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  std::vector<int> fillers;
  for (int i = 0; i < 4; ++i) {  // fill the queue (non-blocking: the later ones stay pending)
    const int c = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    (void)::connect(c, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    fillers.push_back(c);
  }
  auto cfg = fast_config("http://127.0.0.1:" + std::to_string(ntohs(addr.sin_port)) + "/v1");
  cfg.max_retries = 0;
  cfg.connect_timeout = std::chrono::milliseconds(300);
  OpenAiClient client(endpoint(cfg));
  auto c = client.complete(ping());
  for (int f : fillers) ::close(f);
  ::close(fd);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::model_unavailable);
  CHECK(contains(c.error().message, "cannot connect"));
  CHECK(contains(c.error().message, "no connection within 300 ms (connect timeout)"));
}

TEST_CASE("faults: connection refused on a closed port", "[models][openai][faults]") {
  auto cfg = fast_config("http://127.0.0.1:" + std::to_string(loopback::closed_port()) + "/v1");
  cfg.max_retries = 2;
  auto ep = endpoint(cfg);
  OpenAiClient client(ep);
  auto c = client.complete(ping());
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::model_unavailable);
  CHECK(contains(c.error().message, "cannot connect"));
  CHECK(ep->usage().retries == 2);
  CHECK(ep->usage().failed_calls == 1);
}

TEST_CASE("control: a stop request aborts an in-flight call", "[models][openai][control]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("late"), .delay_ms = 5000}});
  OpenAiClient client(endpoint(fast_config(server.base_url())));
  std::stop_source source;
  auto req = ping();
  req.control.stop = source.get_token();
  std::jthread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    source.request_stop();
  });
  auto c = client.complete(req);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == ErrorCode::cancelled);  // a late success would mean the stop was ignored
}

TEST_CASE("control: the deadline bounds the call and its retries", "[models][openai][control]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  SECTION("in flight") {
    server.script({Reply{.body = loopback::chat_body("late"), .delay_ms = 5000}});
    OpenAiClient client(endpoint(cfg));
    auto req = ping();
    req.control = CallControl{}.within(std::chrono::milliseconds(150));
    auto c = client.complete(req);
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::deadline_exceeded);
  }
  SECTION("no retry that would end after the deadline") {
    server.script({Reply{.status = 429, .body = loopback::error_body("wait"), .headers = {{"Retry-After", "30"}}}});
    OpenAiClient client(endpoint(cfg));
    auto req = ping();
    req.control = CallControl{}.within(std::chrono::milliseconds(2000));
    auto c = client.complete(req);
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::deadline_exceeded);
    CHECK(contains(c.error().message, "rate_limited"));
    CHECK(server.count() == 1);
  }
}

TEST_CASE("budget: calls and tokens per run", "[models][openai][budget]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("pong", 8, 5)}});
  auto cfg = fast_config(server.base_url());
  SECTION("call budget") {
    cfg.budget.max_calls = 2;
    auto ep = endpoint(cfg);
    OpenAiClient client(ep);
    auto meter = std::make_shared<UsageMeter>();
    auto metered = ping();
    metered.control.usage = meter;
    REQUIRE(client.complete(metered).ok());
    REQUIRE(client.complete(metered).ok());
    auto third = client.complete(metered);
    REQUIRE_FALSE(third.ok());
    CHECK(third.error().code == ErrorCode::budget_exceeded);
    CHECK(server.count() == 2);  // the refused call never reached the server ...
    const auto counted = meter->totals();
    REQUIRE(counted.count(metered.phase) == 1);
    CHECK(counted.at(metered.phase).calls == 2);  // ... and is not counted as a model call
    CHECK(counted.at(metered.phase).failed == 0);
    ep->reset_usage();
    CHECK(client.complete(ping()).ok());
  }
  SECTION("token budget") {
    cfg.budget.max_tokens = 10;
    auto ep = endpoint(cfg);
    OpenAiClient client(ep);
    REQUIRE(client.complete(ping()).ok());  // 13 tokens: over the budget afterwards
    auto second = client.complete(ping());
    REQUIRE_FALSE(second.ok());
    CHECK(second.error().code == ErrorCode::budget_exceeded);
    CHECK(contains(second.error().message, "token"));
    const auto usage = ep->usage();
    CHECK(usage.prompt_tokens == 8);
    CHECK(usage.completion_tokens == 5);
    CHECK(usage.by_phase.at("test").calls == 1);
  }
}

TEST_CASE("the client is safe to call from several threads", "[models][openai]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("pong", 2, 1)}});
  auto ep = endpoint(fast_config(server.base_url()));
  OpenAiClient client(ep);
  std::atomic<int> ok_count{0};
  {
    std::vector<std::jthread> workers;
    for (int t = 0; t < 4; ++t)
      workers.emplace_back([&] {
        for (int i = 0; i < 5; ++i)
          if (client.complete(ping()).ok()) ++ok_count;
      });
  }
  CHECK(ok_count == 20);
  CHECK(ep->usage().calls == 20);
  CHECK(ep->usage().prompt_tokens == 40);
  CHECK(server.count() == 20);
}

TEST_CASE("embeddings: request shape and reply decoding", "[models][openai][embed]") {
  loopback::Server server;
  auto cfg = fast_config(server.base_url());
  const std::vector<std::string> texts = {"put the block in the bowl", "open the drawer"};
  SECTION("float vectors, answered out of order") {
    server.script({Reply{.body = R"({"object":"list","model":"embed-model","data":[
        {"object":"embedding","index":1,"embedding":[0.0,1.0,0.5]},
        {"object":"embedding","index":0,"embedding":[1.0,0.0,-0.5]}],
        "usage":{"prompt_tokens":9,"total_tokens":9}})"}});
    OpenAiEmbedder embedder(endpoint(cfg));
    CHECK(embedder.dimension() == 0);
    auto v = embedder.embed(texts);
    REQUIRE(v.ok());
    REQUIRE(v->size() == 2);
    CHECK((*v)[0] == Embedding{1.0f, 0.0f, -0.5f});
    CHECK((*v)[1] == Embedding{0.0f, 1.0f, 0.5f});
    CHECK(embedder.dimension() == 3);
    CHECK(embedder.name() == "openai:embed-model");
    auto got = server.received();
    REQUIRE(got.size() == 1);
    CHECK(got[0].path == "/v1/embeddings");
    json body = json::parse(got[0].body);
    CHECK(body["model"] == "embed-model");
    REQUIRE(body["input"].is_array());  // always a list, even for one text
    CHECK(body["input"] == json(texts));
    CHECK(body["encoding_format"] == "float");
  }
  SECTION("base64 float32 vectors") {
    cfg.embedding_encoding = "base64";
    // [1.0, -2.0] as little-endian float32: 0000803f 000000c0
    server.script({Reply{.body = R"({"data":[{"index":0,"embedding":"AACAPwAAAMA="},{"index":1,"embedding":"AAAAAAAAgD8="}]})"}});
    OpenAiEmbedder embedder(endpoint(cfg));
    auto v = embedder.embed(texts);
    REQUIRE(v.ok());
    CHECK((*v)[0] == Embedding{1.0f, -2.0f});
    CHECK((*v)[1] == Embedding{0.0f, 1.0f});
    CHECK(json::parse(server.received().at(0).body)["encoding_format"] == "base64");
  }
  SECTION("a separate embedding server") {
    loopback::Server embed_server;
    embed_server.script({Reply{.body = R"({"data":[{"index":0,"embedding":[1,2]},{"index":1,"embedding":[3,4]}]})"}});
    cfg.embedding_base_url = embed_server.base_url();
    OpenAiEmbedder embedder(endpoint(cfg));
    REQUIRE(embedder.embed(texts).ok());
    CHECK(embed_server.count() == 1);
    CHECK(server.count() == 0);
  }
  SECTION("a configured dimension is enforced") {
    cfg.embedding_dimension = 4;
    server.script({Reply{.body = R"({"data":[{"index":0,"embedding":[1,2,3]},{"index":1,"embedding":[1,2,3]}]})"}});
    OpenAiEmbedder embedder(endpoint(cfg));
    auto v = embedder.embed(texts);
    REQUIRE_FALSE(v.ok());
    CHECK(v.error().code == ErrorCode::bad_response);
  }
  SECTION("a wrong vector count is bad_response") {
    server.script({Reply{.body = R"({"data":[{"index":0,"embedding":[1,2,3]}]})"}});
    OpenAiEmbedder embedder(endpoint(cfg));
    auto v = embedder.embed(texts);
    REQUIRE_FALSE(v.ok());
    CHECK(v.error().code == ErrorCode::bad_response);
    CHECK(contains(v.error().message, "1 vectors for 2 texts"));
  }
  SECTION("server errors are typed as for chat") {
    server.script({Reply{.status = 501, .body = R"({"error":{"code":501,"message":"This server does not support embeddings. Start it with `--embeddings`"}})"}});
    cfg.max_retries = 0;
    OpenAiEmbedder embedder(endpoint(cfg));
    auto v = embedder.embed(texts);
    REQUIRE_FALSE(v.ok());
    CHECK(v.error().code == ErrorCode::model_unavailable);
    CHECK(contains(v.error().message, "--embeddings"));
  }
  SECTION("a stopped control refuses the call") {
    OpenAiEmbedder embedder(endpoint(cfg));
    std::stop_source s;
    s.request_stop();
    embedder.set_control(CallControl{.stop = s.get_token()});
    auto v = embedder.embed(texts);
    REQUIRE_FALSE(v.ok());
    CHECK(v.error().code == ErrorCode::cancelled);
    CHECK(server.count() == 0);
  }
}

TEST_CASE("call log: the client records requests and replies without the key or pixels", "[models][openai][call_log]") {
  loopback::Server server;
  server.script({Reply{.body = loopback::chat_body("a red block", 20, 4)},
                 Reply{.status = 400, .body = loopback::error_body("bad request")}});
  auto log = CallLog::in_memory();
  auto ep = endpoint(fast_config(server.base_url()), log);
  OpenAiClient client(ep);
  auto req = ping("What is on the table?");
  req.phase = "reflect";
  req.messages[1].images.push_back(Image{"image/png", png_bytes()});
  REQUIRE(client.complete(req).ok());
  REQUIRE_FALSE(client.complete(ping()).ok());
  auto lines = log->lines();
  REQUIRE(lines.size() == 2);
  for (const auto& l : lines) CHECK_FALSE(contains(l, kKey));
  json first = json::parse(lines[0]);
  CHECK(first["schema"] == kCallLogSchema);
  CHECK(first["kind"] == "chat");
  CHECK(first["phase"] == "reflect");
  CHECK(first["model_name"] == "openai:code-model");
  CHECK(first["request"]["messages"][1]["content"] == "What is on the table?");
  const auto png = png_bytes();
  CHECK(first["request"]["messages"][1]["images"][0]["fnv1a64"] == fnv1a64_hex(png));
  CHECK(first["request"]["messages"][1]["images"][0]["size"] == png.size());
  CHECK_FALSE(contains(lines[0], base64_encode(png)));
  CHECK(first["response"]["text"] == "a red block");
  CHECK(first["response"]["prompt_tokens"] == 20);
  CHECK(first["error"].is_null());
  CHECK(first["latency_seconds"].get<double>() > 0.0);
  json second = json::parse(lines[1]);
  CHECK(second["response"].is_null());
  CHECK(second["error"]["code"] == "invalid_argument");
  CHECK(contains(second["error"]["message"].get<std::string>(), "bad request"));
}

TEST_CASE("endpoint: invalid configs are refused", "[models][openai]") {
  ModelConfig c;
  c.base_url = "ftp://example.org";
  auto e = OpenAiEndpoint::create(c);
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().code == ErrorCode::invalid_argument);
  ModelConfig bad_log;
  bad_log.call_log_path = "/nonexistent-dir/x/calls.jsonl";
  auto f = OpenAiEndpoint::create(bad_log);
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().code == ErrorCode::io_error);
}
