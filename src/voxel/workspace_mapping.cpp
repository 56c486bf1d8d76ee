#include "vireskill/voxel/workspace_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace vireskill {

Result<WorkspaceMapping> WorkspaceMapping::create(const Aabb& bounds, GridShape shape) {
  if (!bounds.min.allFinite() || !bounds.max.allFinite())
    return make_error(ErrorCode::invalid_argument, "workspace bounds must be finite");
  if (!(bounds.max.array() > bounds.min.array()).all())
    return make_error(ErrorCode::invalid_argument, "workspace bounds need max > min on every axis");
  if (!shape.valid() || shape.nx < 2 || shape.ny < 2 || shape.nz < 2)
    return make_error(ErrorCode::invalid_argument,
                      "workspace grid " + shape.to_string() + " needs at least 2 voxels per axis");
  return WorkspaceMapping(bounds, shape);
}

Eigen::Vector3d WorkspaceMapping::world_to_voxel_continuous(const Eigen::Vector3d& p) const noexcept {
  Eigen::Vector3d v;
  for (int a = 0; a < 3; ++a)
    v[a] = (p[a] - bounds_.min[a]) / (bounds_.max[a] - bounds_.min[a]) * static_cast<double>(shape_.dim(a) - 1);
  return v;
}

VoxelIndex WorkspaceMapping::world_to_voxel(const Eigen::Vector3d& p) const noexcept {
  Eigen::Vector3d clipped;
  for (int a = 0; a < 3; ++a)
    clipped[a] = std::isfinite(p[a]) ? std::clamp(p[a], bounds_.min[a], bounds_.max[a]) : bounds_.min[a];
  return round_clamp(world_to_voxel_continuous(clipped), shape_);
}

Eigen::Vector3d WorkspaceMapping::voxel_to_world(const Eigen::Vector3d& v) const noexcept {
  Eigen::Vector3d w;
  for (int a = 0; a < 3; ++a)
    w[a] = v[a] / static_cast<double>(shape_.dim(a) - 1) * (bounds_.max[a] - bounds_.min[a]) + bounds_.min[a];
  return w;
}

Eigen::Vector3d WorkspaceMapping::resolution() const noexcept {
  Eigen::Vector3d r;
  for (int a = 0; a < 3; ++a) r[a] = (bounds_.max[a] - bounds_.min[a]) / static_cast<double>(shape_.dim(a));
  return r;
}

Result<int> WorkspaceMapping::cm_to_index(double cm, int axis) const {
  if (axis < 0 || axis > 2) return make_error(ErrorCode::invalid_argument, "cm_to_index: axis must be 0, 1 or 2");
  if (!std::isfinite(cm)) return make_error(ErrorCode::invalid_argument, "cm_to_index: cm must be finite");
  const double idx = cm / (resolution()[axis] * 100.0);
  // Keep the result representable; anything this large is far outside any grid.
  const double bounded = std::clamp(idx, -1e9, 1e9);
  return static_cast<int>(std::trunc(bounded));
}

Result<double> WorkspaceMapping::index_to_cm(double index, int axis) const {
  if (axis < -1 || axis > 2) return make_error(ErrorCode::invalid_argument, "index_to_cm: axis must be -1, 0, 1 or 2");
  if (!std::isfinite(index)) return make_error(ErrorCode::invalid_argument, "index_to_cm: index must be finite");
  const Eigen::Vector3d r = resolution();
  const double res = axis < 0 ? r.mean() : r[axis];
  return index * res * 100.0;
}

}  // namespace vireskill
