#pragma once
// Trainer: Algorithm 1 of the paper (training stage).
//
// For each round (default 2) and each task: start from the task's stored
// skill if it has one (exploitation), else plan from the description. Then
// `iterations_per_round` iterations (default 5): execute with a fresh seed; on
// success store the skill as the task's version for this iteration; on
// failure respond as the strategy says (at most iterations-1 replans a round:
// a replan after the round's last iteration would never be verified).
//
// Iterations are barriers: every task finishes iteration i before any starts
// i + 1 (so rounds are too), as in the paper's loop order. Tasks run in
// parallel over `jobs` workers, one Environment each (kept for the whole
// run). Retrieved examples (formula R) go into the first plan of every task
// and into every replan, with other tasks' skills as of the previous
// iteration (P_{i-1}), so results do not depend on `jobs`.
//
// Resumable: with a journal path, every finished iteration is appended (with
// the skill to continue from); a rerun with the same journal continues each
// task after its last finished iteration and returns the same records an
// uninterrupted run would.

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/core/executor.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/loop/strategy.hpp"

namespace vireskill::loop {

/// Makes one Environment per worker. Called from the worker's thread.
using EnvironmentFactory = std::function<Result<std::unique_ptr<Environment>>()>;

/// The parts a loop runs on. Not owned; all must outlive the run. The
/// planner, executor and store are shared by the workers (their thread-safety
/// contracts allow it).
struct LoopComponents {
  Planner* planner = nullptr;
  Executor* executor = nullptr;
  SkillStore* store = nullptr;
  EnvironmentFactory make_environment;
};

/// What a training iteration did with its skill.
enum class IterationAction {
  stored,       ///< the rollout succeeded: the skill was stored for this iteration
  kept,         ///< failed; the strategy (or a failed response) keeps the skill
  regenerated,  ///< failed; a fresh plan from the description (Retry)
  replanned,    ///< failed; diagnosed and repaired
  no_replan,    ///< failed in the round's last iteration (a repair would never be verified)
  error,        ///< nothing could run (no plan, an environment or model error)
};
/// The stable lower-case name ("no_replan"), as in journals and reports.
[[nodiscard]] VIRESKILL_EXPORT std::string_view to_string(IterationAction action) noexcept;
/// Inverse of to_string; false for an unknown name.
[[nodiscard]] VIRESKILL_EXPORT bool iteration_action_from_string(std::string_view name, IterationAction& out) noexcept;

/// What happened in one training iteration.
struct IterationRecord {
  TaskId task;
  int round = 0;       ///< 1-based
  int iteration = 0;   ///< global, 1-based: (round-1) * iterations_per_round + k
  int k = 0;           ///< 1-based within the round
  std::uint64_t seed = 0;
  bool success = false;
  bool from_memory = false;     ///< the round started from a stored skill and this is still it
  std::string skill_hash;       ///< the skill that was executed ("" if there was none)
  int stored_version = 0;       ///< the store's version number after a success, else 0
  IterationAction action = IterationAction::error;
  std::optional<Diagnosis> diagnosis;
  std::optional<Error> error;   ///< the rollout's terminal error, or why nothing ran
  /// Why the failure could not be diagnosed or repaired (the reflector or the
  /// planner failed); the iteration then kept its skill. Counted and reported
  /// ("n failures not diagnosed"), never silent.
  std::optional<Error> response_error;
  /// Every model call of the iteration by phase (planning, code generation
  /// and its repairs, reflection, replanning), failed calls included.
  std::map<std::string, ModelUsage> usage;
  double seconds = 0.0;
  /// What the planner did in this iteration: plan and replan invocations plus
  /// the programs it generated during the rollout, whatever the planner (the
  /// offline planner makes no model calls, so usage alone cannot show them).
  int planner_calls = 0;
  /// Retrieved examples given to the planner in this iteration.
  int examples = 0;
  /// Copies of the diagnosis's evidence frames (at most TrainerOptions::
  /// evidence_frames), for the report's failure gallery. Not in the journal
  /// line: with a journal they are kept beside it as PNG files
  /// (<journal>.evidence/, within TrainerOptions::evidence_bytes) and read
  /// back on a resume, so a resumed report shows the same gallery.
  std::vector<Frame> evidence;

  [[nodiscard]] int model_calls() const {
    int n = 0;
    for (const auto& [p, u] : usage) n += u.calls;
    return n;
  }
};

/// Rollouts shared by trainers whose executors, planners and environments
/// behave identically (the strategies of one study). A rollout that called no
/// model is a pure function of (task, skill content, seed, executor, planner):
/// the programs a rule-based planner writes for missing code are too. So
/// another strategy running the same skill with the same seed takes the
/// rollout, and the code it generated, from here instead of running it
/// again. Rollouts that called a model are never shared. Only failures keep
/// their frames (reflection reads them); at most `capacity` rollouts and
/// `frame_bytes` of their pixels are kept (a failure that would pass the
/// latter is not kept). Thread-safe.
class VIRESKILL_EXPORT SharedRollouts {
 public:
  explicit SharedRollouts(std::size_t capacity = 512, std::size_t frame_bytes = std::size_t{256} << 20);
  ~SharedRollouts();
  [[nodiscard]] std::optional<Rollout> find(const std::string& key) const;
  void put(const std::string& key, const Rollout& rollout);
  /// How many rollouts were taken from here instead of run.
  [[nodiscard]] std::size_t hits() const;

 private:
  struct State;  // the rollouts, their frames' bytes and the hits, under a lock
  std::unique_ptr<State> state_;
};

struct TrainerOptions {
  int rounds = 2;
  int iterations_per_round = 5;
  std::uint64_t seed = 0;   ///< base of every environment and planner seed
  int jobs = 1;
  std::filesystem::path journal;  ///< empty: not resumable
  int evidence_frames = 4;        ///< frames kept per diagnosis for reports (0 = none)
  /// With a journal: the PNG bytes of evidence frames kept beside it, over
  /// the whole run (a frame that would pass it is kept nowhere, so a resumed
  /// run keeps the same frames as an uninterrupted one).
  std::size_t evidence_bytes = std::size_t{64} << 20;
  /// Called after each iteration (serialised; from worker threads).
  std::function<void(const IterationRecord&)> on_iteration;
  CallControl control;
  /// Run only the iterations numbered <= this (global, 1-based; 0: all), e.g.
  /// one iteration at a time under an outside scheduler (vireskill.distributed
  /// runs each task's iteration i as a unit, resumed from its journal). The
  /// result is then `complete` when those iterations ran.
  int until_iteration = 0;
  /// Replays shared with other trainers of the same study (see SharedRollouts); null: none.
  std::shared_ptr<SharedRollouts> shared_rollouts;
};

struct TrainingResult {
  std::vector<IterationRecord> records;  ///< ordered by task (input order), then iteration
  bool complete = true;                  ///< false if cancelled before every iteration ran
};

/// unsupported when the strategy's reflector needs more than the
/// environment's declared sensors give (Reflector::needs against
/// Environment::sensors), naming what is missing and what would work; ok when
/// it fits or the environment declares nothing. Trainer::run checks it before
/// the first rollout.
VIRESKILL_EXPORT Result<void> check_sensors(const Strategy& strategy, const Environment& env);

class VIRESKILL_EXPORT Trainer {
 public:
  Trainer(LoopComponents components, Strategy strategy, TrainerOptions options = {});

  /// Trains on `tasks`. Errors: invalid_argument (missing components, bad
  /// options, duplicate task ids), io_error / parse_error for the journal.
  /// Per-iteration failures are records, not errors. Cancellation returns the
  /// records so far with complete = false.
  Result<TrainingResult> run(const std::vector<Task>& tasks);

 private:
  struct TaskState;
  Result<void> run_iteration(const Task& task, int round, int k, Environment& env, TaskState& state);
  Result<std::vector<RetrievedExample>> examples_for(const Task& task, const Plan* failed, int iteration) const;
  Result<void> respond_to_failure(const Task& task, int round, int k, Environment& env, const Rollout& rollout,
                                  const CallControl& control, IterationRecord& rec, std::optional<Skill>& skill,
                                  TaskState& state);

  LoopComponents parts_;
  Strategy strategy_;
  TrainerOptions options_;
};

}  // namespace vireskill::loop
