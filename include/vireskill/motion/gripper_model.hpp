#pragma once
// Collision geometry of a two-finger parallel gripper.
//
// Gripper frame: the origin is the tool centre point (TCP) between the
// fingertips, which is what Waypoint::pose gives. The fingers extend from the
// TCP along +z to the palm (and `tip_depth` below the TCP when the TCP sits
// above the fingertips, as in the MuJoCo world); the approach direction is
// -z, so the identity orientation is a top-down grasp. Fingers close along y.

#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// A box with a pose: centre and orientation in `pose`, half side lengths in its own frame.
struct OrientedBox {
  Pose pose;
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();

  /// Finite pose, unit quaternion, every half extent > 0.
  [[nodiscard]] VIRESKILL_EXPORT bool valid() const;
  /// The world-frame axis-aligned box holding it.
  [[nodiscard]] VIRESKILL_EXPORT Aabb bounds() const;
};

/// A parallel gripper: one palm box and two finger boxes. Defaults are close to
/// a Franka Hand. The opening is given as a fraction of `max_opening`
/// (Waypoint::gripper / EndEffectorState::gripper_opening: 0 closed, 1 open).
struct GripperModel {
  Eigen::Vector3d palm_half_extents{0.02, 0.10, 0.03};  ///< m; palm box above the fingers
  double finger_length = 0.05;                          ///< m, along the gripper z axis
  double finger_thickness = 0.01;                       ///< m, along y (closing direction)
  double finger_depth = 0.02;                           ///< m, along x
  double tip_depth = 0.0;                               ///< m the fingertips reach below the TCP (>= 0, < finger_length)
  double max_opening = 0.08;                            ///< m, gap between fingers when fully open

  /// Every dimension finite and > 0 (max_opening may be 0 for a suction-like tool).
  [[nodiscard]] VIRESKILL_EXPORT Result<void> validate() const;

  /// World-frame boxes (palm, finger -y, finger +y) for the TCP at `tcp`. The
  /// fingers sweep every opening in [opening_min, opening_max] (fractions in
  /// [0, 1], clamped), so one query covers a gripper that opens or closes
  /// during a motion. Pass the same value twice for a fixed opening.
  [[nodiscard]] VIRESKILL_EXPORT std::vector<OrientedBox> boxes(const Pose& tcp, double opening_min,
                                                               double opening_max) const;

  /// Largest distance from the TCP to any point of the gripper (fully open):
  /// bounds how far a point of the gripper moves when it rotates.
  [[nodiscard]] VIRESKILL_EXPORT double reach_radius() const;
};

}  // namespace vireskill
