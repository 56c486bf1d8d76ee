#pragma once
// RobotLink: what a robot stack gives vireskill, whatever carries it.
//
// A link is the thin, middleware-specific part of driving a real robot:
// the latest synchronised camera images with the host segmenter's masks, the
// robot's own sensors, a joint-trajectory (or tool-path) controller, the
// gripper, the scene reset and the goal check. BridgeEnvironment
// (bridge_environment.hpp) turns any link into an Environment: perception,
// inverse kinematics, timing, frames and every check live there, once.
// vireskill::ros (vireskill/ros/ros_link.hpp) is the ROS 1 link; a ROS 2 or
// a vendor SDK is one more implementation of this interface (docs/ros.md).
//
// Threading: a link is used by one thread at a time (the Environment rule);
// it may receive data on threads of its own.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/environment.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill::bridge {

/// A pinhole camera's intrinsics in pixels, as sensor_msgs/CameraInfo's K
/// matrix gives them: pixel (u, v) = (fx x / z + cx, fy y / z + cy) in the
/// optical frame, with integer coordinates at pixel centres (OpenCV's rule).
struct CameraIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
};

/// One camera's images at one instant: colour, aligned depth and the host
/// segmenter's instance masks, with the camera's calibration and pose.
struct CameraImage {
  std::string camera;      ///< the camera's name (its configured one)
  double stamp = 0.0;      ///< s on the link's clock: when the images were taken
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;        ///< row-major, top row first, 3 bytes a pixel
  std::vector<std::uint16_t> depth_mm;  ///< mm along the optical axis, 0 = no reading
  /// Per pixel 0 for nothing detected, k for labels[k - 1]. The robot's own
  /// pixels carry Frame::kRobotSegmentLabel ("robot"): never obstacles.
  std::vector<std::uint8_t> segments;
  std::vector<std::string> labels;      ///< at most 255, the finest names (a drawer, not its cabinet)
  /// A part's label -> what carries it ("top drawer" -> "cabinet"):
  /// detect("cabinet") then includes its drawers' pixels.
  std::map<std::string, std::string> part_of;
  CameraIntrinsics intrinsics;
  /// The optical frame in the world: x right, y down, z forward (ROS's
  /// optical convention, REP 103).
  Pose optical_pose;

  [[nodiscard]] std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

/// The robot's own sensors at one instant.
struct RobotState {
  double stamp = 0.0;           ///< s on the link's clock
  Pose tool;                    ///< the tool centre point in the world (waypoint convention: identity points down)
  double gripper_opening = 1.0; ///< measured jaw gap over the maximum opening (EndEffectorState's meaning)
  std::vector<std::string> joint_names;
  std::vector<double> joint_positions;  ///< rad (m for prismatic joints), matching joint_names
};

/// A joint-space path for the host's trajectory controller.
struct JointTrajectoryGoal {
  std::vector<std::string> joint_names;
  std::vector<std::vector<double>> positions;  ///< one row per point, in joint_names' order
  std::vector<double> time_from_start;         ///< s, strictly increasing, one per point
};

/// A tool path for a Cartesian controller (a robot without a model here).
struct ToolPathGoal {
  std::vector<Pose> poses;                 ///< TCP targets in the world (waypoint convention)
  std::vector<double> time_from_start;     ///< s, strictly increasing, one per pose
};

/// How the host's controller ended a motion it accepted and finished.
struct MotionOutcome {
  /// reached; stalled: stopped short of the end (its goal tolerance);
  /// collided: aborted on the way (its path tolerance: a contact, a force limit).
  WaypointOutcome outcome = WaypointOutcome::reached;
  std::string message;   ///< the controller's own words when it did not reach
};

class RobotLink : public Interface {
 public:
  /// Build the task's scene (a simulator's reset, a service the host
  /// provides, a person asked at the console). The SceneInfo may leave its
  /// names and workspace empty: the bridge then keeps its configured ones.
  virtual Result<SceneInfo> reset_scene(const Task& task, std::uint64_t seed) = 0;
  /// The newest images of every configured camera. environment_error naming
  /// the camera when one has none yet or its newest is more than `max_age`
  /// seconds older than now() (stale data is never planned on).
  virtual Result<std::vector<CameraImage>> cameras(double max_age) = 0;
  /// The robot's sensors, at most `max_age` s old (environment_error otherwise).
  virtual Result<RobotState> robot(double max_age) = 0;
  /// Run `goal` on the host's trajectory controller and wait for its result,
  /// at most the goal's duration plus `timeout` s. environment_error when no
  /// controller answers, it rejects the goal, or it does not finish in time
  /// (it is then asked to cancel).
  virtual Result<MotionOutcome> follow_joints(const JointTrajectoryGoal& goal, double timeout) = 0;
  /// The same for a Cartesian controller. unsupported when the link has none.
  virtual Result<MotionOutcome> follow_tool(const ToolPathGoal& goal, double timeout) = 0;
  /// Move the gripper to `opening` (fraction of its maximum, 0 closed) and
  /// wait at most `timeout` s. Closing on an object is `reached` with the
  /// measured opening left > 0.
  virtual Result<MotionOutcome> set_gripper(double opening, double timeout) = 0;
  /// Whether the task's goal holds now, as the host judges it (a simulator's
  /// checks, a success service, a person). unsupported when nobody can say.
  virtual Result<bool> goal_reached(const Task& task) = 0;
  /// Where the arm's base stands in the world now, when the link can say (a
  /// TF frame, a calibration service); the bridge asks after every reset and
  /// otherwise uses BridgeOptions::arm_base. Default: nullopt.
  virtual Result<std::optional<Pose>> arm_base() { return std::optional<Pose>{}; }
  /// The link's clock, s (stamps are on it).
  [[nodiscard]] virtual double now() const = 0;
};

}  // namespace vireskill::bridge
