// The ROS environment's configuration: checks and its JSON form.
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "vireskill/ros/ros_environment.hpp"

namespace vireskill::ros {
namespace {

using nlohmann::json;

struct ReadError {
  std::string message;
};

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw ReadError{path + ": " + why}; }

/// Calls `read(key, value, path)` for each member of object `j`, refusing unknown keys.
template <class Read>
void members(const json& j, const std::string& path, const std::set<std::string>& known, Read read) {
  if (!j.is_object()) fail(path, "expected an object");
  for (const auto& [key, value] : j.items()) {
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(path + "." + key, "unknown key (known: " + list + ")");
    }
    read(key, value, path + "." + key);
  }
}

double number(const json& v, const std::string& path, double lo, double hi) {
  if (!v.is_number()) fail(path, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < lo || d > hi) fail(path, "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return d;
}

std::string text(const json& v, const std::string& path) {
  if (!v.is_string()) fail(path, "expected a string");
  return v.get<std::string>();
}

std::vector<std::string> texts(const json& v, const std::string& path) {
  if (!v.is_array()) fail(path, "expected an array of strings");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(text(v[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<double> numbers(const json& v, const std::string& path, std::size_t n) {
  if (!v.is_array() || v.size() != n) fail(path, "expected an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(number(v[i], path + "[" + std::to_string(i) + "]", -1e6, 1e6));
  return out;
}

RosCamera read_camera(const json& j, const std::string& path) {
  RosCamera c;
  members(j, path, {"name", "rgb", "depth", "camera_info", "masks", "labels", "optical_frame"}, [&](const std::string& k, const json& v, const std::string& p) {
    std::string* field = k == "name" ? &c.name : k == "rgb" ? &c.rgb : k == "depth" ? &c.depth : k == "camera_info" ? &c.camera_info
                       : k == "masks" ? &c.masks : k == "labels" ? &c.labels : &c.optical_frame;
    *field = text(v, p);
  });
  return c;
}

RosLinkConfig read_link(const json& j, const std::string& path) {
  RosLinkConfig c;
  members(j, path,
          {"node_name", "world_frame", "tool_frame", "tool_rotation", "cameras", "joint_states", "gripper_joints", "gripper_max_opening",
           "trajectory_action", "tool_target_topic", "gripper_action", "gripper_max_effort", "reset_service", "goal_service",
           "base_frame", "sync_tolerance", "connect_timeout"},
          [&](const std::string& k, const json& v, const std::string& p) {
            if (k == "node_name") c.node_name = text(v, p);
            else if (k == "world_frame") c.world_frame = text(v, p);
            else if (k == "tool_frame") c.tool_frame = text(v, p);
            else if (k == "tool_rotation") c.tool_rotation = numbers(v, p, 4);
            else if (k == "cameras") {
              if (!v.is_array()) fail(p, "expected an array of cameras");
              c.cameras.clear();
              for (std::size_t i = 0; i < v.size(); ++i) c.cameras.push_back(read_camera(v[i], p + "[" + std::to_string(i) + "]"));
            } else if (k == "joint_states") c.joint_states = text(v, p);
            else if (k == "gripper_joints") c.gripper_joints = texts(v, p);
            else if (k == "gripper_max_opening") c.gripper_max_opening = number(v, p, 1e-4, 1.0);
            else if (k == "trajectory_action") c.trajectory_action = text(v, p);
            else if (k == "tool_target_topic") c.tool_target_topic = text(v, p);
            else if (k == "gripper_action") c.gripper_action = text(v, p);
            else if (k == "gripper_max_effort") c.gripper_max_effort = number(v, p, 0.0, 1e4);
            else if (k == "reset_service") c.reset_service = text(v, p);
            else if (k == "goal_service") c.goal_service = text(v, p);
            else if (k == "base_frame") c.base_frame = text(v, p);
            else if (k == "sync_tolerance") c.sync_tolerance = number(v, p, 0.0, 10.0);
            else c.connect_timeout = number(v, p, 0.0, 600.0);
          });
  return c;
}

Pose read_pose(const json& j, const std::string& path) {
  Pose pose;
  members(j, path, {"position", "orientation"}, [&](const std::string& k, const json& v, const std::string& p) {
    const auto n = numbers(v, p, k == "position" ? 3 : 4);
    if (k == "position") pose.position = Eigen::Vector3d(n[0], n[1], n[2]);
    else pose.orientation = Eigen::Quaterniond(n[3], n[0], n[1], n[2]);
  });
  return pose;
}

std::shared_ptr<const RobotModel> read_arm(const json& v, const std::string& path) {
  if (v.is_null()) return nullptr;
  if (v.is_string()) {
    if (v.get<std::string>() != "panda") fail(path, "expected \"panda\" or {\"urdf\", \"base_link\", \"tip_link\"}");
    return std::make_shared<const RobotModel>(RobotModel::panda());
  }
  std::string urdf, base, tip;
  members(v, path, {"urdf", "base_link", "tip_link"}, [&](const std::string& k, const json& x, const std::string& p) {
    (k == "urdf" ? urdf : k == "base_link" ? base : tip) = text(x, p);
  });
  if (urdf.empty() || base.empty() || tip.empty()) fail(path, "needs \"urdf\", \"base_link\" and \"tip_link\"");
  auto model = RobotModel::from_urdf_file(urdf, base, tip);
  if (!model) fail(path, model.error().message);
  return std::make_shared<const RobotModel>(std::move(*model));
}

bridge::BridgeOptions read_bridge(const json& j, const std::string& path) {
  bridge::BridgeOptions o;
  members(j, path,
          {"object_names", "workspace", "arm", "arm_base", "joint_names", "max_data_age", "motion_timeout", "gripper_timeout",
           "max_linear_speed", "max_angular_speed", "reach_tolerance", "max_frames", "perception"},
          [&](const std::string& k, const json& v, const std::string& p) {
            if (k == "object_names") o.object_names = texts(v, p);
            else if (k == "workspace") {
              const auto n = numbers(v, p, 6);
              o.workspace = Aabb{Eigen::Vector3d(n[0], n[1], n[2]), Eigen::Vector3d(n[3], n[4], n[5])};
            } else if (k == "arm") o.arm = read_arm(v, p);
            else if (k == "arm_base") o.arm_base = read_pose(v, p);
            else if (k == "joint_names") o.joint_names = texts(v, p);
            else if (k == "max_data_age") o.max_data_age = number(v, p, 1e-3, 60.0);
            else if (k == "motion_timeout") o.motion_timeout = number(v, p, 1e-3, 3600.0);
            else if (k == "gripper_timeout") o.gripper_timeout = number(v, p, 1e-3, 600.0);
            else if (k == "max_linear_speed") o.max_linear_speed = number(v, p, 1e-3, 10.0);
            else if (k == "max_angular_speed") o.max_angular_speed = number(v, p, 1e-3, 50.0);
            else if (k == "reach_tolerance") o.reach_tolerance = number(v, p, 1e-4, 1.0);
            else if (k == "max_frames") o.max_frames = static_cast<std::size_t>(number(v, p, 0, 1e6));
            else {
              if (!v.is_boolean()) fail(p, "expected true or false");
              o.perception = v.get<bool>();
            }
          });
  return o;
}

json pose_json(const Pose& p) {
  const auto& q = p.orientation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}}, {"orientation", {q.x(), q.y(), q.z(), q.w()}}};
}

}  // namespace

Result<void> validate(const RosLinkConfig& c) {
  auto bad = [](const std::string& field, const std::string& why) {
    return make_error(ErrorCode::invalid_argument, "ros: link." + field + " " + why);
  };
  if (c.node_name.empty()) return bad("node_name", "must not be empty");
  if (c.world_frame.empty()) return bad("world_frame", "must not be empty");
  if (c.tool_frame.empty()) return bad("tool_frame", "must not be empty");
  if (c.joint_states.empty()) return bad("joint_states", "must not be empty");
  if (c.tool_rotation.size() != 4) return bad("tool_rotation", "must be a quaternion [x, y, z, w]");
  double n2 = 0.0;
  for (double v : c.tool_rotation) n2 += v * v;
  if (!std::isfinite(n2) || std::abs(std::sqrt(n2) - 1.0) > 1e-3) return bad("tool_rotation", "must be a unit quaternion");
  if (c.cameras.empty()) return bad("cameras", "must name at least one camera");
  std::set<std::string> names;
  for (const auto& cam : c.cameras) {
    if (cam.name.empty()) return bad("cameras", "has a camera without a name");
    if (!names.insert(cam.name).second) return bad("cameras", "names '" + cam.name + "' twice");
  }
  if (!(c.gripper_max_opening > 0)) return bad("gripper_max_opening", "must be > 0");
  if (!(c.sync_tolerance >= 0) || !std::isfinite(c.sync_tolerance)) return bad("sync_tolerance", "must be finite and >= 0");
  if (!(c.connect_timeout > 0) || !std::isfinite(c.connect_timeout)) return bad("connect_timeout", "must be finite and > 0");
  if (c.trajectory_action.empty() && c.tool_target_topic.empty())
    return bad("trajectory_action", "and link.tool_target_topic are both empty: nothing can move the robot");
  return {};
}

Result<RosEnvironmentConfig> ros_environment_config_from_json(std::string_view text_in) {
  json j;
  try {
    j = json::parse(text_in);
  } catch (const json::exception& e) {
    return make_error(ErrorCode::parse_error, std::string("ros config: ") + e.what());
  }
  try {
    RosEnvironmentConfig c;
    members(j, "$", {"link", "bridge"}, [&](const std::string& k, const json& v, const std::string& p) {
      if (k == "link") c.link = read_link(v, p);
      else c.bridge = read_bridge(v, p);
    });
    if (auto ok = validate(c.link); !ok) return ok.error();
    if (auto ok = bridge::validate(c.bridge); !ok) return ok.error();
    return c;
  } catch (const ReadError& e) {
    return make_error(ErrorCode::invalid_argument, "ros config: " + e.message);
  }
}

std::string to_json(const RosEnvironmentConfig& c) {
  json cams = json::array();
  for (const auto& cam : c.link.cameras)
    cams.push_back({{"name", cam.name}, {"rgb", cam.rgb}, {"depth", cam.depth}, {"camera_info", cam.camera_info},
                    {"masks", cam.masks}, {"labels", cam.labels}, {"optical_frame", cam.optical_frame}});
  const auto& l = c.link;
  json link = {{"node_name", l.node_name}, {"world_frame", l.world_frame}, {"tool_frame", l.tool_frame},
               {"tool_rotation", l.tool_rotation}, {"cameras", cams}, {"joint_states", l.joint_states},
               {"gripper_joints", l.gripper_joints}, {"gripper_max_opening", l.gripper_max_opening},
               {"trajectory_action", l.trajectory_action}, {"tool_target_topic", l.tool_target_topic},
               {"gripper_action", l.gripper_action}, {"gripper_max_effort", l.gripper_max_effort},
               {"reset_service", l.reset_service}, {"goal_service", l.goal_service}, {"base_frame", l.base_frame},
               {"sync_tolerance", l.sync_tolerance}, {"connect_timeout", l.connect_timeout}};
  const auto& b = c.bridge;
  json bridge = {{"object_names", b.object_names},
                 {"workspace", {b.workspace.min.x(), b.workspace.min.y(), b.workspace.min.z(), b.workspace.max.x(), b.workspace.max.y(), b.workspace.max.z()}},
                 {"arm_base", pose_json(b.arm_base)}, {"joint_names", b.joint_names},
                 {"max_data_age", b.max_data_age}, {"motion_timeout", b.motion_timeout}, {"gripper_timeout", b.gripper_timeout},
                 {"max_linear_speed", b.max_linear_speed}, {"max_angular_speed", b.max_angular_speed},
                 {"reach_tolerance", b.reach_tolerance}, {"max_frames", b.max_frames}, {"perception", b.perception}};
  // A URDF arm is its file's: the document names only the built-in Panda.
  bridge["arm"] = b.arm && b.arm->name() == RobotModel::panda().name() ? json("panda") : json(nullptr);
  return json{{"link", link}, {"bridge", bridge}}.dump(2);
}

Result<std::unique_ptr<bridge::BridgeEnvironment>> make_ros_environment(const RosEnvironmentConfig& config,
                                                                          std::shared_ptr<RosLink>* link_out) {
  auto link = RosLink::create(config.link);
  if (!link) return link.error();
  auto env = bridge::BridgeEnvironment::create(*link, config.bridge);
  if (!env) return env.error();
  if (link_out) *link_out = *link;
  return env;
}

}  // namespace vireskill::ros
