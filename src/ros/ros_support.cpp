#include "ros/ros_support.hpp"

#include <control_msgs/FollowJointTrajectoryResult.h>

#include <cmath>
#include <cstring>

namespace vireskill::ros {

Result<void> ensure_ros(const std::string& node_name) {
  if (!::ros::isInitialized()) {
    int argc = 0;
    ::ros::init(argc, nullptr, node_name, ::ros::init_options::NoSigintHandler | ::ros::init_options::AnonymousName);
  }
  if (!::ros::master::check())
    return make_error(ErrorCode::environment_error, "ros: no ROS master answers at " + ::ros::master::getURI() +
                                                        " (start roscore, or set ROS_MASTER_URI)");
  return {};
}

Pose pose_of(const geometry_msgs::Transform& t) {
  return Pose{Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z),
              Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z).normalized()};
}

Pose pose_of(const geometry_msgs::Pose& p) {
  return Pose{Eigen::Vector3d(p.position.x, p.position.y, p.position.z),
              Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z).normalized()};
}

geometry_msgs::Pose pose_msg(const Pose& p) {
  geometry_msgs::Pose m;
  m.position.x = p.position.x();
  m.position.y = p.position.y();
  m.position.z = p.position.z();
  const Eigen::Quaterniond q = p.orientation.normalized();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

geometry_msgs::Transform transform_msg(const Pose& p) {
  const geometry_msgs::Pose m = pose_msg(p);
  geometry_msgs::Transform t;
  t.translation.x = m.position.x;
  t.translation.y = m.position.y;
  t.translation.z = m.position.z;
  t.rotation = m.orientation;
  return t;
}

Result<bridge::CameraImage> camera_image(const std::string& camera, const sensor_msgs::Image& rgb, const sensor_msgs::Image& depth,
                                         const sensor_msgs::Image& masks, const sensor_msgs::CameraInfo& info) {
  auto bad = [&](const std::string& why) { return make_error(ErrorCode::parse_error, "ros: camera '" + camera + "': " + why); };
  const int w = static_cast<int>(rgb.width), h = static_cast<int>(rgb.height);
  if (w <= 0 || h <= 0) return bad("an empty RGB image");
  for (const auto* m : {&depth, &masks})
    if (static_cast<int>(m->width) != w || static_cast<int>(m->height) != h)
      return bad("depth and masks must be " + std::to_string(w) + "x" + std::to_string(h) + " like the RGB image (aligned)");
  if (static_cast<int>(info.width) != w || static_cast<int>(info.height) != h)
    return bad("CameraInfo is " + std::to_string(info.width) + "x" + std::to_string(info.height) + ", the images " +
               std::to_string(w) + "x" + std::to_string(h));
  if (!(info.K[0] > 0) || !(info.K[4] > 0)) return bad("CameraInfo has no focal length (K)");
  bridge::CameraImage im;
  im.camera = camera;
  im.stamp = rgb.header.stamp.toSec();
  im.width = w;
  im.height = h;
  im.intrinsics = {info.K[0], info.K[4], info.K[2], info.K[5]};
  const std::size_t n = im.pixels();
  auto rows = [&](const sensor_msgs::Image& m, std::size_t bytes_per_pixel) {
    return m.step >= w * bytes_per_pixel && m.data.size() >= static_cast<std::size_t>(m.step) * h;
  };
  // Colour.
  const std::string& e = rgb.encoding;
  const std::size_t bpp = e == "rgb8" || e == "bgr8" ? 3 : e == "rgba8" || e == "bgra8" ? 4 : 0;
  if (bpp == 0) return bad("RGB encoding '" + e + "' (expected rgb8, bgr8, rgba8 or bgra8)");
  if (!rows(rgb, bpp)) return bad("the RGB image's data is shorter than its size");
  const bool bgr = e[0] == 'b';
  im.rgb.resize(n * 3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const std::uint8_t* px = &rgb.data[static_cast<std::size_t>(r) * rgb.step + static_cast<std::size_t>(c) * bpp];
      std::uint8_t* out = &im.rgb[(static_cast<std::size_t>(r) * w + c) * 3];
      out[0] = px[bgr ? 2 : 0];
      out[1] = px[1];
      out[2] = px[bgr ? 0 : 2];
    }
  // Depth.
  im.depth_mm.resize(n);
  if (depth.encoding == "16UC1" || depth.encoding == "mono16") {
    if (!rows(depth, 2)) return bad("the depth image's data is shorter than its size");
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        std::uint16_t v;
        std::memcpy(&v, &depth.data[static_cast<std::size_t>(r) * depth.step + static_cast<std::size_t>(c) * 2], 2);
        if (depth.is_bigendian) v = static_cast<std::uint16_t>((v >> 8) | (v << 8));
        im.depth_mm[static_cast<std::size_t>(r) * w + c] = v;
      }
  } else if (depth.encoding == "32FC1") {
    if (!rows(depth, 4)) return bad("the depth image's data is shorter than its size");
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        float v;
        std::memcpy(&v, &depth.data[static_cast<std::size_t>(r) * depth.step + static_cast<std::size_t>(c) * 4], 4);
        im.depth_mm[static_cast<std::size_t>(r) * w + c] =
            std::isfinite(v) && v > 0 ? static_cast<std::uint16_t>(std::min(65535.0f, std::round(v * 1000.0f))) : 0;
      }
  } else {
    return bad("depth encoding '" + depth.encoding + "' (expected 16UC1 in mm or 32FC1 in m)");
  }
  // Masks.
  if (masks.encoding != "mono8" && masks.encoding != "8UC1") return bad("mask encoding '" + masks.encoding + "' (expected mono8)");
  if (!rows(masks, 1)) return bad("the mask image's data is shorter than its size");
  im.segments.resize(n);
  for (int r = 0; r < h; ++r)
    std::memcpy(&im.segments[static_cast<std::size_t>(r) * w], &masks.data[static_cast<std::size_t>(r) * masks.step], static_cast<std::size_t>(w));
  return im;
}

Result<bridge::MotionOutcome> motion_outcome(actionlib::SimpleClientGoalState::StateEnum state, const std::string& text,
                                             int error_code, const std::string& error_string, const std::string& action) {
  using S = actionlib::SimpleClientGoalState;
  using R = control_msgs::FollowJointTrajectoryResult;
  const std::string words = error_string.empty() ? text : error_string;
  if (state == S::SUCCEEDED) return bridge::MotionOutcome{};
  if (state == S::ABORTED && error_code == R::PATH_TOLERANCE_VIOLATED) return bridge::MotionOutcome{WaypointOutcome::collided, words};
  if (state == S::ABORTED && error_code == R::GOAL_TOLERANCE_VIOLATED) return bridge::MotionOutcome{WaypointOutcome::stalled, words};
  if (state == S::PREEMPTED) return bridge::MotionOutcome{WaypointOutcome::stalled, "preempted" + (words.empty() ? "" : ": " + words)};
  return make_error(ErrorCode::environment_error, "ros: the controller at " + action + " ended " + S(state).toString() + " (error_code " +
                                                      std::to_string(error_code) + (words.empty() ? "" : ": " + words) + ")");
}

}  // namespace vireskill::ros
