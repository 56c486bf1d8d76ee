// The large-buffer cache behind VoxelGrid storage (voxel/buffer_pool.hpp).
#include <algorithm>
#include <catch2/catch.hpp>
#include <thread>
#include <vector>

#include "vireskill/voxel/buffer_pool.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

using namespace vireskill;

TEST_CASE("buffer pool: a freed 100^3 map's block is reused for the next one", "[voxel][pool]") {
  voxel_pool::trim();
  const double* first = nullptr;
  {
    auto g = VoxelGrid<double>::create(GridShape::cube(100), 1.5);
    REQUIRE(g.ok());
    first = g->data().data();
  }
  CHECK(voxel_pool::cached_bytes() == std::size_t{100 * 100 * 100} * sizeof(double));
  auto again = VoxelGrid<double>::create(GridShape::cube(100), 0.0);
  REQUIRE(again.ok());
  CHECK(again->data().data() == first);  // the same block, no new pages
  CHECK(voxel_pool::cached_bytes() == 0);
  // Reused storage is initialised like fresh storage.
  CHECK(std::all_of(again->data().begin(), again->data().end(), [](double v) { return v == 0.0; }));
  // Small grids bypass the cache.
  { auto small = VoxelGrid<double>::create(GridShape::cube(10), 0.0); }
  CHECK(voxel_pool::cached_bytes() == 0);
}

TEST_CASE("buffer pool: bounded, thread-safe, and trim frees everything", "[voxel][pool]") {
  voxel_pool::trim();
  {
    std::vector<VoxelGrid<double>> many;
    for (int i = 0; i < 40; ++i) many.push_back(std::move(VoxelGrid<double>::create(GridShape::cube(100))).value());
  }  // 320 MB released: only up to the capacity is kept
  CHECK(voxel_pool::cached_bytes() <= voxel_pool::kPoolCapacityBytes);
  CHECK(voxel_pool::cached_bytes() > 0);
  std::vector<std::thread> workers;
  for (int t = 0; t < 4; ++t)
    workers.emplace_back([] {
      for (int i = 0; i < 20; ++i) {
        auto g = VoxelGrid<float>::create(GridShape::cube(80), static_cast<float>(i));
        REQUIRE(g.ok());
        REQUIRE(g->data()[12345] == static_cast<float>(i));
      }
    });
  for (auto& w : workers) w.join();
  CHECK(voxel_pool::cached_bytes() <= voxel_pool::kPoolCapacityBytes);
  voxel_pool::trim();
  CHECK(voxel_pool::cached_bytes() == 0);
}
