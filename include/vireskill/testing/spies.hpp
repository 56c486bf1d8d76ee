#pragma once
// Recording spies for Planner, Reflector and Executor. Each either forwards to
// an inner implementation (and records what passed through) or, without one,
// answers from a script. Thread-safe.

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/executor.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"

namespace vireskill::testing {

class VIRESKILL_EXPORT RecordingPlanner final : public Planner {
 public:
  struct Call {
    enum class What { plan, replan, generate_lmp } what = What::plan;
    TaskId task;
    LmpKind kind = LmpKind::planner;
    std::string query;
    std::optional<Diagnosis> diagnosis;
    Plan failed;
    std::size_t examples = 0;  ///< retrieved examples offered
    int attempt = 0;
  };

  /// Forwards every call to `inner` (not owned; must outlive the spy).
  explicit RecordingPlanner(Planner* inner = nullptr);
  ~RecordingPlanner() override;

  /// Scripted mode: plan() returns these in turn (the last repeats).
  RecordingPlanner& script_plans(std::vector<Plan> plans);
  /// Scripted mode: replan() returns these in turn (the last repeats).
  RecordingPlanner& script_replans(std::vector<Plan> plans);
  /// Scripted mode: generate_lmp(kind, query) returns `code`. Unscripted
  /// queries get `ret_val = None` for low-level kinds and a comment for composer.
  RecordingPlanner& script_lmp(LmpKind kind, std::string query, std::string code);
  /// Each scripted call reports this usage (default: one call, "planner" phase).
  RecordingPlanner& set_usage_per_call(ModelUsage usage);

  [[nodiscard]] std::vector<Call> calls() const;
  [[nodiscard]] int count(Call::What what) const;
  [[nodiscard]] std::string name() const override { return inner_ ? "recording:" + inner_->name() : "recording"; }
  [[nodiscard]] std::string prompt_version() const override { return inner_ ? inner_->prompt_version() : ""; }

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override;
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override;
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override;

 private:
  Result<PlanResult> next(std::vector<Plan>& script, std::size_t& used, const char* what, const char* phase);

  Planner* inner_;
  struct State;  // the scripts, the programs and the calls, under a lock
  std::unique_ptr<State> state_;
  std::vector<Call> calls_;
};

class VIRESKILL_EXPORT RecordingReflector final : public Reflector {
 public:
  struct Call {
    TaskId task;
    std::string skill_hash;
    std::size_t frames = 0;
  };
  explicit RecordingReflector(Reflector* inner = nullptr);
  ~RecordingReflector() override;
  /// Scripted mode: diagnoses in turn (the last repeats). Default: an
  /// execution_failure of chunk 0.
  RecordingReflector& script(std::vector<Diagnosis> diagnoses);
  [[nodiscard]] std::vector<Call> calls() const;
  [[nodiscard]] std::string name() const override { return inner_ ? "recording:" + inner_->name() : "recording"; }

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  Reflector* inner_;
  struct State;  // the script and the calls, under a lock
  std::unique_ptr<State> state_;
  std::vector<Call> calls_;
};

/// Scripted mode runs each plan step kinematically nowhere: it resolves each
/// step's composer program (from the skill's cache, else via
/// options.code_generator, else a cache_miss failure) and reports the
/// scripted outcome. Inner mode forwards to a real executor.
class VIRESKILL_EXPORT RecordingExecutor final : public Executor {
 public:
  struct Call {
    TaskId task;
    std::string skill_hash;
    std::uint64_t seed = 0;
    bool could_generate = false;  ///< a code generator was passed
  };
  using Outcome = std::function<bool(const Skill&, const Task&, std::uint64_t seed)>;

  explicit RecordingExecutor(Executor* inner = nullptr);
  ~RecordingExecutor() override;
  /// Scripted mode: whether a run succeeds (default: never).
  RecordingExecutor& set_outcome(Outcome outcome);
  [[nodiscard]] std::vector<Call> calls() const;
  [[nodiscard]] std::string name() const override { return inner_ ? "recording:" + inner_->name() : "recording"; }

 protected:
  Result<Rollout> do_run(const Skill& skill, const Task& task, Environment& env, const ExecOptions& options) override;

 private:
  Executor* inner_;
  struct State;  // the outcome and the calls, under a lock
  std::unique_ptr<State> state_;
  std::vector<Call> calls_;
};

}  // namespace vireskill::testing
