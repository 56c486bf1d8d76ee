#pragma once
// Private to the OfflinePlanner: the instruction grammar lives in core
// (vireskill/core/instruction.hpp, shared with perception-grounded
// reflection); these are the planner's short names for it.

#include "vireskill/core/instruction.hpp"

namespace vireskill::planning::detail {

using Goal = InstructionGoal;

inline Result<std::vector<Goal>> parse_instruction(std::string_view instruction, const std::vector<std::string>& names) {
  return vireskill::parse_instruction(instruction, names);
}
inline std::string normalise(std::string_view text) { return normalise_instruction(text); }
inline std::string kind_of(const std::string& name) { return object_kind(name); }

}  // namespace vireskill::planning::detail
