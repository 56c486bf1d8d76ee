#pragma once
// Private: what the task loaders share (task_suite.cpp for JSON, libero_import.cpp for BDDL).

#include <filesystem>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/sim/task_suite.hpp"

namespace vireskill::sim::detail {

/// Every regular file below `directory` (recursively) whose extension is `extension` (".json").
/// io_error naming `what` when the directory cannot be listed.
Result<std::vector<std::filesystem::path>> files_below(const std::string& directory, const std::string& extension,
                                                       const std::string& what);

/// The tasks sorted by id; already_exists naming `where` when an id appears twice.
Result<std::vector<TaskDefinition>> sorted_by_id(std::vector<TaskDefinition> tasks, const std::string& where);

}  // namespace vireskill::sim::detail
