#pragma once
// What an Environment reports about the world.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vireskill/core/geometry.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// One detected object, from perception (or ground truth in a simulator's debug mode).
struct ObjectObservation {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< mean of the object's points
  Aabb aabb;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< dominant surface normal (unit)
  PointCloud points;                                   ///< the object's points (may be empty)
};

/// An observation of `name` from its perceived points: the box around them,
/// their mean, and the normalised sum of their normals (+z when they carry
/// none or those cancel). What a world's detect() returns once it has lifted
/// an object's pixels into the world (the MuJoCo world, the robot bridge).
[[nodiscard]] VIRESKILL_EXPORT ObjectObservation observation_of(std::string name, PointCloud points);

/// The unit normal at a depth pixel's world point `p` from its neighbours
/// to the right and below (a caller passes the left or upper one where those
/// are missing), turned to face the camera at `eye`; +z when either is
/// missing or they are collinear with `p`.
[[nodiscard]] VIRESKILL_EXPORT Eigen::Vector3d pixel_normal(const Eigen::Vector3d& p, const std::optional<Eigen::Vector3d>& right,
                                                           const std::optional<Eigen::Vector3d>& down, const Eigen::Vector3d& eye);

/// An object's footprint on the table: the axes of the smallest rectangle
/// around its points (what a grasp is chosen from: jaws across the narrow side).
struct Footprint {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< m, the middle of the extents along both axes
  double narrow_yaw = 0.0;  ///< heading of the narrow axis, radians from world +x, in (-pi/2, pi/2]
  double narrow = 0.0;      ///< m, the extent along the narrow axis
  double wide = 0.0;        ///< m, the extent across it (>= narrow)
};

/// The footprint of a set of points (non-finite ones skipped): the smallest
/// rectangle around their horizontal projection (a box's faces), its axes and
/// the full extents along each. No finite point gives a zero footprint;
/// collinear points a zero narrow extent.
[[nodiscard]] VIRESKILL_EXPORT Footprint footprint_of(const std::vector<Eigen::Vector3d>& points);

/// The outward normal of an object's front face, horizontal: of the four
/// side directions of its footprint, the one nearest the perceived `normal`
/// (a drawer front seen at a slant still faces straight out). Zero when
/// `normal` is vertical.
[[nodiscard]] VIRESKILL_EXPORT Eigen::Vector3d front_normal_of(const std::vector<Eigen::Vector3d>& points,
                                                               const Eigen::Vector3d& normal);

/// A handle standing out of an object's front (a drawer's bar on its posts).
struct FrontHandle {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< the front's outward normal (front_normal_of)
  double face = 0.0;                    ///< m, where the front face lies along `normal` (p . normal)
  std::vector<Eigen::Vector3d> points;  ///< the handle's points: more than 5 mm out of the face
  double depth = 0.0;                   ///< m, how far the handle's front stands out of the face
  double gap = 0.0;                     ///< m, between the face and the back of the bar (room to hook a finger in)
};

/// The handle on the front of an object seen as `points` with the perceived
/// `normal`: the points more than 5 mm out of its front face (the middle of
/// the densest 5 mm slab within 8 cm behind the front-most point, along
/// front_normal_of), when there are at least 8 of them and they span less of
/// the front than the face does (not an open drawer's side walls). The bar is
/// the run of dense 2.5 mm slabs (30 % of the densest) from the front back;
/// between it and the face is the gap its posts leave. None without one.
[[nodiscard]] VIRESKILL_EXPORT std::optional<FrontHandle> front_handle_of(const std::vector<Eigen::Vector3d>& points,
                                                                          const Eigen::Vector3d& normal);

/// The end effector, as the robot's own sensors report it.
struct EndEffectorState {
  Pose pose;  ///< the tool centre point in the world
  /// The *measured* jaw gap as a fraction of the maximum opening: 1 fully
  /// open, 0 closed on nothing, and > 0 while an object is between the closed
  /// fingers (its width over the maximum). The perception reflectors tell a
  /// grasp from a miss by it, so a world must not report 0 whenever the
  /// gripper was commanded closed (the executor warns once if a world does
  /// so while `holding` names an object).
  double gripper_opening = 1.0;
  /// What the world says is held (simulators know; a robot may not): used by
  /// the executor's bookkeeping and the oracle, never by perception.
  std::optional<std::string> holding;
};

/// Privileged simulator state, for state-based reflection and tests. Real
/// robots return std::nullopt from Environment::state().
struct SceneState {
  struct Object {
    std::string name;
    Pose pose;
    Aabb aabb;
  };
  std::vector<Object> objects;
  std::vector<std::pair<std::string, std::string>> contacts;  ///< pairs of object names in contact
  std::optional<std::string> held;                            ///< the object in the gripper, if any
  std::map<std::string, double> joints;                       ///< articulated fixtures (drawer slide, button)
  std::map<std::string, bool> predicates;                     ///< goal predicate -> holds now
  EndEffectorState end_effector;

  [[nodiscard]] const Object* find(const std::string& name) const {
    for (const auto& o : objects)
      if (o.name == name) return &o;
    return nullptr;
  }
};

/// What reset() tells the caller about the scene it built.
struct SceneInfo {
  std::vector<std::string> object_names;
  Aabb workspace;
};

}  // namespace vireskill
