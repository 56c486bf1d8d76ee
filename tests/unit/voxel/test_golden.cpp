// Fidelity of the voxposer mode against outputs of the original
// PathPlanner.optimize (numpy 1.24 / scipy 1.10). VIRESKILL_GOLDEN_VOXEL
// overrides the file, so other files of the same format can be checked.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>

#include "support/voxel_golden.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

using namespace vireskill;
using namespace vireskill::testing_golden;

namespace {
std::string fmt(const VoxelIndex& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}
}  // namespace

TEST_CASE("voxposer mode reproduces every golden case", "[voxel][golden]") {
  const auto file = golden_path(VIRESKILL_TEST_DATA_DIR);
  const auto cases = load_golden_cases(file);
  REQUIRE_FALSE(cases.empty());
  auto opt = ValueMapOptimiser::create({});
  REQUIRE(opt.ok());
  VoxelGrid<double> affordance, avoidance;
  int failures = 0;
  for (const auto& g : cases) {
    INFO("golden file " << file << ", case seed " << g.seed << " (map " << g.map_size << ")");
    build_maps(g, affordance, avoidance);
    const PlanRequest req{.start = g.start, .affordance = &affordance, .avoidance = &avoidance,
                          .object_centric = g.object_centric};
    auto result = opt->optimise(req);
    REQUIRE(result.ok());

    // Cost samples first: a path mismatch is usually explained by them.
    double worst_cost = 0.0;
    for (const auto& s : g.samples) {
      worst_cost = std::max(worst_cost, std::abs(*opt->cost_at(s.voxel) - s.cost));
      worst_cost = std::max(worst_cost, std::abs(*opt->target_cost_at(s.voxel) - s.target));
      worst_cost = std::max(worst_cost, std::abs(*opt->obstacle_cost_at(s.voxel) - s.obstacle));
    }
    CHECK(worst_cost <= 1e-9);

    const auto& raw = result->raw_path;
    std::size_t first_diff = 0;
    while (first_diff < raw.size() && first_diff < g.raw_path.size() && raw[first_diff] == g.raw_path[first_diff])
      ++first_diff;
    const bool raw_ok = raw.size() == g.raw_path.size() && first_diff == raw.size();
    if (!raw_ok) {
      ++failures;
      UNSCOPED_INFO("seed " << g.seed << ": raw path differs at step " << first_diff << " of " << g.raw_path.size()
                            << " (ours " << raw.size() << " voxels): expected "
                            << (first_diff < g.raw_path.size() ? fmt(g.raw_path[first_diff]) : "<end>") << ", got "
                            << (first_diff < raw.size() ? fmt(raw[first_diff]) : "<end>"));
    }
    CHECK(raw_ok);
    if (!raw_ok) continue;

    REQUIRE(result->path.size() == g.path.size());
    double worst_path = 0.0;
    for (std::size_t i = 0; i < g.path.size(); ++i)
      worst_path = std::max(worst_path, (result->path[i] - g.path[i]).cwiseAbs().maxCoeff());
    CHECK(worst_path <= 1e-6);
  }
  CHECK(failures == 0);
}
