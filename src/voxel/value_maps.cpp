#include "vireskill/voxel/value_maps.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/waypoints.hpp"
#include "voxel/kernels.hpp"

namespace vireskill {

Result<ScalarMap> empty_scalar_map(ValueMapKind kind, GridShape shape, double last_gripper_action) {
  double fill = 0.0;
  switch (kind) {
    case ValueMapKind::affordance:
    case ValueMapKind::avoidance: fill = 0.0; break;
    case ValueMapKind::velocity: fill = 1.0; break;
    case ValueMapKind::gripper:
      if (!std::isfinite(last_gripper_action))
        return make_error(ErrorCode::invalid_argument, "empty gripper map: last gripper action must be finite");
      fill = last_gripper_action;
      break;
    case ValueMapKind::rotation:
      return make_error(ErrorCode::invalid_argument, "rotation maps hold quaternions: use empty_rotation_map");
  }
  return ScalarMap::create(shape, fill);
}

namespace {
Result<Quaternion4> normalised(const Quaternion4& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!std::isfinite(n) || n < 1e-12)
    return make_error(ErrorCode::invalid_argument, "quaternion must be finite and non-zero");
  return Quaternion4{q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}
}  // namespace

Result<RotationMap> empty_rotation_map(GridShape shape, const Quaternion4& current) {
  auto q = normalised(current);
  if (!q) return std::move(q).error();
  return RotationMap::create(shape, *q);
}

Result<void> normalize_map(ScalarMap& map) {
  if (map.empty()) return make_error(ErrorCode::invalid_argument, "normalize_map: empty map");
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  for (double v : map.data()) {
    if (!std::isfinite(v)) return make_error(ErrorCode::invalid_argument, "normalize_map: non-finite value");
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  const double den = hi - lo;
  if (den == 0.0) return ok();
  for (double& v : map.data()) v = (v - lo) / den;
  return ok();
}

Result<std::size_t> points_to_voxel_map(const std::vector<Eigen::Vector3d>& points, const WorkspaceMapping& mapping,
                                        OccupancyMap& out) {
  if (auto r = out.reshape(mapping.shape(), 0); !r) return std::move(r).error();
  std::size_t set = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) return make_error(ErrorCode::invalid_argument, "points_to_voxel_map: non-finite point");
    auto& v = out[mapping.world_to_voxel(p)];
    set += v == 0 ? 1 : 0;
    v = 1;
  }
  return set;
}

Result<Trajectory> path_to_trajectory(const std::vector<Eigen::Vector3d>& path, const WorkspaceMapping& mapping,
                                      const WaypointMaps& maps, const WaypointOptions& options) {
  const GridShape shape = mapping.shape();
  if (path.empty()) return make_error(ErrorCode::invalid_argument, "path_to_trajectory: empty path");
  if (options.repeat_last < 0 || options.repeat_last > 1000)
    return make_error(ErrorCode::invalid_argument, "path_to_trajectory: repeat_last must be in [0, 1000]");
  if (!(options.min_speed_scale > 0.0 && options.min_speed_scale <= 1.0))
    return make_error(ErrorCode::invalid_argument, "path_to_trajectory: min_speed_scale must be in (0, 1]");
  if (!std::isfinite(options.gripper_snap_radius) || !std::isfinite(options.default_gripper))
    return make_error(ErrorCode::invalid_argument, "path_to_trajectory: options must be finite");
  if ((maps.rotation && maps.rotation->shape() != shape) || (maps.velocity && maps.velocity->shape() != shape) ||
      (maps.gripper && maps.gripper->shape() != shape))
    return make_error(ErrorCode::invalid_argument,
                      "path_to_trajectory: every value map must have the workspace grid shape " + shape.to_string());
  auto default_rot = normalised(options.default_rotation);
  if (!default_rot) return std::move(default_rot).error();

  Trajectory traj;
  traj.waypoints.reserve(path.size() + static_cast<std::size_t>(options.repeat_last));
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (!path[i].allFinite())
      return make_error(ErrorCode::invalid_argument, "path_to_trajectory: non-finite path point " + std::to_string(i));
    const VoxelIndex v = round_clamp(path[i], shape);
    Waypoint w;
    w.pose.position = mapping.voxel_to_world(path[i]);
    Quaternion4 q = *default_rot;
    if (maps.rotation) {
      auto nq = normalised((*maps.rotation)[v]);
      if (!nq)
        return make_error(ErrorCode::invalid_argument, "rotation map holds a zero or non-finite quaternion at voxel (" +
                                                           std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " +
                                                           std::to_string(v.z()) + ")");
      q = *nq;
    }
    w.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    double speed = maps.velocity ? (*maps.velocity)[v] : 1.0;
    if (!std::isfinite(speed)) return make_error(ErrorCode::invalid_argument, "velocity map holds a non-finite value");
    w.speed_scale = std::clamp(speed, options.min_speed_scale, 1.0);
    double gripper = maps.gripper ? (*maps.gripper)[v] : options.default_gripper;
    if (!std::isfinite(gripper)) return make_error(ErrorCode::invalid_argument, "gripper map holds a non-finite value");
    if (i + 1 == path.size() && maps.gripper && options.snap_final_gripper) {
      // The end effector may stop just short of the voxel where the LLM asked
      // for a gripper change: take the less common value when it is close.
      std::size_t ones = 0, zeros = 0;
      for (double g : maps.gripper->data()) {
        ones += g == 1.0;
        zeros += g == 0.0;
      }
      const std::size_t total = maps.gripper->size();
      if (ones != total && zeros != total) {
        const double rare = ones < zeros ? 1.0 : 0.0;
        const double r2 = options.gripper_snap_radius * options.gripper_snap_radius;
        bool near = false;
        for (int a = 0; a < shape.nx && !near; ++a)
          for (int b = 0; b < shape.ny && !near; ++b)
            for (int c = 0; c < shape.nz; ++c) {
              if ((*maps.gripper)(a, b, c) != rare) continue;
              const double d2 = double(a - v.x()) * (a - v.x()) + double(b - v.y()) * (b - v.y()) +
                                double(c - v.z()) * (c - v.z());
              if (d2 <= r2) {
                near = true;
                break;
              }
            }
        if (near) gripper = rare;
      }
    }
    w.gripper = gripper;
    traj.waypoints.push_back(w);
  }
  const Waypoint last = traj.waypoints.back();
  for (int r = 0; r < options.repeat_last; ++r) traj.waypoints.push_back(last);
  return traj;
}

namespace {

// Scene voxels closer than `limit` voxels (Euclidean, strictly) to a feature
// can only lie in the features' box grown by `limit`: the distance transform
// runs on that crop alone (every feature is inside it, so its distances are
// the full grid's), and only the crop is cleared.
Result<void> clear_near(OccupancyMap& keep, const OccupancyMap& features, const voxel_detail::Box& box, long limit,
                        OccupancyMap& crop, VoxelGrid<std::int32_t>& d2) {
  if (box.empty() || limit <= 0) return ok();
  const GridShape s = keep.shape();
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const long l = std::max(0L, box.lo[a] - limit), h = std::min<long>(s.dim(a) - 1, box.hi[a] + limit);
    lo[a] = static_cast<int>(l);
    hi[a] = static_cast<int>(h);
  }
  const GridShape cs{hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
  if (auto r = crop.reshape_for_overwrite(cs); !r) return r;
  for (int i = 0; i < cs.nx; ++i)
    for (int j = 0; j < cs.ny; ++j)
      std::copy_n(&features[VoxelIndex(lo[0] + i, lo[1] + j, lo[2])], cs.nz, &crop[VoxelIndex(i, j, 0)]);
  if (auto r = squared_distance_transform(crop, d2); !r) return r;
  const double limit2 = static_cast<double>(limit) * static_cast<double>(limit);
  for (int i = 0; i < cs.nx; ++i)
    for (int j = 0; j < cs.ny; ++j) {
      const std::int32_t* d = &d2[VoxelIndex(i, j, 0)];
      std::uint8_t* k = &keep[VoxelIndex(lo[0] + i, lo[1] + j, lo[2])];
      for (int z = 0; z < cs.nz; ++z)
        if (static_cast<double>(d[z]) < limit2) k[z] = 0;
    }
  return ok();
}

}  // namespace

Result<void> preprocess_avoidance(ScalarMap& avoidance, const ScalarMap& affordance, const OccupancyMap& scene,
                                  const MovableVoxels& movable, const AvoidanceOptions& options) {
  const GridShape s = avoidance.shape();
  if (avoidance.empty()) return make_error(ErrorCode::invalid_argument, "preprocess_avoidance: empty avoidance map");
  if (affordance.shape() != s || scene.shape() != s || (movable.occupancy && movable.occupancy->shape() != s))
    return make_error(ErrorCode::invalid_argument, "preprocess_avoidance: all maps must have shape " + s.to_string());
  if (!s.contains(movable.position))
    return make_error(ErrorCode::out_of_range, "preprocess_avoidance: movable voxel is outside the grid");
  for (double o : {options.target_clearance, options.movable_clearance, options.end_effector_box})
    if (!std::isfinite(o) || o < 0.0 || o > 1.0)
      return make_error(ErrorCode::invalid_argument, "preprocess_avoidance: clearances must be in [0, 1]");

  // One pass over each input map per row: validity, the target voxels and their box.
  OccupancyMap targets;
  if (auto r = targets.reshape_for_overwrite(s); !r) return r;
  voxel_detail::Box target_box;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const VoxelIndex row(i, j, 0);
      if (voxel_detail::scan_obstacle_row(&avoidance[row], s.nz).bad)
        return make_error(ErrorCode::invalid_argument, "avoidance map has a non-finite value");
      const auto scan = voxel_detail::scan_affordance_row(&affordance[row], &targets[row], s.nz);
      if (scan.bad) return make_error(ErrorCode::invalid_argument, "affordance map has a non-finite value");
      if (!scan.any) continue;
      const std::uint8_t* t = &targets[row];
      for (int k = 0; k < s.nz; ++k)
        if (t[k]) target_box.include(i, j, k);
    }

  const int ms = std::max({s.nx, s.ny, s.nz});
  OccupancyMap keep;  // 1 = scene voxel still counts as an obstacle
  if (auto r = keep.reshape_for_overwrite(s); !r) return r;
  {
    const auto src = scene.data();
    auto dst = keep.data();
    for (std::size_t q = 0; q < src.size(); ++q) dst[q] = src[q] != 0;
  }
  OccupancyMap crop;
  VoxelGrid<std::int32_t> d2;
  if (auto r = clear_near(keep, targets, target_box, static_cast<long>(options.target_clearance * ms), crop, d2); !r)
    return r;
  if (movable.occupancy) {
    voxel_detail::Box movable_box;
    for (int i = 0; i < s.nx; ++i)
      for (int j = 0; j < s.ny; ++j) {
        const std::uint8_t* m = &(*movable.occupancy)[VoxelIndex(i, j, 0)];
        for (int k = 0; k < s.nz; ++k)
          if (m[k]) movable_box.include(i, j, k);
      }
    if (auto r = clear_near(keep, *movable.occupancy, movable_box, static_cast<long>(options.movable_clearance * ms),
                            crop, d2);
        !r)
      return r;
  } else {
    const int h = static_cast<int>(options.end_effector_box * ms);
    const VoxelIndex p = movable.position;
    if (h > 0) keep.fill_box(p - VoxelIndex::Constant(h), p + VoxelIndex::Constant(h - 1), 0);
  }
  auto a = avoidance.data();
  const auto k = keep.data();
  for (std::size_t q = 0; q < a.size(); ++q) a[q] = std::clamp(a[q] + (k[q] ? 1.0 : 0.0), 0.0, 1.0);
  return ok();
}

}  // namespace vireskill
