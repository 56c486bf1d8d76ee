#pragma once
// Export and import of a skill memory as JSON lines, so skills move between
// robots and between stores (SQLite, in-memory, a host's own).
//
// One record per line:
//   {"schema":"vireskill.skill_record/1","iteration":3,"version":2,
//    "trials":5,"successes":4,"skill":{...vireskill.skill/1...}}
// Importing the records in file order with put(skill, iteration) rebuilds
// the same snapshots (get(task, k) for every k). A line may also be a bare
// skill document (vireskill.skill/1); it is stored at default_iteration.
// "version" is informative (the target store numbers its own versions);
// trials/successes are added to the version the record lands in.

#include <cstddef>
#include <iosfwd>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct ExportOptions {
  std::vector<TaskId> tasks{};  ///< tasks to export; empty = every task
  /// history: every version at every iteration it was stored (reproduces
  /// every snapshot). latest: one record per task, its latest skill.
  enum class Scope { history, latest } scope = Scope::history;
  /// false: the first record that cannot be read (a damaged row, a task with
  /// no skill) fails the export. true: every readable record is written and
  /// the unreadable ones are listed in the report, as import's partial mode
  /// lists bad lines. Stream errors fail the export in both modes.
  bool partial = false;
};

struct ExportProblem {
  TaskId task{};
  int iteration = 0;  ///< the snapshot that could not be read; 0 = the task's history
  Error error{};
};

struct ExportReport {
  std::size_t tasks = 0;    ///< tasks with at least one record written
  std::size_t records = 0;
  std::vector<ExportProblem> problems{};  ///< unreadable records (partial mode only)
};

/// Writes the records to `out`. not_found when a requested task has no skill;
/// io_error when the stream fails; store errors pass through (in partial
/// mode they are listed in ExportReport::problems instead).
VIRESKILL_EXPORT Result<ExportReport> export_skills(SkillStore& store, std::ostream& out,
                                                    const ExportOptions& options = {});

struct ImportOptions {
  /// false: any bad line fails the import and nothing is stored (every line
  /// is parsed and checked before the first put). true: good lines are
  /// imported, bad ones listed in the report.
  bool partial = false;
  int default_iteration = 1;  ///< iteration for bare skill documents; >= 1
  std::vector<TaskId> tasks{};  ///< import only these tasks; empty = all
};

struct ImportProblem {
  std::size_t line = 0;  ///< 1-based line number in the input
  Error error{};
};

struct ImportReport {
  std::size_t records = 0;   ///< records stored (put calls that succeeded)
  std::size_t skipped = 0;   ///< records filtered out by `tasks`
  std::vector<ImportProblem> problems{};  ///< bad lines (partial mode only)
};

/// Reads records from `in` and puts them into `store`. Without `partial`,
/// the first problem is returned as the error, its message starting with
/// "line N: " (parse_error for malformed JSON or fields, version_mismatch
/// for a newer record schema, out_of_range for an iteration below one the
/// store already has for that task). invalid_argument for bad options.
VIRESKILL_EXPORT Result<ImportReport> import_skills(SkillStore& store, std::istream& in,
                                                    const ImportOptions& options = {});

}  // namespace vireskill
