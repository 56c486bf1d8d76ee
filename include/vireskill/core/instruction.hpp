#pragma once
// The goals a manipulation instruction states, parsed against the scene's
// object names: "put both the alphabet soup and the cream cheese box in the
// basket" -> place(alphabet soup, in basket), place(cream cheese box, in
// basket). The offline planner plans from them; perception-grounded
// reflection checks a finished rollout against them (the plan-level logic
// check). References the names cannot settle ("the black bowl to the left of
// the plate") are kept as phrases, resolved from what is seen
// (resolve_object in plan_line.hpp).

#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// One thing the instruction asks for.
struct InstructionGoal {
  enum class Kind { place, pick_up, open, close, push, press } kind = Kind::place;
  std::string object;   ///< reference phrase: a scene name, or "<name> to the left of the <name>"
  std::string target;   ///< place: where to; push: "front"/"back"/"left"/"right" (of the table), or with `side` the object pushed beside; press: "on"/"off"/""
  bool inside = false;  ///< place: "in" (else "on")
  bool onto_table = false;  ///< place: put down on the table next to `target` ("take X off Y")
  std::string side;         ///< onto_table, push: which side of `target` ("left", "right", "front", "back"), "" = any (push: the table's edge)
  friend bool operator==(const InstructionGoal&, const InstructionGoal&) = default;
};

/// Parses an instruction against the scene's object names. Errors:
/// invalid_argument for an empty instruction; unsupported_instruction naming
/// the phrase it could not understand (an unknown verb, an object that is not
/// in the scene, an ambiguous reference).
[[nodiscard]] VIRESKILL_EXPORT Result<std::vector<InstructionGoal>> parse_instruction(
    std::string_view instruction, const std::vector<std::string>& object_names);

/// Lower-cased, punctuation-trimmed, single-spaced.
[[nodiscard]] VIRESKILL_EXPORT std::string normalise_instruction(std::string_view text);

/// The kind word of an object name ("black bowl 1" -> "bowl", "red cup" -> "cup").
[[nodiscard]] VIRESKILL_EXPORT std::string object_kind(const std::string& name);

}  // namespace vireskill
