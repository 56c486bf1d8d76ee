#pragma once
// Plans (the paper's d_1..d_n) and skills (a plan plus all its generated code).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// One high-level plan line, e.g. `grasp the blue cup` or `open gripper`.
struct Step {
  std::string instruction;
  friend bool operator==(const Step&, const Step&) = default;
};

struct Plan {
  std::vector<Step> steps;
  friend bool operator==(const Plan&, const Plan&) = default;
};

/// The kinds of Language Model Program in VoxPoser's hierarchy.
enum class LmpKind {
  planner,
  composer,
  parse_query_obj,
  affordance,
  avoidance,
  rotation,
  velocity,
  gripper,
};

VIRESKILL_EXPORT std::string_view to_string(LmpKind kind) noexcept;
VIRESKILL_EXPORT std::optional<LmpKind> lmp_kind_from_string(std::string_view name) noexcept;

/// Key of a generated program in a skill's code cache.
struct LmpKey {
  LmpKind kind = LmpKind::composer;
  std::string query;
  friend auto operator<=>(const LmpKey&, const LmpKey&) = default;
};

/// Where a skill came from.
struct Provenance {
  std::string planner;          ///< e.g. "offline", "llm:gpt-4.1-mini"
  std::string strategy;         ///< e.g. "vireskill", "retry"
  std::string prompt_version;   ///< template version of the prompts that made it ("" if none)
  int round = 0;                ///< training round that produced it (1-based; 0 = unknown)
  int iteration = 0;            ///< training iteration that produced it (1-based; 0 = unknown)
  std::uint64_t seed = 0;
  friend bool operator==(const Provenance&, const Provenance&) = default;
};

/// A plan and every program generated for it: replaying a skill runs the
/// cached code against fresh observations and never calls a model.
struct Skill {
  TaskId task_id;
  std::string task_description;
  Plan plan;
  std::map<LmpKey, std::string> code;  ///< (kind, query) -> program text
  Provenance provenance;

  /// A hash of plan + code (not provenance): equal content, equal hash.
  [[nodiscard]] VIRESKILL_EXPORT std::string content_hash() const;
  [[nodiscard]] const std::string* find_code(LmpKind kind, std::string_view query) const {
    auto it = code.find(LmpKey{kind, std::string(query)});
    return it == code.end() ? nullptr : &it->second;
  }
  friend bool operator==(const Skill&, const Skill&) = default;
};

}  // namespace vireskill
