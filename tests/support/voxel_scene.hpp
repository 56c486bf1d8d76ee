#pragma once
// The benchmark scene of VOXPOSER.md: an n^3 grid, the start near an upper
// corner, the target (a voxel or a blob^3 cube) near the opposite lower
// corner, three obstacle boxes between them. Shared by the voxel and C ABI
// benchmarks so both measure the same work.
#include <algorithm>
#include <cstdint>

#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill::testing_scene {

struct Scene {
  VoxelGrid<double> affordance, avoidance;
  VoxelGrid<std::uint8_t> targets;
  VoxelIndex start;
};

// blob = 0: a single target voxel; otherwise a blob^3 cube.
inline Scene make_scene(int n, int blob) {
  Scene s;
  const auto shape = GridShape::cube(n);
  (void)s.affordance.reshape(shape, 0.0);
  (void)s.avoidance.reshape(shape, 0.0);
  (void)s.targets.reshape(shape, 0);
  const auto at = [n](double f) { return static_cast<int>(f * (n - 1)); };
  s.start = VoxelIndex(at(0.9), at(0.1), at(0.9));
  const VoxelIndex t(at(0.1), at(0.9), at(0.1));
  const int r = blob > 0 ? blob / 2 : 0;
  s.affordance.fill_box(t.array() - r, t.array() + (blob > 0 ? blob - 1 - r : 0), 1.0);
  s.targets.fill_box(t.array() - r, t.array() + (blob > 0 ? blob - 1 - r : 0), 1);
  const int b = std::max(2, n / 8);
  s.avoidance.fill_box(VoxelIndex(at(0.5), at(0.5), at(0.5)), VoxelIndex(at(0.5) + b, at(0.5) + b, at(0.5) + b), 1.0);
  s.avoidance.fill_box(VoxelIndex(at(0.3), at(0.6), at(0.2)), VoxelIndex(at(0.3) + b, at(0.6) + b, at(0.2) + b), 1.0);
  s.avoidance.fill_box(VoxelIndex(at(0.7), at(0.3), at(0.6)), VoxelIndex(at(0.7) + b, at(0.3) + b, at(0.6) + b), 1.0);
  return s;
}

}  // namespace vireskill::testing_scene
