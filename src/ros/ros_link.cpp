// RosLink: bridge::RobotLink over roscpp, actionlib and tf2. Inside
// namespace vireskill::ros every ROS name is written ::ros:: (ours shadows it).
#include <actionlib/client/simple_action_client.h>
#include <control_msgs/FollowJointTrajectoryAction.h>
#include <control_msgs/GripperCommandAction.h>
#include <geometry_msgs/PoseStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <unistd.h>
#include <vireskill_msgs/ResetScene.h>

#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <iostream>
#include <limits>
#include <optional>
#include <mutex>
#include <nlohmann/json.hpp>

#include "ros/ros_support.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/ros/ros_environment.hpp"

namespace vireskill::ros {
namespace {

constexpr const char* kSource = "ros";
using TrajectoryClient = actionlib::SimpleActionClient<control_msgs::FollowJointTrajectoryAction>;
using GripperClient = actionlib::SimpleActionClient<control_msgs::GripperCommandAction>;

std::string or_default(const std::string& v, const std::string& fallback) { return v.empty() ? fallback : v; }

/// A label map as the segmenter publishes it, valid for masks stamped at or after `stamp`.
struct LabelMap {
  double stamp = 0.0;
  std::vector<std::string> labels;
  std::map<std::string, std::string> part_of;
};

Result<LabelMap> parse_labels(const std::string& text, const std::string& topic) {
  try {
    const auto j = nlohmann::json::parse(text);
    LabelMap m;
    if (!j.is_object() || !j.contains("labels") || !j["labels"].is_array())
      return make_error(ErrorCode::parse_error, topic + ": expected {\"stamp\": s, \"labels\": [...]}");
    if (j.contains("stamp")) m.stamp = j["stamp"].get<double>();
    for (const auto& l : j["labels"]) m.labels.push_back(l.get<std::string>());
    if (m.labels.size() > 255) return make_error(ErrorCode::parse_error, topic + ": more than 255 labels");
    if (j.contains("part_of"))
      for (const auto& [part, owner] : j["part_of"].items()) m.part_of[part] = owner.get<std::string>();
    return m;
  } catch (const std::exception& e) {
    return make_error(ErrorCode::parse_error, topic + ": " + e.what());
  }
}

}  // namespace

struct RosLink::Impl {
  RosLinkConfig config;
  std::unique_ptr<::ros::NodeHandle> nh;
  ::ros::CallbackQueue queue;
  std::unique_ptr<::ros::AsyncSpinner> spinner;
  std::unique_ptr<tf2_ros::Buffer> tf;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener;
  Eigen::Quaterniond tool_rotation = Eigen::Quaterniond::Identity();

  struct Camera {
    RosCamera topics;
    std::deque<sensor_msgs::ImageConstPtr> rgb, depth, masks;
    sensor_msgs::CameraInfoConstPtr info;
    std::deque<LabelMap> labels;
    std::vector<::ros::Subscriber> subscribers;
    // The last image handed out, converted and placed: planning asks for
    // the same one many times between two motions.
    sensor_msgs::ImageConstPtr last_rgb;
    double last_labels = -1.0;  // the stamp of the label map it was read with
    std::optional<bridge::CameraImage> last_image;
  };
  std::vector<Camera> cameras;
  sensor_msgs::JointStateConstPtr joints;
  sensor_msgs::JointStateConstPtr last_joints;  // the reading last handed out, and what it became
  std::optional<bridge::RobotState> last_robot;
  std::vector<::ros::Subscriber> subscribers;
  std::unique_ptr<TrajectoryClient> trajectory;
  std::unique_ptr<GripperClient> gripper;
  double last_trajectory_result = 0.0, last_gripper_result = 0.0;  // the servers' result stamps
  double gripper_position = -1.0;  // m, from the last gripper result (when no finger joints are read)
  ::ros::Publisher tool_target;
  ::ros::ServiceClient reset_client, goal_client;

  std::mutex mutex;  // the buffers above, written on the spinner thread
  std::condition_variable arrived;
  /// Readings must be stamped at or after this: the last reset's or motion's end.
  double data_after = 0.0;
  /// Set by a reset until the next motion: the robot (or the sim standing in
  /// for it) may just have been (re)started, and its topics take a moment to
  /// reconnect, so the first readings are waited for up to connect_timeout.
  bool after_reset = false;
  /// Only readings stamped at or after `stamp` count from now on: the end of
  /// a reset (`reset`) or of a motion. Called with the mutex held.
  void readings_from(double stamp, bool reset) {
    data_after = stamp;
    after_reset = reset;
  }
  [[nodiscard]] double first_wait(double max_age) const { return after_reset ? std::max(max_age, config.connect_timeout) : max_age; }
  /// How long a transform sent with a reading may lag behind it.
  [[nodiscard]] double tf_wait() const { return after_reset ? config.connect_timeout : 0.2; }

  static constexpr std::size_t kKeep = 6;  // images kept per stream, to pair stamps

  template <class Ptr>
  void keep(std::deque<Ptr>& q, const Ptr& m) {
    std::lock_guard lock(mutex);
    q.push_back(m);
    while (q.size() > kKeep) q.pop_front();
    arrived.notify_all();
  }

  /// Waits (releasing `lock`) until `ready()` or `seconds` pass.
  template <class Ready>
  bool wait_for(std::unique_lock<std::mutex>& lock, double seconds, Ready ready) {
    return arrived.wait_for(lock, std::chrono::duration<double>(std::max(0.0, seconds)), ready);
  }

  /// `frame` in the world at `stamp` (0: the newest), waiting up to `timeout`.
  /// Polled every millisecond: tf2's own wait sleeps 10 ms at a time, which a
  /// transform sent with a reading but arriving just after it would cost.
  Result<Pose> lookup(const std::string& frame, double stamp, double timeout) {
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(timeout);
    std::string why;
    for (;;) {
      try {
        const auto t = tf->lookupTransform(config.world_frame, frame, ::ros::Time(stamp));
        return pose_of(t.transform);
      } catch (const tf2::TransformException& e) {
        why = e.what();
      }
      if (::ros::WallTime::now() >= deadline) break;
      ::ros::WallDuration(0.001).sleep();
    }
    return make_error(ErrorCode::environment_error, "ros: no transform " + config.world_frame + " <- " + frame + ": " + why);
  }

  /// The newest transform of `frame`, once it is stamped at or after `after` (waiting up to `timeout`).
  Result<Pose> lookup_after(const std::string& frame, double after, double timeout) {
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(timeout);
    std::string why = "nothing received since the robot last moved";
    for (;;) {
      try {
        const auto t = tf->lookupTransform(config.world_frame, frame, ::ros::Time(0));
        if (t.header.stamp.toSec() >= after) return pose_of(t.transform);
      } catch (const tf2::TransformException& e) {
        why = e.what();
      }
      if (::ros::WallTime::now() >= deadline) break;
      ::ros::WallDuration(0.001).sleep();
    }
    return make_error(ErrorCode::environment_error, "ros: no transform " + config.world_frame + " <- " + frame + ": " + why);
  }

  /// The newest synchronised image of `cam` stamped at or after data_after; a
  /// reason otherwise. Called with the mutex held.
  Result<bridge::CameraImage> newest(Camera& cam, double max_age, double now) {
    const double tol = config.sync_tolerance;
    if (!cam.info) return make_error(ErrorCode::environment_error, "ros: camera '" + cam.topics.name + "': no CameraInfo yet");
    for (auto it = cam.rgb.rbegin(); it != cam.rgb.rend(); ++it) {
      const double t = (*it)->header.stamp.toSec();
      auto match = [&](const std::deque<sensor_msgs::ImageConstPtr>& q) -> sensor_msgs::ImageConstPtr {
        for (auto m = q.rbegin(); m != q.rend(); ++m)
          if (std::abs((*m)->header.stamp.toSec() - t) <= tol) return *m;
        return nullptr;
      };
      auto depth = match(cam.depth), masks = match(cam.masks);
      if (!depth || !masks) continue;
      // The map stamped with the masks themselves when there is one (a
      // segmenter whose numbering changes per image), else the newest one
      // stamped before them.
      const LabelMap* labels = nullptr;
      for (auto l = cam.labels.rbegin(); l != cam.labels.rend(); ++l)
        if (std::abs(l->stamp - t) <= tol) {
          labels = &*l;
          break;
        }
      for (auto l = cam.labels.rbegin(); l != cam.labels.rend() && !labels; ++l)
        if (l->stamp <= t) labels = &*l;
      if (!labels) continue;
      // Strictly after: an image from just before a short motion shows the scene before it.
      if (t < data_after)
        return make_error(ErrorCode::environment_error, "ros: camera '" + cam.topics.name + "': no image since the robot last moved");
      if (now - t > max_age)
        return make_error(ErrorCode::environment_error, "ros: camera '" + cam.topics.name + "': newest image is " +
                                                            std::to_string(now - t) + " s old (the limit is " + std::to_string(max_age) + " s)");
      if (cam.last_image && cam.last_rgb == *it && cam.last_labels == labels->stamp) return *cam.last_image;
      auto image = camera_image(cam.topics.name, **it, *depth, *masks, *cam.info);
      if (!image) return image.error();
      image->labels = labels->labels;
      image->part_of = labels->part_of;
      image->optical_pose.position.setConstant(std::numeric_limits<double>::quiet_NaN());  // placed by cameras()
      cam.last_rgb = *it;
      cam.last_labels = labels->stamp;
      cam.last_image = *image;
      return image;
    }
    if (cam.rgb.empty())
      return make_error(ErrorCode::environment_error, "ros: camera '" + cam.topics.name + "': no image received on " + cam.topics.rgb);
    return make_error(ErrorCode::environment_error,
                      "ros: camera '" + cam.topics.name + "': no RGB image has depth, masks and a label map within " +
                          std::to_string(tol) + " s of its stamp");
  }

  double opening_of(const sensor_msgs::JointState& js) const {
    if (config.gripper_joints.empty())
      return gripper_position < 0 ? 1.0 : std::clamp(gripper_position / config.gripper_max_opening, 0.0, 1.0);
    double gap = 0.0;
    for (const auto& name : config.gripper_joints)
      for (std::size_t i = 0; i < js.name.size() && i < js.position.size(); ++i)
        if (js.name[i] == name) gap += js.position[i];
    return std::clamp(gap / config.gripper_max_opening, 0.0, 1.0);
  }

  /// Sends `goal` and waits up to `limit` s for its result (cancelling it
  /// then); readings count from the result's stamp on.
  template <class Client, class Goal>
  Result<void> run_goal(Client& client, const Goal& goal, double limit, const char* what, const std::string& action,
                        const double& result_topic_stamp) {
    const double sent = ::ros::Time::now().toSec();
    client.sendGoal(goal);
    if (!client.waitForResult(::ros::Duration(limit))) {
      client.cancelGoal();
      return make_error(ErrorCode::environment_error, std::string("ros: the ") + what + " at " + action + " did not finish within " +
                                                          std::to_string(limit) + " s (the goal was cancelled)");
    }
    const double done = result_stamp(result_topic_stamp, sent, ::ros::Time::now().toSec());
    std::lock_guard lock(mutex);
    readings_from(done, false);
    return {};
  }

  /// The stamp of the newest result on `stamp` after `since`, waited for briefly (it
  /// travels on its own topic); `fallback` when it does not come.
  double result_stamp(const double& stamp, double since, double fallback) {
    std::unique_lock lock(mutex);
    wait_for(lock, 0.5, [&] { return stamp >= since; });
    return stamp >= since ? stamp : fallback;
  }
};

RosLink::RosLink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RosLink::~RosLink() {
  if (impl_ && impl_->spinner) impl_->spinner->stop();
}

Result<std::shared_ptr<RosLink>> RosLink::create(RosLinkConfig config) {
  if (auto ok = validate(config); !ok) return ok.error();
  if (auto ok = ensure_ros(config.node_name); !ok) return ok.error();
  auto impl = std::make_unique<Impl>();
  Impl& s = *impl;
  s.config = std::move(config);
  const auto& c = s.config;
  s.tool_rotation = Eigen::Quaterniond(c.tool_rotation[3], c.tool_rotation[0], c.tool_rotation[1], c.tool_rotation[2]).normalized();
  s.nh = std::make_unique<::ros::NodeHandle>();
  s.nh->setCallbackQueue(&s.queue);
  s.tf = std::make_unique<tf2_ros::Buffer>(::ros::Duration(30.0));
  s.tf_listener = std::make_unique<tf2_ros::TransformListener>(*s.tf);

  for (const RosCamera& topics : c.cameras) {
    Impl::Camera cam;
    cam.topics = topics;
    const std::string base = "/" + topics.name;
    cam.topics.rgb = or_default(topics.rgb, base + "/rgb/image_raw");
    cam.topics.depth = or_default(topics.depth, base + "/depth/image_raw");
    cam.topics.camera_info = or_default(topics.camera_info, base + "/rgb/camera_info");
    cam.topics.masks = or_default(topics.masks, base + "/masks/image_raw");
    cam.topics.labels = or_default(topics.labels, base + "/masks/labels");
    s.cameras.push_back(std::move(cam));
  }
  // Subscribed once the cameras' vector is final (the callbacks hold their camera's address).
  for (std::size_t k = 0; k < s.cameras.size(); ++k) {
    Impl::Camera* cam = &s.cameras[k];
    auto& subs = cam->subscribers;
    subs.push_back(s.nh->subscribe<sensor_msgs::Image>(cam->topics.rgb, 4, [&s, cam](const sensor_msgs::ImageConstPtr& m) { s.keep(cam->rgb, m); }));
    subs.push_back(s.nh->subscribe<sensor_msgs::Image>(cam->topics.depth, 4, [&s, cam](const sensor_msgs::ImageConstPtr& m) { s.keep(cam->depth, m); }));
    subs.push_back(s.nh->subscribe<sensor_msgs::Image>(cam->topics.masks, 4, [&s, cam](const sensor_msgs::ImageConstPtr& m) { s.keep(cam->masks, m); }));
    subs.push_back(s.nh->subscribe<sensor_msgs::CameraInfo>(cam->topics.camera_info, 2, [&s, cam](const sensor_msgs::CameraInfoConstPtr& m) {
      std::lock_guard lock(s.mutex);
      cam->info = m;
    }));
    subs.push_back(s.nh->subscribe<std_msgs::String>(cam->topics.labels, 4, [&s, cam](const std_msgs::StringConstPtr& m) {
      auto labels = parse_labels(m->data, cam->topics.labels);
      if (!labels) {
        log(LogLevel::warning, kSource, labels.error().message);
        return;
      }
      std::lock_guard lock(s.mutex);
      cam->labels.push_back(std::move(*labels));
      while (cam->labels.size() > Impl::kKeep) cam->labels.pop_front();
      s.arrived.notify_all();
    }));
  }
  s.subscribers.push_back(s.nh->subscribe<sensor_msgs::JointState>(c.joint_states, 8, [&s](const sensor_msgs::JointStateConstPtr& m) {
    std::lock_guard lock(s.mutex);
    s.joints = m;
    s.arrived.notify_all();
  }));
  s.spinner = std::make_unique<::ros::AsyncSpinner>(1, &s.queue);
  s.spinner->start();

  auto connect = [&](auto& client, const std::string& name, double& result_stamp, auto result_tag) -> Result<void> {
    using Client = typename std::remove_reference_t<decltype(client)>::element_type;
    client = std::make_unique<Client>(*s.nh, name, false);
    using ActionResult = typename decltype(result_tag)::type;
    s.subscribers.push_back(s.nh->template subscribe<ActionResult>(name + "/result", 4, [&s, &result_stamp](const typename ActionResult::ConstPtr& m) {
      std::lock_guard lock(s.mutex);
      result_stamp = std::max(result_stamp, m->header.stamp.toSec());
      s.arrived.notify_all();
    }));
    if (!client->waitForServer(::ros::Duration(c.connect_timeout)))
      return make_error(ErrorCode::environment_error, "ros: no action server at " + name + " within " + std::to_string(c.connect_timeout) + " s");
    return {};
  };
  if (!c.trajectory_action.empty())
    if (auto ok = connect(s.trajectory, c.trajectory_action, s.last_trajectory_result,
                          std::type_identity<control_msgs::FollowJointTrajectoryActionResult>{});
        !ok)
      return ok.error();
  if (!c.gripper_action.empty())
    if (auto ok = connect(s.gripper, c.gripper_action, s.last_gripper_result, std::type_identity<control_msgs::GripperCommandActionResult>{}); !ok)
      return ok.error();
  if (!c.tool_target_topic.empty()) s.tool_target = s.nh->advertise<geometry_msgs::PoseStamped>(c.tool_target_topic, 4);
  if (!c.reset_service.empty()) s.reset_client = s.nh->serviceClient<vireskill_msgs::ResetScene>(c.reset_service);
  if (!c.goal_service.empty()) s.goal_client = s.nh->serviceClient<std_srvs::Trigger>(c.goal_service);
  return std::shared_ptr<RosLink>(new RosLink(std::move(impl)));
}

const RosLinkConfig& RosLink::config() const { return impl_->config; }
double RosLink::now() const { return ::ros::Time::now().toSec(); }

namespace {

/// A yes/no or Enter from the console, for a host without the service.
Result<std::string> ask(const std::string& question) {
  if (!isatty(STDIN_FILENO)) return make_error(ErrorCode::unsupported, "ros: " + question + " (no service configured and no console to ask)");
  std::cout << question << std::flush;
  std::string line;
  if (!std::getline(std::cin, line)) return make_error(ErrorCode::unsupported, "ros: the console closed");
  return line;
}

}  // namespace

Result<SceneInfo> RosLink::reset_scene(const Task& task, std::uint64_t seed) {
  auto& s = *impl_;
  if (s.config.reset_service.empty()) {
    auto answer = ask("Set up the scene for '" + task.description + "' (task " + task.id + ", seed " + std::to_string(seed) +
                      ") and press Enter: ");
    if (!answer) return answer.error();
    std::lock_guard lock(s.mutex);
    s.readings_from(now(), true);
    return SceneInfo{};
  }
  vireskill_msgs::ResetScene call;
  call.request.task_id = task.id;
  call.request.task_json = to_json(task);
  call.request.seed = seed;
  if (!s.reset_client.waitForExistence(::ros::Duration(s.config.connect_timeout)) || !s.reset_client.call(call))
    return make_error(ErrorCode::environment_error, "ros: the reset service " + s.config.reset_service + " did not answer");
  const auto& r = call.response;
  if (!r.success) {
    ErrorCode code = ErrorCode::environment_error;
    if (!error_code_from_string(r.error_code, code)) code = ErrorCode::environment_error;
    return make_error(code, "ros: reset: " + r.message);
  }
  SceneInfo info;
  info.object_names = r.object_names;
  if (r.workspace.size() == 6)
    info.workspace = Aabb{Eigen::Vector3d(r.workspace[0], r.workspace[1], r.workspace[2]),
                          Eigen::Vector3d(r.workspace[3], r.workspace[4], r.workspace[5])};
  else
    info.workspace = Aabb{Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero()};  // none: the bridge keeps its own
  std::lock_guard lock(s.mutex);
  s.readings_from(r.ready.isZero() ? now() : r.ready.toSec(), true);
  return info;
}

Result<std::string> RosLink::describe(const std::string& task_id) {
  auto& s = *impl_;
  if (s.config.reset_service.empty()) return make_error(ErrorCode::unsupported, "ros: no reset service to ask what task '" + task_id + "' is");
  vireskill_msgs::ResetScene call;
  call.request.task_id = task_id;
  call.request.describe_only = true;
  if (!s.reset_client.waitForExistence(::ros::Duration(s.config.connect_timeout)) || !s.reset_client.call(call))
    return make_error(ErrorCode::environment_error, "ros: the reset service " + s.config.reset_service + " did not answer");
  if (!call.response.success) {
    ErrorCode code = ErrorCode::environment_error;
    if (!error_code_from_string(call.response.error_code, code)) code = ErrorCode::environment_error;
    return make_error(code, "ros: describe: " + call.response.message);
  }
  return call.response.description;
}

Result<std::vector<bridge::CameraImage>> RosLink::cameras(double max_age) {
  auto& s = *impl_;
  std::vector<bridge::CameraImage> out;
  std::unique_lock lock(s.mutex);
  for (auto& cam : s.cameras) {
    // Wait (up to max_age) for an image taken since the robot last moved.
    Result<bridge::CameraImage> image = make_error(ErrorCode::internal, "");
    const double deadline = now() + s.first_wait(max_age);
    for (;;) {
      image = s.newest(cam, max_age, now());
      if (image || now() >= deadline) break;
      // Until the next message arrives (the spinner thread needs the lock to deliver it).
      s.arrived.wait_for(lock, std::chrono::duration<double>(deadline - now()));
    }
    if (!image) return image.error();
    out.push_back(std::move(*image));
  }
  const double tf_wait = s.tf_wait();
  lock.unlock();
  for (auto& image : out) {
    if (image.optical_pose.position.allFinite()) continue;  // the cached image, already placed
    auto& cam = *std::find_if(s.cameras.begin(), s.cameras.end(), [&](const auto& c) { return c.topics.name == image.camera; });
    std::string frame = cam.topics.optical_frame;
    if (frame.empty()) {
      std::lock_guard relock(s.mutex);
      frame = cam.info->header.frame_id;
    }
    auto pose = s.lookup(frame, image.stamp, tf_wait);
    if (!pose) return pose.error();
    image.optical_pose = *pose;
    std::lock_guard relock(s.mutex);
    if (cam.last_image && cam.last_image->stamp == image.stamp) cam.last_image->optical_pose = *pose;
  }
  return out;
}

Result<bridge::RobotState> RosLink::robot(double max_age) {
  auto& s = *impl_;
  std::unique_lock lock(s.mutex);
  s.wait_for(lock, s.first_wait(max_age), [&] { return s.joints && s.joints->header.stamp.toSec() >= s.data_after; });
  if (!s.joints) return make_error(ErrorCode::environment_error, "ros: no joint states received on " + s.config.joint_states);
  const sensor_msgs::JointStateConstPtr newest = s.joints;
  const sensor_msgs::JointState& js = *newest;
  const double data_after = s.data_after, tf_wait = s.tf_wait();
  lock.unlock();
  const double t = js.header.stamp.toSec();
  if (t < data_after)
    return make_error(ErrorCode::environment_error, "ros: no joint states on " + s.config.joint_states + " since the robot last moved");
  if (now() - t > max_age)
    return make_error(ErrorCode::environment_error, "ros: the newest joint states are " + std::to_string(now() - t) +
                                                        " s old (the limit is " + std::to_string(max_age) + " s)");
  if (s.last_joints == newest && s.last_robot) return *s.last_robot;  // asked again before the next reading
  bridge::RobotState r;
  r.stamp = t;
  r.joint_names = js.name;
  r.joint_positions = js.position;
  r.gripper_opening = s.opening_of(js);
  // The newest tool transform sent since the robot last moved (a tool frame
  // comes at its own rate, not necessarily with each joint reading).
  auto tool = s.lookup_after(s.config.tool_frame, data_after, tf_wait);
  if (!tool) return tool.error();
  r.tool = Pose{tool->position, (tool->orientation * s.tool_rotation).normalized()};
  s.last_joints = newest;
  s.last_robot = r;
  return r;
}

Result<bridge::MotionOutcome> RosLink::follow_joints(const bridge::JointTrajectoryGoal& goal, double timeout) {
  auto& s = *impl_;
  if (!s.trajectory) return make_error(ErrorCode::unsupported, "ros: no trajectory action configured (link.trajectory_action)");
  if (goal.positions.empty()) return bridge::MotionOutcome{};
  control_msgs::FollowJointTrajectoryGoal g;
  g.trajectory.joint_names = goal.joint_names;
  for (std::size_t i = 0; i < goal.positions.size(); ++i) {
    trajectory_msgs::JointTrajectoryPoint p;
    p.positions = goal.positions[i];
    p.time_from_start = ::ros::Duration(goal.time_from_start[i]);
    g.trajectory.points.push_back(std::move(p));
  }
  if (auto ok = s.run_goal(*s.trajectory, g, goal.time_from_start.back() + timeout, "controller", s.config.trajectory_action,
                           s.last_trajectory_result);
      !ok)
    return ok.error();
  const auto state = s.trajectory->getState();
  const auto result = s.trajectory->getResult();
  return motion_outcome(state.state_, state.getText(), result ? result->error_code : 0, result ? result->error_string : "",
                        s.config.trajectory_action);
}

Result<bridge::MotionOutcome> RosLink::follow_tool(const bridge::ToolPathGoal& goal, double timeout) {
  auto& s = *impl_;
  if (s.config.tool_target_topic.empty())
    return make_error(ErrorCode::unsupported, "ros: no tool target topic configured (link.tool_target_topic)");
  if (goal.poses.empty()) return bridge::MotionOutcome{};
  const ::ros::Time start = ::ros::Time::now();
  for (std::size_t i = 0; i < goal.poses.size(); ++i) {
    ::ros::Time::sleepUntil(start + ::ros::Duration(goal.time_from_start[i]));
    geometry_msgs::PoseStamped target;
    target.header.stamp = ::ros::Time::now();
    target.header.frame_id = s.config.world_frame;
    const Pose tcp{goal.poses[i].position, goal.poses[i].orientation * s.tool_rotation.inverse()};
    target.pose = pose_msg(tcp);
    s.tool_target.publish(target);
  }
  // A Cartesian controller has no result: the motion ends when the tool is there.
  const Eigen::Vector3d end = goal.poses.back().position;
  const double deadline = now() + timeout;
  double error = 0.0;
  while (now() < deadline) {
    auto tool = s.lookup(s.config.tool_frame, 0.0, 0.1);
    if (tool && (error = (tool->position - end).norm()) < 0.005) break;
    ::ros::WallDuration(0.01).sleep();
  }
  {
    std::lock_guard lock(s.mutex);
    s.readings_from(now(), false);
  }
  if (error >= 0.005) return bridge::MotionOutcome{WaypointOutcome::stalled, "the tool stopped " + std::to_string(error) + " m short"};
  return bridge::MotionOutcome{};
}

Result<bridge::MotionOutcome> RosLink::set_gripper(double opening, double timeout) {
  auto& s = *impl_;
  if (!s.gripper) return make_error(ErrorCode::unsupported, "ros: no gripper action configured (link.gripper_action)");
  control_msgs::GripperCommandGoal g;
  g.command.position = opening * s.config.gripper_max_opening;
  g.command.max_effort = s.config.gripper_max_effort;
  if (auto ok = s.run_goal(*s.gripper, g, timeout, "gripper", s.config.gripper_action, s.last_gripper_result); !ok) return ok.error();
  const auto state = s.gripper->getState();
  const auto result = s.gripper->getResult();
  std::lock_guard lock(s.mutex);
  if (result) s.gripper_position = result->position;
  // A gripper closing on an object stalls short of its target: that is a grasp, not a failure.
  if (state == actionlib::SimpleClientGoalState::SUCCEEDED || (state == actionlib::SimpleClientGoalState::ABORTED && result && result->stalled))
    return bridge::MotionOutcome{};
  return make_error(ErrorCode::environment_error, "ros: the gripper at " + s.config.gripper_action + " ended " + state.toString() +
                                                      (state.getText().empty() ? "" : ": " + state.getText()));
}

Result<bool> RosLink::goal_reached(const Task& task) {
  auto& s = *impl_;
  if (s.config.goal_service.empty()) {
    auto answer = ask("Did the robot achieve '" + task.description + "'? [y/N] ");
    if (!answer) return answer.error();
    return !answer->empty() && (answer->front() == 'y' || answer->front() == 'Y');
  }
  std_srvs::Trigger call;
  if (!s.goal_client.waitForExistence(::ros::Duration(s.config.connect_timeout)) || !s.goal_client.call(call))
    return make_error(ErrorCode::environment_error, "ros: the goal service " + s.config.goal_service + " did not answer");
  return static_cast<bool>(call.response.success);
}

Result<std::optional<Pose>> RosLink::arm_base() {
  if (impl_->config.base_frame.empty()) return std::optional<Pose>{};
  auto pose = impl_->lookup(impl_->config.base_frame, 0.0, impl_->config.connect_timeout);
  if (!pose) return pose.error();
  return std::optional<Pose>{*pose};
}

Result<Pose> RosLink::frame_pose(const std::string& frame) { return impl_->lookup(frame, 0.0, impl_->config.connect_timeout); }

}  // namespace vireskill::ros
