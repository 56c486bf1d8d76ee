#include "vireskill/bridge/bridge_environment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "vireskill/core/log.hpp"
#include "vireskill/motion/arm_planner.hpp"

namespace vireskill::bridge {
namespace {

constexpr const char* kSource = "bridge";
/// rad: a larger change of any joint between two points is a jump (an IK branch change), not a motion.
constexpr double kMaxJointStep = 0.3;

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

Eigen::Isometry3d isometry(const Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = p.orientation.normalized().toRotationMatrix();
  t.translation() = p.position;
  return t;
}

/// Segment indices (1-based) of `image` whose label is `name` or one of its parts.
std::vector<bool> segments_of(const CameraImage& image, std::string_view name) {
  std::vector<bool> keep(image.labels.size() + 1, false);
  for (std::size_t k = 0; k < image.labels.size(); ++k) {
    const std::string* label = &image.labels[k];
    // A part's part counts too; a cycle in the host's map ends the walk.
    for (int depth = 0; depth < 8 && label; ++depth) {
      if (*label == name) {
        keep[k + 1] = true;
        break;
      }
      auto owner = image.part_of.find(*label);
      label = owner == image.part_of.end() ? nullptr : &owner->second;
    }
  }
  return keep;
}

}  // namespace

Eigen::Vector3d lift_pixel(const CameraImage& image, int row, int col, double depth_m) {
  const CameraIntrinsics& k = image.intrinsics;
  const Eigen::Vector3d optical((col - k.cx) / k.fx * depth_m, (row - k.cy) / k.fy * depth_m, depth_m);
  return image.optical_pose.position + image.optical_pose.orientation.normalized() * optical;
}

Frame frame_of(const CameraImage& image, int step_index, double timestamp) {
  Frame f;
  f.width = image.width;
  f.height = image.height;
  f.rgb = image.rgb;
  f.timestamp = timestamp;
  f.step_index = step_index;
  f.depth_mm = image.depth_mm;
  f.segments = image.segments;
  f.segment_labels = image.labels;
  if (f.segment_labels.size() > 255) f.segment_labels.resize(255);
  if (image.intrinsics.fy > 0 && image.height > 0) {
    // Frame's camera is OpenGL's: x right, y up, looking along -z; the
    // optical frame is x right, y down, looking along +z.
    const Eigen::Matrix3d optical = image.optical_pose.orientation.normalized().toRotationMatrix();
    FrameCamera cam;
    cam.position = image.optical_pose.position;
    cam.rotation.col(0) = optical.col(0);
    cam.rotation.col(1) = -optical.col(1);
    cam.rotation.col(2) = -optical.col(2);
    cam.fovy_degrees = 2.0 * std::atan(0.5 * image.height / image.intrinsics.fy) * 180.0 / 3.14159265358979323846;
    f.camera = cam;
  }
  return f;
}

Result<void> validate(const BridgeOptions& o) {
  auto bad = [](const std::string& field, const std::string& why) {
    return make_error(ErrorCode::invalid_argument, "bridge: options." + field + " " + why);
  };
  if (!o.workspace.valid() || (o.workspace.extent().array() <= 0).any()) return bad("workspace", "must be a non-empty box");
  for (auto [name, v] : {std::pair{"max_data_age", o.max_data_age}, {"motion_timeout", o.motion_timeout},
                         {"gripper_timeout", o.gripper_timeout}, {"max_linear_speed", o.max_linear_speed},
                         {"max_angular_speed", o.max_angular_speed}, {"reach_tolerance", o.reach_tolerance}})
    if (!positive(v)) return bad(name, "must be finite and > 0, not " + std::to_string(v));
  if (!o.arm_base.is_finite() || std::abs(o.arm_base.orientation.norm() - 1.0) > 1e-3)
    return bad("arm_base", "must be a finite pose with a unit quaternion");
  if (o.arm && !o.joint_names.empty() && static_cast<int>(o.joint_names.size()) != o.arm->dof())
    return bad("joint_names", "names " + std::to_string(o.joint_names.size()) + " joints; the arm model has " +
                                  std::to_string(o.arm->dof()));
  if (!o.arm && !o.joint_names.empty()) return bad("joint_names", "needs an arm model");
  return {};
}

struct BridgeEnvironment::Impl {
  std::shared_ptr<RobotLink> link;
  BridgeOptions options;
  std::vector<std::string> names;
  Aabb workspace;
  std::vector<std::string> joint_names;  // the controller's, in the model's order
  std::vector<Frame> frames;
  bool recording = true;
  double reset_time = 0.0;
  RobotState last_robot;
  bool have_robot = false;
  /// The gripper's last command (-1 after a reset: unknown, the first motion's is sent).
  double gripper_command = -1.0;
  bool warned_principal_point = false;
  bool frames_current = false;  // a frame was recorded since the robot last moved
  // What perception gave since the robot last moved, for at most
  // max_data_age: programs ask for the same objects many times per step.
  std::map<std::string, ObjectObservation, std::less<>> seen;
  std::optional<PointCloud> seen_scene;
  double seen_at = -1.0;
  void forget_seen() {
    seen.clear();
    seen_scene.reset();
    seen_at = -1.0;
  }
  bool seen_fresh() {
    if (seen_at < 0 || link->now() - seen_at > options.max_data_age) {
      forget_seen();
      return false;
    }
    return true;
  }
  Task task;

  Result<RobotState> robot() {
    auto r = link->robot(options.max_data_age);
    if (r) last_robot = *r, have_robot = true;
    return r;
  }

  /// The model's joints from a reading (by name: a controller may list more joints, in any order).
  Result<Eigen::VectorXd> arm_joints(const RobotState& state) const {
    Eigen::VectorXd q(static_cast<Eigen::Index>(joint_names.size()));
    for (std::size_t i = 0; i < joint_names.size(); ++i) {
      auto it = std::find(state.joint_names.begin(), state.joint_names.end(), joint_names[i]);
      if (it == state.joint_names.end() || static_cast<std::size_t>(it - state.joint_names.begin()) >= state.joint_positions.size())
        return make_error(ErrorCode::environment_error, "bridge: the robot's joint readings have no '" + joint_names[i] + "'");
      q[static_cast<Eigen::Index>(i)] = state.joint_positions[static_cast<std::size_t>(it - state.joint_names.begin())];
    }
    return q;
  }

  void record(int step) {
    if (!recording || options.max_frames == 0) return;
    auto images = link->cameras(options.max_data_age);
    if (!images) {
      log(LogLevel::warning, kSource, "no frame recorded: " + images.error().message);
      return;
    }
    for (const CameraImage& image : *images) {
      if (!warned_principal_point &&
          (std::abs(image.intrinsics.cx - 0.5 * (image.width - 1)) > 2.0 || std::abs(image.intrinsics.cy - 0.5 * (image.height - 1)) > 2.0)) {
        warned_principal_point = true;
        log(LogLevel::warning, kSource, "camera '" + image.camera + "': principal point off the image centre; frames given to reflection assume it centred");
      }
      if (frames.size() >= options.max_frames) frames.erase(frames.begin() + 1);
      frames.push_back(frame_of(image, step, image.stamp - reset_time));
    }
  }

  /// Seconds a motion from `a` to `b` takes at speed scale `s` (the MuJoCo world's timing).
  double motion_time(const Pose& a, const Pose& b, double s) const {
    const double d = (b.position - a.position).norm();
    const double angle = a.orientation.normalized().angularDistance(b.orientation.normalized());
    return std::max({d / (options.max_linear_speed * s), angle / (options.max_angular_speed * s), 0.02});
  }

  /// The joint goal for waypoints [first, last] from joints `q` (left at its end).
  Result<JointTrajectoryGoal> joint_goal(const Trajectory& trajectory, std::size_t first, std::size_t last, Eigen::VectorXd& q) const;
};

BridgeEnvironment::BridgeEnvironment(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
BridgeEnvironment::~BridgeEnvironment() = default;

Result<std::unique_ptr<BridgeEnvironment>> BridgeEnvironment::create(std::shared_ptr<RobotLink> link, BridgeOptions options) {
  if (!link) return make_error(ErrorCode::invalid_argument, "bridge: no robot link");
  if (auto ok = validate(options); !ok) return ok.error();
  auto impl = std::make_unique<Impl>();
  impl->link = std::move(link);
  impl->names = options.object_names;
  impl->workspace = options.workspace;
  if (options.arm) impl->joint_names = options.joint_names.empty() ? options.arm->joint_names() : options.joint_names;
  impl->options = std::move(options);
  return std::unique_ptr<BridgeEnvironment>(new BridgeEnvironment(std::move(impl)));
}

Result<SceneInfo> BridgeEnvironment::reset(const Task& task, std::uint64_t seed) {
  auto& s = *impl_;
  auto info = s.link->reset_scene(task, seed);
  if (!info) return info.error();
  s.task = task;
  s.names = info->object_names.empty() ? s.options.object_names : info->object_names;
  s.workspace = info->workspace.valid() && (info->workspace.extent().array() > 0).all() ? info->workspace : s.options.workspace;
  s.frames.clear();
  s.frames_current = false;
  s.forget_seen();
  s.reset_time = s.link->now();
  auto robot = s.robot();
  if (!robot) return robot.error();
  s.gripper_command = -1.0;
  if (s.options.arm) {
    auto base = s.link->arm_base();
    if (!base) return base.error();
    if (*base) s.options.arm_base = **base;
  }
  if (s.names.empty())
    return make_error(ErrorCode::invalid_argument, "bridge: the scene names no objects (the reset named none and options.object_names is empty)");
  return SceneInfo{s.names, s.workspace};
}

std::vector<std::string> BridgeEnvironment::object_names() const { return impl_->names; }
Aabb BridgeEnvironment::workspace() const { return impl_->workspace; }

Result<ObjectObservation> BridgeEnvironment::detect(std::string_view name) {
  auto& s = *impl_;
  if (std::find(s.names.begin(), s.names.end(), name) == s.names.end())
    return make_error(ErrorCode::not_found, "bridge: no object named '" + std::string(name) + "'");
  if (s.seen_fresh())
    if (auto it = s.seen.find(name); it != s.seen.end()) return it->second;
  auto images = s.link->cameras(s.options.max_data_age);
  if (!images) return images.error();
  PointCloud points;
  for (const CameraImage& image : *images) {
    const auto keep = segments_of(image, name);
    auto cloud = lift_pixels(image, [&](int k) { return k > 0 && static_cast<std::size_t>(k) < keep.size() && keep[static_cast<std::size_t>(k)]; });
    points.points.insert(points.points.end(), cloud.points.begin(), cloud.points.end());
    points.normals.insert(points.normals.end(), cloud.normals.begin(), cloud.normals.end());
  }
  if (points.empty())
    return make_error(ErrorCode::not_found, "bridge: '" + std::string(name) + "' is not visible from the cameras");
  auto obs = observation_of(std::string(name), std::move(points));
  if (s.seen_at < 0) s.seen_at = images->front().stamp;
  s.seen.emplace(std::string(name), obs);
  return obs;
}

PointCloud BridgeEnvironment::scene_points() {
  auto& s = *impl_;
  if (s.seen_fresh() && s.seen_scene) return *s.seen_scene;
  auto images = s.link->cameras(s.options.max_data_age);
  if (!images) {
    log(LogLevel::warning, kSource, "no scene points: " + images.error().message);
    return {};
  }
  PointCloud out;
  std::unordered_set<std::int64_t> seen;
  for (const CameraImage& image : *images) {
    int robot = -1;
    for (std::size_t k = 0; k < image.labels.size(); ++k)
      if (image.labels[k] == Frame::kRobotSegmentLabel) robot = static_cast<int>(k) + 1;
    auto cloud = lift_pixels(image, [&](int k) { return k != robot; });
    // One point per 1 cm voxel keeps collision checking cheap; keep the first seen.
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      const Eigen::Vector3d& p = cloud.points[i];
      if (!s.workspace.contains(p, 0.01)) continue;
      const auto key = (static_cast<std::int64_t>(std::floor(p.x() * 100)) + 1000) * 4000000 +
                       (static_cast<std::int64_t>(std::floor(p.y() * 100)) + 1000) * 2000 +
                       (static_cast<std::int64_t>(std::floor(p.z() * 100)) + 1000);
      if (!seen.insert(key).second) continue;
      out.points.push_back(p);
      out.normals.push_back(cloud.normals[i]);
    }
  }
  if (s.seen_at < 0 && !images->empty()) s.seen_at = images->front().stamp;
  s.seen_scene = out;
  return out;
}

EndEffectorState BridgeEnvironment::end_effector() const {
  auto& s = *impl_;
  auto r = s.link->robot(s.options.max_data_age);
  if (r) {
    s.last_robot = *r;
    s.have_robot = true;
  } else {
    log(LogLevel::warning, kSource, "end effector: " + r.error().message + " (the last reading is used)");
  }
  EndEffectorState e;
  if (!s.have_robot) return e;
  e.pose = s.last_robot.tool;
  e.gripper_opening = s.last_robot.gripper_opening;
  return e;
}

namespace {

/// The waypoints of `t` in runs that each end where the gripper acts: the
/// world moves to a waypoint, then changes the gripper when the waypoint's
/// command differs from the one before it (the MuJoCo world's order).
std::vector<std::pair<std::size_t, std::size_t>> gripper_runs(const Trajectory& t, double command) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // [first, last]
  std::size_t first = 0;
  for (std::size_t i = 0; i < t.waypoints.size(); ++i) {
    if (std::abs(t.waypoints[i].gripper - command) > 1e-9) {
      runs.emplace_back(first, i);
      first = i + 1;
      command = t.waypoints[i].gripper;
    }
  }
  if (first < t.waypoints.size()) runs.emplace_back(first, t.waypoints.size() - 1);
  return runs;
}

}  // namespace

Result<JointTrajectoryGoal> BridgeEnvironment::Impl::joint_goal(const Trajectory& trajectory, std::size_t first, std::size_t last,
                                                               Eigen::VectorXd& q) const {
  const RobotModel& arm = *options.arm;
  const Eigen::Isometry3d mount = isometry(options.arm_base);
  const Eigen::VectorXd vmax = arm.velocity_limits();
  JointTrajectoryGoal goal;
  goal.joint_names = joint_names;
  Pose at = tool_for_model_tcp(arm.forward(q), mount);
  double t = 0.0;
  // Tight: the controller's forward kinematics should give back the waypoint
  // itself (the MuJoCo world's own line following uses the same tolerances).
  IkOptions warm;
  warm.restarts = 0;
  warm.max_iterations = 60;
  warm.position_tolerance = 1e-5;
  warm.orientation_tolerance = 1e-4;
  auto solve = [&](const Pose& p, const Eigen::VectorXd& from) -> Result<Eigen::VectorXd> {
    const Pose tcp = model_tcp_for_tool(p, mount);
    auto next = arm.inverse(tcp, from, warm);
    if (next && (*next - from).cwiseAbs().maxCoeff() <= kMaxJointStep) return next;
    // A branch change or a miss: random starts, then from the robot's home.
    IkOptions wide = warm;
    wide.max_iterations = 150;
    wide.restarts = 12;
    auto again = arm.inverse(tcp, from, wide);
    if (!again) again = arm.inverse(tcp, arm.home(), wide);
    return again;
  };
  auto add = [&](const Pose& p, const Eigen::VectorXd& q_next, double speed_scale) {
    // The tool's speed at this waypoint's scale, slower where a joint would pass its limit.
    const double joint_time = ((q_next - q).cwiseAbs().array() / (vmax.array() * speed_scale)).maxCoeff();
    t += std::max(motion_time(at, p, speed_scale), joint_time);
    q = q_next;
    at = p;
    goal.positions.emplace_back(q.data(), q.data() + q.size());
    goal.time_from_start.push_back(t);
  };
  for (std::size_t i = first; i <= last; ++i) {
    const Waypoint& w = trajectory.waypoints[i];
    const Pose target{w.pose.position, w.pose.orientation.normalized()};
    // One point per waypoint where IK moves on continuously from the last;
    // else the line to it in steps a warm IK follows (2 cm, 0.15 rad).
    if (auto direct = arm.inverse(model_tcp_for_tool(target, mount), q, warm);
        direct && (*direct - q).cwiseAbs().maxCoeff() <= kMaxJointStep) {
      add(target, *direct, w.speed_scale);
      continue;
    }
    const double d = (target.position - at.position).norm();
    const double angle = at.orientation.normalized().angularDistance(target.orientation);
    const int steps = std::max(1, static_cast<int>(std::ceil(std::max(d / 0.02, angle / 0.15))));
    const Pose from = at;
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps;
      const Pose p{from.position + u * (target.position - from.position), from.orientation.normalized().slerp(u, target.orientation)};
      auto next = solve(p, q);
      if (!next)
        return make_error(ErrorCode::out_of_workspace,
                          "bridge: waypoint " + std::to_string(i) + " is out of the arm's reach (" + next.error().message + ")");
      add(p, *next, w.speed_scale);
    }
  }
  return goal;
}

Result<FollowReport> BridgeEnvironment::follow(const Trajectory& trajectory, int step_index) {
  auto& s = *impl_;
  if (auto ok = check_waypoints(trajectory, s.workspace, "bridge"); !ok) return ok.error();
  FollowReport report;
  if (trajectory.empty()) return report;
  s.forget_seen();  // the robot moves: what was seen may change
  auto start = s.robot();
  if (!start) return start.error();
  Eigen::VectorXd q;
  if (s.options.arm) {
    auto joints = s.arm_joints(*start);
    if (!joints) return joints.error();
    q = std::move(*joints);
  }
  // What the cameras showed when the last motion ended is this one's start.
  if (!s.frames_current) s.record(step_index);
  s.frames_current = false;
  Pose from = start->tool;
  for (const auto& [first, last] : gripper_runs(trajectory, s.gripper_command)) {
    Result<MotionOutcome> moved = MotionOutcome{};
    if (s.options.arm) {
      // Planned from where the last run's IK ended (the controller is told
      // to be there), so consecutive goals join up.
      auto goal = s.joint_goal(trajectory, first, last, q);
      if (!goal) return goal.error();
      moved = s.link->follow_joints(*goal, s.options.motion_timeout);
    } else {
      ToolPathGoal path;
      double t = 0.0;
      for (std::size_t i = first; i <= last; ++i) {
        const Waypoint& w = trajectory.waypoints[i];
        t += s.motion_time(from, w.pose, w.speed_scale);
        path.poses.push_back(w.pose);
        path.time_from_start.push_back(t);
        from = w.pose;
      }
      moved = s.link->follow_tool(path, s.options.motion_timeout);
    }
    if (!moved) return moved.error();
    const Waypoint& end = trajectory.waypoints[last];
    if (std::abs(end.gripper - s.gripper_command) > 1e-9) {
      auto g = s.link->set_gripper(end.gripper, s.options.gripper_timeout);
      if (!g) return g.error();
      s.gripper_command = end.gripper;
    }
    auto reading = s.robot();
    if (!reading) return reading.error();
    const double error = (reading->tool.position - end.pose.position).norm();
    WaypointOutcome outcome = moved->outcome;
    if (outcome == WaypointOutcome::reached && error > s.options.reach_tolerance) outcome = WaypointOutcome::stalled;
    for (std::size_t i = first; i < last; ++i) report.outcomes.push_back(WaypointOutcome::reached);
    report.outcomes.push_back(outcome);
    if (outcome != WaypointOutcome::reached)
      log(LogLevel::info, kSource,
          std::string(outcome == WaypointOutcome::collided ? "collided" : "stalled") + " at waypoint " + std::to_string(last) + ", " +
              std::to_string(std::lround(1000 * error)) + " mm from it" + (moved->message.empty() ? "" : ": " + moved->message));
    if (outcome == WaypointOutcome::collided) {
      report.completed = false;
      break;
    }
  }
  s.record(step_index);
  s.frames_current = true;
  return report;
}

std::vector<Frame> BridgeEnvironment::frames() const { return impl_->frames; }
std::size_t BridgeEnvironment::frame_count() const { return impl_->frames.size(); }

bool BridgeEnvironment::success() {
  auto r = impl_->link->goal_reached(impl_->task);
  if (!r) {
    log(LogLevel::warning, kSource, "goal check: " + r.error().message + " (counted as not reached)");
    return false;
  }
  return *r;
}

std::optional<Sensors> BridgeEnvironment::sensors() const {
  Sensors s;
  s.frames = impl_->options.max_frames > 0;
  s.perception = s.frames && impl_->options.perception;
  return s;
}

std::optional<ArmReading> BridgeEnvironment::arm_reading() const {
  auto& s = *impl_;
  if (!s.options.arm) return std::nullopt;
  (void)end_effector();  // refreshes the reading
  if (!s.have_robot) return std::nullopt;
  auto q = s.arm_joints(s.last_robot);
  if (!q) return std::nullopt;
  return ArmReading{std::vector<double>(q->data(), q->data() + q->size()), s.options.arm_base};
}

void BridgeEnvironment::set_frame_recording(bool wanted) { impl_->recording = wanted; }

}  // namespace vireskill::bridge
