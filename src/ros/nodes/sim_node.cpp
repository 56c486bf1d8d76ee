// vireskill_sim_ros: the MuJoCo world as a ROS robot (docs/ros.md).
//
// Publishes what a robot with an RGB-D camera and a segmenter publishes —
// per camera RGB, depth (16UC1 mm), CameraInfo, instance masks (mono8) and
// their label map; joint states; TF for the cameras' optical frames, the
// tool and the arm's base — and serves the trajectory and gripper actions
// (control_msgs), the scene reset (vireskill_msgs/ResetScene) and the goal
// check (std_srvs/Trigger). Topic and service names are those of the
// configuration it prints (--print-config), which vireskill_ros reads.
//
// The joint trajectory is followed by the world's own controller: each
// point's tool pose (forward kinematics) at the point's timing. Test hooks,
// for trying a stack's failure handling: ~pause_cameras and ~pause_controller
// (std_srvs/SetBool) stop the cameras' publishing or leave goals unanswered.
//
//   vireskill_sim_ros [--config FILE] [--print-config] [--robot panda]
//                     [--tasks DIR] [--libero DIR] [--image-size N] [--timing]
#include <actionlib/server/simple_action_server.h>
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <control_msgs/GripperCommandAction.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <std_srvs/SetBool.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>
#include <vireskill_msgs/ResetScene.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>

#include "ros/nodes/node_common.hpp"
#include "ros/ros_support.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

namespace vr = vireskill::ros;
using namespace vireskill;

namespace {

constexpr const char* kFingerJoints[2] = {"finger_left_joint", "finger_right_joint"};

/// The configuration of this world for vireskill_ros: the link's defaults
/// with the world's two perception cameras, its fingers and its arm.
vr::NodeConfig world_config(const std::string& robot) {
  vr::NodeConfig c;
  auto& link = c.environment.link;
  link.cameras.clear();
  for (const char* name : {"front", "overhead"}) {
    vr::RosCamera cam;
    cam.name = name;
    link.cameras.push_back(cam);
  }
  link.gripper_joints = {kFingerJoints[0], kFingerJoints[1]};
  const auto executor = sim::executor_config(robot);
  link.gripper_max_opening = executor.collision.gripper.max_opening;
  c.environment.bridge.arm = executor.arm;
  if (executor.arm) {
    link.base_frame = "base";
  } else {
    link.trajectory_action.clear();
    link.tool_target_topic = "/tool_target";
  }
  c.executor = executor;
  return c;
}

sensor_msgs::Image image_msg(const Frame& f, const std_msgs::Header& header, const std::string& encoding) {
  sensor_msgs::Image m;
  m.header = header;
  m.width = static_cast<std::uint32_t>(f.width);
  m.height = static_cast<std::uint32_t>(f.height);
  m.encoding = encoding;
  m.is_bigendian = 0;
  if (encoding == "rgb8") {
    m.step = m.width * 3;
    m.data = f.rgb;
  } else if (encoding == "16UC1") {
    m.step = m.width * 2;
    m.data.resize(f.depth_mm.size() * 2);
    std::memcpy(m.data.data(), f.depth_mm.data(), m.data.size());
  } else {
    m.step = m.width;
    m.data = f.segments;
  }
  return m;
}

class SimNode {
 public:
  SimNode(std::unique_ptr<sim::MujocoEnvironment> env, vr::NodeConfig config, std::string tasks, std::string libero, bool timing)
      : env_(std::move(env)), config_(std::move(config)), tasks_(std::move(tasks)), libero_(std::move(libero)), timing_(timing) {
    const auto& link = config_.environment.link;
    for (const auto& cam : link.cameras) {
      Camera c;
      c.name = cam.name;
      const std::string base = "/" + cam.name;
      c.rgb = nh_.advertise<sensor_msgs::Image>(cam.rgb.empty() ? base + "/rgb/image_raw" : cam.rgb, 2);
      c.depth = nh_.advertise<sensor_msgs::Image>(cam.depth.empty() ? base + "/depth/image_raw" : cam.depth, 2);
      c.masks = nh_.advertise<sensor_msgs::Image>(cam.masks.empty() ? base + "/masks/image_raw" : cam.masks, 2);
      c.info = nh_.advertise<sensor_msgs::CameraInfo>(cam.camera_info.empty() ? base + "/rgb/camera_info" : cam.camera_info, 2);
      c.labels = nh_.advertise<std_msgs::String>(cam.labels.empty() ? base + "/masks/labels" : cam.labels, 2, /*latch=*/true);
      c.frame_id = cam.optical_frame.empty() ? cam.name + "_optical" : cam.optical_frame;
      cameras_.push_back(std::move(c));
    }
    joint_states_ = nh_.advertise<sensor_msgs::JointState>(link.joint_states, 8);
    ::ros::NodeHandle priv("~");
    services_.push_back(nh_.advertiseService(link.reset_service, &SimNode::on_reset, this));
    services_.push_back(nh_.advertiseService(link.goal_service, &SimNode::on_goal, this));
    services_.push_back(priv.advertiseService("pause_cameras", &SimNode::on_pause_cameras, this));
    services_.push_back(priv.advertiseService("pause_controller", &SimNode::on_pause_controller, this));
    if (!link.trajectory_action.empty()) {
      trajectory_ = std::make_unique<TrajectoryServer>(nh_, link.trajectory_action,
                                                       [this](const control_msgs::FollowJointTrajectoryGoalConstPtr& goal) { on_trajectory(goal); }, false);
      trajectory_->start();
    }
    gripper_ = std::make_unique<GripperServer>(nh_, link.gripper_action, [this](const control_msgs::GripperCommandGoalConstPtr& goal) { on_gripper(goal); }, false);
    gripper_->start();
    if (!link.tool_target_topic.empty())
      tool_target_ = nh_.subscribe<geometry_msgs::PoseStamped>(link.tool_target_topic, 1000, [this](const geometry_msgs::PoseStampedConstPtr& m) {
        on_tool_target(*m);
      });
    // Joint states and TF at 50 Hz, images at 10 Hz: the world stands still
    // between motions, so the newest snapshot is what the sensors see now.
    timer_ = nh_.createWallTimer(::ros::WallDuration(0.02), [this](const ::ros::WallTimerEvent&) { tick(); });
  }

 private:
  using TrajectoryServer = actionlib::SimpleActionServer<control_msgs::FollowJointTrajectoryAction>;
  using GripperServer = actionlib::SimpleActionServer<control_msgs::GripperCommandAction>;
  struct Camera {
    std::string name, frame_id;
    ::ros::Publisher rgb, depth, masks, info, labels;
    std::optional<Frame> frame;
    std::map<std::string, std::string> part_of;  // its labels' owners
    std::string labels_sent;                     // the label map last published
  };

  /// The world's state as the sensors give it, snapshotted under the world's lock.
  /// The robot's own sensors now (cheap: no rendering).
  void snapshot_robot() {
    have_scene_ = true;
    ee_ = env_->end_effector();
    if (auto arm = env_->arm()) {
      arm_joints_ = arm->joints;
      arm_names_ = arm->model->joint_names();
      base_ = Pose{arm->base.translation(), Eigen::Quaterniond(arm->base.rotation())};
    }
  }

  /// The cameras' images now (two render passes per camera).
  void snapshot_cameras() {
    for (auto& cam : cameras_) {
      auto f = env_->perception_frame(cam.name);
      if (!f) {
        log(LogLevel::warning, "sim_ros", "camera '" + cam.name + "': " + f.error().message);
        cam.frame.reset();
        continue;
      }
      cam.frame = std::move(*f);
      relabel(*cam.frame);
      cam.part_of.clear();
      for (const auto& l : cam.frame->segment_labels)
        if (auto owner = env_->owner_of(l)) cam.part_of[l] = *owner;
    }
  }

  /// The world numbers a frame's segments in the order they appear; the
  /// published masks use one order per scene (its names, then the robot), so
  /// the label map changes only on a reset and can never be paired with
  /// masks of another numbering.
  void relabel(Frame& f) {
    std::vector<std::string> order = env_->object_names();
    order.emplace_back(Frame::kRobotSegmentLabel);
    std::vector<std::uint8_t> map(f.segment_labels.size() + 1, 0);
    for (std::size_t k = 0; k < f.segment_labels.size(); ++k) {
      auto it = std::find(order.begin(), order.end(), f.segment_labels[k]);
      if (it == order.end()) it = order.insert(order.end(), f.segment_labels[k]);
      map[k + 1] = static_cast<std::uint8_t>(std::min<std::ptrdiff_t>(255, it - order.begin() + 1));
    }
    for (auto& seg : f.segments) seg = map[seg];
    if (order.size() > 255) order.resize(255);
    f.segment_labels = std::move(order);
  }

  /// Publishes the snapshot stamped `stamp` (all of one instant); images too when `images`.
  void publish(const ::ros::Time& stamp, bool images) {
    std::lock_guard lock(publish_mutex_);
    if (!have_scene_ || busy_) return;
    images = images && images_ready_;
    std::vector<geometry_msgs::TransformStamped> tfs;
    auto tf = [&](const std::string& child, const Pose& p) {
      geometry_msgs::TransformStamped t;
      t.header.stamp = stamp;
      t.header.frame_id = config_.environment.link.world_frame;
      t.child_frame_id = child;
      t.transform = vr::transform_msg(p);
      tfs.push_back(t);
    };
    // The tool frame's z points along the approach: the waypoint pose turned by the link's tool rotation back.
    const auto& r = config_.environment.link.tool_rotation;
    const Eigen::Quaterniond tool_rotation(r[3], r[0], r[1], r[2]);
    tf(config_.environment.link.tool_frame, Pose{ee_.pose.position, ee_.pose.orientation * tool_rotation.inverse()});
    if (arm_joints_.size() > 0) tf(config_.environment.link.base_frame.empty() ? "base" : config_.environment.link.base_frame, base_);
    sensor_msgs::JointState js;
    js.header.stamp = stamp;
    js.name = arm_names_;
    js.position.assign(arm_joints_.data(), arm_joints_.data() + arm_joints_.size());
    const double half_gap = 0.5 * ee_.gripper_opening * config_.environment.link.gripper_max_opening;
    for (const char* finger : kFingerJoints) {
      js.name.emplace_back(finger);
      js.position.push_back(half_gap);
    }
    if (images && !cameras_paused_) {
      for (auto& cam : cameras_) {
        if (!cam.frame || !cam.frame->camera) continue;
        const FrameCamera& fc = *cam.frame->camera;
        // OpenGL camera (x right, y up, looking along -z) -> optical (x right, y down, z forward).
        Eigen::Matrix3d optical;
        optical.col(0) = fc.rotation.col(0);
        optical.col(1) = -fc.rotation.col(1);
        optical.col(2) = -fc.rotation.col(2);
        tf(cam.frame_id, Pose{fc.position, Eigen::Quaterniond(optical)});
      }
    }
    broadcaster_.sendTransform(tfs);
    joint_states_.publish(js);
    if (!images || cameras_paused_) return;
    for (auto& cam : cameras_) {
      if (!cam.frame) continue;
      const Frame& f = *cam.frame;
      std_msgs::Header h;
      h.stamp = stamp;
      h.frame_id = cam.frame_id;
      // The label map first: masks are read against the newest map stamped at or before them.
      // (Latched, and sent again only when it changes: a map holds until the next.)
      const std::string map = nlohmann::json{{"labels", f.segment_labels}, {"part_of", cam.part_of}}.dump();
      if (map != cam.labels_sent) {
        nlohmann::json labels = nlohmann::json::parse(map);
        labels["stamp"] = stamp.toSec();
        std_msgs::String m;
        m.data = labels.dump();
        cam.labels.publish(m);
        cam.labels_sent = map;
      }
      sensor_msgs::CameraInfo info;
      info.header = h;
      info.width = static_cast<std::uint32_t>(f.width);
      info.height = static_cast<std::uint32_t>(f.height);
      const double fpx = 0.5 * f.height / std::tan(0.5 * f.camera->fovy_degrees * 3.14159265358979323846 / 180.0);
      info.K = {fpx, 0, 0.5 * (f.width - 1), 0, fpx, 0.5 * (f.height - 1), 0, 0, 1};
      info.P = {fpx, 0, 0.5 * (f.width - 1), 0, 0, fpx, 0.5 * (f.height - 1), 0, 0, 0, 1, 0};
      info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      info.distortion_model = "plumb_bob";
      info.D = {0, 0, 0, 0, 0};
      cam.info.publish(info);
      cam.rgb.publish(image_msg(f, h, "rgb8"));
      cam.depth.publish(image_msg(f, h, "16UC1"));
      cam.masks.publish(image_msg(f, h, "mono8"));
    }
  }

  void tick() {
    ++ticks_;
    if (std::unique_lock world(world_mutex_, std::try_to_lock);
        world.owns_lock() && images_due_ && std::chrono::steady_clock::now() >= *images_due_)
      return render_cameras();
    publish(::ros::Time::now(), ticks_ % 5 == 0);
  }

  /// Runs `change` on the world with the sensors quiet; the sensors then
  /// show the new state, stamped after `done` (a result or a reply) is sent.
  /// A change that returns false moved nothing: the last snapshot stands
  /// (published again with a new stamp, not rendered again).
  template <class Change, class Done>
  void change_world(Change change, Done done, bool render_now = true) {
    std::lock_guard world(world_mutex_);
    {
      std::lock_guard lock(publish_mutex_);
      busy_ = true;
    }
    const bool moved = change();
    done();
    const bool render = moved || !have_scene_;
    // The robot's state at once, the cameras once rendered (as a robot's
    // joint encoders report faster than its camera's frames).
    snapshot_robot();
    {
      std::lock_guard lock(publish_mutex_);
      busy_ = false;
      images_ready_ = !render;
    }
    publish(::ros::Time::now(), !render);
    if (!render) return;
    if (!render_now) {  // a stream of targets: the cameras once it pauses (tick())
      images_due_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(30);
      return;
    }
    render_cameras();
  }

  /// The cameras' snapshot of the world as it is now, published. Called with the world's lock.
  void render_cameras() {
    images_due_.reset();
    const auto t0 = std::chrono::steady_clock::now();
    snapshot_cameras();
    if (timing_)
      std::printf("sim_ros timing: snapshot %.2f ms\n", 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()),
          std::fflush(stdout);
    {
      std::lock_guard lock(publish_mutex_);
      images_ready_ = true;
    }
    publish(::ros::Time::now(), true);
  }

  bool on_reset(vireskill_msgs::ResetScene::Request& req, vireskill_msgs::ResetScene::Response& res) {
    Task task;
    task.id = req.task_id;
    if (!req.task_json.empty()) {
      auto t = task_from_json(req.task_json);
      if (!t) return fail(res, t.error()), true;
      task = *t;
    }
    if (req.describe_only) {
      auto defs = sim::load_task_sources(tasks_, libero_);
      if (!defs) return fail(res, defs.error()), true;
      for (const auto& d : *defs)
        if (d.task.id == task.id) {
          res.success = true;
          res.description = d.task.description;
          return true;
        }
      return fail(res, Error{ErrorCode::not_found, "no task '" + task.id + "'"}), true;
    }
    Result<SceneInfo> info = make_error(ErrorCode::internal, "");
    change_world(
        [&] {
          info = env_->reset(task, req.seed);
          target_ = env_->end_effector().pose;
          gripper_command_ = 1.0;
          return true;
        },
        // Readings stamped after this instant show the new scene (they are published after it).
        [&] { res.ready = ::ros::Time::now(); });
    if (!info) return fail(res, info.error()), true;
    res.success = true;
    res.object_names = info->object_names;
    const Aabb& w = info->workspace;
    res.workspace = {w.min.x(), w.min.y(), w.min.z(), w.max.x(), w.max.y(), w.max.z()};
    return true;
  }

  static void fail(vireskill_msgs::ResetScene::Response& res, const Error& e) {
    res.success = false;
    res.error_code = std::string(to_string(e.code));
    res.message = e.message;
  }

  bool on_goal(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard world(world_mutex_);
    res.success = env_->success();
    res.message = res.success ? "the goal holds" : "the goal does not hold";
    return true;
  }

  bool on_pause_cameras(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    cameras_paused_ = req.data;
    res.success = true;
    return true;
  }
  bool on_pause_controller(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    controller_paused_ = req.data;
    res.success = true;
    return true;
  }

  /// A paused controller accepts goals and never answers, until cancelled.
  template <class Server>
  bool wait_while_paused(Server& server) {
    while (controller_paused_ && ::ros::ok()) {
      if (server.isPreemptRequested()) {
        server.setPreempted();
        return false;
      }
      ::ros::WallDuration(0.01).sleep();
    }
    return true;
  }

  void on_trajectory(const control_msgs::FollowJointTrajectoryGoalConstPtr& goal) {
    if (!wait_while_paused(*trajectory_)) return;
    control_msgs::FollowJointTrajectoryResult result;
    // Each point's tool pose (forward kinematics), at the speed its timing asks for.
    Result<FollowReport> report = FollowReport{};
    int code = result.SUCCESSFUL;
    std::string why;
    auto reject = [&](int c, std::string w) {
      code = c;
      why = std::move(w);
    };
    change_world(
        [&] {
          auto arm = env_->arm();
          if (!arm) return reject(result.INVALID_GOAL, "this world has no arm"), false;
          const auto names = arm->model->joint_names();
          std::vector<int> column(names.size(), -1);
          for (std::size_t i = 0; i < names.size(); ++i)
            for (std::size_t k = 0; k < goal->trajectory.joint_names.size(); ++k)
              if (goal->trajectory.joint_names[k] == names[i]) column[i] = static_cast<int>(k);
          for (std::size_t i = 0; i < names.size(); ++i)
            if (column[i] < 0) return reject(result.INVALID_JOINTS, "the goal has no joint '" + names[i] + "'"), false;
          Trajectory t;
          Pose prev = target_;
          double prev_time = 0.0;
          const auto& b = config_.environment.bridge;
          for (const auto& point : goal->trajectory.points) {
            if (point.positions.size() != goal->trajectory.joint_names.size())
              return reject(result.INVALID_GOAL, "a point's size differs from joint_names'"), false;
            Eigen::VectorXd q(static_cast<Eigen::Index>(names.size()));
            for (std::size_t i = 0; i < names.size(); ++i)
              q[static_cast<Eigen::Index>(i)] = point.positions[static_cast<std::size_t>(column[i])];
            Waypoint w;
            w.pose = tool_for_model_tcp(arm->model->forward(q), arm->base);
            w.gripper = gripper_command_;
            const double dt = std::max(1e-3, point.time_from_start.toSec() - prev_time);
            const double d = (w.pose.position - prev.position).norm();
            const double angle = prev.orientation.angularDistance(w.pose.orientation);
            w.speed_scale = std::clamp(std::max(d / (b.max_linear_speed * dt), angle / (b.max_angular_speed * dt)), 0.02, 1.0);
            prev = w.pose;
            prev_time = point.time_from_start.toSec();
            t.waypoints.push_back(w);
          }
          if (t.empty()) return false;
          report = env_->follow(t, -1);
          target_ = t.waypoints.back().pose;
          if (!report) return reject(result.INVALID_GOAL, report.error().message), true;
          for (auto o : report->outcomes)
            if (o == WaypointOutcome::collided) return reject(result.PATH_TOLERANCE_VIOLATED, "collided"), true;
          if (!report->outcomes.empty() && report->outcomes.back() == WaypointOutcome::stalled)
            reject(result.GOAL_TOLERANCE_VIOLATED, "stalled short of the last point");
          return true;
        },
        [&] {
          result.error_code = code;
          result.error_string = why;
          if (code == result.SUCCESSFUL) trajectory_->setSucceeded(result);
          else trajectory_->setAborted(result, why);
        });
  }

  void on_gripper(const control_msgs::GripperCommandGoalConstPtr& goal) {
    if (!wait_while_paused(*gripper_)) return;
    const double max = config_.environment.link.gripper_max_opening;
    const double opening = std::clamp(goal->command.position / max, 0.0, 1.0);
    control_msgs::GripperCommandResult result;
    Result<FollowReport> report = FollowReport{};
    change_world(
        [&] {
          if (std::abs(opening - gripper_command_) < 1e-9) return false;  // already there: nothing moves
          Trajectory t;
          Waypoint w;
          w.pose = target_;
          w.gripper = opening;
          t.waypoints.push_back(w);
          report = env_->follow(t, -1);
          gripper_command_ = opening;
          return true;
        },
        [&] {
          if (!report) {
            gripper_->setAborted(result, report.error().message);
            return;
          }
          const double measured = env_->end_effector().gripper_opening * max;
          result.position = measured;
          result.stalled = measured > goal->command.position + 0.002;  // closed on something
          result.reached_goal = !result.stalled;
          gripper_->setSucceeded(result);
        });
  }

  void on_tool_target(const geometry_msgs::PoseStamped& m) {
    const auto& r = config_.environment.link.tool_rotation;
    const Pose tcp = vr::pose_of(m.pose);
    Waypoint w;
    w.pose = Pose{tcp.position, tcp.orientation * Eigen::Quaterniond(r[3], r[0], r[1], r[2])};
    w.gripper = gripper_command_;
    change_world(
        [&] {
          Trajectory t;
          t.waypoints.push_back(w);
          if (auto report = env_->follow(t, -1); !report) log(LogLevel::warning, "sim_ros", report.error().message);
          target_ = w.pose;
          return true;
        },
        [] {}, /*render_now=*/false);
  }

  std::unique_ptr<sim::MujocoEnvironment> env_;
  vr::NodeConfig config_;
  std::string tasks_, libero_;
  bool timing_ = false;  // --timing: each snapshot's rendering time on stdout
  ::ros::NodeHandle nh_;
  std::vector<Camera> cameras_;
  ::ros::Publisher joint_states_;
  std::vector<::ros::ServiceServer> services_;
  std::unique_ptr<TrajectoryServer> trajectory_;
  std::unique_ptr<GripperServer> gripper_;
  ::ros::Subscriber tool_target_;
  ::ros::WallTimer timer_;
  tf2_ros::TransformBroadcaster broadcaster_;
  std::mutex world_mutex_;    // the MuJoCo world: one user at a time
  std::mutex publish_mutex_;  // the snapshot below
  bool busy_ = false, have_scene_ = false;
  bool images_ready_ = false;  // the cameras' snapshot shows the world as it is
  std::optional<std::chrono::steady_clock::time_point> images_due_;  // render then (after a stream of tool targets); world lock
  std::atomic<bool> cameras_paused_{false}, controller_paused_{false};
  EndEffectorState ee_;
  Eigen::VectorXd arm_joints_;
  std::vector<std::string> arm_names_;
  Pose base_, target_;
  double gripper_command_ = 1.0;
  std::uint64_t ticks_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  bool help = false;
  vr::argument(argc, argv, "--help", &help);
  if (help) {
    std::printf("usage: vireskill_sim_ros [--config FILE] [--print-config] [--robot panda|floating]\n"
                "                         [--tasks DIR] [--libero DIR] [--image-size N] [--timing]   (docs/ros.md)\n");
    return 0;
  }
  bool print = false;
  vr::argument(argc, argv, "--print-config", &print);
  std::string robot = vr::argument(argc, argv, "--robot");
  if (robot.empty()) robot = "panda";
  if (robot != "panda" && robot != "floating") {
    std::fprintf(stderr, "vireskill_sim_ros: --robot is panda or floating, not '%s'\n", robot.c_str());
    return 2;
  }
  vr::NodeConfig config = world_config(robot);
  if (const std::string path = vr::argument(argc, argv, "--config"); !path.empty()) {
    auto text = vr::read_text_file(path);
    auto read = text ? vr::node_config_from_json(*text) : Result<vr::NodeConfig>(text.error());
    if (!read) {
      std::fprintf(stderr, "vireskill_sim_ros: %s\n", read.error().describe().c_str());
      return 2;
    }
    config = std::move(*read);
  }
  if (print) {
    std::printf("%s\n", vr::to_json(config).c_str());
    return 0;
  }
  ::ros::init(argc, argv, "vireskill_sim");
  sim::MujocoEnvironmentOptions options;
  options.robot = robot;
  options.frame_rate_hz = 0;  // the node publishes its own images
  options.tasks_directory = vr::argument(argc, argv, "--tasks");
  options.libero_directory = vr::argument(argc, argv, "--libero");
  if (const std::string size = vr::argument(argc, argv, "--image-size"); !size.empty())
    options.image_width = options.image_height = std::stoi(size);
  auto env = sim::MujocoEnvironment::create(options);
  if (!env) {
    std::fprintf(stderr, "vireskill_sim_ros: %s\n", env.error().describe().c_str());
    return 1;
  }
  bool timing = false;
  vr::argument(argc, argv, "--timing", &timing);
  // What vireskill_ros needs to drive this world, for a launch file without a config file.
  ::ros::param::set("/vireskill/node_config", vr::to_json(config));
  SimNode node(std::move(*env), std::move(config), options.tasks_directory, options.libero_directory, timing);
  ::ros::AsyncSpinner spinner(2);  // services and the timer; the action servers have their own threads
  spinner.start();
  ::ros::waitForShutdown();
  return 0;
}
