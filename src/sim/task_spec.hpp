#pragma once
// Private: the parsed form of a task document (docs/sim.md, "Task format").

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/libero_registry.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/task.hpp"

namespace vireskill::sim::detail {

/// `asset`: an object built from one of LIBERO's XMLs (sim/libero_asset.hpp).
enum class Kind { block, can, bottle, cup, mug, bowl, plate, tray, basket, bin, saucepan, lid, cabinet, button, lamp, asset };

std::string_view to_string(Kind kind);
/// Fixtures are welded to the table; everything else has a free joint.
/// (An asset is a fixture when the task lists it under "fixtures": ItemSpec::fixture.)
bool is_fixture(Kind kind);

/// A placement region: x/y ranges (metres, world frame when the target is the
/// table, relative to the target item's centre otherwise), as in BDDL.
struct Region {
  std::string name;
  std::string target = "table";
  std::vector<std::array<double, 4>> ranges;  ///< (x_min, y_min, x_max, y_max)
  double yaw_min = 0.0;
  double yaw_max = 0.0;
  std::string site;  ///< a site of the target's asset that is the region (LIBERO: "top_region"); ranges may be empty
};

struct ItemSpec {
  std::string name;                    ///< as shown to planners: "white mug"
  Kind kind = Kind::block;
  std::string colour;                  ///< palette name
  std::array<float, 4> rgba{0.5f, 0.5f, 0.5f, 1.0f};
  std::array<double, 3> size_min{};    ///< full dimensions, meaning per kind (docs/sim.md)
  std::array<double, 3> size_max{};
  double mass = 0.1;                   ///< kg (movable items)
  double friction = 1.0;               ///< sliding friction coefficient
  std::vector<std::string> drawers;    ///< cabinet: drawer names, top first; asset: its parts' names (asset_joints order)
  bool initially_on = true;            ///< lamp: initial state
  bool fixture = false;                ///< welded to the table (is_fixture(kind), or an asset listed under fixtures)
  // kind == asset:
  const LiberoCategory* category = nullptr;      ///< points into `registry`
  std::shared_ptr<const LiberoRegistry> registry;
  std::shared_ptr<const AssetModel> model;
  std::string libero_name;                       ///< the BDDL instance name ("akita_black_bowl_1")
  std::vector<std::string> asset_joints;         ///< the asset's joints that are named parts (drawers' order)
};

struct Placement {
  std::string relation;  ///< "On" or "In"
  std::string item;
  std::string target;    ///< region name or item name
};

struct GoalNode {
  enum class Op { leaf, all, any, negate } op = Op::leaf;
  std::string predicate;             ///< leaf: "On", "In", ...
  std::vector<std::string> args;     ///< leaf arguments (item, part, region names)
  std::vector<GoalNode> children;
};

struct TaskSpec {
  Task task;
  std::vector<Region> regions;
  std::vector<ItemSpec> items;
  std::vector<Placement> placements;
  std::vector<std::pair<std::string, double>> joints;  ///< initial articulation ("top drawer" -> 0.12 m)
  GoalNode goal;
  /// Goal predicates decided as LIBERO's object states decide them (a task
  /// imported from BDDL; mujoco_predicates.cpp), not by vireskill's own rules.
  bool libero_semantics = false;
  std::array<double, 2> table_half{0.45, 0.6};   ///< the work surface's half extents (m)
  std::array<double, 3> table_rgba{0.78, 0.7, 0.58};
  double zone_z = -0.005;  ///< LIBERO: where its surface goal zones sit relative to the table top
  /// The front camera's pose when the task sets it ("camera": LIBERO's
  /// agentview for its tasks); otherwise the world's own front camera.
  struct CameraPose {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< MuJoCo's: the camera looks along its -z
    double fovy_degrees = 45.0;
  };
  std::optional<CameraPose> camera;
  /// What the task is meant to run on ("robot": "panda" or "floating"; empty:
  /// not said, the Panda). The world's robot option "auto" follows it.
  std::string robot;
};

Result<TaskSpec> parse_task_spec(std::string_view json_text);
/// "And(In(red block, basket), Open(top drawer))"
std::string describe(const GoalNode& node);
/// The leaves, in order.
void collect_leaves(const GoalNode& node, std::vector<const GoalNode*>& out);

}  // namespace vireskill::sim::detail
