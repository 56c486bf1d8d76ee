// The JSON forms shared by the C ABI's areas.
#include "capi/src/json_forms.hpp"

namespace vireskill::capi {

json trajectory_value(const Trajectory& t) {
  json w = json::array();
  for (const auto& p : t.waypoints)
    w.push_back({{"pose", jd::pose_to_value(p.pose)},
                 {"gripper", p.gripper},
                 {"speed_scale", p.speed_scale},
                 {"time_from_start", p.time_from_start}});
  return {{"waypoints", w}};
}

Trajectory trajectory_from(const json& j, const std::string& path) {
  Trajectory t;
  jd::object(j, path);
  const std::string wp = jd::member_path(path, "waypoints");
  const json& a = jd::array(jd::field(j, "waypoints", path), wp);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = jd::element_path(wp, i);
    jd::object(a[i], p);
    Waypoint w;
    w.pose = jd::pose_from(jd::field(a[i], "pose", p), jd::member_path(p, "pose"));
    if (const json* g = jd::optional_field(a[i], "gripper")) w.gripper = jd::num_in(*g, jd::member_path(p, "gripper"), 0, 1);
    if (const json* s = jd::optional_field(a[i], "speed_scale")) {
      w.speed_scale = jd::num_in(*s, jd::member_path(p, "speed_scale"), 0, 1);
      if (w.speed_scale <= 0) jd::fail(jd::member_path(p, "speed_scale"), "must be > 0");
    }
    if (const json* s = jd::optional_field(a[i], "time_from_start"))
      w.time_from_start = jd::num_in(*s, jd::member_path(p, "time_from_start"), 0, 1e6, "seconds");
    t.waypoints.push_back(w);
  }
  return t;
}

Result<std::optional<json>> parse_optional(const char* text) {
  if (!text) return std::optional<json>();
  auto j = jd::parse(text);
  if (!j) return std::move(j).error();
  return std::optional<json>(std::move(*j));
}

bool read_listed_number(const std::string& key, const json& value, const std::string& path,
                        std::initializer_list<std::pair<const char*, double*>> fields, double lo, double hi) {
  for (const auto& [name, field] : fields)
    if (key == name) {
      *field = jd::num_in(value, path, lo, hi);
      return true;
    }
  return false;
}

}  // namespace vireskill::capi
