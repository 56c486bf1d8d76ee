#pragma once
// FakeEnvironment: a deterministic, kinematic tabletop for tests.
//
// Objects are boxes. The end effector jumps to each waypoint. Closing the
// gripper inside (or within grasp_tolerance of) a movable object's box grasps
// it; a held object moves with the end effector; opening drops it onto the
// highest surface below it (another object's top or the table). One tiny
// top-down synthetic frame is recorded per waypoint. The success predicate is
// configurable; a few ready-made ones are provided. Objects can be scripted to
// slip out of the gripper, so tests can produce real-looking failures.
// Not thread-safe (as the Environment contract allows).

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "vireskill/core/environment.hpp"

namespace vireskill::testing {

struct FakeObject {
  std::string name;
  Aabb box;             ///< initial box, world frame
  bool movable = true;  ///< fixtures (plate, tray) are not
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< what detect() reports as its dominant surface normal
  /// Further boxes of the same object (a mug's handle), world frame at the
  /// start, moving with it: detect() reports the box around all of them and
  /// points on each. Perception only: grasps and contacts use `box`.
  std::vector<Aabb> parts;
};

class FakeEnvironment;
using FakePredicate = std::function<bool(const FakeEnvironment&)>;

struct FakeSceneConfig {
  Aabb workspace{Eigen::Vector3d(-0.5, -0.5, 0.0), Eigen::Vector3d(0.5, 0.5, 0.6)};
  double table_height = 0.0;
  std::vector<FakeObject> objects;
  double position_jitter = 0.0;   ///< metres; each seed shifts movable objects by up to this in x/y
  double grasp_tolerance = 0.02;  ///< metres
  int frame_size = 8;             ///< frames are frame_size x frame_size pixels
  Pose default_pose{Eigen::Vector3d(0.0, 0.0, 0.4), Eigen::Quaterniond::Identity()};
  FakePredicate success;          ///< default: never succeeds
  std::map<std::string, FakePredicate> predicates;  ///< reported in state().predicates
};

class VIRESKILL_EXPORT FakeEnvironment final : public Environment {
 public:
  explicit FakeEnvironment(FakeSceneConfig config);

  // Environment
  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override;
  [[nodiscard]] std::vector<std::string> object_names() const override;
  [[nodiscard]] Aabb workspace() const override { return config_.workspace; }
  Result<ObjectObservation> detect(std::string_view name) override;
  PointCloud scene_points() override;
  [[nodiscard]] EndEffectorState end_effector() const override { return ee_; }
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override;
  [[nodiscard]] std::vector<Frame> frames() const override { return frames_; }
  [[nodiscard]] std::size_t frame_count() const override { return frames_.size(); }
  bool success() override;
  [[nodiscard]] std::optional<SceneState> state() const override;

  // Test controls and queries
  /// Grasps of these objects slip: the gripper closes but does not hold them.
  void set_slippery(std::set<std::string> names) { slippery_ = std::move(names); }
  /// The cameras cannot see these (occluded): detect() is not_found for them,
  /// while object_names() still lists them.
  void set_hidden(std::set<std::string> names) { hidden_ = std::move(names); }
  /// The cameras see only this fraction (0, 1] of the object, its part of
  /// lowest x (the hand over the rest of it): detect() reports those points
  /// and their box. 1 (the default) sees it whole.
  void set_visible_fraction(const std::string& name, double fraction) { visible_[name] = fraction; }
  /// Moves the object's box by `by` (a push the fake's physics does not
  /// model); unknown names are ignored.
  void move_object(const std::string& name, const Eigen::Vector3d& by) {
    if (auto it = boxes_.find(name); it != boxes_.end()) it->second = Aabb{it->second.min + by, it->second.max + by};
  }
  /// The object's current box; nullptr for an unknown name.
  [[nodiscard]] const Aabb* box(std::string_view name) const;
  [[nodiscard]] int reset_count() const { return resets_; }
  [[nodiscard]] int follow_count() const { return follows_; }
  [[nodiscard]] std::uint64_t last_seed() const { return seed_; }
  [[nodiscard]] const FakeSceneConfig& config() const { return config_; }

  /// `a` rests on top of `b`: a's bottom within 1 cm of b's top and a's centre over b.
  [[nodiscard]] static FakePredicate on(std::string a, std::string b);
  /// `a` is held by the gripper.
  [[nodiscard]] static FakePredicate held(std::string a);
  [[nodiscard]] static FakePredicate all_of(std::vector<FakePredicate> parts);

 private:
  void grasp_or_release(double gripper);
  void drop(const std::string& name);
  void record_frame(int step_index);

  FakeSceneConfig config_;
  std::map<std::string, Aabb> boxes_;
  std::set<std::string> slippery_;
  std::set<std::string> hidden_;
  std::map<std::string, double> visible_;
  EndEffectorState ee_;
  std::vector<Frame> frames_;
  std::uint64_t seed_ = 0;
  int resets_ = 0;
  int follows_ = 0;
  double clock_ = 0.0;
};

}  // namespace vireskill::testing
