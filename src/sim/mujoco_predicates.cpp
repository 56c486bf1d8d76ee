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

auto MujocoEnvironment::Impl::libero_position(int item) const -> Eigen::Vector3d {
  const auto& it = layout.items[static_cast<std::size_t>(item)];
  const int body = mj_name2id(model, mjOBJ_BODY, it.body.c_str());
  const Eigen::Vector3d origin = to_vec(data->xpos + 3 * body);
  if (it.spec->kind != Kind::asset) return origin;
  return origin + to_mat(data->xmat + 9 * body) * it.spec->model->root.pos;
}

auto MujocoEnvironment::Impl::libero_joint_values(const std::string& name, const LiberoArticulation** rules) const
    -> std::vector<double> {
  std::vector<double> values;
  *rules = nullptr;
  auto value_of = [&](const std::string& joint) {
    const int j = mj_name2id(model, mjOBJ_JOINT, joint.c_str());
    if (j >= 0) values.push_back(data->qpos[model->jnt_qposadr[j]]);
  };
  if (const Region* r = region(name); r && !r->site.empty()) {
    const int t = name_index(r->target);
    if (t < 0) return values;
    const auto& it = layout.items[static_cast<std::size_t>(t)];
    if (it.spec->category->articulation) *rules = &*it.spec->category->articulation;
    if (auto site = it.spec->model->find_site(r->site))
      for (const AssetBody* b : site->path)
        for (const auto& j : b->joints) value_of(it.body + "_" + j.name);
    return values;
  }
  const int t = name_index(name);
  if (t < 0 || is_part(t)) return values;
  const auto& it = layout.items[static_cast<std::size_t>(t)];
  if (it.spec->kind != Kind::asset) return values;
  if (it.spec->category->articulation) *rules = &*it.spec->category->articulation;
  for (const auto* j : it.spec->model->joints()) value_of(it.body + "_" + j->name);
  return values;
}

// LIBERO's predicates (envs/predicates, envs/object_states; docs/sim.md):
//   On(a, b)         b an object: b's origin not above a's, a touches b, origins within 3 cm in xy;
//                    b a site region: a's origin within the site's xy box and between the site's
//                    top - 5 mm and top + 10 cm, and a touches the site's owner;
//                    b a table region: the same, on the zone LIBERO makes of its first range (7 mm
//                    half height, centred TaskSpec::zone_z from the table top); no contact asked.
//   In(a, site)      a's origin inside the site's box (its bottom lowered by 1 cm).
//   Open / Close     any / every joint of the region's bodies (or the object) past LIBERO's thresholds.
//   TurnOn / TurnOff any joint at or above the on range's minimum / every joint below the off range's maximum.
auto MujocoEnvironment::Impl::region_part(const Region& r) const -> int {
  const int t = name_index(r.target);
  if (t < 0 || r.site.empty()) return -1;
  const auto& it = layout.items[static_cast<std::size_t>(t)];
  auto site = it.spec->model->find_site(r.site);
  if (!site) return -1;
  for (auto b = site->path.rbegin(); b != site->path.rend(); ++b)
    for (const auto& j : (*b)->joints)
      for (std::size_t k = 0; k < it.spec->asset_joints.size(); ++k)
        if (it.spec->asset_joints[k] == j.name) return name_index(it.spec->drawers[k]);
  return -1;
}

auto MujocoEnvironment::Impl::libero_zone(const std::string& name) const -> std::optional<Zone> {
  const Region* r = region(name);
  if (!r) return std::nullopt;
  if (!r->site.empty()) {
    const int t = name_index(r->target);
    if (t < 0) return std::nullopt;
    const std::string site = layout.items[static_cast<std::size_t>(t)].body + "_" + r->site;
    const int sid = mj_name2id(model, mjOBJ_SITE, site.c_str());
    if (sid < 0) return std::nullopt;
    return Zone{to_vec(data->site_xpos + 3 * sid), to_mat(data->site_xmat + 9 * sid), to_vec(model->site_size + 3 * sid), t};
  }
  if (r->target != "table" || r->ranges.empty()) return std::nullopt;
  const auto& range = r->ranges.front();  // LIBERO's zone is its first range
  return Zone{Eigen::Vector3d((range[0] + range[2]) / 2, (range[1] + range[3]) / 2, spec->zone_z), Eigen::Matrix3d::Identity(),
              Eigen::Vector3d((range[2] - range[0]) / 2, (range[3] - range[1]) / 2, 0.007), -1};
}

auto MujocoEnvironment::Impl::evaluate_libero(const GoalNode& node, const Facts& f) const -> bool {
  const std::string& p = node.predicate;
  if (p == "Open" || p == "Close" || p == "TurnOn" || p == "TurnOff") {
    const LiberoArticulation* rules = nullptr;
    const auto values = libero_joint_values(node.args[0], &rules);
    if (!rules || values.empty()) return false;
    auto any = [&](auto test) { return std::any_of(values.begin(), values.end(), test); };
    auto all = [&](auto test) { return std::all_of(values.begin(), values.end(), test); };
    if (p == "Open") return any([&](double q) { return rules->is_open(q); });
    if (p == "Close") return all([&](double q) { return rules->is_closed(q); });
    if (p == "TurnOn") return any([&](double q) { return rules->is_on(q); });
    return all([&](double q) { return rules->is_off(q); });
  }
  const int a = name_index(node.args[0]);
  if (a < 0 || is_part(a)) return false;
  const Eigen::Vector3d pa = libero_position(a);
  if (p == "Up") return pa.z() >= 0.1;  // LIBERO: z >= 1.0 m, its table tops at 0.9 m
  if (node.args.size() < 2) return false;
  const std::string& target = node.args[1];
  const std::optional<Zone> zone = libero_zone(target);
  const bool touches_owner = [&] {
    if (!zone) return false;
    return zone->owner < 0 || touching(f.contacts, a, zone->owner);  // a table zone asks for no contact
  }();
  if (p == "On") {
    if (zone) {
      // LIBERO rotates the offset by the site's matrix; R^T is the world-to-site map
      // (the same for the half-turn yaws its files use).
      const Eigen::Vector3d d = zone->rotation.transpose() * (pa - zone->centre);
      return d.z() > zone->half.z() - 0.005 && d.z() < zone->half.z() + 0.10 && std::abs(d.x()) < zone->half.x() &&
             std::abs(d.y()) < zone->half.y() && touches_owner;
    }
    const int b = name_index(target);
    if (b < 0 || is_part(b)) return false;
    const Eigen::Vector3d pb = libero_position(b);
    return pb.z() <= pa.z() && touching(f.contacts, a, b) && (pa.head<2>() - pb.head<2>()).norm() < 0.03;
  }
  if (p == "In") {
    if (zone) {
      const Eigen::Vector3d half = (zone->rotation * zone->half).cwiseAbs();
      Eigen::Vector3d lo = zone->centre - half;
      const Eigen::Vector3d hi = zone->centre + half;
      lo.z() -= 0.01;
      return (pa.array() > lo.array()).all() && (pa.array() < hi.array()).all();
    }
    // An object as the container: inside its box (LIBERO's objects have no such test of their own).
    const int b = name_index(target);
    if (b < 0) return false;
    return f.boxes[static_cast<std::size_t>(b)].contains(pa) && touching(f.contacts, a, b);
  }
  return false;
}

auto MujocoEnvironment::Impl::evaluate(const GoalNode& node, const Facts& f) const -> bool {
  if (node.op == GoalNode::Op::leaf && spec->libero_semantics) return evaluate_libero(node, f);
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
  ee.gripper_opening = std::clamp((ql + qr) / (2 * travel()), 0.0, 1.0);
  const int h = held(f);
  if (h >= 0) ee.holding = names[static_cast<std::size_t>(h)];
  return ee;
}

}  // namespace vireskill::sim
