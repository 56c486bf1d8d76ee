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
    auto options = collision_world_options_from_json(options_json);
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
    MotionPlannerOptions options;
    if (options_json) {
      auto o = motion_planner_options_from_json(options_json);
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
    TimeParametrisationOptions options;
    if (options_json) {
      auto o = time_parametrisation_options_from_json(options_json);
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
    auto config = safety_envelope_config_from_json(config_json);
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
