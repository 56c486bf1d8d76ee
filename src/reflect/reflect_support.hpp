#pragma once
// Private helpers shared by the reflectors: text formatting of objects, the
// diagnosis of a rollout that ended on an error, model calls with one
// corrective retry, and JSON field access on model replies.
// Never include from include/vireskill/.

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/reflect/chunking.hpp"

namespace vireskill::reflect::detail {

using nlohmann::json;
using Usage = std::map<std::string, ModelUsage>;

// ---- formatting

std::string cm(double metres);                        ///< "4.0 cm"
std::string point(const Eigen::Vector3d& p);          ///< "(0.100, 0.200, 0.020) m"
/// "red block (size 4.0 cm x 4.0 cm x 4.0 cm, centre (...) m)"
std::string describe(const SceneState::Object& o);
/// "step 2 ('move to the plate')" (1-based, as StateReflector's texts).
std::string quoted_step(const Skill& skill, int step);
/// "[0] grasp the red block\n[1] ..." : every plan line with its 0-based index.
std::string plan_listing(const Plan& plan);

// ---- rollouts

/// The cause a motion / environment error stands for.
FailureCause cause_of(ErrorCode code);
/// When a step of the rollout failed with an error: the Diagnosis of that
/// error (code_error / cache_miss -> code_error, others -> execution_failure
/// with error_code), citing up to `evidence_count` of the step's frames.
std::optional<Diagnosis> terminal_error_diagnosis(const Skill& skill, const Rollout& rollout,
                                                  const std::vector<Chunk>& chunks, int evidence_count);
/// The step record of plan step `step`, or null.
const StepRecord* record_of(const Rollout& rollout, int step);
/// [begin, end) clamped to the frames the rollout actually holds.
std::pair<int, int> clamp_frames(const Rollout& rollout, int begin, int end);

// ---- model calls

/// Adds one call's tokens and latency to usage[phase].
void add_usage(Usage& usage, const std::string& phase, const Completion& c);

/// Returns a description of what is wrong with a reply, or nullopt when it is usable.
using ReplyCheck = std::function<std::optional<std::string>(const std::string& reply)>;

/// Sends `request`; a reply `check` rejects is asked again once (the reply
/// and what was wrong are appended to the conversation); a second bad reply
/// is bad_response. Model errors are returned unchanged. Every call is added
/// to usage[request.phase].
Result<std::string> ask(LanguageModel& model, ChatRequest request, const ReplyCheck& check, Usage& usage);

/// Parses a reply as one JSON object. Tolerates ```json fences and text
/// around the outermost {...}.
Result<json> parse_reply_object(std::string_view text);

/// Checks a parsed JSON reply: returns what is wrong, or nullopt.
using JsonCheck = std::function<std::optional<std::string>(const json& reply)>;

/// ask() for a JSON object reply that passes `check`.
Result<json> ask_json(LanguageModel& model, ChatRequest request, const JsonCheck& check, Usage& usage);

// ---- JSON fields (replies already passed their check)

/// "missing string field 'x'" etc.: the problem with a required string field, or nullopt.
std::optional<std::string> require_string(const json& j, const char* key);
/// The problem with an integer field in [lo, hi] (required, or optional when
/// `optional`: absent and null are then fine), or nullopt.
std::optional<std::string> require_int(const json& j, const char* key, int lo, int hi, bool optional = false);
/// The problem with a FailureCause-name field (optional when `optional`), or nullopt.
std::optional<std::string> require_cause(const json& j, const char* key, bool optional = false);
/// The integer value of an optional field, or `fallback` when absent / null.
int int_or(const json& j, const char* key, int fallback);

/// The plan-level logic check shared by the reflectors: asks `request`
/// (a logic_check JSON schema), validates {explanation, failing_step?} and
/// fills `d` as a goal_unmet logic_error (chunk from the failing step).
Result<void> ask_logic_check(LanguageModel& model, ChatRequest request, const Plan& plan,
                             const std::vector<Chunk>& chunks, Diagnosis& d, Usage& usage);
/// The FailureCause of an optional field, or `fallback`.
FailureCause cause_or(const json& j, const char* key, FailureCause fallback);

}  // namespace vireskill::reflect::detail
