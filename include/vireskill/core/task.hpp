#pragma once
// A manipulation task: what the robot is asked to do.

#include <map>
#include <string>

namespace vireskill {

using TaskId = std::string;

struct Task {
  TaskId id;                 ///< stable identifier, e.g. "libero_object/alphabet_soup_in_basket"
  std::string description;   ///< the language instruction, the paper's D
  std::string suite;         ///< e.g. "builtin"
  std::string group;         ///< e.g. "object", "spatial", "goal", "long", "rlbench"
  std::map<std::string, std::string> metadata;

  friend bool operator==(const Task&, const Task&) = default;
};

}  // namespace vireskill
