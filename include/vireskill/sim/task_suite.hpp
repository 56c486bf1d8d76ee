#pragma once
// The built-in task suite and the JSON task format (docs/sim.md describes it).
//
// A task file is data: objects (kind, colour, size range, placement region),
// fixtures, the instruction and the goal as predicates, modelled on LIBERO's
// BDDL files. Loading validates the whole file; an invalid file is a
// parse_error naming the offending field.

#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/sim/export.hpp"

namespace vireskill::sim {

/// One parsed and validated task file.
struct TaskDefinition {
  Task task;                ///< id, description (the instruction), suite, group
  std::string source_json;  ///< the file's text, kept so an Environment can rebuild the scene
  std::string source_path;  ///< where it was loaded from ("" when parsed from a string)
  /// What the task says it runs on (its file's "robot": "panda" or
  /// "floating"); empty when it says nothing (the world's default, the Panda).
  std::string robot;
};

/// What carries the gripper for `def` in a world whose robot option is
/// `option` ("auto", "panda" or "floating"): the option unless it is "auto";
/// with "auto" the task's own robot, the Panda when the task says nothing.
/// Returns "panda" or "floating".
VIRESKILL_SIM_EXPORT std::string robot_for(const TaskDefinition& def, std::string_view option = "auto");
/// The one robot every task of a run gets (robot_for each): the executor
/// plans for one robot model. invalid_argument naming two tasks when "auto"
/// puts them on different robots (pass "panda" or "floating" then).
VIRESKILL_SIM_EXPORT Result<std::string> robot_for_run(const std::vector<TaskDefinition>& defs,
                                                       std::string_view option = "auto");

/// Parse and validate one task document. parse_error on malformed JSON or a
/// bad field (unknown kind, colour, predicate, region or name).
VIRESKILL_SIM_EXPORT Result<TaskDefinition> parse_task(std::string_view json_text,
                                                       std::string_view source_path = {});
/// Read and parse one file. io_error when it cannot be read.
VIRESKILL_SIM_EXPORT Result<TaskDefinition> load_task_file(const std::string& path);
/// Every *.json below `directory` (recursively), sorted by task id.
/// io_error when the directory does not exist; parse_error for the first bad file.
VIRESKILL_SIM_EXPORT Result<std::vector<TaskDefinition>> load_task_directory(const std::string& directory);

/// Where the built-in suite lives: $VIRESKILL_TASKS_DIR if set, else the
/// source tree this library was built from, else the install prefix's
/// share/vireskill/tasks. not_found when none exists.
VIRESKILL_SIM_EXPORT Result<std::string> builtin_tasks_directory();
/// The built-in suite (at least 16 tasks in groups object, spatial, goal, long, rlbench).
VIRESKILL_SIM_EXPORT Result<std::vector<TaskDefinition>> load_builtin_suite();

}  // namespace vireskill::sim
