#pragma once
// The five VoxPoser value-map kinds and the helpers LMP code uses on them
// (get_empty_*_map, set_voxel_by_radius, point clouds -> occupancy voxels).
// All helpers clip to the grid: untrusted indices never write outside it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/voxel_grid.hpp"
#include "vireskill/voxel/workspace_mapping.hpp"

namespace vireskill {

enum class ValueMapKind { affordance, avoidance, rotation, velocity, gripper };

/// A unit quaternion stored as (w, x, y, z), VoxPoser's rotation-map layout.
using Quaternion4 = std::array<double, 4>;

using ScalarMap = VoxelGrid<double>;
using RotationMap = VoxelGrid<Quaternion4>;
using OccupancyMap = VoxelGrid<std::uint8_t>;

/// get_empty_{affordance,avoidance,velocity,gripper}_map: zeros, zeros, ones,
/// and `last_gripper_action` everywhere. invalid_argument for the rotation
/// kind (use empty_rotation_map), an invalid shape or a non-finite value.
VIRESKILL_EXPORT Result<ScalarMap> empty_scalar_map(ValueMapKind kind, GridShape shape, double last_gripper_action = 1.0);

/// get_empty_rotation_map: the current end-effector quaternion in every voxel.
/// invalid_argument for a non-finite or zero quaternion (it is normalised).
VIRESKILL_EXPORT Result<RotationMap> empty_rotation_map(GridShape shape, const Quaternion4& current);

/// VoxPoser's set_voxel_by_radius: sets `xyz` (rounded-and-clamped, like its
/// indexing wrapper) and, for radius_cm > 0, the axis-aligned box of half
/// size cm2index(radius_cm) per axis around it, clipped to the grid. Returns
/// the number of voxels in the box (1 for radius 0). invalid_argument for a
/// non-finite or negative radius or a shape that differs from the mapping's.
template <class T>
Result<std::size_t> set_voxel_by_radius(VoxelGrid<T>& map, const WorkspaceMapping& mapping, const VoxelIndex& xyz,
                                        double radius_cm, const T& value) {
  if (map.shape() != mapping.shape())
    return make_error(ErrorCode::invalid_argument, "set_voxel_by_radius: map shape " + map.shape().to_string() +
                                                       " differs from the workspace grid " + mapping.shape().to_string());
  if (!std::isfinite(radius_cm) || radius_cm < 0.0)
    return make_error(ErrorCode::invalid_argument, "set_voxel_by_radius: radius_cm must be finite and >= 0");
  map.at_clamped(xyz) = value;
  if (radius_cm == 0.0) return std::size_t{1};
  // Far-away centres cannot overflow the box arithmetic below.
  const VoxelIndex c = xyz.cwiseMax(VoxelIndex::Constant(-(1 << 24))).cwiseMin(VoxelIndex::Constant(1 << 24));
  VoxelIndex r;
  for (int a = 0; a < 3; ++a) {
    auto ra = mapping.cm_to_index(radius_cm, a);
    if (!ra) return std::move(ra).error();
    r[a] = std::min(*ra, 1 << 20);  // far beyond any grid; keeps xyz +- r representable
  }
  return map.fill_box(c - r, c + r, value);
}

/// VoxPoser's normalize_map in place: (m - min) / (max - min) with numpy's
/// operation order, or unchanged when max == min. invalid_argument for an
/// empty map or a non-finite value.
VIRESKILL_EXPORT Result<void> normalize_map(ScalarMap& map);

/// Occupancy voxels of world points (VoxPoser's pc2voxel_map): each point is
/// clipped into the workspace and rounded to its voxel. `out` is reshaped to
/// the mapping's grid and cleared first. Non-finite points are invalid_argument.
VIRESKILL_EXPORT Result<std::size_t> points_to_voxel_map(const std::vector<Eigen::Vector3d>& points,
                                                         const WorkspaceMapping& mapping, OccupancyMap& out);

}  // namespace vireskill
