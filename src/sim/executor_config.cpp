#include "vireskill/sim/executor_config.hpp"

#include "vireskill/sim/mujoco_environment.hpp"

namespace vireskill::sim {

lmp::VoxelExecutorConfig executor_config(std::string_view robot) {
  lmp::VoxelExecutorConfig c;
  c.api.table_height = 0.0;  // the table top is the plane z = 0
  const bool floating = robot == "floating";
  c.collision.gripper = MujocoEnvironment::gripper_model(floating ? "floating" : "panda");
  // On the Panda every motion is also checked against the arm (its reach,
  // joint speeds, self-collision, its links against the scene).
  if (!floating) c.arm = std::make_shared<const RobotModel>(RobotModel::panda());
  return c;
}

}  // namespace vireskill::sim
