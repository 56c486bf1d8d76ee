#pragma once
// Private to the OfflinePlanner: the instruction grammar (task language ->
// goals) and the plan-line grammar (goals + choices <-> plan lines).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"

namespace vireskill::planning::detail {

/// One thing the instruction asks for.
struct Goal {
  enum class Kind { place, pick_up, open, close, push, press } kind = Kind::place;
  std::string object;   ///< reference phrase: a scene name, or "<name> to the left of the <name>"
  std::string target;   ///< place: where to; push: "front"/"back"/"left"/"right" (of the table)
  bool inside = false;  ///< place: "in" (else "on")
  bool onto_table = false;  ///< place: put down on the table next to `target` ("take X off Y")
};

/// Parses an instruction against the scene's object names. unsupported_instruction
/// names the phrase it could not understand.
Result<std::vector<Goal>> parse_instruction(std::string_view instruction, const std::vector<std::string>& names);

/// Lower-cased, punctuation-trimmed, single-spaced.
std::string normalise(std::string_view text);

/// The kind word of an object name ("black bowl 1" -> "bowl", "red cup" -> "cup").
std::string kind_of(const std::string& name);

}  // namespace vireskill::planning::detail
