#pragma once
// MujocoEnvironment: the reference Environment, a MuJoCo tabletop world with a
// parallel-jaw gripper, articulated fixtures and an offscreen camera.
//
// Coordinates follow vireskill's convention: metres, x back to front, y left
// to right, z up; the table top is the plane z = 0. A waypoint pose is the
// gripper's tool centre point (between the finger pads); the identity
// orientation points the fingers straight down with the jaws closing along y.
//
// Threading: one instance is used by one thread at a time (Environment's
// rule). Each instance owns its own headless GL context (EGL, OSMesa
// fallback), so several instances can run on different threads.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/environment.hpp"
#include "vireskill/motion/gripper_model.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/sim/export.hpp"
#include "vireskill/sim/task_suite.hpp"

namespace vireskill::sim {

struct MujocoEnvironmentOptions {
  int image_width = 256;            ///< recorded frames and perception images (128 is the small option)
  int image_height = 256;
  double frame_rate_hz = 10.0;      ///< frames recorded per simulated second during follow(); 0 = none
  bool wrist_camera = false;        ///< also record the wrist camera (frames alternate front, wrist)
  /// Recorded frames also carry depth (mm), instance masks labelled with the
  /// object names, and the camera's pose: what an RGB-D camera with an
  /// open-vocabulary detector + segmenter gives (a second render pass per
  /// frame), and a frame is also recorded where each follow() ends.
  bool record_perception = true;
  bool rendering = true;            ///< false: no GL context; no frames, detect() falls back to ground truth
  bool ground_truth_perception = false;  ///< detect()/scene_points() from the model's geometry, not the camera
  double max_linear_speed = 0.35;   ///< m/s of the gripper at speed_scale 1
  double max_angular_speed = 2.5;   ///< rad/s at speed_scale 1
  double reach_tolerance = 0.015;   ///< m: a waypoint counts as reached within this distance
  double settle_time = 0.35;        ///< s allowed after the target stops, to reach it
  double gripper_time = 0.45;       ///< s given to the fingers after a gripper command changes
  double collision_force = 60.0;    ///< N: a gripper contact above this is reported as collided
  double timestep = 0.002;          ///< s, physics step
  std::string tasks_directory;      ///< where reset() finds task ids; "" = the built-in suite
  std::string libero_directory;     ///< LIBERO BDDL files reset() also finds (load_task_sources, vireskill/sim/libero.hpp)
  /// What carries the gripper (docs/sim.md "The arm"): "floating" (a free
  /// palm welded to a mocap target, 10 cm jaws; reaches everywhere),
  /// "panda" (the Franka Panda on a pedestal at the table's near edge, 8 cm
  /// jaws, joint servos tracking the planned path), or "auto": what each task
  /// says it runs on (its "robot"; robot_for(), vireskill/sim/task_suite.hpp),
  /// the Panda when it says nothing — LIBERO's tasks and the built-in suite.
  std::string robot = "auto";
};

/// A pinhole camera of the world, for projecting points into frames.
struct CameraModel {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< columns: camera x (right), y (up), z (backward)
  double fovy_degrees = 45.0;
  int width = 0;
  int height = 0;

  /// Pixel (column, row; top row 0) of a world point, or nullopt if behind the camera.
  [[nodiscard]] VIRESKILL_SIM_EXPORT std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
};

/// A rendered view: RGB (top row first), metric depth along the optical axis
/// (metres; +inf for background) and the owning item per pixel (index into
/// object_names(), -1 for table, gripper or background).
struct RenderedView {
  Frame color;
  std::vector<float> depth;
  std::vector<int> item;
};

class VIRESKILL_SIM_EXPORT MujocoEnvironment final : public Environment {
 public:
  /// Creates the world. With rendering on, environment_error when no headless
  /// GL context (EGL or OSMesa) can be made. invalid_argument for bad options.
  static Result<std::unique_ptr<MujocoEnvironment>> create(MujocoEnvironmentOptions options = {});
  ~MujocoEnvironment() override;

  /// The collision geometry of this world's gripper for `robot` (the option's
  /// values): the floating gripper's palm, fingers, pads 2 cm below the TCP and
  /// 10 cm opening, or the Panda hand's wider palm and 8 cm opening. For motion
  /// planning and the envelope. "floating" is the floating gripper; "panda"
  /// and "auto" (the world's default robot) the Panda's hand.
  static GripperModel gripper_model(std::string_view robot = "auto");
  // The executor settings for this world: sim::executor_config()
  // (vireskill/sim/executor_config.hpp).

  /// Build `task` (looked up by id in the options' task directory, unless
  /// task.metadata["task_json"] holds a whole task document or
  /// task.metadata["task_file"] a path). not_found for an unknown id.
  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override;
  /// Same, from an already parsed definition.
  Result<SceneInfo> reset(const TaskDefinition& definition, std::uint64_t seed);

  [[nodiscard]] std::vector<std::string> object_names() const override;
  [[nodiscard]] Aabb workspace() const override;
  Result<ObjectObservation> detect(std::string_view name) override;
  PointCloud scene_points() override;
  [[nodiscard]] EndEffectorState end_effector() const override;
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override;
  [[nodiscard]] std::vector<Frame> frames() const override;
  [[nodiscard]] std::size_t frame_count() const override;
  bool success() override;
  [[nodiscard]] std::optional<SceneState> state() const override;
  /// Frames when rendering and frame_rate_hz > 0 (with depth, masks and the
  /// camera when record_perception), and privileged state.
  [[nodiscard]] std::optional<Sensors> sensors() const override;
  /// The Panda's joints and base (robot "panda"); nullopt for the floating gripper.
  [[nodiscard]] std::optional<ArmReading> arm_reading() const override;
  /// While false, follow() records no frames (the physics is unchanged).
  void set_frame_recording(bool wanted) override;

  // --- simulator-only controls (tests, debugging, scripted demos) ---

  /// Let physics run for `seconds` with the gripper held where it is.
  Result<void> idle(double seconds);
  /// Teleport a movable object (and zero its velocity). not_found / unsupported (fixtures).
  Result<void> set_object_pose(std::string_view name, const Pose& pose);
  /// Set an articulated fixture's joint ("top drawer", "button", "lamp switch").
  Result<void> set_joint(std::string_view name, double value);
  /// Render one camera ("front", "overhead", "wrist") now, with depth and, when
  /// `segmentation` is set, item ids (a second render pass). not_found for an
  /// unknown camera; unsupported when rendering is off.
  Result<RenderedView> render(std::string_view camera, bool segmentation = true);
  Result<CameraModel> camera(std::string_view camera) const;
  /// What an RGB-D camera with a detector and segmenter gives of `camera`
  /// now, whatever options.record_perception says: colour, depth (mm),
  /// instance masks with the finest names (a drawer, not its cabinet; the
  /// robot as Frame::kRobotSegmentLabel) and the camera. What
  /// vireskill_sim_ros publishes. not_found / unsupported as render().
  Result<Frame> perception_frame(std::string_view camera);
  /// The object a named part belongs to ("top drawer" -> its cabinet);
  /// nullopt for a name that is no part.
  [[nodiscard]] std::optional<std::string> owner_of(std::string_view part) const;
  /// An oriented box: a LIBERO region as its goal checks see it (a table zone or an object's site).
  struct RegionBox {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
  };
  /// The current task's region `name` now ("basket_1_contain_region"). not_found
  /// for a name that is no such region (vireskill's own regions are not boxes).
  Result<RegionBox> region_box(std::string_view name) const;
  /// An articulated part's joint now, in the world frame.
  struct JointState {
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< slide direction or hinge axis (world)
    Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  ///< a point on the hinge axis (world)
    double value = 0.0;
    double lower = 0.0, upper = 0.0;                   ///< its range
    bool slide = true;
    double open_value = 0.0;    ///< a value that counts as open / on (LIBERO: the middle of its open range)
    double closed_value = 0.0;  ///< a value that counts as closed / off
  };
  /// A part, an item with parts (its first) or a LIBERO region on a drawer
  /// ("wooden_cabinet_1_top_region": the drawer that carries it). not_found otherwise.
  Result<JointState> joint_state(std::string_view name) const;
  /// The part behind such a name ("top drawer"), if any.
  [[nodiscard]] std::optional<std::string> part_of(std::string_view name) const;
  /// The arm (robot "panda"): its model, where its base stands and its joints
  /// now (the robot's own sensors). nullopt for the floating gripper. The model
  /// lives as long as the environment's current scene.
  struct ArmState {
    const RobotModel* model = nullptr;
    Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
    Eigen::VectorXd joints;
  };
  [[nodiscard]] std::optional<ArmState> arm() const;
  /// The task's goal predicates as text, e.g. "In(red block, basket)".
  [[nodiscard]] std::vector<std::string> goal_predicates() const;
  /// Seconds simulated since reset.
  [[nodiscard]] double sim_time() const;
  /// The MJCF document of the current scene (for debugging).
  [[nodiscard]] const std::string& scene_xml() const;

  struct Impl;

 private:
  explicit MujocoEnvironment(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Write a frame as PNG. invalid_argument for a malformed frame, io_error on write failure.
VIRESKILL_SIM_EXPORT Result<void> write_png(const std::string& path, const Frame& frame);

}  // namespace vireskill::sim
