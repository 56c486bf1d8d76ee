#pragma once
// Private pose helpers shared by the motion module.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "vireskill/core/geometry.hpp"

namespace vireskill::motion_detail {

/// Linear position, shortest-arc slerp orientation (OMPL's SO2/SO3 interpolation agrees).
inline Pose interpolate(const Pose& a, const Pose& b, double t) {
  Pose p;
  p.position = a.position + t * (b.position - a.position);
  p.orientation = a.orientation.slerp(t, b.orientation).normalized();
  return p;
}

/// Rotation angle in [0, pi] taking a to b.
inline double rotation_angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

/// Rotation vector (axis * angle, world frame) taking a to b along the shortest arc.
inline Eigen::Vector3d rotation_vector(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  Eigen::Quaterniond d = b * a.conjugate();
  if (d.w() < 0) d.coeffs() *= -1.0;  // shortest arc
  const Eigen::AngleAxisd aa(d.normalized());
  return aa.axis() * aa.angle();
}

inline bool is_unit(const Eigen::Quaterniond& q, double tol = 1e-3) {
  return std::abs(q.norm() - 1.0) <= tol;
}

inline Eigen::Isometry3d to_isometry(const Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = p.orientation.normalized().toRotationMatrix();
  t.translation() = p.position;
  return t;
}

inline Pose from_isometry(const Eigen::Isometry3d& t) {
  Pose p;
  p.position = t.translation();
  p.orientation = Eigen::Quaterniond(t.linear()).normalized();
  return p;
}

}  // namespace vireskill::motion_detail
