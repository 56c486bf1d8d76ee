#pragma once
// MotionPlanner: coarse waypoints -> a collision-free path (OMPL).
//
// Every segment between consecutive waypoints is checked densely against the
// CollisionWorld (see its safety-margin guarantee). Free segments are kept as
// they are; a blocked segment is replaced by a path planned around the
// obstacle with OMPL in position + yaw (or full SE(3) when the two waypoints'
// roll/pitch differ), bounded by the workspace, then simplified with OMPL's
// path simplifier. The result is a geometric path (time_from_start = 0):
// time it with time_parametrise() and check it with SafetyEnvelope.
//
// Determinism: OMPL's process-wide seed (ompl::RNG::setSeed) is never
// touched. Each segment's planner, sampler and simplifier get their own
// generator seeded from `seed` and the segment index, and nearest-neighbour
// search is exact (linear), so the same world, waypoints and seed give the
// same path, for planners RRTConnect, RRT and BiTRRT. RRTstar runs until its
// time budget and is therefore not bit-reproducible.
//
// Threading: plan() is const and re-entrant; the CollisionWorld must not be
// mutated while a plan() call is running.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/collision_world.hpp"

namespace vireskill {

struct MotionPlannerOptions {
  std::string planner = "RRTConnect";  ///< OMPL planner: RRTConnect, RRT, BiTRRT, RRTstar
  double time_budget = 1.0;            ///< s of planning per blocked segment (the CallControl may cut it short)
  std::uint64_t seed = 1;              ///< see "Determinism" above
  bool simplify = true;                ///< run OMPL's PathSimplifier on every planned detour
  double range = 0.0;                  ///< m, planner step (0 = OMPL's default: 20% of the space extent)
  double rotation_weight = 0.1;        ///< m per rad in the planning distance metric
  /// m kept between planned TCP positions and the workspace faces (the
  /// planning space is the workspace shrunk by this; waypoints are not moved).
  double workspace_margin = 0.0;
  /// Home pose for reset_to_default_pose(); nullopt = above the workspace
  /// centre at 75% of its height, pointing down.
  std::optional<Pose> default_pose;
  /// m, reset_to_default_pose() first retreats this far along the gripper's
  /// +z (away from the approach direction), when that is free: far enough
  /// that open fingers clear a bottle's neck or a bowl's rim they just let go
  /// of before any sideways motion (5 cm until session 17: the Panda's hand
  /// then dragged a released bowl off its plate).
  double retreat_distance = 0.12;
  /// When true, a waypoint strictly between the first and the last that is
  /// itself in collision is dropped (a via point of a coarse path, such as
  /// the value-map optimiser's, that grazes an object) and the detour is
  /// planned from the last kept waypoint to the next free one. The first and
  /// last waypoints, and a waypoint where the gripper closes or opens
  /// (crosses half open), are never dropped; one that only changes the
  /// opening width, which the next waypoint keeps, is (the width then
  /// changes at the next kept waypoint). False: every waypoint is kept and
  /// one in collision is no_path.
  bool skip_blocked_via_points = false;
};

/// The JSON form of MotionPlannerOptions: an object with "planner", "time_budget", "seed", "simplify", "range", "rotation_weight", "workspace_margin", "skip_blocked_via_points"; the default pose is not part of it. What is left out keeps its
/// default; parse_error naming the path for bad JSON, an unknown key (the
/// known ones listed), a missing required one or a value out of its range.
VIRESKILL_EXPORT Result<MotionPlannerOptions> motion_planner_options_from_json(std::string_view text);
/// Its JSON form, compact; read back equal.
VIRESKILL_EXPORT std::string to_json(const MotionPlannerOptions& options);

/// Names the planners accepted by MotionPlannerOptions::planner.
[[nodiscard]] VIRESKILL_EXPORT std::vector<std::string> available_motion_planners();

class MotionPlanner {
 public:
  /// `world` is borrowed: it must outlive the planner. invalid_argument for an
  /// unknown planner name or a bad option value.
  [[nodiscard]] VIRESKILL_EXPORT static Result<MotionPlanner> create(const CollisionWorld& world,
                                                                    MotionPlannerOptions options = {});

  VIRESKILL_EXPORT MotionPlanner(MotionPlanner&&) noexcept;
  VIRESKILL_EXPORT MotionPlanner& operator=(MotionPlanner&&) noexcept;
  MotionPlanner(const MotionPlanner&) = delete;
  MotionPlanner& operator=(const MotionPlanner&) = delete;
  VIRESKILL_EXPORT ~MotionPlanner();

  /// A collision-free path through `waypoints` (the first is the current pose).
  /// The input waypoints are all kept, in order (but see
  /// skip_blocked_via_points); inserted detour waypoints
  /// carry the gripper command of the segment's start and the speed scale of
  /// its end. Errors:
  ///  * invalid_argument: empty input, non-finite or non-unit orientation,
  ///    gripper outside [0, 1], speed_scale outside (0, 1] (message names the index);
  ///  * out_of_workspace: a waypoint outside the workspace (names the index);
  ///  * no_path: a waypoint in collision, or no detour within the budget
  ///    (names the waypoint and the blocking object);
  ///  * cancelled / deadline_exceeded: from `control`, checked while planning.
  [[nodiscard]] VIRESKILL_EXPORT Result<Trajectory> plan(const Trajectory& waypoints,
                                                         const CallControl& control = {}) const;

  /// The pose reset_to_default_pose() goes to.
  [[nodiscard]] VIRESKILL_EXPORT Pose default_pose() const;

  /// A path from the end effector's current state to the default pose: a short
  /// retreat away from the approach direction (when free), then the home pose,
  /// keeping the gripper as it is (a held object stays held). Same errors as plan().
  [[nodiscard]] VIRESKILL_EXPORT Result<Trajectory> reset_to_default_pose(const EndEffectorState& current,
                                                                          const CallControl& control = {}) const;

 private:
  struct Impl;
  explicit MotionPlanner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vireskill
