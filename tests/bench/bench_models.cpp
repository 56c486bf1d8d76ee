// Models module: the per-call CPU cost the client adds on top of the network
// (building request bodies, parsing replies, keying and replaying calls).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "vireskill/models/models.hpp"

using namespace vireskill;

namespace {
std::string chat_reply(std::size_t text_bytes) {
  std::string text;
  while (text.size() < text_bytes) text += "movable = parse_query_obj('gripper')\\naffordance_map = get_affordance_map('a point 5cm above the bowl')\\n";
  return R"({"id":"c","object":"chat.completion","model":"gpt-4.1-mini","choices":[{"index":0,"message":{"role":"assistant","content":")" +
         text + R"("},"finish_reason":"stop"}],"usage":{"prompt_tokens":1200,"completion_tokens":300,"total_tokens":1500}})";
}

ChatRequest prompt(std::size_t prompt_bytes, std::size_t image_bytes) {
  ChatRequest r;
  r.messages = {{"system", std::string(prompt_bytes / 2, 'x')}, {"user", std::string(prompt_bytes / 2, 'y')}};
  if (image_bytes) r.messages[1].images.push_back(Image{"image/png", std::vector<std::uint8_t>(image_bytes, 0x5a)});
  r.seed = 1;
  return r;
}

std::string embedding_reply(int count, int dim) {
  std::string s = R"({"object":"list","data":[)";
  for (int i = 0; i < count; ++i) {
    s += (i ? "," : "") + std::string(R"({"object":"embedding","index":)") + std::to_string(i) + R"(,"embedding":[)";
    for (int k = 0; k < dim; ++k) s += (k ? "," : "") + std::to_string(0.001 * ((k * 37 + i) % 1000) - 0.5);
    s += "]}";
  }
  return s + R"(],"model":"text-embedding-3-small","usage":{"prompt_tokens":40,"total_tokens":40}})";
}
}  // namespace

static void BM_ParseChatReply(benchmark::State& state) {
  const std::string body = chat_reply(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto r = openai::parse_chat_response(body);
    benchmark::DoNotOptimize(r);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(body.size()));
}
BENCHMARK(BM_ParseChatReply)->Arg(1 << 10)->Arg(16 << 10);

static void BM_ChatRequestBody(benchmark::State& state) {
  const ChatRequest r = prompt(8 << 10, static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto body = openai::chat_request_body(r, {.model = "gpt-4o-mini"});
    benchmark::DoNotOptimize(body);
  }
}
// 0: an 8 KB text prompt; 192 KB: a 256x256 RGB PNG-sized frame.
BENCHMARK(BM_ChatRequestBody)->Arg(0)->Arg(192 << 10);

static void BM_ParseEmbeddings(benchmark::State& state) {
  const std::string body = embedding_reply(static_cast<int>(state.range(0)), 1536);
  for (auto _ : state) {
    auto r = openai::parse_embedding_response(body, static_cast<std::size_t>(state.range(0)));
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ParseEmbeddings)->Arg(1)->Arg(16);

static void BM_RequestKey(benchmark::State& state) {
  const ChatRequest r = prompt(8 << 10, static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(request_key(r));
}
BENCHMARK(BM_RequestKey)->Arg(0)->Arg(192 << 10);

static void BM_ReplayLookup(benchmark::State& state) {
  // A 1000-call log; each iteration replays one recorded request.
  auto log = CallLog::in_memory();
  std::vector<ChatRequest> requests;
  for (int i = 0; i < 1000; ++i) {
    ChatRequest r = prompt(4 << 10, 0);
    r.messages[1].content += std::to_string(i);
    Completion c;
    c.text = "reply " + std::to_string(i);
    (void)log->record_chat("bench", r, c);
    requests.push_back(std::move(r));
  }
  auto lines = log->lines();
  auto replay = ReplayModel::from_lines(lines);
  std::size_t i = 0;
  for (auto _ : state) {
    auto c = (*replay)->complete(requests[i++ % requests.size()]);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_ReplayLookup);

BENCHMARK_MAIN();
