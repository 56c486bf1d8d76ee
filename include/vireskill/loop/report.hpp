#pragma once
// Reports of a training + evaluation run: a JSON document (schema
// "vireskill.report/1", docs/report.md) and a self-contained HTML page with
// learning curves (inline SVG), the last-iteration table (rows = task groups,
// columns = strategies, as the paper's Table I), per-task details, model
// calls, failure kinds and a failure gallery (evidence frames + diagnosis).

#include <filesystem>
#include <string>
#include <vector>

#include "vireskill/core/task.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop {

struct StrategyRun {
  std::string strategy;
  TrainingResult training;
  EvaluationResult evaluation;
  double training_seconds = 0.0;
  double evaluation_seconds = 0.0;
  std::string label;  ///< what the column is ("offline planner + perception reflector"; StrategyStack::label)
  /// Planner calls that reached the planner during evaluation (a counting
  /// wrapper): evaluation replays, so this must be 0.
  int evaluation_planner_calls = 0;
  /// Planner use in training: the sum of the records' planner_calls
  /// (journaled, so a resumed study gives the same).
  [[nodiscard]] int training_planner_calls() const {
    int n = 0;
    for (const auto& r : training.records) n += r.planner_calls;
    return n;
  }
  /// Failed rollouts the strategy could not respond to (the reflector or the
  /// planner failed: IterationRecord::response_error), reported as "n
  /// failures not diagnosed".
  [[nodiscard]] int failures_not_diagnosed() const {
    int n = 0;
    for (const auto& r : training.records) n += r.response_error.has_value();
    return n;
  }
};

/// What went wrong in a study other than the task itself (failed rollouts are
/// results, not errors): the basis of the CLI's exit status.
struct RunErrors {
  int iterations = 0;         ///< training iterations that could not run (IterationAction::error)
  int not_diagnosed = 0;      ///< failures the strategy could not diagnose or repair
  int evaluation_trials = 0;  ///< evaluation trials that could not run
  [[nodiscard]] int total() const { return iterations + not_diagnosed + evaluation_trials; }
};

struct ReportInput;
/// The study's errors, counted from its records.
[[nodiscard]] VIRESKILL_EXPORT RunErrors run_errors(const ReportInput& input);

struct ReportInput {
  std::string title = "vireskill run";
  std::vector<Task> tasks;          ///< their `group` fields define the table's rows
  std::vector<StrategyRun> runs;    ///< one per strategy, in column order
  int snapshots = 10;
  int trials = 5;
  std::uint64_t seed = 0;
  std::string notes;                ///< free text shown at the top (e.g. which planner/reflector ran)
};

/// The last-iteration table: rate[group][strategy] = mean success rate at the
/// last snapshot over the group's tasks; the last row is "overall".
struct ResultsTable {
  std::vector<std::string> groups;
  std::vector<std::string> strategies;
  std::vector<std::string> labels;  ///< what each column is (StrategyRun::label; "" if not known)
  std::vector<std::vector<double>> rate;
};

[[nodiscard]] VIRESKILL_EXPORT ResultsTable last_iteration_table(const ReportInput& input);
/// The table as aligned plain text, for terminals, with a legend naming what
/// each column is (planner and reflector) when the labels are known.
[[nodiscard]] VIRESKILL_EXPORT std::string format_table(const ResultsTable& table);

/// The report (docs/report.md). Compact by default, like every JSON string the
/// library returns (rollouts, skills, diagnoses); `indent` >= 0 indents it, as
/// write_report does for the report.json people open.
[[nodiscard]] VIRESKILL_EXPORT std::string report_json(const ReportInput& input, int indent = -1);
[[nodiscard]] VIRESKILL_EXPORT std::string report_html(const ReportInput& input);

/// Writes report.json and report.html into `directory` (created if needed).
/// io_error naming the path when it cannot be written.
VIRESKILL_EXPORT Result<void> write_report(const ReportInput& input, const std::filesystem::path& directory);

}  // namespace vireskill::loop
