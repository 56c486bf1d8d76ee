// CallLog (JSON lines), RecordingModel and ReplayModel.
#include "vireskill/models/call_log.hpp"

#include <chrono>
#include <ctime>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/json_internal.hpp"
#include "models/json_text.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {
using nlohmann::json;

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

// The request as logged: everything needed to audit it and to key a replay.
json request_value(const ChatRequest& r) {
  json messages = json::array();
  for (const auto& m : r.messages) {
    json msg{{"role", m.role}, {"content", m.content}};
    if (!m.images.empty()) {
      json images = json::array();
      for (const auto& img : m.images)
        images.push_back({{"mime_type", img.mime_type}, {"size", img.bytes.size()}, {"fnv1a64", fnv1a64_hex(img.bytes)}});
      msg["images"] = std::move(images);
    }
    messages.push_back(std::move(msg));
  }
  json v{{"model", r.model}, {"messages", std::move(messages)}, {"temperature", r.temperature},
         {"max_tokens", r.max_tokens}};
  v["seed"] = r.seed ? json(*r.seed) : json(nullptr);
  v["stop"] = r.stop;
  if (r.response_format)
    v["response_format"] = {{"name", r.response_format->name}, {"schema", r.response_format->schema_json}};
  else
    v["response_format"] = nullptr;
  return v;
}

// Key over the logged request form, so a key computed from a log line and
// one computed from a live request agree.
std::string key_of(const json& request) { return hex64(fnv1a64(json_detail::dump(request))); }

}  // namespace

std::string request_key(const ChatRequest& request) { return key_of(request_value(request)); }

// ---------------------------------------------------------------------------

struct CallLog::State {
  mutable std::mutex mutex;
  std::string path;
  std::FILE* file = nullptr;
  std::vector<std::string> lines;
};

CallLog::CallLog(std::string path, std::FILE* file) : state_(std::make_unique<State>()) {
  state_->path = std::move(path);
  state_->file = file;
}
CallLog::~CallLog() {
  if (state_->file) std::fclose(state_->file);
}

const std::string& CallLog::path() const { return state_->path; }

Result<std::shared_ptr<CallLog>> CallLog::open(const std::string& path, bool append) {
  if (path.empty()) return make_error(ErrorCode::invalid_argument, "call log: empty path");
  std::FILE* f = std::fopen(path.c_str(), append ? "ab" : "wb");
  if (!f) return make_error(ErrorCode::io_error, "call log: cannot open '" + path + "' for writing");
  return std::shared_ptr<CallLog>(new CallLog(path, f));
}

std::shared_ptr<CallLog> CallLog::in_memory() { return std::shared_ptr<CallLog>(new CallLog("", nullptr)); }

Result<void> CallLog::write_line(std::string line) {
  std::lock_guard lock(state_->mutex);
  if (state_->file) {
    line += '\n';
    // One fwrite per line plus a flush: a crash loses at most the line in flight.
    const bool written = std::fwrite(line.data(), 1, line.size(), state_->file) == line.size() && std::fflush(state_->file) == 0;
    line.pop_back();
    if (!written) return make_error(ErrorCode::io_error, "call log: cannot write to '" + state_->path + "'");
  }
  state_->lines.push_back(std::move(line));
  return ok();
}

Result<void> CallLog::record_chat(std::string_view model_name, const ChatRequest& request,
                                  const Result<Completion>& outcome, double latency_seconds, int retries) {
  json req = request_value(request);
  json line{{"schema", kCallLogSchema}, {"kind", "chat"}, {"time", utc_now()}, {"model_name", std::string(model_name)},
            {"phase", request.phase}, {"key", key_of(req)}, {"request", std::move(req)}};
  if (outcome) {
    const Completion& c = *outcome;
    line["response"] = {{"text", c.text}, {"model", c.model}, {"finish_reason", c.finish_reason},
                        {"prompt_tokens", c.prompt_tokens}, {"completion_tokens", c.completion_tokens}};
    line["error"] = nullptr;
    line["latency_seconds"] = c.latency_seconds > 0 ? c.latency_seconds : latency_seconds;
    line["retries"] = c.retries > 0 ? c.retries : retries;
  } else {
    line["response"] = nullptr;
    line["error"] = json_detail::to_value(outcome.error());
    line["latency_seconds"] = latency_seconds;
    line["retries"] = retries;
  }
  return write_line(json_detail::dump(line));
}

Result<void> CallLog::record_embedding(std::string_view model_name, std::span<const std::string> texts,
                                       const Result<std::vector<Embedding>>& outcome, double latency_seconds,
                                       int retries) {
  json line{{"schema", kCallLogSchema}, {"kind", "embedding"}, {"time", utc_now()},
            {"model_name", std::string(model_name)}, {"phase", "embed"},
            {"request", {{"input", std::vector<std::string>(texts.begin(), texts.end())}}}};
  if (outcome) {
    line["response"] = {{"count", outcome->size()}, {"dimension", outcome->empty() ? 0 : outcome->front().size()}};
    line["error"] = nullptr;
  } else {
    line["response"] = nullptr;
    line["error"] = json_detail::to_value(outcome.error());
  }
  line["latency_seconds"] = latency_seconds;
  line["retries"] = retries;
  return write_line(json_detail::dump(line));
}

std::vector<std::string> CallLog::lines() const {
  std::lock_guard lock(state_->mutex);
  return state_->lines;
}
std::size_t CallLog::size() const {
  std::lock_guard lock(state_->mutex);
  return state_->lines.size();
}

// ---------------------------------------------------------------------------

RecordingModel::RecordingModel(LanguageModel& inner, std::shared_ptr<CallLog> log) : inner_(inner), log_(std::move(log)) {}

Result<Completion> RecordingModel::do_complete(const ChatRequest& request) {
  const auto t0 = Clock::now();
  auto r = inner_.complete(request);
  const double latency = std::chrono::duration<double>(Clock::now() - t0).count();
  if (log_) {
    if (auto w = log_->record_chat(inner_.name(), request, r, latency, r ? r->retries : 0); !w)
      vireskill::log(LogLevel::warning, "models.call_log", w.error().describe());
  }
  return r;
}

// ---------------------------------------------------------------------------

struct ReplayModel::Entries {
  struct Answer {
    std::optional<Completion> completion;
    std::optional<Error> error;
  };
  struct Slot {
    std::vector<Answer> answers;
    std::size_t next = 0;
  };
  std::map<std::string, Slot> by_key;
  std::string recorded_name;
  std::size_t recorded = 0;
  std::size_t served = 0;
  mutable std::mutex mutex;  ///< guards `next` and `served`
};

ReplayModel::ReplayModel(std::unique_ptr<Entries> entries, ReplayOptions options)
    : entries_(std::move(entries)), options_(std::move(options)) {}
ReplayModel::~ReplayModel() = default;

Result<std::unique_ptr<ReplayModel>> ReplayModel::open(const std::string& path, ReplayOptions options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "replay: cannot read call log '" + path + "'");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(std::move(line));
  auto r = from_lines(lines, std::move(options));
  if (!r) return make_error(r.error().code, r.error().message + " (in " + path + ")");
  return r;
}

Result<std::unique_ptr<ReplayModel>> ReplayModel::from_lines(std::span<const std::string> lines,
                                                             ReplayOptions options) {
  auto entries = std::make_unique<Entries>();
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string& text = lines[n];
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = "replay: line " + std::to_string(n + 1) + ": ";
    auto fail = [&](const std::string& what) { return make_error(ErrorCode::parse_error, where + what); };
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
    auto str = [&](const json& obj, const char* key) -> std::optional<std::string> {
      auto it = obj.find(key);
      if (it == obj.end() || !it->is_string()) return std::nullopt;
      return it->get<std::string>();
    };
    const auto schema = str(j, "schema");
    if (!schema) return fail("no schema");
    if (*schema != kCallLogSchema) {
      if (schema->rfind("vireskill.model_call/", 0) == 0)
        return make_error(ErrorCode::version_mismatch, where + "schema '" + *schema + "' is newer than this build");
      return fail("schema '" + *schema + "' is not a model call");
    }
    if (str(j, "kind").value_or("chat") != "chat") continue;
    auto req = j.find("request");
    if (req == j.end() || !req->is_object()) return fail("no request");
    // Re-key from the request itself, so a hand-edited request still matches what it says.
    const std::string key = key_of(*req);
    Entries::Answer answer;
    auto resp = j.find("response");
    auto err = j.find("error");
    if (resp != j.end() && resp->is_object()) {
      Completion c;
      auto text_it = resp->find("text");
      if (text_it == resp->end() || !text_it->is_string()) return fail("response has no text");
      c.text = text_it->get<std::string>();
      c.model = str(*resp, "model").value_or("");
      c.finish_reason = str(*resp, "finish_reason").value_or("");
      auto tokens = [&](const char* k) -> long long {
        auto it = resp->find(k);
        return (it != resp->end() && it->is_number_integer()) ? it->get<long long>() : 0;
      };
      c.prompt_tokens = tokens("prompt_tokens");
      c.completion_tokens = tokens("completion_tokens");
      answer.completion = std::move(c);
    } else if (err != j.end() && err->is_object()) {
      const auto code_name = str(*err, "code");
      ErrorCode code{};
      if (!code_name || !error_code_from_string(*code_name, code)) return fail("error has an unknown code");
      answer.error = make_error(code, str(*err, "message").value_or(""));
    } else {
      return fail("neither a response nor an error");
    }
    if (entries->recorded_name.empty()) entries->recorded_name = str(j, "model_name").value_or("");
    entries->by_key[key].answers.push_back(std::move(answer));
    ++entries->recorded;
  }
  return std::unique_ptr<ReplayModel>(new ReplayModel(std::move(entries), std::move(options)));
}

std::string ReplayModel::name() const {
  if (!options_.name.empty()) return options_.name;
  return "replay:" + (entries_->recorded_name.empty() ? std::string("log") : entries_->recorded_name);
}

std::size_t ReplayModel::recorded_calls() const {
  std::lock_guard lock(entries_->mutex);
  return entries_->recorded;
}
std::size_t ReplayModel::served_calls() const {
  std::lock_guard lock(entries_->mutex);
  return entries_->served;
}

Result<Completion> ReplayModel::do_complete(const ChatRequest& request) {
  const std::string key = request_key(request);
  std::lock_guard lock(entries_->mutex);
  auto it = entries_->by_key.find(key);
  auto describe_request = [&] {
    std::string last_user;
    for (const auto& m : request.messages)
      if (m.role == "user") last_user = m.content;
    return "phase '" + request.phase + "', key " + key + ", last user message '" +
           models_detail::snippet(last_user, 80) + "'";
  };
  if (it == entries_->by_key.end())
    return make_error(ErrorCode::not_found, "replay: no recorded call matches this request (" + describe_request() +
                                                "; the log holds " + std::to_string(entries_->recorded) + " calls)");
  auto& slot = it->second;
  if (slot.next >= slot.answers.size()) {
    if (!options_.repeat_last)
      return make_error(ErrorCode::not_found, "replay: this request was recorded " +
                                                  std::to_string(slot.answers.size()) +
                                                  " time(s) and has been served that often (" + describe_request() + ")");
    slot.next = slot.answers.size() - 1;
  }
  const auto& answer = slot.answers[slot.next++];
  ++entries_->served;
  if (answer.error) return *answer.error;
  Completion c = *answer.completion;
  c.latency_seconds = 0.0;  // served locally
  c.retries = 0;
  return c;
}

}  // namespace vireskill
