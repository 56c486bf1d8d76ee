// vsk_environment: a host's world behind the C++ Environment interface.
#include <mutex>
#include <vector>

#include "capi/src/json_forms.hpp"
#include "core/json_internal.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::capi {
namespace {

const char* kOutcomes[] = {"reached", "stalled", "collided"};

PointCloud points_from(const json& j, const std::string& path) {
  PointCloud c;
  const json& a = jd::array(j, path);
  for (std::size_t i = 0; i < a.size(); ++i) c.points.push_back(jd::vec3(a[i], jd::element_path(path, i)));
  return c;
}

/// The C++ Environment over a host vtable. Every callback failure becomes
/// a `user` error carrying the host's code and message.
class HostEnvironment final : public Environment {
 public:
  explicit HostEnvironment(const vsk_environment_vtable& v) : v_(v) {}
  ~HostEnvironment() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }

  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override {
    const char* out = nullptr;
    if (int rc = v_.reset(v_.user_data, to_json(task).c_str(), seed, &out)) return host_error("reset", rc);
    auto info = read_json<SceneInfo>("reset", out, [](const json& j) {
      SceneInfo s;
      const json& names = jd::array(jd::field(j, "object_names", "$"), "$.object_names");
      for (std::size_t i = 0; i < names.size(); ++i) s.object_names.push_back(jd::str(names[i], jd::element_path("$.object_names", i)));
      s.workspace = jd::aabb_from(jd::field(j, "workspace", "$"), "$.workspace");
      if (!s.workspace.valid()) jd::fail("$.workspace", "min must not exceed max");
      return s;
    });
    if (info) scene_ = *info;
    return info;
  }
  [[nodiscard]] std::vector<std::string> object_names() const override { return scene_.object_names; }
  [[nodiscard]] Aabb workspace() const override { return scene_.workspace; }

  Result<ObjectObservation> detect(std::string_view name) override {
    const char* out = nullptr;
    if (int rc = v_.detect(v_.user_data, std::string(name).c_str(), &out)) return host_error("detect", rc);
    return read_json<ObjectObservation>("detect", out, [](const json& j) {
      ObjectObservation o;
      o.name = jd::str_field(j, "name", "$");
      o.position = jd::vec3(jd::field(j, "position", "$"), "$.position");
      o.aabb = jd::aabb_from(jd::field(j, "aabb", "$"), "$.aabb");
      if (const json* n = jd::optional_field(j, "normal")) o.normal = jd::vec3(*n, "$.normal");
      if (const json* p = jd::optional_field(j, "points")) o.points = points_from(*p, "$.points");
      if (!o.position.allFinite() || !o.aabb.valid()) jd::fail("$", "position and aabb must be finite, min <= max");
      return o;
    });
  }

  PointCloud scene_points() override {
    if (!v_.scene_points) return {};
    const char* out = nullptr;
    if (int rc = v_.scene_points(v_.user_data, &out)) {
      log(LogLevel::warning, "capi.environment", host_error("scene_points", rc).describe());
      return {};
    }
    auto c = read_json<PointCloud>("scene_points", out,
                                   [](const json& j) { return points_from(jd::field(j, "points", "$"), "$.points"); });
    if (!c) {
      log(LogLevel::warning, "capi.environment", c.error().describe());
      return {};
    }
    return *c;
  }

  [[nodiscard]] EndEffectorState end_effector() const override {
    const char* out = nullptr;
    if (int rc = v_.end_effector(v_.user_data, &out)) {
      log(LogLevel::warning, "capi.environment", host_error("end_effector", rc).describe());
      return {};
    }
    auto e = read_json<EndEffectorState>("end_effector", out, [](const json& j) {
      EndEffectorState s;
      s.pose = jd::pose_from(jd::field(j, "pose", "$"), "$.pose");
      if (const json* g = jd::optional_field(j, "gripper_opening")) s.gripper_opening = jd::num_in(*g, "$.gripper_opening", 0, 1);
      if (const json* h = jd::optional_field(j, "holding")) s.holding = jd::str(*h, "$.holding");
      return s;
    });
    if (!e) {
      log(LogLevel::warning, "capi.environment", e.error().describe());
      return {};
    }
    return *e;
  }

  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override {
    const char* out = nullptr;
    const std::string text = dump(trajectory_value(trajectory));
    if (int rc = v_.follow(v_.user_data, text.c_str(), step_index, &out)) return host_error("follow", rc);
    return read_json<FollowReport>("follow", out, [&](const json& j) {
      FollowReport r;
      const json& outcomes = jd::array(jd::field(j, "outcomes", "$"), "$.outcomes");
      if (outcomes.size() > trajectory.size()) jd::fail("$.outcomes", "more outcomes than waypoints");
      for (std::size_t i = 0; i < outcomes.size(); ++i) {
        const std::string o = jd::str(outcomes[i], jd::element_path("$.outcomes", i));
        int k = 0;
        while (k < 3 && o != kOutcomes[k]) ++k;
        if (k == 3) jd::fail(jd::element_path("$.outcomes", i), "expected reached, stalled or collided");
        r.outcomes.push_back(static_cast<WaypointOutcome>(k));
      }
      if (const json* c = jd::optional_field(j, "completed")) r.completed = jd::boolean(*c, "$.completed");
      return r;
    });
  }

  [[nodiscard]] std::vector<Frame> frames() const override {
    std::vector<Frame> out;
    const std::size_t n = frame_count();
    for (std::size_t i = 0; i < n; ++i) {
      // Zeroed and padded: a host built against a newer header may fill more
      // than this library's struct (it must not write past struct_size, but
      // the padding keeps a careless one from corrupting memory).
      union {
        vsk_frame frame;
        unsigned char padding[1024];
      } slot;
      std::memset(&slot, 0, sizeof slot);
      slot.frame = vsk_frame VSK_FRAME_INIT;
      if (int rc = v_.frame(v_.user_data, i, &slot.frame)) {
        log(LogLevel::warning, "capi.environment", host_error("frame", rc).describe());
        break;
      }
      slot.frame.struct_size = sizeof(vsk_frame);  // the fields this library reads
      auto frame = frame_from_c(slot.frame, "frame " + std::to_string(i));
      if (!frame) {
        log(LogLevel::warning, "capi.environment", frame.error().describe());
        break;
      }
      out.push_back(std::move(*frame));
    }
    return out;
  }
  [[nodiscard]] std::size_t frame_count() const override {
    if (!v_.frame_count || !v_.frame) return 0;
    std::size_t n = 0;
    if (int rc = v_.frame_count(v_.user_data, &n)) {
      log(LogLevel::warning, "capi.environment", host_error("frame_count", rc).describe());
      return 0;
    }
    return n;
  }

  bool success() override {
    int ok_flag = 0;
    if (int rc = v_.success(v_.user_data, &ok_flag)) {
      log(LogLevel::warning, "capi.environment", host_error("success", rc).describe());
      return false;
    }
    return ok_flag != 0;
  }

  [[nodiscard]] std::optional<Sensors> sensors() const override {
    if (!(v_.sensors & VSK_SENSORS_DECLARED)) return std::nullopt;
    // What the vtable can give at all bounds what it declares.
    const bool frames = (v_.sensors & VSK_SENSORS_FRAMES) && v_.frame_count && v_.frame;
    return Sensors{frames, frames && (v_.sensors & VSK_SENSORS_PERCEPTION) != 0, (v_.sensors & VSK_SENSORS_STATE) && v_.state};
  }

  [[nodiscard]] std::optional<ArmReading> arm_reading() const override {
    if (!v_.arm_reading) return std::nullopt;
    const char* out = nullptr;
    if (int rc = v_.arm_reading(v_.user_data, &out)) {
      log(LogLevel::warning, "capi.environment", host_error("arm_reading", rc).describe());
      return std::nullopt;
    }
    if (!out) return std::nullopt;
    auto a = read_json<ArmReading>("arm_reading", out, [](const json& j) {
      ArmReading r;
      jd::object(j, "$");
      const json& joints = jd::field(j, "joints", "$");
      if (!joints.is_array()) jd::fail("$.joints", "expected an array of numbers");
      for (std::size_t i = 0; i < joints.size(); ++i)
        r.joints.push_back(jd::num_in(joints[i], "$.joints[" + std::to_string(i) + "]", -1e3, 1e3));
      r.base = jd::pose_from(jd::field(j, "base", "$"), "$.base");
      return r;
    });
    if (!a) {
      log(LogLevel::warning, "capi.environment", a.error().describe());
      return std::nullopt;
    }
    return *a;
  }

  [[nodiscard]] std::optional<SceneState> state() const override {
    if (!v_.state) return std::nullopt;
    const char* out = nullptr;
    if (int rc = v_.state(v_.user_data, &out)) {
      log(LogLevel::warning, "capi.environment", host_error("state", rc).describe());
      return std::nullopt;
    }
    if (!out) return std::nullopt;
    auto s = read_json<SceneState>("state", out, [](const json& j) { return jd::scene_state_from(j, "$"); });
    if (!s) {
      log(LogLevel::warning, "capi.environment", s.error().describe());
      return std::nullopt;
    }
    return *s;
  }

 private:
  Error host_error(const char* callback, int rc) const {
    return host_failure(std::string("host environment's ") + callback, rc,
                        v_.last_error ? v_.last_error(v_.user_data) : nullptr);
  }
  template <class T, class F>
  Result<T> read_json(const char* callback, const char* text, F&& f) const {
    if (!text)
      return make_error(ErrorCode::user, std::string("host environment's ") + callback + " returned no JSON");
    auto j = jd::parse(text);
    if (!j) return make_error(ErrorCode::parse_error, std::string("host environment's ") + callback + ": " + j.error().message);
    auto r = jd::read([&]() -> Result<T> { return f(*j); });
    if (!r) return make_error(r.error().code, std::string("host environment's ") + callback + " reply: " + r.error().message);
    return r;
  }

  vsk_environment_vtable v_;
  SceneInfo scene_;
};

}  // namespace
}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_environment_create(vsk_environment** out, const vsk_environment_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    const std::pair<bool, const char*> required[] = {{vtable->reset != nullptr, "reset"},
                                                     {vtable->detect != nullptr, "detect"},
                                                     {vtable->end_effector != nullptr, "end_effector"},
                                                     {vtable->follow != nullptr, "follow"},
                                                     {vtable->success != nullptr, "success"}};
    for (const auto& [present, name] : required)
      if (!present) return set_error(ErrorCode::invalid_argument, std::string("vtable->") + name + " is NULL (required)");
    *out = new vsk_environment{std::make_unique<HostEnvironment>(*vtable)};
    return VSK_OK;
  });
}

void vsk_environment_destroy(vsk_environment* environment) { delete environment; }

}  // extern "C"
