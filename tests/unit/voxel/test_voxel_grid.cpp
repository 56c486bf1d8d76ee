#include <catch2/catch.hpp>

#include "vireskill/voxel/value_maps.hpp"
#include "vireskill/voxel/voxel_grid.hpp"
#include "vireskill/voxel/workspace_mapping.hpp"

using namespace vireskill;

TEST_CASE("VoxelGrid rejects bad shapes and checks indices", "[voxel][grid]") {
  CHECK(VoxelGrid<double>::create({0, 4, 4}).error().code == ErrorCode::invalid_argument);
  CHECK(VoxelGrid<double>::create({-1, 4, 4}).error().code == ErrorCode::invalid_argument);
  CHECK(VoxelGrid<double>::create({1024, 1024, 1024}).error().code == ErrorCode::invalid_argument);
  auto g = VoxelGrid<double>::create({3, 4, 5}, 2.0);
  REQUIRE(g.ok());
  CHECK(g->size() == 60);
  CHECK(g->linear_index(1, 2, 3) == (1 * 4 + 2) * 5 + 3);  // C order, z fastest
  CHECK(*g->get({2, 3, 4}) == 2.0);
  CHECK(g->get({3, 0, 0}).error().code == ErrorCode::out_of_range);
  CHECK(g->set({0, -1, 0}, 1.0).error().code == ErrorCode::out_of_range);
  REQUIRE(g->set({0, 1, 2}, 7.0).ok());
  CHECK((*g)(0, 1, 2) == 7.0);
  CHECK(g->at_clamped({-5, 1, 2}) == 7.0);
  CHECK(g->at_rounded({0.4, 0.5, 2.49}) == 2.0);   // 0.5 rounds half to even: voxel (0, 0, 2)
  CHECK(g->at_rounded({0.4, 1.4, 2.49}) == 7.0);
}

TEST_CASE("round_clamp rounds half to even and clamps", "[voxel][grid]") {
  const GridShape s = GridShape::cube(10);
  CHECK(round_clamp({2.5, 3.5, -0.5}, s) == VoxelIndex(2, 4, 0));
  CHECK(round_clamp({12.0, -3.0, 9.5}, s) == VoxelIndex(9, 0, 9));
  CHECK(round_clamp({std::nan(""), 1.0, 1.0}, s) == VoxelIndex(0, 1, 1));
}

TEST_CASE("fill_box clips to the grid and counts", "[voxel][grid]") {
  auto g = *VoxelGrid<int>::create(GridShape::cube(5), 0);
  CHECK(g.fill_box({-2, -2, -2}, {1, 1, 1}, 1) == 8);
  CHECK(g.fill_box({7, 0, 0}, {9, 4, 4}, 1) == 0);
  CHECK(g.fill_box({3, 3, 3}, {2, 4, 4}, 1) == 0);  // empty box
  int sum = 0;
  for (int v : g.data()) sum += v;
  CHECK(sum == 8);
}

TEST_CASE("fill_slices follows Python slice semantics", "[voxel][grid]") {
  auto g = *VoxelGrid<int>::create({4, 5, 6}, 0);
  // m[1:3, :, -1] = 1  -> 2 * 5 voxels at z = 5
  auto n = g.fill_slices(Slice::range(1, 3), Slice::all(), Slice::index(-1), 1);
  REQUIRE(n.ok());
  // a single negative index is clamped to 0 (VoxPoser's wrapper), not counted from the end
  CHECK(*n == 10);
  CHECK(g(1, 0, 0) == 1);
  CHECK(g(1, 0, 5) == 0);
  auto m = g.fill_slices(Slice::range(-2, std::nullopt), Slice::range(0, 100, 2), Slice::index(99), 2);
  REQUIRE(m.ok());
  CHECK(*m == 2 * 3);  // x in {2, 3}, y in {0, 2, 4}, z clamped to 5
  CHECK(g(3, 4, 5) == 2);
  CHECK(g(3, 3, 5) == 0);
  CHECK(g.fill_slices(Slice::range(0, 2, 0), Slice::all(), Slice::all(), 1).error().code == ErrorCode::invalid_argument);
  CHECK(*g.fill_slices(Slice::range(3, 1), Slice::all(), Slice::all(), 9) == 0);  // empty range
}

TEST_CASE("WorkspaceMapping converts both ways with VoxPoser's rules", "[voxel][mapping]") {
  const Aabb ws{{-0.5, -1.0, 0.0}, {0.5, 1.0, 1.0}};
  CHECK(WorkspaceMapping::create(ws, {1, 10, 10}).error().code == ErrorCode::invalid_argument);
  CHECK(WorkspaceMapping::create(Aabb{{0, 0, 0}, {0, 1, 1}}, GridShape::cube(10)).error().code ==
        ErrorCode::invalid_argument);
  auto m = WorkspaceMapping::create(ws, GridShape::cube(101));
  REQUIRE(m.ok());
  CHECK(m->world_to_voxel(ws.min) == VoxelIndex(0, 0, 0));
  CHECK(m->world_to_voxel(ws.max) == VoxelIndex(100, 100, 100));
  CHECK(m->world_to_voxel({5.0, -5.0, 0.5}) == VoxelIndex(100, 0, 50));  // clipped first
  const Eigen::Vector3d p = m->voxel_to_world(VoxelIndex(50, 25, 100));
  CHECK(p.x() == Approx(0.0).margin(1e-12));
  CHECK(p.y() == Approx(-0.5));
  CHECK(p.z() == Approx(1.0));
  // cm2index uses resolution (max - min) / n: x resolution 1 m / 101 -> 5 cm = int(5.05) = 5 voxels
  CHECK(*m->cm_to_index(5.0, 0) == 5);
  CHECK(*m->cm_to_index(-5.0, 0) == -5);
  CHECK(m->cm_to_index(1.0, 3).error().code == ErrorCode::invalid_argument);
  CHECK(*m->index_to_cm(10, 2) == Approx(10 * 100.0 / 101));
}

TEST_CASE("set_voxel_by_radius fills a clipped box", "[voxel][maps]") {
  auto m = *WorkspaceMapping::create(Aabb{{0, 0, 0}, {1, 1, 1}}, GridShape::cube(100));
  auto map = *empty_scalar_map(ValueMapKind::affordance, GridShape::cube(100));
  // radius 3 cm = 3 voxels at 1 cm resolution -> 7^3 box
  CHECK(*set_voxel_by_radius(map, m, {50, 50, 50}, 3.0, 1.0) == 343);
  CHECK(map(47, 53, 50) == 1.0);
  CHECK(map(46, 50, 50) == 0.0);
  CHECK(*set_voxel_by_radius(map, m, {0, 0, 99}, 2.0, 0.5) == 3 * 3 * 3);
  CHECK(set_voxel_by_radius(map, m, {0, 0, 0}, -1.0, 1.0).error().code == ErrorCode::invalid_argument);
  auto small = *empty_scalar_map(ValueMapKind::avoidance, GridShape::cube(10));
  CHECK(set_voxel_by_radius(small, m, {0, 0, 0}, 1.0, 1.0).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("empty value maps have VoxPoser's defaults", "[voxel][maps]") {
  const GridShape s{4, 5, 6};
  CHECK(empty_scalar_map(ValueMapKind::velocity, s)->data()[7] == 1.0);
  CHECK(empty_scalar_map(ValueMapKind::gripper, s, 0.0)->data()[7] == 0.0);
  CHECK(empty_scalar_map(ValueMapKind::avoidance, s)->data()[7] == 0.0);
  CHECK(empty_scalar_map(ValueMapKind::rotation, s).error().code == ErrorCode::invalid_argument);
  auto r = empty_rotation_map(s, {0.0, 0.0, 0.0, 2.0});
  REQUIRE(r.ok());
  CHECK((*r)(1, 2, 3)[3] == 1.0);  // normalised
  CHECK(empty_rotation_map(s, {0, 0, 0, 0}).error().code == ErrorCode::invalid_argument);
  auto m = *WorkspaceMapping::create(Aabb{{0, 0, 0}, {1, 1, 1}}, GridShape::cube(11));
  OccupancyMap occ;
  CHECK(*points_to_voxel_map({{0.0, 0.0, 0.0}, {0.01, 0.0, 0.0}, {1.0, 1.0, 2.0}}, m, occ) == 2);
  CHECK(occ(10, 10, 10) == 1);
  CHECK(points_to_voxel_map({{0.0, std::nan(""), 0.0}}, m, occ).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("normalize_map follows VoxPoser", "[voxel][maps]") {
  auto m = *ScalarMap::create({2, 2, 2}, 3.0);
  REQUIRE(normalize_map(m).ok());
  CHECK(m(1, 1, 1) == 3.0);  // constant map: unchanged
  m(0, 0, 0) = 1.0;
  m(1, 1, 1) = 5.0;
  REQUIRE(normalize_map(m).ok());
  CHECK(m(0, 0, 0) == 0.0);
  CHECK(m(1, 1, 1) == 1.0);
  CHECK(m(0, 1, 0) == 0.5);
  m(0, 1, 1) = std::nan("");
  CHECK(normalize_map(m).error().code == ErrorCode::invalid_argument);
}
