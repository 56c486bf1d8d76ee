#include "vireskill/testing/spies.hpp"

#include <algorithm>
#include <mutex>

namespace vireskill::testing {

struct RecordingExecutor::State {
  mutable std::mutex mutex;
  Outcome outcome;
  std::vector<Call> calls;
};

RecordingExecutor::RecordingExecutor(Executor* inner) : inner_(inner), state_(std::make_unique<State>()) {}
RecordingExecutor::~RecordingExecutor() = default;


struct RecordingReflector::State {
  mutable std::mutex mutex;
  std::vector<Diagnosis> script;
  std::size_t used = 0;
  std::vector<Call> calls;
};

RecordingReflector::RecordingReflector(Reflector* inner) : inner_(inner), state_(std::make_unique<State>()) {}
RecordingReflector::~RecordingReflector() = default;


struct RecordingPlanner::State {
  mutable std::mutex mutex;
  std::vector<Plan> plans, replans;
  std::size_t plans_used = 0, replans_used = 0;
  std::map<LmpKey, std::string> lmp;
  ModelUsage usage{1, 0, 0, 0.0};
  std::vector<Call> calls;
};

RecordingPlanner::RecordingPlanner(Planner* inner) : inner_(inner), state_(std::make_unique<State>()) {}
RecordingPlanner::~RecordingPlanner() = default;


// ---- RecordingPlanner

RecordingPlanner& RecordingPlanner::script_plans(std::vector<Plan> plans) {
  std::lock_guard lock(state_->mutex);
  state_->plans = std::move(plans);
  state_->plans_used = 0;
  return *this;
}

RecordingPlanner& RecordingPlanner::script_replans(std::vector<Plan> plans) {
  std::lock_guard lock(state_->mutex);
  state_->replans = std::move(plans);
  state_->replans_used = 0;
  return *this;
}

RecordingPlanner& RecordingPlanner::script_lmp(LmpKind kind, std::string query, std::string code) {
  std::lock_guard lock(state_->mutex);
  state_->lmp[LmpKey{kind, std::move(query)}] = std::move(code);
  return *this;
}

RecordingPlanner& RecordingPlanner::set_usage_per_call(ModelUsage usage) {
  std::lock_guard lock(state_->mutex);
  state_->usage = usage;
  return *this;
}

std::vector<RecordingPlanner::Call> RecordingPlanner::calls() const {
  std::lock_guard lock(state_->mutex);
  return state_->calls;
}

int RecordingPlanner::count(Call::What what) const {
  std::lock_guard lock(state_->mutex);
  return static_cast<int>(std::count_if(state_->calls.begin(), state_->calls.end(), [&](const Call& c) { return c.what == what; }));
}

Result<PlanResult> RecordingPlanner::next(std::vector<Plan>& script, std::size_t& used, const char* what,
                                          const char* phase) {
  if (script.empty())
    return make_error(ErrorCode::not_found, std::string("RecordingPlanner has no scripted ") + what);
  PlanResult r;
  r.plan = script[std::min(used, script.size() - 1)];
  ++used;
  r.usage[phase] = state_->usage;
  return r;
}

Result<PlanResult> RecordingPlanner::do_plan(const Task& task, const PlanContext& context) {
  {
    std::lock_guard lock(state_->mutex);
    state_->calls.push_back({Call::What::plan, task.id, LmpKind::planner, {}, std::nullopt, {}, context.examples.size(),
                      context.attempt});
    if (!inner_) return next(state_->plans, state_->plans_used, "plan", "plan");
  }
  return inner_->plan(task, context);
}

Result<PlanResult> RecordingPlanner::do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                               const PlanContext& context) {
  {
    std::lock_guard lock(state_->mutex);
    state_->calls.push_back({Call::What::replan, task.id, LmpKind::planner, {}, diagnosis, failed, context.examples.size(),
                      context.attempt});
    if (!inner_) return next(state_->replans, state_->replans_used, "replan", "replan");
  }
  return inner_->replan(task, failed, diagnosis, context);
}

Result<LmpResult> RecordingPlanner::do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) {
  {
    std::lock_guard lock(state_->mutex);
    state_->calls.push_back({Call::What::generate_lmp, {}, kind, std::string(query), std::nullopt, {}, 0, 0});
    if (!inner_) {
      LmpResult r;
      auto it = state_->lmp.find(LmpKey{kind, std::string(query)});
      r.code = it != state_->lmp.end() ? it->second
               : kind == LmpKind::composer ? "# " + std::string(query) + "\n"
                                           : std::string("ret_val = None\n");
      r.usage[std::string(to_string(kind))] = state_->usage;
      return r;
    }
  }
  return inner_->generate_lmp(kind, query, context);
}

// ---- RecordingReflector

RecordingReflector& RecordingReflector::script(std::vector<Diagnosis> diagnoses) {
  std::lock_guard lock(state_->mutex);
  state_->script = std::move(diagnoses);
  state_->used = 0;
  return *this;
}

std::vector<RecordingReflector::Call> RecordingReflector::calls() const {
  std::lock_guard lock(state_->mutex);
  return state_->calls;
}

Result<Reflection> RecordingReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) {
  {
    std::lock_guard lock(state_->mutex);
    state_->calls.push_back({task.id, skill.content_hash(), rollout.frames.size()});
    if (!inner_) {
      Reflection r;
      if (state_->script.empty()) {
        r.diagnosis.kind = DiagnosisKind::execution_failure;
        r.diagnosis.chunk_index = 0;
        r.diagnosis.step_index = 0;
        r.diagnosis.explanation = "scripted failure";
      } else {
        r.diagnosis = state_->script[std::min(state_->used, state_->script.size() - 1)];
        ++state_->used;
      }
      return r;
    }
  }
  return inner_->diagnose(task, skill, rollout, control);
}

// ---- RecordingExecutor

RecordingExecutor& RecordingExecutor::set_outcome(Outcome outcome) {
  std::lock_guard lock(state_->mutex);
  state_->outcome = std::move(outcome);
  return *this;
}

std::vector<RecordingExecutor::Call> RecordingExecutor::calls() const {
  std::lock_guard lock(state_->mutex);
  return state_->calls;
}

Result<Rollout> RecordingExecutor::do_run(const Skill& skill, const Task& task, Environment& env,
                                          const ExecOptions& options) {
  Outcome outcome;
  {
    std::lock_guard lock(state_->mutex);
    state_->calls.push_back({task.id, skill.content_hash(), options.seed, options.code_generator != nullptr});
    outcome = state_->outcome;
  }
  if (inner_) return inner_->run(skill, task, env, options);

  if (options.reset) {
    auto info = env.reset(task, options.seed);
    if (!info) return info.error();
  }
  Rollout r;
  r.seed = options.seed;
  for (std::size_t i = 0; i < skill.plan.steps.size(); ++i) {
    const auto& line = skill.plan.steps[i].instruction;
    StepRecord rec;
    rec.step_index = static_cast<int>(i);
    rec.instruction = line;
    rec.frame_begin = rec.frame_end = static_cast<int>(env.frame_count());
    if (line.find("open gripper") != std::string::npos) rec.gripper_action = GripperAction::open;
    if (!skill.find_code(LmpKind::composer, line) && !r.generated_code.count({LmpKind::composer, line})) {
      if (!options.code_generator) {
        rec.error = make_error(ErrorCode::cache_miss, "no composer program cached for '" + line + "'");
        r.errors.push_back(*rec.error);
        r.steps.push_back(std::move(rec));
        return r;
      }
      LmpContext ctx;
      ctx.object_names = env.object_names();
      ctx.seed = options.seed;
      ctx.control = options.control;
      auto code = options.code_generator->generate_lmp(LmpKind::composer, line, ctx);
      if (!code) {
        rec.error = code.error();
        r.errors.push_back(code.error());
        r.steps.push_back(std::move(rec));
        return r;
      }
      for (const auto& [phase, u] : code->usage) r.model_usage[phase] += u;
      r.generated_code[{LmpKind::composer, line}] = code->code;
    }
    r.steps.push_back(std::move(rec));
  }
  r.success = outcome ? outcome(skill, task, options.seed) : false;
  return r;
}

}  // namespace vireskill::testing
