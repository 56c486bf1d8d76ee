// MujocoEnvironment: the Environment API over the world's units (sim/mujoco_world.hpp).
#include "sim/mujoco_world.hpp"
#include "vireskill/sim/libero.hpp"

namespace vireskill::sim {

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d p = rotation.transpose() * (world - position);
  if (p.z() >= -1e-6) return std::nullopt;  // the camera looks along its -z
  const double f = 0.5 * height / std::tan(0.5 * fovy_degrees * 3.14159265358979323846 / 180.0);
  const double depth = -p.z();
  return Eigen::Vector2d(0.5 * width + f * p.x() / depth, 0.5 * height - f * p.y() / depth);
}


// ---------------------------------------------------------------------------

MujocoEnvironment::MujocoEnvironment(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MujocoEnvironment::~MujocoEnvironment() = default;

Result<std::unique_ptr<MujocoEnvironment>> MujocoEnvironment::create(MujocoEnvironmentOptions options) {
  if (options.image_width < 16 || options.image_height < 16 || options.image_width > 2048 || options.image_height > 2048)
    return make_error(ErrorCode::invalid_argument, "sim: image size must lie in [16, 2048] pixels");
  if (options.robot != "auto" && options.robot != "floating" && options.robot != "panda")
    return make_error(ErrorCode::invalid_argument,
                      "sim: robot must be \"auto\", \"floating\" or \"panda\", not '" + printable(options.robot, 40) + "'");
  if (!(options.frame_rate_hz >= 0.0) || options.frame_rate_hz > 200.0)
    return make_error(ErrorCode::invalid_argument, "sim: frame_rate_hz must lie in [0, 200]");
  if (!(options.timestep > 0.0) || options.timestep > 0.01)
    return make_error(ErrorCode::invalid_argument, "sim: timestep must lie in (0, 0.01] s");
  if (!(options.max_linear_speed > 0.0) || !(options.max_angular_speed > 0.0) || !(options.reach_tolerance > 0.0) ||
      !(options.settle_time >= 0.0) || !(options.gripper_time >= 0.0) || !(options.collision_force > 0.0))
    return make_error(ErrorCode::invalid_argument, "sim: speeds, tolerances and times must be positive");
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  if (impl->options.rendering) {
    auto gl = GlContext::create();
    if (!gl) return gl.error();
    impl->gl = std::move(*gl);
    log(LogLevel::debug, "sim.gl", "headless GL backend: " + impl->gl->backend());
  }
  return std::unique_ptr<MujocoEnvironment>(new MujocoEnvironment(std::move(impl)));
}

Result<SceneInfo> MujocoEnvironment::reset(const Task& task, std::uint64_t seed) {
  if (auto it = task.metadata.find("task_json"); it != task.metadata.end()) {
    auto def = parse_task(it->second);
    if (!def) return def.error();
    return reset(*def, seed);
  }
  if (auto it = task.metadata.find("task_file"); it != task.metadata.end()) {
    auto def = load_task_file(it->second);
    if (!def) return def.error();
    return reset(*def, seed);
  }
  if (task.id.empty()) return make_error(ErrorCode::invalid_argument, "sim: the task has no id");
  // The suite is read once per environment; later resets look ids up in memory.
  if (!impl_->suite_cache) {
    auto suite = load_task_sources(impl_->options.tasks_directory, impl_->options.libero_directory);
    if (!suite) return suite.error();
    impl_->suite_cache = std::move(*suite);
  }
  for (const auto& def : *impl_->suite_cache)
    if (def.task.id == task.id) return reset(def, seed);
  // Say where the world looked, and what it would need for a task from LIBERO's files.
  const auto& o = impl_->options;
  std::string looked = "the built-in suite";
  if (!o.tasks_directory.empty()) looked += ", the tasks directory '" + o.tasks_directory + "'";
  if (!o.libero_directory.empty()) looked += ", LIBERO's files in '" + o.libero_directory + "'";
  std::string hint;
  if (task.metadata.count("libero_source") && o.libero_directory.empty())
    hint = "; it comes from LIBERO's task files: give the world the same directory "
           "(MujocoEnvironmentOptions::libero_directory, Python MujocoEnvironment(libero_directory=...), CLI --libero)";
  return make_error(ErrorCode::not_found, "sim: no task '" + task.id + "' in " + looked + hint);
}

Result<SceneInfo> MujocoEnvironment::reset(const TaskDefinition& definition, std::uint64_t seed) {
  auto spec = parse_task_spec(definition.source_json);
  if (!spec) return spec.error();
  try {
    return impl_->load(*spec, seed);
  } catch (const MujocoFailure& e) {
    impl_->free_model();
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
}

GripperModel MujocoEnvironment::gripper_model(std::string_view robot) {
  // Matches the MJCF in scene.cpp: finger boxes 2.2 x 1.2 x 9 cm reaching 2 cm
  // below the TCP, the palm (4.4 x 13.2 x 2.8 cm) on top of them; the Panda's
  // palm (6 x 20 x 5.6 cm) starts 4.7 cm above the TCP.
  GripperModel g;
  const bool panda = robot != "floating";
  g.palm_half_extents = panda ? Eigen::Vector3d(0.03, 0.1, 0.028) : Eigen::Vector3d(0.022, 0.066, 0.014);
  g.finger_length = panda ? 0.067 : 0.09;
  g.tip_depth = 0.02;
  g.finger_thickness = 0.012;
  g.finger_depth = 0.022;
  g.max_opening = 2.0 * finger_travel(panda ? RobotKind::panda : RobotKind::floating);
  return g;
}

std::vector<std::string> MujocoEnvironment::object_names() const { return impl_->public_names(); }
Aabb MujocoEnvironment::workspace() const { return impl_->workspace(); }

Result<ObjectObservation> MujocoEnvironment::detect(std::string_view name) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: detect() before reset()");
  const int idx = impl_->name_index(name);
  if (idx < 0) return make_error(ErrorCode::not_found, "sim: no object named '" + std::string(name) + "'");
  auto keep = [&](int geom) { return geom >= 0 && impl_->belongs(impl_->geom_item(geom), idx); };
  PointCloud points;
  if (impl_->use_ground_truth()) {
    points = impl_->ground_truth(keep);
  } else {
    try {
      auto cloud = impl_->observe(keep);
      if (!cloud) return cloud.error();
      points = std::move(*cloud);
    } catch (const MujocoFailure& e) {
      return make_error(ErrorCode::environment_error, std::string("sim: rendering failed: ") + e.what());
    }
  }
  if (points.empty())
    return make_error(ErrorCode::not_found, "sim: '" + std::string(name) + "' is not visible from the cameras");
  return observation_of(std::string(name), std::move(points));
}

PointCloud MujocoEnvironment::scene_points() {
  if (!impl_->model) return {};
  auto keep = [&](int geom) {
    const int it = impl_->geom_item(geom);
    return it >= 0 || it == kTableItem;
  };
  PointCloud raw;
  if (impl_->use_ground_truth()) {
    raw = impl_->ground_truth([&](int g) { return impl_->geom_item(g) >= 0; });
  } else {
    try {
      auto cloud = impl_->observe(keep);
      if (!cloud) {
        log(LogLevel::warning, "sim.perception", cloud.error().describe());
        return {};
      }
      raw = std::move(*cloud);
    } catch (const MujocoFailure& e) {
      log(LogLevel::warning, "sim.perception", e.what());
      return {};
    }
  }
  // One point per 1 cm voxel keeps collision checking cheap; keep the first seen.
  PointCloud out;
  std::unordered_map<std::int64_t, bool> seen;
  const Aabb ws = workspace();
  for (std::size_t i = 0; i < raw.points.size(); ++i) {
    const Eigen::Vector3d& p = raw.points[i];
    if (!ws.contains(p, 0.01)) continue;
    const auto key = (static_cast<std::int64_t>(std::floor(p.x() * 100)) + 1000) * 4000000 +
                     (static_cast<std::int64_t>(std::floor(p.y() * 100)) + 1000) * 2000 +
                     (static_cast<std::int64_t>(std::floor(p.z() * 100)) + 1000);
    if (!seen.emplace(key, true).second) continue;
    out.points.push_back(p);
    out.normals.push_back(raw.normals[i]);
  }
  return out;
}

EndEffectorState MujocoEnvironment::end_effector() const {
  if (!impl_->model) return {};
  return impl_->end_effector(impl_->contacts());
}

Result<FollowReport> MujocoEnvironment::follow(const Trajectory& trajectory, int step_index) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: follow() before reset()");
  const Aabb ws = workspace();
  if (auto ok = check_waypoints(trajectory, ws, "sim"); !ok) return ok.error();
  FollowReport report;
  s.current_step = step_index;
  const double dt = s.model->opt.timestep;
  try {
    for (const auto& w : trajectory.waypoints) {
      s.max_gripper_force = 0.0;
      const Pose start = s.target;
      const Eigen::Quaterniond goal_q = w.pose.orientation.normalized();
      const double distance = (w.pose.position - start.position).norm();
      const double angle = start.orientation.angularDistance(goal_q);
      const double duration = std::max({distance / (s.options.max_linear_speed * w.speed_scale),
                                        angle / (s.options.max_angular_speed * w.speed_scale), dt});
      int steps = static_cast<int>(std::ceil(duration / dt));
      // The arm: servo targets per step (a straight line where IK allows it,
      // else a joint-space move); none when the goal is out of its reach.
      std::vector<Eigen::VectorXd> joint_path;
      bool reachable = true;
      if (s.has_arm()) {
        bool straight = true;
        joint_path = s.arm_path(start, Pose{w.pose.position, goal_q}, steps, w.speed_scale, &straight);
        reachable = !joint_path.empty();
        if (reachable && !straight && log_enabled(LogLevel::debug))
          log(LogLevel::debug, "sim.follow", "waypoint " + std::to_string(&w - trajectory.waypoints.data()) +
                                                 ": a joint-space move (the straight line through IK is not continuous)");
        steps = static_cast<int>(joint_path.size());
        if (!reachable) log(LogLevel::info, "sim.follow", "the arm cannot reach waypoint " + std::to_string(&w - trajectory.waypoints.data()) + " (" +
                                                     std::to_string(w.pose.position.x()) + ", " + std::to_string(w.pose.position.y()) +
                                                     ", " + std::to_string(w.pose.position.z()) + ")");
      }
      for (int k = 1; k <= steps; ++k) {
        if (s.has_arm()) {
          s.apply_joints(joint_path[static_cast<std::size_t>(k - 1)]);
        } else {
          const double u = static_cast<double>(k) / steps;
          s.target.position = start.position + u * (w.pose.position - start.position);
          s.target.orientation = start.orientation.slerp(u, goal_q);
          s.apply_target();
        }
        s.step_once();
      }
      if (reachable) {
        s.target.position = w.pose.position;
        s.target.orientation = goal_q;
        s.apply_target();
      }
      auto error = [&] {
        return (to_vec(s.data->xpos + 3 * s.palm_body) - w.pose.position).norm();
      };
      const int settle_steps = static_cast<int>(s.options.settle_time / dt);
      for (int k = 0; k < settle_steps && error() > 0.3 * s.options.reach_tolerance; ++k) s.step_once();
      if (std::abs(w.gripper - s.gripper_command) > 1e-9) {
        s.gripper_command = w.gripper;
        s.apply_target();
        const int grip_steps = static_cast<int>(s.options.gripper_time / dt);
        for (int k = 0; k < grip_steps; ++k) s.step_once();
      }
      const WaypointOutcome outcome = s.max_gripper_force > s.options.collision_force ? WaypointOutcome::collided
                                      : error() > s.options.reach_tolerance            ? WaypointOutcome::stalled
                                                                                      : WaypointOutcome::reached;
      if (outcome == WaypointOutcome::stalled && log_enabled(LogLevel::info))
        log(LogLevel::info, "sim.follow", "stalled " + std::to_string(std::lround(1000 * error())) + " mm short of waypoint " +
                                              std::to_string(&w - trajectory.waypoints.data()) +
                                              (s.max_gripper_force > 0 ? ", pressing on " + s.collision_with + " (" +
                                                                             std::to_string(std::lround(s.max_gripper_force)) + " N)"
                                                                       : std::string()) +
                                              s.robot_contacts());
      report.outcomes.push_back(outcome);
      if (outcome == WaypointOutcome::collided) {
        log(LogLevel::info, "sim.follow",
            "gripper collided with " + s.collision_with + " (" + std::to_string(s.max_gripper_force) + " N)");
        report.completed = false;
        break;
      }
    }
    // Where the motion ended, seen: perception-grounded reflection checks
    // each step at its end, which the periodic frames may miss.
    if (s.render_ready && s.frames_wanted && s.options.frame_rate_hz > 0 && s.options.record_perception) s.record_frame();
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  if (s.data->warning[mjWARN_BADQACC].number > 0) {
    s.data->warning[mjWARN_BADQACC].number = 0;
    return make_error(ErrorCode::environment_error, "sim: the physics became unstable");
  }
  return report;
}

std::optional<MujocoEnvironment::ArmState> MujocoEnvironment::arm() const {
  const auto& s = *impl_;
  if (!s.model || !s.has_arm()) return std::nullopt;
  ArmState a;
  a.model = &*s.arm;
  a.base = s.arm_base;
  a.joints.resize(s.arm->dof());
  for (int i = 0; i < s.arm->dof(); ++i) a.joints[i] = s.data->qpos[s.arm_qpos[static_cast<std::size_t>(i)]];
  return a;
}

std::optional<ArmReading> MujocoEnvironment::arm_reading() const {
  auto a = arm();
  if (!a) return std::nullopt;
  ArmReading r;
  r.joints.assign(a->joints.data(), a->joints.data() + a->joints.size());
  r.base.position = a->base.translation();
  r.base.orientation = Eigen::Quaterniond(a->base.rotation());
  return r;
}

std::vector<Frame> MujocoEnvironment::frames() const { return impl_->frames; }
std::size_t MujocoEnvironment::frame_count() const { return impl_->frames.size(); }

bool MujocoEnvironment::success() {
  if (!impl_->model) return false;
  return impl_->evaluate(impl_->spec->goal, impl_->facts());
}

void MujocoEnvironment::set_frame_recording(bool wanted) { impl_->frames_wanted = wanted; }

std::optional<Sensors> MujocoEnvironment::sensors() const {
  const auto& o = impl_->options;
  const bool frames = o.rendering && o.frame_rate_hz > 0;
  return Sensors{frames, frames && o.record_perception, true};
}

std::optional<SceneState> MujocoEnvironment::state() const {
  const auto& s = *impl_;
  if (!s.model) return std::nullopt;
  const auto f = s.facts();
  SceneState st;
  for (std::size_t i = 0; i < s.names.size(); ++i) {
    if (s.is_part(static_cast<int>(i)) && s.names[i] == s.names[static_cast<std::size_t>(s.name_owner[i])]) {
      st.joints[s.names[i]] = s.joint_value(static_cast<int>(i));
      continue;  // a button's cap: reported as the button
    }
    SceneState::Object o;
    o.name = s.names[i];
    const int body = s.body_of(static_cast<int>(i));
    o.pose.position = to_vec(s.data->xpos + 3 * body);
    const mjtNum* q = s.data->xquat + 4 * body;
    o.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    o.aabb = f.boxes[i];
    st.objects.push_back(std::move(o));
    if (s.is_part(static_cast<int>(i))) st.joints[s.names[i]] = s.joint_value(static_cast<int>(i));
  }
  auto label = [&](int n) -> std::string {
    if (n >= 0) return s.names[static_cast<std::size_t>(n)];
    if (n == kTableItem) return "table";
    if (n == kGripperItem) return "gripper";
    return "";
  };
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& [a, b] : f.contacts.touching) {
    const auto la = label(a), lb = label(b);
    if (la.empty() || lb.empty() || la >= lb) continue;
    pairs.insert({la, lb});
  }
  st.contacts.assign(pairs.begin(), pairs.end());
  if (f.held >= 0) st.held = s.names[static_cast<std::size_t>(f.held)];
  // Every node of the goal: leaves, their negations and conjunctions, and the whole goal.
  std::function<void(const GoalNode&)> walk = [&](const GoalNode& n) {
    st.predicates[describe(n)] = s.evaluate(n, f);
    for (const auto& c : n.children) walk(c);
  };
  walk(s.spec->goal);
  st.end_effector = s.end_effector(f.contacts);
  return st;
}

Result<void> MujocoEnvironment::idle(double seconds) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: idle() before reset()");
  if (!(seconds >= 0.0) || seconds > 600.0) return make_error(ErrorCode::invalid_argument, "sim: idle seconds must lie in [0, 600]");
  try {
    const int steps = static_cast<int>(std::ceil(seconds / impl_->model->opt.timestep));
    for (int k = 0; k < steps; ++k) impl_->step_once();
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  return ok();
}

Result<void> MujocoEnvironment::set_object_pose(std::string_view name, const Pose& pose) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: set_object_pose() before reset()");
  if (!pose.is_finite() || pose.orientation.norm() < 0.5) return make_error(ErrorCode::invalid_argument, "sim: bad pose");
  const int idx = s.name_index(name);
  if (idx < 0) return make_error(ErrorCode::not_found, "sim: no object named '" + std::string(name) + "'");
  if (!s.is_movable(idx)) return make_error(ErrorCode::unsupported, "sim: '" + std::string(name) + "' is a fixture");
  const int j = s.name_joint[static_cast<std::size_t>(idx)];
  mjtNum* q = s.data->qpos + s.model->jnt_qposadr[j];
  const auto o = pose.orientation.normalized();
  const mjtNum values[7] = {pose.position.x(), pose.position.y(), pose.position.z(), o.w(), o.x(), o.y(), o.z()};
  std::copy(values, values + 7, q);
  std::fill_n(s.data->qvel + s.model->jnt_dofadr[j], 6, 0.0);
  try {
    checked(s.data, [&] { mj_forward(s.model, s.data); });
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  s.world_changed();
  return ok();
}

Result<void> MujocoEnvironment::set_joint(std::string_view name, double value) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: set_joint() before reset()");
  const int idx = s.articulation(s.name_index(name));
  if (s.name_index(name) < 0) return make_error(ErrorCode::not_found, "sim: no part named '" + std::string(name) + "'");
  if (idx < 0) return make_error(ErrorCode::unsupported, "sim: '" + std::string(name) + "' has no joint");
  const int j = s.name_joint[static_cast<std::size_t>(idx)];
  const double lo = s.model->jnt_range[2 * j], hi = s.model->jnt_range[2 * j + 1];
  if (!std::isfinite(value) || value < lo || value > hi)
    return make_error(ErrorCode::out_of_range, "sim: '" + std::string(name) + "' joint range is [" + std::to_string(lo) +
                                                   ", " + std::to_string(hi) + "]");
  s.data->qpos[s.model->jnt_qposadr[j]] = value;
  s.data->qvel[s.model->jnt_dofadr[j]] = 0.0;
  try {
    checked(s.data, [&] { mj_forward(s.model, s.data); });
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  s.world_changed();
  return ok();
}

Result<RenderedView> MujocoEnvironment::render(std::string_view camera, bool segmentation) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: render() before reset()");
  try {
    return impl_->render_view(camera, segmentation);
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: rendering failed: ") + e.what());
  }
}

Result<Frame> MujocoEnvironment::perception_frame(std::string_view camera) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: perception_frame() before reset()");
  if (!impl_->render_ready) return make_error(ErrorCode::unsupported, "sim: rendering is off");
  try {
    return impl_->recorded_frame(camera, true);
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: rendering failed: ") + e.what());
  }
}

std::optional<std::string> MujocoEnvironment::owner_of(std::string_view part) const {
  const auto& s = *impl_;
  if (!s.model) return std::nullopt;
  const int idx = s.name_index(part);
  if (idx < 0 || !s.is_part(idx)) return std::nullopt;
  return s.names[static_cast<std::size_t>(s.name_owner[static_cast<std::size_t>(idx)])];
}

Result<CameraModel> MujocoEnvironment::camera(std::string_view camera) const {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: camera() before reset()");
  return impl_->camera_model(camera);
}

std::vector<std::string> MujocoEnvironment::goal_predicates() const {
  std::vector<std::string> out;
  if (!impl_->spec) return out;
  std::vector<const GoalNode*> leaves;
  collect_leaves(impl_->spec->goal, leaves);
  for (const auto* l : leaves) out.push_back(describe(*l));
  return out;
}

double MujocoEnvironment::sim_time() const { return impl_->data ? impl_->data->time : 0.0; }
const std::string& MujocoEnvironment::scene_xml() const { return impl_->layout.xml; }

Result<MujocoEnvironment::RegionBox> MujocoEnvironment::region_box(std::string_view name) const {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: region_box() before reset()");
  auto zone = impl_->libero_zone(std::string(name));
  if (!zone) return make_error(ErrorCode::not_found, "sim: no box region '" + std::string(name) + "' in this task");
  return RegionBox{zone->centre, zone->rotation, zone->half};
}

std::optional<std::string> MujocoEnvironment::part_of(std::string_view name) const {
  const auto& s = *impl_;
  if (!s.model) return std::nullopt;
  int idx = -1;
  if (const auto* r = s.region(std::string(name)); r && !r->site.empty()) {
    idx = s.region_part(*r);
  } else {
    idx = s.articulation(s.name_index(name));
  }
  if (idx < 0) return std::nullopt;
  return s.names[static_cast<std::size_t>(idx)];
}

Result<MujocoEnvironment::JointState> MujocoEnvironment::joint_state(std::string_view name) const {
  const auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: joint_state() before reset()");
  const auto part = part_of(name);
  const int idx = part ? s.name_index(*part) : -1;
  const int j = idx >= 0 ? s.name_joint[static_cast<std::size_t>(idx)] : -1;
  if (j < 0 || (s.model->jnt_type[j] != mjJNT_SLIDE && s.model->jnt_type[j] != mjJNT_HINGE))
    return make_error(ErrorCode::not_found, "sim: '" + std::string(name) + "' is no articulated part");
  JointState js;
  js.axis = to_vec(s.data->xaxis + 3 * j);
  js.anchor = to_vec(s.data->xanchor + 3 * j);
  js.value = s.data->qpos[s.model->jnt_qposadr[j]];
  js.lower = s.model->jnt_range[2 * j];
  js.upper = s.model->jnt_range[2 * j + 1];
  js.slide = s.model->jnt_type[j] == mjJNT_SLIDE;
  js.open_value = s.name_open_value[static_cast<std::size_t>(idx)];
  const auto& owner = *s.layout.items[static_cast<std::size_t>(s.name_owner[static_cast<std::size_t>(idx)])].spec;
  if (owner.kind == detail::Kind::asset && owner.category->articulation) {
    const auto& art = *owner.category->articulation;
    auto mid = [](const std::pair<double, double>& r) { return 0.5 * (r.first + r.second); };
    if (art.open) js.open_value = mid(*art.open);
    else if (art.turn_on) js.open_value = mid(*art.turn_on);
    if (art.close) js.closed_value = art.close_above ? art.close->second : art.close->first;
    else if (art.turn_off) js.closed_value = art.turn_off_below ? art.turn_off->first : art.turn_off->second;
  }
  return js;
}

}  // namespace vireskill::sim
