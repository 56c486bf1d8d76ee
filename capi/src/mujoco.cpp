// The MuJoCo world and its task suite through the C ABI (when the library is
// built with MuJoCo; otherwise every entry point says so with VSK_EUNSUPPORTED).
#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"

#if VIRESKILL_HAVE_MUJOCO
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"
#endif

namespace vireskill::capi {

#if VIRESKILL_HAVE_MUJOCO
namespace {

Result<sim::MujocoEnvironmentOptions> mujoco_options_from(const char* text) {
  sim::MujocoEnvironmentOptions o;
  auto doc = parse_optional(text);
  if (!doc) return std::move(doc).error();
  if (!*doc) return o;
  return jd::read([&]() -> Result<sim::MujocoEnvironmentOptions> {
    read_members(**doc, "$",
                 "image_width, image_height, frame_rate_hz, wrist_camera, record_perception, rendering, ground_truth_perception, "
                 "max_linear_speed, max_angular_speed, reach_tolerance, settle_time, gripper_time, collision_force, "
                 "timestep, tasks_directory, libero_directory, robot",
                 [&](const std::string& key, const json& v, const std::string& p) {
                   if (key == "image_width") o.image_width = static_cast<int>(jd::num_in(v, p, 16, 4096));
                   else if (key == "image_height") o.image_height = static_cast<int>(jd::num_in(v, p, 16, 4096));
                   else if (key == "wrist_camera") o.wrist_camera = jd::boolean(v, p);
                   else if (key == "record_perception") o.record_perception = jd::boolean(v, p);
                   else if (key == "rendering") o.rendering = jd::boolean(v, p);
                   else if (key == "ground_truth_perception") o.ground_truth_perception = jd::boolean(v, p);
                   else if (key == "tasks_directory") o.tasks_directory = jd::str(v, p);
                   else if (key == "libero_directory") o.libero_directory = jd::str(v, p);
                   else if (key == "robot") {
                     o.robot = jd::str(v, p);
                     if (o.robot != "auto" && o.robot != "floating" && o.robot != "panda")
                       jd::fail(p, "expected \"auto\", \"floating\" or \"panda\"");
                   }
                   else
                     return read_listed_number(key, v, p,
                                               {{"frame_rate_hz", &o.frame_rate_hz},
                                                {"max_linear_speed", &o.max_linear_speed},
                                                {"max_angular_speed", &o.max_angular_speed},
                                                {"reach_tolerance", &o.reach_tolerance},
                                                {"settle_time", &o.settle_time},
                                                {"gripper_time", &o.gripper_time},
                                                {"collision_force", &o.collision_force},
                                                {"timestep", &o.timestep}},
                                               0, 1e6);
                   return true;
                 });
    return o;
  }, "MuJoCo options");
}

}  // namespace
#endif

std::string mujoco_robot_option(const char* options_json) {
#if VIRESKILL_HAVE_MUJOCO
  auto o = mujoco_options_from(options_json);
  return o ? o->robot : "auto";
#else
  (void)options_json;
  return "auto";
#endif
}

bool mujoco_executor_preset(lmp::VoxelExecutorConfig& out, std::string_view robot) {
#if VIRESKILL_HAVE_MUJOCO
  out = sim::executor_config(robot);
  return true;
#else
  (void)out;
  (void)robot;
  return false;
#endif
}

}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

#if !VIRESKILL_HAVE_MUJOCO
namespace {
int no_mujoco() {
  return set_error(ErrorCode::unsupported, "this libvireskill_c was built without MuJoCo (vsk_have_mujoco() == 0)");
}
}  // namespace
#endif

extern "C" {

int vsk_have_mujoco(void) { return VIRESKILL_HAVE_MUJOCO ? 1 : 0; }

int vsk_environment_create_mujoco(vsk_environment** out, const char* options_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
#if VIRESKILL_HAVE_MUJOCO
    auto options = mujoco_options_from(options_json);
    if (!options) return set_error(options.error());
    auto env = sim::MujocoEnvironment::create(*options);
    if (!env) return set_error(env.error());
    *out = new vsk_environment{std::move(*env)};
    return VSK_OK;
#else
    (void)options_json;
    return no_mujoco();
#endif
  });
}

int vsk_mujoco_environment_factory(void* user_data, vsk_environment** out) {
  return vsk_environment_create_mujoco(out, static_cast<const char*>(user_data));
}

int vsk_mujoco_task_suite(char** out_tasks_json, const char* directory) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_tasks_json);
    *out_tasks_json = nullptr;
#if VIRESKILL_HAVE_MUJOCO
    auto defs = directory ? sim::load_task_directory(directory) : sim::load_builtin_suite();
    if (!defs) return set_error(defs.error());
    json a = json::array();
    for (const auto& d : *defs) a.push_back(jd::to_value(d.task));
    *out_tasks_json = duplicate(dump(a));
    return VSK_OK;
#else
    (void)directory;
    return no_mujoco();
#endif
  });
}

}  // extern "C"
