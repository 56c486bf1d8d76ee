#pragma once
// SkillStore: task-indexed skill memory with per-iteration snapshots (Algorithm 1).
//
// Semantics every implementation follows (tests/conformance/ checks them):
// * put(skill, k) records the skill as the task's skill at training
//   iteration k (k >= 1, non-decreasing per task). If its content (plan and
//   code) equals the task's latest version, no new version is made: the
//   iteration is recorded against the existing one. A different skill put
//   at the same iteration as the latest becomes a new version and wins for
//   that iteration; nothing stored is ever overwritten.
// * get(task, k) is the task's skill as of iteration k: the version current
//   after the last put with iteration <= k (nullopt if none). get(task) is the latest.
// * snapshot(k) is get(t, k) for every task that has one.
// * record_trial with a key counts each (version, key) once (idempotent).
// * A committed put is never lost, even if the process dies right after it.
//
// Threading: implementations must be safe to call from several threads.

#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct SkillVersion {
  TaskId task_id;
  int version = 0;                  ///< 1-based, per task
  std::vector<int> iterations;      ///< training iterations at which this version was stored
  std::string content_hash;
  Provenance provenance;
  int trials = 0;                   ///< recorded by record_trial()
  int successes = 0;
  friend bool operator==(const SkillVersion&, const SkillVersion&) = default;
};

class VIRESKILL_EXPORT SkillStore : public Interface {
 public:
  /// Records the skill for its task at `iteration`. Returns the version it
  /// was stored as. invalid_argument for an empty task id or iteration < 1;
  /// out_of_range when iteration is below the task's latest recorded one.
  Result<SkillVersion> put(const Skill& skill, int iteration);
  Result<std::optional<Skill>> get(const TaskId& task, std::optional<int> as_of_iteration = std::nullopt);
  /// Every task's skill as of iteration k (or latest), ordered by task id.
  Result<std::vector<Skill>> snapshot(std::optional<int> as_of_iteration = std::nullopt);
  /// All versions of a task, oldest first (empty if the task has none).
  Result<std::vector<SkillVersion>> history(const TaskId& task);
  /// Adds one evaluation/replay outcome to a version's counters. not_found
  /// for an unknown version. With a non-empty `trial_key` (e.g. the trial's
  /// seed) the outcome is counted once per (version, key): recording the
  /// same key again changes nothing, so a resumed or repeated evaluation
  /// never counts a trial twice. An empty key always counts.
  Result<void> record_trial(const TaskId& task, int version, bool success, const std::string& trial_key = {});
  /// Ids of all tasks with at least one skill, sorted.
  Result<std::vector<TaskId>> tasks();

 protected:
  virtual Result<SkillVersion> do_put(const Skill& skill, int iteration) = 0;
  virtual Result<std::optional<Skill>> do_get(const TaskId& task, std::optional<int> as_of_iteration) = 0;
  virtual Result<std::vector<Skill>> do_snapshot(std::optional<int> as_of_iteration) = 0;
  virtual Result<std::vector<SkillVersion>> do_history(const TaskId& task) = 0;
  virtual Result<void> do_record_trial(const TaskId& task, int version, bool success, const std::string& trial_key) = 0;
  virtual Result<std::vector<TaskId>> do_tasks() = 0;
};

}  // namespace vireskill
