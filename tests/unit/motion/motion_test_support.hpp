#pragma once
// Scene builders and an independent geometric checker for the motion tests.
// The checker does not use FCL or CollisionWorld: it rebuilds the gripper
// boxes from the model's dimensions and tests box overlap with the separating
// axis theorem, so it can catch a bug in either.

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "vireskill/core/trajectory.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/gripper_model.hpp"

namespace motion_test {

using vireskill::Aabb;
using vireskill::Pose;

inline Aabb tabletop_workspace() { return {{0.0, -0.5, 0.0}, {1.0, 0.5, 0.6}}; }

inline Pose at(double x, double y, double z) {
  Pose p;
  p.position = {x, y, z};
  return p;
}

inline vireskill::Waypoint waypoint(double x, double y, double z, double gripper = 1.0) {
  vireskill::Waypoint w;
  w.pose = at(x, y, z);
  w.gripper = gripper;
  return w;
}

inline vireskill::Trajectory straight(const Pose& a, const Pose& b, double gripper = 1.0) {
  vireskill::Trajectory t;
  vireskill::Waypoint wa, wb;
  wa.pose = a;
  wb.pose = b;
  wa.gripper = wb.gripper = gripper;
  t.waypoints = {wa, wb};
  return t;
}

struct Box {  // centre, rotation, half extents
  Eigen::Vector3d c;
  Eigen::Matrix3d r;
  Eigen::Vector3d h;
};

inline Box box_of(const Aabb& a) { return {a.center(), Eigen::Matrix3d::Identity(), 0.5 * a.extent()}; }

/// Separating axis test for two oriented boxes (touching counts as overlap).
inline bool boxes_overlap(const Box& a, const Box& b) {
  const Eigen::Vector3d d = b.c - a.c;
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(a.r.col(i));
    axes.push_back(b.r.col(i));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d x = a.r.col(i).cross(b.r.col(j));
      if (x.norm() > 1e-9) axes.push_back(x.normalized());
    }
  for (const auto& ax : axes) {
    double ra = 0.0, rb = 0.0;
    for (int i = 0; i < 3; ++i) {
      ra += a.h[i] * std::abs(a.r.col(i).dot(ax));
      rb += b.h[i] * std::abs(b.r.col(i).dot(ax));
    }
    if (std::abs(d.dot(ax)) > ra + rb) return false;
  }
  return true;
}

/// The gripper's three boxes rebuilt from the model's dimensions (opening fraction g).
inline std::vector<Box> gripper_boxes(const vireskill::GripperModel& m, const Pose& tcp, double g) {
  const Eigen::Matrix3d r = tcp.orientation.normalized().toRotationMatrix();
  const auto place = [&](Eigen::Vector3d local, Eigen::Vector3d half) {
    return Box{tcp.position + r * local, r, half};
  };
  const double gap = g * m.max_opening;
  const double y = gap / 2.0 + m.finger_thickness / 2.0;
  const Eigen::Vector3d finger_half{m.finger_depth / 2.0, m.finger_thickness / 2.0, m.finger_length / 2.0};
  return {place({0, 0, m.finger_length + m.palm_half_extents.z()}, m.palm_half_extents),
          place({0, -y, m.finger_length / 2.0}, finger_half), place({0, y, m.finger_length / 2.0}, finger_half)};
}

/// Index of the first obstacle the gripper touches at tcp, or -1.
inline int touching(const vireskill::GripperModel& m, const Pose& tcp, double g, const std::vector<Box>& obstacles) {
  for (const auto& gb : gripper_boxes(m, tcp, g))
    for (std::size_t k = 0; k < obstacles.size(); ++k)
      if (boxes_overlap(gb, obstacles[k])) return static_cast<int>(k);
  return -1;
}

/// Dense independent check of a path: samples every `step` metres (and
/// 0.01 rad) with the gripper at both end openings of each segment.
/// Returns the first colliding segment index, or -1.
inline int first_colliding_segment(const vireskill::GripperModel& m, const vireskill::Trajectory& path,
                                   const std::vector<Box>& obstacles, double step = 0.001) {
  const auto& w = path.waypoints;
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const double d = (w[i + 1].pose.position - w[i].pose.position).norm();
    const double th = w[i].pose.orientation.angularDistance(w[i + 1].pose.orientation);
    const int n = std::max(2, static_cast<int>(std::ceil(std::max(d / step, th / 0.01))) + 1);
    for (int s = 0; s < n; ++s) {
      const double t = double(s) / double(n - 1);
      Pose p;
      p.position = w[i].pose.position + t * (w[i + 1].pose.position - w[i].pose.position);
      p.orientation = w[i].pose.orientation.slerp(t, w[i + 1].pose.orientation);
      for (double g : {w[i].gripper, w[i + 1].gripper})
        if (touching(m, p, g, obstacles) >= 0) return static_cast<int>(i);
    }
  }
  return -1;
}

/// Every input waypoint appears, in order, in the output (poses equal within tol).
inline bool keeps_waypoints_in_order(const vireskill::Trajectory& in, const vireskill::Trajectory& out,
                                     double tol = 1e-9) {
  std::size_t j = 0;
  for (const auto& w : in.waypoints) {
    while (j < out.size() && (out.waypoints[j].pose.position - w.pose.position).norm() > tol) ++j;
    if (j == out.size()) return false;
    ++j;
  }
  return true;
}

}  // namespace motion_test
