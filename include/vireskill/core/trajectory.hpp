#pragma once
// End-effector waypoints and trajectories sent to an Environment.

#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// Gripper command at a waypoint: 1 = open, 0 = closed (VoxPoser's gripper map values).
struct Waypoint {
  Pose pose;
  double gripper = 1.0;
  double speed_scale = 1.0;       ///< fraction of the configured maximum speed, (0, 1]
  double time_from_start = 0.0;   ///< seconds; filled by time parametrisation (0 if not timed)
};

struct Trajectory {
  std::vector<Waypoint> waypoints;

  [[nodiscard]] bool empty() const { return waypoints.empty(); }
  [[nodiscard]] std::size_t size() const { return waypoints.size(); }
};

/// How one waypoint went when the Environment followed it.
enum class WaypointOutcome { reached, stalled, collided };

struct FollowReport {
  std::vector<WaypointOutcome> outcomes;  ///< one per waypoint followed
  bool completed = true;                  ///< false if following stopped early
};

/// What a world checks before following a trajectory: every waypoint
/// finite, a unit-ish quaternion, gripper in [0, 1], speed_scale in (0, 1]
/// (invalid_argument), and inside `workspace` (out_of_workspace); messages
/// start with `who` ("sim", "bridge") and name the waypoint.
[[nodiscard]] VIRESKILL_EXPORT Result<void> check_waypoints(const Trajectory& trajectory, const Aabb& workspace, std::string_view who);

}  // namespace vireskill
