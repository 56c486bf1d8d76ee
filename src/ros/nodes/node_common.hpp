#pragma once
// What the two nodes share: the bridge node's configuration document, which
// the sim node writes for its own world (vireskill_sim_ros --print-config).
//
//   {"environment": {"link": ..., "bridge": ..., "base_frame": ...},
//    "executor": {"table_height": m, "map_size": n, "gripper": {...}, "arm": "panda" | null},
//    "strategy": "vireskill", "store": "skills.db", "rounds": 1, "iterations": 5, "trials": 3}

#include <string>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/ros/ros_environment.hpp"

namespace vireskill::ros {

struct NodeConfig {
  RosEnvironmentConfig environment;
  /// The executor's settings for this robot; its arm is environment.bridge.arm.
  lmp::VoxelExecutorConfig executor;
  std::string strategy = "vireskill";
  std::string store = "skills.db";  ///< the skill store's locator (a SQLite path or postgresql://...)
  int rounds = 1;
  int iterations = 5;   ///< training iterations per round
  int trials = 3;       ///< evaluation trials
};

/// invalid_argument / parse_error with the JSON path of the offending value.
Result<NodeConfig> node_config_from_json(const std::string& text);
std::string to_json(const NodeConfig& config);
/// io_error naming the file.
Result<std::string> read_text_file(const std::string& path);
/// The value after `flag` in argv ("" when absent); `present` for a bare flag.
std::string argument(int argc, char** argv, const std::string& flag, bool* present = nullptr);

}  // namespace vireskill::ros
