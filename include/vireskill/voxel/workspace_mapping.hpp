#pragma once
// Workspace (metres, world frame) <-> voxel coordinates, VoxPoser's rules:
//   voxel = round_half_even((clip(p, min, max) - min) / (max - min) * (n - 1))
//   world = v / (n - 1) * (max - min) + min
// so voxel 0 sits on the workspace minimum and voxel n-1 on its maximum.
// Differences from VoxPoser (documented in docs/voxel.md): arithmetic is in
// double, not float32; cm_to_index keeps VoxPoser's resolution
// (max - min) / n (not n - 1) so LLM offsets such as cm2index(5, 'z') mean
// the same number of voxels as in the original prompts.

#include <Eigen/Core>

#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill {

class VIRESKILL_EXPORT WorkspaceMapping {
 public:
  /// invalid_argument when `bounds` is not finite, has max <= min on an axis,
  /// or `shape` has fewer than 2 voxels along an axis.
  [[nodiscard]] static Result<WorkspaceMapping> create(const Aabb& bounds, GridShape shape);

  [[nodiscard]] const Aabb& bounds() const noexcept { return bounds_; }
  [[nodiscard]] const GridShape& shape() const noexcept { return shape_; }

  /// Nearest voxel of a world point; points outside the workspace are clipped
  /// onto its boundary first, non-finite coordinates map to voxel 0.
  [[nodiscard]] VoxelIndex world_to_voxel(const Eigen::Vector3d& p) const noexcept;
  /// Continuous voxel coordinates of a world point (no rounding, no clipping).
  [[nodiscard]] Eigen::Vector3d world_to_voxel_continuous(const Eigen::Vector3d& p) const noexcept;
  /// World position of (possibly fractional) voxel coordinates.
  [[nodiscard]] Eigen::Vector3d voxel_to_world(const Eigen::Vector3d& v) const noexcept;
  [[nodiscard]] Eigen::Vector3d voxel_to_world(const VoxelIndex& v) const noexcept {
    return voxel_to_world(Eigen::Vector3d(v.cast<double>()));
  }

  /// VoxPoser's resolution per axis in metres: (max - min) / n.
  [[nodiscard]] Eigen::Vector3d resolution() const noexcept;
  /// VoxPoser's cm2index: int(cm / (resolution * 100)), truncated toward zero.
  /// invalid_argument for axis outside 0..2 or non-finite cm.
  [[nodiscard]] Result<int> cm_to_index(double cm, int axis) const;
  /// VoxPoser's index2cm: index * resolution * 100 (axis -1: the mean resolution).
  [[nodiscard]] Result<double> index_to_cm(double index, int axis = -1) const;

 private:
  WorkspaceMapping(const Aabb& b, GridShape s) : bounds_(b), shape_(s) {}
  Aabb bounds_;
  GridShape shape_;
};

}  // namespace vireskill
