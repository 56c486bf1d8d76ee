#pragma once
// Strategies: how the lifelong loop responds to a failed rollout. The paper's
// method and its baselines differ only in these choices, so they are data
// composed from a Planner, an optional Reflector and an optional example
// source — not separate loops.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"
#include "vireskill/loop/information_contract.hpp"

namespace vireskill::loop {

/// What the loop does after a failed rollout (before the round's last iteration).
enum class FailureResponse {
  keep,                ///< keep the skill and execute it again
  regenerate,          ///< Retry: a fresh plan from the description (a new planner seed)
  reflect_and_replan,  ///< Reflexion, REFLECT, ViReSkill: diagnose, then repair
};

/// What the example source is asked for.
struct RetrievalRequest {
  const Task* task = nullptr;
  const Plan* failed_plan = nullptr;   ///< the plan that just failed (for line similarity)
  bool transfer = true;                ///< false: only the task's own skills (the ablation)
  /// Other tasks' skills are taken as of this training iteration, so results
  /// do not depend on the order in which parallel workers finish.
  std::optional<int> other_tasks_as_of;
};

using ExampleSource = std::function<Result<std::vector<RetrievedExample>>(const RetrievalRequest&)>;

struct Strategy {
  std::string name;
  FailureResponse on_failure = FailureResponse::reflect_and_replan;
  Reflector* reflector = nullptr;  ///< required for reflect_and_replan (not owned)
  /// Retrieved examples (formula R) for the first plan of every task and for
  /// every replan; empty: no retrieval.
  ExampleSource examples;
  bool transfer = true;
  /// VoxPoser as the paper runs it: one plan per task, generated and executed
  /// once (its programs are generated then), stored whatever the outcome and
  /// never planned again; evaluation scores it over its trials. Training runs
  /// only the first iteration of each task.
  bool plan_once = false;
  /// What the repair receives of a diagnosis (information_contract(name)
  /// for the built-in strategies); the default passes everything.
  InformationContract contract = InformationContract::everything();
};

/// The strategy names the CLI knows, in the paper's order.
VIRESKILL_EXPORT const std::vector<std::string>& known_strategy_names();

/// Checks a strategy's parts fit together; invalid_argument naming what is missing.
VIRESKILL_EXPORT Result<void> validate(const Strategy& strategy);

}  // namespace vireskill::loop
