#pragma once
// The executor settings recommended for the MuJoCo world: its table height
// and its gripper's collision geometry. The one sim header that may use lmp
// (docs/architecture.md): the world itself never depends on the executor.

#include <string_view>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/sim/export.hpp"

namespace vireskill::sim {

/// A VoxelExecutorConfig for MujocoEnvironment: table top at z = 0 and
/// MujocoEnvironment::gripper_model(robot) for motion planning and the
/// envelope. "panda", and "auto" (the world's default robot), also set the
/// arm (RobotModel::panda(): every motion checked against it); "floating" is
/// the floating gripper alone.
[[nodiscard]] VIRESKILL_SIM_EXPORT lmp::VoxelExecutorConfig executor_config(std::string_view robot = "auto");

}  // namespace vireskill::sim
