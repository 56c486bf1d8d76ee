// The scans and row loops here are written to vectorise; GCC's -O2 cost
// model skips loops with unknown trip counts, so ask for it explicitly. This
// never reorders floating-point reductions (no -ffast-math), so results are unchanged.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-vectorize")
#pragma GCC optimize("vect-cost-model=dynamic")
#endif
#include "vireskill/voxel/value_map_optimiser.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "vireskill/core/log.hpp"
#include "vireskill/voxel/buffer_pool.hpp"
#include "vireskill/voxel/gaussian_filter.hpp"
#include "vireskill/voxel/path_smoothing.hpp"
#include "voxel/improved_search.hpp"
#include "voxel/kernels.hpp"

namespace vireskill {

using voxel_detail::Box;

struct ValueMapOptimiser::Workspace {
  GridShape shape{};
  bool has_fields = false;

  // Inputs as seen by the last call.
  voxel_pool::PooledVector<std::uint8_t> feature;  // affordance == 1
  Box feature_box;
  std::vector<VoxelIndex> targets;    // target voxels in C order (numpy.argwhere order)
  const double* affordance = nullptr;  // the request's map (borrowed for the call)

  // Target field: exact squared distances.
  voxel_pool::PooledVector<std::int32_t> d2;
  voxel_detail::EdtScratch edt;
  // Obstacle field: the Gaussian, exactly zero outside gauss_box.
  voxel_pool::PooledVector<double> gauss;
  Box gauss_box;
  voxel_detail::GaussianScratch gaussian;
  std::vector<double> kernel;
  double kernel_sigma = -1.0;

  // normalize() constants of T, O and C (denominator 0 = identity, as VoxPoser).
  double t_den = 0.0;
  double o_min = 0.0, o_den = 0.0;
  double c_min = 0.0, c_den = 0.0;
  double t_weight = 2.0, o_weight = 1.0;

  // C is evaluated lazily from d2 and the Gaussian (the walk reads a few
  // thousand voxels); its min / max come from a per-distance scan (see build_fields).
  std::vector<double> g_max_by_d2, g_min_by_d2;
  // The walk's +1 marks: a small open-addressing table (voxel -> marked cost).
  std::vector<std::size_t> mark_key;
  std::vector<double> mark_value;
  std::vector<std::uint32_t> mark_stamp;
  std::uint32_t mark_generation = 0;
  std::size_t mark_mask = 0;

  // Improved mode: the coarse-to-fine search. Its T, O and C are built only
  // when asked for (cost_at, copy_cost_map), from the target list and the
  // coarse obstacle field the search keeps.
  voxel_detail::ImprovedSearch improved;
  bool fields_pending = false;

  [[nodiscard]] std::size_t lin(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(shape.ny) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(shape.nz) +
           static_cast<std::size_t>(k);
  }
  [[nodiscard]] double t_at(std::size_t q) const {
    const double dt = std::sqrt(static_cast<double>(d2[q]));
    return t_den == 0.0 ? dt : (dt - 0.0) / t_den;
  }
  [[nodiscard]] double g_at(int i, int j, int k) const {
    return gauss_box.contains(i, j, k) ? gauss[lin(i, j, k)] : 0.0;
  }
  [[nodiscard]] double o_from_g(double gv) const { return o_den == 0.0 ? gv : (gv - o_min) / o_den; }
  [[nodiscard]] double c_raw(double t, double o) const { return t * t_weight + o * o_weight; }
  [[nodiscard]] double c_from_raw(double c) const { return c_den == 0.0 ? c : (c - c_min) / c_den; }
  [[nodiscard]] double cost_of(double t, double gv) const { return c_from_raw(c_raw(t, o_from_g(gv))); }
  [[nodiscard]] double cost_at(int i, int j, int k) const { return cost_of(t_at(lin(i, j, k)), g_at(i, j, k)); }

  void reset_marks(std::size_t max_marks) {
    std::size_t cap = 64;
    while (cap < 4 * max_marks) cap <<= 1;
    if (mark_key.size() != cap) {
      mark_key.assign(cap, 0);
      mark_value.assign(cap, 0.0);
      mark_stamp.assign(cap, 0);
      mark_generation = 0;
    }
    mark_mask = cap - 1;
    if (++mark_generation == 0) {
      std::fill(mark_stamp.begin(), mark_stamp.end(), 0);
      mark_generation = 1;
    }
  }
  // Slot of voxel q in the mark table (found or the empty slot where it belongs).
  [[nodiscard]] std::size_t mark_slot(std::size_t q) const {
    std::size_t h = (q * 0x9E3779B97F4A7C15ull) >> 20 & mark_mask;
    while (mark_stamp[h] == mark_generation && mark_key[h] != q) h = (h + 1) & mark_mask;
    return h;
  }
  /// C' of the walk: the marked value if the voxel was left before, else C.
  [[nodiscard]] double walk_cost(int i, int j, int k) const {
    const std::size_t q = lin(i, j, k);
    const std::size_t h = mark_slot(q);
    if (mark_stamp[h] == mark_generation) return mark_value[h];
    return cost_at(i, j, k);
  }
  void mark(int i, int j, int k) {
    const std::size_t q = lin(i, j, k);
    const std::size_t h = mark_slot(q);
    if (mark_stamp[h] != mark_generation) {
      mark_stamp[h] = mark_generation;
      mark_key[h] = q;
      mark_value[h] = cost_at(i, j, k);
    }
    mark_value[h] += 1.0;
  }
};

namespace {

Error stop_error(const CallControl& control) {
  if (control.stop_requested()) return make_error(ErrorCode::cancelled, "value map optimisation cancelled");
  return make_error(ErrorCode::deadline_exceeded, "value map optimisation passed its deadline");
}

Result<void> validate_config(const OptimiserConfig& c) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::invalid_argument, "optimiser config: " + m); };
  if (!std::isfinite(c.target_map_weight) || !std::isfinite(c.obstacle_map_weight))
    return bad("map weights must be finite");
  if (!std::isfinite(c.obstacle_map_gaussian_sigma) || c.obstacle_map_gaussian_sigma <= 0.0)
    return bad("obstacle_map_gaussian_sigma must be > 0");
  if (c.max_steps < 1 || c.max_steps > 1000000) return bad("max_steps must be in [1, 1e6]");
  if (!std::isfinite(c.stop_threshold)) return bad("stop_threshold must be finite");
  if (c.savgol_window_size < 1) return bad("savgol_window_size must be >= 1");
  if (c.savgol_polyorder < 0) return bad("savgol_polyorder must be >= 0");
  if (!(c.max_curvature >= 0.0)) return bad("max_curvature must be >= 0");
  if (!std::isfinite(c.target_spacing) || c.target_spacing < 0.0) return bad("target_spacing must be >= 0");
  if (c.pushing_skip_per_k < 1) return bad("pushing_skip_per_k must be >= 1");
  if (c.threads < 0 || c.threads > 1024) return bad("threads must be in [0, 1024]");
  if (!std::isfinite(c.hard_obstacle_threshold)) return bad("hard_obstacle_threshold must be finite");
  if (!std::isfinite(c.improved_cost_weight) || c.improved_cost_weight < 0.0)
    return bad("improved_cost_weight must be >= 0");
  if (!std::isfinite(c.improved_waypoint_spacing) || c.improved_waypoint_spacing < 0.0)
    return bad("improved_waypoint_spacing must be >= 0");
  if (!std::isfinite(c.improved_free_obstacle_cost)) return bad("improved_free_obstacle_cost must be finite");
  if (c.max_expansions < 0) return bad("max_expansions must be >= 0");
  return ok();
}

std::string voxel_str(const VoxelIndex& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}

// Sorted, de-duplicated clipped coordinates c + [-h, h] along one axis (one
// value when the axis is fixed): numpy.unique over clipped offsets, per axis.
struct AxisCandidates {
  std::array<int, 64> v{};
  int n = 0;
};

inline void axis_candidates(int c, int size, int h, bool fixed, AxisCandidates& out) {
  out.n = 0;
  if (fixed) {
    out.v[0] = c;
    out.n = 1;
    return;
  }
  int prev = std::numeric_limits<int>::min();
  for (int o = -h; o <= h; ++o) {
    const int x = std::clamp(c + o, 0, size - 1);
    if (x != prev) out.v[static_cast<std::size_t>(out.n++)] = x;
    prev = x;
  }
}

// True when a non-zero offset clips back onto the current voxel, so numpy's
// neighbour set contains the current voxel itself.
inline bool current_in_neighbourhood(const VoxelIndex& c, const GridShape& s, bool planar) {
  const bool bx = c.x() == 0 || c.x() == s.nx - 1;
  const bool by = c.y() == 0 || c.y() == s.ny - 1;
  const bool bz = !planar && (c.z() == 0 || c.z() == s.nz - 1);
  return bx || by || bz;
}

}  // namespace

ValueMapOptimiser::ValueMapOptimiser(const OptimiserConfig& config)
    : config_(config), ws_(std::make_unique<Workspace>()) {}
ValueMapOptimiser::ValueMapOptimiser(ValueMapOptimiser&&) noexcept = default;
ValueMapOptimiser& ValueMapOptimiser::operator=(ValueMapOptimiser&&) noexcept = default;
ValueMapOptimiser::~ValueMapOptimiser() = default;

Result<ValueMapOptimiser> ValueMapOptimiser::create(const OptimiserConfig& config) {
  if (auto r = validate_config(config); !r) return std::move(r).error();
  return ValueMapOptimiser(config);
}

namespace {

// Scans the affordance map once per row: finiteness (v - v == 0 only for
// finite v), the target mask (unless `mask` is false: the improved mode
// tests the map itself), and the target list / box for rows with targets.
Result<void> scan_targets(ValueMapOptimiser::Workspace& ws, const ConstVoxelMap& aff, bool mask = true) {
  const GridShape s = aff.shape;
  if (mask) ws.feature.resize(s.size());
  ws.targets.clear();
  ws.feature_box = Box{};
  const double* a = aff.data;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const std::size_t row = ws.lin(i, j, 0);
      const double* r = a + row;
      const auto [bad, any] = mask ? voxel_detail::scan_affordance_row(r, ws.feature.data() + row, s.nz)
                                   : voxel_detail::scan_target_row(r, s.nz);
      if (bad) {
        for (int k = 0; k < s.nz; ++k)
          if (!std::isfinite(r[k]))
            return make_error(ErrorCode::invalid_argument,
                              "affordance map has a non-finite value at voxel " + voxel_str({i, j, k}));
      }
      if (any)
        for (int k = 0; k < s.nz; ++k)
          if (r[k] == 1.0) {
            ws.targets.emplace_back(i, j, k);
            ws.feature_box.include(i, j, k);
          }
    }
  if (ws.targets.empty())
    return make_error(ErrorCode::invalid_argument, "affordance map has no target voxel (no voxel equal to 1)");
  return ok();
}

// Scans the avoidance map: validity and the box of non-zero voxels.
// The improved mode's search also takes every non-zero row (`cells`).
Result<Box> scan_obstacles(const ValueMapOptimiser::Workspace& ws, const double* obstacle, const GridShape& s,
                           voxel_detail::ImprovedSearch* cells = nullptr) {
  Box box;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const double* r = obstacle + ws.lin(i, j, 0);
      const auto [bad, any] = voxel_detail::scan_obstacle_row(r, s.nz);
      if (bad) {
        for (int k = 0; k < s.nz; ++k)
          if (!std::isfinite(r[k]))
            return make_error(ErrorCode::invalid_argument,
                              "avoidance map has a non-finite value at voxel " + voxel_str({i, j, k}));
      }
      if (!any) continue;
      if (cells) cells->add_obstacle_row(i, j, r);
      int lo = 0, hi = s.nz - 1;
      while (r[lo] == 0.0) ++lo;
      while (r[hi] == 0.0) --hi;
      box.include(i, j, lo);
      box.include(i, j, hi);
    }
  return box;
}

// O: the Gaussian of the avoidance map, computed only over the obstacles' box
// grown by the kernel (zero elsewhere).
Result<void> obstacle_field(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, const double* obstacle,
                            const Box& obstacle_box, int threads) {
  if (ws.kernel_sigma != cfg.obstacle_map_gaussian_sigma) {
    auto k = gaussian_kernel(cfg.obstacle_map_gaussian_sigma, 4.0);
    if (!k) return std::move(k).error();
    ws.kernel = std::move(k).value();
    ws.kernel_sigma = cfg.obstacle_map_gaussian_sigma;
  }
  ws.gauss.resize(ws.shape.size());
  ws.gauss_box = obstacle ? voxel_detail::gaussian_boxed(obstacle, obstacle_box, ws.gauss.data(), ws.shape, ws.kernel,
                                                         threads, ws.gaussian)
                          : Box{};
  return ok();
}

// min / max of C without evaluating it everywhere: wt * T + wo * O is
// monotone in (d2, g) for non-negative weights, and every rounding step is
// monotone. Outside the Gaussian's box g == 0, so only the smallest and
// largest d2 there matter; inside it, per d2 value only the smallest and
// largest g can be extreme. One scan collects both (and max d2 for T).
// `own_o`: O's normalisation is already set (the improved mode's coarse field).
void cost_normalisation(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, bool own_o = false) {
  const GridShape s = ws.shape;
  ws.t_weight = cfg.target_map_weight;
  ws.o_weight = cfg.obstacle_map_weight;
  const std::size_t bound = static_cast<std::size_t>(s.nx - 1) * (s.nx - 1) +
                            static_cast<std::size_t>(s.ny - 1) * (s.ny - 1) +
                            static_cast<std::size_t>(s.nz - 1) * (s.nz - 1) + 1;
  if (ws.g_max_by_d2.size() != bound) {  // kept at +-inf between calls; only touched entries are reset
    ws.g_max_by_d2.assign(bound, -std::numeric_limits<double>::infinity());
    ws.g_min_by_d2.assign(bound, std::numeric_limits<double>::infinity());
  }
  double* gmax_d = ws.g_max_by_d2.data();
  double* gmin_d = ws.g_min_by_d2.data();
  const Box& gb = ws.gauss_box;
  std::int32_t out_lo = std::numeric_limits<std::int32_t>::max(), out_hi = -1;  // d2 range outside the box
  std::int32_t in_lo = std::numeric_limits<std::int32_t>::max(), in_hi = -1;
  double g_lo = std::numeric_limits<double>::infinity(), g_hi = -std::numeric_limits<double>::infinity();
  auto reduce = [&](const std::int32_t* d, int from, int to) {  // [from, to)
    std::int32_t lo = out_lo, hi = out_hi;
    for (int k = from; k < to; ++k) {
      lo = std::min(lo, d[k]);
      hi = std::max(hi, d[k]);
    }
    out_lo = lo;
    out_hi = hi;
  };
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const std::int32_t* drow = ws.d2.data() + ws.lin(i, j, 0);
      const bool row_in = !gb.empty() && i >= gb.lo[0] && i <= gb.hi[0] && j >= gb.lo[1] && j <= gb.hi[1];
      if (!row_in) {
        reduce(drow, 0, s.nz);
        continue;
      }
      reduce(drow, 0, gb.lo[2]);
      reduce(drow, gb.hi[2] + 1, s.nz);
      const double* grow = ws.gauss.data() + ws.lin(i, j, 0);
      for (int k = gb.lo[2]; k <= gb.hi[2]; ++k) {
        g_lo = std::min(g_lo, grow[k]);
        g_hi = std::max(g_hi, grow[k]);
        const std::int32_t dv = drow[k];
        const auto d = static_cast<std::size_t>(dv);
        in_lo = std::min(in_lo, dv);
        in_hi = std::max(in_hi, dv);
        gmax_d[d] = std::max(gmax_d[d], grow[k]);
        gmin_d[d] = std::min(gmin_d[d], grow[k]);
      }
    }
  // O's normalisation: the Gaussian is exactly 0 outside its box.
  if (out_hi >= 0) {
    g_lo = std::min(g_lo, 0.0);
    g_hi = std::max(g_hi, 0.0);
  }
  if (!own_o) {
    ws.o_min = g_lo;
    ws.o_den = g_hi - g_lo;
  }
  const std::int32_t d2max = std::max(out_hi, in_hi);
  ws.t_den = std::sqrt(static_cast<double>(d2max)) - 0.0;
  auto t_of = [&](std::int32_t d) {
    const double dt = std::sqrt(static_cast<double>(d));
    return ws.t_den == 0.0 ? dt : (dt - 0.0) / ws.t_den;
  };
  double cmin = std::numeric_limits<double>::infinity(), cmax = -std::numeric_limits<double>::infinity();
  if (out_hi >= 0) {
    const double o0 = ws.o_from_g(0.0);
    for (std::int32_t d : {out_lo, out_hi}) {
      const double c = ws.c_raw(t_of(d), o0);
      cmin = std::min(cmin, c);
      cmax = std::max(cmax, c);
    }
  }
  for (std::int32_t d = in_lo; d <= in_hi; ++d) {
    const auto u = static_cast<std::size_t>(d);
    if (gmax_d[u] == -std::numeric_limits<double>::infinity()) continue;  // no voxel at this distance
    const double t = t_of(d);
    const double lo = ws.c_raw(t, ws.o_from_g(gmin_d[u]));
    const double hi = ws.c_raw(t, ws.o_from_g(gmax_d[u]));
    cmin = std::min({cmin, lo, hi});
    cmax = std::max({cmax, lo, hi});
    gmax_d[u] = -std::numeric_limits<double>::infinity();
    gmin_d[u] = std::numeric_limits<double>::infinity();
  }
  const bool monotone = ws.t_weight >= 0.0 && ws.o_weight >= 0.0;
  if (!monotone) {  // negative weights: no shortcut, evaluate every voxel
    cmin = std::numeric_limits<double>::infinity();
    cmax = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < s.nx; ++i)
      for (int j = 0; j < s.ny; ++j)
        for (int k = 0; k < s.nz; ++k) {
          const double c = ws.c_raw(ws.t_at(ws.lin(i, j, k)), ws.o_from_g(ws.g_at(i, j, k)));
          cmin = std::min(cmin, c);
          cmax = std::max(cmax, c);
        }
  }
  ws.c_min = cmin;
  ws.c_den = cmax - cmin;
}

// Builds T, O and C for the request into the workspace (VoxPoser's order of
// operations, double precision): scan the maps, T = EDT to the targets,
// O = Gaussian of the obstacles, then C's normalisation.
Result<void> build_fields(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, const PlanRequest& req,
                          const CallControl& control) {
  const ConstVoxelMap& aff = req.affordance;
  const GridShape s = aff.shape;
  ws.has_fields = false;
  ws.fields_pending = false;
  ws.shape = s;
  ws.affordance = aff.data;
  const int threads = voxel_detail::resolve_threads(cfg.threads);
  if (auto r = scan_targets(ws, aff); !r) return r;
  const double* obstacle = req.avoidance ? req.avoidance.data : nullptr;
  Box obstacle_box;
  if (obstacle) {
    auto b = scan_obstacles(ws, obstacle, s);
    if (!b) return std::move(b).error();
    obstacle_box = *b;
  }
  if (control.should_stop()) return stop_error(control);

  ws.d2.resize(s.size());  // T: exact EDT to the targets
  voxel_detail::squared_edt(ws.feature.data(), ws.feature_box, ws.d2.data(), s, ws.edt, threads);
  if (auto r = obstacle_field(ws, cfg, obstacle, obstacle_box, threads); !r) return r;
  if (control.should_stop()) return stop_error(control);

  cost_normalisation(ws, cfg);
  ws.has_fields = true;
  return ok();
}

// VoxPoser's neighbourhood half-size int(2 * map_size / 100), at least 1 (the
// original fails with an empty neighbourhood below map size 50).
int neighbour_half_size(const GridShape& s) {
  const int ms = std::max({s.nx, s.ny, s.nz});
  return std::clamp(static_cast<int>(2.0 * ms / 100.0), 1, 31);
}

// The greedy walk, exactly as PathPlanner.optimize: argmin over the sorted
// neighbourhood (first minimum), +1 on the voxel being left, stop when no
// neighbour costs less than the current voxel + stop_threshold.
Result<void> greedy_walk(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, const PlanRequest& req,
                         VoxelPath& out, const CallControl& control) {
  const GridShape s = ws.shape;
  const int h = neighbour_half_size(s);
  ws.reset_marks(static_cast<std::size_t>(cfg.max_steps));
  out.raw_path.clear();
  out.raw_path.reserve(static_cast<std::size_t>(cfg.max_steps) + 1);
  out.raw_path.push_back(req.start);
  VoxelIndex cur = req.start;
  AxisCandidates ax, ay, az;
  Result<void> status = ok();
  for (int step = 0; step < cfg.max_steps; ++step) {
    if ((step & 63) == 63 && control.should_stop()) {
      status = stop_error(control);
      break;
    }
    axis_candidates(cur.x(), s.nx, h, false, ax);
    axis_candidates(cur.y(), s.ny, h, false, ay);
    axis_candidates(cur.z(), s.nz, h, req.object_centric, az);
    const bool include_cur = current_in_neighbourhood(cur, s, req.object_centric);
    double best = std::numeric_limits<double>::infinity();
    VoxelIndex next = cur;
    bool found = false;
    for (int a = 0; a < ax.n; ++a)
      for (int b = 0; b < ay.n; ++b) {
        const int i = ax.v[static_cast<std::size_t>(a)], j = ay.v[static_cast<std::size_t>(b)];
        for (int c = 0; c < az.n; ++c) {
          const int k = az.v[static_cast<std::size_t>(c)];
          if (!include_cur && i == cur.x() && j == cur.y() && k == cur.z()) continue;
          const double v = ws.walk_cost(i, j, k);
          if (!found || v < best) {
            best = v;
            next = VoxelIndex(i, j, k);
            found = true;
          }
        }
      }
    ws.mark(cur.x(), cur.y(), cur.z());
    out.raw_path.push_back(next);
    cur = next;
    // Stop rule over the full 3-D neighbourhood.
    axis_candidates(cur.x(), s.nx, h, false, ax);
    axis_candidates(cur.y(), s.ny, h, false, ay);
    axis_candidates(cur.z(), s.nz, h, false, az);
    const bool include_now = current_in_neighbourhood(cur, s, false);
    const double threshold = ws.walk_cost(cur.x(), cur.y(), cur.z()) + cfg.stop_threshold;
    bool nearby_lower = false;
    for (int a = 0; a < ax.n && !nearby_lower; ++a)
      for (int b = 0; b < ay.n && !nearby_lower; ++b) {
        const int i = ax.v[static_cast<std::size_t>(a)], j = ay.v[static_cast<std::size_t>(b)];
        for (int c = 0; c < az.n; ++c) {
          const int k = az.v[static_cast<std::size_t>(c)];
          if (!include_now && i == cur.x() && j == cur.y() && k == cur.z()) continue;
          if (ws.walk_cost(i, j, k) < threshold) {
            nearby_lower = true;
            break;
          }
        }
      }
    if (!nearby_lower) {
      out.stopped = true;
      break;
    }
  }
  return status;
}

Eigen::Vector3d clip_to_grid(const Eigen::Vector3d& p, const GridShape& s) {
  Eigen::Vector3d r;
  for (int a = 0; a < 3; ++a) r[a] = std::clamp(p[a], 0.0, static_cast<double>(s.dim(a) - 1));
  return r;
}

// numpy-style norms of consecutive differences.
std::vector<double> segment_lengths(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> len;
  if (p.size() < 2) return len;
  len.reserve(p.size() - 1);
  for (std::size_t i = 1; i < p.size(); ++i) {
    const Eigen::Vector3d d = p[i] - p[i - 1];
    len.push_back(std::sqrt((d.x() * d.x() + d.y() * d.y()) + d.z() * d.z()));
  }
  return len;
}

// PathPlanner._postprocess_path.
Result<std::vector<Eigen::Vector3d>> voxposer_postprocess(const ValueMapOptimiser::Workspace& ws,
                                                          const OptimiserConfig& cfg,
                                                          const std::vector<VoxelIndex>& raw, bool object_centric) {
  const GridShape s = ws.shape;
  const int ms = std::max({s.nx, s.ny, s.nz});
  std::vector<Eigen::Vector3d> path;
  path.reserve(raw.size() + 2);
  for (const auto& v : raw) path.emplace_back(v.cast<double>());
  const int window = std::min(static_cast<int>(path.size()), cfg.savgol_window_size);
  const int order = std::min(cfg.savgol_polyorder, window - 1);
  auto smoothed = savgol_filter(path, window, order);
  if (!smoothed) return std::move(smoothed).error();
  path = std::move(smoothed).value();

  const std::vector<double> curvature = path_curvature(path);
  if (curvature.size() > 5) {
    for (std::size_t i = 5; i < curvature.size(); ++i)
      if (curvature[i] > cfg.max_curvature) {
        path.resize(static_cast<std::size_t>(0.9 * static_cast<double>(i)));
        break;
      }
  }

  std::vector<Eigen::Vector3d> trimmed;
  if (path.size() > 2) trimmed.assign(path.begin() + 1, path.end() - 1);
  if (trimmed.size() > 1) {
    const int spacing = static_cast<int>(cfg.target_spacing * ms / 100.0);
    const std::vector<double> seg = segment_lengths(trimmed);
    const double length = voxel_detail::numpy_pairwise_sum(seg.data(), seg.size());
    if (length > spacing) {
      const double mean = length / static_cast<double>(seg.size());
      const double ratio = round_half_even(spacing / mean);
      if (ratio > 1.0 && ratio < 1e9) {
        const auto skip = static_cast<std::size_t>(ratio);
        std::vector<Eigen::Vector3d> kept;
        for (std::size_t i = 0; i < trimmed.size(); i += skip) kept.push_back(trimmed[i]);
        trimmed = std::move(kept);
      }
    }
  }
  std::vector<Eigen::Vector3d> result;
  result.reserve(trimmed.size() + 3);
  result.push_back(path.front());
  result.insert(result.end(), trimmed.begin(), trimmed.end());
  result.push_back(path.back());

  // Force the last point onto a target voxel.
  const VoxelIndex last = round_clamp(result.back(), s);
  if (ws.affordance[ws.lin(last.x(), last.y(), last.z())] == 0.0) {
    std::size_t best = 0;
    long best_d2 = std::numeric_limits<long>::max();
    for (std::size_t t = 0; t < ws.targets.size(); ++t) {
      const VoxelIndex d = ws.targets[t] - last;
      const long dd = static_cast<long>(d.x()) * d.x() + static_cast<long>(d.y()) * d.y() + static_cast<long>(d.z()) * d.z();
      if (dd < best_d2) {
        best_d2 = dd;
        best = t;
      }
    }
    VoxelIndex closest = ws.targets[best];
    if (object_centric) closest.z() = last.z();
    result.emplace_back(closest.cast<double>());
  }
  if (object_centric) {
    const std::size_t k = static_cast<std::size_t>(cfg.pushing_skip_per_k);
    std::vector<Eigen::Vector3d> spaced;
    for (std::size_t i = k; i + 1 < result.size(); i += k) spaced.push_back(result[i]);
    spaced.push_back(result.back());
    result = std::move(spaced);
  }
  for (auto& p : result) p = clip_to_grid(p, s);
  return result;
}

// ---- improved mode -------------------------------------------------------

// Scans the maps (the obstacle rows also go into the search's cells), builds
// the coarse obstacle field and searches; T, O and C wait until asked for.
Result<void> improved_search(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, const PlanRequest& req,
                             VoxelPath& out, const CallControl& control) {
  const GridShape s = req.affordance.shape;
  ws.has_fields = false;
  ws.fields_pending = false;
  ws.shape = s;
  ws.affordance = req.affordance.data;
  if (auto r = scan_targets(ws, req.affordance, /*mask=*/false); !r) return r;
  const voxel_detail::ImprovedParams params{.sigma = cfg.obstacle_map_gaussian_sigma,
                                            .hard_threshold = cfg.hard_obstacle_threshold,
                                            .cost_weight = cfg.improved_cost_weight,
                                            .free_level = cfg.improved_free_obstacle_cost,
                                            .max_expansions = cfg.max_expansions};
  ws.improved.begin(s, params);
  const double* avoid = req.avoidance ? req.avoidance.data : nullptr;
  if (avoid) {
    if (auto b = scan_obstacles(ws, avoid, s, &ws.improved); !b) return std::move(b).error();
  }
  ws.improved.build_field(voxel_detail::resolve_threads(cfg.threads));
  ws.has_fields = true;
  ws.fields_pending = true;
  if (control.should_stop()) return stop_error(control);

  const voxel_detail::ImprovedRequest sr{.affordance = req.affordance.data,
                                         .targets = &ws.targets,
                                         .target_box = ws.feature_box,
                                         .avoidance = avoid,
                                         .start = req.start,
                                         .planar = req.object_centric};
  using voxel_detail::SearchOutcome;
  switch (ws.improved.search(sr, out.raw_path, out.expansions, control)) {
    case SearchOutcome::found: return ok();
    case SearchOutcome::stopped: return stop_error(control);
    case SearchOutcome::budget_spent:
      return make_error(ErrorCode::no_path,
                        "no path to the target within " + std::to_string(cfg.max_expansions) + " expansions");
    case SearchOutcome::enclosed: break;
  }
  return make_error(ErrorCode::no_path, "every target voxel is enclosed by avoidance voxels >= " +
                                            std::to_string(cfg.hard_obstacle_threshold) + " (hard obstacles)");
}

// The improved mode's T, O and C over the whole grid, on first use: the EDT
// of the kept target mask, O read from the coarse field, C normalised as in
// voxposer mode.
void materialise_fields(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg) {
  if (!ws.fields_pending) return;
  const GridShape s = ws.shape;
  ws.feature.assign(s.size(), 0);  // the search kept only the target list
  for (const VoxelIndex& t : ws.targets) ws.feature[ws.lin(t.x(), t.y(), t.z())] = 1;
  ws.d2.resize(s.size());
  voxel_detail::squared_edt(ws.feature.data(), ws.feature_box, ws.d2.data(), s, ws.edt, 1);
  ws.gauss.resize(s.size());
  std::size_t q = 0;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) ws.gauss[q++] = ws.improved.raw_obstacle(i, j, k);
  ws.gauss_box = Box::whole(s);
  ws.o_min = ws.improved.o_min();
  ws.o_den = ws.improved.o_den();
  cost_normalisation(ws, cfg, /*own_o=*/true);
  ws.fields_pending = false;
}

Result<std::vector<Eigen::Vector3d>> improved_postprocess(const ValueMapOptimiser::Workspace& ws,
                                                          const OptimiserConfig& cfg, const PlanRequest& req,
                                                          const std::vector<VoxelIndex>& raw) {
  const GridShape s = ws.shape;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(raw.size());
  for (const auto& v : raw) pts.emplace_back(v.cast<double>());
  if (pts.size() >= 3) {
    const int window = std::min(static_cast<int>(pts.size()), cfg.savgol_window_size);
    const int order = std::min(cfg.savgol_polyorder, window - 1);
    auto smoothed = savgol_filter(pts, window, order);
    if (!smoothed) return std::move(smoothed).error();
    const double* avoid = req.avoidance ? req.avoidance.data : nullptr;
    for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
      const Eigen::Vector3d p = clip_to_grid((*smoothed)[i], s);
      const VoxelIndex v = round_clamp(p, s);
      // Smoothing must not cut a corner into a hard obstacle: keep the raw point there.
      const bool hits = avoid != nullptr && avoid[ws.lin(v.x(), v.y(), v.z())] >= cfg.hard_obstacle_threshold;
      if (!hits) pts[i] = req.object_centric ? Eigen::Vector3d(p.x(), p.y(), pts[i].z()) : p;
    }
  }
  // Space the points: keep the start, then every point at least `spacing` from the last kept one, and the goal.
  std::vector<Eigen::Vector3d> result;
  result.push_back(pts.front());
  const double spacing = cfg.improved_waypoint_spacing;
  for (std::size_t i = 1; i + 1 < pts.size(); ++i)
    if ((pts[i] - result.back()).norm() >= spacing) result.push_back(pts[i]);
  if (pts.size() > 1) result.push_back(pts.back());
  return result;
}

}  // namespace

Result<VoxelPath> ValueMapOptimiser::optimise(const PlanRequest& req, const CallControl& control) {
  if (!req.affordance) return make_error(ErrorCode::invalid_argument, "plan request has no affordance map");
  if (req.affordance.shape.size() == 0) return make_error(ErrorCode::invalid_argument, "affordance map is empty");
  if (!req.affordance.shape.valid())
    return make_error(ErrorCode::invalid_argument, "affordance map shape " + req.affordance.shape.to_string() +
                                                       " is invalid (each size >= 1, at most 512^3 voxels)");
  if (!req.affordance.data) return make_error(ErrorCode::invalid_argument, "affordance map has no data");
  if (req.avoidance && !req.avoidance.data) return make_error(ErrorCode::invalid_argument, "avoidance map has no data");
  const GridShape s = req.affordance.shape;
  if (req.avoidance && req.avoidance.shape != s)
    return make_error(ErrorCode::invalid_argument, "avoidance map shape " + req.avoidance.shape.to_string() +
                                                       " differs from the affordance map shape " + s.to_string());
  if (!s.contains(req.start))
    return make_error(ErrorCode::out_of_range,
                      "start voxel " + voxel_str(req.start) + " is outside the " + s.to_string() + " grid");
  if (control.should_stop()) return stop_error(control);

  Workspace& ws = *ws_;
  VoxelPath out;
  if (config_.mode == OptimiserMode::voxposer) {
    if (auto r = build_fields(ws, config_, req, control); !r) return std::move(r).error();
    if (auto r = greedy_walk(ws, config_, req, out, control); !r) return std::move(r).error();
    auto post = voxposer_postprocess(ws, config_, out.raw_path, req.object_centric);
    if (!post) return std::move(post).error();
    out.path = std::move(post).value();
  } else {
    if (auto r = improved_search(ws, config_, req, out, control); !r) return std::move(r).error();
    auto post = improved_postprocess(ws, config_, req, out.raw_path);
    if (!post) return std::move(post).error();
    out.path = std::move(post).value();
  }
  const VoxelIndex end = out.raw_path.back();
  out.reached_target = ws.affordance[ws.lin(end.x(), end.y(), end.z())] == 1.0;
  if (!out.reached_target) {
    out.target_gap = std::numeric_limits<double>::infinity();
    for (const VoxelIndex& t : ws.targets) out.target_gap = std::min(out.target_gap, (t - end).cast<double>().norm());
  }
  if (log_enabled(LogLevel::debug))
    log(LogLevel::debug, "voxel.optimiser",
        "raw path " + std::to_string(out.raw_path.size()) + " voxels, post-processed " +
            std::to_string(out.path.size()) + (out.reached_target ? " (reached target)" : " (target not reached)"));
  return out;
}

namespace {
Result<std::size_t> field_index(ValueMapOptimiser::Workspace& ws, const OptimiserConfig& cfg, const VoxelIndex& v) {
  if (!ws.has_fields) return make_error(ErrorCode::invalid_argument, "no cost field yet: call optimise() first");
  if (!ws.shape.contains(v))
    return make_error(ErrorCode::out_of_range, "voxel " + voxel_str(v) + " is outside the " + ws.shape.to_string() + " grid");
  materialise_fields(ws, cfg);
  return ws.lin(v.x(), v.y(), v.z());
}
}  // namespace

Result<double> ValueMapOptimiser::cost_at(const VoxelIndex& v) const {
  auto q = field_index(*ws_, config_, v);
  if (!q) return std::move(q).error();
  return ws_->cost_at(v.x(), v.y(), v.z());
}

Result<double> ValueMapOptimiser::target_cost_at(const VoxelIndex& v) const {
  auto q = field_index(*ws_, config_, v);
  if (!q) return std::move(q).error();
  return ws_->t_at(*q);
}

Result<double> ValueMapOptimiser::obstacle_cost_at(const VoxelIndex& v) const {
  auto q = field_index(*ws_, config_, v);
  if (!q) return std::move(q).error();
  return ws_->o_from_g(ws_->g_at(v.x(), v.y(), v.z()));
}

Result<void> ValueMapOptimiser::copy_cost_map(VoxelGrid<double>& out) const {
  if (!ws_->has_fields) return make_error(ErrorCode::invalid_argument, "no cost field yet: call optimise() first");
  materialise_fields(*ws_, config_);
  if (auto r = out.reshape_for_overwrite(ws_->shape); !r) return r;
  const GridShape s = ws_->shape;
  auto dst = out.data();
  std::size_t q = 0;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) dst[q++] = ws_->cost_at(i, j, k);
  return ok();
}

}  // namespace vireskill
