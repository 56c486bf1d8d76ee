#pragma once
// Hand-written skills in VoxPoser's form — plan lines plus every composer and
// low-level program an LLM would have generated — for tests, examples and
// hosts checking their Environment before any planner is involved.

#include <string>

#include "vireskill/core/plan.hpp"
#include "vireskill/export.hpp"

namespace vireskill::testing {

struct PickAndPlace {
  TaskId task_id;
  std::string description;
  std::string item;            ///< scene name of the object to grasp, e.g. "red block"
  std::string target;          ///< scene name of where it goes, e.g. "basket"
  int height_cm = 5;           ///< release this far above the target's top
  bool reset_at_end = false;   ///< append "back to default pose" after releasing
};

/// Plan: grasp the <item> / back to default pose / move to <h>cm on top of the
/// <target> / open gripper [/ back to default pose], with its full code cache.
[[nodiscard]] VIRESKILL_EXPORT Skill pick_and_place_skill(const PickAndPlace& spec);

/// `<name_with_underscores> = detect('<name>')`, returning it: the
/// parse_query_obj program for a scene object.
[[nodiscard]] VIRESKILL_EXPORT std::string detect_program(const std::string& name);

}  // namespace vireskill::testing
