#pragma once
// PerceptionReflector: the offline, vision-grounded stand-in for the paper's
// VLM. It reads only what a camera and the robot's own sensors give — the
// rollout's frames (RGB, depth, labelled instance masks, the camera's pose;
// see vireskill/reflect/perception.hpp) and the gripper's pose and opening at
// each step's end (StepRecord::end_effector) — never Environment::state(),
// a step's end_state or the goal predicates.
//
// Modes, one per reflecting strategy of the paper's Table I:
//
// * hierarchical (ViReSkill, the default). 1. A rollout that ended on an
//   error gives that error's diagnosis (as every reflector). 2. The plan is
//   split into chunks at each "open gripper". 3. Each chunk's expected effect
//   is checked on the objects perceived at the end of each of its steps: the
//   grasped object is between the closed fingers (the opening says something
//   is held, its box is at the gripper) and stays there until the release;
//   the released object rests on / in / next to the target; a pulled drawer
//   moved out; a press went deep enough (the pads' height from proprioception
//   against the button's perceived top) or the lamp's light changed. The
//   first unmet expectation names its chunk, step, FailureCause and the
//   perceived sizes and positions of the objects involved, with what was
//   expected and observed and what was measured (Diagnosis::expected,
//   observed, measured; an error's diagnosis gets the objects its line names
//   too). 4. When every
//   chunk passed, a plan-level logic check: the instruction's goals
//   (parse_instruction) against the relations perceived in the final frames.
//   `frames` frames sampled uniformly from the whole video are the evidence
//   of that check.
// * step_summaries (REFLECT offline): each step's end scene is perceived and
//   summarised (describe_scene); the first step whose own subgoal failed is
//   named. Unlike hierarchical it does not track what is held across steps.
// * last_frame (Reflexion offline): only the last frame is perceived; the
//   instruction's goals are checked in it and the reflection names what is
//   wrong without localising it (no chunk, no step). The reflector keeps the
//   last `memory_size` reflections per task; the explanation is this
//   reflection and Diagnosis::earlier_reflections the ones before it, newest
//   first.
//
// Perception noise (mask erosion, depth noise, missed detections) is seeded
// from the rollout's seed: the same rollout gives the same diagnosis.
// `unsupported` when the frames carry no depth, masks and camera. Needs no
// model. Thread-safe (the last_frame memory is locked).

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/reflector.hpp"
#include "vireskill/reflect/perception.hpp"
#include "vireskill/reflect/reflection_memory.hpp"

namespace vireskill::reflect {

enum class PerceptionMode { hierarchical, step_summaries, last_frame };

struct PerceptionReflectorOptions {
  PerceptionMode mode = PerceptionMode::hierarchical;
  PerceptionNoise noise;
  int frames = 30;               ///< frames sampled uniformly from the whole video (the paper's 30)
  int evidence_frames = 4;       ///< frames cited from the failing step
  int memory_size = 3;           ///< last_frame: reflections remembered per task
  double on_tolerance = 0.03;    ///< m between a perceived bottom and top for "on" (visible surfaces only)
  double footprint_margin = 0.015;  ///< m added around a target's perceived footprint
  double near_distance = 0.15;   ///< m between centres for "next to"
  double hold_distance = 0.07;   ///< m: a held object's box centre lies this close to the gripper (horizontally)
  double min_held_opening = 0.03;   ///< gripper opening (0..1) above which something is between the closed fingers
  double press_depth = 0.008;    ///< m the pads must reach below a button's perceived top
};

class VIRESKILL_EXPORT PerceptionReflector final : public Reflector {
 public:
  /// invalid_argument for bad noise, a non-positive frame count or memory, or a negative distance.
  [[nodiscard]] static Result<std::unique_ptr<PerceptionReflector>> create(PerceptionReflectorOptions options = {});
  /// "perception", "perception_steps" or "perception_last_frame".
  [[nodiscard]] std::string name() const override;
  /// Frames with depth, instance masks and the camera.
  [[nodiscard]] ReflectorNeeds needs() const override { return {true, true, false}; }
  [[nodiscard]] const PerceptionReflectorOptions& options() const noexcept { return options_; }
  /// last_frame mode: the remembered reflections of a task, oldest first.
  [[nodiscard]] std::vector<std::string> memory(const TaskId& task) const;

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  explicit PerceptionReflector(PerceptionReflectorOptions options) : options_(std::move(options)) {}
  Result<Reflection> reflect_on_last_frame(const Task& task, const Skill& skill, const Rollout& rollout);
  PerceptionReflectorOptions options_;
  ReflectionMemory memory_{options_.memory_size};
};

}  // namespace vireskill::reflect
