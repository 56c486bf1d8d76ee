#include "ros/nodes/node_common.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace vireskill::ros {
namespace {

using nlohmann::json;

struct Bad {
  std::string message;
};

double number(const json& v, const std::string& path, double lo, double hi) {
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi)
    throw Bad{path + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"};
  return v.get<double>();
}

GripperModel gripper_from(const json& j, const std::string& path) {
  if (!j.is_object()) throw Bad{path + ": expected an object"};
  GripperModel g;
  for (const auto& [k, v] : j.items()) {
    const std::string p = path + "." + k;
    if (k == "palm_half_extents") {
      if (!v.is_array() || v.size() != 3) throw Bad{p + ": expected 3 numbers"};
      for (int i = 0; i < 3; ++i) g.palm_half_extents[i] = number(v[static_cast<std::size_t>(i)], p, 1e-4, 1.0);
    } else if (k == "finger_length") g.finger_length = number(v, p, 1e-4, 1.0);
    else if (k == "finger_thickness") g.finger_thickness = number(v, p, 1e-4, 1.0);
    else if (k == "finger_depth") g.finger_depth = number(v, p, 1e-4, 1.0);
    else if (k == "tip_depth") g.tip_depth = number(v, p, 0.0, 1.0);
    else if (k == "max_opening") g.max_opening = number(v, p, 0.0, 1.0);
    else throw Bad{p + ": unknown key"};
  }
  if (auto ok = g.validate(); !ok) throw Bad{path + ": " + ok.error().message};
  return g;
}

json gripper_json(const GripperModel& g) {
  return {{"palm_half_extents", {g.palm_half_extents.x(), g.palm_half_extents.y(), g.palm_half_extents.z()}},
          {"finger_length", g.finger_length}, {"finger_thickness", g.finger_thickness}, {"finger_depth", g.finger_depth},
          {"tip_depth", g.tip_depth}, {"max_opening", g.max_opening}};
}

}  // namespace

Result<NodeConfig> node_config_from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    return make_error(ErrorCode::parse_error, std::string("node config: ") + e.what());
  }
  if (!j.is_object()) return make_error(ErrorCode::invalid_argument, "node config: $: expected an object");
  NodeConfig c;
  try {
    for (const auto& [k, v] : j.items()) {
      const std::string p = "$." + k;
      if (k == "environment") {
        auto env = ros_environment_config_from_json(v.dump());
        if (!env) return make_error(env.error().code, "node config: $.environment: " + env.error().message);
        c.environment = std::move(*env);
      } else if (k == "executor") {
        if (!v.is_object()) throw Bad{p + ": expected an object"};
        for (const auto& [ek, ev] : v.items()) {
          const std::string ep = p + "." + ek;
          if (ek == "table_height") {
            if (ev.is_null()) c.executor.api.table_height.reset();  // the executor finds the table itself
            else c.executor.api.table_height = number(ev, ep, -10, 10);
          }
          else if (ek == "map_size") c.executor.api.map_size = static_cast<int>(number(ev, ep, 8, 400));
          else if (ek == "gripper") c.executor.collision.gripper = gripper_from(ev, ep);
          else throw Bad{ep + ": unknown key (known: table_height, map_size, gripper)"};
        }
      } else if (k == "strategy" || k == "store") {
        if (!v.is_string()) throw Bad{p + ": expected a string"};
        (k == "strategy" ? c.strategy : c.store) = v.get<std::string>();
      } else if (k == "rounds") c.rounds = static_cast<int>(number(v, p, 1, 100));
      else if (k == "iterations") c.iterations = static_cast<int>(number(v, p, 1, 1000));
      else if (k == "trials") c.trials = static_cast<int>(number(v, p, 1, 1000));
      else throw Bad{p + ": unknown key (known: environment, executor, strategy, store, rounds, iterations, trials)"};
    }
  } catch (const Bad& b) {
    return make_error(ErrorCode::invalid_argument, "node config: " + b.message);
  }
  c.executor.arm = c.environment.bridge.arm;
  return c;
}

std::string to_json(const NodeConfig& c) {
  json j;
  j["environment"] = json::parse(vireskill::ros::to_json(c.environment));
  j["executor"]["table_height"] = c.executor.api.table_height ? json(*c.executor.api.table_height) : json(nullptr);
  j["executor"]["map_size"] = c.executor.api.map_size;
  j["executor"]["gripper"] = gripper_json(c.executor.collision.gripper);
  j["strategy"] = c.strategy;
  j["store"] = c.store;
  j["rounds"] = c.rounds;
  j["iterations"] = c.iterations;
  j["trials"] = c.trials;
  return j.dump(2);
}

Result<std::string> read_text_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::io_error, "cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string argument(int argc, char** argv, const std::string& flag, bool* present) {
  if (present) *present = false;
  for (int i = 1; i < argc; ++i)
    if (argv[i] == flag) {
      if (present) *present = true;
      return i + 1 < argc ? argv[i + 1] : "";
    }
  return "";
}

}  // namespace vireskill::ros
