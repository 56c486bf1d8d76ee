#pragma once
// The improved mode's planner (private to the voxel module): coarse to fine.
//
//  1. While the optimiser validates the avoidance map, every row with a
//     non-zero value is added to cells of f^3 voxels (f = sigma / 2.5, at
//     most 8): the mean avoidance of each cell and how many of its voxels are
//     hard obstacles.
//  2. The obstacle term is the Gaussian of those cell means with
//     sigma_c^2 = (sigma^2 - f^2 / 4) / f^2 (the cell average and the
//     trilinear read-back add about f^2 / 4 of variance), so the field costs
//     (n / f)^3 instead of n^3 and is read at any voxel by trilinear
//     interpolation. O is normalised by the coarse field's min and max.
//  3. A* over the cells (cells whose every voxel is a hard obstacle are
//     impassable) gives a coarse path; A* over the voxels then searches only
//     the cells within `corridor` cells of it. Hard obstacles are tested on
//     the voxels themselves, so a narrow gap the cells cannot show is still
//     found: when the corridor holds no path the search widens (3 cells,
//     then the whole grid), so no path is lost to the coarse step.
// Planar (object-centric) requests and grids without a coarse level (f = 1)
// search the voxels directly.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/voxel/voxel_grid.hpp"
#include "voxel/kernels.hpp"

namespace vireskill::voxel_detail {

struct ImprovedParams {
  double sigma = 10.0;           ///< obstacle Gaussian sigma, voxels
  double hard_threshold = 0.5;   ///< avoidance >= this is impassable
  double cost_weight = 4.0;      ///< step factor 1 + weight * O where O > free_level
  double free_level = 0.2;
  long max_expansions = 0;       ///< per voxel-level search; 0 = the grid size
};

/// What the search needs of the validated request.
struct ImprovedRequest {
  const double* affordance = nullptr;          ///< targets: voxels equal to 1
  const std::vector<VoxelIndex>* targets = nullptr;
  Box target_box;
  const double* avoidance = nullptr;           ///< may be null (no obstacles)
  VoxelIndex start = VoxelIndex::Zero();
  bool planar = false;                         ///< object-centric: dz = 0
};

enum class SearchOutcome { found, budget_spent, enclosed, stopped };

class ImprovedSearch {
 public:
  /// Starts a call on `shape`: picks the cell size and clears the cell sums.
  void begin(const GridShape& shape, const ImprovedParams& params);
  /// Adds avoidance row (i, j, 0..nz-1); rows that are all zero may be skipped.
  void add_obstacle_row(int i, int j, const double* row);
  /// The coarse obstacle field, after every non-zero row was added.
  void build_field(int threads);

  /// The obstacle Gaussian at a voxel before normalisation (trilinear).
  [[nodiscard]] double raw_obstacle(int i, int j, int k) const;
  /// O at a voxel: the raw field normalised by the coarse field's min / max.
  [[nodiscard]] double obstacle_cost(int i, int j, int k) const { return normalise(raw_obstacle(i, j, k)); }
  [[nodiscard]] double o_min() const { return o_min_; }
  [[nodiscard]] double o_den() const { return o_den_; }

  /// Finds the cheapest path within the corridor (widening on failure) from
  /// the start to a target voxel. `raw` gets the voxels, start first;
  /// `expansions` the nodes expanded at both levels.
  SearchOutcome search(const ImprovedRequest& req, std::vector<VoxelIndex>& raw, long& expansions,
                       const CallControl& control);

 private:
  struct Node {
    double g;
    float factor;  // step cost factor of entering this voxel, cached on first sight
    std::int32_t parent;
    std::uint32_t stamp;
  };
  struct Axis {  // per fine coordinate: its cell, its place in the cell, interpolation
    std::vector<int> cell, local, c0, c1;
    std::vector<double> t;
  };

  [[nodiscard]] double normalise(double g) const { return o_den_ == 0.0 ? g : (g - o_min_) / o_den_; }
  [[nodiscard]] double factor_of(double o) const { return o > params_.free_level ? 1.0 + params_.cost_weight * o : 1.0; }
  [[nodiscard]] std::size_t voxel_lin(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(shape_.ny) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(shape_.nz) +
           static_cast<std::size_t>(k);
  }
  /// The cell of linear index c, as (ci, cj, ck).
  [[nodiscard]] std::array<int, 3> cell_coords(std::size_t c) const {
    const auto nz = static_cast<std::size_t>(cs_.nz), ny = static_cast<std::size_t>(cs_.ny);
    return {static_cast<int>(c / (ny * nz)), static_cast<int>((c / nz) % ny), static_cast<int>(c % nz)};
  }
  /// Trilinear interpolation at voxel (i, j, k) between the centres of the
  /// cells around it; `at(ci, cj, ck)` gives a cell's value.
  template <class At>
  [[nodiscard]] double interpolate(int i, int j, int k, At&& at) const {
    const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j), uk = static_cast<std::size_t>(k);
    const int x0 = ax_[0].c0[ui], x1 = ax_[0].c1[ui], y0 = ax_[1].c0[uj], y1 = ax_[1].c1[uj];
    const int z0 = ax_[2].c0[uk], z1 = ax_[2].c1[uk];
    const double tx = ax_[0].t[ui], ty = ax_[1].t[uj], tz = ax_[2].t[uk];
    auto along_z = [&](int x, int y) { return at(x, y, z0) * (1.0 - tz) + at(x, y, z1) * tz; };
    const double lo = along_z(x0, y0) * (1.0 - ty) + along_z(x0, y1) * ty;
    const double hi = along_z(x1, y0) * (1.0 - ty) + along_z(x1, y1) * ty;
    return lo * (1.0 - tx) + hi * tx;
  }
  [[nodiscard]] std::size_t cell_lin(int ci, int cj, int ck) const {
    return (static_cast<std::size_t>(ci) * static_cast<std::size_t>(cs_.ny) + static_cast<std::size_t>(cj)) *
               static_cast<std::size_t>(cs_.nz) +
           static_cast<std::size_t>(ck);
  }
  [[nodiscard]] bool coarse_path(const ImprovedRequest& req, long& expansions, const CallControl& control,
                                 SearchOutcome& outcome);
  void mark_corridor(int radius);
  void mark_everything(const ImprovedRequest& req);
  void corridor_cost_to_go();
  SearchOutcome fine_search(const ImprovedRequest& req, std::vector<VoxelIndex>& raw, long& expansions,
                            const CallControl& control);
  std::uint32_t next_generation(std::vector<Node>& nodes, std::uint32_t& generation);

  GridShape shape_{};
  GridShape cs_{};  // coarse grid
  int f_ = 1;
  ImprovedParams params_{};
  Axis ax_[3];

  std::vector<double> cell_sum_;
  std::vector<std::uint32_t> cell_blocked_;
  std::vector<std::uint32_t> cell_count_;
  Box cell_box_;  // cells with a non-zero avoidance value
  std::vector<double> cell_mean_;
  std::vector<double> field_;  // coarse Gaussian, zero outside its box
  std::vector<double> kernel_;
  double kernel_sigma_ = -1.0;
  GaussianScratch gaussian_;
  double o_min_ = 0.0, o_den_ = 0.0;

  // Coarse A*.
  std::vector<Node> cnodes_;
  std::uint32_t cgeneration_ = 0;
  std::vector<std::uint8_t> cell_target_;
  std::vector<std::int32_t> coarse_path_;
  // Corridor: cell -> slot (-1 outside), slot -> cell.
  std::vector<std::int32_t> slot_of_cell_;
  std::vector<std::int32_t> cell_of_slot_;
  std::vector<double> cost_to_go_;  // per slot; empty = no guide
  // Fine A*: f^3 nodes per corridor cell.
  std::vector<Node> nodes_;
  std::uint32_t generation_ = 0;
  std::vector<std::pair<double, std::int32_t>> heap_;
};

}  // namespace vireskill::voxel_detail
