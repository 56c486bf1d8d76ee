#pragma once
// Conversions between ROS messages and vireskill's types, shared by the
// link and the nodes (private: ROS headers never reach include/vireskill/).

#include <actionlib/client/simple_client_goal_state.h>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <string>

#include "vireskill/bridge/robot_link.hpp"
#include "vireskill/core/error.hpp"

namespace vireskill::ros {

/// ros::init (no signal handler: the host owns SIGINT) when the process has
/// not, and a master that answers: environment_error naming ROS_MASTER_URI.
Result<void> ensure_ros(const std::string& node_name);

Pose pose_of(const geometry_msgs::Transform& t);
Pose pose_of(const geometry_msgs::Pose& p);
geometry_msgs::Pose pose_msg(const Pose& p);
geometry_msgs::Transform transform_msg(const Pose& p);

/// One camera's images as the bridge reads them: rgb8 / bgr8 / rgba8 / bgra8
/// colour, 16UC1 (mm) or 32FC1 (m) depth, mono8 masks, all of one size, and
/// the intrinsics from `info` (its size must match). parse_error naming the
/// topic's encoding or the size otherwise. Labels and the pose are the caller's.
Result<bridge::CameraImage> camera_image(const std::string& camera, const sensor_msgs::Image& rgb, const sensor_msgs::Image& depth,
                                         const sensor_msgs::Image& masks, const sensor_msgs::CameraInfo& info);

/// How a FollowJointTrajectory action ended, as a motion outcome:
/// SUCCEEDED reached; ABORTED with PATH_TOLERANCE_VIOLATED collided and
/// GOAL_TOLERANCE_VIOLATED stalled (the controller's words kept); PREEMPTED
/// stalled; anything else (a rejected or invalid goal) environment_error.
Result<bridge::MotionOutcome> motion_outcome(actionlib::SimpleClientGoalState::StateEnum state, const std::string& text,
                                             int error_code, const std::string& error_string, const std::string& action);

}  // namespace vireskill::ros
