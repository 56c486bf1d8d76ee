#include <catch2/catch.hpp>

#include <algorithm>

#include "vireskill/voxel/voxel.hpp"  // the module umbrella must compile on its own

using namespace vireskill;

namespace {
WorkspaceMapping mapping(int n) { return *WorkspaceMapping::create(Aabb{{0, 0, 0}, {0.99, 0.99, 0.99}}, GridShape::cube(n)); }
}  // namespace

TEST_CASE("path_to_trajectory samples the maps at rounded voxels", "[voxel][waypoints]") {
  const auto m = mapping(100);  // 1 cm per voxel index step: world = voxel * 0.01
  const GridShape s = m.shape();
  auto rot = *empty_rotation_map(s, {1, 0, 0, 0});
  rot(10, 10, 11) = {0.0, 1.0, 0.0, 0.0};
  auto vel = *empty_scalar_map(ValueMapKind::velocity, s);
  vel(10, 10, 11) = 0.3;
  vel(20, 20, 20) = 0.0;  // clamped to min_speed_scale
  auto grip = *empty_scalar_map(ValueMapKind::gripper, s, 1.0);
  grip(10, 10, 11) = 0.0;
  const std::vector<Eigen::Vector3d> path = {{10.2, 9.8, 10.5}, {20, 20, 20}};  // 10.5 rounds half to even: 10
  auto t = path_to_trajectory(path, m, {.rotation = &rot, .velocity = &vel, .gripper = &grip},
                              {.snap_final_gripper = false});
  REQUIRE(t.ok());
  REQUIRE(t->size() == 4);  // two points + the last repeated twice
  CHECK(t->waypoints[0].pose.position.x() == Approx(0.102));
  CHECK(t->waypoints[0].pose.position.z() == Approx(0.105));
  CHECK(t->waypoints[0].speed_scale == 1.0);  // voxel (10, 10, 10), not (10, 10, 11)
  auto t2 = path_to_trajectory({{10, 10, 11}}, m, {.rotation = &rot, .velocity = &vel, .gripper = &grip},
                               {.repeat_last = 0, .snap_final_gripper = false});
  REQUIRE(t2.ok());
  REQUIRE(t2->size() == 1);
  CHECK(t2->waypoints[0].speed_scale == Approx(0.3));
  CHECK(t2->waypoints[0].gripper == 0.0);
  CHECK(t2->waypoints[0].pose.orientation.x() == Approx(1.0));
  CHECK(t->waypoints[1].speed_scale == Approx(0.05));
  CHECK(t->waypoints[3].pose.position == t->waypoints[1].pose.position);
}

TEST_CASE("the last waypoint takes a nearby rare gripper value", "[voxel][waypoints]") {
  const auto m = mapping(50);
  auto grip = *empty_scalar_map(ValueMapKind::gripper, m.shape(), 1.0);
  grip(30, 30, 30) = 0.0;  // "close the gripper at the object"
  auto near = path_to_trajectory({{0, 0, 0}, {28, 30, 31}}, m, {.gripper = &grip});
  REQUIRE(near.ok());
  CHECK(near->waypoints.back().gripper == 0.0);
  CHECK(near->waypoints.front().gripper == 1.0);
  auto far = path_to_trajectory({{0, 0, 0}, {20, 30, 30}}, m, {.gripper = &grip});
  REQUIRE(far.ok());
  CHECK(far->waypoints.back().gripper == 1.0);
}

TEST_CASE("path_to_trajectory rejects bad input", "[voxel][waypoints]") {
  const auto m = mapping(20);
  CHECK(path_to_trajectory({}, m, {}).error().code == ErrorCode::invalid_argument);
  CHECK(path_to_trajectory({{std::nan(""), 0, 0}}, m, {}).error().code == ErrorCode::invalid_argument);
  auto wrong = *empty_scalar_map(ValueMapKind::velocity, GridShape::cube(10));
  CHECK(path_to_trajectory({{1, 1, 1}}, m, {.velocity = &wrong}).error().code == ErrorCode::invalid_argument);
  auto rot = *empty_rotation_map(m.shape(), {1, 0, 0, 0});
  rot(1, 1, 1) = {0, 0, 0, 0};
  CHECK(path_to_trajectory({{1, 1, 1}}, m, {.rotation = &rot}).error().code == ErrorCode::invalid_argument);
  CHECK(path_to_trajectory({{1, 1, 1}}, m, {}, {.repeat_last = -1}).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("preprocess_avoidance adds scene voxels away from target and movable", "[voxel][waypoints]") {
  const GridShape s = GridShape::cube(100);
  auto avoid = *empty_scalar_map(ValueMapKind::avoidance, s);
  avoid(1, 1, 1) = 0.7;
  auto aff = *empty_scalar_map(ValueMapKind::affordance, s);
  aff(50, 50, 50) = 1.0;
  auto scene = *OccupancyMap::create(s, 0);
  scene(50, 50, 64) = 1;  // distance 14 < 15: ignored
  scene(50, 50, 65) = 1;  // distance 15: kept
  scene(10, 10, 10) = 1;  // inside the end-effector box [0, 20) around (10, 10, 10)... ignored
  scene(10, 10, 20) = 1;  // at the box's exclusive upper edge: kept
  scene(1, 1, 1) = 1;     // 0.7 + 1 clipped to 1 (also inside the EE box -> stays 0.7)
  REQUIRE(preprocess_avoidance(avoid, aff, scene, {.position = {10, 10, 10}}).ok());
  CHECK(avoid(50, 50, 64) == 0.0);
  CHECK(avoid(50, 50, 65) == 1.0);
  CHECK(avoid(10, 10, 10) == 0.0);
  CHECK(avoid(10, 10, 20) == 1.0);
  CHECK(avoid(1, 1, 1) == 0.7);

  // A movable object: voxels near its occupancy are ignored instead of a box.
  auto avoid2 = *empty_scalar_map(ValueMapKind::avoidance, s);
  auto occ = *OccupancyMap::create(s, 0);
  occ(80, 80, 80) = 1;
  auto scene2 = *OccupancyMap::create(s, 0);
  scene2(80, 80, 90) = 1;
  scene2(80, 80, 96) = 1;
  scene2(10, 10, 10) = 1;
  REQUIRE(preprocess_avoidance(avoid2, aff, scene2, {.position = {80, 80, 80}, .occupancy = &occ}).ok());
  CHECK(avoid2(80, 80, 90) == 0.0);
  CHECK(avoid2(80, 80, 96) == 1.0);
  CHECK(avoid2(10, 10, 10) == 1.0);

  auto small = *OccupancyMap::create(GridShape::cube(10), 0);
  CHECK(preprocess_avoidance(avoid, aff, small, {}).error().code == ErrorCode::invalid_argument);
}

namespace {
// VoxPoser's pre-processing written the plain way: full-grid distance
// transforms of the targets and the movable (the library crops them).
ScalarMap reference_preprocess(const ScalarMap& avoidance, const ScalarMap& affordance, const OccupancyMap& scene,
                               const MovableVoxels& movable, const AvoidanceOptions& o) {
  const GridShape s = avoidance.shape();
  const int ms = std::max({s.nx, s.ny, s.nz});
  auto keep = *OccupancyMap::create(s, 0);
  for (std::size_t q = 0; q < scene.size(); ++q) keep.data()[q] = scene.data()[q] != 0;
  auto clear = [&](const OccupancyMap& f, double fraction) {
    bool any = false;
    for (auto v : f.data()) any = any || v != 0;
    if (!any) return;
    VoxelGrid<std::int32_t> d2;
    REQUIRE(squared_distance_transform(f, d2).ok());
    const long limit = static_cast<long>(fraction * ms);
    for (std::size_t q = 0; q < d2.size(); ++q)
      if (static_cast<double>(d2.data()[q]) < static_cast<double>(limit * limit)) keep.data()[q] = 0;
  };
  auto targets = *OccupancyMap::create(s, 0);
  for (std::size_t q = 0; q < affordance.size(); ++q) targets.data()[q] = affordance.data()[q] == 1.0;
  clear(targets, o.target_clearance);
  if (movable.occupancy) {
    clear(*movable.occupancy, o.movable_clearance);
  } else {
    const int h = static_cast<int>(o.end_effector_box * ms);
    if (h > 0) keep.fill_box(movable.position - VoxelIndex::Constant(h), movable.position + VoxelIndex::Constant(h - 1), 0);
  }
  ScalarMap out = avoidance;
  for (std::size_t q = 0; q < out.size(); ++q)
    out.data()[q] = std::clamp(out.data()[q] + (keep.data()[q] ? 1.0 : 0.0), 0.0, 1.0);
  return out;
}
}  // namespace

TEST_CASE("preprocess_avoidance equals the full-grid computation on random scenes", "[voxel][waypoints]") {
  std::uint64_t state = 12345;
  auto next = [&](int n) {  // xorshift: reproducible, no <random> distribution differences
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<int>(state % static_cast<std::uint64_t>(n));
  };
  for (int trial = 0; trial < 24; ++trial) {
    const GridShape s{20 + next(30), 20 + next(30), 20 + next(30)};
    INFO("trial " << trial << " shape " << s.to_string());
    auto avoid = *empty_scalar_map(ValueMapKind::avoidance, s);
    auto aff = *empty_scalar_map(ValueMapKind::affordance, s);
    auto scene = *OccupancyMap::create(s, 0);
    auto occ = *OccupancyMap::create(s, 0);
    auto voxel = [&] { return VoxelIndex(next(s.nx), next(s.ny), next(s.nz)); };
    for (int n = 0; n < 400; ++n) scene[voxel()] = 1;
    for (int n = 0; n < 40; ++n) avoid[voxel()] = 0.25 * next(5);
    const int targets = trial % 4 == 0 ? 0 : 1 + next(6);  // no target at all sometimes
    for (int n = 0; n < targets; ++n) aff[voxel()] = 1.0;
    aff[voxel()] = 0.5;  // not a target
    for (int n = 0; n < 1 + next(5); ++n) occ[voxel()] = 1;
    AvoidanceOptions o;
    o.target_clearance = 0.05 * next(6);
    o.movable_clearance = 0.05 * next(6);
    o.end_effector_box = 0.05 * next(4);
    MovableVoxels movable{voxel(), trial % 2 ? &occ : nullptr};
    const ScalarMap expected = reference_preprocess(avoid, aff, scene, movable, o);
    REQUIRE(preprocess_avoidance(avoid, aff, scene, movable, o).ok());
    std::size_t differing = 0;
    for (std::size_t q = 0; q < avoid.size(); ++q) differing += avoid.data()[q] != expected.data()[q];
    CHECK(differing == 0);
  }
}
