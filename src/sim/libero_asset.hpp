#pragma once
// Private: one of LIBERO's object XMLs (src/sim/libero_assets/), read into
// the bodies, collision geoms, sites and joints the world rebuilds it from.
//
// Only what a physics model needs is kept: primitive collision geoms (group 0,
// or any geom that collides), sites, joints and explicit inertials. Visual
// meshes and materials are dropped (their files are not shipped); the world
// tints the collision geoms instead (docs/sim.md, "LIBERO's task files").

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/geometry.hpp"

namespace vireskill::sim::detail {

struct AssetGeom {
  std::string type = "sphere";  ///< box, cylinder, capsule, sphere, ellipsoid
  std::array<double, 3> size{};
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
  std::array<double, 3> friction{1.0, 0.005, 0.0001};
  double density = 1000.0;
  std::optional<double> mass;
};

struct AssetSite {
  std::string name;
  std::string type = "sphere";
  std::array<double, 3> size{0.005, 0.005, 0.005};
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
};

struct AssetJoint {
  std::string name;
  std::string type = "hinge";  ///< hinge or slide (free joints are the world's)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  std::optional<std::pair<double, double>> range;
  double damping = 0.0;
  double armature = 0.0;
  double frictionloss = 0.0;
};

struct AssetInertial {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  double mass = 0.0;
  Eigen::Vector3d diaginertia = Eigen::Vector3d::Zero();
};

struct AssetBody {
  std::string name;  ///< as in the XML ("" when unnamed)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
  std::vector<AssetGeom> geoms;
  std::vector<AssetSite> sites;
  std::vector<AssetJoint> joints;
  std::optional<AssetInertial> inertial;
  std::vector<AssetBody> children;
};

/// A site found in an asset: its pose in the asset's root frame (all joints
/// at zero) and the chain of bodies that carry it.
struct AssetSiteInfo {
  const AssetSite* site = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::vector<const AssetBody*> path;  ///< root first
};

struct AssetModel {
  std::string path;
  AssetBody root;  ///< the body named "object" (else the worldbody's first), at the origin: LIBERO's object frame
  /// The outer body's sites, which describe the object (bottom_site, top_site,
  /// horizontal_radius_site) but are not part of it; find_site() finds them too.
  std::vector<AssetSite> descriptive_sites;

  /// The box around every collision geom, in the root frame, after `frame`.
  [[nodiscard]] Aabb collision_bounds(const Eigen::Isometry3d& frame = Eigen::Isometry3d::Identity()) const;
  /// With `joint_values` (joint name -> value) the site moves with its
  /// drawer or door as MuJoCo would move it; joints not listed stay at zero.
  [[nodiscard]] std::optional<AssetSiteInfo> find_site(const std::string& name,
                                                       const std::map<std::string, double>& joint_values = {}) const;
  /// The highest top of the collision geoms (root frame, joints at
  /// `joint_values`) whose xy box overlaps `footprint`'s, counting only tops
  /// at or below `below_z`; nullopt when none does. Where an object placed on
  /// or in a site must stand so it does not start inside the geometry.
  [[nodiscard]] std::optional<double> support_under(const Aabb& footprint, double below_z,
                                                    const std::map<std::string, double>& joint_values = {}) const;
  /// Every joint, depth first.
  [[nodiscard]] std::vector<const AssetJoint*> joints() const;
};

/// Reads one object XML. io_error when unreadable, parse_error "<path>: ..."
/// when it is not XML or has no body, or uses an element this reader does not
/// model (an <include>, a mesh collision geom).
Result<AssetModel> read_asset(const std::string& path);

/// The rotation MuJoCo's `quat`, `euler` (XYZ, radians) or `axisangle` give.
Eigen::Quaterniond rotation_of(const std::string& quat, const std::string& euler, const std::string& axisangle);

}  // namespace vireskill::sim::detail
