#pragma once
// CollisionWorld: the scene as FCL collision geometry, plus the gripper.
//
// Built from what an Environment reports: named object boxes, the scene point
// cloud (voxelised into boxes), and the table plane. Queries place the
// gripper (and the object it holds, if any) at a pose and report the first
// named scene entity it touches, skipping entities that are allowed to touch
// (the grasp target during the final approach, the support surface while
// placing).
//
// Two strictnesses (SegmentCheck), both conservative, with m = safety_margin:
//  * plan:   query boxes inflated by m, segment samples so close that no
//            gripper point moves more than m/2 between two: a free segment
//            keeps the real gripper at least m/2 from every entity along the
//            whole continuous motion.
//  * verify: boxes inflated by 0.4 m, samples 0.4 m apart: a free result
//            proves the real gripper never touches anything along the motion,
//            and every piece of a plan-free path is verify-free (its
//            clearance m/2 exceeds 0.4 m), so planned paths always pass the
//            SafetyEnvelope, however they are resampled.
//
// Threading: const queries may run concurrently from several threads; any
// mutation (add/remove/attach/allow) needs exclusive access.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/environment.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/gripper_model.hpp"
#include "vireskill/motion/robot_model.hpp"

namespace vireskill {

struct CollisionWorldOptions {
  Aabb workspace;                      ///< required: the reachable box (Environment::workspace())
  std::optional<double> table_height;  ///< z of the table top; nullopt = no table in the scene
  double voxel_size = 0.01;            ///< m, edge of the boxes a point cloud is voxelised into
  double safety_margin = 0.005;        ///< m, the inflation m of plan checks (see above); > 0
  /// Cloud points at most this far above the table top are the table itself
  /// (the table plane already covers them) and are dropped.
  double table_point_tolerance = 0.01;
  /// Cloud points within this distance of a named object's box belong to that
  /// object (so allowing contact with the object also covers its points).
  double object_point_tolerance = 0.01;
  GripperModel gripper;
};

/// The JSON form of CollisionWorldOptions: an object with "workspace" (required), "table_height" (null: no table), "voxel_size", "safety_margin", "table_point_tolerance", "object_point_tolerance"; the gripper model is not part of it. What is left out keeps its
/// default; parse_error naming the path for bad JSON, an unknown key (the
/// known ones listed), a missing required one or a value out of its range.
VIRESKILL_EXPORT Result<CollisionWorldOptions> collision_world_options_from_json(std::string_view text);
/// Its JSON form, compact; read back equal.
VIRESKILL_EXPORT std::string to_json(const CollisionWorldOptions& options);

/// What add_point_cloud did with the points.
struct PointCloudStats {
  std::size_t voxels = 0;              ///< occupied voxels
  std::size_t boxes = 0;               ///< collision boxes added (runs of voxels along x merged)
  std::size_t dropped_non_finite = 0;  ///< NaN / inf points (common in depth images)
  std::size_t dropped_table = 0;       ///< points on the table top
  std::size_t dropped_in_objects = 0;  ///< points inside a named object's box
};

/// How strictly a query is checked (see the header comment).
enum class SegmentCheck { plan, verify };

/// The first collision on a motion.
struct SegmentCollision {
  double fraction = 0.0;  ///< where along the segment, 0 = start .. 1 = end (a sample, conservative)
  std::string object;     ///< name of the entity hit
};

class CollisionWorld {
 public:
  /// The name of the table entity (allow contact with it while placing).
  static constexpr std::string_view table_name = "table";
  /// The "entity" a query reports for a pose with NaN / inf in it (blocked, never free).
  static constexpr std::string_view invalid_pose_name = "<non-finite pose>";

  /// invalid_argument for an invalid workspace, gripper, voxel size or margin.
  [[nodiscard]] VIRESKILL_EXPORT static Result<CollisionWorld> create(CollisionWorldOptions options);

  /// A world from an Environment's current observation: every object in
  /// object_names() as its detected box (objects that fail detection are
  /// skipped with a warning), then scene_points() voxelised as "scene", and
  /// the held object attached. `options.workspace` is replaced by env.workspace().
  [[nodiscard]] VIRESKILL_EXPORT static Result<CollisionWorld> from_environment(Environment& env,
                                                                               CollisionWorldOptions options);

  VIRESKILL_EXPORT CollisionWorld(CollisionWorld&&) noexcept;
  VIRESKILL_EXPORT CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;
  VIRESKILL_EXPORT ~CollisionWorld();

  // --- scene -----------------------------------------------------------------
  /// Add a named box. invalid_argument for an empty name, an invalid box or a
  /// name already used (names are how errors and allowed contacts refer to things).
  VIRESKILL_EXPORT Result<void> add_box(std::string name, const Aabb& box);
  VIRESKILL_EXPORT Result<void> add_box(std::string name, const OrientedBox& box);
  /// Add an observed object as its AABB, under its name; an object with a
  /// handle standing out of a front that faces along x or y
  /// (front_handle_of) as two boxes: its body up to the face, and what stands
  /// out of the face.
  VIRESKILL_EXPORT Result<void> add_object(const ObjectObservation& object);
  /// Voxelise a cloud into boxes of `voxel_size` under one name. Add named
  /// objects first: points inside them and on the table are dropped (see stats).
  VIRESKILL_EXPORT Result<PointCloudStats> add_point_cloud(std::string name, const PointCloud& cloud);
  /// not_found when no entity has that name.
  VIRESKILL_EXPORT Result<void> remove(std::string_view name);
  [[nodiscard]] VIRESKILL_EXPORT bool contains(std::string_view name) const;
  /// Names of the scene entities (the table and the held object included), in insertion order.
  [[nodiscard]] VIRESKILL_EXPORT std::vector<std::string> entity_names() const;

  // --- held object -----------------------------------------------------------
  /// The box entity `name` is now held: it moves rigidly with the gripper,
  /// keeping its pose relative to `gripper_pose` (the TCP pose at grasp time),
  /// and is checked against the scene. not_found for an unknown name,
  /// invalid_argument for the table or a point-cloud entity, or when already holding.
  VIRESKILL_EXPORT Result<void> attach(std::string_view name, const Pose& gripper_pose);
  /// Release the held object where it is when the TCP is at `gripper_pose`: it
  /// becomes a scene entity again. not_found when nothing is held.
  VIRESKILL_EXPORT Result<void> detach(const Pose& gripper_pose);
  [[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> held() const;

  // --- allowed contacts ------------------------------------------------------
  /// Contacts with this entity are ignored by every query until disallowed.
  /// not_found for an unknown name.
  VIRESKILL_EXPORT Result<void> allow_contact(std::string_view name);
  VIRESKILL_EXPORT void disallow_contact(std::string_view name);
  VIRESKILL_EXPORT void clear_allowed_contacts();
  [[nodiscard]] VIRESKILL_EXPORT std::vector<std::string> allowed_contacts() const;

  // --- queries ---------------------------------------------------------------
  /// The name of the first entity the gripper (opening in [opening_min,
  /// opening_max], fractions) and the held object touch with the TCP at
  /// `tcp`; nullopt when free; invalid_pose_name for a non-finite pose.
  [[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> first_collision(
      const Pose& tcp, double opening_min, double opening_max, SegmentCheck check = SegmentCheck::plan) const;
  [[nodiscard]] std::optional<std::string> first_collision(const Pose& tcp, double opening) const {
    return first_collision(tcp, opening, opening);
  }
  /// The first collision on the straight motion from `from` to `to` (linear
  /// position, shortest-arc slerp orientation) with the gripper opening
  /// anywhere between the two values; nullopt when the whole motion is free.
  /// The cost grows linearly with the motion's length (see segment_samples).
  [[nodiscard]] VIRESKILL_EXPORT std::optional<SegmentCollision> first_collision_on_segment(
      const Pose& from, const Pose& to, double opening_from, double opening_to,
      SegmentCheck check = SegmentCheck::plan) const;
  /// Whether the same motion is free, checking the same samples coarse to fine
  /// (faster than first_collision_on_segment when the motion is blocked).
  [[nodiscard]] VIRESKILL_EXPORT bool is_segment_free(const Pose& from, const Pose& to, double opening_from,
                                                      double opening_to,
                                                      SegmentCheck check = SegmentCheck::plan) const;
  /// The first entity that any of a robot's link shapes touches, each shape at
  /// `link_poses[i]` (world frame; RobotModel::link_frames composed with the
  /// mount), inflated like the gripper; nullopt when free. The held object and
  /// allowed contacts are as for the gripper's queries (ArmPlanner).
  [[nodiscard]] VIRESKILL_EXPORT std::optional<std::string> first_collision_of_links(
      const std::vector<std::vector<CollisionShape>>& link_shapes, const std::vector<Eigen::Isometry3d>& link_poses,
      SegmentCheck check = SegmentCheck::plan) const;
  /// How many poses first_collision_on_segment checks for this motion (>= 2).
  [[nodiscard]] VIRESKILL_EXPORT std::size_t segment_samples(const Pose& from, const Pose& to,
                                                             SegmentCheck check = SegmentCheck::plan) const;

  [[nodiscard]] VIRESKILL_EXPORT const CollisionWorldOptions& options() const;

 private:
  struct Impl;
  explicit CollisionWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vireskill
