#pragma once
// Private: nlohmann-json forms of the core types, for modules that embed them
// in larger documents (skill store rows, JSON-lines export, reports).
// Never include from include/vireskill/.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "vireskill/core/json.hpp"

namespace vireskill::json_detail {

using nlohmann::json;

json to_value(const Task& task);
json to_value(const Plan& plan);
json to_value(const Skill& skill);
json to_value(const Diagnosis& diagnosis);
json to_value(const Rollout& rollout);
json to_value(const Error& error);

Result<Task> task_from_value(const json& j);
Result<Plan> plan_from_value(const json& j);
Result<Skill> skill_from_value(const json& j);
Result<Diagnosis> diagnosis_from_value(const json& j);
Result<Rollout> rollout_from_value(const json& j);

/// Parses text into a json value; parse_error with the byte offset on failure.
Result<json> parse(std::string_view text);

}  // namespace vireskill::json_detail
