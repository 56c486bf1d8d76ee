#pragma once
// VoxelExecutor: runs a Skill on an Environment the VoxPoser way.
//
// For each plan step the composer program runs in the sandboxed interpreter
// with the VoxPoser API (voxposer_api.hpp). Each `execute(...)` call:
//   1. evaluates the lazy maps and the movable against the latest observations;
//   2. pre-processes the avoidance map with Environment::scene_points();
//   3. plans a voxel path with the ValueMapOptimiser (mode configurable,
//      default voxposer);
//   4. turns it into waypoints (rotation / velocity / gripper maps sampled
//      along it), or, for an object movable, into a pushing motion;
//   5. refines it with the MotionPlanner against a CollisionWorld of the
//      current scene, times it, and passes it through the SafetyEnvelope:
//      nothing reaches Environment::follow without passing the envelope;
//   6. calls Environment::follow(trajectory, step index).
// A step's record gets its frame range, gripper action (close / open: the
// reflectors chunk the plan at "open gripper"), timings, end_state and any
// error. A code_error, cache_miss, no_path or envelope_violation ends the
// rollout as a failure (success = false, the error in the step record and in
// Rollout::errors); it never throws through the host. Only a failed reset,
// a cancellation or a passed deadline is returned as an Error.
//
// Pushing model (object movable, VoxPoser's object-centric mode): the
// optimiser plans the object's centre in the xy plane (dz = 0, every 5th
// point kept). The gripper closes above the object, descends behind it (on
// the side opposite the first push direction, push_offset beyond the box
// face), and follows the object path offset back by the box's support
// distance along the current push direction plus push_offset, so its
// fingertips stay in contact with the trailing face; it then rises again.
// Contact with the pushed object is allowed in the collision checks.
//
// Threading: one VoxelExecutor may run rollouts on several threads at once
// (one Environment per thread); each run has its own state.

#include <memory>
#include <optional>
#include <string>

#include "vireskill/core/executor.hpp"
#include "vireskill/export.hpp"
#include "vireskill/lmp/interpreter.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"
#include "vireskill/voxel/waypoints.hpp"

namespace vireskill::lmp {

struct VoxelExecutorConfig {
  VoxPoserApiConfig api{};                  ///< map size (100), table height, program budgets
  OptimiserConfig optimiser{};              ///< mode voxposer by default
  AvoidanceOptions avoidance{};             ///< VoxPoser's clearances
  WaypointOptions waypoints{};              ///< default_rotation / default_gripper are replaced by the current EE state
  /// seed is replaced by ExecOptions::seed. The optimiser's path is a coarse
  /// guide: its via points that graze an object are passed by, not refused.
  MotionPlannerOptions motion{.skip_blocked_via_points = true};
  CollisionWorldOptions collision{};        ///< workspace comes from the Environment, table_height from api.table_height
  TimeParametrisationOptions timing{};      ///< its limits are also the envelope's limits
  /// Envelope settings besides the workspace (from the Environment), the
  /// table height (api.table_height) and the limits (timing.limits).
  double envelope_workspace_margin = 0.0;
  double envelope_table_clearance = 0.0;
  double envelope_max_step_distance = 0.05;
  double envelope_max_step_rotation = 0.3;
  /// Objects whose box, grown by this (m), holds the motion's final position
  /// are the grasp / contact target: contact with them is allowed.
  double target_contact_margin = 0.02;
  double push_offset = 0.03;                ///< m between the fingertips and the pushed face before contact
  double push_approach_height = 0.05;       ///< m above the object's top for the approach and the retreat
  /// The host's arm (issue 35). With it, every trajectory is also checked
  /// against the arm before it is followed — the reach of each waypoint within
  /// the joint limits, joint speeds, self-collision and every link against the
  /// scene — from the configuration Environment::arm_reading() reports at the
  /// motion's start; a world that reports no arm, or one with another number
  /// of joints, is refused at the rollout's start. nullptr: the gripper alone.
  std::shared_ptr<const RobotModel> arm;
  /// With an arm: a waypoint after the first that the arm cannot reach is
  /// lowered, in 2 cm steps by at most this much (m), to the first height it
  /// reaches, never below the lower of the motion's start and end plus 2 cm
  /// (lifts and carries at the table's far side ask for heights only a
  /// floating gripper reaches; a grasp point is never moved). 0: refused as
  /// unreachable instead.
  double lower_out_of_reach = 0.25;
  /// A gripper motion going down at least 2 cm whose end is within this
  /// (m, horizontally) of its start, and whose optimised path strays more
  /// than this from the straight line, follows the straight line down when
  /// the collision world finds it free (the avoidance map bends the path
  /// away from what the jaws go down beside, a mug's wall, and a finger
  /// swinging back in lands on its rim). 0: the optimiser's path, as VoxPoser.
  double straight_descent_radius = 0.02;
  /// A gripper motion whose optimiser (VoxPoser's greedy walk) stopped more
  /// than 3 voxels short of every target voxel, in a well of the avoidance map's Gaussian between
  /// obstacles (an open drawer and a bottle beside a bowl), is searched again
  /// over the same maps by the improved mode's A*, which finds a path when
  /// one exists, and follows that. false (the default): the walk's path with
  /// the nearest target appended, as VoxPoser. Off by default: on LIBERO's
  /// first plans it trades as many tasks as it gains (docs/executor.md).
  bool search_when_stalled = false;
};

class VIRESKILL_EXPORT VoxelExecutor final : public Executor {
 public:
  /// invalid_argument for an invalid optimiser or interpreter configuration.
  [[nodiscard]] static Result<std::unique_ptr<VoxelExecutor>> create(VoxelExecutorConfig config = {});
  ~VoxelExecutor() override;
  [[nodiscard]] std::string name() const override { return "voxel"; }
  [[nodiscard]] const VoxelExecutorConfig& config() const noexcept { return config_; }
  /// Compiled programs, shared by every run (keyed by source text).
  [[nodiscard]] ProgramCache& program_cache() noexcept { return *cache_; }

 protected:
  Result<Rollout> do_run(const Skill& skill, const Task& task, Environment& env, const ExecOptions& options) override;

 private:
  explicit VoxelExecutor(VoxelExecutorConfig config);
  VoxelExecutorConfig config_;
  std::unique_ptr<ProgramCache> cache_;
  // Optimisers idle between runs: their field buffers (tens of MB at map
  // size 100) stay mapped instead of being faulted in again every rollout.
  struct OptimiserPool;
  std::unique_ptr<OptimiserPool> optimisers_;
};

}  // namespace vireskill::lmp
