#pragma once
// BridgeEnvironment: an Environment over any RobotLink (robot_link.hpp) — a
// real robot or another process's simulator, driven through its middleware.
//
// What it adds to the link, the same for every transport:
//  * perception: detect() lifts the pixels the host segmenter labels with
//    the name (and the labels of its parts) from every camera's depth into
//    the world, with the full pinhole intrinsics; scene_points() does so for
//    everything but the robot's own pixels, one point per 1 cm voxel;
//  * motion: with a robot model, each gripper motion becomes a joint
//    trajectory by inverse kinematics from the joints the robot reports
//    (warm from point to point, subdivided where a joint would jump), timed
//    from the waypoints' speed scales; without one, a timed tool path;
//  * checks: every datum older than max_data_age is refused with an error
//    naming it, never planned on; a controller's silence is a timeout, not a
//    hang; waypoints are validated as the MuJoCo world does;
//  * frames: one per camera image where each motion starts and ends (with
//    depth, masks and the camera), tagged with the step;
//  * what perception gave is kept until the robot next moves, for at most
//    max_data_age (the images' stamp): a program asks for the same object
//    many times per step.

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/bridge/robot_link.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/robot_model.hpp"

namespace vireskill::bridge {

struct BridgeOptions {
  /// What detect() answers to when the link's reset names nothing (a person
  /// set the table): the names the segmenter labels.
  std::vector<std::string> object_names;
  /// The reachable box in the world frame (metres), when the reset gives none.
  Aabb workspace{Eigen::Vector3d(-0.45, -0.45, -0.05), Eigen::Vector3d(0.45, 0.45, 0.6)};
  /// The arm carrying the gripper: set, motions go to the link as joint
  /// trajectories (IK against this model); null, as tool paths.
  std::shared_ptr<const RobotModel> arm;
  /// Where the arm's base stands in the world frame, unless the link says
  /// (RobotLink::arm_base(), read after every reset).
  Pose arm_base;
  /// The controller's names for the model's joints, in the model's order;
  /// empty: the model's own joint names.
  std::vector<std::string> joint_names;
  double max_data_age = 0.5;       ///< s: older images or joint readings are refused
  double motion_timeout = 10.0;    ///< s a controller may take beyond a trajectory's duration
  double gripper_timeout = 5.0;    ///< s a gripper command may take
  double max_linear_speed = 0.35;  ///< m/s of the tool at speed_scale 1 (timing untimed waypoints)
  double max_angular_speed = 2.5;  ///< rad/s at speed_scale 1
  double reach_tolerance = 0.015;  ///< m: a waypoint counts as reached within this of the tool's reading
  /// At most this many frames are kept per rollout (the oldest beyond it
  /// are dropped, the first kept); 0 records none.
  std::size_t max_frames = 400;
  /// What the executor may assume of the world's sensors (Environment::sensors()).
  bool perception = true;
};

/// invalid_argument naming the field: non-finite or non-positive timings and
/// speeds, an invalid workspace, joint names that do not match the model's count.
VIRESKILL_EXPORT Result<void> validate(const BridgeOptions& options);

class VIRESKILL_EXPORT BridgeEnvironment final : public Environment {
 public:
  /// invalid_argument for a null link or bad options (validate()).
  static Result<std::unique_ptr<BridgeEnvironment>> create(std::shared_ptr<RobotLink> link, BridgeOptions options = {});
  ~BridgeEnvironment() override;

  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override;
  [[nodiscard]] std::vector<std::string> object_names() const override;
  [[nodiscard]] Aabb workspace() const override;
  /// not_found for a name outside object_names() or one no camera sees;
  /// environment_error when a camera's images are stale.
  Result<ObjectObservation> detect(std::string_view name) override;
  /// Empty (with a warning logged) when the cameras are stale.
  PointCloud scene_points() override;
  /// The last reading of the robot (a stale one logs a warning and is kept).
  [[nodiscard]] EndEffectorState end_effector() const override;
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override;
  [[nodiscard]] std::vector<Frame> frames() const override;
  [[nodiscard]] std::size_t frame_count() const override;
  /// The link's goal check; false (with the reason logged) when it cannot say.
  bool success() override;
  [[nodiscard]] std::optional<Sensors> sensors() const override;
  /// The arm's joints (in the model's order) and base, when a model is set.
  [[nodiscard]] std::optional<ArmReading> arm_reading() const override;
  void set_frame_recording(bool wanted) override;

 private:
  struct Impl;
  explicit BridgeEnvironment(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The world points of `image`'s pixels whose segment `keep(k)` accepts
/// (k: 1-based label index, 0 unlabelled), with normals from neighbouring
/// pixels facing the camera. Pixels without depth are skipped.
template <class Keep>
PointCloud lift_pixels(const CameraImage& image, Keep keep);

/// Frame (the reflectors' form) of a camera image: colour, depth, masks and
/// the camera's pose and field of view (Frame assumes the principal point at
/// the image centre: the bridge logs a warning once when it is off by more
/// than 2 px).
[[nodiscard]] VIRESKILL_EXPORT Frame frame_of(const CameraImage& image, int step_index, double timestamp);

// --- implementation of the template ---

VIRESKILL_EXPORT Eigen::Vector3d lift_pixel(const CameraImage& image, int row, int col, double depth_m);

template <class Keep>
PointCloud lift_pixels(const CameraImage& image, Keep keep) {
  PointCloud cloud;
  const int w = image.width, h = image.height;
  if (w <= 0 || h <= 0 || image.depth_mm.size() != image.pixels() || image.segments.size() != image.pixels()) return cloud;
  auto point_at = [&](int r, int c) -> std::optional<Eigen::Vector3d> {
    if (r < 0 || c < 0 || r >= h || c >= w) return std::nullopt;
    const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(c);
    if (image.depth_mm[i] == 0 || !keep(static_cast<int>(image.segments[i]))) return std::nullopt;
    return lift_pixel(image, r, c, image.depth_mm[i] * 1e-3);
  };
  const Eigen::Vector3d eye = image.optical_pose.position;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      auto p = point_at(r, c);
      if (!p) continue;
      auto right = point_at(r, c + 1), down = point_at(r + 1, c);
      if (!right) right = point_at(r, c - 1);
      if (!down) down = point_at(r - 1, c);
      cloud.points.push_back(*p);
      cloud.normals.push_back(pixel_normal(*p, right, down, eye));
    }
  return cloud;
}

}  // namespace vireskill::bridge
