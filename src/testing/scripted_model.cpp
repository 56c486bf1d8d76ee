#include "vireskill/testing/scripted_model.hpp"

#include <algorithm>
#include <mutex>

namespace vireskill::testing {

struct ScriptedModel::State {
  mutable std::mutex mutex;
  std::vector<Rule> rules;
  std::optional<std::string> fallback;
  std::vector<ChatRequest> requests;
};

ScriptedModel::ScriptedModel() : state_(std::make_unique<State>()) {}
ScriptedModel::~ScriptedModel() = default;


ScriptedModel& ScriptedModel::when(Matcher matcher, std::vector<std::string> replies) {
  std::lock_guard lock(state_->mutex);
  if (replies.empty()) replies.emplace_back();
  state_->rules.push_back(Rule{std::move(matcher), std::move(replies), std::nullopt});
  return *this;
}

ScriptedModel& ScriptedModel::when_contains(std::string needle, std::string reply) {
  return when_contains(std::move(needle), std::vector<std::string>{std::move(reply)});
}

ScriptedModel& ScriptedModel::when_contains(std::string needle, std::vector<std::string> replies) {
  return when([needle = std::move(needle)](const ChatRequest& r) { return contains(r, needle); }, std::move(replies));
}

ScriptedModel& ScriptedModel::fail_when(Matcher matcher, Error error) {
  std::lock_guard lock(state_->mutex);
  state_->rules.push_back(Rule{std::move(matcher), {}, std::move(error)});
  return *this;
}

ScriptedModel& ScriptedModel::otherwise(std::string reply) {
  std::lock_guard lock(state_->mutex);
  state_->fallback = std::move(reply);
  return *this;
}

std::vector<ChatRequest> ScriptedModel::requests() const {
  std::lock_guard lock(state_->mutex);
  return state_->requests;
}

int ScriptedModel::call_count() const {
  std::lock_guard lock(state_->mutex);
  return static_cast<int>(state_->requests.size());
}

int ScriptedModel::call_count(std::string_view phase) const {
  std::lock_guard lock(state_->mutex);
  return static_cast<int>(std::count_if(state_->requests.begin(), state_->requests.end(),
                                        [&](const ChatRequest& r) { return r.phase == phase; }));
}

void ScriptedModel::clear_requests() {
  std::lock_guard lock(state_->mutex);
  state_->requests.clear();
}

bool ScriptedModel::contains(const ChatRequest& request, std::string_view needle) {
  return std::any_of(request.messages.begin(), request.messages.end(),
                     [&](const ChatMessage& m) { return m.content.find(needle) != std::string::npos; });
}

Result<Completion> ScriptedModel::do_complete(const ChatRequest& request) {
  std::lock_guard lock(state_->mutex);
  state_->requests.push_back(request);
  const std::string* reply = nullptr;
  for (auto& rule : state_->rules) {
    if (!rule.matcher(request)) continue;
    if (rule.error) return *rule.error;
    reply = &rule.replies[std::min(rule.used, rule.replies.size() - 1)];
    ++rule.used;
    break;
  }
  if (!reply && state_->fallback) reply = &*state_->fallback;
  if (!reply)
    return make_error(ErrorCode::bad_response,
                      "ScriptedModel has no rule for this request (phase '" + request.phase + "')");
  std::size_t prompt_chars = 0;
  for (const auto& m : request.messages) prompt_chars += m.content.size();
  Completion c;
  c.text = *reply;
  c.model = request.model.empty() ? "scripted" : request.model;
  c.finish_reason = "stop";
  // A rough, deterministic token count: ~4 characters per token.
  c.prompt_tokens = static_cast<long long>((prompt_chars + 3) / 4);
  c.completion_tokens = static_cast<long long>((reply->size() + 3) / 4);
  return c;
}

}  // namespace vireskill::testing
