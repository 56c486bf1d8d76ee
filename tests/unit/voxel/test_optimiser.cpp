#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "vireskill/voxel/value_map_optimiser.hpp"

using namespace vireskill;

namespace {

struct Maps {
  VoxelGrid<double> affordance, avoidance;
};

Maps open_scene(int n) {
  Maps m;
  (void)m.affordance.reshape(GridShape::cube(n), 0.0);
  (void)m.avoidance.reshape(GridShape::cube(n), 0.0);
  return m;
}

bool on_target(const VoxelGrid<double>& aff, const Eigen::Vector3d& p) { return aff.at_rounded(p) == 1.0; }

}  // namespace

TEST_CASE("optimise rejects bad requests with typed errors", "[voxel][optimiser]") {
  auto opt = *ValueMapOptimiser::create({});
  Maps m = open_scene(20);
  PlanRequest req{.start = {1, 1, 1}, .affordance = nullptr, .avoidance = &m.avoidance};
  CHECK(opt.optimise(req).error().code == ErrorCode::invalid_argument);  // no affordance map
  req.affordance = &m.affordance;
  CHECK(opt.optimise(req).error().code == ErrorCode::invalid_argument);  // no target voxel
  m.affordance(10, 10, 10) = 1.0;
  req.start = {20, 1, 1};
  CHECK(opt.optimise(req).error().code == ErrorCode::out_of_range);
  req.start = {1, 1, 1};
  m.avoidance(3, 3, 3) = std::numeric_limits<double>::infinity();
  CHECK(opt.optimise(req).error().code == ErrorCode::invalid_argument);
  m.avoidance(3, 3, 3) = 0.0;
  m.affordance(2, 2, 2) = std::nan("");
  CHECK(opt.optimise(req).error().code == ErrorCode::invalid_argument);
  m.affordance(2, 2, 2) = 0.0;
  auto small = *VoxelGrid<double>::create(GridShape::cube(10), 0.0);
  req.avoidance = &small;
  CHECK(opt.optimise(req).error().code == ErrorCode::invalid_argument);  // shape mismatch
  req.avoidance = &m.avoidance;
  CHECK(opt.optimise(req).ok());
  CHECK(opt.cost_at({25, 0, 0}).error().code == ErrorCode::out_of_range);
}

TEST_CASE("config validation and cancellation", "[voxel][optimiser]") {
  CHECK(ValueMapOptimiser::create({.max_steps = 0}).error().code == ErrorCode::invalid_argument);
  CHECK(ValueMapOptimiser::create({.obstacle_map_gaussian_sigma = -1}).error().code == ErrorCode::invalid_argument);
  CHECK(ValueMapOptimiser::create({.pushing_skip_per_k = 0}).error().code == ErrorCode::invalid_argument);
  auto fresh = *ValueMapOptimiser::create({});
  CHECK(fresh.cost_at({0, 0, 0}).error().code == ErrorCode::invalid_argument);  // no call yet

  Maps m = open_scene(30);
  m.affordance(25, 25, 25) = 1.0;
  const PlanRequest req{.start = {2, 2, 2}, .affordance = &m.affordance, .avoidance = &m.avoidance};
  std::stop_source source;
  source.request_stop();
  CHECK(fresh.optimise(req, CallControl{.stop = source.get_token()}).error().code == ErrorCode::cancelled);
  CHECK(fresh.optimise(req, CallControl{.stop = {}, .deadline = Clock::now() - std::chrono::seconds(1)}).error().code ==
        ErrorCode::deadline_exceeded);
}

TEST_CASE("a walk cut short reports how far from the nearest target it ended (target_gap)", "[voxel][optimiser]") {
  Maps m = open_scene(30);
  m.affordance(25, 25, 25) = 1.0;
  m.affordance(25, 5, 25) = 1.0;
  const PlanRequest req{.start = {2, 2, 2}, .affordance = &m.affordance, .avoidance = &m.avoidance};
  auto cut = ValueMapOptimiser::create({.max_steps = 3})->optimise(req);
  REQUIRE(cut.ok());
  REQUIRE_FALSE(cut->reached_target);
  const VoxelIndex end = cut->raw_path.back();
  const double nearest = std::min((VoxelIndex(25, 25, 25) - end).cast<double>().norm(),
                                  (VoxelIndex(25, 5, 25) - end).cast<double>().norm());
  CHECK(cut->target_gap == Approx(nearest));
  CHECK(cut->target_gap > 10);
  auto whole = ValueMapOptimiser::create({})->optimise(req);
  REQUIRE(whole.ok());
  REQUIRE(whole->reached_target);
  CHECK(whole->target_gap == 0.0);
}

TEST_CASE("voxposer mode walks to a target in open space and reuses its workspace", "[voxel][optimiser]") {
  auto opt = *ValueMapOptimiser::create({});
  Maps m = open_scene(100);
  m.affordance(80, 20, 30) = 1.0;
  m.avoidance.fill_box({40, 40, 40}, {55, 55, 55}, 1.0);
  const PlanRequest req{.start = {10, 90, 80}, .affordance = &m.affordance, .avoidance = &m.avoidance};
  auto a = opt.optimise(req);
  REQUIRE(a.ok());
  CHECK(a->reached_target);
  CHECK(a->raw_path.front() == VoxelIndex(10, 90, 80));
  CHECK(on_target(m.affordance, a->path.back()));
  // Steps move at most h = 2 voxels per axis.
  for (std::size_t i = 1; i < a->raw_path.size(); ++i)
    CHECK((a->raw_path[i] - a->raw_path[i - 1]).cwiseAbs().maxCoeff() <= 2);
  // C is normalised: 0 at the target, 1 somewhere, and cost_at agrees with the copied map.
  VoxelGrid<double> c;
  REQUIRE(opt.copy_cost_map(c).ok());
  double lo = 1e9, hi = -1e9;
  for (double v : c.data()) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  CHECK(lo == 0.0);
  CHECK(hi == 1.0);
  CHECK(*opt.cost_at({80, 20, 30}) == 0.0);
  CHECK(*opt.cost_at({47, 47, 47}) == c(47, 47, 47));
  CHECK(*opt.target_cost_at({80, 20, 30}) == 0.0);
  CHECK(*opt.obstacle_cost_at({0, 99, 0}) < *opt.obstacle_cost_at({47, 47, 47}));

  // A second call on another grid, then the first again: identical results.
  Maps other = open_scene(40);
  other.affordance(5, 5, 5) = 1.0;
  REQUIRE(opt.optimise({.start = {30, 30, 30}, .affordance = &other.affordance}).ok());
  auto b = opt.optimise(req);
  REQUIRE(b.ok());
  CHECK(b->raw_path == a->raw_path);
  CHECK(b->path == a->path);
}

TEST_CASE("results do not depend on the thread count", "[voxel][optimiser]") {
  Maps m = open_scene(60);
  m.affordance.fill_box({5, 50, 5}, {9, 54, 9}, 1.0);
  m.avoidance.fill_box({20, 20, 20}, {35, 30, 40}, 1.0);
  m.avoidance.fill_box({40, 5, 10}, {50, 15, 20}, 1.0);
  const PlanRequest req{.start = {55, 5, 55}, .affordance = &m.affordance, .avoidance = &m.avoidance};
  auto one = *ValueMapOptimiser::create({.threads = 1});
  auto all = *ValueMapOptimiser::create({.threads = 0});
  auto a = one.optimise(req);
  auto b = all.optimise(req);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->raw_path == b->raw_path);
  CHECK(a->path == b->path);
  VoxelGrid<double> ca, cb;
  REQUIRE(one.copy_cost_map(ca).ok());
  REQUIRE(all.copy_cost_map(cb).ok());
  CHECK(std::equal(ca.data().begin(), ca.data().end(), cb.data().begin()));
}

TEST_CASE("object-centric paths stay in the start plane", "[voxel][optimiser]") {
  Maps m = open_scene(50);
  m.affordance.fill_box({40, 40, 10}, {42, 42, 10}, 1.0);
  for (auto mode : {OptimiserMode::voxposer, OptimiserMode::improved}) {
    auto opt = *ValueMapOptimiser::create({.mode = mode});
    auto r = opt.optimise({.start = {5, 5, 10}, .affordance = &m.affordance, .object_centric = true});
    REQUIRE(r.ok());
    for (const auto& v : r->raw_path) CHECK(v.z() == 10);
    for (const auto& p : r->path) CHECK(p.z() == 10.0);
    CHECK(on_target(m.affordance, r->path.back()));
  }
}

TEST_CASE("improved mode reaches a blob target directly and respects hard obstacles", "[voxel][optimiser]") {
  Maps m = open_scene(100);
  m.affordance.fill_box({10, 80, 10}, {14, 84, 14}, 1.0);  // 5^3 blob: the greedy walk wanders on its plateau
  m.avoidance.fill_box({30, 30, 0}, {45, 45, 99}, 1.0);    // a pillar across the whole height
  const PlanRequest req{.start = {89, 10, 89}, .affordance = &m.affordance, .avoidance = &m.avoidance};
  auto improved = *ValueMapOptimiser::create({.mode = OptimiserMode::improved});
  auto greedy = *ValueMapOptimiser::create({});
  auto a = improved.optimise(req);
  auto g = greedy.optimise(req);
  REQUIRE(a.ok());
  REQUIRE(g.ok());
  CHECK(a->reached_target);
  CHECK(on_target(m.affordance, a->path.back()));
  for (const auto& v : a->raw_path) CHECK(m.avoidance[v] < 0.5);
  for (const auto& p : a->path) CHECK(m.avoidance.at_rounded(p) < 0.5);
  for (std::size_t i = 1; i < a->raw_path.size(); ++i)
    CHECK((a->raw_path[i] - a->raw_path[i - 1]).cwiseAbs().maxCoeff() == 1);
  // Unit steps over ~75 voxels of Chebyshev distance: far fewer than the greedy walk's plateau wandering.
  CHECK(a->raw_path.size() < 110);
  INFO("greedy raw path " << g->raw_path.size() << ", improved " << a->raw_path.size());
  CHECK(g->raw_path.size() > a->raw_path.size() / 2);  // both produce real paths
}

TEST_CASE("improved mode reports no_path for an enclosed target", "[voxel][optimiser]") {
  Maps m = open_scene(40);
  m.affordance(20, 20, 20) = 1.0;
  m.avoidance.fill_box({15, 15, 15}, {25, 25, 25}, 1.0);
  m.avoidance.fill_box({17, 17, 17}, {23, 23, 23}, 0.0);  // hollow shell around the target
  auto opt = *ValueMapOptimiser::create({.mode = OptimiserMode::improved});
  auto r = opt.optimise({.start = {2, 2, 2}, .affordance = &m.affordance, .avoidance = &m.avoidance});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::no_path);
  // The greedy walk does not know about hard obstacles: it returns a path that does not reach the target.
  auto greedy = *ValueMapOptimiser::create({});
  auto g = greedy.optimise({.start = {2, 2, 2}, .affordance = &m.affordance, .avoidance = &m.avoidance});
  REQUIRE(g.ok());
}

namespace {

// The cheapest path cost from `start` to any target under the improved
// mode's own step cost (|step| * (1 + w * O) where O > free level, hard
// obstacles impassable), by Dijkstra over every voxel: the reference the
// coarse-to-fine search is measured against. Infinity when none exists.
double cheapest_cost(const ValueMapOptimiser& opt, const Maps& m, const VoxelIndex& start) {
  const OptimiserConfig& c = opt.config();
  const GridShape s = m.affordance.shape();
  std::vector<double> factor(s.size()), dist(s.size(), std::numeric_limits<double>::infinity());
  auto lin = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(s.ny) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(s.nz) + static_cast<std::size_t>(k);
  };
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        const double o = *opt.obstacle_cost_at({i, j, k});
        factor[lin(i, j, k)] = o > c.improved_free_obstacle_cost ? 1.0 + c.improved_cost_weight * o : 1.0;
      }
  using Entry = std::pair<double, VoxelIndex>;
  auto later = [](const Entry& a, const Entry& b) { return a.first > b.first; };
  std::vector<Entry> heap{{0.0, start}};
  dist[lin(start.x(), start.y(), start.z())] = 0.0;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    const auto [d, v] = heap.back();
    heap.pop_back();
    if (d > dist[lin(v.x(), v.y(), v.z())]) continue;
    if (m.affordance[v] == 1.0) return d;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const VoxelIndex n = v + VoxelIndex(di, dj, dk);
          if ((di | dj | dk) == 0 || !s.contains(n) || m.avoidance[n] >= c.hard_obstacle_threshold) continue;
          const double nd = d + std::sqrt(double(di * di + dj * dj + dk * dk)) * factor[lin(n.x(), n.y(), n.z())];
          if (nd < dist[lin(n.x(), n.y(), n.z())]) {
            dist[lin(n.x(), n.y(), n.z())] = nd;
            heap.emplace_back(nd, n);
            std::push_heap(heap.begin(), heap.end(), later);
          }
        }
  }
  return std::numeric_limits<double>::infinity();
}

double path_cost(const ValueMapOptimiser& opt, const std::vector<VoxelIndex>& raw) {
  const OptimiserConfig& c = opt.config();
  double cost = 0.0;
  for (std::size_t i = 1; i < raw.size(); ++i) {
    const double o = *opt.obstacle_cost_at(raw[i]);
    cost += (raw[i] - raw[i - 1]).cast<double>().norm() * (o > c.improved_free_obstacle_cost ? 1.0 + c.improved_cost_weight * o : 1.0);
  }
  return cost;
}

}  // namespace

TEST_CASE("improved mode: paths within a few percent of the cheapest on random scenes", "[voxel][optimiser]") {
  std::uint32_t seed = 12345;
  auto next = [&](int n) {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<int>((seed >> 8) % static_cast<std::uint32_t>(n));
  };
  auto opt = *ValueMapOptimiser::create({.mode = OptimiserMode::improved});
  double worst = 0.0, total = 0.0;
  int solved = 0, unsolvable = 0;
  for (int scene = 0; scene < 30; ++scene) {
    const int n = 40 + next(3) * 12;  // 40, 52, 64: 10-16 cells per axis
    Maps m = open_scene(n);
    for (int b = 0; b < 3 + next(6); ++b) {  // hard boxes, and a soft one that is only a penalty
      const VoxelIndex lo(next(n - 4), next(n - 4), next(n - 4));
      const VoxelIndex size(2 + next(n / 3), 2 + next(n / 3), 2 + next(n / 3));
      m.avoidance.fill_box(lo, (lo + size).cwiseMin(n - 1), b == 0 ? 0.3 : 1.0);
    }
    VoxelIndex start, target;
    do start = VoxelIndex(next(n), next(n), next(n)); while (m.avoidance[start] >= 0.5);
    do target = VoxelIndex(next(n), next(n), next(n)); while (m.avoidance[target] >= 0.5 || target == start);
    m.affordance[target] = 1.0;
    const PlanRequest req{.start = start, .affordance = &m.affordance, .avoidance = &m.avoidance};
    auto r = opt.optimise(req);
    const double best = cheapest_cost(opt, m, start);
    INFO("scene " << scene << " n " << n);
    if (!std::isfinite(best)) {
      REQUIRE_FALSE(r.ok());
      CHECK(r.error().code == ErrorCode::no_path);
      ++unsolvable;
      continue;
    }
    REQUIRE(r.ok());
    CHECK(r->reached_target);
    CHECK(r->raw_path.front() == start);
    for (std::size_t i = 1; i < r->raw_path.size(); ++i) {
      CHECK((r->raw_path[i] - r->raw_path[i - 1]).cwiseAbs().maxCoeff() == 1);
      CHECK(m.avoidance[r->raw_path[i]] < 0.5);
    }
    const double ratio = path_cost(opt, r->raw_path) / best;
    CHECK(ratio >= 1.0 - 1e-6);  // the reference is the cheapest: a test of the test
    CHECK(ratio <= 1.05);
    total += ratio;
    worst = std::max(worst, ratio);
    ++solved;
  }
  INFO("worst ratio " << worst << ", solved " << solved << ", unsolvable " << unsolvable);
  CHECK(solved >= 20);
  CHECK(total / solved <= 1.02);  // measured: mean 1.013, worst 1.042
}

TEST_CASE("improved mode finds a gap the coarse cells hide", "[voxel][optimiser]") {
  // A wall 8 voxels thick (two cells) across the grid. Pockets cut into it
  // leave its cells near the straight line partly free, so the coarse path
  // runs through them, but they lead nowhere; the only way through is a
  // one-voxel hole in a far corner, more than three cells from that line.
  Maps m = open_scene(64);
  m.avoidance.fill_box({0, 28, 0}, {63, 35, 63}, 1.0);
  m.avoidance.fill_box({30, 28, 30}, {33, 31, 33}, 0.0);  // pocket from one side
  m.avoidance.fill_box({30, 32, 30}, {33, 35, 33}, 0.0);  // and from the other, with no way between: see below
  m.avoidance.fill_box({30, 31, 30}, {33, 32, 33}, 1.0);  // the pockets' shared face stays solid
  m.avoidance.fill_box({2, 28, 2}, {2, 35, 2}, 0.0);      // the hole
  m.affordance(32, 60, 32) = 1.0;
  auto opt = *ValueMapOptimiser::create({.mode = OptimiserMode::improved});
  auto r = opt.optimise({.start = {32, 3, 32}, .affordance = &m.affordance, .avoidance = &m.avoidance});
  REQUIRE(r.ok());
  CHECK(r->reached_target);
  bool through_hole = false;
  for (const auto& v : r->raw_path) {
    CHECK(m.avoidance[v] < 0.5);
    through_hole = through_hole || (v.y() == 31 && v.x() == 2 && v.z() == 2);
  }
  CHECK(through_hole);
  // The same wall with the hole closed: no path at all.
  m.avoidance(2, 31, 2) = 1.0;
  auto none = opt.optimise({.start = {32, 3, 32}, .affordance = &m.affordance, .avoidance = &m.avoidance});
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().code == ErrorCode::no_path);
}

TEST_CASE("improved mode: T, O and C are there after the call", "[voxel][optimiser]") {
  Maps m = open_scene(48);
  m.affordance(40, 40, 40) = 1.0;
  m.avoidance.fill_box({20, 20, 20}, {27, 27, 27}, 1.0);
  auto opt = *ValueMapOptimiser::create({.mode = OptimiserMode::improved});
  REQUIRE(opt.optimise({.start = {4, 4, 4}, .affordance = &m.affordance, .avoidance = &m.avoidance}).ok());
  CHECK(*opt.target_cost_at({40, 40, 40}) == 0.0);
  CHECK(*opt.target_cost_at({0, 0, 0}) == Approx(1.0));  // the farthest voxel from the target
  const double inside = *opt.obstacle_cost_at({23, 23, 23}), far = *opt.obstacle_cost_at({47, 0, 47});
  CHECK(inside > 0.8);
  CHECK(inside <= 1.0);
  CHECK(far == Approx(0.0).margin(0.05));
  VoxelGrid<double> c;
  REQUIRE(opt.copy_cost_map(c).ok());
  const auto [lo, hi] = std::minmax_element(c.data().begin(), c.data().end());
  CHECK(*lo == Approx(0.0).margin(1e-12));
  CHECK(*hi == Approx(1.0));
  CHECK(c(10, 10, 10) == *opt.cost_at({10, 10, 10}));
}

TEST_CASE("optimiser config: its JSON form reads back equal and names bad paths", "[voxel][optimiser]") {
  OptimiserConfig c;
  c.mode = OptimiserMode::improved;
  c.max_steps = 42;
  c.obstacle_map_gaussian_sigma = 3.5;
  c.max_expansions = 1000;
  c.threads = 0;
  auto back = optimiser_config_from_json(to_json(c));
  REQUIRE(back);
  CHECK(back->mode == OptimiserMode::improved);
  CHECK(back->max_steps == 42);
  CHECK(back->obstacle_map_gaussian_sigma == 3.5);
  CHECK(back->max_expansions == 1000);
  CHECK(back->threads == 0);
  CHECK(to_json(*back) == to_json(c));
  // What is left out keeps its default.
  auto partial = optimiser_config_from_json(R"({"max_steps": 7})");
  REQUIRE(partial);
  CHECK(partial->max_steps == 7);
  CHECK(partial->mode == OptimiserMode::voxposer);
  CHECK(partial->target_map_weight == OptimiserConfig{}.target_map_weight);
  for (const auto& [text, path] : std::vector<std::pair<const char*, const char*>>{
           {R"({"mode": "fast"})", "$.mode"},
           {R"({"sigma": 3})", "$.sigma"},
           {R"({"max_steps": "many"})", "$.max_steps"},
           {R"([1])", "$"},
           {R"({"max_steps": )", ""}}) {
    auto r = optimiser_config_from_json(text);
    INFO(text);
    REQUIRE_FALSE(r);
    CHECK(r.error().code == ErrorCode::parse_error);
    CHECK(r.error().message.find(path) != std::string::npos);
  }
  CHECK(optimiser_config_from_json(R"({"sigma": 3})").error().message.find("obstacle_map_gaussian_sigma") !=
        std::string::npos);  // the known keys are listed
}
