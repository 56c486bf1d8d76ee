#include "reflect/reflect_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "reflect/reflector_prompts.hpp"

namespace vireskill::reflect::detail {

// ---------------------------------------------------------------- formatting

std::string cm(double metres) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f cm", metres * 100.0);
  return b;
}

std::string point(const Eigen::Vector3d& p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.3f, %.3f, %.3f) m", p.x(), p.y(), p.z());
  return b;
}

std::string describe(const SceneState::Object& o) {
  const Eigen::Vector3d e = o.aabb.extent();
  return o.name + " (size " + cm(e.x()) + " x " + cm(e.y()) + " x " + cm(e.z()) + ", centre " +
         point(o.aabb.center()) + ")";
}

std::string quoted_step(const Skill& skill, int s) {
  // Counted as step_index counts (from 0), as every plan listing writes them: "[1]" is step_index 1.
  return "step [" + std::to_string(s) + "] ('" + skill.plan.steps[static_cast<std::size_t>(s)].instruction + "')";
}

std::string plan_listing(const Plan& plan) {
  std::string out;
  for (std::size_t i = 0; i < plan.steps.size(); ++i)
    out += "[" + std::to_string(i) + "] " + plan.steps[i].instruction + "\n";
  return out;
}

// ---------------------------------------------------------------- rollouts

FailureCause cause_of(ErrorCode code) {
  switch (code) {
    case ErrorCode::no_path:
    case ErrorCode::envelope_violation:
    case ErrorCode::out_of_workspace: return FailureCause::unreachable;
    case ErrorCode::environment_error: return FailureCause::collision;
    default: return FailureCause::unknown;
  }
}

std::pair<int, int> clamp_frames(const Rollout& rollout, int begin, int end) {
  const int n = static_cast<int>(rollout.frames.size());
  const int b = std::clamp(begin, 0, n);
  return {b, std::clamp(end, b, n)};
}

const StepRecord* record_of(const Rollout& rollout, int step) {
  for (const auto& r : rollout.steps)
    if (r.step_index == step) return &r;
  return nullptr;
}

std::optional<Diagnosis> terminal_error_diagnosis(const Skill& skill, const Rollout& rollout,
                                                  const std::vector<Chunk>& chunks, int evidence_count) {
  for (const auto& r : rollout.steps) {
    if (!r.error) continue;
    const bool code = r.error->code == ErrorCode::code_error || r.error->code == ErrorCode::cache_miss;
    Diagnosis d;
    d.kind = code ? DiagnosisKind::code_error : DiagnosisKind::execution_failure;
    d.cause = code ? FailureCause::code : cause_of(r.error->code);
    d.error_code = r.error->code;
    d.error_message = r.error->describe();
    d.step_index = r.step_index;
    d.chunk_index = chunk_of_step(chunks, r.step_index);
    const bool in_plan = r.step_index >= 0 && r.step_index < static_cast<int>(skill.plan.steps.size());
    d.explanation = "The " + (in_plan ? quoted_step(skill, r.step_index) : "step [" + std::to_string(r.step_index) + "]") +
                    " failed: " + r.error->describe();
    d.evidence_frames = sample_frames(r.frame_begin, r.frame_end, evidence_count);
    return d;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------- model calls

void add_usage(Usage& usage, const std::string& phase, const Completion& c) {
  ModelUsage u;
  u.calls = 1;
  u.prompt_tokens = c.prompt_tokens;
  u.completion_tokens = c.completion_tokens;
  u.seconds = c.latency_seconds;
  usage[phase] += u;
}

Result<std::string> ask(LanguageModel& model, ChatRequest request, const ReplyCheck& check, Usage& usage) {
  std::string problem;
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto reply = model.complete(request);
    if (!reply) return std::move(reply).error();
    add_usage(usage, request.phase, *reply);
    auto bad = check(reply->text);
    if (!bad) return std::move(reply->text);
    problem = *bad;
    request.messages.push_back(ChatMessage{"assistant", reply->text, {}});
    request.messages.push_back(ChatMessage{"user", std::string(prompts::kRetry) + problem + ". Answer again.", {}});
  }
  return make_error(ErrorCode::bad_response,
                    "the model's '" + request.phase + "' answer was unusable twice: " + problem);
}

Result<json> parse_reply_object(std::string_view text) {
  const auto open = text.find('{');
  const auto close = text.rfind('}');
  if (open == std::string_view::npos || close == std::string_view::npos || close < open)
    return make_error(ErrorCode::parse_error, "the answer is not a JSON object");
  const std::string_view body = text.substr(open, close - open + 1);
  json j = json::parse(body.begin(), body.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return make_error(ErrorCode::parse_error, "the answer is not valid JSON");
  return j;
}

Result<json> ask_json(LanguageModel& model, ChatRequest request, const JsonCheck& check, Usage& usage) {
  auto text = ask(
      model, std::move(request),
      [&](const std::string& reply) -> std::optional<std::string> {
        auto j = parse_reply_object(reply);
        if (!j) return j.error().message;
        return check(*j);
      },
      usage);
  if (!text) return std::move(text).error();
  return parse_reply_object(*text);
}

// ---------------------------------------------------------------- JSON fields

namespace {
bool integral(const json& v) {
  if (v.is_number_integer()) return true;
  if (!v.is_number_float()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e9;
}
}  // namespace

std::optional<std::string> require_string(const json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end()) return "the field '" + std::string(key) + "' is missing";
  if (!it->is_string() || it->get<std::string>().empty())
    return "the field '" + std::string(key) + "' must be a non-empty string";
  return std::nullopt;
}

std::optional<std::string> require_int(const json& j, const char* key, int lo, int hi, bool optional) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) {
    if (optional) return std::nullopt;
    return "the field '" + std::string(key) + "' is missing";
  }
  if (!integral(*it)) return "the field '" + std::string(key) + "' must be an integer";
  const auto v = static_cast<long long>(it->get<double>());
  if (v < lo || v > hi)
    return "the field '" + std::string(key) + "' is " + std::to_string(v) + ", outside " + std::to_string(lo) +
           ".." + std::to_string(hi);
  return std::nullopt;
}

std::optional<std::string> require_cause(const json& j, const char* key, bool optional) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) {
    if (optional) return std::nullopt;
    return "the field '" + std::string(key) + "' is missing";
  }
  if (!it->is_string() || !failure_cause_from_string(it->get<std::string>()))
    return "the field '" + std::string(key) + "' must be one of the cause names in the schema";
  return std::nullopt;
}

int int_or(const json& j, const char* key, int fallback) {
  auto it = j.find(key);
  if (it == j.end() || !integral(*it)) return fallback;
  return static_cast<int>(it->get<double>());
}

FailureCause cause_or(const json& j, const char* key, FailureCause fallback) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_string()) return fallback;
  return failure_cause_from_string(it->get<std::string>()).value_or(fallback);
}

Result<void> ask_logic_check(LanguageModel& model, ChatRequest request, const Plan& plan,
                             const std::vector<Chunk>& chunks, Diagnosis& d, Usage& usage) {
  const int n_steps = static_cast<int>(plan.steps.size());
  auto logic = ask_json(
      model, std::move(request),
      [&](const json& j) -> std::optional<std::string> {
        if (auto bad = require_string(j, "explanation")) return bad;
        return require_int(j, "failing_step", -1, n_steps - 1, /*optional=*/true);
      },
      usage);
  if (!logic) return std::move(logic).error();
  d.kind = DiagnosisKind::logic_error;
  d.cause = FailureCause::goal_unmet;
  d.step_index = int_or(*logic, "failing_step", -1);
  d.chunk_index = d.step_index >= 0 ? chunk_of_step(chunks, d.step_index) : -1;
  d.explanation = (*logic)["explanation"].get<std::string>();
  return ok();
}

}  // namespace vireskill::reflect::detail
