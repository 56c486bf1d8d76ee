#pragma once
// vireskill::ros: a robot stack on ROS 1 as an Environment (docs/ros.md).
//
// RosLink is the ROS-specific part of bridge::RobotLink: it subscribes to the
// cameras (RGB, aligned depth, CameraInfo, the host segmenter's instance
// masks and their label map), joint states and TF; it sends joint
// trajectories to the host's control_msgs/FollowJointTrajectory action,
// gripper commands to a control_msgs/GripperCommand action (or tool targets
// as geometry_msgs/PoseStamped), and calls the host's scene reset
// (vireskill_msgs/ResetScene) and goal check (std_srvs/Trigger) services.
// Everything else — perception, IK, timing, checks — is bridge's
// (vireskill/bridge/bridge_environment.hpp), so a ROS 2 link is one more
// RobotLink. No ROS header appears here: ROS stays a private dependency.
//
// Threading: the link receives on its own spinner thread; it is used by one
// thread at a time otherwise (the Environment rule).

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/bridge/bridge_environment.hpp"
#include "vireskill/bridge/robot_link.hpp"
#include "vireskill/core/error.hpp"

namespace vireskill::ros {

/// One RGB-D camera's topics (all names resolved against the node's namespace).
struct RosCamera {
  std::string name = "front";          ///< the camera's name in frames and errors
  std::string rgb;                     ///< sensor_msgs/Image, rgb8 or bgr8; "" = /<name>/rgb/image_raw
  std::string depth;                   ///< sensor_msgs/Image, 16UC1 (mm) or 32FC1 (m), aligned to rgb; "" = /<name>/depth/image_raw
  std::string camera_info;             ///< sensor_msgs/CameraInfo; "" = /<name>/rgb/camera_info
  /// sensor_msgs/Image, mono8: 0 nothing, k the k-th label; "" = /<name>/masks/image_raw
  std::string masks;
  /// std_msgs/String holding JSON {"stamp": s, "labels": [...], "part_of": {part: owner}}:
  /// the label map of masks stamped at or after "stamp"; "" = /<name>/masks/labels
  std::string labels;
  /// The camera's optical TF frame; "" = the CameraInfo header's frame_id.
  std::string optical_frame;
};

struct RosLinkConfig {
  std::string node_name = "vireskill_bridge";  ///< used when the process has not called ros::init itself
  std::string world_frame = "world";           ///< the frame vireskill plans in
  /// The TF frame of the tool centre point. Its z axis points along the
  /// approach (REP 103 tool frames); vireskill's waypoint convention points
  /// the fingers down at the identity, so the tool pose is this frame turned
  /// by tool_rotation ([x, y, z, w], default a half turn about x).
  std::string tool_frame = "tool";
  std::vector<double> tool_rotation{1.0, 0.0, 0.0, 0.0};
  std::vector<RosCamera> cameras{RosCamera{}};
  std::string joint_states = "/joint_states";  ///< sensor_msgs/JointState
  /// The fingers' joints in joint_states: the jaw gap is the sum of their
  /// positions; over gripper_max_opening it is the measured opening.
  std::vector<std::string> gripper_joints;
  double gripper_max_opening = 0.08;           ///< m
  /// control_msgs/FollowJointTrajectory action (with an arm model); "" = none.
  std::string trajectory_action = "/arm_controller/follow_joint_trajectory";
  /// geometry_msgs/PoseStamped tool targets (without an arm model), streamed
  /// at the path's times; the link then waits for the tool to get there. "" = none.
  std::string tool_target_topic;
  std::string gripper_action = "/gripper_controller/gripper_cmd";  ///< control_msgs/GripperCommand
  double gripper_max_effort = 40.0;            ///< N, sent with each gripper command
  /// vireskill_msgs/ResetScene; "" = ask at the console (a person resets the table).
  std::string reset_service = "/vireskill/reset_scene";
  /// std_srvs/Trigger answering whether the task's goal holds; "" = ask at the console.
  std::string goal_service = "/vireskill/check_goal";
  /// The TF frame of the arm's base: set, the bridge reads where the arm
  /// stands from TF after every reset (RobotLink::arm_base()); "" = the
  /// bridge's configured arm_base.
  std::string base_frame;
  double sync_tolerance = 0.02;   ///< s: a camera's RGB, depth and masks count as one image within this
  double connect_timeout = 5.0;   ///< s to wait for the action servers and the first messages (also after each reset)
};

/// invalid_argument naming the field (empty names, non-positive times, a
/// non-unit tool rotation, no camera, duplicate camera names).
[[nodiscard]] VIRESKILL_EXPORT Result<void> validate(const RosLinkConfig& config);

/// The ROS 1 RobotLink.
class VIRESKILL_EXPORT RosLink final : public bridge::RobotLink {
 public:
  /// Initialises ROS when the process has not (node_name, no signal handler),
  /// subscribes, and waits up to connect_timeout for the action servers the
  /// config names. invalid_argument for a bad config; environment_error when
  /// no ROS master answers or a named action server does not appear.
  static Result<std::shared_ptr<RosLink>> create(RosLinkConfig config);
  ~RosLink() override;

  Result<SceneInfo> reset_scene(const Task& task, std::uint64_t seed) override;
  Result<std::vector<bridge::CameraImage>> cameras(double max_age) override;
  Result<bridge::RobotState> robot(double max_age) override;
  Result<bridge::MotionOutcome> follow_joints(const bridge::JointTrajectoryGoal& goal, double timeout) override;
  Result<bridge::MotionOutcome> follow_tool(const bridge::ToolPathGoal& goal, double timeout) override;
  Result<bridge::MotionOutcome> set_gripper(double opening, double timeout) override;
  Result<bool> goal_reached(const Task& task) override;
  [[nodiscard]] double now() const override;
  Result<std::optional<Pose>> arm_base() override;

  /// The instruction the reset service gives for `task_id` (ResetScene with
  /// describe_only): how a node trains a task named only by its id.
  /// not_found when the host does not know the task; unsupported without a reset service.
  Result<std::string> describe(const std::string& task_id);
  /// The pose of TF frame `frame` in the world frame now (waits up to connect_timeout).
  Result<Pose> frame_pose(const std::string& frame);
  [[nodiscard]] const RosLinkConfig& config() const;

 private:
  struct Impl;
  explicit RosLink(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// A RosLink and what the bridge makes of it, in one document.
struct RosEnvironmentConfig {
  RosLinkConfig link;
  bridge::BridgeOptions bridge;
};

/// Reads {"link": {...}, "bridge": {...}} (docs/ros.md
/// lists every key). parse_error / invalid_argument with the JSON path of
/// the offending value; unknown keys are refused (a typo is not a default).
/// "bridge.arm" is "panda" (RobotModel::panda()) or {"urdf": path,
/// "base_link": name, "tip_link": name}.
[[nodiscard]] VIRESKILL_EXPORT Result<RosEnvironmentConfig> ros_environment_config_from_json(std::string_view json);
/// The document ros_environment_config_from_json reads back ("bridge.arm" is
/// "panda" for the built-in Panda and null otherwise: a URDF arm is its file's).
[[nodiscard]] VIRESKILL_EXPORT std::string to_json(const RosEnvironmentConfig& config);

/// BridgeEnvironment over a new RosLink (the errors of both creates).
[[nodiscard]] VIRESKILL_EXPORT Result<std::unique_ptr<bridge::BridgeEnvironment>> make_ros_environment(
    const RosEnvironmentConfig& config, std::shared_ptr<RosLink>* link = nullptr);

}  // namespace vireskill::ros
