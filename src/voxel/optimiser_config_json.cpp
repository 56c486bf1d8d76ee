// The optimiser config's JSON form (docs/voxel.md "Settings"), read with the
// path-precise reader every untrusted document is read with.
#include <cmath>

#include "core/json_internal.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

namespace vireskill {
namespace {

namespace jd = json_detail;
using jd::json;

// One table of the numeric settings: the reader and the writer walk the same rows.
template <class C, class F>
void for_each_setting(C& c, F&& f) {
  f("target_map_weight", c.target_map_weight);
  f("obstacle_map_weight", c.obstacle_map_weight);
  f("obstacle_map_gaussian_sigma", c.obstacle_map_gaussian_sigma);
  f("max_steps", c.max_steps);
  f("stop_threshold", c.stop_threshold);
  f("savgol_window_size", c.savgol_window_size);
  f("savgol_polyorder", c.savgol_polyorder);
  f("max_curvature", c.max_curvature);
  f("target_spacing", c.target_spacing);
  f("pushing_skip_per_k", c.pushing_skip_per_k);
  f("threads", c.threads);
  f("hard_obstacle_threshold", c.hard_obstacle_threshold);
  f("improved_cost_weight", c.improved_cost_weight);
  f("improved_free_obstacle_cost", c.improved_free_obstacle_cost);
  f("improved_waypoint_spacing", c.improved_waypoint_spacing);
  f("max_expansions", c.max_expansions);
}

}  // namespace

Result<OptimiserConfig> optimiser_config_from_json(std::string_view text) {
  return jd::read_text<OptimiserConfig>(text, "optimiser config", [](const json& doc) {
    const json& j = jd::object(doc, "$");
    OptimiserConfig c;
    std::string known = "mode";
    for_each_setting(c, [&](const char* name, auto&) { known += std::string(", ") + name; });
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& key = it.key();
      const std::string p = jd::member_path("$", key);
      if (key == "$comment") continue;
      if (key == "mode") {
        const std::string m = jd::str(*it, p);
        if (m == "voxposer") c.mode = OptimiserMode::voxposer;
        else if (m == "improved") c.mode = OptimiserMode::improved;
        else jd::fail(p, "expected \"voxposer\" or \"improved\"");
        continue;
      }
      bool found = false;
      for_each_setting(c, [&](const char* name, auto& field) {
        if (found || key != name) return;
        found = true;
        using T = std::decay_t<decltype(field)>;
        if constexpr (std::is_floating_point_v<T>) field = jd::num(*it, p);
        else if constexpr (std::is_same_v<T, long>) field = static_cast<long>(jd::num_in(*it, p, 0, 1e15));
        else field = static_cast<T>(jd::num_in(*it, p, -1e9, 1e9));
      });
      if (!found) jd::fail(p, "unknown key (known here: " + known + ")");
    }
    return c;
  });
}

std::string to_json(const OptimiserConfig& config) {
  json j = {{"mode", config.mode == OptimiserMode::voxposer ? "voxposer" : "improved"}};
  OptimiserConfig c = config;
  for_each_setting(c, [&](const char* name, auto& field) { j[name] = field; });
  return jd::dump(j);
}

}  // namespace vireskill
