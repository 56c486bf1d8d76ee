#pragma once
// Private: the JSON forms the C ABI shares between its areas (trajectories,
// option objects) and the small helpers that read a caller's JSON argument.

#include <functional>
#include <initializer_list>
#include <optional>
#include <string>

#include "capi/src/internal.hpp"
#include "core/json_internal.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"

namespace vireskill::capi {

namespace jd = ::vireskill::json_detail;
using jd::json;

/// Compact text; invalid UTF-8 from a host is replaced, never thrown on.
using json_detail::dump;

/// {"waypoints": [{"pose", "gripper", "speed_scale", "time_from_start"}...]}
json trajectory_value(const Trajectory& t);
/// The same form; gripper in [0, 1], speed_scale in (0, 1], time_from_start optional.
Trajectory trajectory_from(const json& j, const std::string& path);

/// NULL -> nullopt; otherwise the parsed document or a parse_error.
Result<std::optional<json>> parse_optional(const char* text);

/// The path-precise member reader (core/json_internal.hpp).
using jd::read_members;

/// One named number of an options object: when `key` is one of `fields`'
/// names, reads `value` (within [lo, hi]) into that field and returns true.
bool read_listed_number(const std::string& key, const json& value, const std::string& path,
                        std::initializer_list<std::pair<const char*, double*>> fields, double lo, double hi);

/// The MuJoCo world's executor settings (its table height, its gripper and,
/// for "panda" or "auto", the arm: sim::executor_config); false, leaving
/// `out` alone, in a build without MuJoCo.
bool mujoco_executor_preset(lmp::VoxelExecutorConfig& out, std::string_view robot = "auto");
/// The "robot" of a MuJoCo options JSON ("auto" when absent or unreadable:
/// the world reports a bad document itself when it is made).
std::string mujoco_robot_option(const char* options_json);

/// A model config from JSON (validated), or from the environment for NULL.
Result<ModelConfig> model_config_of(const char* config_json);
/// The OpenAI-compatible endpoint of such a config (makes no call).
Result<std::shared_ptr<OpenAiEndpoint>> endpoint_of(const char* config_json);

}  // namespace vireskill::capi
