// vsk_collision_world, vsk_motion_planner and vsk_safety_envelope: the motion
// module for a host's own planner stack. Planners and envelopes borrow their
// world in C++; the handles share it so a host may destroy in any order.
#include "capi/src/json_forms.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

struct vsk_motion_planner {
  std::shared_ptr<vireskill::CollisionWorld> world;
  std::optional<vireskill::MotionPlanner> planner;
};
struct vsk_safety_envelope {
  std::shared_ptr<vireskill::CollisionWorld> world;  // may be null
  std::optional<vireskill::SafetyEnvelope> envelope;
};

namespace vireskill::capi {
namespace {

std::optional<double> optional_height(const json& v, const std::string& p) {
  if (v.is_null()) return std::nullopt;
  return jd::num_in(v, p, -100, 100, "metres");
}

Result<CollisionWorldOptions> world_options_from(const json& j) {
  return jd::read([&]() -> Result<CollisionWorldOptions> {
    CollisionWorldOptions o;
    bool workspace = false;
    read_members(j, "$", "workspace, table_height, voxel_size, safety_margin, table_point_tolerance, object_point_tolerance",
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
  }, "collision world options");
}

Result<MotionPlannerOptions> planner_options_from(const json& j) {
  return jd::read([&]() -> Result<MotionPlannerOptions> {
    MotionPlannerOptions o;
    read_members(j, "$", "planner, time_budget, seed, simplify, range, rotation_weight, workspace_margin, skip_blocked_via_points",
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
  }, "motion planner options");
}

void read_limits(const json& v, const std::string& p, MotionLimits& limits) {
  read_members(v, p, "max_linear_speed, max_angular_speed, max_linear_acceleration, max_angular_acceleration",
               [&](const std::string& k, const json& x, const std::string& q) {
                 if (k == "max_linear_speed") limits.max_linear_speed = jd::num(x, q);
                 else if (k == "max_angular_speed") limits.max_angular_speed = jd::num(x, q);
                 else if (k == "max_linear_acceleration") limits.max_linear_acceleration = jd::num(x, q);
                 else if (k == "max_angular_acceleration") limits.max_angular_acceleration = jd::num(x, q);
                 else return false;
                 return true;
               });
}

Result<TimeParametrisationOptions> timing_options_from(const json& j) {
  return jd::read([&]() -> Result<TimeParametrisationOptions> {
    TimeParametrisationOptions o;
    read_members(j, "$", "limits, max_sample_distance, max_sample_rotation, gripper_dwell, limit_fraction",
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
  }, "time parametrisation options");
}

Result<SafetyEnvelopeConfig> envelope_config_from(const json& j) {
  return jd::read([&]() -> Result<SafetyEnvelopeConfig> {
    SafetyEnvelopeConfig c;
    bool workspace = false;
    read_members(j, "$", "workspace, workspace_margin, table_height, table_clearance, limits, max_step_distance, max_step_rotation, limit_tolerance",
                 [&](const std::string& key, const json& v, const std::string& p) {
                   if (key == "workspace") c.workspace = jd::aabb_from(v, p), workspace = true;
                   else if (key == "workspace_margin") c.workspace_margin = jd::num_in(v, p, 0, 10, "metres");
                   else if (key == "table_height") c.table_height = optional_height(v, p);
                   else if (key == "table_clearance") c.table_clearance = jd::num_in(v, p, 0, 10, "metres");
                   else if (key == "max_step_distance") c.max_step_distance = jd::num_in(v, p, 1e-6, 100, "metres");
                   else if (key == "max_step_rotation") c.max_step_rotation = jd::num_in(v, p, 1e-6, 10, "radians");
                   else if (key == "limit_tolerance") c.limit_tolerance = jd::num_in(v, p, 0, 1);
                   else if (key == "limits") {
                     read_limits(v, p, c.limits);
                   } else return false;
                   return true;
                 });
    if (!workspace) jd::fail("$.workspace", "missing (required)");
    return c;
  }, "safety envelope config");
}

Result<Trajectory> trajectory_of(const char* text, const char* what) {
  auto doc = jd::parse(text);
  if (!doc) return std::move(doc).error();
  return jd::read([&]() -> Result<Trajectory> { return trajectory_from(*doc, "$"); }, what);
}

}  // namespace
}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_collision_world_create(vsk_collision_world** out, const char* options_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(options_json);
    auto doc = jd::parse(options_json);
    if (!doc) return set_error(doc.error());
    auto options = world_options_from(*doc);
    if (!options) return set_error(options.error());
    auto w = CollisionWorld::create(*options);
    if (!w) return set_error(w.error());
    *out = new vsk_collision_world{std::make_shared<CollisionWorld>(std::move(*w))};
    return VSK_OK;
  });
}

void vsk_collision_world_destroy(vsk_collision_world* world) { delete world; }

int vsk_collision_world_add_box(vsk_collision_world* world, const char* name, const double min[3], const double max[3]) {
  return guarded([&]() -> int {
    VSK_REQUIRE(world);
    VSK_REQUIRE(name);
    VSK_REQUIRE(min);
    VSK_REQUIRE(max);
    Aabb box;
    box.min = Eigen::Vector3d(min[0], min[1], min[2]);
    box.max = Eigen::Vector3d(max[0], max[1], max[2]);
    if (!box.valid())
      return set_error(ErrorCode::invalid_argument, "box '" + printable(name, 100) + "' is not finite with min <= max");
    if (world->world->contains(name)) {
      if (auto r = world->world->remove(name); !r) return set_error(r.error());
    }
    if (auto r = world->world->add_box(name, box); !r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_collision_world_remove(vsk_collision_world* world, const char* name) {
  return guarded([&]() -> int {
    VSK_REQUIRE(world);
    VSK_REQUIRE(name);
    if (auto r = world->world->remove(name); !r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_collision_world_allow_contact(vsk_collision_world* world, const char* name) {
  return guarded([&]() -> int {
    VSK_REQUIRE(world);
    VSK_REQUIRE(name);
    if (auto r = world->world->allow_contact(name); !r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_motion_planner_create(vsk_motion_planner** out, vsk_collision_world* world, const char* options_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(world);
    auto doc = parse_optional(options_json);
    if (!doc) return set_error(doc.error());
    MotionPlannerOptions options;
    if (*doc) {
      auto o = planner_options_from(**doc);
      if (!o) return set_error(o.error());
      options = *o;
    }
    auto handle = std::make_unique<vsk_motion_planner>();
    handle->world = world->world;
    auto p = MotionPlanner::create(*handle->world, options);
    if (!p) return set_error(p.error());
    handle->planner.emplace(std::move(*p));
    *out = handle.release();
    return VSK_OK;
  });
}

void vsk_motion_planner_destroy(vsk_motion_planner* planner) { delete planner; }

int vsk_motion_planner_plan(char** out_trajectory_json, vsk_motion_planner* planner, const char* waypoints_json,
                            vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_trajectory_json);
    *out_trajectory_json = nullptr;
    VSK_REQUIRE(planner);
    VSK_REQUIRE(waypoints_json);
    auto waypoints = trajectory_of(waypoints_json, "waypoints");
    if (!waypoints) return set_error(waypoints.error());
    auto t = planner->planner->plan(*waypoints, control_of(cancel));
    if (!t) return set_error(t.error());
    *out_trajectory_json = duplicate(dump(trajectory_value(*t)));
    return VSK_OK;
  });
}

int vsk_trajectory_time_parametrise(char** out_trajectory_json, const char* path_json, const char* options_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_trajectory_json);
    *out_trajectory_json = nullptr;
    VSK_REQUIRE(path_json);
    auto path = trajectory_of(path_json, "path");
    if (!path) return set_error(path.error());
    auto doc = parse_optional(options_json);
    if (!doc) return set_error(doc.error());
    TimeParametrisationOptions options;
    if (*doc) {
      auto o = timing_options_from(**doc);
      if (!o) return set_error(o.error());
      options = *o;
    }
    auto timed = time_parametrise(*path, options);
    if (!timed) return set_error(timed.error());
    *out_trajectory_json = duplicate(dump(trajectory_value(*timed)));
    return VSK_OK;
  });
}

int vsk_safety_envelope_create(vsk_safety_envelope** out, const char* config_json, vsk_collision_world* world) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(config_json);
    auto doc = jd::parse(config_json);
    if (!doc) return set_error(doc.error());
    auto config = envelope_config_from(*doc);
    if (!config) return set_error(config.error());
    auto handle = std::make_unique<vsk_safety_envelope>();
    if (world) handle->world = world->world;
    auto e = SafetyEnvelope::create(*config, handle->world.get());
    if (!e) return set_error(e.error());
    handle->envelope.emplace(std::move(*e));
    *out = handle.release();
    return VSK_OK;
  });
}

void vsk_safety_envelope_destroy(vsk_safety_envelope* envelope) { delete envelope; }

int vsk_safety_envelope_check(char** out_violation_json, vsk_safety_envelope* envelope, const char* trajectory_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_violation_json);
    *out_violation_json = nullptr;
    VSK_REQUIRE(envelope);
    VSK_REQUIRE(trajectory_json);
    auto t = trajectory_of(trajectory_json, "trajectory");
    if (!t) return set_error(t.error());
    if (auto v = envelope->envelope->first_violation(*t))
      *out_violation_json = duplicate(dump({{"waypoint", v->waypoint}, {"rule", v->rule}, {"detail", v->detail}}));
    return VSK_OK;
  });
}

}  // extern "C"
