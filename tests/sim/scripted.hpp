#pragma once
// Hand-written reference solutions: waypoint programs that read privileged
// state (object poses) and prove each task is solvable in this physics.

#include <cmath>
#include <cstdio>
#include <cstdlib>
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
    if (std::getenv("PROBE_VERBOSE")) {
      if (!r) std::fprintf(stderr, "follow error: %s\n", r.error().describe().c_str());
      else for (auto o : r->outcomes) std::fprintf(stderr, "%d", static_cast<int>(o));
      std::fprintf(stderr, " (holding %s)\n", env_.end_effector().holding.value_or("nothing").c_str());
    }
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
  bool pick_and_place_on(const std::string& a, const std::string& b, double lift = 0.24, double yaw = 1e9) {
    if (!pick(a, lift, -1.0, yaw)) return false;
    const auto target = object(b);
    return place(a, target.aabb.center().head<2>(), target.aabb.max.z() + 0.01, lift);
  }
  bool pick_and_place_in(const std::string& a, const std::string& container, double lift = 0.26, double yaw = 1e9) {
    if (!pick(a, lift, -1.0, yaw)) return false;
    const auto target = object(container);
    return place(a, target.aabb.center().head<2>(), target.aabb.min.z() + 0.03, lift);
  }
  /// Hook the closed gripper behind a drawer's handle bar and pull it out by `distance`.
  bool open_drawer(const std::string& drawer, double distance = 0.13) {
    const auto d = object(drawer);
    const double gap_x = d.aabb.max.x() - 0.033;  // between the front panel and the bar
    const double bar_z = d.aabb.min.z() + 0.6 * (d.aabb.max.z() - d.aabb.min.z());
    const double y = d.aabb.center().y();
    return run({wp({gap_x, y, 0.32}, 0), wp({gap_x, y, bar_z}, 0, 0, 0.5), wp({gap_x + distance, y, bar_z}, 0, 0, 0.3),
                wp({gap_x + distance, y, 0.32}, 0)});
  }
  /// Push a drawer shut by its handle bar.
  bool close_drawer(const std::string& drawer) {
    const auto d = object(drawer);
    state_ = *env_.state();
    const double q = state_.joints.at(drawer);
    const double bar_front = d.aabb.max.x();
    const double bar_z = d.aabb.min.z() + 0.6 * (d.aabb.max.z() - d.aabb.min.z());
    const double y = d.aabb.center().y();
    const double x0 = bar_front + 0.014;
    return run({wp({x0, y, 0.32}, 0), wp({x0, y, bar_z}, 0, 0, 0.5), wp({x0 - (q - 0.004), y, bar_z}, 0, 0, 0.3),
                wp({x0 - (q - 0.004), y, 0.32}, 0)});
  }
  /// Press straight down with the closed gripper so the fingertips reach `tip_z` at (x, y).
  bool press(double x, double y, double tip_z) {
    const double z = tip_z + 0.02;
    return run({wp({x, y, 0.25}, 0), wp({x, y, z + 0.03}, 0, 0, 0.5), wp({x, y, z}, 0, 0, 0.2), wp({x, y, 0.25}, 0)});
  }

  MujocoEnvironment& env() { return env_; }

 private:
  MujocoEnvironment& env_;
  SceneState state_;
  int step_ = 0;
};

}  // namespace vireskill::sim::scripted
