#pragma once
// Private: turns a TaskSpec and a seed into an MJCF document and the layout
// of the items in it.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/task_spec.hpp"
#include "vireskill/core/encoding.hpp"
#include "vireskill/core/geometry.hpp"

namespace vireskill::sim::detail {

/// Deterministic across platforms (std distributions are not): SplitMix64.
class SeededRandom {
 public:
  explicit SeededRandom(std::uint64_t seed) : state_(seed ^ kSplitmix64Gamma) {}
  std::uint64_t next();
  double uniform(double lo, double hi);  ///< [lo, hi]
 private:
  std::uint64_t state_;
};

struct PlacedItem {
  const ItemSpec* spec = nullptr;
  std::string body;                  ///< MuJoCo body name ("item3")
  std::array<double, 3> size{};      ///< sampled full dimensions
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< bottom centre
  double yaw = 0.0;
  double mass = 0.0;                 ///< after the seed's variation
  double friction = 1.0;
  double footprint_radius = 0.0;     ///< for non-overlapping placement
  double top_height = 0.0;           ///< above the item's base: where On(x, item) rests
  double floor_height = 0.0;         ///< above the base: where In(x, item) rests
  // kind == asset:
  Eigen::Quaterniond tilt = Eigen::Quaterniond::Identity();  ///< LIBERO's rotation about its rotation axis, before the yaw
  double origin_height = 0.0;        ///< the asset's origin above its lowest collision point
  std::vector<std::string> bodies;   ///< every MuJoCo body the item is made of (the scene fills it)
  Eigen::Vector2d footprint_offset = Eigen::Vector2d::Zero();  ///< footprint centre from `position`, before the yaw

  /// The centre of the footprint disc (footprint_radius) in the world's xy.
  [[nodiscard]] Eigen::Vector2d footprint_centre() const;

  /// The item's frame in the world (its body's pose: position lifted by origin_height).
  [[nodiscard]] Eigen::Isometry3d frame() const;
};

/// A named articulated part: a drawer, a button cap, a lamp switch.
struct PartInfo {
  std::string name;          ///< as shown to planners
  std::string body;          ///< its MuJoCo body
  std::string joint;         ///< its MuJoCo joint
  int owner = -1;            ///< index into SceneLayout::items
  double open_value = 0.0;   ///< joint value meaning fully open / pressed / on
};

struct SceneLayout {
  std::string xml;
  std::vector<PlacedItem> items;
  std::vector<PartInfo> parts;
};

/// What moves the gripper: a free palm welded to a mocap target, or the
/// Franka Panda on a pedestal at the table's near edge (docs/sim.md "The arm").
enum class RobotKind { floating, panda };

struct SceneOptions {
  int offscreen_width = 256;
  int offscreen_height = 256;
  double timestep = 0.002;
  RobotKind robot = RobotKind::floating;
};

/// The Panda's base in the world: behind the table's near edge (-x), at the
/// table top's height, facing +x (towards the front camera).
Eigen::Vector3d panda_mount(const TaskSpec& spec);

/// Gripper geometry (palm frame: origin at the tool centre point between the pads).
inline constexpr double kFingerTravel = 0.05;      ///< m per finger: 10 cm maximum opening (the floating gripper)
inline constexpr double kPandaFingerTravel = 0.04; ///< m per finger: the Panda hand's 8 cm
inline double finger_travel(RobotKind r) { return r == RobotKind::panda ? kPandaFingerTravel : kFingerTravel; }
inline constexpr double kFingertipBelowTcp = 0.02; ///< the pads extend this far below the TCP
inline constexpr double kTableHalfX = 0.45;
inline constexpr double kTableHalfY = 0.6;

Result<SceneLayout> build_scene(const TaskSpec& spec, std::uint64_t seed, const SceneOptions& options);

}  // namespace vireskill::sim::detail
