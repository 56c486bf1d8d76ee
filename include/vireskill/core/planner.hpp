#pragma once
// Planner: language -> plan lines, plan repair, and the LMP programs for them.
//
// Threading: one Planner instance may be shared by several workers; the
// implementations shipped with vireskill are safe to call concurrently.

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// Which half of formula R selected a skill: the task-description cosine or
/// the failed plan's line similarity.
enum class RetrievalRule { task_similarity, line_similarity };

/// A stored skill offered to the planner as an example (formula R).
struct RetrievedExample {
  Skill skill;
  double score = 0.0;
  RetrievalRule rule = RetrievalRule::task_similarity;
};

struct PlanContext {
  std::vector<std::string> object_names;     ///< objects = [...]
  std::vector<RetrievedExample> examples;    ///< retrieved skills ("" = none)
  std::uint64_t seed = 0;                    ///< for planners that sample choices
  int attempt = 0;                           ///< 0 for the first plan, n for the n-th replan
  CallControl control;
};

struct LmpContext {
  std::vector<std::string> object_names;
  std::string parent_query;   ///< the composer line this low-level call came from ("" for composer)
  std::uint64_t seed = 0;
  CallControl control;
};

/// What plan()/replan()/generate_lmp() return: the product and its model usage.
struct PlanResult {
  Plan plan;
  std::map<std::string, ModelUsage> usage;
};
struct LmpResult {
  std::string code;
  std::map<std::string, ModelUsage> usage;
};

class VIRESKILL_EXPORT Planner : public Interface {
 public:
  /// A fresh plan for the task. invalid_argument for an empty description.
  Result<PlanResult> plan(const Task& task, const PlanContext& context);
  /// A repaired plan from the failed one and its diagnosis.
  Result<PlanResult> replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                            const PlanContext& context);
  /// The program text for one (kind, query): composer code for a plan line,
  /// or a low-level LMP. invalid_argument for an empty query.
  Result<LmpResult> generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context);

  [[nodiscard]] virtual std::string name() const = 0;
  /// The version of the prompt templates this planner writes with (stored in
  /// Provenance::prompt_version of the skills it produces); "" for planners
  /// without prompts.
  [[nodiscard]] virtual std::string prompt_version() const { return {}; }

 protected:
  virtual Result<PlanResult> do_plan(const Task& task, const PlanContext& context) = 0;
  virtual Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                       const PlanContext& context) = 0;
  virtual Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) = 0;
};

}  // namespace vireskill
