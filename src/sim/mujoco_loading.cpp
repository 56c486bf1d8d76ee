// MujocoEnvironment::Impl: a task spec becomes a MuJoCo model and data; the name registry.
#include "sim/mujoco_world.hpp"

namespace vireskill::sim {

auto MujocoEnvironment::Impl::free_model() -> void {
  if (render_ready) {
    detail::CurrentGl current(gl.get());
    mjr_freeContext(&render_context);
    mjv_freeScene(&scene);
    render_ready = false;
  }
  if (data) mj_deleteData(data);
  if (model) mj_deleteModel(model);
  data = nullptr;
  model = nullptr;
}

auto MujocoEnvironment::Impl::build_geom_items() -> void {
  item_of_geom.assign(static_cast<std::size_t>(model->ngeom), -1);
  for (int g = 0; g < model->ngeom; ++g) {
    int it = -1;
    if (model->geom_bodyid[g] == 0) {
      const char* nm = mj_id2name(model, mjOBJ_GEOM, g);
      it = nm && std::strcmp(nm, "table") == 0 ? kTableItem : -1;
    } else {
      it = body_name[static_cast<std::size_t>(model->geom_bodyid[g])];
    }
    item_of_geom[static_cast<std::size_t>(g)] = it;
  }
}

auto MujocoEnvironment::Impl::load(const TaskSpec& task_spec, std::uint64_t seed) -> Result<SceneInfo> {
  // "auto": what the task says it runs on; the Panda when it says nothing.
  const std::string& robot = options.robot == "auto" ? task_spec.robot : options.robot;
  SceneOptions so{options.image_width, options.image_height, options.timestep,
                  robot == "floating" ? RobotKind::floating : RobotKind::panda};
  // The layout points into the spec: own it first, on the heap, so the pointers stay valid.
  auto owned = std::make_unique<const TaskSpec>(task_spec);
  auto built = build_scene(*owned, seed, so);
  if (!built) return built.error();
  free_model();
  spec = std::move(owned);
  layout = std::move(*built);

  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "vireskill_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(layout.xml.size())) != 0)
    return make_error(ErrorCode::internal, "sim: could not stage the scene in MuJoCo's VFS");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], layout.xml.data(), layout.xml.size());
  char error[1000] = "";
  mjVFS* staged = vfs.get();
  char* error_text = error;
  mjModel* loaded = nullptr;
  auto failed = mujoco_call([&] { loaded = mj_loadXML(file, staged, error_text, sizeof(error)); });
  mj_deleteVFS(vfs.get());
  if (failed) return make_error(ErrorCode::environment_error, "sim: MuJoCo failed loading the scene: " + *failed);
  model = loaded;
  if (!model) return make_error(ErrorCode::internal, std::string("sim: MuJoCo rejected the scene: ") + error);
  checked(nullptr, [&] { data = mj_makeData(model); });
  world_changed();

  // Registry of names: items, then their parts.
  names.clear();
  name_owner.clear();
  name_joint.clear();
  name_open_value.clear();
  body_name.assign(static_cast<std::size_t>(model->nbody), -1);
  for (const auto& it : layout.items) {
    names.push_back(it.spec->name);
    name_owner.push_back(-1);
    const int body = mj_name2id(model, mjOBJ_BODY, it.body.c_str());
    const int jnt = mj_name2id(model, mjOBJ_JOINT, (it.body + "_free").c_str());
    name_joint.push_back(jnt);
    name_open_value.push_back(0.0);
    body_name[static_cast<std::size_t>(body)] = static_cast<int>(names.size()) - 1;
  }
  for (const auto& p : layout.parts) {
    names.push_back(p.name);
    name_owner.push_back(p.owner);
    name_joint.push_back(mj_name2id(model, mjOBJ_JOINT, p.joint.c_str()));
    name_open_value.push_back(p.open_value);
  }
  // Bodies inherit the name of their nearest named ancestor; parts override.
  for (int b = 1; b < model->nbody; ++b)
    if (body_name[static_cast<std::size_t>(b)] < 0) body_name[static_cast<std::size_t>(b)] = body_name[static_cast<std::size_t>(model->body_parentid[b])];
  for (std::size_t k = 0; k < layout.parts.size(); ++k) {
    const int body = mj_name2id(model, mjOBJ_BODY, layout.parts[k].body.c_str());
    body_name[static_cast<std::size_t>(body)] = static_cast<int>(layout.items.size() + k);
  }
  palm_body = mj_name2id(model, mjOBJ_BODY, "palm");
  finger_left_body = mj_name2id(model, mjOBJ_BODY, "finger_left");
  finger_right_body = mj_name2id(model, mjOBJ_BODY, "finger_right");
  for (int b : {palm_body, finger_left_body, finger_right_body}) body_name[static_cast<std::size_t>(b)] = kGripperItem;
  build_geom_items();
  arm.reset();
  arm_qpos.clear();
  arm_dof.clear();
  arm_act.clear();
  if (so.robot == RobotKind::panda) {
    arm = RobotModel::panda();
    for (int i = 1; i <= arm->dof(); ++i) {
      const int j = mj_name2id(model, mjOBJ_JOINT, ("panda_joint" + std::to_string(i)).c_str());
      arm_qpos.push_back(model->jnt_qposadr[j]);
      arm_dof.push_back(model->jnt_dofadr[j]);
      arm_act.push_back(mj_name2id(model, mjOBJ_ACTUATOR, ("panda_act" + std::to_string(i)).c_str()));
    }
    // The whole arm is the gripper for contacts and masks: what it touches, it touched.
    for (int b = 1; b < model->nbody; ++b) {
      const char* nm = mj_id2name(model, mjOBJ_BODY, b);
      if (nm && std::strncmp(nm, "panda_", 6) == 0) body_name[static_cast<std::size_t>(b)] = kGripperItem;
    }
    build_geom_items();
    arm_base = Eigen::Isometry3d::Identity();
    arm_base.translation() = panda_mount(*spec);
    mocap_id = -1;
  } else {
    mocap_id = model->body_mocapid[mj_name2id(model, mjOBJ_BODY, "ee_target")];
  }
  act_left = mj_name2id(model, mjOBJ_ACTUATOR, "finger_left_act");
  act_right = mj_name2id(model, mjOBJ_ACTUATOR, "finger_right_act");

  // Initial articulations: the lamp switch starts in its spec's state.
  for (std::size_t k = 0; k < layout.parts.size(); ++k) {
    const auto& spec_item = *layout.items[static_cast<std::size_t>(layout.parts[k].owner)].spec;
    if (spec_item.kind == Kind::lamp) {
      const int j = name_joint[layout.items.size() + k];
      data->qpos[model->jnt_qposadr[j]] = spec_item.initially_on ? 0.3 : -0.3;
    }
  }
  for (const auto& [part, value] : task_spec.joints) {
    const int idx = articulation(name_index(part));
    const int j = idx >= 0 ? name_joint[static_cast<std::size_t>(idx)] : -1;
    if (j < 0) return make_error(ErrorCode::parse_error, "task: init_joints: '" + part + "' is not a drawer, button or switch");
    if (value < model->jnt_range[2 * j] || value > model->jnt_range[2 * j + 1])
      return make_error(ErrorCode::parse_error, "task: init_joints: '" + part + "' value outside its joint range");
    data->qpos[model->jnt_qposadr[j]] = value;
  }
  pressed_latch.assign(names.size(), false);
  gripper_command = 1.0;
  data->ctrl[act_left] = data->ctrl[act_right] = travel();
  data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_left_slide")]] = travel();
  data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_right_slide")]] = travel();
  if (has_arm()) {
    // LIBERO's start: its home pose, the palm where it puts the TCP.
    arm_q = arm->home();
    for (int i = 0; i < arm->dof(); ++i) data->qpos[arm_qpos[static_cast<std::size_t>(i)]] = arm_q[i];
    target = tool_for_model_tcp(arm->forward(arm_q), arm_base);
  } else {
    target.position = Eigen::Vector3d(0.1, 0, 0.35);
    target.orientation = Eigen::Quaterniond::Identity();
  }
  apply_target();
  checked(data, [&] {
    mj_forward(model, data);
    // Let objects settle onto their supports before the clock starts.
    for (int i = 0; i < 150; ++i) mj_step(model, data);
  });
  data->time = 0.0;
  pressed_latch.assign(names.size(), false);
  filtered_gripper_force = 0.0;
  initial_min_z.assign(names.size(), 0.0);
  for (std::size_t i = 0; i < names.size(); ++i) initial_min_z[i] = aabb_of(static_cast<int>(i)).min.z();

  frames.clear();
  next_frame_time = 0.0;
  current_step = -1;
  update_lamp_colour();
  if (options.rendering) {
    detail::CurrentGl current(gl.get());
    checked(data, [&] {
      mjv_defaultScene(&scene);
      mjv_makeScene(model, &scene, 2000);
      mjv_defaultOption(&vis_option);
      mjr_defaultContext(&render_context);
      mjr_makeContext(model, &render_context, mjFONTSCALE_100);
      mjr_setBuffer(mjFB_OFFSCREEN, &render_context);
    });
    if (render_context.currentBuffer != mjFB_OFFSCREEN)
      return make_error(ErrorCode::environment_error, "sim: the GL context has no offscreen framebuffer");
    render_ready = true;
  }
  SceneInfo info;
  info.object_names = public_names();
  info.workspace = workspace();
  return info;
}

auto MujocoEnvironment::Impl::apply_target() -> void {
  data->ctrl[act_left] = data->ctrl[act_right] = gripper_command * travel();
  const auto q = target.orientation.normalized();
  if (has_arm()) {
    // The servos track the IK of the palm's target, warm from the last
    // solution; a target the arm cannot reach keeps the last one (the
    // waypoint then ends stalled).
    IkOptions o;
    o.restarts = 0;
    o.max_iterations = 30;
    auto solved = arm->inverse(model_tcp_for_tool(Pose{target.position, q}, arm_base), arm_q, o);
    apply_joints(solved ? *solved : arm_q);
    return;
  }
  for (int k = 0; k < 3; ++k) data->mocap_pos[3 * mocap_id + k] = target.position[k];
  data->mocap_quat[4 * mocap_id + 0] = q.w();
  data->mocap_quat[4 * mocap_id + 1] = q.x();
  data->mocap_quat[4 * mocap_id + 2] = q.y();
  data->mocap_quat[4 * mocap_id + 3] = q.z();
}

auto MujocoEnvironment::Impl::apply_joints(const Eigen::VectorXd& q) -> void {
  data->ctrl[act_left] = data->ctrl[act_right] = gripper_command * travel();
  arm_q = q;
  for (int i = 0; i < arm->dof(); ++i) data->ctrl[arm_act[static_cast<std::size_t>(i)]] = arm_q[i];
}

auto MujocoEnvironment::Impl::arm_solve(const Pose& goal) const -> std::optional<Eigen::VectorXd> {
  const Pose tcp = model_tcp_for_tool(goal, arm_base);
  IkOptions o;
  o.restarts = 0;
  o.max_iterations = 150;
  for (const Eigen::VectorXd& seed : {arm_q, arm->home()})
    if (auto q = arm->inverse(tcp, seed, o); q && !arm->self_collision(*q)) return *q;
  // Random starts land anywhere in joint space: of those that solve, the one
  // the arm is nearest to moves it least (and sweeps least of the scene).
  std::optional<Eigen::VectorXd> best;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::uint64_t k = 0; k < 12; ++k) {
    o.restarts = 3;
    o.seed = k + 1;
    auto q = arm->inverse(tcp, arm_q, o);
    if (!q || arm->self_collision(*q)) continue;
    const double d = (*q - arm_q).cwiseAbs().maxCoeff();
    if (d < best_d) best_d = d, best = *q;
  }
  return best;
}

auto MujocoEnvironment::Impl::arm_path(const Pose& start, const Pose& goal, int steps, double speed_scale,
                                       bool* straight_line) const -> std::vector<Eigen::VectorXd> {
  const double dt = model->opt.timestep;
  const Eigen::VectorXd max_step = arm->velocity_limits() * (speed_scale * dt);
  std::vector<Eigen::VectorXd> path;
  IkOptions o;
  o.restarts = 0;
  o.max_iterations = 30;
  // Tight: a step's joint change is compared with what the joint may move in
  // 2 ms (under a milliradian at low speed), which the default tolerances'
  // jitter alone would exceed.
  o.position_tolerance = 1e-5;
  o.orientation_tolerance = 1e-4;
  // Along the straight line through IK, warm from step to step. Where the
  // hand's speed asks a joint for more than its limit (a reach far out, the
  // elbow nearly straight), the line is slowed down to what the joints allow
  // rather than left: a joint-space move sweeps the hand off the planned path.
  // Only a jump no slowing fixes (an IK branch change, a joint limit) or a
  // pose IK does not reach is not continuous.
  constexpr double kMaxSlowdown = 8.0;
  bool straight = false;
  for (int attempt = 0; attempt < 3; ++attempt) {
    path.clear();
    path.reserve(static_cast<std::size_t>(steps));
    Eigen::VectorXd q = arm_q;
    double worst = 0.0;  // the largest joint step over its limit
    bool solved = true;
    for (int k = 1; k <= steps && solved; ++k) {
      const double u = static_cast<double>(k) / steps;
      const Pose p{start.position + u * (goal.position - start.position), start.orientation.slerp(u, goal.orientation)};
      auto next = arm->inverse(model_tcp_for_tool(p, arm_base), q, o);
      solved = next.ok();
      if (!solved) break;
      worst = std::max(worst, ((*next - q).array().abs() / max_step.array()).maxCoeff());
      if (worst > kMaxSlowdown) break;
      path.push_back(q = *next);
    }
    straight = solved && worst <= 1.0;
    if (straight || !solved || worst > kMaxSlowdown) break;
    steps = static_cast<int>(std::ceil(steps * worst * 1.1));
  }
  if (straight_line) *straight_line = straight;
  if (straight) return path;
  // Not along the line (a wrist turn through a singularity, a reach past a
  // joint limit): a joint-space move, timed by the slowest joint.
  const auto end = arm_solve(goal);
  if (!end) return {};
  const Eigen::VectorXd delta = *end - arm_q;
  const int n = std::max(steps, static_cast<int>(std::ceil((delta.cwiseAbs().array() / (0.5 * max_step.array())).maxCoeff())));
  path.clear();
  for (int k = 1; k <= n; ++k) {
    // Smooth at both ends (zero speed at start and stop), as a servo's profile.
    const double u = static_cast<double>(k) / n, s = u * u * (3.0 - 2.0 * u);
    path.push_back(arm_q + s * delta);
  }
  return path;
}

}  // namespace vireskill::sim
