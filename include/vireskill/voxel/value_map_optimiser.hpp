#pragma once
// ValueMapOptimiser: affordance (target) + avoidance (obstacle) voxel maps ->
// a voxel path for the movable (end effector or pushed object).
//
// Cost field (both modes, VoxPoser's PathPlanner.optimize):
//   T = normalize(EDT to the target voxels)      target voxels: affordance == 1
//   O = normalize(gaussian(avoidance, sigma))    scipy semantics, see gaussian_filter.hpp
//   C = normalize(target_map_weight * T + obstacle_map_weight * O)
//   normalize(m) = (m - min) / (max - min), or m unchanged when max == min.
//
// Modes:
//  * voxposer (default): the original greedy walk, stop rule, Savitzky-Golay
//    smoothing, curvature cut, thinning, nearest-target append and the
//    object-centric variant, reproducing the original bit for bit on the
//    golden cases (tests/data/voxposer_planner_cases.json).
//  * improved: built for speed and path quality, not bit-identity. A step
//    (26-connected, or 8-connected in the xy plane when object-centric)
//    costs |step| * (1 + w * O) where O > improved_free_obstacle_cost (else
//    |step|); avoidance voxels >= hard_obstacle_threshold are impassable.
//    O is the Gaussian computed on cells of sigma / 2.5 voxels and read back
//    trilinearly; an A* over the cells picks a corridor, and an A* over the
//    corridor's voxels finds the path (widening to the whole grid when the
//    corridor holds none, so no_path means none exists). Paths are within a
//    few percent of the cheapest for this cost (docs/voxel.md). It stops on
//    the first target voxel reached, then smooths (never into blocked
//    voxels) and spaces the points. T, O and C are built when first asked for.
//
// Threading: one optimiser per thread. `threads` only parallelises the
// filters inside one call (OpenMP); results are identical for any count.
// Memory: the optimiser owns a workspace that is allocated on the first call
// for a grid shape and reused afterwards (the walk itself never allocates).

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill {

enum class OptimiserMode { voxposer, improved };

/// Defaults are VoxPoser's (rlbench_config.yaml planner section).
struct OptimiserConfig {
  OptimiserMode mode = OptimiserMode::voxposer;
  double target_map_weight = 2.0;
  double obstacle_map_weight = 1.0;
  double obstacle_map_gaussian_sigma = 10.0;  ///< voxels (not scaled with the map size, as in VoxPoser)
  int max_steps = 300;                        ///< greedy walk steps (voxposer mode)
  double stop_threshold = 0.001;              ///< stop when no neighbour costs < current + this
  int savgol_window_size = 20;
  int savgol_polyorder = 3;
  double max_curvature = 3.0;                 ///< cut the smoothed path at the first sharper point (index >= 5)
  double target_spacing = 1.0;                ///< thinning spacing, scaled by map_size / 100 and truncated
  int pushing_skip_per_k = 5;                 ///< object-centric paths keep every k-th point
  int threads = 1;                            ///< filter threads: 1 = caller only, 0 = all cores

  // improved mode only
  double hard_obstacle_threshold = 0.5;       ///< avoidance >= this is impassable (start voxel exempt)
  double improved_cost_weight = 4.0;          ///< step cost factor 1 + weight * O where O > improved_free_obstacle_cost
  double improved_free_obstacle_cost = 0.2;   ///< O at or below this costs nothing extra (free space)
  double improved_waypoint_spacing = 2.0;     ///< voxels between kept points after smoothing
  long max_expansions = 0;                    ///< voxel expansions per search (0 = no limit besides the grid)
};

/// A borrowed, read-only voxel map: `shape` and shape.size() doubles in the
/// grid's C order (x slowest, z fastest). Made from a VoxelGrid pointer (null:
/// no map) or from memory the caller owns, so C buffers and numpy arrays
/// reach the optimiser without a copy.
struct ConstVoxelMap {
  GridShape shape{};
  const double* data = nullptr;
  bool present = false;  ///< false: no map at all (distinct from an empty one)

  constexpr ConstVoxelMap() noexcept = default;
  constexpr ConstVoxelMap(std::nullptr_t) noexcept {}
  // NOLINTNEXTLINE(google-explicit-constructor): `request.affordance = &grid` is the common use.
  ConstVoxelMap(const VoxelGrid<double>* grid) noexcept
      : shape(grid ? grid->shape() : GridShape{}), data(grid ? grid->data().data() : nullptr), present(grid != nullptr) {}
  constexpr ConstVoxelMap(GridShape s, const double* d) noexcept : shape(s), data(d), present(true) {}
  [[nodiscard]] constexpr explicit operator bool() const noexcept { return present; }
};

/// One planning query. The maps are borrowed for the call only.
struct PlanRequest {
  VoxelIndex start = VoxelIndex::Zero();  ///< voxel of the movable; must lie inside the grid
  ConstVoxelMap affordance;               ///< required; voxels equal to 1 are targets
  ConstVoxelMap avoidance;                ///< optional (none = no obstacles); same shape as affordance
  bool object_centric = false;            ///< pushing an object: planar moves (dz = 0)
};

struct VoxelPath {
  std::vector<VoxelIndex> raw_path;     ///< walk / search output, start included
  std::vector<Eigen::Vector3d> path;    ///< post-processed, fractional voxel coordinates, clipped to the grid
  bool reached_target = false;          ///< the raw path ends on a target voxel
  double target_gap = 0.0;              ///< voxels from the raw path's end to the nearest target voxel (0 when reached)
  bool stopped = false;                 ///< voxposer: the stop rule fired before max_steps
  long expansions = 0;                  ///< improved: cells and voxels expanded by the searches
};

/// The config's JSON form: an object with any of "mode" ("voxposer" |
/// "improved") and the numeric settings by their field names (docs/voxel.md);
/// what is left out keeps its default. parse_error naming the path for bad
/// JSON, an unknown key (the known ones listed) or a value of the wrong kind.
/// Ranges are checked by ValueMapOptimiser::create.
VIRESKILL_EXPORT Result<OptimiserConfig> optimiser_config_from_json(std::string_view text);
/// Every setting, compact; optimiser_config_from_json reads it back equal.
VIRESKILL_EXPORT std::string to_json(const OptimiserConfig& config);

class VIRESKILL_EXPORT ValueMapOptimiser {
 public:
  /// invalid_argument for out-of-range configuration values.
  [[nodiscard]] static Result<ValueMapOptimiser> create(const OptimiserConfig& config = {});

  ValueMapOptimiser(ValueMapOptimiser&&) noexcept;
  ValueMapOptimiser& operator=(ValueMapOptimiser&&) noexcept;
  ValueMapOptimiser(const ValueMapOptimiser&) = delete;
  ValueMapOptimiser& operator=(const ValueMapOptimiser&) = delete;
  ~ValueMapOptimiser();

  [[nodiscard]] const OptimiserConfig& config() const noexcept { return config_; }

  /// Plans one path. Errors: invalid_argument (null/empty/mismatched maps,
  /// NaN or Inf values, no target voxel), out_of_range (start outside the
  /// grid), no_path (improved mode: every target blocked or budget spent),
  /// cancelled / deadline_exceeded (from `control`).
  [[nodiscard]] Result<VoxelPath> optimise(const PlanRequest& request, const CallControl& control = {});

  /// The fields of the last successful optimise() at voxel `v` (before the
  /// walk's +1 marks): C, T and O. out_of_range outside the grid,
  /// invalid_argument before the first call. After an improved-mode call the
  /// first of these calls builds the fields (O is that mode's own; see above).
  [[nodiscard]] Result<double> cost_at(const VoxelIndex& v) const;
  [[nodiscard]] Result<double> target_cost_at(const VoxelIndex& v) const;
  [[nodiscard]] Result<double> obstacle_cost_at(const VoxelIndex& v) const;
  /// Copies the whole cost field C of the last call into `out` (for display).
  [[nodiscard]] Result<void> copy_cost_map(VoxelGrid<double>& out) const;

  struct Workspace;  // private buffers (defined in src/voxel)

 private:
  explicit ValueMapOptimiser(const OptimiserConfig& config);
  OptimiserConfig config_;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace vireskill
