#pragma once
// LIBERO's task files as vireskill tasks (issue #20; docs/sim.md, "LIBERO's
// task files").
//
// A BDDL problem (vireskill/sim/bddl.hpp) becomes a task document in
// vireskill's JSON format: the problem class's table, LIBERO's regions
// (mirrored into vireskill's frame, where the robot looks from +x), the
// fixtures and objects built from LIBERO's own object XMLs, the init
// placements and joints, and the goal, decided as LIBERO's object states
// decide it ("semantics": "libero"). The document keeps its origin in
// "libero_source".
//
// Names shown to planners are LIBERO's category names in words ("akita black
// bowl"), numbered when a category appears more than once ("akita black bowl
// 1", "akita black bowl 2"); the BDDL instance names are kept beside them.

#include <filesystem>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/sim/bddl.hpp"
#include "vireskill/sim/export.hpp"
#include "vireskill/sim/task_suite.hpp"

namespace vireskill::sim {

/// Converts one problem. `group` names its suite ("libero_goal"), `stem` the
/// task within it: the id is "<group>/<stem>". parse_error
/// "<source>:<line>:<column>: ..." for an unknown problem class or object
/// category, a region naming a site its object does not have, or a
/// predicate vireskill cannot check; not_found when an object's XML is
/// missing from the assets (the message names the file).
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<TaskDefinition> import_bddl(const BddlProblem& problem, const std::string& group,
                                                                      const std::string& stem);

/// Reads and converts one file. The group is its directory's name.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<TaskDefinition> import_bddl_file(const std::filesystem::path& file);

/// Every *.bddl below `directory` (recursively), sorted by id. io_error when
/// the directory does not exist or holds no BDDL file; the first file's error
/// otherwise.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<std::vector<TaskDefinition>> load_libero_directory(const std::string& directory);

/// The tasks a run draws from: the JSON tasks of `tasks_directory` and the
/// LIBERO tasks of `libero_directory`; with both empty, the built-in suite.
/// already_exists when an id appears in both.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<std::vector<TaskDefinition>> load_task_sources(const std::string& tasks_directory,
                                                                                         const std::string& libero_directory);

/// Where LIBERO's object XMLs and their registry are read from:
/// $VIRESKILL_LIBERO_ASSETS, else the source tree, else the install prefix's
/// share/vireskill/libero_assets. not_found when none exists.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<std::string> libero_assets_directory();

/// A category whose object XML cannot be built, and why (io_error, not_found,
/// parse_error "<file>:<line>: ...").
struct LiberoAssetProblem {
  std::string category;
  Error error;
};
/// Reads every category's object XML once; the ones that cannot be built.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<std::vector<LiberoAssetProblem>> check_libero_assets();

/// The object categories the registry knows, sorted.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<std::vector<std::string>> libero_categories();

}  // namespace vireskill::sim
