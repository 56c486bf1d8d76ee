// MujocoEnvironment::Impl: the facts goal predicates are decided on, and the predicates.
#include "sim/mujoco_world.hpp"

namespace vireskill::sim {

auto MujocoEnvironment::Impl::facts() const -> Facts {
  Facts f;
  f.contacts = contacts();
  f.held = held(f.contacts);
  for (std::size_t i = 0; i < names.size(); ++i) f.boxes.push_back(aabb_of(static_cast<int>(i)));
  return f;
}

auto MujocoEnvironment::Impl::in_region(const Eigen::Vector3d& p, const Region& r) const -> bool {
  Eigen::Vector2d local = p.head<2>();
  if (r.target != "table") {
    const int t = name_index(r.target);
    if (t < 0) return false;
    const int body = body_of(t);
    const Eigen::Matrix3d rot = to_mat(data->xmat + 9 * body);
    local = (rot.transpose() * (p - to_vec(data->xpos + 3 * body))).head<2>();
  }
  for (const auto& range : r.ranges)
    if (local.x() >= range[0] - 0.01 && local.x() <= range[2] + 0.01 && local.y() >= range[1] - 0.01 &&
        local.y() <= range[3] + 0.01)
      return true;
  return false;
}

auto MujocoEnvironment::Impl::evaluate(const GoalNode& node, const Facts& f) const -> bool {
  switch (node.op) {
    case GoalNode::Op::all:
      return std::all_of(node.children.begin(), node.children.end(), [&](const GoalNode& c) { return evaluate(c, f); });
    case GoalNode::Op::any:
      return std::any_of(node.children.begin(), node.children.end(), [&](const GoalNode& c) { return evaluate(c, f); });
    case GoalNode::Op::negate: return !evaluate(node.children.front(), f);
    case GoalNode::Op::leaf: break;
  }
  const std::string& p = node.predicate;
  const int a = name_index(node.args[0]);
  const int b = node.args.size() > 1 ? name_index(node.args[1]) : -1;
  const bool b_is_table = node.args.size() > 1 && node.args[1] == "table";
  if (a < 0) return false;
  const Aabb& A = f.boxes[static_cast<std::size_t>(a)];
  const Eigen::Vector3d ca = A.center();
  const bool free_a = f.held != a;
  if (p == "Grasped") return f.held == a;
  if (p == "Lifted") return A.min.z() > initial_min_z[static_cast<std::size_t>(a)] + 0.05;
  if (p == "Open" || p == "Close" || p == "Pressed" || p == "TurnOn" || p == "TurnOff") {
    const int part = articulation(a);
    if (part < 0) return false;
    if (p == "Open") return joint_value(part) >= 0.6 * name_open_value[static_cast<std::size_t>(part)];
    if (p == "Close") return joint_value(part) <= 0.015;
    if (p == "Pressed") return pressed_latch[static_cast<std::size_t>(part)];
    return (joint_value(part) > 0.0) == (p == "TurnOn");
  }
  if (p == "InRegion") {
    const Region* r = region(node.args[1]);
    return r && free_a && in_region(ca, *r);
  }
  if (b_is_table && p == "On") return free_a && A.min.z() < 0.02 && touching(f.contacts, a, kTableItem);
  if (b < 0) return false;
  const Aabb& B = f.boxes[static_cast<std::size_t>(b)];
  const Eigen::Vector3d cb = B.center();
  auto inside_xy = [&](double margin) {
    return ca.x() >= B.min.x() - margin && ca.x() <= B.max.x() + margin && ca.y() >= B.min.y() - margin &&
           ca.y() <= B.max.y() + margin;
  };
  const bool same_surface = std::abs(A.min.z() - B.min.z()) < 0.03;
  if (p == "On") return free_a && touching(f.contacts, a, b) && inside_xy(0.0) && A.min.z() > B.max.z() - 0.035;
  // In: centred over the container with its base between the container's floor and rim.
  if (p == "In") return free_a && inside_xy(-0.005) && A.min.z() >= B.min.z() - 0.01 && A.min.z() <= B.max.z() - 0.005;
  if (p == "NextTo") {
    const double gx = std::max({0.0, B.min.x() - A.max.x(), A.min.x() - B.max.x()});
    const double gy = std::max({0.0, B.min.y() - A.max.y(), A.min.y() - B.max.y()});
    return free_a && same_surface && std::hypot(gx, gy) < 0.06;
  }
  if (p == "LeftOf") return free_a && same_surface && ca.y() < B.min.y() && std::abs(ca.x() - cb.x()) < 0.2;
  if (p == "RightOf") return free_a && same_surface && ca.y() > B.max.y() && std::abs(ca.x() - cb.x()) < 0.2;
  if (p == "InFrontOf") return free_a && same_surface && ca.x() > B.max.x() && std::abs(ca.y() - cb.y()) < 0.2;
  if (p == "Behind") return free_a && same_surface && ca.x() < B.min.x() && std::abs(ca.y() - cb.y()) < 0.2;
  return false;
}

auto MujocoEnvironment::Impl::end_effector(const ContactFacts& f) const -> EndEffectorState {
  EndEffectorState ee;
  ee.pose.position = to_vec(data->xpos + 3 * palm_body);
  const mjtNum* q = data->xquat + 4 * palm_body;
  ee.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  const double ql = data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_left_slide")]];
  const double qr = data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_right_slide")]];
  ee.gripper_opening = std::clamp((ql + qr) / (2 * kFingerTravel), 0.0, 1.0);
  const int h = held(f);
  if (h >= 0) ee.holding = names[static_cast<std::size_t>(h)];
  return ee;
}

}  // namespace vireskill::sim
