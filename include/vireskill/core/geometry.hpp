#pragma once
// Geometric value types, all in metres in the world frame: x back to front,
// y left to right, z bottom to top (VoxPoser's convention).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "vireskill/export.hpp"

namespace vireskill {

/// A rigid pose. `orientation` is a unit quaternion (w, x, y, z).
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  [[nodiscard]] bool is_finite() const {
    return position.allFinite() && orientation.coeffs().allFinite();
  }
};

/// Axis-aligned box. An Aabb with any min > max is empty.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();

  [[nodiscard]] bool valid() const { return min.allFinite() && max.allFinite() && (min.array() <= max.array()).all(); }
  [[nodiscard]] Eigen::Vector3d center() const { return 0.5 * (min + max); }
  [[nodiscard]] Eigen::Vector3d extent() const { return max - min; }
  [[nodiscard]] bool contains(const Eigen::Vector3d& p, double margin = 0.0) const {
    return (p.array() >= min.array() - margin).all() && (p.array() <= max.array() + margin).all();
  }
  [[nodiscard]] bool overlaps(const Aabb& o) const {
    return (min.array() <= o.max.array()).all() && (o.min.array() <= max.array()).all();
  }
  /// The smallest box holding both.
  [[nodiscard]] Aabb merged(const Aabb& o) const { return {min.cwiseMin(o.min), max.cwiseMax(o.max)}; }
  /// The box of a point set; an empty set gives an invalid box (min > max).
  [[nodiscard]] VIRESKILL_EXPORT static Aabb of(const std::vector<Eigen::Vector3d>& points);
};

/// Points in the world frame; `normals` is empty or has one entry per point.
struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;

  [[nodiscard]] std::size_t size() const { return points.size(); }
  [[nodiscard]] bool empty() const { return points.empty(); }
};

}  // namespace vireskill
