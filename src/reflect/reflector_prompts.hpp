#pragma once
// Private: the prompt templates and JSON schemas of the model-based
// reflectors, in one place, with one version string
// (reflector_prompt_version()). Change a template -> bump kVersion.
//
// Templates are plain text; the reflectors append the per-rollout parts
// (task, plan, summaries, code, object properties, frame list) after them.

#include <string>
#include <string_view>

namespace vireskill::reflect::prompts {

extern const std::string_view kVersion;

// --- VideoReflector -----------------------------------------------------------
extern const std::string_view kSummariseSystem;   ///< phase "summarise" (LLM)
extern const std::string_view kVideoSystem;       ///< phase "reflect_video" (VLM)
extern const std::string_view kVideoQuestion;
extern const std::string_view kChunkSystem;       ///< phase "reflect_chunk" (VLM)
extern const std::string_view kChunkQuestion;
extern const std::string_view kLogicSystem;       ///< phase "reflect_logic" (LLM), also SceneSummaryReflector
extern const std::string_view kLogicQuestion;

// --- LastFrameReflector (Reflexion) -------------------------------------------
extern const std::string_view kLastFrameSystem;   ///< phase "reflect" (VLM)
extern const std::string_view kLastFrameQuestion;

// --- SceneSummaryReflector (REFLECT) ------------------------------------------
extern const std::string_view kStepsSystem;       ///< phase "reflect_steps" (LLM)
extern const std::string_view kStepsQuestion;

/// Sent after an unusable reply, followed by what was wrong with it.
extern const std::string_view kRetry;

// --- JSON schemas (ResponseSchema::schema_json) -------------------------------
std::string video_schema();
std::string chunk_schema();       ///< cause: enum of every FailureCause name
std::string logic_schema();
std::string last_frame_schema();
std::string steps_schema();

}  // namespace vireskill::reflect::prompts
