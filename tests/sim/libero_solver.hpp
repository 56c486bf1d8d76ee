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
#include "vireskill/motion/arm_planner.hpp"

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
    // Every leaf is tried: a step that ends early (a retreat that touched
    // something) may still have done its job; success() is the judge.
    bool all = true;
    std::vector<GoalLeaf> leaves;
    for (const auto& text : env_.goal_predicates()) {
      auto leaf = parse_leaf(text);
      if (!leaf) return false;
      leaves.push_back(*leaf);
    }
    // Several objects bound for one region ("both moka pots on the stove") share it side by side.
    for (const auto& l : leaves)
      if ((l.predicate == "On" || l.predicate == "InRegion") && l.args.size() == 2) sharing_[l.args[1]].push_back(l.args[0]);  // into a basket: a pile
    // Open and turn on first, close last: "put the bowl in the drawer and close it"
    // lists Close first, and nothing goes into a closed drawer.
    auto rank = [](const GoalLeaf& l) { return l.predicate == "Open" || l.predicate == "TurnOn" ? 0 : l.predicate == "Close" ? 2 : 1; };
    std::stable_sort(leaves.begin(), leaves.end(), [&](const GoalLeaf& a, const GoalLeaf& b) { return rank(a) < rank(b); });
    for (const auto& leaf : leaves) all = solve_leaf(leaf) && all;
    if (!all && std::getenv("PROBE_VERBOSE")) std::fprintf(stderr, "a step ended early\n");
    return script_.run({wp(env_.end_effector().pose.position + Eigen::Vector3d(0, 0, 0.05), 1)});
  }

  bool solve_leaf(const GoalLeaf& leaf) {
    const auto& p = leaf.predicate;
    if ((p == "On" || p == "In" || p == "InRegion") && leaf.args.size() == 2) return move_onto(leaf.args[0], leaf.args[1], p == "In");
    if ((p == "Open" || p == "Close") && leaf.args.size() == 1) return articulate(leaf.args[0], p == "Open");
    if (p == "TurnOn" || p == "TurnOff") return turn(leaf.args[0], p == "TurnOn");
    return false;
  }

 private:
  static constexpr double kPi = 3.14159265358979323846;

  static Eigen::Quaterniond down(double yaw) { return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())); }
  static Waypoint at_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double gripper, double speed = 1.0) {
    Waypoint w;
    w.pose = {p, q};
    w.gripper = gripper;
    w.speed_scale = speed;
    return w;
  }
  /// Whether the arm (if any) can put the gripper at `p` in orientation `q`.
  bool reachable(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    const auto a = env_.arm();
    if (!a) return true;
    IkOptions o;
    o.restarts = 4;
    return a->model->inverse(model_tcp_for_tool(Pose{p, q}, a->base), a->joints, o).ok();
  }
  /// How high above the table the arm's lowest link is with the gripper at
  /// `p` in `q` (from the arm's IK, seeded where it is); -1 when out of reach.
  double link_clearance(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    const auto a = env_.arm();
    if (!a) return 1.0;
    IkOptions o;
    o.restarts = 4;
    auto joints = a->model->inverse(model_tcp_for_tool(Pose{p, q}, a->base), a->joints, o);
    if (!joints) return -1.0;
    const auto frames = a->model->link_frames(*joints);
    double low = 1.0;
    for (std::size_t i = 0; i < a->model->joints().size() && i < frames.size(); ++i)
      for (const auto& sh : a->model->joints()[i].shapes)
        if (sh.kind == CollisionShape::Kind::capsule)
          for (const auto& end : {sh.a, sh.b}) low = std::min(low, (a->base * frames[i] * end).z() - sh.radius);
    return low;
  }
  /// Well inside the arm's reach: low and high, either yaw.
  bool comfortable(const Eigen::Vector2d& p) {
    for (double z : {0.03, 0.3})
      for (double yaw : {0.0, kPi / 2})
        if (!reachable({p.x(), p.y(), z}, down(yaw))) return false;
    return true;
  }
  /// `p`, lowered (by at most 25 cm, not below `floor_z`) until the arm reaches it: lift heights far from the base.
  Eigen::Vector3d within_reach(Eigen::Vector3d p, const Eigen::Quaterniond& q, double floor_z = -1.0) {
    for (double dz = 0; dz <= 0.25 && p.z() - dz > floor_z; dz += 0.02)
      if (reachable(p - Eigen::Vector3d(0, 0, dz), q)) return p - Eigen::Vector3d(0, 0, dz);
    return p;
  }
  /// A waypoint up high (a lift or a transfer) the arm can reach.
  Waypoint high_wp(const Eigen::Vector3d& p, double gripper, const Eigen::Quaterniond& q, double speed = 1.0, double floor_z = -1.0) {
    return at_pose(within_reach(p, q, floor_z), q, gripper, speed);
  }
  Waypoint high_wp(const Eigen::Vector3d& p, double gripper, double yaw, double speed = 1.0, double floor_z = -1.0) {
    return high_wp(p, gripper, down(yaw), speed, floor_z);
  }
  /// Fingers horizontal along `a` (towards the object), the jaws closing horizontally across it.
  static Eigen::Quaterniond sideways(const Eigen::Vector3d& a) {
    Eigen::Matrix3d r;
    r.col(2) = -a.normalized();  // the tool's +z points back to the wrist
    r.col(1) = Eigen::Vector3d::UnitZ().cross(a).normalized();
    r.col(0) = r.col(1).cross(r.col(2));
    return Eigen::Quaterniond(r);
  }

  /// Lift height that clears everything on the table.
  double clearance() {
    double top = 0.0;
    const auto state = env_.state();
    for (const auto& o : state->objects) top = std::max(top, o.aabb.max.z());
    return std::min(0.62, top + 0.12);
  }

  /// A top-down grasp of `name`: across its narrow side when that fits the
  /// jaws, else on a rim (bowls, plates), the side with the most room first;
  /// the next candidate when nothing is held.
  bool grasp(const std::string& name, const std::optional<Eigen::Vector3d>& destination = std::nullopt) {
    const auto o = script_.object(name);
    const Eigen::Vector3d c = o.aabb.center(), e = o.aabb.extent();
    const double lift = clearance();
    struct Candidate {
      Eigen::Vector3d at;
      double yaw;
      double room;
      Eigen::Vector3d approach = Eigen::Vector3d::Zero();  // a side grasp: the horizontal direction the fingers move in
    };
    std::vector<Candidate> candidates;
    // Low enough to hold, high enough that the palm clears the top.
    const double mid_z = std::max({o.aabb.min.z() + 0.024, std::min(c.z(), o.aabb.min.z() + 0.07), o.aabb.max.z() - (palm_above_tcp_ - 0.01)});
    if (std::getenv("PROBE_VERBOSE")) std::fprintf(stderr, "grasp %s: extent %.3f %.3f, jaws take %.3f\n", name.c_str(), e.x(), e.y(), max_grasp_);
    const Eigen::Vector3d base(o.pose.position.x(), o.pose.position.y(), o.aabb.min.z());
    if (std::min(e.x(), e.y()) <= max_grasp_) {
      // Across the narrow side (the jaws close along the gripper's y), or the
      // other when both fit; slid along the long side until the 20 cm palm
      // clears the neighbours (a butter box beside a milk carton), here and
      // where it goes.
      std::vector<double> yaws{e.x() < e.y() ? kPi / 2 : 0.0};
      // (The other with room to spare: a pudding box as long as the jaws open stalls them on its top.)
      if (std::max(e.x(), e.y()) <= max_grasp_ - 0.01) yaws.push_back(e.x() < e.y() ? 0.0 : kPi / 2);
      for (std::size_t k = 0; k < yaws.size(); ++k) {
        const Eigen::Vector3d along(std::cos(yaws[k]), std::sin(yaws[k]), 0.0);
        const double half_long = std::abs(along.x()) * e.x() / 2 + std::abs(along.y()) * e.y() / 2;
        for (double slide = 0.0; slide <= half_long - 0.01 + 1e-9; slide += 0.01)
          for (double sign : {1.0, -1.0}) {
            if (slide == 0.0 && sign < 0) continue;
            const Eigen::Vector3d at = Eigen::Vector3d(c.x(), c.y(), mid_z) + along * (sign * slide);
            double room = (k == 0 ? 1.0 : 0.5) - slide;
            if (palm_blocked(name, at, yaws[k])) room -= 2.0;
            if (destination && palm_blocked(name, *destination + (at - base), yaws[k])) room -= 1.0;
            candidates.push_back({at, yaws[k], room});
          }
      }
      std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.room > b.room; });
      candidates.resize(std::min<std::size_t>(candidates.size(), 3));
    } else {
      const double rim_z = std::max(o.aabb.min.z() + 0.022, o.aabb.max.z() - 0.02);
      const auto state = env_.state();
      for (int side = 0; side < 4; ++side) {
        const Eigen::Vector3d n(side == 0 ? 1.0 : side == 1 ? -1.0 : 0.0, side == 2 ? 1.0 : side == 3 ? -1.0 : 0.0, 0.0);
        const double reach = std::abs(n.x()) * e.x() / 2 + std::abs(n.y()) * e.y() / 2;
        const Eigen::Vector3d at = Eigen::Vector3d(c.x(), c.y(), rim_z) + n * (reach - 0.012);
        // Room: the distance from the outer finger to the nearest other thing's box.
        double room = 1.0;
        const Eigen::Vector3d finger = at + n * 0.05;
        for (const auto& other : state->objects) {
          if (other.name == name) continue;
          // What the object stands on is beside every side alike; low things (a plate) count: the fingers would push them.
          if (other.aabb.max.z() <= o.aabb.min.z() + 0.005 && other.aabb.contains(Eigen::Vector3d(c.x(), c.y(), other.aabb.max.z()), 0.001))
            continue;
          const Eigen::Vector2d f2 = finger.head<2>();
          const Eigen::Vector2d q = f2.cwiseMax(other.aabb.min.head<2>()).cwiseMin(other.aabb.max.head<2>());
          room = std::min(room, (q - f2).norm());
        }
        candidates.push_back({at, std::abs(n.x()) > 0.5 ? kPi / 2 : 0.0, room});
        // Where the object goes, the palm must not meet what stands there (a
        // bowl set on a plate beside the cabinet: the palm, 10 cm out past the
        // rim, hits the cabinet's side).
        if (destination && palm_blocked(name, *destination + (at - base), candidates.back().yaw))
          candidates.back().room -= 1.0;
        // A rim the arm cannot lift 10 cm straight up from (the far rim of a
        // bowl in a drawer: lowered lifts drag it against the drawer's walls).
        if (!reachable(at + Eigen::Vector3d(0, 0, 0.1), down(candidates.back().yaw))) candidates.back().room -= 0.5;
      }
      std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.room > b.room; });
    }
    // Tall and well narrower than the jaws (a bottle), when from above fails:
    // from the side, on the arm (a top-down hand holds only the top, its palm
    // sitting above the fingers). Measured as the first choice it loses more
    // than it wins (its low sweep meets what stands beside).
    if (const auto a = env_.arm(); a && e.z() > palm_above_tcp_ + 0.06 && std::min(e.x(), e.y()) <= max_grasp_ - 0.02) {
      Eigen::Vector3d dir = c - a->base.translation();
      dir.z() = 0;
      // High enough that the wrist behind the hand clears the table.
      const double z = std::clamp(o.aabb.min.z() + 0.5 * e.z(), o.aabb.min.z() + 0.085, o.aabb.min.z() + 0.1);
      if (dir.norm() > 1e-6) candidates.push_back({{c.x(), c.y(), z}, 0.0, -1.0, dir.normalized()});
    }
    auto bottoms = [&] {
      std::map<std::string, double> z;
      const auto state = env_.state();
      for (const auto& other : state->objects)
        if (other.name != name) z[other.name] = other.aabb.min.z();
      return z;
    };
    for (const auto& cand : candidates) {
      const Eigen::Vector3d from = env_.end_effector().pose.position;
      const auto& at = cand.at;
      const auto before = bottoms();
      const bool side = cand.approach.norm() > 0.5;
      Eigen::Quaterniond q = side ? sideways(cand.approach) : down(cand.yaw);
      if (side) {
        // The jaws are symmetric: of the two rolls, the one that keeps the wrist up.
        const Eigen::Quaterniond flipped = q * Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitZ()));
        const double keep = link_clearance(at, q), flip = link_clearance(at, flipped);
        if (std::getenv("PROBE_VERBOSE")) std::fprintf(stderr, "side grasp: links %.3f / %.3f above the table\n", keep, flip);
        if (flip > keep) q = flipped;
        if (std::max(keep, flip) < 0.005) continue;
      }
      if (side) {
        // Turn the wrist up high, come down behind the object, slide the open
        // fingers around it, close, lift straight up.
        const Eigen::Vector3d behind = at - cand.approach * 0.1;
        script_.run({high_wp({from.x(), from.y(), std::max(from.z(), lift)}, 1, q), high_wp({behind.x(), behind.y(), lift}, 1, q),
                     at_pose(behind, q, 1, 0.5), at_pose(at, q, 1, 0.4), at_pose(at, q, 0), at_pose(at, q, 0),
                     high_wp({at.x(), at.y(), lift}, 0, q, 0.5)});
      } else {
        script_.run({high_wp({from.x(), from.y(), std::max(from.z(), lift)}, 1, cand.yaw), high_wp({at.x(), at.y(), lift}, 1, cand.yaw),
                     wp(at, 1, cand.yaw, 0.5), wp(at, 0, cand.yaw), wp(at, 0, cand.yaw), high_wp({at.x(), at.y(), lift}, 0, cand.yaw, 0.5)});
      }
      // A pinch that took something else along (a bowl resting on a plate's rim, the plate with it): set it all
      // back down and try the next side.
      bool dragged = false;
      for (const auto& [other, z] : bottoms())
        if (before.count(other) && z > before.at(other) + 0.02) dragged = true;
      if (dragged) {
        script_.run({at_pose(at + Eigen::Vector3d(0, 0, 0.01), q, 0, 0.5), at_pose(at + Eigen::Vector3d(0, 0, 0.01), q, 1),
                     at_pose(at + Eigen::Vector3d(0, 0, 0.01) + q * Eigen::Vector3d(0, 0, 0.08), q, 1, 0.5),
                     high_wp({at.x(), at.y(), lift}, 1, q, 0.5)});
        continue;
      }
      const auto held = env_.end_effector().holding;
      if (std::getenv("PROBE_VERBOSE"))
        std::fprintf(stderr, "grasp %s at %.3f %.3f %.3f yaw %.2f: holding %s\n", name.c_str(), at.x(), at.y(), at.z(), cand.yaw,
                     held.value_or("nothing").c_str());
      if (held && *held == name) {
        grasp_offset_ = at.head<2>() - o.pose.position.head<2>();  // the object still flat, as it will land
        grasp_height_ = at.z() - o.aabb.min.z();
        return true;
      }
      const Eigen::Vector3d now = env_.end_effector().pose.position;
      script_.run({at_pose(now, q, 1), at_pose(now + q * Eigen::Vector3d(0, 0, 0.08), q, 1, 0.5)});
    }
    return false;
  }

  /// Whether the gripper's palm, pointing down at `yaw` with the TCP at `tcp`,
  /// overlaps anything but `held` and what lies under the TCP.
  bool palm_blocked(const std::string& held, const Eigen::Vector3d& tcp, double yaw) { return palm_blocked(held, Pose{tcp, down(yaw)}); }
  bool palm_blocked(const std::string& held, const Pose& tcp) {
    const Aabb palm = hand_.boxes(tcp, 1.0, 1.0).front().bounds();
    const auto state = env_.state();
    for (const auto& other : state->objects)
      // Not what lies under the hand (the plate, basket or drawer it goes onto or into).
      if (other.name != held && palm.overlaps(other.aabb) &&
          !other.aabb.contains(Eigen::Vector3d(tcp.position.x(), tcp.position.y(), other.aabb.center().z()), 0.0))
        return true;
    return false;
  }

  /// Pick `name` and set it on or into `target` (an object or a region).
  bool move_onto(const std::string& name, const std::string& target, bool inside) {
    // Into a drawer: open it first when it is shut ("open the top drawer and put the bowl inside" asks only In),
    // after moving the object out of where the drawer will slide.
    if (inside)
      if (auto js = env_.joint_state(target); js && js->slide && std::abs(js->value - js->open_value) > 0.03) {
        if (grasp(name)) place(name, staging_spot(name), 0.005, clearance() + 0.04);
        articulate(target, true);
      }
    // Flat and wider than the jaws (a plate): held by its rim it hangs
    // upright and lands on its edge; pushed along the table instead.
    if (const auto o = script_.object(name);
        !inside && o.aabb.extent().z() < 0.03 && std::min(o.aabb.extent().x(), o.aabb.extent().y()) > max_grasp_)
      return push(name, destination(name, target, inside).first);
    // Where it goes decides the grasp too (the palm must fit there); asked again
    // after the grasp, as the slot of a shared region follows the jaws' heading.
    const auto [xy0, release0] = destination(name, target, inside);
    if (!grasp(name, Eigen::Vector3d(xy0.x(), xy0.y(), release0))) return false;
    const auto [xy, release] = destination(name, target, inside);
    return place(name, xy, release, clearance() + 0.04);
  }

  /// Where the origin of `name` goes in or on `target`, and the height its base is let go at.
  std::pair<Eigen::Vector2d, double> destination(const std::string& name, const std::string& target, bool inside) {
    Eigen::Vector2d xy;
    double release;
    if (auto box = env_.region_box(target)) {
      const Eigen::Vector3d half = (box->rotation * box->half).cwiseAbs();
      xy = spot_for(*box, target, name);
      // Into a drawer: the part of it that is out of the cabinet, clear of the drawers above.
      if (auto js = env_.joint_state(target); inside && js && js->slide) {
        Eigen::Vector3d pull = js->axis * (js->open_value > js->closed_value ? 1.0 : -1.0);
        pull.z() = 0;
        if (pull.norm() > 1e-6) {
          pull.normalize();
          const double along = std::abs(pull.x()) * half.x() + std::abs(pull.y()) * half.y();
          const auto o = script_.object(name);
          const double radius = 0.5 * std::max(o.aabb.extent().x(), o.aabb.extent().y());
          xy += pull.head<2>() * std::max(0.0, along - 0.6 * radius);
        }
      }
      release = inside ? box->centre.z() - half.z() + 0.015 : box->centre.z() + half.z() + 0.012;
      if (inside) {
        // The palm (7 cm above the TCP, 13 cm long) must stay above the container's rim.
        const auto state = env_.state();
        for (const auto& other : state->objects)
          if (other.name != name && other.aabb.min.x() < xy.x() && other.aabb.max.x() > xy.x() && other.aabb.min.y() < xy.y() &&
              other.aabb.max.y() > xy.y() && other.aabb.max.z() < box->centre.z() + half.z() + 0.05)
            // Into a basket: let go with the fingertips just above the rim, so
            // it drops in without the fingers brushing the walls and from no
            // higher than that; its base no more than 2 cm below the rim (a
            // tall carton lowered deeper meets the slanted walls and tips the
            // basket). Into a drawer: the base just above the rim (lower, a
            // bowl in a drawer 6 cm open catches on the drawer above).
            release = env_.joint_state(other.name)
                          ? std::max(release, other.aabb.max.z() + 0.01)
                          : std::max({release, other.aabb.max.z() + 0.01 + hand_.tip_depth - std::max(grasp_height_, 0.0), other.aabb.max.z() - 0.02});
      }
    } else {
      const auto t = script_.object(target);
      xy = t.pose.position.head<2>();  // LIBERO's On compares origins
      release = inside ? t.aabb.min.z() + 0.03 : t.aabb.max.z() + 0.01;
    }
    return {xy, std::max(release, 0.005)};
  }

  /// Push `name` along the table until its origin is over `xy`: the closed
  /// fingertips behind it, in strokes of at most 12 cm that each aim again
  /// from where it went. Each stroke takes the first heading of the hand (the
  /// 20 cm palm along the push, across it, or between) and, failing those, a
  /// push up to 60 degrees off the line, whose palm meets nothing at either
  /// end (a plate 5 cm in front of the cabinet: pushed away from it first).
  bool push(const std::string& name, const Eigen::Vector2d& xy) {
    const double lift = clearance();
    for (int stroke = 0; stroke < 6; ++stroke) {
      const auto o = script_.object(name);
      const Eigen::Vector2d c = o.pose.position.head<2>(), d = xy - c;
      if (d.norm() < 0.01) break;
      const double radius = 0.5 * std::max(o.aabb.extent().x(), o.aabb.extent().y());
      const double z = o.aabb.min.z() + 0.008 + hand_.tip_depth;
      bool found = false;
      Eigen::Vector2d u, start, end;
      double yaw = 0.0;
      for (double off : {0.0, 0.5, -0.5, 1.0, -1.0}) {
        const double heading = std::atan2(d.y(), d.x()) + off;
        u = Eigen::Vector2d(std::cos(heading), std::sin(heading));
        for (double turn : {kPi / 2, 0.0, kPi / 4, -kPi / 4}) {
          yaw = heading + turn;
          // The fingers' depth along the push, whichever way the hand faces.
          const double behind = radius + 0.5 * (std::abs(std::cos(turn)) * hand_.finger_depth + std::abs(std::sin(turn)) * 2 * hand_.finger_thickness) + 0.004;
          start = c - u * behind;
          end = start + u * std::min(d.norm() / std::max(std::cos(off), 0.3), 0.12);
          if (!palm_blocked(name, {start.x(), start.y(), z}, yaw) && !palm_blocked(name, {end.x(), end.y(), z}, yaw)) {
            found = true;
            break;
          }
        }
        if (found) break;
      }
      if (!found) return false;
      const Eigen::Vector3d from = env_.end_effector().pose.position;
      script_.run({high_wp({from.x(), from.y(), std::max(from.z(), z + 0.06)}, 0, yaw), high_wp({start.x(), start.y(), z + 0.06}, 0, yaw),
                   wp({start.x(), start.y(), z}, 0, yaw, 0.5), wp({end.x(), end.y(), z}, 0, yaw, 0.3),
                   wp({end.x() - 0.02 * u.x(), end.y() - 0.02 * u.y(), z}, 0, yaw, 0.3),
                   wp({end.x() - 0.02 * u.x(), end.y() - 0.02 * u.y(), z + 0.06}, 0, yaw, 0.5)});
    }
    const Eigen::Vector3d now = env_.end_effector().pose.position;
    script_.run({high_wp({now.x(), now.y(), lift}, 0, Script::yaw_of(env_.end_effector().pose))});
    return true;
  }

  /// Lower the held object so its origin lands over `xy` (LIBERO's checks read
  /// origins), its base at `release_z`; open; retreat.
  bool place(const std::string& held, const Eigen::Vector2d& xy, double release_z, double lift) {
    const auto o = script_.object(held);
    const auto ee = env_.end_effector();
    const Eigen::Quaterniond q = ee.pose.orientation;  // as grasped: down at a yaw, or sideways
    // Where the TCP was above the object's base when it stood flat: a plate held by its rim hangs
    // tilted, and lowering by its tilted box would drop it from high up.
    const double tcp_above_base = std::max(grasp_height_, 0.0);
    const Eigen::Vector2d t = xy + grasp_offset_;
    double z = release_z + tcp_above_base;
    // Let go from higher (up to 6 cm) where the palm would meet a neighbour (the
    // pudding set beside the plate the mug now stands on).
    for (double raise = 0.0; raise < 0.06 && palm_blocked(held, Pose{{t.x(), t.y(), z}, q}); raise += 0.01) z += 0.01;

    if (std::getenv("PROBE_VERBOSE")) std::fprintf(stderr, "place %s: origin to %.3f %.3f, base at %.3f\n", held.c_str(), xy.x(), xy.y(), release_z);
    const double high = std::min(0.66, std::max(lift, z + 0.02));
    const Eigen::Vector3d there(t.x(), t.y(), z);
    // Let go and back off along the fingers (up, for a top-down hand), then up.
    const Eigen::Vector3d back = there + q * Eigen::Vector3d(0, 0, 0.09);
    return script_.run({high_wp({ee.pose.position.x(), ee.pose.position.y(), high}, 0, q, 1.0, z + 0.02),
                        high_wp({t.x(), t.y(), high}, 0, q, 1.0, z + 0.02), at_pose(there, q, 0, 0.4), at_pose(there, q, 1),
                        at_pose(back, q, 1, 0.5), at_pose({back.x(), back.y(), std::min(0.66, std::max(back.z(), z + 0.1))}, q, 1)});
  }

  /// A free spot on the front of the table (towards the camera) to set an object down for a while.
  Eigen::Vector2d staging_spot(const std::string& moving) {
    const auto state = env_.state();
    const Aabb ws = env_.workspace();
    Eigen::Vector2d best(0.25, 0.0);
    double best_d = -1.0;
    for (int i = 0; i <= (env_.arm() ? 16 : 4); ++i)
      for (int j = -6; j <= 6; ++j) {
        const Eigen::Vector2d p(ws.max.x() - 0.12 - 0.05 * i, 0.05 * j);
        if (std::abs(p.y()) > ws.max.y() - 0.12 || !comfortable(p)) continue;
        double d = 1e9;
        for (const auto& other : state->objects) {
          if (other.name == moving) continue;
          const Eigen::Vector2d q = p.cwiseMax(other.aabb.min.head<2>()).cwiseMin(other.aabb.max.head<2>());
          d = std::min(d, (q - p).norm());
        }
        if (d > best_d) best_d = d, best = p;
      }
    return best;
  }

  /// The k-th of n objects bound for one region goes to the k-th of n slots
  /// along its narrow axis (across the jaws if round); a lone object to the free spot.
  Eigen::Vector2d spot_for(const MujocoEnvironment::RegionBox& box, const std::string& region, const std::string& moving) {
    const auto& list = sharing_[region];
    if (list.size() < 2) return free_spot(box, moving);
    const std::size_t k = static_cast<std::size_t>(std::find(list.begin(), list.end(), moving) - list.begin());
    const Eigen::Vector3d half = (box.rotation * box.half).cwiseAbs();
    // Side by side along the object's narrow axis; round things across the
    // jaws, so the open fingers stay in the object's own slot and do not push
    // what stands in the next.
    const auto o = script_.object(moving);
    const Eigen::Vector3d across = env_.end_effector().pose.orientation * Eigen::Vector3d::UnitX();
    const bool along_x = std::abs(o.aabb.extent().x() - o.aabb.extent().y()) < 0.015 ? std::abs(across.x()) >= std::abs(across.y())
                                                                                     : o.aabb.extent().x() <= o.aabb.extent().y();
    const double t = 2.0 * (static_cast<double>(k) + 0.5) / static_cast<double>(list.size()) - 1.0;  // -0.5, 0.5 for two
    Eigen::Vector2d p = box.centre.head<2>();
    (along_x ? p.x() : p.y()) += 1.3 * t * (along_x ? half.x() : half.y());
    return p;
  }

  /// Where in a region's box to set an object: its centre, or when the object
  /// set there would meet another (a plate 14 cm wide on an 8 cm region beside
  /// a cream cheese box) or other things stand in the box, the point of its
  /// inner part with the most room.
  Eigen::Vector2d free_spot(const MujocoEnvironment::RegionBox& box, const std::string& moving) {
    const Eigen::Vector3d half = (box.rotation * box.half).cwiseAbs();
    const auto state = env_.state();
    const auto o = script_.object(moving);
    const Eigen::Vector2d lo = o.aabb.min.head<2>() - o.pose.position.head<2>(), hi = o.aabb.max.head<2>() - o.pose.position.head<2>();
    // Room at p: the smallest gap between the object's footprint there and another's box (negative: overlap).
    auto room = [&](const Eigen::Vector2d& p) {
      double r = 1.0;
      const double floor = box.centre.z() - half.z();
      for (const auto& other : state->objects) {
        // Only what stands at the height the object will (not the drawer below the one it goes into).
        if (other.name == moving || other.aabb.max.z() < floor + 0.005 || other.aabb.min.z() > floor + o.aabb.extent().z()) continue;
        const Eigen::Vector2d q = other.pose.position.head<2>();
        // What the box belongs to (a basket or drawer: its origin lies below it) holds the spot, not blocks it.
        if (other.aabb.contains(Eigen::Vector3d(p.x(), p.y(), other.aabb.center().z())) &&
            !(std::abs(q.x() - box.centre.x()) < half.x() && std::abs(q.y() - box.centre.y()) < half.y() &&
              other.pose.position.z() > box.centre.z() - half.z() - 0.02 && other.aabb.extent().norm() < 0.3))
          continue;
        const Eigen::Vector2d gap = (other.aabb.min.head<2>() - (p + hi)).cwiseMax((p + lo) - other.aabb.max.head<2>());
        r = std::min(r, gap.maxCoeff());
      }
      return r;
    };
    if (room(box.centre.head<2>()) >= 0.01) return box.centre.head<2>();
    Eigen::Vector2d best = box.centre.head<2>();
    double best_r = -1e9;
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        const Eigen::Vector2d p = box.centre.head<2>() + Eigen::Vector2d(0.6 * half.x() * i / 3, 0.6 * half.y() * j / 3);
        const double r = std::min(room(p), 0.03) - 0.01 * (p - box.centre.head<2>()).norm();
        if (r > best_r) best_r = r, best = p;
      }
    return best;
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
      // The hand (jaws closing vertically: its long side upright) sweeps the
      // space in front of the drawer: move what stands there out of the way first.
      const auto before = env_.state();
      for (const auto& other : before->objects) {
        // Things one hand can carry: small, and no fixture's part.
        if (other.name == part || other.aabb.extent().norm() > 0.25 || env_.joint_state(other.name)) continue;
        const Eigen::Vector3d oc = other.aabb.center();
        const double ahead = (oc - front).dot(dir), across = std::abs((oc - front).cross(dir).z());
        if (ahead > -0.01 && ahead < std::abs(js->open_value - js->value) + 0.16 && across < 0.12 && other.aabb.max.z() > front.z() - 0.11 &&
            other.aabb.min.z() < front.z() + 0.11 && other.name != name)
          if (grasp(other.name)) place(other.name, staging_spot(other.name), 0.005, clearance() + 0.04);
      }
      const double travel = std::abs(js->open_value - js->value) + 0.02;
      // A drawer opening away from the arm's base (the built-in cabinet, facing
      // the camera): the hand cannot point back at the arm from in front of it.
      // Hook the closed fingers, pointing down, into the gap behind the handle
      // bar and pull.
      if (const auto arm = env_.arm(); arm && dir.dot(front - arm->base.translation()) > 0) {
        const Eigen::Vector3d gap = front - dir * 0.033;
        const double bar_z = d_obj.aabb.min.z() + 0.6 * d_obj.aabb.extent().z();
        const double yaw = std::atan2(dir.y(), dir.x()) + kPi / 2;  // the palm across the pull
        const Eigen::Vector3d hook(gap.x(), gap.y(), bar_z), out = hook + dir * (travel - 0.007);
        return script_.run({wp({gap.x(), gap.y(), safe}, 0, yaw), wp(hook, 0, yaw, 0.5), wp(out, 0, yaw, 0.3),
                            wp({out.x(), out.y(), safe}, 0, yaw)});
      }
      // Pinch the handle bar from the front: fingers horizontal, jaws closing vertically.
      const Eigen::Quaterniond q = facing(dir);
      const Eigen::Vector3d bar = front - dir * 0.006;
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
                          w(bar + dir * (travel + 0.08), 1), w(bar + dir * (travel + 0.08) + Eigen::Vector3d(0, 0, safe - bar.z()), 1),
                          // Turn back to pointing down up here, clear of the cabinet.
                          wp(bar + dir * (travel + 0.08) + Eigen::Vector3d(0, 0, safe - bar.z()), 1)});
    }
    // Close: push the front back with the closed gripper, pointing down.
    // The palm narrow along the push, so it passes under the drawers above.
    const double travel = std::abs(js->value - js->closed_value) + 0.015;
    const Eigen::Vector3d start = front + dir * 0.03;
    const double yaw = std::atan2(dir.y(), dir.x());
    const double z = std::max(0.022, c.z() - 0.01);
    return script_.run({wp({start.x(), start.y(), safe}, 0, yaw), wp({start.x(), start.y(), z}, 0, yaw, 0.5),
                        wp(Eigen::Vector3d(start.x(), start.y(), z) - dir * (travel + 0.03), 0, yaw, 0.25),
                        wp({start.x() + dir.x() * 0.05, start.y() + dir.y() * 0.05, z}, 0, yaw, 0.5),
                        wp({start.x() + dir.x() * 0.05, start.y() + dir.y() * 0.05, safe}, 0, yaw)});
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
    // Near the knob's top: its lower part sits inside the stove's base.
    const Eigen::Vector3d at(c.x(), c.y(), k.aabb.max.z() - 0.004);
    std::vector<Waypoint> w{wp({at.x(), at.y(), safe}, 1, yaw0), wp(at, 1, yaw0, 0.4), wp(at, 0, yaw0)};
    for (int i = 1; i <= 6; ++i) w.push_back(wp(at, 0, yaw0 + delta * i / 6.0, 0.3));
    script_.run(w);  // the knob's inertia may stop the wrist early: let go wherever it stopped
    const Pose now = env_.end_effector().pose;
    const double yaw = Script::yaw_of(now);
    script_.run({wp(now.position, 1, yaw)});
    return script_.run({wp(now.position + Eigen::Vector3d(0, 0, 0.03), 1, yaw, 0.2), wp({at.x(), at.y(), safe}, 1, yaw)});
  }

  /// The part a region or item name stands for, for its box in the state.
  std::string js_part(const std::string& name) { return env_.part_of(name).value_or(""); }

  MujocoEnvironment& env_;
  Script script_;
  const GripperModel hand_ = MujocoEnvironment::gripper_model(env_.arm() ? "panda" : "floating");
  const double palm_above_tcp_ = hand_.finger_length - hand_.tip_depth;
  const double max_grasp_ = hand_.max_opening + (env_.arm() ? 0.004 : -0.012);  // the widest box the jaws close on (a moka pot: its box is wider than the body the Panda's pads meet)
  Eigen::Vector2d grasp_offset_ = Eigen::Vector2d::Zero();  // TCP minus the held object's origin, at the grasp
  double grasp_height_ = 0.0;                                // TCP above the held object's base, at the grasp
  std::map<std::string, std::vector<std::string>> sharing_;  // region -> the objects the goal sends there
};

}  // namespace vireskill::sim::scripted
