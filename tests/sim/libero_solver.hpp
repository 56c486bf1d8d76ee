#pragma once
// A scripted solution for any task imported from LIBERO's BDDL files: it reads
// privileged state (object boxes, region boxes, joint states) and solves the
// goal's leaves in order with waypoint programs. It proves a task solvable in
// this physics with this gripper; it is not a planner (the planners never see
// any of this). docs/sim.md, "LIBERO's task files", lists what it cannot do.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "scripted.hpp"

namespace vireskill::sim::scripted {

/// "In(alphabet soup, basket_1_contain_region)" -> {"In", {"alphabet soup", "basket_1_contain_region"}}.
struct GoalLeaf {
  std::string predicate;
  std::vector<std::string> args;
};

inline std::optional<GoalLeaf> parse_leaf(const std::string& text) {
  const auto open = text.find('('), close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return std::nullopt;
  GoalLeaf leaf;
  leaf.predicate = text.substr(0, open);
  std::string inner = text.substr(open + 1, close - open - 1);
  std::size_t start = 0;
  while (start <= inner.size()) {
    const auto comma = inner.find(',', start);
    std::string a = inner.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    while (!a.empty() && a.front() == ' ') a.erase(a.begin());
    while (!a.empty() && a.back() == ' ') a.pop_back();
    if (!a.empty()) leaf.args.push_back(a);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return leaf;
}

class LiberoSolver {
 public:
  explicit LiberoSolver(MujocoEnvironment& env) : env_(env), script_(env) {}

  /// Solves every goal leaf in order; false as soon as one step cannot be taken.
  bool solve() {
    for (const auto& text : env_.goal_predicates()) {
      auto leaf = parse_leaf(text);
      if (!leaf) return false;
      if (!solve_leaf(*leaf)) return false;
    }
    return script_.run({wp(env_.end_effector().pose.position + Eigen::Vector3d(0, 0, 0.05), 1)});
  }

  bool solve_leaf(const GoalLeaf& leaf) {
    const auto& p = leaf.predicate;
    if ((p == "On" || p == "In") && leaf.args.size() == 2) return move_onto(leaf.args[0], leaf.args[1], p == "In");
    if ((p == "Open" || p == "Close") && leaf.args.size() == 1) return articulate(leaf.args[0], p == "Open");
    if (p == "TurnOn" || p == "TurnOff") return turn(leaf.args[0], p == "TurnOn");
    return false;
  }

 private:
  static constexpr double kPi = 3.14159265358979323846;
  static constexpr double kMaxGrasp = 0.088;  // of the 10 cm opening, with room to spare

  /// Lift height that clears everything on the table.
  double clearance() {
    double top = 0.0;
    const auto state = env_.state();
    for (const auto& o : state->objects) top = std::max(top, o.aabb.max.z());
    return std::min(0.62, top + 0.12);
  }

  /// A top-down grasp of `name`: across its narrow side when that fits the jaws, else on its near rim.
  bool grasp(const std::string& name) {
    const auto o = script_.object(name);
    const Eigen::Vector3d c = o.aabb.center(), e = o.aabb.extent();
    const double lift = clearance();
    double yaw = e.x() < e.y() ? kPi / 2 : 0.0;  // the jaws close along the gripper's y
    // Low enough to hold, high enough that the palm (7 cm above the TCP) clears the top.
    Eigen::Vector3d at(c.x(), c.y(), std::max({o.aabb.min.z() + 0.024, std::min(c.z(), o.aabb.min.z() + 0.07), o.aabb.max.z() - 0.06}));
    if (std::min(e.x(), e.y()) > kMaxGrasp) {
      // Too wide for the jaws (bowls, plates): pinch the wall nearest the camera.
      at.x() = o.aabb.max.x() - 0.012;
      at.z() = std::max(o.aabb.min.z() + 0.022, o.aabb.max.z() - 0.02);
      yaw = kPi / 2;
    }
    return script_.run({wp({at.x(), at.y(), lift}, 1, yaw), wp(at, 1, yaw, 0.5), wp(at, 0, yaw), wp(at, 0, yaw),
                        wp({at.x(), at.y(), lift}, 0, yaw, 0.5)});
  }

  /// Pick `name` and set it on or into `target` (an object or a region).
  bool move_onto(const std::string& name, const std::string& target, bool inside) {
    if (!grasp(name)) return false;
    Eigen::Vector2d xy;
    double release;
    if (auto box = env_.region_box(target)) {
      const Eigen::Vector3d half = (box->rotation * box->half).cwiseAbs();
      xy = box->centre.head<2>();
      release = inside ? box->centre.z() - half.z() + 0.015 : box->centre.z() + half.z() + 0.012;
    } else {
      const auto t = script_.object(target);
      xy = t.pose.position.head<2>();  // LIBERO's On compares origins
      release = inside ? t.aabb.min.z() + 0.03 : t.aabb.max.z() + 0.01;
    }
    return script_.place(name, xy, std::max(release, 0.005), clearance() + 0.04);
  }

  /// A gripper orientation whose fingers point along -d (horizontal) with the jaws closing vertically.
  static Eigen::Quaterniond facing(const Eigen::Vector3d& d) {
    Eigen::Matrix3d r;
    r.col(2) = d.normalized();
    r.col(1) = Eigen::Vector3d::UnitZ();
    r.col(0) = r.col(1).cross(r.col(2));
    return Eigen::Quaterniond(r);
  }

  /// Open or close the drawer (or door) behind a region or part.
  bool articulate(const std::string& name, bool open) {
    auto js = env_.joint_state(name);
    if (!js) return false;
    const std::string part = js_part(name);
    if (part.empty()) return false;
    if (!js->slide) return false;  // doors: not scripted (docs/sim.md)
    const auto d_obj = script_.object(part);
    // The direction the drawer opens in: along the joint's axis, towards its "open" end.
    Eigen::Vector3d dir = js->axis * (js->open_value > js->closed_value ? 1.0 : -1.0);
    dir.z() = 0;
    if (dir.norm() < 1e-6) return false;
    dir.normalize();
    const Eigen::Vector3d c = d_obj.aabb.center();
    // The front of the drawer: its box's extreme along the opening direction.
    const Eigen::Vector3d half = d_obj.aabb.extent() / 2;
    const double reach = std::abs(dir.x()) * half.x() + std::abs(dir.y()) * half.y();
    const Eigen::Vector3d front = c + dir * reach;
    const double safe = clearance() + 0.05;
    if (open) {
      // Pinch the handle bar from the front: fingers horizontal, jaws closing vertically.
      const Eigen::Quaterniond q = facing(dir);
      const Eigen::Vector3d bar = front - dir * 0.006;
      const double travel = std::abs(js->open_value - js->value) + 0.02;
      auto w = [&](const Eigen::Vector3d& p, double g, double speed = 0.5) {
        Waypoint x;
        x.pose.position = p;
        x.pose.orientation = q;
        x.gripper = g;
        x.speed_scale = speed;
        return x;
      };
      return script_.run({w(bar + dir * 0.12 + Eigen::Vector3d(0, 0, 0.02), 1, 1.0), w(bar + dir * 0.06, 1), w(bar, 1, 0.3),
                          w(bar, 0), w(bar, 0), w(bar + dir * travel, 0, 0.2), w(bar + dir * travel, 1),
                          w(bar + dir * (travel + 0.08), 1)});
    }
    // Close: push the front back with the closed gripper, pointing down.
    const double travel = std::abs(js->value - js->closed_value) + 0.015;
    const Eigen::Vector3d start = front + dir * 0.03;
    return script_.run({wp({start.x(), start.y(), safe}, 0), wp({start.x(), start.y(), c.z()}, 0, 0, 0.5),
                        wp(Eigen::Vector3d(start.x(), start.y(), c.z()) - dir * (travel + 0.03), 0, 0, 0.25),
                        wp({start.x() + dir.x() * 0.05, start.y() + dir.y() * 0.05, c.z()}, 0, 0, 0.5),
                        wp({start.x(), start.y(), safe}, 0)});
  }

  /// Turn a knob (the stove's) by grasping it and rotating the wrist.
  bool turn(const std::string& name, bool on) {
    auto js = env_.joint_state(name);
    if (!js || js->slide) return false;
    const std::string part = js_part(name);
    const auto k = script_.object(part);
    const Eigen::Vector3d c = k.aabb.center();
    const double target = on ? js->open_value : js->closed_value;
    const double delta = (target - js->value) * (js->axis.z() >= 0 ? 1.0 : -1.0);
    const double yaw0 = k.aabb.extent().x() < k.aabb.extent().y() ? kPi / 2 : 0.0;
    const double safe = clearance();
    const Eigen::Vector3d at(c.x(), c.y(), std::max(k.aabb.min.z() + 0.022, c.z()));
    std::vector<Waypoint> w{wp({at.x(), at.y(), safe}, 1, yaw0), wp(at, 1, yaw0, 0.4), wp(at, 0, yaw0)};
    for (int i = 1; i <= 6; ++i) w.push_back(wp(at, 0, yaw0 + delta * i / 6.0, 0.3));
    w.push_back(wp(at, 1, yaw0 + delta));
    w.push_back(wp({at.x(), at.y(), safe}, 1, yaw0 + delta));
    return script_.run(w);
  }

  /// The part a region or item name stands for, for its box in the state.
  std::string js_part(const std::string& name) { return env_.part_of(name).value_or(""); }

  MujocoEnvironment& env_;
  Script script_;
};

}  // namespace vireskill::sim::scripted
