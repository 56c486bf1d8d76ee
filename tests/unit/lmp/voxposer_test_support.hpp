#pragma once
// Shared fixtures for the VoxPoser API and VoxelExecutor tests: a tabletop
// with a red and a blue block on FakeEnvironment, and the hand-written skill
// "put the red block on the blue block" (composer + low-level programs).

#include <map>
#include <string>
#include <vector>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/testing/example_skills.hpp"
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

using vireskill::testing::detect_program;

inline Skill red_on_blue_skill() {
  Skill s = vireskill::testing::pick_and_place_skill(
      {"demo/red_on_blue", "put the red block on the blue block", "red block", "blue block", 5, false});
  s.provenance = {};
  return s;
}

inline lmp::VoxelExecutorConfig fake_config() {
  lmp::VoxelExecutorConfig c;
  c.api.table_height = 0.0;  // the FakeEnvironment's table top
  return c;
}

}  // namespace voxposer_test
