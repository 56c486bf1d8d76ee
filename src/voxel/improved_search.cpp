#include "voxel/improved_search.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "vireskill/voxel/gaussian_filter.hpp"

namespace vireskill::voxel_detail {

namespace {

// Breaks the many exact ties of grid paths towards the node nearer the goal
// (larger g): the path is at most this factor above the cheapest.
constexpr double kTieBreak = 1.0 + 1e-7;
// The voxel search follows this multiple of the coarse cost to go. 1 stays
// nearer the cheapest path but floods the obstacle penalty zones (on the
// benchmark scenes up to 11,000 voxel expansions against 60-1,100 at 1.15-1.3);
// on random scenes the paths cost 1.3 % more than the optimum on average and
// 4.2 % at worst (unit_voxel, docs/voxel.md).
constexpr double kGuideWeight = 1.25;

struct Step {
  int di, dj, dk;
  double len;
};

int steps_of(bool planar, std::array<Step, 26>& steps) {
  int n = 0;
  for (int di = -1; di <= 1; ++di)
    for (int dj = -1; dj <= 1; ++dj)
      for (int dk = -1; dk <= 1; ++dk) {
        if ((di | dj | dk) == 0 || (planar && dk != 0)) continue;
        steps[static_cast<std::size_t>(n++)] = {di, dj, dk, std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk))};
      }
  return n;
}

// The 26-connected (octile) distance from (i, j, k) to a box: the exact
// step length of the shortest grid path, a consistent lower bound.
double octile_to_box(const Box& b, int i, int j, int k, bool planar) {
  int d[3] = {std::max({b.lo[0] - i, 0, i - b.hi[0]}), std::max({b.lo[1] - j, 0, j - b.hi[1]}),
              planar ? 0 : std::max({b.lo[2] - k, 0, k - b.hi[2]})};
  std::sort(d, d + 3);
  return (std::sqrt(3.0) - std::sqrt(2.0)) * d[0] + (std::sqrt(2.0) - 1.0) * d[1] + 1.0 * d[2];
}

bool heap_after(const std::pair<double, std::int32_t>& a, const std::pair<double, std::int32_t>& b) {
  return a.first > b.first || (a.first == b.first && a.second > b.second);
}

}  // namespace

void ImprovedSearch::begin(const GridShape& shape, const ImprovedParams& params) {
  params_ = params;
  const GridShape old = shape_;
  const int old_f = f_;
  shape_ = shape;
  // Cells of f^3 voxels, f = sigma / 2.5: the Gaussian varies little over a
  // cell; grids of fewer than 4 cells per axis are searched voxel by voxel.
  f_ = std::clamp(static_cast<int>(params.sigma / 2.5), 1, 8);
  while (f_ > 1 && std::max({shape.nx, shape.ny, shape.nz}) < 4 * f_) f_ /= 2;
  const int f = f_;
  cs_ = GridShape{(shape.nx + f - 1) / f, (shape.ny + f - 1) / f, (shape.nz + f - 1) / f};
  const std::size_t nc = cs_.size();
  if (!(old == shape) || old_f != f || cell_count_.size() != nc) {
    cell_count_.assign(nc, 0);
    for (int a = 0; a < 3; ++a) {
      const int n = shape.dim(a), ncell = cs_.dim(a);
      Axis& ax = ax_[a];
      ax.cell.resize(static_cast<std::size_t>(n));
      ax.local.resize(static_cast<std::size_t>(n));
      ax.c0.resize(static_cast<std::size_t>(n));
      ax.c1.resize(static_cast<std::size_t>(n));
      ax.t.resize(static_cast<std::size_t>(n));
      auto centre = [&](int c) { return c * f + (std::min(n, (c + 1) * f) - c * f - 1) / 2.0; };
      for (int x = 0; x < n; ++x) {
        const int c = x / f;
        ax.cell[static_cast<std::size_t>(x)] = c;
        ax.local[static_cast<std::size_t>(x)] = x - c * f;
        // The two cell centres around x (one before the first / after the last centre).
        const int c0 = x < centre(c) ? std::max(c - 1, 0) : c;
        const int c1 = x < centre(c) ? c : std::min(c + 1, ncell - 1);
        ax.c0[static_cast<std::size_t>(x)] = c0;
        ax.c1[static_cast<std::size_t>(x)] = c1;
        ax.t[static_cast<std::size_t>(x)] =
            c1 == c0 ? 0.0 : std::clamp((x - centre(c0)) / (centre(c1) - centre(c0)), 0.0, 1.0);
      }
    }
    for (int ci = 0; ci < cs_.nx; ++ci)
      for (int cj = 0; cj < cs_.ny; ++cj)
        for (int ck = 0; ck < cs_.nz; ++ck) {
          const auto count = [&](int c, int n) { return static_cast<std::uint32_t>(std::min(n, (c + 1) * f) - c * f); };
          cell_count_[cell_lin(ci, cj, ck)] = count(ci, shape.nx) * count(cj, shape.ny) * count(ck, shape.nz);
        }
  }
  cell_sum_.assign(nc, 0.0);
  cell_blocked_.assign(nc, 0);
  cell_box_ = Box{};
}

void ImprovedSearch::add_obstacle_row(int i, int j, const double* row) {
  const int f = f_, ci = i / f, cj = j / f;
  const double threshold = params_.hard_threshold;
  const std::size_t base = cell_lin(ci, cj, 0);
  for (int ck = 0; ck < cs_.nz; ++ck) {
    const int lo = ck * f, hi = std::min(shape_.nz, lo + f);
    double sum = 0.0;
    std::uint32_t blocked = 0;
    for (int k = lo; k < hi; ++k) {
      sum += row[k];
      blocked += row[k] >= threshold ? 1u : 0u;
    }
    if (sum != 0.0 || blocked != 0) {
      cell_sum_[base + static_cast<std::size_t>(ck)] += sum;
      cell_blocked_[base + static_cast<std::size_t>(ck)] += blocked;
      cell_box_.include(ci, cj, ck);
    }
  }
}

void ImprovedSearch::build_field(int threads) {
  const std::size_t nc = cs_.size();
  field_.assign(nc, 0.0);
  o_min_ = 0.0;
  o_den_ = 0.0;
  if (cell_box_.empty()) return;  // no obstacle: O = 0 everywhere
  const int f = f_;
  const double sigma_c =
      f == 1 ? params_.sigma : std::sqrt(params_.sigma * params_.sigma - f * f / 4.0) / static_cast<double>(f);
  if (kernel_sigma_ != sigma_c) {
    auto k = gaussian_kernel(sigma_c, 4.0);  // sigma_c > 0: params were validated
    kernel_ = k ? std::move(k).value() : std::vector<double>{1.0};
    kernel_sigma_ = sigma_c;
  }
  // Cell means are the Gaussian's input; outside cell_box_ they are zero.
  cell_mean_.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) cell_mean_[c] = cell_sum_[c] / static_cast<double>(cell_count_[c]);
  const Box out_box = gaussian_boxed(cell_mean_.data(), cell_box_, field_.data(), cs_, kernel_, threads, gaussian_);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  bool outside = false;
  for (int ci = 0; ci < cs_.nx; ++ci)
    for (int cj = 0; cj < cs_.ny; ++cj)
      for (int ck = 0; ck < cs_.nz; ++ck) {
        if (!out_box.contains(ci, cj, ck)) {
          field_[cell_lin(ci, cj, ck)] = 0.0;  // gaussian_boxed leaves it unwritten
          outside = true;
          continue;
        }
        const double v = field_[cell_lin(ci, cj, ck)];
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (outside) {
    lo = std::min(lo, 0.0);
    hi = std::max(hi, 0.0);
  }
  o_min_ = lo;
  o_den_ = hi - lo;
}

double ImprovedSearch::raw_obstacle(int i, int j, int k) const {
  if (cell_box_.empty()) return 0.0;
  return interpolate(i, j, k, [&](int x, int y, int z) { return field_[cell_lin(x, y, z)]; });
}

std::uint32_t ImprovedSearch::next_generation(std::vector<Node>& nodes, std::uint32_t& generation) {
  if (++generation >= (1u << 30)) {  // 2 stamps per generation: clear before they wrap
    for (auto& n : nodes) n.stamp = 0;
    generation = 1;
  }
  return 2 * generation;
}

// A* over the cells: step cost f * |step| * (1 + w * O(cell)), cells that
// are hard obstacles throughout impassable (the start's cell exempt), goal:
// a cell holding a target voxel that is not a hard obstacle.
bool ImprovedSearch::coarse_path(const ImprovedRequest& req, long& expansions, const CallControl& control,
                                 SearchOutcome& outcome) {
  const std::size_t nc = cs_.size();
  const int f = f_;
  cell_target_.assign(nc, 0);
  Box target_cells;
  for (const VoxelIndex& t : *req.targets) {
    if (req.avoidance && req.avoidance[voxel_lin(t.x(), t.y(), t.z())] >= params_.hard_threshold) continue;
    cell_target_[cell_lin(t.x() / f, t.y() / f, t.z() / f)] = 1;
    target_cells.include(t.x() / f, t.y() / f, t.z() / f);
  }
  if (target_cells.empty()) {
    outcome = SearchOutcome::enclosed;
    return false;
  }
  if (cnodes_.size() != nc) {
    cnodes_.assign(nc, {0.0, 0.0f, -1, 0});
    cgeneration_ = 0;
  }
  const std::uint32_t seen = next_generation(cnodes_, cgeneration_), closed = seen + 1;
  std::array<Step, 26> steps{};
  const int nsteps = steps_of(false, steps);
  const int si = req.start.x() / f, sj = req.start.y() / f, sk = req.start.z() / f;
  const std::size_t start = cell_lin(si, sj, sk);
  heap_.clear();
  cnodes_[start] = {0.0, 0.0f, -1, seen};
  heap_.emplace_back(octile_to_box(target_cells, si, sj, sk, false) * f * kTieBreak, static_cast<std::int32_t>(start));
  std::int64_t goal = -1;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), heap_after);
    const std::size_t c = static_cast<std::size_t>(heap_.back().second);
    heap_.pop_back();
    Node& node = cnodes_[c];
    if (node.stamp == closed) continue;
    node.stamp = closed;
    if (cell_target_[c]) {
      goal = static_cast<std::int64_t>(c);
      break;
    }
    ++expansions;
    if ((expansions & 1023) == 0 && control.should_stop()) {
      outcome = SearchOutcome::stopped;
      return false;
    }
    const auto [i, j, k] = cell_coords(c);
    for (int s = 0; s < nsteps; ++s) {
      const Step& st = steps[static_cast<std::size_t>(s)];
      const int a = i + st.di, b = j + st.dj, d = k + st.dk;
      if (a < 0 || b < 0 || d < 0 || a >= cs_.nx || b >= cs_.ny || d >= cs_.nz) continue;
      const std::size_t n = cell_lin(a, b, d);
      Node& next = cnodes_[n];
      if (next.stamp == closed) continue;
      if (next.stamp != seen) {
        if (cell_blocked_[n] == cell_count_[n]) {  // a hard obstacle throughout
          next.stamp = closed;
          continue;
        }
        next.factor = static_cast<float>(factor_of(normalise(field_[n])));
        next.g = std::numeric_limits<double>::infinity();
      }
      const double ng = node.g + f * st.len * static_cast<double>(next.factor);
      if (next.stamp != seen || ng < next.g) {
        next.g = ng;
        next.parent = static_cast<std::int32_t>(c);
        next.stamp = seen;
        heap_.emplace_back(ng + octile_to_box(target_cells, a, b, d, false) * f * kTieBreak, static_cast<std::int32_t>(n));
        std::push_heap(heap_.begin(), heap_.end(), heap_after);
      }
    }
  }
  if (goal < 0) {
    outcome = SearchOutcome::enclosed;  // no cell path, hence no voxel path
    return false;
  }
  coarse_path_.clear();
  for (std::int64_t c = goal; c >= 0; c = cnodes_[static_cast<std::size_t>(c)].parent)
    coarse_path_.push_back(static_cast<std::int32_t>(c));
  return true;
}

void ImprovedSearch::mark_corridor(int radius) {
  slot_of_cell_.assign(cs_.size(), -1);
  cell_of_slot_.clear();
  for (const std::int32_t c : coarse_path_) {
    const auto [i, j, k] = cell_coords(static_cast<std::size_t>(c));
    for (int a = std::max(0, i - radius); a <= std::min(cs_.nx - 1, i + radius); ++a)
      for (int b = std::max(0, j - radius); b <= std::min(cs_.ny - 1, j + radius); ++b)
        for (int d = std::max(0, k - radius); d <= std::min(cs_.nz - 1, k + radius); ++d) {
          const std::size_t n = cell_lin(a, b, d);
          if (slot_of_cell_[n] >= 0) continue;
          slot_of_cell_[n] = static_cast<std::int32_t>(cell_of_slot_.size());
          cell_of_slot_.push_back(static_cast<std::int32_t>(n));
        }
  }
}

void ImprovedSearch::mark_everything(const ImprovedRequest& req) {
  slot_of_cell_.assign(cs_.size(), -1);
  cell_of_slot_.clear();
  const int layer = req.start.z() / f_;
  for (int a = 0; a < cs_.nx; ++a)
    for (int b = 0; b < cs_.ny; ++b)
      for (int d = 0; d < cs_.nz; ++d) {
        if (req.planar && d != layer) continue;  // planar moves never leave the start's layer
        const std::size_t n = cell_lin(a, b, d);
        slot_of_cell_[n] = static_cast<std::int32_t>(cell_of_slot_.size());
        cell_of_slot_.push_back(static_cast<std::int32_t>(n));
      }
}

// Cost to go of every corridor cell (Dijkstra from the corridor's target
// cells, the coarse step costs): the voxel search's guide. Cells that reach
// no target get infinity, which the voxel search reads as "no guide".
void ImprovedSearch::corridor_cost_to_go() {
  const std::size_t slots = cell_of_slot_.size();
  cost_to_go_.assign(slots, std::numeric_limits<double>::infinity());
  std::array<Step, 26> steps{};
  const int nsteps = steps_of(false, steps);
  auto& heap = heap_;
  heap.clear();
  for (std::size_t slot = 0; slot < slots; ++slot)
    if (cell_target_[static_cast<std::size_t>(cell_of_slot_[slot])]) {
      cost_to_go_[slot] = 0.0;
      heap.emplace_back(0.0, static_cast<std::int32_t>(slot));
    }
  std::make_heap(heap.begin(), heap.end(), heap_after);
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), heap_after);
    const auto [d, slot32] = heap.back();
    heap.pop_back();
    const auto slot = static_cast<std::size_t>(slot32);
    if (d > cost_to_go_[slot]) continue;
    const auto c = static_cast<std::size_t>(cell_of_slot_[slot]);
    const auto [i, j, k] = cell_coords(c);
    // Entering this cell from a neighbour costs f * |step| * factor(this cell).
    const double enter = f_ * factor_of(normalise(field_[c]));
    for (int s = 0; s < nsteps; ++s) {
      const Step& st = steps[static_cast<std::size_t>(s)];
      const int a = i + st.di, b = j + st.dj, e = k + st.dk;
      if (a < 0 || b < 0 || e < 0 || a >= cs_.nx || b >= cs_.ny || e >= cs_.nz) continue;
      const std::size_t n = cell_lin(a, b, e);
      const std::int32_t ns = slot_of_cell_[n];
      if (ns < 0 || cell_blocked_[n] == cell_count_[n]) continue;
      const double nd = d + st.len * enter;
      if (nd < cost_to_go_[static_cast<std::size_t>(ns)]) {
        cost_to_go_[static_cast<std::size_t>(ns)] = nd;
        heap.emplace_back(nd, ns);
        std::push_heap(heap.begin(), heap.end(), heap_after);
      }
    }
  }
}

// A* over the voxels of the marked cells: step cost |step| * (1 + w * O)
// where O > free_level, hard obstacles impassable (the start exempt), the
// octile distance to the targets' box as the heuristic.
SearchOutcome ImprovedSearch::fine_search(const ImprovedRequest& req, std::vector<VoxelIndex>& raw, long& expansions,
                                          const CallControl& control) {
  const int f = f_;
  const std::size_t f3 = static_cast<std::size_t>(f) * static_cast<std::size_t>(f) * static_cast<std::size_t>(f);
  const std::size_t need = cell_of_slot_.size() * f3;
  if (nodes_.size() < need) nodes_.resize(need, {0.0, 0.0f, -1, 0});
  const std::uint32_t seen = next_generation(nodes_, generation_), closed = seen + 1;
  std::array<Step, 26> steps{};
  const int nsteps = steps_of(req.planar, steps);
  const GridShape s = shape_;
  auto node_of = [&](int i, int j, int k) -> std::int64_t {
    const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j), uk = static_cast<std::size_t>(k);
    const std::int32_t slot = slot_of_cell_[cell_lin(ax_[0].cell[ui], ax_[1].cell[uj], ax_[2].cell[uk])];
    if (slot < 0) return -1;
    return static_cast<std::int64_t>(static_cast<std::size_t>(slot) * f3 +
                                     (static_cast<std::size_t>(ax_[0].local[ui]) * static_cast<std::size_t>(f) +
                                      static_cast<std::size_t>(ax_[1].local[uj])) * static_cast<std::size_t>(f) +
                                     static_cast<std::size_t>(ax_[2].local[uk]));
  };
  auto voxel_of = [&](std::size_t node) {
    const auto [ci, cj, ck] = cell_coords(static_cast<std::size_t>(cell_of_slot_[node / f3]));
    const auto uf = static_cast<std::size_t>(f);
    const std::size_t local = node % f3;
    return VoxelIndex(ci * f + static_cast<int>(local / (uf * uf)), cj * f + static_cast<int>((local / uf) % uf),
                      ck * f + static_cast<int>(local % uf));
  };
  const Box& tb = req.target_box;
  // The heuristic: the octile distance to the targets' box, or the guide
  // where that is larger (obstacle penalties the octile distance cannot
  // see). Not a lower bound, so the path may cost slightly more than the
  // cheapest; without a guide (the whole grid) it is the octile distance alone.
  const bool guided = !cost_to_go_.empty();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // The cost to go read trilinearly between cell centres (a cell's own value
  // stands in for neighbours outside the corridor): a per-cell constant would
  // make the search flood every cell before leaving it.
  auto guide = [&](std::int64_t node, int i, int j, int k) {
    const double own = cost_to_go_[static_cast<std::size_t>(node) / f3];
    if (!(own < inf)) return own;
    return interpolate(i, j, k, [&](int x, int y, int z) {
      const std::int32_t slot = slot_of_cell_[cell_lin(x, y, z)];
      const double v = slot < 0 ? own : cost_to_go_[static_cast<std::size_t>(slot)];
      return v < inf ? v : own;
    });
  };
  auto heuristic = [&](std::int64_t node, int i, int j, int k) {
    const double octile = octile_to_box(tb, i, j, k, req.planar);
    if (!guided) return octile * kTieBreak;
    const double c = kGuideWeight * guide(node, i, j, k);
    return (c > octile && c < inf ? c : octile) * kTieBreak;
  };
  const double threshold = params_.hard_threshold;
  const long budget = params_.max_expansions > 0 ? params_.max_expansions : static_cast<long>(s.size());
  long local_expansions = 0;

  heap_.clear();
  const std::int64_t start = node_of(req.start.x(), req.start.y(), req.start.z());
  if (start < 0) return SearchOutcome::enclosed;
  nodes_[static_cast<std::size_t>(start)] = {0.0, 1.0f, -1, seen};
  heap_.emplace_back(heuristic(start, req.start.x(), req.start.y(), req.start.z()), static_cast<std::int32_t>(start));
  std::int64_t goal = -1;
  SearchOutcome failure = SearchOutcome::enclosed;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), heap_after);
    const auto q = static_cast<std::size_t>(heap_.back().second);
    heap_.pop_back();
    Node& node = nodes_[q];
    if (node.stamp == closed) continue;
    node.stamp = closed;
    const VoxelIndex v = voxel_of(q);
    if (req.affordance[voxel_lin(v.x(), v.y(), v.z())] == 1.0) {
      goal = static_cast<std::int64_t>(q);
      break;
    }
    if (++local_expansions > budget) {
      failure = SearchOutcome::budget_spent;
      break;
    }
    if ((local_expansions & 4095) == 0 && control.should_stop()) {
      expansions += local_expansions;
      return SearchOutcome::stopped;
    }
    const double gq = node.g;
    for (int si = 0; si < nsteps; ++si) {
      const Step& st = steps[static_cast<std::size_t>(si)];
      const int a = v.x() + st.di, b = v.y() + st.dj, c = v.z() + st.dk;
      if (a < 0 || b < 0 || c < 0 || a >= s.nx || b >= s.ny || c >= s.nz) continue;
      const std::int64_t n = node_of(a, b, c);
      if (n < 0) continue;  // outside the corridor
      Node& next = nodes_[static_cast<std::size_t>(n)];
      if (next.stamp == closed) continue;
      if (next.stamp != seen) {
        if (req.avoidance && req.avoidance[voxel_lin(a, b, c)] >= threshold) {
          next.stamp = closed;  // a hard obstacle: never entered
          continue;
        }
        next.factor = static_cast<float>(factor_of(obstacle_cost(a, b, c)));
        next.g = std::numeric_limits<double>::infinity();
      }
      const double ng = gq + st.len * static_cast<double>(next.factor);
      if (next.stamp != seen || ng < next.g) {
        next.g = ng;
        next.parent = static_cast<std::int32_t>(q);
        next.stamp = seen;
        heap_.emplace_back(ng + heuristic(n, a, b, c), static_cast<std::int32_t>(n));
        std::push_heap(heap_.begin(), heap_.end(), heap_after);
      }
    }
  }
  expansions += local_expansions;
  if (goal < 0) return failure;
  raw.clear();
  for (std::int64_t q = goal; q >= 0; q = nodes_[static_cast<std::size_t>(q)].parent)
    raw.push_back(voxel_of(static_cast<std::size_t>(q)));
  std::reverse(raw.begin(), raw.end());
  return SearchOutcome::found;
}

SearchOutcome ImprovedSearch::search(const ImprovedRequest& req, std::vector<VoxelIndex>& raw, long& expansions,
                                     const CallControl& control) {
  expansions = 0;
  const bool coarse = f_ > 1 && !req.planar;
  if (coarse) {
    SearchOutcome outcome = SearchOutcome::found;
    if (!coarse_path(req, expansions, control, outcome)) return outcome;
    for (const int radius : {1, 3}) {
      mark_corridor(radius);
      corridor_cost_to_go();
      const SearchOutcome r = fine_search(req, raw, expansions, control);
      if (r != SearchOutcome::enclosed) return r;  // found, stopped, or the budget spent
    }
  }
  mark_everything(req);
  cost_to_go_.clear();  // the whole grid: the octile distance alone
  return fine_search(req, raw, expansions, control);
}

}  // namespace vireskill::voxel_detail
