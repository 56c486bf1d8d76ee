// The reflectors' prompt templates and schemas (see reflector_prompts.hpp).

#include "reflect/reflector_prompts.hpp"

#include <nlohmann/json.hpp>

#include "vireskill/core/rollout.hpp"
#include "vireskill/reflect/prompting.hpp"

namespace vireskill::reflect {

std::string_view reflector_prompt_version() noexcept { return prompts::kVersion; }

namespace prompts {

using nlohmann::json;

const std::string_view kVersion = "reflect-prompts/1";

const std::string_view kSummariseSystem =
    "You read one chunk of a robot manipulation plan: its plan lines and the Python code that carries each line "
    "out. A chunk is one grasp-move-release unit and ends when the gripper opens.\n"
    "Reply with ONE plain English sentence that says what the chunk physically does (which object, where to, "
    "how it is released). No code, no lists, no preamble.";

const std::string_view kVideoSystem =
    "You are checking a failed robot manipulation rollout against its plan. The plan was split into chunks, each "
    "ending when the gripper opens; every chunk has a one-sentence summary of what it should achieve. You are "
    "shown frames of the execution video, uniformly sampled and in time order, each labelled with the video frame "
    "number and the chunk that was executing.\n"
    "Find the FIRST chunk whose intended effect is not visible in the video (the object was not grasped, was "
    "dropped, was not placed where the summary says, something was knocked over, ...). If every chunk did what "
    "its summary says, answer -1.";

const std::string_view kVideoQuestion =
    "Answer with a JSON object only: {\"first_failing_chunk\": <chunk number, or -1 if every chunk succeeded>, "
    "\"reason\": \"<what you saw, in one or two sentences>\"}.";

const std::string_view kChunkSystem =
    "You are explaining why one chunk of a robot manipulation plan failed. You get the chunk's plan lines with "
    "the code that ran for each, frames of that chunk's video in time order, and, when available, the sizes and "
    "positions of the objects involved (metres; x from back to front, y from left to right, z up).\n"
    "Explain concretely what went wrong, grounded in what the frames show and in the objects' sizes and "
    "positions, so that a repaired plan can choose new offsets or a different order (e.g. 'the gripper closed "
    "3 cm above the block, whose top is at z = 0.04 m').";

const std::string_view kChunkQuestion =
    "Answer with a JSON object only: {\"explanation\": \"<the grounded explanation>\", \"cause\": \"<one of the "
    "cause names listed in the schema>\", \"failing_step\": <the [index] of the failing line within this chunk, "
    "or null if you cannot tell>}.";

const std::string_view kLogicSystem =
    "A robot executed a plan; every part of it did what its lines say, yet the task is not done. Check the plan's "
    "logic against the task: missing or misordered steps, the wrong object or target, grasping a second object "
    "without opening the gripper first, a release that is never commanded, and the like.";

const std::string_view kLogicQuestion =
    "Answer with a JSON object only: {\"explanation\": \"<what is wrong with the plan and how to fix it>\", "
    "\"failing_step\": <the [index] of the first wrong or missing plan step, or -1 if it is not one step>}.";

const std::string_view kLastFrameSystem =
    "You are a robot that failed a manipulation task. You get the task, the plan you followed and the last camera "
    "frame of the attempt, and possibly your reflections on earlier failed attempts at the same task.\n"
    "Reason about what went wrong and write a short reflection: what failed, why, and what the next plan must do "
    "differently. Do not repeat a fix that your earlier reflections already tried without success.";

const std::string_view kLastFrameQuestion =
    "Answer with a JSON object only: {\"reflection\": \"<your reflection>\", \"kind\": \"execution_failure\" if "
    "a step was carried out badly or \"logic_error\" if the plan itself is wrong, \"failing_step\": <[index] of "
    "the failing plan step, or -1 if unknown>, \"cause\": \"<one of the cause names in the schema>\"}.";

const std::string_view kStepsSystem =
    "You verify a robot's plan step by step. Each plan step is a subgoal; after each executed step you get a text "
    "summary of the scene (objects with sizes and positions in metres, x from back to front, y from left to "
    "right, z up; what the gripper holds; spatial relations). Check the subgoals in order: did the scene after "
    "each step show that its subgoal was achieved? Name the FIRST step whose subgoal failed and explain why, "
    "citing the scene summaries. If every step achieved its subgoal, answer -1.";

const std::string_view kStepsQuestion =
    "Answer with a JSON object only: {\"first_failed_step\": <[index] of the first failed plan step, or -1 if "
    "every step succeeded>, \"explanation\": \"<why it failed, grounded in the scene summaries>\", \"cause\": "
    "\"<one of the cause names in the schema>\"}.";

const std::string_view kRetry = "Your previous answer could not be used: ";

namespace {

json cause_enum() {
  json names = json::array();
  for (int i = 0; i < 64; ++i) {
    const auto c = static_cast<FailureCause>(i);
    const std::string_view n = to_string(c);
    if (i > 0 && n == "unknown") break;  // past the last enumerator
    names.push_back(std::string(n));
  }
  return {{"type", "string"}, {"enum", names}};
}

std::string object_schema(json properties, json required) {
  return json{{"type", "object"},
              {"properties", std::move(properties)},
              {"required", std::move(required)},
              {"additionalProperties", false}}
      .dump();
}

const json kNullableInt = {{"type", json::array({"integer", "null"})}};
const json kString = {{"type", "string"}};

}  // namespace

std::string video_schema() {
  return object_schema({{"first_failing_chunk", {{"type", "integer"}, {"minimum", -1}}}, {"reason", kString}},
                       {"first_failing_chunk", "reason"});
}

std::string chunk_schema() {
  return object_schema({{"explanation", kString}, {"cause", cause_enum()}, {"failing_step", kNullableInt}},
                       {"explanation", "cause"});
}

std::string logic_schema() {
  return object_schema({{"explanation", kString}, {"failing_step", kNullableInt}}, {"explanation"});
}

std::string last_frame_schema() {
  return object_schema({{"reflection", kString},
                        {"kind", {{"type", "string"}, {"enum", {"execution_failure", "logic_error"}}}},
                        {"failing_step", kNullableInt},
                        {"cause", cause_enum()}},
                       {"reflection", "kind"});
}

std::string steps_schema() {
  return object_schema({{"first_failed_step", {{"type", "integer"}, {"minimum", -1}}},
                        {"explanation", kString},
                        {"cause", cause_enum()}},
                       {"first_failed_step", "explanation"});
}

}  // namespace prompts
}  // namespace vireskill::reflect
