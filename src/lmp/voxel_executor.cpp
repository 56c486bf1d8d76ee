// VoxelExecutor (see voxel_executor.hpp).

#include "vireskill/lmp/voxel_executor.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <vector>

#include <Eigen/Geometry>

#include "vireskill/core/log.hpp"
#include "vireskill/motion/arm_planner.hpp"

namespace vireskill::lmp {
namespace {

/// The perception reflectors tell a grasp from a miss by the *measured* jaw
/// gap (EndEffectorState::gripper_opening > 0 while an object is held). A
/// host that reports 0 while its own `holding` names an object has every
/// failure diagnosed grasp_missed; say so once per process.
void warn_if_opening_unmeasured(const EndEffectorState& ee) {
  static std::once_flag warned;
  if (!ee.holding || ee.gripper_opening > 0.0) return;
  std::call_once(warned, [&] {
    log(LogLevel::warning, "lmp.executor",
        "the environment reports gripper_opening 0 while holding '" + *ee.holding +
            "': gripper_opening must be the measured jaw gap as a fraction of the maximum (> 0 while an object is "
            "between the fingers), or reflection diagnoses every failure as grasp_missed "
            "(EndEffectorState::gripper_opening, docs/c-api.md, docs/python.md)");
  });
}

using Seconds = std::chrono::duration<double>;

double since(Clock::time_point t0) { return Seconds(Clock::now() - t0).count(); }

/// The world's arm reading as the model's base pose and configuration;
/// invalid_argument when the world reports none, or one that does not fit the model.
Result<std::pair<Eigen::Isometry3d, Eigen::VectorXd>> checked_arm_reading(const RobotModel& arm, const Environment& env) {
  const auto reading = env.arm_reading();
  const std::string model = "the executor's robot model '" + arm.name() + "' (" + std::to_string(arm.dof()) + " joints)";
  if (!reading)
    return make_error(ErrorCode::invalid_argument,
                      model + " needs the environment's arm reading, and it reports none (Environment::arm_reading)");
  if (static_cast<int>(reading->joints.size()) != arm.dof())
    return make_error(ErrorCode::invalid_argument, model + " does not fit the environment's arm, which reports " +
                                                       std::to_string(reading->joints.size()) + " joints");
  Eigen::VectorXd q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) q[i] = reading->joints[static_cast<std::size_t>(i)];
  if (!q.allFinite() || !reading->base.is_finite() || reading->base.orientation.norm() < 0.5)
    return make_error(ErrorCode::invalid_argument, "the environment's arm reading has a non-finite joint or base pose");
  Eigen::Isometry3d base = Eigen::Translation3d(reading->base.position) * reading->base.orientation.normalized();
  return std::pair{base, arm.clamp(q)};  // encoders may read a hair past a limit
}

/// The motion side of one rollout: what `execute(...)` and
/// `reset_to_default_pose()` do, and the bookkeeping of the current step.
class RolloutBackend final : public MotionBackend {
 public:
  RolloutBackend(const VoxelExecutorConfig& config, Environment& env, const WorkspaceMapping& mapping,
                 ValueMapOptimiser& optimiser, Rollout& rollout, std::uint64_t seed)
      : config_(config), env_(env), mapping_(mapping), optimiser_(optimiser), rollout_(rollout), seed_(seed) {}

  void begin_step(int step) {
    step_ = step;
    open_at_step_begin_ = gripper_command(env_.end_effector()) >= 0.5;
    last_commanded_gripper_.reset();
  }
  [[nodiscard]] std::optional<double> commanded_gripper() const override { return commanded_; }
  /// close / open if the step's commands changed the gripper, else none.
  [[nodiscard]] GripperAction step_gripper_action() const {
    if (!last_commanded_gripper_) return GripperAction::none;
    const bool was_open = open_at_step_begin_;
    const bool now_open = *last_commanded_gripper_ >= 0.5;
    if (was_open == now_open) return GripperAction::none;
    return now_open ? GripperAction::open : GripperAction::close;
  }

  Result<void> execute(const ExecuteRequest& req, const CallControl& control) override {
    const auto t0 = Clock::now();
    probe_.reset();  // the scene changes with the motion
    auto r = plan_execute(req, control);
    rollout_.timings["execute"] += since(t0);
    return r;
  }

  Result<void> reset_to_default_pose(const CallControl& control) override {
    const auto t0 = Clock::now();
    probe_.reset();
    auto r = plan_reset(control);
    rollout_.timings["reset"] += since(t0);
    return r;
  }

  Result<std::optional<std::string>> pose_blocker(const Pose& tcp, double gripper,
                                                  const std::vector<std::string>& touching) override {
    const auto t0 = Clock::now();
    if (!probe_) {
      // One world and envelope per scene (until the next motion): a program
      // asks about several poses (a grasp's four walls, over and at each).
      auto probe = std::make_unique<Probe>();
      auto world = make_world({});
      if (!world) return std::move(world).error();
      probe->world.emplace(std::move(*world));
      auto arm = arm_now();
      if (!arm) return std::move(arm).error();
      (void)allow_start_contacts(*probe->world, env_.end_effector(), *arm);
      auto envelope = make_envelope(*probe->world, *arm);
      if (!envelope) return std::move(envelope).error();
      probe->envelope.emplace(std::move(*envelope));
      for (const auto& name : env_.object_names())
        if (probe->world->contains(name))
          if (auto obs = env_.detect(name)) probe->boxes.emplace_back(name, obs->aabb);
      probe_ = std::move(probe);
    }
    Trajectory one;
    Waypoint w;
    w.pose = tcp;
    w.gripper = std::clamp(gripper, 0.0, 1.0);
    one.waypoints.push_back(w);
    // As a motion ending at the pose would (plan_follow): the objects whose
    // grown box holds it are its target. And the ones `touching` names (an
    // unknown name is nothing the hand could touch). For this pose only.
    CollisionWorld& world = *probe_->world;
    const auto already = world.allowed_contacts();
    std::vector<std::string> allowed_here;
    auto allow = [&](const std::string& name) {
      if (std::find(already.begin(), already.end(), name) == already.end() &&
          std::find(allowed_here.begin(), allowed_here.end(), name) == allowed_here.end() && world.allow_contact(name))
        allowed_here.push_back(name);
    };
    for (const auto& [name, box] : probe_->boxes)
      if (box.contains(tcp.position, config_.target_contact_margin)) allow(name);
    for (const auto& name : touching) allow(name);
    const auto violation = probe_->envelope->first_violation(one);
    for (const auto& name : allowed_here) world.disallow_contact(name);
    rollout_.timings["probe"] += since(t0);
    if (!violation) return std::optional<std::string>{};
    return std::optional<std::string>{violation->rule + ": " + violation->detail};
  }

 private:
  /// The collision world and envelope pose_blocker() checks against.
  struct Probe {
    std::optional<CollisionWorld> world;
    std::optional<SafetyEnvelope> envelope;
    std::vector<std::pair<std::string, Aabb>> boxes;  ///< the objects as perceived, for the target rule
  };
  std::unique_ptr<Probe> probe_;
  /// The improved mode's search, made when a greedy walk first stalls (search_when_stalled).
  std::unique_ptr<ValueMapOptimiser> search_;

  Result<void> plan_reset(const CallControl& control) {
    auto world = make_world({});
    if (!world) return std::move(world).error();
    const EndEffectorState ee = env_.end_effector();
    auto arm = arm_now();
    if (!arm) return std::move(arm).error();
    (void)allow_start_contacts(*world, ee, *arm);
    auto planner = make_planner(*world);
    if (!planner) return std::move(planner).error();
    const auto t0 = Clock::now();
    EndEffectorState commanded = ee;  // keep the gripper as commanded, not as measured
    commanded.gripper_opening = gripper_command(ee);
    auto path = planner->reset_to_default_pose(commanded, control);
    rollout_.timings["motion"] += since(t0);
    if (!path) return std::move(path).error();
    return time_check_follow(*path, *world, *arm);
  }

  Result<void> plan_execute(const ExecuteRequest& req, const CallControl& control) {
    const EndEffectorState ee = env_.end_effector();
    const Eigen::Quaterniond q = ee.pose.orientation.normalized();
    WaypointOptions wopts = config_.waypoints;
    wopts.default_rotation = {q.w(), q.x(), q.y(), q.z()};
    wopts.default_gripper = gripper_command(ee);  // as last commanded: jaws opened to fit an object stay so
    const WaypointMaps maps{req.rotation.get(), req.velocity.get(), req.gripper.get()};
    const bool object_centric = !req.movable.end_effector;

    if (!req.affordance) {
      // VoxPoser: without an affordance map the end effector stays where it is
      // and takes the rotation / speed / gripper of its voxel (object movables: nothing to do).
      if (object_centric) return ok();
      const VoxelIndex v = mapping_.world_to_voxel(ee.pose.position);
      WaypointOptions here = wopts;
      here.repeat_last = 0;
      here.snap_final_gripper = false;  // VoxPoser reads the EE's own voxel here
      auto t = path_to_trajectory({v.cast<double>()}, mapping_, maps, here);
      if (!t) return std::move(t).error();
      Waypoint target = t->waypoints.front();
      target.pose.position = ee.pose.position;
      Trajectory waypoints;
      waypoints.waypoints.push_back(current_waypoint(ee, target.speed_scale, gripper_command(ee)));
      waypoints.waypoints.push_back(target);
      return plan_follow(std::move(waypoints), control, {});
    }

    // Avoidance: the program's map plus the scene, cleared around target and movable.
    auto avoidance = req.avoidance ? Result<ScalarMap>(*req.avoidance)
                                   : empty_scalar_map(ValueMapKind::avoidance, mapping_.shape());
    if (!avoidance) return std::move(avoidance).error();
    const auto t_avoid = Clock::now();
    PointCloud scene = env_.scene_points();
    std::erase_if(scene.points, [](const Eigen::Vector3d& p) { return !p.allFinite(); });
    OccupancyMap scene_voxels;
    if (auto r = points_to_voxel_map(scene.points, mapping_, scene_voxels); !r) return std::move(r).error();
    const MovableVoxels movable{req.movable.voxel, object_centric ? req.movable.occupancy.get() : nullptr};
    if (auto r = preprocess_avoidance(*avoidance, *req.affordance, scene_voxels, movable, config_.avoidance); !r)
      return std::move(r).error();
    rollout_.timings["avoidance"] += since(t_avoid);

    auto t0 = Clock::now();
    PlanRequest preq;
    preq.start = mapping_.shape().clamp(req.movable.voxel);
    preq.affordance = req.affordance.get();
    preq.avoidance = &*avoidance;
    preq.object_centric = object_centric;
    auto path = optimiser_.optimise(preq, control);
    if (path && !path->reached_target && !object_centric && config_.search_when_stalled &&
        config_.optimiser.mode != OptimiserMode::improved && path->target_gap > kStalledFar) {
      if (!search_) {
        OptimiserConfig o = config_.optimiser;
        o.mode = OptimiserMode::improved;
        auto created = ValueMapOptimiser::create(o);
        if (!created) return std::move(created).error();
        search_ = std::make_unique<ValueMapOptimiser>(std::move(*created));
      }
      auto searched = search_->optimise(preq, control);
      if (searched && searched->reached_target && !searched->path.empty()) {
        log(LogLevel::debug, "lmp.executor", "the greedy walk stopped short of the target: the A* search's path instead");
        path = std::move(searched);
      }
    }
    rollout_.timings["optimise"] += since(t0);
    if (!path) return std::move(path).error();
    if (path->path.empty()) return make_error(ErrorCode::no_path, "the value-map optimiser returned an empty path");

    auto traj = path_to_trajectory(path->path, mapping_, maps, wopts);
    if (!traj) return std::move(traj).error();

    Trajectory waypoints;
    std::vector<std::string> allowed;
    if (!object_centric) {
      waypoints.waypoints.push_back(current_waypoint(ee, traj->waypoints.front().speed_scale, gripper_command(ee)));
      // The path starts at the centre of the end effector's voxel, up to half
      // a voxel from where it really is (below it, after a low grasp, the
      // fingertips would dip into the table): start from the real pose.
      const double half_voxel = 0.5 * mapping_.resolution().norm();
      std::size_t first = 0;
      if (traj->waypoints.size() > 1 && (traj->waypoints.front().pose.position - ee.pose.position).norm() <= half_voxel)
        first = 1;
      for (std::size_t i = first; i < traj->waypoints.size(); ++i) waypoints.waypoints.push_back(traj->waypoints[i]);
    } else {
      auto push = pushing_waypoints(req.movable, *traj, ee);
      if (!push) return std::move(push).error();
      waypoints = std::move(push).value();
      allowed.push_back(req.movable.name);
    }
    return plan_follow(std::move(waypoints), control, allowed, /*pushing=*/object_centric, /*descent=*/!object_centric);
  }

  /// A walk that ends within this many voxels of a target voxel came close
  /// enough: its path stands, as VoxPoser's (an A* path to the voxel itself
  /// takes other ways, and met a bottle with a finger on the way down to it).
  static constexpr double kStalledFar = 3.0;

  /// A motion that starts over its end (within straight_descent_radius,
  /// horizontally), goes down, and strays from the straight line by more
  /// than that follows the line instead, where `world` finds it free: each
  /// waypoint keeps its rotation, speed and gripper and moves onto the line
  /// at its share of the descent (never back up). The avoidance map bends a
  /// path that runs beside what the jaws go down to (a mug's wall, the TCP
  /// inside its rim), and a finger swinging back in lands on the rim.
  void straighten_descent(Trajectory& motion, const CollisionWorld& world) const {
    auto& w = motion.waypoints;
    if (!(config_.straight_descent_radius > 0.0) || w.size() < 3) return;
    const Eigen::Vector3d a = w.front().pose.position, b = w.back().pose.position;
    const double drop = a.z() - b.z();
    if (drop < 0.02 || (b - a).head<2>().norm() > config_.straight_descent_radius) return;
    double stray = 0.0;  // the path's farthest horizontal distance from the line
    const Eigen::Vector2d along = (b - a).head<2>();
    for (const auto& p : w) {
      const Eigen::Vector2d d = (p.pose.position - a).head<2>();
      const double u = along.squaredNorm() > 1e-12 ? std::clamp(d.dot(along) / along.squaredNorm(), 0.0, 1.0) : 0.0;
      stray = std::max(stray, (d - u * along).norm());
    }
    if (stray <= config_.straight_descent_radius) return;  // near enough the line already
    auto line = w;
    double t = 0.0;
    for (std::size_t i = 1; i + 1 < line.size(); ++i) {
      t = std::clamp(std::max(t, (a.z() - line[i].pose.position.z()) / drop), 0.0, 1.0);
      line[i].pose.position = a + t * (b - a);
    }
    for (std::size_t i = 1; i < line.size(); ++i)
      if (!world.is_segment_free(line[i - 1].pose, line[i].pose, line[i - 1].gripper, line[i].gripper)) return;
    w = std::move(line);
    log(LogLevel::debug, "lmp.executor", "the descent follows the straight line down (the path strayed " +
                                             std::to_string(std::lround(1000 * stray)) + " mm from it)");
  }

  /// The gripper's current command: the last one sent in this rollout; before
  /// any, closed when holding something or nearly shut, else open.
  [[nodiscard]] double gripper_command(const EndEffectorState& ee) const {
    if (commanded_) return *commanded_;
    return ee.holding || ee.gripper_opening < 0.5 ? 0.0 : 1.0;
  }

  /// The refused waypoints, at debug level (for hosts diagnosing a plan).
  static void log_waypoints(const char* what, const Trajectory& t) {
    if (!log_enabled(LogLevel::debug)) return;
    std::string text = std::string(what) + ":";
    char b[96];
    for (std::size_t i = 0; i < t.waypoints.size(); ++i) {
      const auto& w = t.waypoints[i];
      std::snprintf(b, sizeof b, " [%zu] (%.3f %.3f %.3f) g %.2f", i, w.pose.position.x(), w.pose.position.y(),
                    w.pose.position.z(), w.gripper);
      text += b;
    }
    log(LogLevel::debug, "lmp.executor", text);
  }

  static Waypoint current_waypoint(const EndEffectorState& ee, double speed, double gripper) {
    Waypoint w;
    w.pose = ee.pose;
    w.pose.orientation.normalize();
    w.gripper = gripper;
    w.speed_scale = speed;
    return w;
  }

  // See the pushing model in voxel_executor.hpp.
  Result<Trajectory> pushing_waypoints(const MovableObservation& m, const Trajectory& object_path,
                                       const EndEffectorState& ee) const {
    const Eigen::Vector3d half = 0.5 * m.world_aabb.extent();
    // Push at the object's centre height, but never with the fingertips in the
    // table (a plate's centre is lower than the pads reach below the TCP).
    double z_push = m.world_position.z();
    if (config_.api.table_height)
      z_push = std::max(z_push, *config_.api.table_height + config_.collision.gripper.tip_depth +
                                    2.0 * config_.collision.safety_margin);
    const double z_above = m.world_aabb.max.z() + config_.push_approach_height;
    // The path starts at the object's voxel: its observed centre replaces that
    // first point; points closer than half a voxel to the previous one are dropped.
    const double min_step = 0.5 * mapping_.resolution().head<2>().minCoeff();
    std::vector<Eigen::Vector3d> centres{Eigen::Vector3d(m.world_position.x(), m.world_position.y(), z_push)};
    for (std::size_t i = 1; i < object_path.waypoints.size(); ++i) {
      Eigen::Vector3d p = object_path.waypoints[i].pose.position;
      p.z() = z_push;
      if ((p - centres.back()).head<2>().norm() > min_step) centres.push_back(p);
    }
    if (centres.size() < 2) return Trajectory{};  // already there: nothing to push
    auto contact = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& dir) {
      const double support = std::abs(dir.x()) * half.x() + std::abs(dir.y()) * half.y();
      return Eigen::Vector3d(centre - dir * (support + config_.push_offset));
    };
    auto direction = [&](std::size_t i) {
      Eigen::Vector3d d = centres[i + 1] - centres[i];
      d.z() = 0;
      return Eigen::Vector3d(d.normalized());
    };
    const double speed = object_path.waypoints.front().speed_scale;
    Trajectory t;
    auto add = [&](const Eigen::Vector3d& p, double gripper) {
      Waypoint w;
      w.pose.position = p;
      w.pose.orientation = ee.pose.orientation.normalized();
      w.gripper = gripper;
      w.speed_scale = speed;
      t.waypoints.push_back(w);
    };
    // Where along the trailing face the closed fingers come down: its middle,
    // else the nearest place (1 cm steps, 1 cm short of the face's ends)
    // where they and the hand touch nothing but the pushed object — a bowl
    // standing right behind a plate leaves room at the plate's other end.
    const Eigen::Vector3d d0 = direction(0), across(-d0.y(), d0.x(), 0.0);
    const double reach = std::abs(across.x()) * half.x() + std::abs(across.y()) * half.y() - 0.01;
    double lateral = 0.0;
    if (auto world = make_world({m.name}); world && reach > 0) {
      auto free_at = [&](double l) {
        const Eigen::Vector3d c = contact(centres[0], d0) + across * l;
        const Pose above{Eigen::Vector3d(c.x(), c.y(), z_above), ee.pose.orientation.normalized()};
        const Pose at{c, ee.pose.orientation.normalized()};
        return !world->first_collision(above, 0.0) && !world->first_collision(at, 0.0);
      };
      for (int k = 0; k <= static_cast<int>(100.0 * reach); ++k) {
        if (free_at(0.01 * k)) { lateral = 0.01 * k; break; }
        if (k > 0 && free_at(-0.01 * k)) { lateral = -0.01 * k; break; }
      }
    }
    add(ee.pose.position, gripper_command(ee));
    // The fingers close where the hand is (away from what the push passes
    // beside: open, they would sweep a bowl standing next to the contact).
    if (gripper_command(ee) > 0.0) add(ee.pose.position, 0.0);
    Eigen::Vector3d start = contact(centres[0], d0) + across * lateral;
    add(Eigen::Vector3d(start.x(), start.y(), z_above), 0.0);
    add(start, 0.0);
    for (std::size_t i = 1; i < centres.size(); ++i) add(contact(centres[i], direction(i - 1)) + across * lateral, 0.0);
    Eigen::Vector3d last = t.waypoints.back().pose.position;
    add(Eigen::Vector3d(last.x(), last.y(), z_above), 0.0);
    return t;
  }

  Result<CollisionWorld> make_world(const std::vector<std::string>& allowed) const {
    CollisionWorldOptions copts = config_.collision;
    copts.table_height = config_.api.table_height;
    auto world = CollisionWorld::from_environment(env_, copts);
    if (!world) return std::move(world).error();
    for (const auto& name : allowed)
      if (world->contains(name)) (void)world->allow_contact(name);
    return world;
  }

  /// The arm as its encoders report it at a motion's start (mount, joints);
  /// nullopt without an arm model. One reading serves the whole motion.
  using ArmNow = std::optional<std::pair<Eigen::Isometry3d, Eigen::VectorXd>>;
  [[nodiscard]] Result<ArmNow> arm_now() const {
    if (!config_.arm) return ArmNow{};
    auto reading = checked_arm_reading(*config_.arm, env_);
    if (!reading) return std::move(reading).error();
    return ArmNow{std::move(*reading)};
  }

  /// Allows what `touching` names until it names nothing (at most 8).
  template <class Touching>
  static void allow_while(CollisionWorld& world, Touching touching, std::vector<std::string>* names) {
    for (int i = 0; i < 8; ++i) {
      auto hit = touching();
      if (!hit || !world.allow_contact(*hit)) return;
      if (names) names->push_back(*hit);
    }
  }

  // Entities the gripper, or the arm's links, already touch must not trap
  // them: they may leave them.
  // Returns the gripper's start contacts it allowed.
  std::vector<std::string> allow_start_contacts(CollisionWorld& world, const EndEffectorState& ee, const ArmNow& arm) const {
    std::vector<std::string> gripper_contacts;
    allow_while(world, [&] { return world.first_collision(ee.pose, ee.gripper_opening); }, &gripper_contacts);
    if (arm) allow_while(world, [&] { return link_contact(*config_.arm, world, arm->first, arm->second); }, nullptr);
    return gripper_contacts;
  }

  /// `motion` with every waypoint after the first that the arm cannot reach
  /// lowered to the first height it reaches (VoxelExecutorConfig::lower_out_of_reach);
  /// the last waypoint only when it is higher than the start (a lift or a
  /// carry's end, never a grasp point below). Without an arm: unchanged.
  Trajectory within_reach(const Trajectory& motion, const ArmNow& arm) const {
    if (!arm || !(config_.lower_out_of_reach > 0.0) || motion.waypoints.size() < 2) return motion;
    Trajectory out = motion;
    const double start_z = motion.waypoints.front().pose.position.z();
    const double floor_z = std::min(start_z, motion.waypoints.back().pose.position.z()) + 0.02;
    IkOptions o;
    o.restarts = 2;
    auto reaches = [&](const Pose& p) {
      return config_.arm->inverse(model_tcp_for_tool(p, arm->first), arm->second, o).ok();
    };
    for (std::size_t k = 1; k < out.waypoints.size(); ++k) {
      Pose& p = out.waypoints[k].pose;
      if (k + 1 == out.waypoints.size() && p.position.z() <= start_z) continue;
      if (reaches(p)) continue;
      for (double dz = 0.02; dz <= config_.lower_out_of_reach + 1e-9 && p.position.z() - dz >= floor_z; dz += 0.02) {
        Pose lower = p;
        lower.position.z() -= dz;
        if (reaches(lower)) {
          log(LogLevel::debug, "lmp.executor", "waypoint " + std::to_string(k) + " lowered by " +
                                                   std::to_string(static_cast<int>(std::lround(100 * dz))) +
                                                   " cm to within the arm's reach");
          p = lower;
          break;
        }
      }
    }
    return out;
  }

  /// When the gripper starts touching something (LIBERO's home pose has a
  /// finger against a bottle), the nearest pose within 12 cm that touches
  /// nothing straight back along the gripper's own axis (up, for a hand
  /// pointing down), else straight away from what it touches (horizontally,
  /// from the object's centre): leaving that way first does not drag or
  /// push what it touches, as a path allowed through the contact would.
  /// nullopt when the start is free, for a motion that stays where it is
  /// (opening or closing the jaws), heads out within 45 degrees of a way out
  /// anyway, starts with the jaws closed or ends in contact too, or when no
  /// such pose exists. Call before the contacts are allowed.
  std::optional<Waypoint> way_out_of_start_contacts(const CollisionWorld& world, const EndEffectorState& ee,
                                                    const Trajectory& motion) const {
    const Waypoint& start = motion.waypoints.front();
    const Waypoint& end = motion.waypoints.back();
    // Opening or closing the jaws where they are (at most a voxel's centre
    // away) is no motion to lead out of; closed jaws touch on purpose (a
    // hook behind a handle, a press, a push: the motion drags what they touch).
    if ((end.pose.position - start.pose.position).norm() < 0.02 || ee.gripper_opening < 0.5) return std::nullopt;
    const auto touched = world.first_collision(ee.pose, ee.gripper_opening);
    // The table under a grasp is left by the motion itself (a lift).
    if (!touched || *touched == CollisionWorld::table_name || world.first_collision(end.pose, end.gripper))
      return std::nullopt;
    std::vector<Eigen::Vector3d> ways{ee.pose.orientation.normalized() * Eigen::Vector3d::UnitZ()};
    if (auto obs = env_.detect(*touched)) {
      Eigen::Vector3d away = ee.pose.position - obs->aabb.center();
      away.z() = 0.0;
      if (away.norm() > 1e-6) ways.push_back(away.normalized());
    }
    // A motion that heads out one of those ways anyway (a lift) needs no lead.
    const Eigen::Vector3d heading = (end.pose.position - start.pose.position).normalized();
    for (const Eigen::Vector3d& way : ways)
      if (heading.dot(way) > 0.7071) return std::nullopt;  // within 45 degrees
    const Aabb& space = env_.workspace();
    const double lo = std::min(start.gripper, ee.gripper_opening), hi = std::max(start.gripper, ee.gripper_opening);
    for (const Eigen::Vector3d& way : ways)  // back first: the palm rises off what it leans on
      for (int cm = 1; cm <= 12; ++cm) {
        Waypoint w = start;
        w.pose.position = ee.pose.position + 0.01 * cm * way;
        if (space.contains(w.pose.position) && !world.first_collision(w.pose, lo, hi)) {
          log(LogLevel::debug, "lmp.executor", "leaving '" + *touched + "' first: " + std::to_string(cm) + " cm straight " +
                                                   (way.z() > 0.5 ? "back" : "away"));
          w.speed_scale = std::min(start.speed_scale, 0.5);
          return w;
        }
      }
    return std::nullopt;
  }

  Result<MotionPlanner> make_planner(const CollisionWorld& world) const {
    MotionPlannerOptions mopts = config_.motion;
    mopts.seed = seed_ * 1000003ULL + static_cast<std::uint64_t>(++motions_);
    return MotionPlanner::create(world, mopts);
  }

  /// `descent`: a gripper motion the value maps planned, straightened when
  /// it goes down from over its end (straighten_descent).
  Result<void> plan_follow(Trajectory waypoints, const CallControl& control, const std::vector<std::string>& allowed,
                           bool pushing = false, bool descent = false) {
    if (waypoints.waypoints.size() < 2) return ok();
    const auto t_world = Clock::now();
    auto world = make_world(allowed);
    if (!world) return std::move(world).error();
    // The grasp / placement target: objects whose (grown) box holds the final position.
    const Eigen::Vector3d goal = waypoints.waypoints.back().pose.position;
    for (const auto& name : env_.object_names()) {
      if (!world->contains(name)) continue;
      auto obs = env_.detect(name);
      if (obs && obs->aabb.contains(goal, config_.target_contact_margin)) (void)world->allow_contact(name);
    }
    if (descent) straighten_descent(waypoints, *world);  // with the target allowed, before `first` below is bound
    // Jaws closing in place grasp what they close on, whatever its box now:
    // with the hand beside it the camera sees less of it (a bottle's top
    // hidden by the hand ends its box below the grasp point). Jaws opening in
    // place let go of what they touch (a mug just released, no longer held).
    const Waypoint& first = waypoints.waypoints.front();
    const bool in_place = std::all_of(waypoints.waypoints.begin(), waypoints.waypoints.end(), [&](const Waypoint& w) {
      return (w.pose.position - first.pose.position).norm() < 0.01;
    });
    const double g0 = first.gripper, g1 = waypoints.waypoints.back().gripper;
    if (in_place && g1 != g0)
      allow_while(*world, [&] { return world->first_collision(first.pose, std::min(g0, g1), std::max(g0, g1)); }, nullptr);
    auto arm = arm_now();
    if (!arm) return std::move(arm).error();
    const EndEffectorState ee = env_.end_effector();
    const Trajectory reachable = within_reach(waypoints, *arm);
    const auto way_out = way_out_of_start_contacts(*world, ee, reachable);
    const auto touched = allow_start_contacts(*world, ee, *arm);
    rollout_.timings["world"] += since(t_world);
    auto planner = make_planner(*world);
    if (!planner) return std::move(planner).error();
    const auto t0 = Clock::now();
    Result<Trajectory> path = make_error(ErrorCode::internal, "no path planned");
    if (way_out) {
      // Out of what the gripper touches first, then the rest with those
      // contacts forbidden again: the path may not sweep through them.
      Trajectory out_first;
      out_first.waypoints = {reachable.waypoints.front(), *way_out};
      path = planner->plan(out_first, control);
      if (path) {
        for (const auto& name : touched) world->disallow_contact(name);
        Trajectory rest = reachable;
        rest.waypoints.front() = *way_out;
        auto tail = planner->plan(rest, control);
        for (const auto& name : touched) (void)world->allow_contact(name);
        if (!tail) path = std::move(tail).error();
        else path->waypoints.insert(path->waypoints.end(), tail->waypoints.begin() + 1, tail->waypoints.end());
      }
    } else {
      path = planner->plan(reachable, control);
    }
    rollout_.timings["motion"] += since(t0);
    if (!path) log_waypoints("motion planning refused", reachable);
    if (!path) return std::move(path).error();
    return time_check_follow(*path, *world, *arm, pushing);
  }

  /// The envelope every motion passes: the workspace, table, limits and, with
  /// an arm, the arm's rules from where its encoders say it is now. (The
  /// config lives on the heap: on the stack GCC 12 takes its disengaged
  /// optional arm's Eigen vector for uninitialised when it is destroyed.)
  Result<SafetyEnvelope> make_envelope(const CollisionWorld& world, const ArmNow& arm) const {
    auto ecfg = std::make_unique<SafetyEnvelopeConfig>();
    ecfg->workspace = env_.workspace();
    ecfg->workspace_margin = config_.envelope_workspace_margin;
    ecfg->table_height = config_.api.table_height;
    ecfg->table_clearance = config_.envelope_table_clearance;
    ecfg->limits = config_.timing.limits;
    ecfg->max_step_distance = config_.envelope_max_step_distance;
    ecfg->max_step_rotation = config_.envelope_max_step_rotation;
    if (arm) ecfg->arm = EnvelopeArm{config_.arm.get(), arm->first, arm->second};
    return SafetyEnvelope::create(std::move(*ecfg), &world);
  }

  /// The arm's rules refused the gripper's path (a link against the scene,
  /// a pose out of reach): a joint-space plan for the arm, every link checked,
  /// from where it is to the path's end, as tool poses close enough together
  /// for the envelope's step rules.
  Result<Trajectory> arm_path(const Trajectory& path, const CollisionWorld& world,
                              const std::pair<Eigen::Isometry3d, Eigen::VectorXd>& arm) const {
    ArmPlannerOptions o;
    o.mount = arm.first;
    o.seed = seed_ * 1000003ULL + static_cast<std::uint64_t>(++motions_);
    const Waypoint& first = path.waypoints.front();
    o.gripper_opening = first.gripper;
    // The envelope's workspace: a joint-space path may swing the hand wide.
    Aabb bounds = env_.workspace();
    bounds.min.array() += config_.envelope_workspace_margin;
    bounds.max.array() -= config_.envelope_workspace_margin;
    o.tool_bounds = bounds;
    auto planner = ArmPlanner::create(*config_.arm, world, o);
    if (!planner) return std::move(planner).error();
    auto planned = planner->plan_to_pose(arm.second, path.waypoints.back().pose);
    if (!planned) return std::move(planned).error();
    Trajectory t;
    auto add = [&](const Eigen::VectorXd& q) {
      Waypoint w = first;
      w.pose = planner->tool_pose(q);
      w.time_from_start = 0.0;
      t.waypoints.push_back(w);
    };
    const auto& joints = planned->joints;
    if (!joints.empty()) add(joints.front());
    for (std::size_t i = 1; i < joints.size(); ++i) {
      const Eigen::VectorXd delta = joints[i] - joints[i - 1];
      const int n = std::max(1, static_cast<int>(std::ceil(delta.cwiseAbs().maxCoeff() / 0.03)));
      for (int k = 1; k <= n; ++k) add(joints[i - 1] + delta * (static_cast<double>(k) / n));
    }
    if (!t.waypoints.empty()) t.waypoints.back().gripper = path.waypoints.back().gripper;
    return t;
  }

  /// Time-parametrised and slowed to the arm's joint speed limits (when there is an arm).
  Result<Trajectory> timed_for(const Trajectory& path, const SafetyEnvelope& envelope) const {
    auto timed = time_parametrise(path, config_.timing);
    if (!timed) return std::move(timed).error();
    // The arm's joints have their own speed limits: a path fast enough for the
    // TCP may turn the wrist too fast. Slow the whole motion down to them.
    if (const double s = envelope.joint_time_scale(*timed); s > 1.0 && std::isfinite(s))
      for (auto& wp : timed->waypoints) wp.time_from_start *= 1.02 * s;
    return timed;
  }

  static bool is_arm_rule(const std::string& rule) {
    return rule == "reach" || rule == "arm_collision" || rule == "self_collision";
  }

  /// `pushing`: the path is a push (its contact is the point), so a
  /// joint-space plan to its end would skip it: no fallback for it.
  Result<void> time_check_follow(const Trajectory& path, const CollisionWorld& world, const ArmNow& arm, bool pushing = false) {
    auto envelope = make_envelope(world, arm);
    if (!envelope) return std::move(envelope).error();
    auto timed = timed_for(path, *envelope);
    if (!timed) return std::move(timed).error();
    const auto t0 = Clock::now();
    auto violation = envelope->first_violation(*timed);
    // Where only the arm is in the way of the gripper's path, the arm plans its own.
    if (violation && arm && !pushing && is_arm_rule(violation->rule)) {
      auto around = arm_path(path, world, *arm);
      auto around_timed = around ? timed_for(*around, *envelope) : Result<Trajectory>(std::move(around).error());
      const auto around_violation = around_timed ? envelope->first_violation(*around_timed) : std::nullopt;
      if (around_timed && !around_violation) {
        log(LogLevel::info, "lmp.executor",
            "waypoint " + std::to_string(violation->waypoint) + " broke '" + violation->rule + "' (" + violation->detail +
                "): the arm follows a joint-space plan to the motion's end instead");
        timed = std::move(around_timed);
        violation.reset();
      } else {
        log(LogLevel::debug, "lmp.executor",
            "no joint-space plan around '" + violation->rule + "': " +
                (around_timed ? "waypoint " + std::to_string(around_violation->waypoint) + " of it breaks '" + around_violation->rule +
                                    "' (" + around_violation->detail + ")"
                              : around_timed.error().describe()));
      }
    }
    if (violation) {
      log_waypoints("the safety envelope refused", *timed);
      return violation->to_error();
    }
    rollout_.timings["envelope"] += since(t0);
    const auto t1 = Clock::now();
    auto report = env_.follow(*timed, step_);
    rollout_.timings["follow"] += since(t1);
    if (!report) {
      Error e = std::move(report).error();
      if (!is_stop(e)) e = make_error(ErrorCode::environment_error, "Environment::follow failed: " + e.describe());
      return e;
    }
    rollout_.trajectory.waypoints.insert(rollout_.trajectory.waypoints.end(), timed->waypoints.begin(),
                                         timed->waypoints.end());
    if (!timed->waypoints.empty()) last_commanded_gripper_ = commanded_ = timed->waypoints.back().gripper;
    if (!report->completed)
      return make_error(ErrorCode::environment_error, "the environment stopped following the trajectory early");
    return ok();
  }

  const VoxelExecutorConfig& config_;
  Environment& env_;
  const WorkspaceMapping& mapping_;
  ValueMapOptimiser& optimiser_;
  Rollout& rollout_;
  std::uint64_t seed_;
  mutable std::uint64_t motions_ = 0;
  int step_ = 0;
  bool open_at_step_begin_ = true;
  std::optional<double> last_commanded_gripper_;  // this step's
  std::optional<double> commanded_;               // the rollout's latest
};

}  // namespace

struct VoxelExecutor::OptimiserPool {
  std::mutex mutex;
  std::vector<std::unique_ptr<ValueMapOptimiser>> idle;

  /// An optimiser for one run, back to the pool when the run ends.
  struct Lease {
    OptimiserPool* pool;
    std::unique_ptr<ValueMapOptimiser> optimiser;
    Lease(OptimiserPool* p, std::unique_ptr<ValueMapOptimiser> o) : pool(p), optimiser(std::move(o)) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease() {
      const std::lock_guard lock(pool->mutex);
      pool->idle.push_back(std::move(optimiser));
    }
  };
  Result<std::unique_ptr<Lease>> acquire(const OptimiserConfig& config) {
    {
      const std::lock_guard lock(mutex);
      if (!idle.empty()) {
        auto o = std::move(idle.back());
        idle.pop_back();
        return std::make_unique<Lease>(this, std::move(o));
      }
    }
    auto o = ValueMapOptimiser::create(config);
    if (!o) return std::move(o).error();
    return std::make_unique<Lease>(this, std::make_unique<ValueMapOptimiser>(std::move(o).value()));
  }
};

VoxelExecutor::VoxelExecutor(VoxelExecutorConfig config)
    : config_(std::move(config)),
      cache_(std::make_unique<ProgramCache>(1024, config_.api.budgets)),
      optimisers_(std::make_unique<OptimiserPool>()) {}

VoxelExecutor::~VoxelExecutor() = default;

Result<std::unique_ptr<VoxelExecutor>> VoxelExecutor::create(VoxelExecutorConfig config) {
  if (auto o = ValueMapOptimiser::create(config.optimiser); !o) return std::move(o).error();
  if (config.api.map_size < 2 || config.api.map_size > 512)
    return make_error(ErrorCode::invalid_argument, "api.map_size must be in 2..512");
  if (!(config.target_contact_margin >= 0) || !(config.push_offset >= 0) || !(config.push_approach_height >= 0))
    return make_error(ErrorCode::invalid_argument, "contact margin, push offset and approach height must be >= 0");
  if (!config.timing.limits.valid()) return make_error(ErrorCode::invalid_argument, "timing.limits are invalid");
  return std::unique_ptr<VoxelExecutor>(new VoxelExecutor(std::move(config)));
}

Result<Rollout> VoxelExecutor::do_run(const Skill& skill, const Task& task, Environment& env, const ExecOptions& options) {
  const auto run_start = Clock::now();
  // Frames only when they will be used; the environment records again afterwards.
  env.set_frame_recording(options.record_frames);
  struct RecordAgain {
    Environment& env;
    ~RecordAgain() { env.set_frame_recording(true); }
  } record_again{env};
  if (options.reset) {
    auto info = env.reset(task, options.seed);
    if (!info) return std::move(info).error();
  }
  // A robot model that does not fit the world is refused before anything moves.
  if (config_.arm)
    if (auto reading = checked_arm_reading(*config_.arm, env); !reading) return std::move(reading).error();
  // The other way round it still runs (the gripper alone is planned for), but not silently.
  static std::atomic<bool> warned_no_arm{false};  // once per process: a host runs many rollouts
  if (!config_.arm && env.arm_reading() && !warned_no_arm.exchange(true))
    log(LogLevel::warning, "lmp.executor",
        "the world reports an arm (Environment::arm_reading) but the executor has no robot model: motions are not "
        "checked against the arm (give VoxelExecutorConfig::arm, e.g. the 'mujoco-panda' preset)");
  auto optimiser = optimisers_->acquire(config_.optimiser);
  if (!optimiser) return std::move(optimiser).error();

  Rollout rollout;
  rollout.seed = options.seed;
  LmpContext ctx;
  ctx.object_names = env.object_names();
  ctx.seed = options.seed;
  ctx.control = options.control;
  LmpProvider provider(skill, options.code_generator, ctx);
  auto mapping = WorkspaceMapping::create(env.workspace(), GridShape::cube(config_.api.map_size));
  if (!mapping) return std::move(mapping).error();
  RolloutBackend backend(config_, env, *mapping, *(*optimiser)->optimiser, rollout, options.seed);
  VoxPoserApiConfig api_config = config_.api;
  api_config.gripper = config_.collision.gripper;
  auto api = VoxPoserApi::create(env, provider, *cache_, &backend, std::move(api_config));
  if (!api) return std::move(api).error();

  bool failed = false;
  for (std::size_t i = 0; i < skill.plan.steps.size() && !failed; ++i) {
    if (options.control.stop_requested()) return make_error(ErrorCode::cancelled, "rollout cancelled");
    if (options.control.expired()) return make_error(ErrorCode::deadline_exceeded, "rollout deadline passed");
    StepRecord rec;
    rec.step_index = static_cast<int>(i);
    rec.instruction = skill.plan.steps[i].instruction;
    rec.frame_begin = static_cast<int>(env.frame_count());
    backend.begin_step(rec.step_index);
    const auto t0 = Clock::now();
    const double motion_before = rollout.timings["execute"] + rollout.timings["reset"];
    auto result = (*api)->run_composer(rec.instruction, options.control);
    rec.seconds = since(t0);
    // The programs' own time: the step's minus its motions' (execute / reset).
    rollout.timings["programs"] += rec.seconds - (rollout.timings["execute"] + rollout.timings["reset"] - motion_before);
    rec.frame_end = static_cast<int>(env.frame_count());
    rec.gripper_action = backend.step_gripper_action();
    rec.end_state = env.state();
    rec.end_effector = env.end_effector();
    warn_if_opening_unmeasured(*rec.end_effector);
    if (!result) {
      Error e = std::move(result).error();
      if (is_stop(e)) return e;
      log(LogLevel::info, "lmp.executor", "step " + std::to_string(i) + " failed: " + e.describe());
      rec.error = e;
      rollout.errors.push_back(std::move(e));
      failed = true;
    } else {
      for (const auto& line : result->printed) log(LogLevel::debug, "lmp.program", line);
    }
    rollout.steps.push_back(std::move(rec));
  }
  rollout.frames = env.frames();
  rollout.model_usage = provider.usage();
  rollout.generated_code = provider.generated();
  rollout.success = !failed && env.success();
  rollout.timings["total"] = since(run_start);
  return rollout;
}

}  // namespace vireskill::lmp
