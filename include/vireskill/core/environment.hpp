#pragma once
// Environment: the host's world, a simulator or a real robot.
//
// Threading: an Environment instance is used by one thread at a time. The
// library never calls one instance from two threads at once; run several
// instances for parallel rollouts (one per worker).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill {

/// What an environment's sensors give reflection, as it declares it
/// (Environment::sensors()). The loop checks a strategy's reflector against
/// this before the first rollout (Reflector::needs()).
struct Sensors {
  bool frames = false;      ///< frames() returns the camera frames recorded since reset (RGB at least)
  bool perception = false;  ///< ...and they carry depth, instance masks and the camera (Frame::has_perception())
  bool state = false;       ///< state() gives privileged simulator state
  friend bool operator==(const Sensors&, const Sensors&) = default;
};

/// The arm carrying the gripper as the robot itself reports it: its joints'
/// encoders and where its base stands in the world frame (its calibration).
struct ArmReading {
  std::vector<double> joints;  ///< rad (m for prismatic joints), in the robot model's joint order
  Pose base;                   ///< the arm's base frame in the world frame
};

class Environment : public Interface {
 public:
  /// Build the task's scene. `seed` is the stochastic factor xi: the same
  /// task and seed must give the same scene (and, in simulation, the same rollout).
  virtual Result<SceneInfo> reset(const Task& task, std::uint64_t seed) = 0;
  /// Names usable with detect(), as shown to planners: objects = [...].
  [[nodiscard]] virtual std::vector<std::string> object_names() const = 0;
  /// The reachable workspace in metres (the voxel maps cover exactly this box).
  [[nodiscard]] virtual Aabb workspace() const = 0;
  /// Observe one object. not_found for an unknown name.
  virtual Result<ObjectObservation> detect(std::string_view name) = 0;
  /// Scene points for collision checking (without the robot itself).
  virtual PointCloud scene_points() = 0;
  [[nodiscard]] virtual EndEffectorState end_effector() const = 0;
  /// Follow a trajectory that has passed the SafetyEnvelope. Frames recorded
  /// meanwhile are tagged with `step_index`.
  virtual Result<FollowReport> follow(const Trajectory& trajectory, int step_index) = 0;
  /// All frames recorded since reset, in order.
  [[nodiscard]] virtual std::vector<Frame> frames() const = 0;
  /// Number of frames recorded since reset (cheap; frames() may copy pixels).
  [[nodiscard]] virtual std::size_t frame_count() const { return frames().size(); }
  /// Whether the task's goal holds now.
  virtual bool success() = 0;
  /// Privileged state, if the environment can give it (simulators). Default: none.
  [[nodiscard]] virtual std::optional<SceneState> state() const { return std::nullopt; }
  /// A hint from the executor: whether the next rollouts' frames will be
  /// used. Evaluation only counts successes, so it turns recording off; an
  /// environment may then skip rendering them (the rollout must not change
  /// otherwise). Default: ignored, frames are recorded as always.
  virtual void set_frame_recording(bool wanted) { (void)wanted; }
  /// What this environment's sensors give (see Sensors). Default: nullopt,
  /// "not declared": the loop then learns it from the first failure it
  /// cannot diagnose. Declare it so that a reflector that cannot work with
  /// this world is refused before training starts.
  [[nodiscard]] virtual std::optional<Sensors> sensors() const { return std::nullopt; }
  /// The arm, when the gripper is on one and the world says so (the robot's
  /// own sensors, never privileged state). An executor given a robot model
  /// (VoxelExecutorConfig::arm) checks every trajectory against the arm from
  /// this reading and refuses a world whose reading does not match the model.
  /// Default: nullopt (a floating gripper, or not reported).
  [[nodiscard]] virtual std::optional<ArmReading> arm_reading() const { return std::nullopt; }
};

}  // namespace vireskill
