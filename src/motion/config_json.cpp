// The JSON forms of the motion module's configs (docs/motion.md "JSON
// forms"), read with the path-precise reader every untrusted document is
// read with. The C ABI's vsk_collision_world_create, vsk_motion_planner_create,
// vsk_trajectory_time_parametrise and vsk_safety_envelope_create read them.
#include "core/json_internal.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

namespace vireskill {
namespace {

namespace jd = json_detail;
using jd::json;

std::optional<double> optional_height(const json& v, const std::string& p) {
  if (v.is_null()) return std::nullopt;
  return jd::num_in(v, p, -100, 100, "metres");
}

json height_value(const std::optional<double>& h) { return h ? json(*h) : json(nullptr); }

void read_limits(const json& v, const std::string& p, MotionLimits& limits) {
  jd::read_members(v, p, "max_linear_speed, max_angular_speed, max_linear_acceleration, max_angular_acceleration",
                   [&](const std::string& k, const json& x, const std::string& q) {
                     if (k == "max_linear_speed") limits.max_linear_speed = jd::num(x, q);
                     else if (k == "max_angular_speed") limits.max_angular_speed = jd::num(x, q);
                     else if (k == "max_linear_acceleration") limits.max_linear_acceleration = jd::num(x, q);
                     else if (k == "max_angular_acceleration") limits.max_angular_acceleration = jd::num(x, q);
                     else return false;
                     return true;
                   });
}

json limits_value(const MotionLimits& l) {
  return {{"max_linear_speed", l.max_linear_speed},
          {"max_angular_speed", l.max_angular_speed},
          {"max_linear_acceleration", l.max_linear_acceleration},
          {"max_angular_acceleration", l.max_angular_acceleration}};
}

}  // namespace

Result<CollisionWorldOptions> collision_world_options_from_json(std::string_view text) {
  return jd::read_text<CollisionWorldOptions>(text, "collision world options", [](const json& j) {
    CollisionWorldOptions o;
    bool workspace = false;
    jd::read_members(j, "$", "workspace, table_height, voxel_size, safety_margin, table_point_tolerance, object_point_tolerance",
                     [&](const std::string& key, const json& v, const std::string& p) {
                       if (key == "workspace") o.workspace = jd::aabb_from(v, p), workspace = true;
                       else if (key == "table_height") o.table_height = optional_height(v, p);
                       else if (key == "voxel_size") o.voxel_size = jd::num_in(v, p, 1e-4, 1, "metres");
                       else if (key == "safety_margin") o.safety_margin = jd::num_in(v, p, 1e-6, 1, "metres");
                       else if (key == "table_point_tolerance") o.table_point_tolerance = jd::num_in(v, p, 0, 1, "metres");
                       else if (key == "object_point_tolerance") o.object_point_tolerance = jd::num_in(v, p, 0, 1, "metres");
                       else return false;
                       return true;
                     });
    if (!workspace) jd::fail("$.workspace", "missing (required)");
    return o;
  });
}

std::string to_json(const CollisionWorldOptions& o) {
  return jd::dump({{"workspace", jd::aabb_to_value(o.workspace)},
                   {"table_height", height_value(o.table_height)},
                   {"voxel_size", o.voxel_size},
                   {"safety_margin", o.safety_margin},
                   {"table_point_tolerance", o.table_point_tolerance},
                   {"object_point_tolerance", o.object_point_tolerance}});
}

Result<MotionPlannerOptions> motion_planner_options_from_json(std::string_view text) {
  return jd::read_text<MotionPlannerOptions>(text, "motion planner options", [](const json& j) {
    MotionPlannerOptions o;
    jd::read_members(j, "$", "planner, time_budget, seed, simplify, range, rotation_weight, workspace_margin, skip_blocked_via_points",
                     [&](const std::string& key, const json& v, const std::string& p) {
                       if (key == "planner") o.planner = jd::str(v, p);
                       else if (key == "time_budget") o.time_budget = jd::num_in(v, p, 1e-3, 3600, "seconds");
                       else if (key == "seed") o.seed = static_cast<std::uint64_t>(jd::num_in(v, p, 0, 9.0e15));
                       else if (key == "simplify") o.simplify = jd::boolean(v, p);
                       else if (key == "range") o.range = jd::num_in(v, p, 0, 100, "metres");
                       else if (key == "rotation_weight") o.rotation_weight = jd::num_in(v, p, 0, 100);
                       else if (key == "workspace_margin") o.workspace_margin = jd::num_in(v, p, 0, 10, "metres");
                       else if (key == "skip_blocked_via_points") o.skip_blocked_via_points = jd::boolean(v, p);
                       else return false;
                       return true;
                     });
    return o;
  });
}

std::string to_json(const MotionPlannerOptions& o) {
  return jd::dump({{"planner", o.planner},
                   {"time_budget", o.time_budget},
                   {"seed", o.seed},
                   {"simplify", o.simplify},
                   {"range", o.range},
                   {"rotation_weight", o.rotation_weight},
                   {"workspace_margin", o.workspace_margin},
                   {"skip_blocked_via_points", o.skip_blocked_via_points}});
}

Result<TimeParametrisationOptions> time_parametrisation_options_from_json(std::string_view text) {
  return jd::read_text<TimeParametrisationOptions>(text, "time parametrisation options", [](const json& j) {
    TimeParametrisationOptions o;
    jd::read_members(j, "$", "limits, max_sample_distance, max_sample_rotation, gripper_dwell, limit_fraction",
                     [&](const std::string& key, const json& v, const std::string& p) {
                       if (key == "limits") read_limits(v, p, o.limits);
                       else if (key == "max_sample_distance") o.max_sample_distance = jd::num_in(v, p, 1e-5, 10, "metres");
                       else if (key == "max_sample_rotation") o.max_sample_rotation = jd::num_in(v, p, 1e-5, 10, "radians");
                       else if (key == "gripper_dwell") o.gripper_dwell = jd::num_in(v, p, 0, 100, "seconds");
                       else if (key == "limit_fraction") o.limit_fraction = jd::num_in(v, p, 1e-3, 1);
                       else return false;
                       return true;
                     });
    return o;
  });
}

std::string to_json(const TimeParametrisationOptions& o) {
  return jd::dump({{"limits", limits_value(o.limits)},
                   {"max_sample_distance", o.max_sample_distance},
                   {"max_sample_rotation", o.max_sample_rotation},
                   {"gripper_dwell", o.gripper_dwell},
                   {"limit_fraction", o.limit_fraction}});
}

Result<SafetyEnvelopeConfig> safety_envelope_config_from_json(std::string_view text) {
  return jd::read_text<SafetyEnvelopeConfig>(text, "safety envelope config", [](const json& j) {
    SafetyEnvelopeConfig c;
    bool workspace = false;
    jd::read_members(j, "$", "workspace, workspace_margin, table_height, table_clearance, limits, max_step_distance, max_step_rotation, limit_tolerance",
                     [&](const std::string& key, const json& v, const std::string& p) {
                       if (key == "workspace") c.workspace = jd::aabb_from(v, p), workspace = true;
                       else if (key == "workspace_margin") c.workspace_margin = jd::num_in(v, p, 0, 10, "metres");
                       else if (key == "table_height") c.table_height = optional_height(v, p);
                       else if (key == "table_clearance") c.table_clearance = jd::num_in(v, p, 0, 10, "metres");
                       else if (key == "max_step_distance") c.max_step_distance = jd::num_in(v, p, 1e-6, 100, "metres");
                       else if (key == "max_step_rotation") c.max_step_rotation = jd::num_in(v, p, 1e-6, 10, "radians");
                       else if (key == "limit_tolerance") c.limit_tolerance = jd::num_in(v, p, 0, 1);
                       else if (key == "limits") read_limits(v, p, c.limits);
                       else return false;
                       return true;
                     });
    if (!workspace) jd::fail("$.workspace", "missing (required)");
    return c;
  });
}

std::string to_json(const SafetyEnvelopeConfig& c) {
  return jd::dump({{"workspace", jd::aabb_to_value(c.workspace)},
                   {"workspace_margin", c.workspace_margin},
                   {"table_height", height_value(c.table_height)},
                   {"table_clearance", c.table_clearance},
                   {"limits", limits_value(c.limits)},
                   {"max_step_distance", c.max_step_distance},
                   {"max_step_rotation", c.max_step_rotation},
                   {"limit_tolerance", c.limit_tolerance}});
}

}  // namespace vireskill
