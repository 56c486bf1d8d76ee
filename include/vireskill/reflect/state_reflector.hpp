#pragma once
// StateReflector: the paper's hierarchical reflection with the VLM's
// judgement replaced by checks of privileged simulator state (the step
// records' end_state). It needs no model and no network, so the whole
// lifelong loop runs offline.
//
// 1. A rollout that ended on an error gives a Diagnosis of that kind:
//    code_error / cache_miss -> code_error; no_path, envelope_violation,
//    out_of_workspace and other motion errors -> execution_failure with
//    error_code set; the message is the explanation.
// 2. The plan is split into chunks at each release (the same chunking as the
//    video reflector). Each chunk's expected effect is read from its lines —
//    "grasp X" then "move ... of Y" then "open gripper" expects X held after
//    the grasp, still held at the end of each move, and resting on / in / near
//    Y when the chunk ends — and checked at the ends of its steps.
// 3. The first unmet expectation is an execution_failure naming the chunk,
//    the step, the objects and the measured sizes and distances the repair
//    needs to pick new offsets.
// 4. Grasping a second object while holding one is a logic_error.
// 5. If every chunk met its effect but the task failed, a logic_error lists
//    the goal predicates that do not hold at the end.

#include <memory>

#include "vireskill/core/reflector.hpp"

namespace vireskill::reflect {

struct StateReflectorOptions {
  double on_tolerance = 0.02;  ///< metres between X's bottom and Y's top for "on"
  double near_distance = 0.15; ///< metres between centres for "near"
  int evidence_frames = 4;     ///< frames cited from the failing step
};

class VIRESKILL_EXPORT StateReflector final : public Reflector {
 public:
  /// invalid_argument for a negative tolerance or distance, or evidence_frames < 0.
  [[nodiscard]] static Result<std::unique_ptr<StateReflector>> create(StateReflectorOptions options = {});
  [[nodiscard]] std::string name() const override { return "state"; }
  /// Privileged simulator state.
  [[nodiscard]] ReflectorNeeds needs() const override { return {false, false, true}; }

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  explicit StateReflector(StateReflectorOptions options) : options_(options) {}
  StateReflectorOptions options_;
};

}  // namespace vireskill::reflect
