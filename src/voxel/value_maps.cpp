#include "vireskill/voxel/value_maps.hpp"

#include <cmath>
#include <limits>

#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/waypoints.hpp"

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
  for (double v : avoidance.data())
    if (!std::isfinite(v)) return make_error(ErrorCode::invalid_argument, "avoidance map has a non-finite value");

  const int ms = std::max({s.nx, s.ny, s.nz});
  OccupancyMap keep;  // 1 = scene voxel still counts as an obstacle
  if (auto r = keep.reshape(s, 0); !r) return r;
  for (std::size_t q = 0; q < scene.size(); ++q) keep.data()[q] = scene.data()[q] != 0;

  // Clear scene voxels with distance < int(fraction * map_size) to a feature set.
  VoxelGrid<std::int32_t> d2;
  auto clear_near = [&](const OccupancyMap& features, double fraction) -> Result<void> {
    bool any = false;
    for (auto f : features.data()) any = any || f != 0;
    if (!any) return ok();  // nothing to keep clear of
    if (auto r = squared_distance_transform(features, d2); !r) return r;
    const long limit = static_cast<long>(fraction * ms);
    for (std::size_t q = 0; q < d2.size(); ++q)
      if (static_cast<double>(d2.data()[q]) < static_cast<double>(limit) * static_cast<double>(limit))
        keep.data()[q] = 0;
    return ok();
  };
  OccupancyMap targets;
  if (auto r = targets.reshape(s, 0); !r) return r;
  for (std::size_t q = 0; q < affordance.size(); ++q) {
    const double a = affordance.data()[q];
    if (!std::isfinite(a)) return make_error(ErrorCode::invalid_argument, "affordance map has a non-finite value");
    targets.data()[q] = a == 1.0;
  }
  if (auto r = clear_near(targets, options.target_clearance); !r) return r;
  if (movable.occupancy) {
    if (auto r = clear_near(*movable.occupancy, options.movable_clearance); !r) return r;
  } else {
    const int h = static_cast<int>(options.end_effector_box * ms);
    const VoxelIndex p = movable.position;
    if (h > 0) keep.fill_box(p - VoxelIndex::Constant(h), p + VoxelIndex::Constant(h - 1), 0);
  }
  for (std::size_t q = 0; q < avoidance.size(); ++q) {
    const double v = avoidance.data()[q] + (keep.data()[q] ? 1.0 : 0.0);
    avoidance.data()[q] = std::clamp(v, 0.0, 1.0);
  }
  return ok();
}

}  // namespace vireskill
