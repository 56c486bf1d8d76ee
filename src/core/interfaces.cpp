// The non-virtual halves of the core interfaces: argument checks in one place.
#include <cmath>
#include <mutex>

#include "vireskill/core/executor.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/core/usage.hpp"

namespace vireskill {
namespace {
Error invalid(std::string msg) { return make_error(ErrorCode::invalid_argument, std::move(msg)); }

std::optional<Error> check_control(const CallControl& c) {
  if (c.stop_requested()) return make_error(ErrorCode::cancelled, "cancelled before the call started");
  if (c.expired()) return make_error(ErrorCode::deadline_exceeded, "deadline passed before the call started");
  return std::nullopt;
}
}  // namespace

Result<Completion> LanguageModel::complete(const ChatRequest& request) {
  if (request.messages.empty()) return invalid("chat request has no messages");
  for (std::size_t i = 0; i < request.messages.size(); ++i) {
    const auto& role = request.messages[i].role;
    if (role != "system" && role != "user" && role != "assistant")
      return invalid("message " + std::to_string(i) + " has role '" + role +
                     "'; expected system, user or assistant");
    for (const auto& img : request.messages[i].images)
      if (img.bytes.empty() || (img.mime_type != "image/png" && img.mime_type != "image/jpeg"))
        return invalid("message " + std::to_string(i) + " has an empty image or one that is not PNG/JPEG");
  }
  if (!std::isfinite(request.temperature) || request.temperature < 0.0)
    return invalid("temperature must be a finite number >= 0");
  if (request.max_tokens < 1) return invalid("max_tokens must be >= 1");
  if (request.response_format && request.response_format->name.empty())
    return invalid("response_format needs a name");
  if (auto e = check_control(request.control)) return *e;
  // A model that wraps another calls complete() on it from inside its own
  // do_complete(): count only the outermost call, once, however it ends.
  static thread_local int depth = 0;
  struct Nesting {
    Nesting() { ++depth; }
    ~Nesting() { --depth; }
  };
  Result<Completion> r = [&] {
    Nesting nested;
    return do_complete(request);
  }();
  // A call the run's budget refused never reached the model: not a model call.
  const bool refused = !r && r.error().code == ErrorCode::budget_exceeded;
  if (depth == 0 && request.control.usage && !refused) {
    ModelUsage u;
    u.calls = 1;
    if (r) {
      u.prompt_tokens = r->prompt_tokens;
      u.completion_tokens = r->completion_tokens;
      u.seconds = r->latency_seconds;
    } else {
      u.failed = 1;
    }
    request.control.usage->add(request.phase.empty() ? std::string("unlabelled") : request.phase, u);
  }
  return r;
}

struct UsageMeter::State {
  mutable std::mutex mutex;
  std::map<std::string, ModelUsage> totals;
};

UsageMeter::UsageMeter() : state_(std::make_unique<State>()) {}
UsageMeter::~UsageMeter() = default;

void UsageMeter::add(const std::string& phase, const ModelUsage& usage) {
  std::lock_guard lock(state_->mutex);
  state_->totals[phase] += usage;
}

std::map<std::string, ModelUsage> UsageMeter::totals() const {
  std::lock_guard lock(state_->mutex);
  return state_->totals;
}

int UsageMeter::calls() const {
  std::lock_guard lock(state_->mutex);
  int n = 0;
  for (const auto& [phase, u] : state_->totals) n += u.calls;
  return n;
}

Result<std::vector<Embedding>> Embedder::embed(std::span<const std::string> texts) {
  if (texts.empty()) return invalid("embed() needs at least one text");
  auto r = do_embed(texts);
  if (!r) return r;
  if (r->size() != texts.size())
    return make_error(ErrorCode::bad_response, name() + " returned " + std::to_string(r->size()) +
                                                   " embeddings for " + std::to_string(texts.size()) + " texts");
  for (const auto& e : *r)
    if (static_cast<int>(e.size()) != dimension())
      return make_error(ErrorCode::bad_response, name() + " returned a vector of dimension " +
                                                     std::to_string(e.size()) + ", expected " +
                                                     std::to_string(dimension()));
  return r;
}

Result<PlanResult> Planner::plan(const Task& task, const PlanContext& context) {
  if (task.description.empty()) return invalid("task '" + task.id + "' has an empty description");
  if (auto e = check_control(context.control)) return *e;
  return do_plan(task, context);
}

Result<PlanResult> Planner::replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                   const PlanContext& context) {
  if (task.description.empty()) return invalid("task '" + task.id + "' has an empty description");
  if (auto e = check_control(context.control)) return *e;
  return do_replan(task, failed, diagnosis, context);
}

Result<LmpResult> Planner::generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) {
  if (query.empty()) return invalid(std::string("empty query for ") + std::string(to_string(kind)));
  if (auto e = check_control(context.control)) return *e;
  return do_generate_lmp(kind, query, context);
}

Result<Rollout> Executor::run(const Skill& skill, const Task& task, Environment& env, const ExecOptions& options) {
  if (skill.plan.steps.empty()) return invalid("skill for task '" + skill.task_id + "' has an empty plan");
  if (auto e = check_control(options.control)) return *e;
  return do_run(skill, task, env, options);
}

std::string missing_sensors(const ReflectorNeeds& needs, const Sensors& sensors) {
  std::vector<std::string> missing;
  if (needs.perception && !sensors.perception)
    missing.emplace_back(sensors.frames ? "depth, instance masks and the camera in its frames (they are RGB only)"
                                        : "frames with depth, instance masks and the camera");
  else if (needs.frames && !sensors.frames)
    missing.emplace_back("camera frames");
  if (needs.state && !sensors.state) missing.emplace_back("privileged state (Environment::state())");
  std::string out;
  for (const auto& m : missing) out += (out.empty() ? "" : " and ") + m;
  return out;
}

Result<Reflection> Reflector::diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                       const CallControl& control) {
  if (rollout.success) return invalid("cannot diagnose a successful rollout");
  if (auto e = check_control(control)) return *e;
  return do_diagnose(task, skill, rollout, control);
}

Result<SkillVersion> SkillStore::put(const Skill& skill, int iteration) {
  if (skill.task_id.empty()) return invalid("skill has an empty task id");
  if (iteration < 1) return invalid("iteration must be >= 1, got " + std::to_string(iteration));
  if (skill.plan.steps.empty()) return invalid("skill for task '" + skill.task_id + "' has an empty plan");
  return do_put(skill, iteration);
}

Result<std::optional<Skill>> SkillStore::get(const TaskId& task, std::optional<int> as_of_iteration) {
  if (task.empty()) return invalid("empty task id");
  if (as_of_iteration && *as_of_iteration < 0) return invalid("as_of_iteration must be >= 0");
  return do_get(task, as_of_iteration);
}

Result<std::vector<Skill>> SkillStore::snapshot(std::optional<int> as_of_iteration) {
  if (as_of_iteration && *as_of_iteration < 0) return invalid("as_of_iteration must be >= 0");
  return do_snapshot(as_of_iteration);
}

Result<std::vector<SkillVersion>> SkillStore::history(const TaskId& task) {
  if (task.empty()) return invalid("empty task id");
  return do_history(task);
}

Result<void> SkillStore::record_trial(const TaskId& task, int version, bool success, const std::string& trial_key) {
  if (task.empty()) return invalid("empty task id");
  if (version < 1) return invalid("version must be >= 1");
  if (trial_key.size() > 256) return invalid("trial key longer than 256 bytes");
  return do_record_trial(task, version, success, trial_key);
}

Result<std::vector<TaskId>> SkillStore::tasks() { return do_tasks(); }

}  // namespace vireskill
