#pragma once
// Evaluator: Algorithm 2 of the paper (evaluation stage).
//
// For each task and each snapshot k = 1..K (K = rounds x iterations per
// round): if the snapshot holds a skill for the task, run it `trials` times
// (default 5) with evaluation seeds (disjoint from training seeds) and record
// the success rate; else the rate is 0. Runs are pure replays: no code
// generator is passed, so a missing program is a failure, never a model call
// — except with generate_missing_code (VoxPoser, which writes a line's
// programs when it first reaches it): the planner then writes what the
// version lacks, once per version, counted in SnapshotScore::planner_calls.
//
// Identical skill versions (same content hash) are evaluated once per task and
// their result reused for every snapshot holding them — the seeds depend only
// on (task, trial), so this gives exactly the numbers a re-run would. Switch
// it off with reuse_identical_versions = false.
//
// Each executed trial is added to its version's trial counters in the store
// under the key "eval:<trial seed>", so evaluating again (a resume, or a
// second `vireskill eval`) never counts a trial twice. Resumable: with a
// journal path every evaluated (task, snapshot) is appended, and a rerun
// takes the journaled scores that still match (same seed, trials, reuse
// setting and skill hash) instead of running them again.

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop {

/// Trial outcomes of skill versions, shared by evaluators whose executors and
/// environments behave identically (the strategies of one study share one
/// world and one executor configuration). A rollout is deterministic in
/// (task, skill content, seed), so a version another strategy already
/// evaluated with the same seeds and trial count is not run again; its
/// outcomes are recorded as this evaluator's own (trial counters included).
/// Thread-safe.
class VIRESKILL_EXPORT EvaluationOutcomes {
 public:
  struct Outcome {
    std::vector<bool> successes;             ///< per trial, in order
    std::vector<std::string> failure_kinds;
    int model_calls = 0;
    int planner_calls = 0;
    int errors = 0;
  };
  EvaluationOutcomes();
  ~EvaluationOutcomes();
  [[nodiscard]] std::optional<Outcome> find(const std::string& key) const;
  void put(const std::string& key, Outcome outcome);
  /// How many evaluations were taken from here instead of run.
  [[nodiscard]] std::size_t hits() const;

 private:
  struct State;  // the outcomes and the hits, under a lock
  std::unique_ptr<State> state_;
};

struct EvaluatorOptions {
  int snapshots = 10;     ///< K
  int trials = 5;         ///< N
  std::uint64_t seed = 0;
  int jobs = 1;
  bool reuse_identical_versions = true;
  std::filesystem::path journal;  ///< empty: not resumable
  /// Called after each (task, snapshot), journaled ones included (serialised; from worker threads).
  std::function<void(const TaskId&, int snapshot, int successes, int trials)> on_snapshot;
  CallControl control;
  /// Outcomes shared with other evaluators of the same study (see EvaluationOutcomes); null: none.
  std::shared_ptr<EvaluationOutcomes> shared_outcomes;
  /// Programs missing from a version are written by LoopComponents::planner
  /// when a trial first reaches their line (kept for the version's later
  /// trials, never stored), as VoxPoser runs. Off: a missing program fails
  /// the trial with cache_miss. Strategy::plan_once strategies turn it on.
  bool generate_missing_code = false;
};

struct SnapshotScore {
  TaskId task;
  int snapshot = 0;
  bool has_skill = false;
  std::string skill_hash;
  int successes = 0;
  int trials = 0;
  bool reused = false;  ///< taken from an identical version's evaluation
  int model_calls = 0;  ///< should be 0: evaluation only replays
  /// Programs the planner wrote during these trials (generate_missing_code only).
  int planner_calls = 0;
  /// Trials that could not run at all (the executor or the world failed, not
  /// the skill: a reset error, a dead endpoint); they count as failures too.
  int errors = 0;
  std::vector<std::string> failure_kinds;  ///< error code names of failed trials ("goal_not_met" if none)

  [[nodiscard]] double rate() const { return trials == 0 ? 0.0 : static_cast<double>(successes) / trials; }
};

struct EvaluationResult {
  std::vector<SnapshotScore> scores;  ///< by task (input order), then snapshot
  bool complete = true;

  /// Mean success rate over tasks at each snapshot (index 0 = snapshot 1).
  /// With a non-empty `task_ids`, only those tasks.
  [[nodiscard]] VIRESKILL_EXPORT std::vector<double> learning_curve(const std::vector<TaskId>& task_ids = {}) const;
  [[nodiscard]] VIRESKILL_EXPORT const SnapshotScore* find(const TaskId& task, int snapshot) const;
};

class VIRESKILL_EXPORT Evaluator {
 public:
  Evaluator(LoopComponents components, EvaluatorOptions options = {});
  Result<EvaluationResult> run(const std::vector<Task>& tasks);

 private:
  LoopComponents parts_;
  EvaluatorOptions options_;
};

}  // namespace vireskill::loop
