// MujocoEnvironment::Impl: geometry of named things, contacts, stepping and recorded frames.
#include "sim/mujoco_world.hpp"

namespace vireskill::sim {

auto MujocoEnvironment::Impl::geom_aabb(int g) const -> Aabb {
  const Eigen::Vector3d c = to_vec(data->geom_xpos + 3 * g);
  const Eigen::Matrix3d r = to_mat(data->geom_xmat + 9 * g);
  const mjtNum* s = model->geom_size + 3 * g;
  Eigen::Vector3d half;
  switch (model->geom_type[g]) {
    case mjGEOM_BOX: half = {s[0], s[1], s[2]}; break;
    case mjGEOM_CYLINDER: case mjGEOM_CAPSULE: half = {s[0], s[0], s[1] + (model->geom_type[g] == mjGEOM_CAPSULE ? s[0] : 0)}; break;
    case mjGEOM_SPHERE: half = {s[0], s[0], s[0]}; break;
    default: half = Eigen::Vector3d::Constant(model->geom_rbound[g]); break;
  }
  const Eigen::Vector3d e = r.cwiseAbs() * half;
  return {c - e, c + e};
}

auto MujocoEnvironment::Impl::aabb_of(int idx) const -> Aabb {
  Aabb box{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
           Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
  for (int g = 0; g < model->ngeom; ++g) {
    if (!geom_collides(g)) continue;
    if (belongs(geom_item(g), idx)) box = box.merged(geom_aabb(g));
  }
  return box;
}

auto MujocoEnvironment::Impl::articulation(int idx) const -> int {
  if (idx < 0 || is_part(idx)) return idx;
  for (std::size_t i = layout.items.size(); i < names.size(); ++i)
    if (name_owner[i] == idx) return static_cast<int>(i);
  return -1;
}

auto MujocoEnvironment::Impl::public_names() const -> std::vector<std::string> {
  std::vector<std::string> out;
  for (const auto& n : names)
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  return out;
}

auto MujocoEnvironment::Impl::contacts() const -> ContactFacts {
  ContactFacts f;
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    if (c.dist > 0.002) continue;  // within the margin, not touching
    const int a = geom_item(c.geom1), b = geom_item(c.geom2);
    const int ba = model->geom_bodyid[c.geom1], bb = model->geom_bodyid[c.geom2];
    f.touching.insert({a, b});
    f.touching.insert({b, a});
    if (ba == finger_left_body) f.on_left.insert(b);
    if (bb == finger_left_body) f.on_left.insert(a);
    if (ba == finger_right_body) f.on_right.insert(b);
    if (bb == finger_right_body) f.on_right.insert(a);
  }
  return f;
}

auto MujocoEnvironment::Impl::robot_contacts() const -> std::string {
  std::string out;
  auto geom_name = [&](int g) {
    const char* n = mj_id2name(model, mjOBJ_GEOM, g);
    return std::string(n ? n : "geom " + std::to_string(g));
  };
  auto item_name = [&](int g) {
    const int item = geom_item(g);
    return item >= 0 ? names[static_cast<std::size_t>(item)] : item == kTableItem ? std::string("table") : geom_name(g);
  };
  // The arm's geoms belong to no item; the hand's are the gripper's.
  auto robot = [&](int g) {
    const int item = geom_item(g);
    return item == kGripperItem || (item < 0 && item != kTableItem && geom_name(g).rfind("panda_", 0) == 0);
  };
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    if (c.dist > 0.002 || robot(c.geom1) == robot(c.geom2)) continue;
    const int mine = robot(c.geom1) ? c.geom1 : c.geom2, other = mine == c.geom1 ? c.geom2 : c.geom1;
    const std::string pair = geom_name(mine) + " on " + item_name(other);
    if (out.find(pair) == std::string::npos) out += (out.empty() ? ", touching: " : ", ") + pair;  // once per pair
  }
  return out;
}

auto MujocoEnvironment::Impl::step_once() -> void {
  // The arm's gravity (and Coriolis) torques are cancelled, as a real Panda's
  // controller does, so the servos only track.
  for (int dof : arm_dof) data->qfrc_applied[dof] = data->qfrc_bias[dof];
  checked(data, [&] { mj_step(model, data); });
  world_changed();
  // Buttons register a press when pushed most of the way, like real ones.
  for (std::size_t i = layout.items.size(); i < names.size(); ++i) {
    const auto kind = layout.items[static_cast<std::size_t>(name_owner[i])].spec->kind;
    if (kind == Kind::button && joint_value(static_cast<int>(i)) < 0.7 * name_open_value[i]) pressed_latch[i] = true;
  }
  // Collisions: the gripper pressing on the table or a fixture, or its palm on
  // anything. Fingers squeezing or pushing movable objects, or working an
  // articulated part (a knob turned, a handle pulled), is manipulation.
  // The force is low-passed over ~20 ms, as a wrist force sensor would be,
  // so single-step impact spikes of light parts do not count.
  double step_force = 0.0;
  std::string step_with;
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    const bool g1 = geom_item(c.geom1) == kGripperItem, g2 = geom_item(c.geom2) == kGripperItem;
    if (g1 == g2) continue;
    const int gripper_geom = g1 ? c.geom1 : c.geom2;
    const int other = geom_item(g1 ? c.geom2 : c.geom1);
    const bool palm = model->geom_bodyid[gripper_geom] == palm_body;
    if (!palm && other >= 0 && (is_movable(other) || is_part(other))) continue;
    mjtNum force[6];
    mj_contactForce(model, data, i, force);
    step_force += std::abs(force[0]);
    if (step_with.empty()) step_with = other >= 0 ? names[static_cast<std::size_t>(other)] : other == kTableItem ? "table" : "scene";
  }
  const double alpha = std::min(1.0, model->opt.timestep / 0.02);
  filtered_gripper_force += alpha * (step_force - filtered_gripper_force);
  if (filtered_gripper_force > max_gripper_force) {
    max_gripper_force = filtered_gripper_force;
    collision_with = step_with;
  }
  update_lamp_colour();
  if (render_ready && frames_wanted && options.frame_rate_hz > 0 && data->time + 1e-9 >= next_frame_time) {
    record_frame();
    next_frame_time += 1.0 / options.frame_rate_hz;
  }
}

auto MujocoEnvironment::Impl::update_lamp_colour() -> void {
  world_changed();
  for (std::size_t k = 0; k < layout.parts.size(); ++k) {
    const auto& owner = layout.items[static_cast<std::size_t>(layout.parts[k].owner)];
    if (owner.spec->kind != Kind::lamp) continue;
    const int shade = mj_name2id(model, mjOBJ_GEOM, (owner.body + "_shade").c_str());
    const bool on = joint_value(static_cast<int>(layout.items.size() + k)) > 0.0;
    const float rgb[3] = {on ? 1.0f : 0.35f, on ? 0.92f : 0.35f, on ? 0.45f : 0.33f};
    for (int c = 0; c < 3; ++c) model->geom_rgba[4 * shade + c] = rgb[c];
  }
}

auto MujocoEnvironment::Impl::record_frame() -> void {
  auto record = [&](std::string_view camera) {
    auto f = recorded_frame(camera, options.record_perception);
    if (!f) return;
    f->step_index = current_step;
    frames.push_back(std::move(*f));
  };
  record("front");
  if (options.wrist_camera) record("wrist");
}

}  // namespace vireskill::sim
