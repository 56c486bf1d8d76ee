#pragma once
// The record of one execution of a skill (the paper's verify(c, T)) and its diagnosis.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/core/usage.hpp"

namespace vireskill {

/// The gripper action a plan step ended with; chunks of a plan end at `open`.
enum class GripperAction { none, open, close };

struct StepRecord {
  int step_index = 0;
  std::string instruction;
  int frame_begin = 0;   ///< index of the first frame of this step
  int frame_end = 0;     ///< one past the last frame of this step
  GripperAction gripper_action = GripperAction::none;
  std::optional<Error> error;  ///< set when the step failed (code_error, no_path, envelope_violation, ...)
  double seconds = 0.0;
  /// Environment::state() when the step ended, if the environment has
  /// privileged state (simulators); the state-based reflector reads it.
  std::optional<SceneState> end_state;
  /// The robot's own sensors when the step ended (Environment::end_effector():
  /// the gripper's pose and opening), which every environment has.
  std::optional<EndEffectorState> end_effector;
  /// end_state and end_effector are compared by presence only: poses have no exact equality.
  friend bool operator==(const StepRecord& a, const StepRecord& b) {
    return a.step_index == b.step_index && a.instruction == b.instruction && a.frame_begin == b.frame_begin &&
           a.frame_end == b.frame_end && a.gripper_action == b.gripper_action && a.error == b.error &&
           a.seconds == b.seconds && a.end_state.has_value() == b.end_state.has_value() &&
           a.end_effector.has_value() == b.end_effector.has_value();
  }
};

struct Rollout {
  bool success = false;
  std::uint64_t seed = 0;
  Trajectory trajectory;                     ///< everything sent to Environment::follow, in order
  std::vector<StepRecord> steps;
  std::vector<Frame> frames;                 ///< not serialised to JSON (pixels)
  std::vector<Error> errors;                 ///< every error met, in order
  std::map<std::string, ModelUsage> model_usage;  ///< by phase; a pure replay has none
  std::map<std::string, double> timings;     ///< seconds by phase ("execute", "optimise", "motion", ...)
  std::map<LmpKey, std::string> generated_code;   ///< programs generated during this rollout

  [[nodiscard]] int model_calls() const {
    int n = 0;
    for (const auto& [phase, u] : model_usage) n += u.calls;
    return n;
  }
  /// The error that ended the rollout early, if any.
  [[nodiscard]] const Error* terminal_error() const {
    for (const auto& s : steps)
      if (s.error) return &*s.error;
    return nullptr;
  }
};

enum class DiagnosisKind { execution_failure, logic_error, code_error };

/// What physically went wrong in the failing chunk, when the reflector can
/// tell. Repair (offline rules or an LLM prompt) uses it to pick which choice
/// of the plan to change; `unknown` is always allowed.
enum class FailureCause {
  unknown,
  grasp_missed,       ///< the gripper closed but holds nothing (or the wrong thing)
  slipped,            ///< the held object fell out during a move
  placed_off_target,  ///< released, but not on/in/next to the target
  not_released,       ///< the gripper never opened / still holds the object
  collision,          ///< the motion hit something or knocked an object over
  unreachable,        ///< no path, out of the workspace, or the safety envelope refused
  articulation,       ///< a drawer / button / switch did not reach its state
  goal_unmet,         ///< every chunk did its part but the task's goal is not met
  code,               ///< generated code failed (code_error / cache_miss)
};

VIRESKILL_EXPORT std::string_view to_string(GripperAction a) noexcept;
VIRESKILL_EXPORT std::string_view to_string(DiagnosisKind k) noexcept;
VIRESKILL_EXPORT std::string_view to_string(FailureCause c) noexcept;
VIRESKILL_EXPORT std::optional<FailureCause> failure_cause_from_string(std::string_view name) noexcept;

/// What the reflector saw of an object involved in a failure (the objects the
/// failing step names and their neighbours): the size and place a repair
/// picks new numbers from.
struct ObjectProperty {
  std::string name;
  Aabb box;
  friend bool operator==(const ObjectProperty& a, const ObjectProperty& b) {
    return a.name == b.name && a.box.min == b.box.min && a.box.max == b.box.max;
  }
};

/// Where and why a rollout failed.
struct Diagnosis {
  DiagnosisKind kind = DiagnosisKind::execution_failure;
  int chunk_index = -1;   ///< the failing chunk (plan split at "open gripper"), -1 if none
  int step_index = -1;    ///< the failing step within the plan, -1 if none
  std::string explanation;
  std::vector<int> evidence_frames;  ///< indices into Rollout::frames
  std::optional<ErrorCode> error_code;  ///< for code_error / no_path / envelope failures
  FailureCause cause = FailureCause::unknown;
  /// Properties of the objects involved, as the reflector perceived them
  /// (may be empty); repair prompts and the offline repair read them.
  std::vector<ObjectProperty> objects;
  /// The message of the error that ended the rollout, as the executor
  /// reported it ("" when it ended without one).
  std::string error_message;
  /// The structured content of the explanation: what the failing step (or,
  /// for a logic error, the task) should have achieved, and what was seen
  /// instead. "" when the reflector cannot say.
  std::string expected;
  std::string observed;
  /// Quantities the reflector measured, in metres, by name (docs/reflect.md
  /// lists them: "grasp_height", "grasp_offset", "object_height",
  /// "place_offset_x", "place_offset_y", "pull_moved", "pull_asked",
  /// "press_depth", "press_needed"). A repair may use any it finds.
  std::map<std::string, double> measured;
  /// The reflector's memory of earlier reflections on this task, newest
  /// first (Reflexion's bounded memory); empty for memoryless reflectors.
  std::vector<std::string> earlier_reflections;
  friend bool operator==(const Diagnosis&, const Diagnosis&) = default;
};

}  // namespace vireskill
