#include "vireskill/testing/spies.hpp"

#include <algorithm>

namespace vireskill::testing {

// ---- RecordingPlanner

RecordingPlanner& RecordingPlanner::script_plans(std::vector<Plan> plans) {
  std::lock_guard lock(mutex_);
  plans_ = std::move(plans);
  plans_used_ = 0;
  return *this;
}

RecordingPlanner& RecordingPlanner::script_replans(std::vector<Plan> plans) {
  std::lock_guard lock(mutex_);
  replans_ = std::move(plans);
  replans_used_ = 0;
  return *this;
}

RecordingPlanner& RecordingPlanner::script_lmp(LmpKind kind, std::string query, std::string code) {
  std::lock_guard lock(mutex_);
  lmp_[LmpKey{kind, std::move(query)}] = std::move(code);
  return *this;
}

RecordingPlanner& RecordingPlanner::set_usage_per_call(ModelUsage usage) {
  std::lock_guard lock(mutex_);
  usage_ = usage;
  return *this;
}

std::vector<RecordingPlanner::Call> RecordingPlanner::calls() const {
  std::lock_guard lock(mutex_);
  return calls_;
}

int RecordingPlanner::count(Call::What what) const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(std::count_if(calls_.begin(), calls_.end(), [&](const Call& c) { return c.what == what; }));
}

Result<PlanResult> RecordingPlanner::next(std::vector<Plan>& script, std::size_t& used, const char* what,
                                          const char* phase) {
  if (script.empty())
    return make_error(ErrorCode::not_found, std::string("RecordingPlanner has no scripted ") + what);
  PlanResult r;
  r.plan = script[std::min(used, script.size() - 1)];
  ++used;
  r.usage[phase] = usage_;
  return r;
}

Result<PlanResult> RecordingPlanner::do_plan(const Task& task, const PlanContext& context) {
  {
    std::lock_guard lock(mutex_);
    calls_.push_back({Call::What::plan, task.id, LmpKind::planner, {}, std::nullopt, {}, context.examples.size(),
                      context.attempt});
    if (!inner_) return next(plans_, plans_used_, "plan", "plan");
  }
  return inner_->plan(task, context);
}

Result<PlanResult> RecordingPlanner::do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                               const PlanContext& context) {
  {
    std::lock_guard lock(mutex_);
    calls_.push_back({Call::What::replan, task.id, LmpKind::planner, {}, diagnosis, failed, context.examples.size(),
                      context.attempt});
    if (!inner_) return next(replans_, replans_used_, "replan", "replan");
  }
  return inner_->replan(task, failed, diagnosis, context);
}

Result<LmpResult> RecordingPlanner::do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) {
  {
    std::lock_guard lock(mutex_);
    calls_.push_back({Call::What::generate_lmp, {}, kind, std::string(query), std::nullopt, {}, 0, 0});
    if (!inner_) {
      LmpResult r;
      auto it = lmp_.find(LmpKey{kind, std::string(query)});
      r.code = it != lmp_.end() ? it->second
               : kind == LmpKind::composer ? "# " + std::string(query) + "\n"
                                           : std::string("ret_val = None\n");
      r.usage[std::string(to_string(kind))] = usage_;
      return r;
    }
  }
  return inner_->generate_lmp(kind, query, context);
}

// ---- RecordingReflector

RecordingReflector& RecordingReflector::script(std::vector<Diagnosis> diagnoses) {
  std::lock_guard lock(mutex_);
  script_ = std::move(diagnoses);
  used_ = 0;
  return *this;
}

std::vector<RecordingReflector::Call> RecordingReflector::calls() const {
  std::lock_guard lock(mutex_);
  return calls_;
}

Result<Reflection> RecordingReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) {
  {
    std::lock_guard lock(mutex_);
    calls_.push_back({task.id, skill.content_hash(), rollout.frames.size()});
    if (!inner_) {
      Reflection r;
      if (script_.empty()) {
        r.diagnosis.kind = DiagnosisKind::execution_failure;
        r.diagnosis.chunk_index = 0;
        r.diagnosis.step_index = 0;
        r.diagnosis.explanation = "scripted failure";
      } else {
        r.diagnosis = script_[std::min(used_, script_.size() - 1)];
        ++used_;
      }
      return r;
    }
  }
  return inner_->diagnose(task, skill, rollout, control);
}

// ---- RecordingExecutor

RecordingExecutor& RecordingExecutor::set_outcome(Outcome outcome) {
  std::lock_guard lock(mutex_);
  outcome_ = std::move(outcome);
  return *this;
}

std::vector<RecordingExecutor::Call> RecordingExecutor::calls() const {
  std::lock_guard lock(mutex_);
  return calls_;
}

Result<Rollout> RecordingExecutor::do_run(const Skill& skill, const Task& task, Environment& env,
                                          const ExecOptions& options) {
  Outcome outcome;
  {
    std::lock_guard lock(mutex_);
    calls_.push_back({task.id, skill.content_hash(), options.seed, options.code_generator != nullptr});
    outcome = outcome_;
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
