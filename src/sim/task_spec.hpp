#pragma once
// Private: the parsed form of a task document (docs/sim.md, "Task format").

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/task.hpp"

namespace vireskill::sim::detail {

enum class Kind { block, can, bottle, cup, mug, bowl, plate, tray, basket, bin, saucepan, lid, cabinet, button, lamp };

std::string_view to_string(Kind kind);
/// Fixtures are welded to the table; everything else has a free joint.
bool is_fixture(Kind kind);

/// A placement region: x/y ranges (metres, world frame when the target is the
/// table, relative to the target item's centre otherwise), as in BDDL.
struct Region {
  std::string name;
  std::string target = "table";
  std::vector<std::array<double, 4>> ranges;  ///< (x_min, y_min, x_max, y_max)
  double yaw_min = 0.0;
  double yaw_max = 0.0;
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
  std::vector<std::string> drawers;    ///< cabinet: drawer names, top first
  bool initially_on = true;            ///< lamp: initial state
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
};

Result<TaskSpec> parse_task_spec(std::string_view json_text);
/// "And(In(red block, basket), Open(top drawer))"
std::string describe(const GoalNode& node);
/// The leaves, in order.
void collect_leaves(const GoalNode& node, std::vector<const GoalNode*>& out);

}  // namespace vireskill::sim::detail
