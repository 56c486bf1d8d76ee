#pragma once
// Hand-written reference solutions: waypoint programs that read privileged
// state (object poses) and prove each task is solvable in this physics.

#include <cmath>
#include <functional>
#include <map>
#include <string>

#include "vireskill/sim/mujoco_environment.hpp"

namespace vireskill::sim::scripted {

inline Waypoint wp(const Eigen::Vector3d& p, double gripper, double yaw = 0.0, double speed = 1.0) {
  Waypoint w;
  w.pose.position = p;
  w.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  w.gripper = gripper;
  w.speed_scale = speed;
  return w;
}

class Script {
 public:
  explicit Script(MujocoEnvironment& env) : env_(env) {}

  const SceneState::Object& object(const std::string& name) {
    state_ = *env_.state();
    const auto* o = state_.find(name);
    if (!o) throw std::runtime_error("no object " + name);
    return *o;
  }
  static double yaw_of(const Pose& p) {
    const Eigen::Vector3d x = p.orientation * Eigen::Vector3d::UnitX();
    return std::atan2(x.y(), x.x());
  }
  /// Grasp yaw that closes the jaws across the object's faces (period 90 degrees).
  static double face_yaw(const Pose& p) {
    double y = std::fmod(yaw_of(p), 3.14159265358979 / 2);
    if (y > 3.14159265358979 / 4) y -= 3.14159265358979 / 2;
    if (y < -3.14159265358979 / 4) y += 3.14159265358979 / 2;
    return y;
  }
  bool run(std::vector<Waypoint> w) {
    Trajectory t;
    t.waypoints = std::move(w);
    auto r = env_.follow(t, step_++);
    return r.ok() && r->completed;
  }
  /// Top-down pick: above, descend, close, lift. `grasp_height` above the object's base (default mid-height).
  bool pick(const std::string& name, double lift = 0.22, double grasp_height = -1.0, double yaw = 1e9) {
    const auto o = object(name);
    const Eigen::Vector3d c = o.aabb.center();
    if (yaw > 1e8) yaw = face_yaw(o.pose);
    const double h = grasp_height >= 0 ? o.aabb.min.z() + grasp_height : c.z();
    const double z = std::max(h, o.aabb.min.z() + 0.024);
    const Eigen::Vector3d at(c.x(), c.y(), z);
    return run({wp({c.x(), c.y(), lift}, 1, yaw), wp(at, 1, yaw, 0.6), wp(at, 0, yaw), wp({c.x(), c.y(), lift}, 0, yaw, 0.6)});
  }
  /// Move the held object over `xy` at `lift`, lower until its base is at `release_z`, open, retreat.
  bool place(const std::string& held, const Eigen::Vector2d& xy, double release_z, double lift = 0.22) {
    const auto o = object(held);
    const auto ee = env_.end_effector();
    const double yaw = yaw_of(ee.pose);
    const double tcp_above_base = ee.pose.position.z() - o.aabb.min.z();
    // Keep the object's offset from the TCP so it lands centred.
    const Eigen::Vector2d offset = ee.pose.position.head<2>() - o.aabb.center().head<2>();
    const Eigen::Vector2d t = xy + offset;
    const double z = release_z + tcp_above_base;
    return run({wp({t.x(), t.y(), lift}, 0, yaw), wp({t.x(), t.y(), z}, 0, yaw, 0.5), wp({t.x(), t.y(), z}, 1, yaw),
                wp({t.x(), t.y(), lift}, 1, yaw)});
  }
  bool pick_and_place_on(const std::string& a, const std::string& b, double lift = 0.24) {
    if (!pick(a, lift)) return false;
    const auto target = object(b);
    return place(a, target.aabb.center().head<2>(), target.aabb.max.z() + 0.01, lift);
  }
  bool pick_and_place_in(const std::string& a, const std::string& container, double lift = 0.26) {
    if (!pick(a, lift)) return false;
    const auto target = object(container);
    return place(a, target.aabb.center().head<2>(), target.aabb.min.z() + 0.03, lift);
  }

  MujocoEnvironment& env() { return env_; }

 private:
  MujocoEnvironment& env_;
  SceneState state_;
  int step_ = 0;
};

}  // namespace vireskill::sim::scripted
