#pragma once
// ArmPlanner: arm-aware motion. Plans in joint space (OMPL) with every link
// of a RobotModel checked against a CollisionWorld (FCL), the gripper and the
// held object at the tool, and the arm's self-collision; Cartesian segments
// (approach, lift, pull along a drawer) follow a straight tool line through
// IK with a continuity check.
//
// Poses are world-frame tool poses in the library's waypoint convention
// (Waypoint::pose: the identity points the fingers down); `mount` places the
// robot's base in the world. The planner borrows the model and the world:
// both must outlive it. Not thread-safe: one planner per thread.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/robot_model.hpp"

namespace vireskill {

struct ArmPlannerOptions {
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();  ///< the base in the world
  double timeout_seconds = 1.0;   ///< per joint-space plan; > 0
  double joint_resolution = 0.02; ///< rad: the largest joint step between collision checks on a motion; > 0
  double gripper_opening = 1.0;   ///< the opening the gripper is checked at, in [0, 1]
  double cartesian_step = 0.005;  ///< m between IK samples on a Cartesian segment; > 0
  double max_joint_jump = 0.2;    ///< rad: a Cartesian segment whose IK jumps more between samples is refused
  std::uint64_t seed = 0;         ///< OMPL's sampling (plans are the same for the same seed)
  /// Where the TCP may go (world frame; the safety envelope's workspace):
  /// configurations that put it outside are not free. Default: anywhere.
  std::optional<Aabb> tool_bounds;
  bool simplify = true;
};

/// A joint path, and the tool poses along it (waypoint convention).
struct ArmPath {
  std::vector<Eigen::VectorXd> joints;
  std::vector<Pose> tool;
};

/// The model's TCP pose (base frame) for a world tool pose in the waypoint
/// convention, and back: the model's TCP frame points out of the hand, the
/// waypoint convention's up it (a half turn about x), and `mount` places the base.
[[nodiscard]] VIRESKILL_EXPORT Pose model_tcp_for_tool(const Pose& tool, const Eigen::Isometry3d& mount);
[[nodiscard]] VIRESKILL_EXPORT Pose tool_for_model_tcp(const Pose& tcp, const Eigen::Isometry3d& mount);
/// Which of the robot's moving links touches an entity of `world` at q
/// ("link3 touches 'shelf'"); nullopt when none does. The base is not
/// checked: it never moves, and it rests on something.
[[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> link_collision(const RobotModel& robot, const CollisionWorld& world,
                                                                       const Eigen::Isometry3d& mount,
                                                                       const Eigen::VectorXd& q);
/// The entity of `world` that the robot's moving links touch at q (its name
/// only, for allow_contact); nullopt when none does.
[[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> link_contact(const RobotModel& robot, const CollisionWorld& world,
                                                                     const Eigen::Isometry3d& mount, const Eigen::VectorXd& q);

class VIRESKILL_EXPORT ArmPlanner {
 public:
  /// invalid_argument for bad options.
  static Result<ArmPlanner> create(const RobotModel& robot, const CollisionWorld& world, ArmPlannerOptions options = {});

  /// "link3 touches 'shelf'", "link5 touches link7", "joint4 is outside its
  /// limits", or nullopt when q is free.
  [[nodiscard]] std::optional<std::string> collision(const Eigen::VectorXd& q) const;
  /// The tool pose (waypoint convention, world frame) at q, and its inverse
  /// (out_of_workspace "unreachable: ..." when IK fails).
  [[nodiscard]] Pose tool_pose(const Eigen::VectorXd& q) const;
  [[nodiscard]] Result<Eigen::VectorXd> configuration_for(const Pose& tool, const Eigen::VectorXd& seed) const;

  /// A collision-free joint path from `start` to `goal`. invalid_argument when
  /// either is not a valid configuration (naming what it touches); no_path
  /// ("no collision-free arm motion ...") when none is found in time;
  /// cancelled when `control` asks.
  Result<ArmPath> plan(const Eigen::VectorXd& start, const Eigen::VectorXd& goal, const CallControl& control = {}) const;
  /// The same to a tool pose: its IK (seeded from `start`, the free solution
  /// nearest it among several) then plan().
  Result<ArmPath> plan_to_pose(const Eigen::VectorXd& start, const Pose& tool, const CallControl& control = {}) const;
  /// The tool along the straight line (linear position, slerped orientation)
  /// from its pose at `start` to `tool`, through IK every cartesian_step:
  /// out_of_workspace when a sample is unreachable, no_path naming the sample
  /// and the link when one collides or the joints jump.
  Result<ArmPath> cartesian(const Eigen::VectorXd& start, const Pose& tool) const;

 private:
  ArmPlanner(const RobotModel& robot, const CollisionWorld& world, ArmPlannerOptions options)
      : robot_(&robot), world_(&world), options_(options) {}
  [[nodiscard]] bool motion_free(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;

  const RobotModel* robot_;
  const CollisionWorld* world_;
  ArmPlannerOptions options_;
};

}  // namespace vireskill
