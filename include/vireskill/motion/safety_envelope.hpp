#pragma once
// SafetyEnvelope: the last gate before Environment::follow.
//
// validate() rejects a trajectory at the first waypoint that breaks a rule,
// with an envelope_violation naming the waypoint index and the rule. Rules,
// checked for waypoint k in this order:
//   non_finite      any NaN / inf in pose, gripper, speed_scale or time
//   time            time_from_start negative, or not strictly increasing
//                   (an untimed trajectory fails here: run time_parametrise)
//   orientation     quaternion norm differs from 1 by more than 1e-3
//   gripper         gripper command outside [0, 1]
//   speed_scale     outside (0, 1]
//   workspace       TCP outside the workspace shrunk by workspace_margin
//   table           TCP below table_height + table_clearance
//   jump            more than max_step_distance / max_step_rotation from waypoint k-1
//   linear_speed, angular_speed   average speed of the segment k-1 -> k over the limit
//   collision       the motion k-1 -> k touches a scene entity that is not
//                   allowed (CollisionWorld, SegmentCheck::verify; only if a
//                   world is given; blamed on k-1 if k-1 itself touches)
//   reach, self_collision, arm_collision, joint_speed   with an arm
//                   (SafetyEnvelopeConfig::arm): the IK of waypoint k, seeded
//                   from waypoint k-1's (the first from the arm's start), must
//                   exist within the joint limits; its links must not touch
//                   each other, nor (with a world) the scene; each joint's
//                   speed on the segment k-1 -> k stays within its limit
//   linear_acceleration, angular_acceleration  at waypoint k-1, once the
//                   segment into k is known (and at the last waypoint at the end)
// Speeds of segment i are (pose[i+1] - pose[i]) / dt; the acceleration at
// waypoint k is the change of segment velocity over the mean of the two
// durations; trajectories start and end at rest. A trajectory of one waypoint
// has no motion and is checked only for the per-waypoint rules.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "vireskill/core/error.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/motion/motion_limits.hpp"

namespace vireskill {

/// The arm that follows the trajectory, for the envelope's joint rules.
struct EnvelopeArm {
  const RobotModel* robot = nullptr;  ///< borrowed: must outlive the envelope
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();  ///< the base in the world
  Eigen::VectorXd start;  ///< the configuration the trajectory starts from; empty = the model's home
};

struct SafetyEnvelopeConfig {
  Aabb workspace;                      ///< required
  double workspace_margin = 0.0;       ///< m the TCP stays inside the workspace faces (>= 0)
  std::optional<double> table_height;  ///< z of the table top; nullopt = no table rule
  double table_clearance = 0.0;        ///< m the TCP stays above the table top (>= 0)
  MotionLimits limits;
  double max_step_distance = 0.05;     ///< m between consecutive waypoints
  double max_step_rotation = 0.3;      ///< rad between consecutive waypoints
  double limit_tolerance = 1e-6;       ///< relative slack on speed/acceleration limits (rounding)
  std::optional<EnvelopeArm> arm;      ///< nullopt: the gripper alone (no joint rules)
};

/// The JSON form of SafetyEnvelopeConfig: an object with "workspace" (required), "workspace_margin", "table_height", "table_clearance", "limits", "max_step_distance", "max_step_rotation", "limit_tolerance"; the arm is not part of it. What is left out keeps its
/// default; parse_error naming the path for bad JSON, an unknown key (the
/// known ones listed), a missing required one or a value out of its range.
VIRESKILL_EXPORT Result<SafetyEnvelopeConfig> safety_envelope_config_from_json(std::string_view text);
/// Its JSON form, compact; read back equal.
VIRESKILL_EXPORT std::string to_json(const SafetyEnvelopeConfig& options);

/// Why a trajectory was rejected, for programs (validate() gives the same as text).
struct EnvelopeViolation {
  std::size_t waypoint = 0;  ///< index of the first offending waypoint
  std::string rule;          ///< one of the rule names above
  std::string detail;        ///< human-readable numbers

  /// The envelope_violation error validate() returns for it.
  [[nodiscard]] Error to_error() const {
    return make_error(ErrorCode::envelope_violation, "waypoint " + std::to_string(waypoint) + " breaks '" + rule + "': " + detail);
  }
};

class SafetyEnvelope {
 public:
  /// invalid_argument for an invalid workspace, limits or bounds. `world`
  /// (borrowed, may be null) enables the collision rule with its allowed
  /// contacts and held object; it must outlive the envelope.
  [[nodiscard]] VIRESKILL_EXPORT static Result<SafetyEnvelope> create(SafetyEnvelopeConfig config,
                                                                     const CollisionWorld* world = nullptr);

  /// ok, or envelope_violation "waypoint <i> breaks '<rule>': <detail>";
  /// invalid_argument for an empty trajectory.
  [[nodiscard]] VIRESKILL_EXPORT Result<void> validate(const Trajectory& trajectory) const;
  /// The first violation, or nullopt when the trajectory passes (an empty
  /// trajectory passes: there is nothing to follow).
  [[nodiscard]] VIRESKILL_EXPORT std::optional<EnvelopeViolation> first_violation(const Trajectory& trajectory) const;

  /// With an arm: the factor by which the trajectory's times must grow so
  /// that no joint moves faster than its limit, from the same IK the arm's
  /// rules use (a uniform stretch: speeds fall by the factor, accelerations
  /// by its square, so no other rule is broken). 1 when no joint is too fast,
  /// or without an arm; waypoints out of reach are left to validate() to name.
  [[nodiscard]] VIRESKILL_EXPORT double joint_time_scale(const Trajectory& trajectory) const;

  [[nodiscard]] const SafetyEnvelopeConfig& config() const { return config_; }

 private:
  /// The arm's configuration for the tool at `tool`, from `seed` (the arm's rules' IK).
  [[nodiscard]] Result<Eigen::VectorXd> arm_ik(const Pose& tool, const Eigen::VectorXd& seed) const;
  SafetyEnvelope(SafetyEnvelopeConfig config, const CollisionWorld* world) : config_(std::move(config)), world_(world) {}
  SafetyEnvelopeConfig config_;
  const CollisionWorld* world_ = nullptr;
};

}  // namespace vireskill
