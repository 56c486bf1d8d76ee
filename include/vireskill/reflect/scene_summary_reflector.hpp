#pragma once
// SceneSummaryReflector: the REFLECT baseline. Each executed step's scene,
// as perception sees it at the step's end (object boxes from the frames'
// depth and instance masks, reflect/perception.hpp) plus the gripper's own
// pose and opening and the heuristic "grasped object" they imply (as the
// paper gives REFLECT), becomes a text summary: the objects with their
// sizes and positions, what the gripper holds, and spatial relations
// computed from the boxes (on, in, next to, left of / right of / in front
// of / behind). The simulator's privileged state (end_state: true poses,
// contacts, joints, predicates) is never read.
//
// The LLM verifies the plan's steps (subgoals) in order against those
// summaries and names the first failed one (phase "reflect_steps"):
//   {"first_failed_step": plan step or -1, "explanation": str, "cause": FailureCause name (optional)}
// -> execution_failure at that step. If every step passed, a second call
// (phase "reflect_logic") asks for a plan-level explanation
//   {"explanation": str, "failing_step": plan step or -1}
// -> logic_error with cause goal_unmet.
//
// A rollout that ended on an error gives a Diagnosis of that kind without a
// model call (as StateReflector). A rollout none of whose frames carries
// depth, instance masks and the camera is `unsupported`. Bad replies are asked again once, then
// bad_response. Thread-safe (no mutable state).

#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/reflect/perception.hpp"

namespace vireskill::reflect {

struct SceneRelationOptions {
  double on_tolerance = 0.02;        ///< metres between A's bottom and B's top for "on"
  double near_distance = 0.15;       ///< metres between centres (horizontal) for "next to"
  double direction_distance = 0.30;  ///< pairs closer than this also get left of / in front of / ...
};

/// Spatial relations between the scene's objects, computed from their boxes
/// (x back to front, y left to right, z up), one sentence each, e.g.
/// "the red block is on the plate" (footprints overlap, A's bottom at B's
/// top), "the cup is in the basket" (A's centre over B, A's bottom inside
/// B's height, A no wider than B), "the red
/// block is next to the blue block", "the red block is left of the blue
/// block". Each unordered pair gives at most one of on / in / next to and at
/// most one direction; objects are taken in the scene's order.
[[nodiscard]] VIRESKILL_EXPORT std::vector<std::string> spatial_relations(const SceneState& state,
                                                                          const SceneRelationOptions& options = {});

/// The text summary of one scene: objects (size, centre), what is held,
/// fixture joints, and spatial_relations. Never the goal predicates.
[[nodiscard]] VIRESKILL_EXPORT std::string describe_scene(const SceneState& state,
                                                          const SceneRelationOptions& options = {});

struct SceneSummaryReflectorOptions {
  SceneRelationOptions relations;
  PerceptionNoise noise;    ///< of the perception the summaries are built from
  int evidence_frames = 4;  ///< frames of the failing step cited as evidence
  std::string llm_model;    ///< ChatRequest::model ("" = the model's configured one)
  int max_tokens = 512;
};

class VIRESKILL_EXPORT SceneSummaryReflector final : public Reflector {
 public:
  /// invalid_argument for a null `llm` or a non-positive option.
  [[nodiscard]] static Result<std::unique_ptr<SceneSummaryReflector>> create(
      std::shared_ptr<LanguageModel> llm, SceneSummaryReflectorOptions options = {});
  [[nodiscard]] std::string name() const override { return "scene_summary"; }
  /// Frames with depth, instance masks and the camera (the summaries are perceived).
  [[nodiscard]] ReflectorNeeds needs() const override { return {true, true, false}; }

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  SceneSummaryReflector(std::shared_ptr<LanguageModel> llm, SceneSummaryReflectorOptions options);
  std::shared_ptr<LanguageModel> llm_;
  SceneSummaryReflectorOptions options_;
};

}  // namespace vireskill::reflect
