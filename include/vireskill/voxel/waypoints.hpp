#pragma once
// From a voxel path to world waypoints (VoxPoser's _path2traj), and the
// avoidance-map pre-processing done before planning (_preprocess_avoidance_map).

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "vireskill/core/error.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/value_maps.hpp"
#include "vireskill/voxel/workspace_mapping.hpp"

namespace vireskill {

struct WaypointOptions {
  int repeat_last = 2;                  ///< extra copies of the last waypoint (VoxPoser: 2, to let the robot settle)
  bool snap_final_gripper = true;       ///< VoxPoser's rule: the last waypoint takes the gripper map's less
                                        ///< common value when such a voxel lies within gripper_snap_radius
  double gripper_snap_radius = 3.0;     ///< voxels
  double min_speed_scale = 0.05;        ///< velocity-map values are clamped into [min_speed_scale, 1]
  Quaternion4 default_rotation = {1.0, 0.0, 0.0, 0.0};  ///< used when no rotation map is given (w, x, y, z)
  double default_gripper = 1.0;         ///< used when no gripper map is given (1 open, 0 closed)
};

/// The maps sampled along the path; any may be null (then the defaults apply).
/// Each non-null map must have the mapping's shape.
struct WaypointMaps {
  const RotationMap* rotation = nullptr;
  const ScalarMap* velocity = nullptr;
  const ScalarMap* gripper = nullptr;
};

/// One waypoint per path point: the world position of the (fractional) voxel
/// coordinates; rotation, speed and gripper read at the rounded, clamped
/// voxel. Errors: invalid_argument for an empty path, non-finite points,
/// mismatched map shapes, a zero / non-finite quaternion in a sampled voxel,
/// a negative repeat_last or a bad option value.
VIRESKILL_EXPORT Result<Trajectory> path_to_trajectory(const std::vector<Eigen::Vector3d>& path,
                                                       const WorkspaceMapping& mapping, const WaypointMaps& maps,
                                                       const WaypointOptions& options = {});

/// What is being moved: its voxel and, for an object, its occupancy voxels.
struct MovableVoxels {
  VoxelIndex position = VoxelIndex::Zero();
  const OccupancyMap* occupancy = nullptr;  ///< null: the end effector (a cube is cleared around `position`)
};

struct AvoidanceOptions {
  double target_clearance = 0.15;  ///< scene voxels closer than int(this * map_size) to a target are ignored
  double movable_clearance = 0.15; ///< ... and to the movable object's voxels
  double end_effector_box = 0.10;  ///< end effector: [p - int(this * map_size), p + int(this * map_size)) is ignored
};

/// VoxPoser's pre-processing: scene collision voxels minus those near the
/// targets (affordance == 1) and near the movable are added to `avoidance`,
/// then the map is clipped to [0, 1]. Differences from VoxPoser: the end
/// effector box is clipped at the grid edge (numpy wraps negative starts).
/// Errors: invalid_argument for mismatched shapes or non-finite values.
VIRESKILL_EXPORT Result<void> preprocess_avoidance(ScalarMap& avoidance, const ScalarMap& affordance,
                                                   const OccupancyMap& scene_collision, const MovableVoxels& movable,
                                                   const AvoidanceOptions& options = {});

}  // namespace vireskill
