#pragma once
// JSON (de)serialisation of the core value types. The schema is documented in
// docs/schema.md; every document carries "schema": "vireskill.<type>/<n>".
// Readers accept their own version and older ones; a newer version is
// version_mismatch, malformed text is parse_error with a path to the field.

#include <string>
#include <string_view>

#include "vireskill/core/error.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

inline constexpr int kJsonSchemaVersion = 1;

VIRESKILL_EXPORT std::string to_json(const Task& task);
VIRESKILL_EXPORT std::string to_json(const Plan& plan);
VIRESKILL_EXPORT std::string to_json(const Skill& skill);
VIRESKILL_EXPORT std::string to_json(const Diagnosis& diagnosis);
/// Frames are summarised (count, size, step indices), never serialised as pixels.
VIRESKILL_EXPORT std::string to_json(const Rollout& rollout);

VIRESKILL_EXPORT Result<Task> task_from_json(std::string_view text);
VIRESKILL_EXPORT Result<Plan> plan_from_json(std::string_view text);
VIRESKILL_EXPORT Result<Skill> skill_from_json(std::string_view text);
VIRESKILL_EXPORT Result<Diagnosis> diagnosis_from_json(std::string_view text);
/// The result has no frames.
VIRESKILL_EXPORT Result<Rollout> rollout_from_json(std::string_view text);

}  // namespace vireskill
