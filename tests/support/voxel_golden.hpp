#pragma once
// Loader for VoxPoser golden planner cases (tests/data/voxposer_planner_cases.json),
// shared by the golden test and the voxel benchmark. Header-only; test code only.

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill::testing_golden {

struct VoxelBox {
  VoxelIndex lo, hi;  // inclusive
};

struct CostSample {
  VoxelIndex voxel;
  double cost, target, obstacle;
};

struct GoldenCase {
  int seed = 0;
  int map_size = 0;
  VoxelIndex start;
  std::vector<VoxelBox> target_boxes, obstacle_boxes;
  bool object_centric = false;
  std::vector<VoxelIndex> raw_path;
  std::vector<Eigen::Vector3d> path;
  std::vector<CostSample> samples;
};

/// The golden file: $VIRESKILL_GOLDEN_VOXEL if set, else the copy in tests/data.
inline std::string golden_path(const std::string& data_dir) {
  if (const char* env = std::getenv("VIRESKILL_GOLDEN_VOXEL"); env && *env) return env;
  return data_dir + "/voxposer_planner_cases.json";
}

inline VoxelIndex to_voxel(const nlohmann::json& j) {
  return VoxelIndex(static_cast<int>(j.at(0).get<double>()), static_cast<int>(j.at(1).get<double>()),
                    static_cast<int>(j.at(2).get<double>()));
}

/// Parses the file; throws (test code) on malformed input.
inline std::vector<GoldenCase> load_golden_cases(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open golden file " + file);
  std::stringstream ss;
  ss << in.rdbuf();
  const auto doc = nlohmann::json::parse(ss.str());
  std::vector<GoldenCase> cases;
  for (const auto& c : doc.at("cases")) {
    GoldenCase g;
    const auto& i = c.at("input");
    g.seed = i.value("seed", 0);
    g.map_size = i.at("map_size").get<int>();
    g.start = to_voxel(i.at("start"));
    for (const auto& b : i.at("target_boxes")) g.target_boxes.push_back({to_voxel(b.at(0)), to_voxel(b.at(1))});
    for (const auto& b : i.at("obstacle_boxes")) g.obstacle_boxes.push_back({to_voxel(b.at(0)), to_voxel(b.at(1))});
    g.object_centric = i.at("object_centric").get<bool>();
    const auto& e = c.at("expected");
    for (const auto& p : e.at("raw_path")) g.raw_path.push_back(to_voxel(p));
    for (const auto& p : e.at("path"))
      g.path.emplace_back(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>());
    for (const auto& s : e.at("costmap_samples"))
      g.samples.push_back({VoxelIndex(s.at(0).get<int>(), s.at(1).get<int>(), s.at(2).get<int>()), s.at(3).get<double>(),
                           s.at(4).get<double>(), s.at(5).get<double>()});
    cases.push_back(std::move(g));
  }
  return cases;
}

/// The case's affordance and avoidance maps: zero maps with the boxes set to 1.
inline void build_maps(const GoldenCase& g, VoxelGrid<double>& affordance, VoxelGrid<double>& avoidance) {
  const auto shape = GridShape::cube(g.map_size);
  (void)affordance.reshape(shape, 0.0);
  (void)avoidance.reshape(shape, 0.0);
  for (const auto& b : g.target_boxes) affordance.fill_box(b.lo, b.hi, 1.0);
  for (const auto& b : g.obstacle_boxes) avoidance.fill_box(b.lo, b.hi, 1.0);
}

}  // namespace vireskill::testing_golden
