#pragma once
// A study: train and evaluate several strategies on one set of tasks into one
// output directory — `vireskill train`, the Python `vireskill.train` and the
// C ABI's `vsk_train` are this function.
//
// For each strategy: `<out>/<strategy>.db` (the skill memory; or a shared
// store, StudyOptions::store), a training
// journal and an evaluation journal (so a killed study resumes exactly), then
// `<out>/report.json` and `report.html` for all strategies. The directory is
// locked for the whole study (RunDirectoryLock).

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/loop/report.hpp"
#include "vireskill/loop/strategy_stack.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop {

struct StudyOptions {
  std::vector<std::string> strategies{"vireskill"};
  std::filesystem::path out = "out/run";
  int rounds = 2;
  int iterations = 5;
  int trials = 5;
  int jobs = 1;
  std::uint64_t seed = 0;
  bool fresh = false;   ///< delete earlier databases and journals of these strategies first
  bool resume = true;   ///< journal training and evaluation (false: neither is resumable)
  bool wait = false;    ///< wait for another study's lock on `out` instead of failing with busy
  std::string wait_hint = "StudyOptions::wait";  ///< how the user asks to wait, named in the busy message
  std::string title = "vireskill study";
  std::string notes;    ///< shown at the top of the report (e.g. the world)
  lmp::VoxelExecutorConfig executor;          ///< the world's executor settings
  std::shared_ptr<LanguageModel> model;       ///< a host's model (see StrategyStackOptions)
  std::optional<ModelConfig> models;          ///< or the built-in endpoint; neither: offline
  /// "perception", "oracle" (StrategyStackOptions::offline_reflector) or
  /// "auto": the best one the world's declared sensors support (perception
  /// when its frames carry depth and masks, else the oracle when it gives
  /// state); the columns' labels say which.
  std::string offline_reflector = "perception";
  /// Called after each training iteration and each evaluated snapshot
  /// (serialised, from worker threads).
  std::function<void(const std::string& strategy, const IterationRecord&)> on_iteration;
  std::function<void(const std::string& strategy, const TaskId&, int snapshot, int successes, int trials)> on_snapshot;
  /// Called when a strategy starts (before any of its work).
  std::function<void(const std::string& strategy, const StrategyStack&)> on_strategy;
  CallControl control;
  /// Where the strategies' memories live instead of `<out>/<strategy>.db`
  /// (study_store_for). `fresh` never deletes anything in it: a shared
  /// memory is not this study's to wipe.
  std::string store{};
  /// Train only the iterations numbered <= this (0: all) and, when that is
  /// not every iteration, evaluate nothing: the work unit of an outside
  /// scheduler, resumed from the journals in `out` (vireskill.distributed).
  int train_until = 0;
  /// false: train only (no evaluation, the report has no evaluation).
  bool evaluate = true;

  // A host's own parts for every strategy (StrategyStackOptions).
  std::shared_ptr<Planner> planner{};
  std::shared_ptr<Reflector> reflector{};
  /// Each strategy's skill store (called once per strategy, before it
  /// trains), instead of `<out>/<strategy>.db` / `store`. `fresh` deletes
  /// the journals only: the host's store is not the study's to wipe.
  std::function<Result<std::shared_ptr<SkillStore>>(const std::string& strategy)> make_store{};
};

/// The store locator of one strategy of a study given `store`: a PostgreSQL
/// URL without schema= keeps each strategy in the schema named after it
/// (schema_name_for: "vireskill", "vireskill_no_transfer", "retry", ...); a URL
/// with schema= or a SQLite path is one memory, so it serves a study of one
/// strategy only (invalid_argument for more). "" = `<out>/<strategy>.db`.
VIRESKILL_EXPORT Result<std::string> study_store_for(const std::string& store, const std::filesystem::path& out,
                                                     const std::string& strategy, std::size_t strategies);

/// Runs the study and writes the report. Errors: those of check_strategy
/// (before anything runs), busy (another study holds `out`), the stores',
/// the trainer's and evaluator's (cancelled when stopped), io_error for the
/// report. Per-iteration failures are records in the report, not errors.
VIRESKILL_EXPORT Result<ReportInput> run_study(const std::vector<Task>& tasks, const EnvironmentFactory& make_environment,
                                               const StudyOptions& options);

}  // namespace vireskill::loop
