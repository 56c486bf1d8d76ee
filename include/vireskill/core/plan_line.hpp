#pragma once
// The vocabulary of plan lines (VoxPoser's planner output), parsed into a
// small structure. Planners write lines in these forms; reflectors read them
// to state what a chunk of the plan is expected to achieve.
//
//   grasp the blue cup            -> grasp, object "blue cup"
//   pick up the bowl              -> grasp, object "bowl"
//   move to 5cm on top of the tray-> move, target "tray", relation on, offset 5
//   move into the basket          -> move, target "basket", relation in
//   move to the left of the plate -> move, target "plate", relation near
//   open gripper / release        -> release
//   close gripper                 -> close
//   back to default pose          -> reset
//   push the plate forward        -> push, object "plate"
//   pull the drawer handle        -> pull, object "drawer handle"
//   press the button              -> press, object "button"
//   grasp the cup at 40% of its height            -> grasp, object "cup"
//   move up by 15cm                               -> move, offset 15
//   move the cup onto the tray, 3cm above its top -> move, object "cup", target "tray", relation on, offset 3
//   move the can into the basket, 2cm above its rim, 3cm to the left of its center at 60% speed
//                                                 -> move, object "can", target "basket", relation in, offset 2
//   pull the top drawer out by 12cm               -> pull, object "top drawer", offset 12
//   press the right end of the lamp switch to 1cm above its top -> press, object "right end of the lamp switch"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/observation.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct PlanLine {
  enum class Kind { grasp, move, release, close, reset, push, pull, press, other } kind = Kind::other;
  enum class Relation { none, on, in, near } relation = Relation::none;
  std::string object;   ///< what is acted on ("" if none), without articles
  std::string target;   ///< where to, for move lines ("" if none)
  double offset_cm = 0; ///< "5cm on top of" -> 5
};

/// Parses one line (case-insensitive; composer("...") wrappers and trailing
/// punctuation are stripped). Unrecognised lines are Kind::other.
[[nodiscard]] VIRESKILL_EXPORT PlanLine parse_plan_line(std::string_view line);

/// The scene object a phrase names: the longest object name contained in the
/// phrase (word-aligned), or nullopt. "the black bowl next to the plate"
/// with names {"black bowl", "plate"} -> "black bowl".
[[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> resolve_object(std::string_view phrase,
                                                                         const std::vector<std::string>& names);

/// As above, and references such as "the black bowl to the left of the plate"
/// (to the left of / to the right of / in front of / behind / next to) are
/// resolved with the objects' positions in `state` (x grows to the front, y
/// to the right), as the planners' parse_query_obj programs do from detections.
[[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> resolve_object(std::string_view phrase,
                                                                         const SceneState& state);

}  // namespace vireskill
