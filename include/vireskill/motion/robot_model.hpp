#pragma once
// RobotModel: an arm as a serial kinematic chain — joints with limits,
// links with primitive collision shapes, a tool centre point — built in code,
// loaded from a URDF, or the built-in Franka Panda. Forward kinematics, the
// geometric Jacobian, inverse kinematics (damped least squares within the
// joint limits, seeded from a configuration) and self-collision.
//
// Frames: poses are in the chain's base frame (the base link of a URDF, the
// Panda's link0); `mount` places the base in the world, and every function
// taking or returning a world pose says so. Units: metres, radians, m/s and
// rad/s for velocity limits.
//
// Threading: a RobotModel is immutable once built; every const function may
// be called from several threads at once.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

enum class JointType { revolute, prismatic, continuous };

/// A primitive collision shape in its link's frame. capsule / cylinder: the
/// segment from `a` to `b` with `radius` (a cylinder is checked as the capsule
/// that encloses it); sphere: centre `a`, `radius`; box: centre `a`,
/// `orientation`, `half_extents`.
struct CollisionShape {
  enum class Kind { capsule, sphere, box } kind = Kind::capsule;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

/// One moving joint of the chain, with the fixed transform before it.
struct RobotJoint {
  std::string name;
  JointType type = JointType::revolute;
  /// The joint frame in the previous link's frame (URDF's joint origin; fixed
  /// joints between two moving ones are folded into it).
  Pose origin;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit, in the joint frame
  double lower = 0.0, upper = 0.0;  ///< rad or m; continuous joints: -inf, +inf
  double max_velocity = 0.0;        ///< rad/s or m/s; > 0
  std::string child_link;           ///< the link this joint moves
  std::vector<CollisionShape> shapes;  ///< the child link's collision shapes, in its frame
};

struct IkOptions {
  double position_tolerance = 1e-3;     ///< m
  double orientation_tolerance = 1e-2;  ///< rad
  int max_iterations = 100;             ///< per attempt
  int restarts = 20;                    ///< further attempts from random configurations when the seed's fails (or stalls)
  double damping = 1e-2;                ///< lambda of damped least squares
  std::uint64_t seed = 0;               ///< the restarts' random configurations
  /// false: only the position is solved (orientation left free).
  bool orientation = true;
};

class VIRESKILL_EXPORT RobotModel {
 public:
  /// The chain from its parts. invalid_argument naming the joint: an empty or
  /// repeated name, lower > upper, a non-finite origin, a zero axis, a
  /// velocity limit <= 0. `tool`: the tool centre point in the last link's frame.
  static Result<RobotModel> from_chain(std::string name, std::vector<RobotJoint> joints, Pose tool,
                                       std::vector<CollisionShape> base_shapes = {});
  /// The chain from `base_link` to `tip_link` of a URDF (urdfdom). `tool`: the
  /// TCP in the tip link's frame. Errors name the file and the element:
  /// parse_error for XML or URDF that does not parse; not_found for a link
  /// that is not in the model or no chain from base to tip; invalid_argument
  /// for a revolute or prismatic joint without limits, a floating or planar
  /// joint on the chain. Collision shapes come from the links' box, sphere
  /// and cylinder collision elements (meshes are skipped, and listed in
  /// notes()).
  static Result<RobotModel> from_urdf_file(const std::filesystem::path& path, const std::string& base_link,
                                           const std::string& tip_link, const Pose& tool = {});
  static Result<RobotModel> from_urdf_string(const std::string& urdf, const std::string& base_link,
                                             const std::string& tip_link, const Pose& tool = {},
                                             const std::string& source = "<string>");
  /// The Franka Emika Panda with its hand (docs/motion.md "The Panda"):
  /// published kinematics and limits, capsule links, the TCP 0.1034 m below
  /// the hand flange, LIBERO's home pose.
  static RobotModel panda();

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] int dof() const { return static_cast<int>(joints_.size()); }
  [[nodiscard]] const std::vector<RobotJoint>& joints() const { return joints_; }
  [[nodiscard]] std::vector<std::string> joint_names() const;
  [[nodiscard]] Eigen::VectorXd lower_limits() const;
  [[nodiscard]] Eigen::VectorXd upper_limits() const;
  [[nodiscard]] Eigen::VectorXd velocity_limits() const;
  /// The configuration a world starts from (the Panda: LIBERO's home pose);
  /// the middle of the limits unless set.
  [[nodiscard]] const Eigen::VectorXd& home() const { return home_; }
  Result<void> set_home(const Eigen::VectorXd& q);
  [[nodiscard]] const Pose& tool() const { return tool_; }
  [[nodiscard]] const std::vector<CollisionShape>& base_shapes() const { return base_shapes_; }
  /// What loading left out (mesh collision elements, fixed links after the tip).
  [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

  /// invalid_argument for a size other than dof() or a non-finite value;
  /// out_of_range naming the joint, its value and its limits.
  [[nodiscard]] Result<void> check(const Eigen::VectorXd& q) const;
  [[nodiscard]] bool within_limits(const Eigen::VectorXd& q, double tolerance = 1e-9) const;
  /// q clamped into the limits.
  [[nodiscard]] Eigen::VectorXd clamp(const Eigen::VectorXd& q) const;

  /// The TCP pose in the base frame. q must have dof() finite values (not checked
  /// against the limits: check() does that).
  [[nodiscard]] Pose forward(const Eigen::VectorXd& q) const;
  /// Every moving link's frame in the base frame (index i: the link joint i moves),
  /// then the TCP frame last.
  [[nodiscard]] std::vector<Eigen::Isometry3d> link_frames(const Eigen::VectorXd& q) const;
  /// The geometric Jacobian of the TCP in the base frame: rows 0-2 linear
  /// velocity, 3-5 angular velocity, one column per joint.
  [[nodiscard]] Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const Eigen::VectorXd& q) const;

  /// A configuration within the limits that puts the TCP at `target` (base
  /// frame), starting from `seed`. invalid_argument for a non-finite target
  /// or seed; out_of_workspace ("unreachable: ...", naming the target and the
  /// remaining error) when no attempt converges within the tolerances.
  [[nodiscard]] Result<Eigen::VectorXd> inverse(const Pose& target, const Eigen::VectorXd& seed,
                                                const IkOptions& options = {}) const;

  /// The first pair of links whose shapes overlap at q, ignoring neighbours
  /// and the pairs whose shapes touch at every configuration (computed when the
  /// model is built); nullopt when none. Link names as in joints()[i].child_link,
  /// "base" for base_shapes().
  [[nodiscard]] std::optional<std::pair<std::string, std::string>> self_collision(const Eigen::VectorXd& q) const;

 private:
  RobotModel() = default;
  void finish();  // home, the pairs self_collision skips

  std::string name_;
  std::vector<RobotJoint> joints_;
  Pose tool_;
  std::vector<CollisionShape> base_shapes_;
  Eigen::VectorXd home_;
  std::vector<std::string> notes_;
  std::vector<std::pair<int, int>> checked_pairs_;  // link indices, -1 = base
  struct CollisionGeometry;  // the links' FCL shapes, built once (self_collision runs per planner state)
  std::shared_ptr<const CollisionGeometry> geometry_;
};

}  // namespace vireskill
