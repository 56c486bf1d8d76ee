#pragma once
// Private to the OfflinePlanner: the LMP program text for each plan-line form
// (composer) and each low-level query form. These are the programs an LLM
// following VoxPoser's prompts would write, in the subset our interpreter runs.

#include <optional>
#include <string>
#include <string_view>

#include "vireskill/core/error.hpp"
#include "vireskill/core/plan.hpp"

namespace vireskill::planning::detail {

/// The carrying line: 1 object, 2 into|onto, 3 target, 4 release cm, 5 offset
/// cm, 6 direction, 7 "its center" or "the <object>", 8 speed %.
inline constexpr const char* kCarry =
    "move the (.+?) (into|onto) the (.+?), (\\d+)cm above its (?:rim|top)"
    "(?:, (\\d+)cm to the (left|right|front|back) of (its center|the .+?))?(?: at (\\d+)% speed)?";

/// The other plan-line forms (see docs/planning.md); group 1 is the object.
inline constexpr const char* kApproach = "move to (\\d+)cm on top of the (.+)";
inline constexpr const char* kGrasp = "grasp the (.+) at (\\d+)% of its height(?: by its (left|right) rim)?";
inline constexpr const char* kUp = "move up by (\\d+)cm(?: at (\\d+)% speed)?";
/// "move to 10cm from the handle of the top drawer": in front of its bar to pinch it, or above to hook into it.
inline constexpr const char* kHandleApproach = "move to (\\d+)cm from the handle of the (.+)";
/// "release the handle of the top drawer": a pinch opens, a hook stays closed.
inline constexpr const char* kReleaseHandle = "release the handle of the (.+)";
/// "move back by 10cm": against the way the fingers point.
inline constexpr const char* kBack = "move back by (\\d+)cm(?: at (\\d+)% speed)?";
inline constexpr const char* kPull = "pull the (.+) out by (\\d+)cm(?: at (\\d+)% speed)?";
inline constexpr const char* kPushClosed =
    "push the (.+) until its handle is (\\d+)cm in front of the other handles(?: at (\\d+)% speed)?";
inline constexpr const char* kPress = "press the (.+) to (\\d+)cm above its top(?: at (\\d+)% speed)?";
inline constexpr const char* kSlide = "push the (.+) to (\\d+)cm from the (front|back|left|right) edge of the table";
/// "push the plate to 2cm in front of the stove": pushed until it stands that far beside the other object.
inline constexpr const char* kSlideBeside = "push the (.+) to (\\d+)cm (in front of|behind|to the left of|to the right of) the (.+)";
/// "front" -> "in front of", "back" -> "behind", "left" -> "to the left of", "right" -> "to the right of".
inline std::string relation_phrase(const std::string& side) {
  return side == "front" ? "in front of" : side == "back" ? "behind" : "to the " + side + " of";
}
/// "turn the stove knob counterclockwise by 90 degrees": grasp its top, turn the wrist, let go.
inline constexpr const char* kTurn = "turn the (.+) (counterclockwise|clockwise) by (\\d+) degrees";

/// The composer program for one plan line, or unsupported_instruction.
Result<std::string> composer_program(std::string_view line);

/// The program for one low-level query (parse_query_obj, affordance, ...), or
/// unsupported_instruction naming the query.
Result<std::string> low_level_program(LmpKind kind, std::string_view query);

}  // namespace vireskill::planning::detail
