#pragma once
// Shared fixtures for the VoxPoser API and VoxelExecutor tests: a tabletop
// with a red and a blue block on FakeEnvironment, and the hand-written skill
// "put the red block on the blue block" (composer + low-level programs).

#include <map>
#include <string>
#include <vector>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/testing/fake_environment.hpp"

namespace voxposer_test {

using namespace vireskill;
using vireskill::testing::FakeEnvironment;
using vireskill::testing::FakeObject;
using vireskill::testing::FakeSceneConfig;

// Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6) at map size 100: voxel = round((p - min) / extent * 99).
inline Aabb block_at(double x, double y, double half = 0.02) {
  return Aabb{Eigen::Vector3d(x - half, y - half, 0.0), Eigen::Vector3d(x + half, y + half, 2 * half)};
}

inline FakeSceneConfig blocks_scene() {
  FakeSceneConfig c;
  c.objects = {FakeObject{"red block", block_at(0.1, -0.2), true}, FakeObject{"blue block", block_at(0.1, 0.2), true}};
  c.success = FakeEnvironment::on("red block", "blue block");
  return c;
}

inline Task blocks_task() { return Task{"demo/red_on_blue", "put the red block on the blue block"}; }

inline std::string detect_program(const std::string& name) {
  std::string var = name;
  for (char& ch : var)
    if (ch == ' ') ch = '_';
  return var + " = detect('" + name + "')\nret_val = " + var + "\n";
}

inline Skill red_on_blue_skill() {
  Skill s;
  s.task_id = "demo/red_on_blue";
  s.task_description = "put the red block on the blue block";
  s.plan.steps = {{"grasp the red block"}, {"back to default pose"}, {"move to 5cm on top of the blue block"},
                  {"open gripper"}};
  auto& c = s.code;
  c[{LmpKind::composer, "grasp the red block"}] =
      "movable = parse_query_obj('gripper')\n"
      "affordance_map = get_affordance_map('a point at the center of the red block')\n"
      "gripper_map = get_gripper_map('open everywhere except 1cm around the red block')\n"
      "execute(movable, affordance_map=affordance_map, gripper_map=gripper_map)\n";
  c[{LmpKind::composer, "back to default pose"}] = "reset_to_default_pose()\n";
  c[{LmpKind::composer, "move to 5cm on top of the blue block"}] =
      "movable = parse_query_obj('gripper')\n"
      "affordance_map = get_affordance_map('a point 5cm above the blue block')\n"
      "execute(movable, affordance_map=affordance_map)\n";
  c[{LmpKind::composer, "open gripper"}] =
      "movable = parse_query_obj('gripper')\n"
      "gripper_map = get_gripper_map('open everywhere')\n"
      "execute(movable, gripper_map=gripper_map)\n";
  c[{LmpKind::parse_query_obj, "gripper"}] = detect_program("gripper");
  c[{LmpKind::parse_query_obj, "red block"}] = detect_program("red block");
  c[{LmpKind::parse_query_obj, "blue block"}] = detect_program("blue block");
  c[{LmpKind::affordance, "a point at the center of the red block"}] =
      "affordance_map = get_empty_affordance_map()\n"
      "red_block = parse_query_obj('red block')\n"
      "x, y, z = red_block.position\n"
      "affordance_map[x, y, z] = 1\n"
      "ret_val = affordance_map\n";
  c[{LmpKind::gripper, "open everywhere except 1cm around the red block"}] =
      "gripper_map = get_empty_gripper_map()\n"
      "gripper_map[:, :, :] = 1\n"
      "red_block = parse_query_obj('red block')\n"
      "set_voxel_by_radius(gripper_map, red_block.position, radius_cm=1, value=0)\n"
      "ret_val = gripper_map\n";
  c[{LmpKind::affordance, "a point 5cm above the blue block"}] =
      "affordance_map = get_empty_affordance_map()\n"
      "blue_block = parse_query_obj('blue block')\n"
      "(min_x, min_y, min_z), (max_x, max_y, max_z) = blue_block.aabb\n"
      "center_x, center_y, center_z = blue_block.position\n"
      "z = max_z + cm2index(5, 'z')\n"
      "affordance_map[center_x, center_y, z] = 1\n"
      "ret_val = affordance_map\n";
  c[{LmpKind::gripper, "open everywhere"}] =
      "gripper_map = get_empty_gripper_map()\n"
      "gripper_map[:, :, :] = 1\n"
      "ret_val = gripper_map\n";
  return s;
}

inline lmp::VoxelExecutorConfig fake_config() {
  lmp::VoxelExecutorConfig c;
  c.api.table_height = 0.0;  // the FakeEnvironment's table top
  return c;
}

}  // namespace voxposer_test
