#pragma once
// The discrete speed/acceleration model shared by time parametrisation and
// the SafetyEnvelope, so a trajectory timed for some limits passes an
// envelope with the same limits.
//
// Segment j runs from waypoint j to j+1: velocity v_j = delta / dt_j. The
// acceleration at waypoint k is |v_k - v_{k-1}| / ((dt_{k-1} + dt_k) / 2),
// with v and dt taken as 0 before the first and after the last segment (the
// motion starts and ends at rest). For constant acceleration this is exact.

#include <Eigen/Core>
#include <vector>

#include "motion/pose_math.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill::motion_detail {

struct SegmentVelocity {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // m/s
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // rad/s (rotation vector rate)
  double dt = 0.0;
};

inline SegmentVelocity segment_velocity(const Waypoint& a, const Waypoint& b) {
  SegmentVelocity v;
  v.dt = b.time_from_start - a.time_from_start;
  if (v.dt > 0.0) {
    v.linear = (b.pose.position - a.pose.position) / v.dt;
    v.angular = rotation_vector(a.pose.orientation, b.pose.orientation) / v.dt;
  }
  return v;
}

struct Acceleration {
  double linear = 0.0;
  double angular = 0.0;
};

/// Acceleration at a waypoint from the segment before it and the one after
/// (pass a default SegmentVelocity at either end).
inline Acceleration acceleration_between(const SegmentVelocity& before, const SegmentVelocity& after) {
  Acceleration a;
  const double mean_dt = 0.5 * (before.dt + after.dt);
  if (mean_dt <= 0.0) return a;
  a.linear = (after.linear - before.linear).norm() / mean_dt;
  a.angular = (after.angular - before.angular).norm() / mean_dt;
  return a;
}

}  // namespace vireskill::motion_detail
