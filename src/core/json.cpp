// JSON forms of the core types (docs/schema.md).
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <vector>

#include "core/json_internal.hpp"

namespace vireskill::json_detail {
namespace {

// "vireskill.skill/1" -> checks the type name and refuses newer versions.
void check_schema(const json& j, std::string_view type, const std::string& path) {
  if (!j.is_object()) fail(path, "expected an object");
  const json* s = optional_field(j, "schema");
  if (!s) return;  // tolerated: documents embedded in a versioned container
  const std::string v = str(*s, path + ".schema");
  const std::string prefix = "vireskill." + std::string(type) + "/";
  if (v.rfind(prefix, 0) != 0) fail(path + ".schema", "expected '" + prefix + "N', got '" + v + "'");
  int n = 0;
  try {
    n = std::stoi(v.substr(prefix.size()));
  } catch (...) {
    fail(path + ".schema", "bad version in '" + v + "'");
  }
  if (n > kJsonSchemaVersion)
    throw std::length_error(std::string(type) + " schema version " + std::to_string(n) +
                            " is newer than this library supports (" + std::to_string(kJsonSchemaVersion) + ")");
  if (n < 1) fail(path + ".schema", "bad version in '" + v + "'");
}

std::string schema_tag(std::string_view type) {
  return "vireskill." + std::string(type) + "/" + std::to_string(kJsonSchemaVersion);
}

json code_to_value(const std::map<LmpKey, std::string>& code) {
  json a = json::array();
  for (const auto& [k, text] : code) a.push_back({{"kind", to_string(k.kind)}, {"query", k.query}, {"code", text}});
  return a;
}
std::map<LmpKey, std::string> code_from_value(const json& j, const std::string& path) {
  std::map<LmpKey, std::string> out;
  const json& a = array(j, path);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    const std::string kind_name = str_field(a[i], "kind", p);
    auto kind = lmp_kind_from_string(kind_name);
    if (!kind) fail(p + ".kind", "unknown LMP kind '" + kind_name + "'");
    LmpKey key{*kind, str_field(a[i], "query", p)};
    if (!out.emplace(key, str_field(a[i], "code", p)).second) fail(p, "duplicate (kind, query)");
  }
  return out;
}

json steps_to_value(const Plan& plan) {
  json a = json::array();
  for (const auto& s : plan.steps) a.push_back(s.instruction);
  return a;
}
Plan steps_from_value(const json& j, const std::string& path) {
  Plan p;
  const json& a = array(j, path);
  for (std::size_t i = 0; i < a.size(); ++i) p.steps.push_back({str(a[i], path + "[" + std::to_string(i) + "]")});
  return p;
}

Error error_from(const json& j, const std::string& path) {
  Error e;
  const std::string name = str_field(j, "code", path);
  if (!error_code_from_string(name, e.code)) fail(path + ".code", "unknown error code '" + name + "'");
  e.message = str_or(j, "message", path);
  return e;
}

}  // namespace

// The geometry forms, shared with the C ABI's host-callback readers (json_internal.hpp).
Eigen::Vector3d vec3(const json& j, const std::string& path) {
  const json& a = array(j, path);
  if (a.size() != 3) fail(path, "expected 3 numbers");
  return {num(a[0], path + "[0]"), num(a[1], path + "[1]"), num(a[2], path + "[2]")};
}

json pose_to_value(const Pose& p) {
  const auto& q = p.orientation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}}, {"orientation", {q.w(), q.x(), q.y(), q.z()}}};
}
Pose pose_from(const json& j, const std::string& path) {
  Pose p;
  p.position = vec3(field(j, "position", path), path + ".position");
  const json& q = array(field(j, "orientation", path), path + ".orientation");
  if (q.size() != 4) fail(path + ".orientation", "expected 4 numbers (w, x, y, z)");
  const std::string qp = path + ".orientation";
  p.orientation = Eigen::Quaterniond(num(q[0], element_path(qp, 0)), num(q[1], element_path(qp, 1)),
                                     num(q[2], element_path(qp, 2)), num(q[3], element_path(qp, 3)));
  return p;
}
json aabb_to_value(const Aabb& b) {
  return {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
}
Aabb aabb_from(const json& j, const std::string& path) {
  return {vec3(field(j, "min", path), path + ".min"), vec3(field(j, "max", path), path + ".max")};
}

json usage_to_value(const std::map<std::string, ModelUsage>& usage) {
  json u = json::object();
  for (const auto& [phase, x] : usage)
    u[phase] = {{"calls", x.calls},
                {"failed", x.failed},
                {"prompt_tokens", x.prompt_tokens},
                {"completion_tokens", x.completion_tokens},
                {"seconds", x.seconds}};
  return u;
}

json end_effector_to_value(const EndEffectorState& e) {
  return {{"pose", pose_to_value(e.pose)},
          {"gripper_opening", e.gripper_opening},
          {"holding", e.holding ? json(*e.holding) : json(nullptr)}};
}

EndEffectorState end_effector_from(const json& ee, const std::string& p) {
  EndEffectorState e;
  e.pose = pose_from(field(ee, "pose", p), p + ".pose");
  if (const json* g = optional_field(ee, "gripper_opening")) e.gripper_opening = num_in(*g, p + ".gripper_opening", 0.0, 1.0);
  if (const json* h = optional_field(ee, "holding")) e.holding = str(*h, p + ".holding");
  return e;
}

json scene_state_to_value(const SceneState& s) {
  json objects = json::array();
  for (const auto& o : s.objects) objects.push_back({{"name", o.name}, {"pose", pose_to_value(o.pose)}, {"aabb", aabb_to_value(o.aabb)}});
  json contacts = json::array();
  for (const auto& [a, b] : s.contacts) contacts.push_back({a, b});
  return {{"objects", objects},
          {"contacts", contacts},
          {"held", s.held ? json(*s.held) : json(nullptr)},
          {"joints", s.joints},
          {"predicates", s.predicates},
          {"end_effector", end_effector_to_value(s.end_effector)}};
}

SceneState scene_state_from(const json& j, const std::string& path) {
  SceneState s;
  object(j, path);  // a number or an array is not an empty state
  if (const json* os = optional_field(j, "objects")) {
    const json& a = array(*os, path + ".objects");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = path + ".objects[" + std::to_string(i) + "]";
      s.objects.push_back({str_field(a[i], "name", p), pose_from(field(a[i], "pose", p), p + ".pose"),
                           aabb_from(field(a[i], "aabb", p), p + ".aabb")});
    }
  }
  if (const json* cs = optional_field(j, "contacts")) {
    const json& a = array(*cs, path + ".contacts");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string p = path + ".contacts[" + std::to_string(i) + "]";
      if (!a[i].is_array() || a[i].size() != 2) fail(p, "expected a pair of names");
      s.contacts.emplace_back(str(a[i][0], p), str(a[i][1], p));
    }
  }
  if (const json* h = optional_field(j, "held")) s.held = str(*h, path + ".held");
  if (const json* js = optional_field(j, "joints")) {
    if (!js->is_object()) fail(path + ".joints", "expected an object");
    for (auto it = js->begin(); it != js->end(); ++it) s.joints[it.key()] = num(*it, path + ".joints." + it.key());
  }
  if (const json* ps = optional_field(j, "predicates")) {
    if (!ps->is_object()) fail(path + ".predicates", "expected an object");
    for (auto it = ps->begin(); it != ps->end(); ++it) s.predicates[it.key()] = boolean(*it, path + ".predicates." + it.key());
  }
  if (const json* ee = optional_field(j, "end_effector")) s.end_effector = end_effector_from(*ee, path + ".end_effector");
  return s;
}

json to_value(const Error& e) { return {{"code", to_string(e.code)}, {"message", e.message}}; }

json to_value(const Task& t) {
  return {{"schema", schema_tag("task")}, {"id", t.id},       {"description", t.description},
          {"suite", t.suite},             {"group", t.group}, {"metadata", t.metadata}};
}

json to_value(const Plan& p) { return {{"schema", schema_tag("plan")}, {"steps", steps_to_value(p)}}; }

json to_value(const Skill& s) {
  const auto& pv = s.provenance;
  return {{"schema", schema_tag("skill")},
          {"task_id", s.task_id},
          {"task_description", s.task_description},
          {"plan", steps_to_value(s.plan)},
          {"code", code_to_value(s.code)},
          {"provenance",
           {{"planner", pv.planner},
            {"strategy", pv.strategy},
            {"prompt_version", pv.prompt_version},
            {"round", pv.round},
            {"iteration", pv.iteration},
            {"seed", pv.seed}}}};
}

json to_value(const Diagnosis& d) {
  json j = {{"schema", schema_tag("diagnosis")}, {"kind", to_string(d.kind)},
            {"chunk_index", d.chunk_index},      {"step_index", d.step_index},
            {"explanation", d.explanation},      {"evidence_frames", d.evidence_frames}};
  j["error_code"] = d.error_code ? json(to_string(*d.error_code)) : json(nullptr);
  j["cause"] = to_string(d.cause);
  json objects = json::array();
  for (const auto& o : d.objects) objects.push_back({{"name", o.name}, {"aabb", aabb_to_value(o.box)}});
  j["objects"] = objects;
  j["error_message"] = d.error_message;
  j["expected"] = d.expected;
  j["observed"] = d.observed;
  j["measured"] = d.measured;
  j["earlier_reflections"] = d.earlier_reflections;
  return j;
}

json to_value(const Rollout& r) {
  json traj = json::array();
  for (const auto& w : r.trajectory.waypoints) {
    const auto& q = w.pose.orientation;
    traj.push_back({{"position", {w.pose.position.x(), w.pose.position.y(), w.pose.position.z()}},
                    {"orientation", {q.w(), q.x(), q.y(), q.z()}},
                    {"gripper", w.gripper},
                    {"speed_scale", w.speed_scale},
                    {"time", w.time_from_start}});
  }
  json steps = json::array();
  for (const auto& s : r.steps)
    steps.push_back({{"step_index", s.step_index},
                     {"instruction", s.instruction},
                     {"frame_begin", s.frame_begin},
                     {"frame_end", s.frame_end},
                     {"gripper_action", to_string(s.gripper_action)},
                     {"error", s.error ? to_value(*s.error) : json(nullptr)},
                     {"seconds", s.seconds},
                     {"end_state", s.end_state ? scene_state_to_value(*s.end_state) : json(nullptr)},
                     {"end_effector", s.end_effector ? end_effector_to_value(*s.end_effector) : json(nullptr)}});
  json frame_steps = json::array();
  for (const auto& f : r.frames) frame_steps.push_back(f.step_index);
  json errors = json::array();
  for (const auto& e : r.errors) errors.push_back(to_value(e));
  json usage = json::object();
  for (const auto& [phase, u] : r.model_usage)
    usage[phase] = {{"calls", u.calls},
                    {"prompt_tokens", u.prompt_tokens},
                    {"completion_tokens", u.completion_tokens},
                    {"seconds", u.seconds},
                    {"failed", u.failed}};
  return {{"schema", schema_tag("rollout")},
          {"success", r.success},
          {"seed", r.seed},
          {"trajectory", traj},
          {"steps", steps},
          {"frames",
           {{"count", r.frames.size()},
            {"width", r.frames.empty() ? 0 : r.frames.front().width},
            {"height", r.frames.empty() ? 0 : r.frames.front().height},
            {"step_indices", frame_steps}}},
          {"errors", errors},
          {"model_usage", usage},
          {"timings", r.timings},
          {"generated_code", code_to_value(r.generated_code)}};
}

Result<Task> task_from_value(const json& j) {
  return read([&]() -> Result<Task> {
    check_schema(j, "task", "task");
    Task t;
    t.id = str_field(j, "id", "task");
    t.description = str_field(j, "description", "task");
    t.suite = str_or(j, "suite", "task");
    t.group = str_or(j, "group", "task");
    if (const json* m = optional_field(j, "metadata")) {
      if (!m->is_object()) fail("task.metadata", "expected an object");
      for (auto it = m->begin(); it != m->end(); ++it) t.metadata[it.key()] = str(*it, "task.metadata." + it.key());
    }
    return t;
  });
}

Result<Plan> plan_from_value(const json& j) {
  return read([&]() -> Result<Plan> {
    check_schema(j, "plan", "plan");
    return steps_from_value(field(j, "steps", "plan"), "plan.steps");
  });
}

Result<Skill> skill_from_value(const json& j) {
  return read([&]() -> Result<Skill> {
    check_schema(j, "skill", "skill");
    Skill s;
    s.task_id = str_field(j, "task_id", "skill");
    s.task_description = str_or(j, "task_description", "skill");
    s.plan = steps_from_value(field(j, "plan", "skill"), "skill.plan");
    if (const json* c = optional_field(j, "code")) s.code = code_from_value(*c, "skill.code");
    if (const json* p = optional_field(j, "provenance")) {
      const std::string path = "skill.provenance";
      if (!p->is_object()) fail(path, "expected an object");
      s.provenance.planner = str_or(*p, "planner", path);
      s.provenance.strategy = str_or(*p, "strategy", path);
      s.provenance.prompt_version = str_or(*p, "prompt_version", path);
      s.provenance.round = int_or<int>(*p, "round", path, 0);
      s.provenance.iteration = int_or<int>(*p, "iteration", path, 0);
      s.provenance.seed = int_or<std::uint64_t>(*p, "seed", path, 0);
    }
    return s;
  });
}

Result<Diagnosis> diagnosis_from_value(const json& j) {
  return read([&]() -> Result<Diagnosis> {
    check_schema(j, "diagnosis", "diagnosis");
    Diagnosis d;
    const std::string kind = str_field(j, "kind", "diagnosis");
    if (kind == "execution_failure") d.kind = DiagnosisKind::execution_failure;
    else if (kind == "logic_error") d.kind = DiagnosisKind::logic_error;
    else if (kind == "code_error") d.kind = DiagnosisKind::code_error;
    else fail("diagnosis.kind", "expected execution_failure, logic_error or code_error, got '" + kind + "'");
    d.chunk_index = int_or<int>(j, "chunk_index", "diagnosis", -1);
    d.step_index = int_or<int>(j, "step_index", "diagnosis", -1);
    d.explanation = str_or(j, "explanation", "diagnosis");
    if (const json* ev = optional_field(j, "evidence_frames")) {
      const json& a = array(*ev, "diagnosis.evidence_frames");
      for (std::size_t i = 0; i < a.size(); ++i)
        d.evidence_frames.push_back(static_cast<int>(integer(a[i], "diagnosis.evidence_frames[" + std::to_string(i) + "]")));
    }
    if (const json* ec = optional_field(j, "error_code")) {
      ErrorCode code{};
      const std::string name = str(*ec, "diagnosis.error_code");
      if (!error_code_from_string(name, code)) fail("diagnosis.error_code", "unknown error code '" + name + "'");
      d.error_code = code;
    }
    if (const json* c = optional_field(j, "cause")) {
      const std::string name = str(*c, "diagnosis.cause");
      auto cause = failure_cause_from_string(name);
      if (!cause) fail("diagnosis.cause", "unknown failure cause '" + name + "'");
      d.cause = *cause;
    }
    if (const json* os = optional_field(j, "objects")) {
      const json& a = array(*os, "diagnosis.objects");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = "diagnosis.objects[" + std::to_string(i) + "]";
        d.objects.push_back({str_field(a[i], "name", p), aabb_from(field(a[i], "aabb", p), p + ".aabb")});
      }
    }
    d.error_message = str_or(j, "error_message", "diagnosis");
    d.expected = str_or(j, "expected", "diagnosis");
    d.observed = str_or(j, "observed", "diagnosis");
    if (const json* ms = optional_field(j, "measured")) {
      if (!ms->is_object()) fail("diagnosis.measured", "expected an object of numbers");
      for (const auto& [name, value] : ms->items()) {
        const std::string p = "diagnosis.measured." + name;
        if (!value.is_number()) fail(p, "expected a number");
        const double v = value.get<double>();
        if (!std::isfinite(v)) fail(p, "expected a finite number");
        d.measured[name] = v;
      }
    }
    if (const json* er = optional_field(j, "earlier_reflections")) {
      const json& a = array(*er, "diagnosis.earlier_reflections");
      for (std::size_t i = 0; i < a.size(); ++i)
        d.earlier_reflections.push_back(str(a[i], "diagnosis.earlier_reflections[" + std::to_string(i) + "]"));
    }
    return d;
  });
}

Result<Rollout> rollout_from_value(const json& j) {
  return read([&]() -> Result<Rollout> {
    check_schema(j, "rollout", "rollout");
    Rollout r;
    r.success = boolean(field(j, "success", "rollout"), "rollout.success");
    r.seed = int_or<std::uint64_t>(j, "seed", "rollout", 0);
    if (const json* t = optional_field(j, "trajectory")) {
      const json& a = array(*t, "rollout.trajectory");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = "rollout.trajectory[" + std::to_string(i) + "]";
        Waypoint w;
        w.pose.position = vec3(field(a[i], "position", p), p + ".position");
        const json& q = array(field(a[i], "orientation", p), p + ".orientation");
        if (q.size() != 4) fail(p + ".orientation", "expected 4 numbers (w, x, y, z)");
        w.pose.orientation = Eigen::Quaterniond(num(q[0], p), num(q[1], p), num(q[2], p), num(q[3], p));
        w.gripper = num(field(a[i], "gripper", p), p + ".gripper");
        if (const json* v = optional_field(a[i], "speed_scale")) w.speed_scale = num(*v, p + ".speed_scale");
        if (const json* v = optional_field(a[i], "time")) w.time_from_start = num(*v, p + ".time");
        r.trajectory.waypoints.push_back(w);
      }
    }
    if (const json* st = optional_field(j, "steps")) {
      const json& a = array(*st, "rollout.steps");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = "rollout.steps[" + std::to_string(i) + "]";
        StepRecord s;
        s.step_index = static_cast<int>(integer(field(a[i], "step_index", p), p + ".step_index"));
        s.instruction = str_or(a[i], "instruction", p);
        s.frame_begin = int_or<int>(a[i], "frame_begin", p, 0);
        s.frame_end = int_or<int>(a[i], "frame_end", p, 0);
        const std::string ga = str_or(a[i], "gripper_action", p, "none");
        if (ga == "open") s.gripper_action = GripperAction::open;
        else if (ga == "close") s.gripper_action = GripperAction::close;
        else if (ga != "none") fail(p + ".gripper_action", "expected none, open or close");
        if (const json* e = optional_field(a[i], "error")) s.error = error_from(*e, p + ".error");
        if (const json* v = optional_field(a[i], "seconds")) s.seconds = num(*v, p + ".seconds");
        if (const json* v = optional_field(a[i], "end_state")) s.end_state = scene_state_from(*v, p + ".end_state");
        if (const json* v = optional_field(a[i], "end_effector")) s.end_effector = end_effector_from(*v, p + ".end_effector");
        r.steps.push_back(std::move(s));
      }
    }
    if (const json* es = optional_field(j, "errors")) {
      const json& a = array(*es, "rollout.errors");
      for (std::size_t i = 0; i < a.size(); ++i) r.errors.push_back(error_from(a[i], "rollout.errors[" + std::to_string(i) + "]"));
    }
    if (const json* mu = optional_field(j, "model_usage")) {
      if (!mu->is_object()) fail("rollout.model_usage", "expected an object");
      for (auto it = mu->begin(); it != mu->end(); ++it) {
        const std::string p = "rollout.model_usage." + it.key();
        ModelUsage u;
        u.calls = int_or<int>(*it, "calls", p, 0);
        u.prompt_tokens = int_or<long long>(*it, "prompt_tokens", p, 0);
        u.completion_tokens = int_or<long long>(*it, "completion_tokens", p, 0);
        u.failed = int_or<int>(*it, "failed", p, 0);
        if (const json* v = optional_field(*it, "seconds")) u.seconds = num(*v, p + ".seconds");
        r.model_usage[it.key()] = u;
      }
    }
    if (const json* tm = optional_field(j, "timings")) {
      if (!tm->is_object()) fail("rollout.timings", "expected an object");
      for (auto it = tm->begin(); it != tm->end(); ++it) r.timings[it.key()] = num(*it, "rollout.timings." + it.key());
    }
    if (const json* gc = optional_field(j, "generated_code")) r.generated_code = code_from_value(*gc, "rollout.generated_code");
    return r;
  });
}

Result<json> parse(std::string_view text) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like -1e400
    // e.what() quotes the bytes last read, which may be anything: keep it printable.
    return make_error(ErrorCode::parse_error, "malformed JSON: " + printable(e.what(), 300));
  }
}

namespace {

// Follows the document's structure (no values kept) and stops at the first
// key an object already has.
class DuplicateKeyFinder final : public nlohmann::json_sax<json> {
 public:
  std::optional<std::string> found;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return value(), frames_.push_back({true}), true; }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    if (!f.keys.insert(k).second) {
      found = member_path(path(frames_.size() - 1), k);
      return false;
    }
    f.key = k;
    return true;
  }
  bool end_object() override { return frames_.pop_back(), true; }
  bool start_array(std::size_t) override { return value(), frames_.push_back({false}), true; }
  bool end_array() override { return frames_.pop_back(), true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  struct Frame {
    bool object = false;
    std::set<std::string> keys{};
    std::string key{};
    std::size_t next = 0;  // arrays: the index of the next element
  };
  bool value() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().next;
    return true;
  }
  /// The path of the value the first `depth` frames lead to.
  std::string path(std::size_t depth) const {
    std::string p = "$";
    for (std::size_t i = 0; i < depth; ++i)
      p = frames_[i].object ? member_path(p, frames_[i].key) : element_path(p, frames_[i].next - 1);
    return p;
  }
  std::vector<Frame> frames_;
};

}  // namespace

std::optional<std::string> duplicate_key(std::string_view text) {
  DuplicateKeyFinder finder;
  try {
    json::sax_parse(text.begin(), text.end(), &finder);
  } catch (const json::exception&) {  // not JSON: the real parse reports it
    return std::nullopt;
  }
  return finder.found;
}

}  // namespace vireskill::json_detail

namespace vireskill {
namespace jd = json_detail;

using jd::dump;

std::string to_json(const Task& v) { return dump(jd::to_value(v)); }
std::string to_json(const Plan& v) { return dump(jd::to_value(v)); }
std::string to_json(const Skill& v) { return dump(jd::to_value(v)); }
std::string to_json(const Diagnosis& v) { return dump(jd::to_value(v)); }
std::string to_json(const Rollout& v) { return dump(jd::to_value(v)); }

namespace {
template <class T, class F>
Result<T> from_text(std::string_view text, F&& from_value) {
  auto j = jd::parse(text);
  if (!j) return j.error();
  return from_value(*j);
}
}  // namespace

Result<Task> task_from_json(std::string_view t) { return from_text<Task>(t, jd::task_from_value); }
Result<Plan> plan_from_json(std::string_view t) { return from_text<Plan>(t, jd::plan_from_value); }
Result<Skill> skill_from_json(std::string_view t) { return from_text<Skill>(t, jd::skill_from_value); }
Result<Diagnosis> diagnosis_from_json(std::string_view t) { return from_text<Diagnosis>(t, jd::diagnosis_from_value); }
Result<Rollout> rollout_from_json(std::string_view t) { return from_text<Rollout>(t, jd::rollout_from_value); }

}  // namespace vireskill
