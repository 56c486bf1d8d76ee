// A host's own planner, reflector and skill store behind the library's
// interfaces (vsk_planner_create, vsk_reflector_create,
// vsk_skill_store_create): every call crosses as JSON, every reply is
// checked as untrusted input and named after the callback that gave it.
#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/planning/offline_planner.hpp"

using namespace vireskill;
using namespace vireskill::capi;

namespace {

/// The host's name (required, copied) or VSK_EINVAL.
int name_of(const char* name, std::string& out, const char* what) {
  if (!name || !*name) return set_error(ErrorCode::invalid_argument, std::string(what) + "->name is NULL or empty (required)");
  out = printable(name, 200);
  return VSK_OK;
}

/// A callback's reply as JSON, or an error naming the callback.
Result<json> reply_of(const std::string& who, const char* text) {
  if (!text) return make_error(ErrorCode::bad_response, who + " returned no JSON");
  auto j = jd::parse(text);
  if (!j) return make_error(ErrorCode::bad_response, who + ": " + j.error().message);
  return j;
}

/// A typed value read from a callback's reply; its errors name the callback.
template <class T>
Result<T> reply_as(const std::string& who, Result<T> read) {
  if (!read) return make_error(ErrorCode::bad_response, who + ": " + read.error().message);
  return read;
}

json examples_value(const std::vector<RetrievedExample>& examples) {
  json out = json::array();
  for (const auto& e : examples)
    out.push_back({{"skill", jd::to_value(e.skill)},
                   {"score", e.score},
                   {"rule", e.rule == RetrievalRule::task_similarity ? "task_similarity" : "line_similarity"}});
  return out;
}

std::string plan_context(const PlanContext& c) {
  return dump({{"object_names", c.object_names}, {"examples", examples_value(c.examples)}, {"seed", c.seed},
               {"attempt", c.attempt}});
}

class HostPlanner final : public Planner {
 public:
  HostPlanner(const vsk_planner_vtable& v, std::string name) : v_(v), name_(std::move(name)) {
    if (!v_.generate_code)
      if (auto p = planning::OfflinePlanner::create()) fallback_ = std::move(*p);
  }
  ~HostPlanner() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }
  [[nodiscard]] std::string name() const override { return name_; }

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override {
    const std::string t = to_json(task), c = plan_context(context);
    const char* out = nullptr;
    if (int rc = v_.plan(v_.user_data, t.c_str(), c.c_str(), &out)) return failure("plan", rc);
    return plan_from("plan", out);
  }
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override {
    const std::string t = to_json(task), f = to_json(failed), d = to_json(diagnosis), c = plan_context(context);
    const char* out = nullptr;
    if (int rc = v_.replan(v_.user_data, t.c_str(), f.c_str(), d.c_str(), c.c_str(), &out)) return failure("replan", rc);
    return plan_from("replan", out);
  }
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override {
    if (fallback_) return fallback_->generate_lmp(kind, query, context);
    if (!v_.generate_code) return make_error(ErrorCode::internal, who("generate_code") + ": no program writer");
    const std::string k(to_string(kind)), q(query);
    const std::string c =
        dump({{"object_names", context.object_names}, {"parent_query", context.parent_query}, {"seed", context.seed}});
    const char* out = nullptr;
    if (int rc = v_.generate_code(v_.user_data, k.c_str(), q.c_str(), c.c_str(), &out)) return failure("generate_code", rc);
    if (!out) return make_error(ErrorCode::bad_response, who("generate_code") + " returned no code");
    return LmpResult{std::string(out), {}};
  }

 private:
  [[nodiscard]] std::string who(const char* callback) const { return "host planner '" + name_ + "' " + callback; }
  Error failure(const char* callback, int rc) const {
    return host_failure(who(callback), rc, v_.last_error ? v_.last_error(v_.user_data) : nullptr);
  }
  Result<PlanResult> plan_from(const char* callback, const char* text) const {
    auto j = reply_of(who(callback), text);
    if (!j) return std::move(j).error();
    auto plan = reply_as(who(callback), jd::plan_from_value(*j));
    if (!plan) return std::move(plan).error();
    if (plan->steps.empty()) return make_error(ErrorCode::bad_response, who(callback) + " returned a plan with no steps");
    return PlanResult{std::move(*plan), {}};
  }

  vsk_planner_vtable v_;
  std::string name_;
  std::unique_ptr<Planner> fallback_;  ///< writes the programs when the host does not
};

class HostReflector final : public Reflector {
 public:
  HostReflector(const vsk_reflector_vtable& v, std::string name) : v_(v), name_(std::move(name)) {}
  ~HostReflector() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] ReflectorNeeds needs() const override {
    return {.frames = (v_.needs & (VSK_SENSORS_FRAMES | VSK_SENSORS_PERCEPTION)) != 0,
            .perception = (v_.needs & VSK_SENSORS_PERCEPTION) != 0,
            .state = (v_.needs & VSK_SENSORS_STATE) != 0};
  }

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                 const CallControl& /*control*/) override {
    const std::string t = to_json(task), s = to_json(skill);
    vsk_rollout lent;
    lent.borrowed = &rollout;  // the frames are read in place, not copied
    const char* out = nullptr;
    const std::string who = "host reflector '" + name_ + "' diagnose";
    if (int rc = v_.diagnose(v_.user_data, t.c_str(), s.c_str(), &lent, &out))
      return host_failure(who, rc, v_.last_error ? v_.last_error(v_.user_data) : nullptr);
    auto j = reply_of(who, out);
    if (!j) return std::move(j).error();
    auto d = reply_as(who, jd::diagnosis_from_value(*j));
    if (!d) return std::move(d).error();
    return Reflection{std::move(*d), {}};
  }

 private:
  vsk_reflector_vtable v_;
  std::string name_;
};

class HostSkillStore final : public SkillStore {
 public:
  HostSkillStore(const vsk_skill_store_vtable& v, std::string name) : v_(v), name_(std::move(name)) {}
  ~HostSkillStore() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }

 protected:
  Result<SkillVersion> do_put(const Skill& skill, int iteration) override {
    const std::string s = to_json(skill);
    std::int32_t version = 0;
    if (int rc = v_.put(v_.user_data, s.c_str(), iteration, &version)) return failure("put", rc);
    if (version < 1)
      return make_error(ErrorCode::bad_response, who("put") + " set version " + std::to_string(version) + " (must be >= 1)");
    SkillVersion v;
    v.task_id = skill.task_id;
    v.version = version;
    v.iterations = {iteration};
    v.content_hash = skill.content_hash();
    v.provenance = skill.provenance;
    return v;
  }
  Result<std::optional<Skill>> do_get(const TaskId& task, std::optional<int> as_of) override {
    const char* out = nullptr;
    if (int rc = v_.get(v_.user_data, task.c_str(), as_of ? *as_of : -1, &out)) return failure("get", rc);
    if (!out) return std::optional<Skill>();
    auto j = reply_of(who("get"), out);
    if (!j) return std::move(j).error();
    auto skill = reply_as(who("get"), jd::skill_from_value(*j));
    if (!skill) return std::move(skill).error();
    if (skill->task_id != task)
      return make_error(ErrorCode::bad_response, who("get") + " returned task '" + printable(skill->task_id, 100) +
                                                     "' for '" + printable(task, 100) + "'");
    return std::optional<Skill>(std::move(*skill));
  }
  Result<std::vector<Skill>> do_snapshot(std::optional<int> as_of) override {
    auto tasks = do_tasks();
    if (!tasks) return std::move(tasks).error();
    std::vector<Skill> out;
    for (const auto& t : *tasks) {
      auto s = do_get(t, as_of);
      if (!s) return std::move(s).error();
      if (*s) out.push_back(std::move(**s));
    }
    return out;
  }
  Result<std::vector<SkillVersion>> do_history(const TaskId& task) override {
    const char* out = nullptr;
    if (int rc = v_.history(v_.user_data, task.c_str(), &out)) return failure("history", rc);
    auto j = reply_of(who("history"), out);
    if (!j) return std::move(j).error();
    auto versions = reply_as(who("history"), jd::read([&]() -> Result<std::vector<SkillVersion>> {
      std::vector<SkillVersion> vs;
      const json& a = jd::array(*j, "$");
      for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string p = jd::element_path("$", i);
        jd::only_keys(a[i], p, {"version", "iterations", "content_hash", "trials", "successes"});
        SkillVersion v;
        v.task_id = task;
        v.version = static_cast<int>(jd::num_in(jd::field(a[i], "version", p), p + ".version", 1, 1e9));
        const json& its = jd::array(jd::field(a[i], "iterations", p), p + ".iterations");
        for (std::size_t k = 0; k < its.size(); ++k)
          v.iterations.push_back(static_cast<int>(jd::num_in(its[k], jd::element_path(p + ".iterations", k), 1, 1e9)));
        v.content_hash = jd::str_or(a[i], "content_hash", p);
        if (const json* t = jd::optional_field(a[i], "trials")) v.trials = static_cast<int>(jd::num_in(*t, p + ".trials", 0, 1e9));
        if (const json* n = jd::optional_field(a[i], "successes"))
          v.successes = static_cast<int>(jd::num_in(*n, p + ".successes", 0, v.trials));
        vs.push_back(std::move(v));
      }
      return vs;
    }));
    if (!versions) return std::move(versions).error();
    // A host need not hash: the version's skill (as of its last iteration) is hashed here.
    for (auto& v : *versions) {
      if (!v.content_hash.empty() || v.iterations.empty()) continue;
      auto s = do_get(task, v.iterations.back());
      if (!s) return std::move(s).error();
      if (*s) v.content_hash = (*s)->content_hash();
    }
    return versions;
  }
  Result<void> do_record_trial(const TaskId& task, int version, bool success, const std::string& key) override {
    if (int rc = v_.record_trial(v_.user_data, task.c_str(), version, success ? 1 : 0, key.empty() ? nullptr : key.c_str()))
      return failure("record_trial", rc);
    return ok();
  }
  Result<std::vector<TaskId>> do_tasks() override {
    const char* out = nullptr;
    if (int rc = v_.tasks(v_.user_data, &out)) return failure("tasks", rc);
    auto j = reply_of(who("tasks"), out);
    if (!j) return std::move(j).error();
    return reply_as(who("tasks"), jd::read([&]() -> Result<std::vector<TaskId>> {
      std::vector<TaskId> ids;
      const json& a = jd::array(*j, "$");
      for (std::size_t i = 0; i < a.size(); ++i) ids.push_back(jd::str(a[i], jd::element_path("$", i)));
      return ids;
    }));
  }

 private:
  [[nodiscard]] std::string who(const char* callback) const { return "host skill store '" + name_ + "' " + callback; }
  Error failure(const char* callback, int rc) const {
    return host_failure(who(callback), rc, v_.last_error ? v_.last_error(v_.user_data) : nullptr);
  }
  vsk_skill_store_vtable v_;
  std::string name_;
};

}  // namespace

extern "C" {

int vsk_planner_create(vsk_planner** out, const vsk_planner_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    std::string name;
    if (int rc = name_of(vtable->name, name, "vtable")) return rc;
    if (!vtable->plan) return set_error(ErrorCode::invalid_argument, "vtable->plan is NULL (required)");
    if (!vtable->replan) return set_error(ErrorCode::invalid_argument, "vtable->replan is NULL (required)");
    *out = new vsk_planner{std::make_shared<HostPlanner>(*vtable, std::move(name))};
    return VSK_OK;
  });
}

int vsk_reflector_create(vsk_reflector** out, const vsk_reflector_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    std::string name;
    if (int rc = name_of(vtable->name, name, "vtable")) return rc;
    if (!vtable->diagnose) return set_error(ErrorCode::invalid_argument, "vtable->diagnose is NULL (required)");
    constexpr std::uint32_t known = VSK_SENSORS_FRAMES | VSK_SENSORS_PERCEPTION | VSK_SENSORS_STATE;
    if (vtable->needs & ~known)
      return set_error(ErrorCode::invalid_argument, "vtable->needs has unknown bits " + std::to_string(vtable->needs & ~known) +
                                                        " (VSK_SENSORS_FRAMES | _PERCEPTION | _STATE)");
    *out = new vsk_reflector{std::make_shared<HostReflector>(*vtable, std::move(name))};
    return VSK_OK;
  });
}

int vsk_skill_store_create(vsk_skill_store** out, const vsk_skill_store_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    std::string name;
    if (int rc = name_of(vtable->name, name, "vtable")) return rc;
    const std::pair<const char*, bool> required[] = {{"put", vtable->put != nullptr},
                                                     {"get", vtable->get != nullptr},
                                                     {"history", vtable->history != nullptr},
                                                     {"record_trial", vtable->record_trial != nullptr},
                                                     {"tasks", vtable->tasks != nullptr}};
    for (const auto& [member, given] : required)
      if (!given) return set_error(ErrorCode::invalid_argument, std::string("vtable->") + member + " is NULL (required)");
    *out = new vsk_skill_store{std::make_shared<HostSkillStore>(*vtable, std::move(name))};
    return VSK_OK;
  });
}

int vsk_skill_content_hash(char** out_hash, const char* skill_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_hash);
    *out_hash = nullptr;
    VSK_REQUIRE(skill_json);
    auto skill = skill_from_json(skill_json);
    if (!skill) return set_error(skill.error());
    *out_hash = duplicate(skill->content_hash());
    return VSK_OK;
  });
}

}  // extern "C"
