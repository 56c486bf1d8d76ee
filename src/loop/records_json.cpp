#include "loop/records_json.hpp"

#include "core/json_internal.hpp"

namespace vireskill::loop::detail {
using nlohmann::json;


json to_value(const IterationRecord& r) {
  json j = {{"task", r.task},
            {"round", r.round},
            {"iteration", r.iteration},
            {"k", r.k},
            {"seed", r.seed},
            {"success", r.success},
            {"from_memory", r.from_memory},
            {"skill_hash", r.skill_hash},
            {"stored_version", r.stored_version},
            {"action", std::string(to_string(r.action))},
            {"usage", json_detail::usage_to_value(r.usage)},
            {"seconds", r.seconds},
            {"planner_calls", r.planner_calls},
            {"examples", r.examples}};
  j["diagnosis"] = r.diagnosis ? json_detail::to_value(*r.diagnosis) : json(nullptr);
  j["error"] = r.error ? json_detail::to_value(*r.error) : json(nullptr);
  j["response_error"] = r.response_error ? json_detail::to_value(*r.response_error) : json(nullptr);
  return j;
}

Result<IterationRecord> record_from_value(const json& j) {
  namespace jd = json_detail;
  const std::string p = "record";
  return jd::read([&]() -> Result<IterationRecord> {
    IterationRecord r;
    r.task = jd::str_field(j, "task", p);
    r.round = static_cast<int>(jd::integer(jd::field(j, "round", p), p + ".round"));
    r.iteration = static_cast<int>(jd::integer(jd::field(j, "iteration", p), p + ".iteration"));
    r.k = static_cast<int>(jd::integer(jd::field(j, "k", p), p + ".k"));
    r.seed = jd::int_or<std::uint64_t>(j, "seed", p, 0);
    r.success = jd::boolean(jd::field(j, "success", p), p + ".success");
    if (const json* m = jd::optional_field(j, "from_memory")) r.from_memory = jd::boolean(*m, p + ".from_memory");
    r.skill_hash = jd::str_or(j, "skill_hash", p);
    r.stored_version = jd::int_or<int>(j, "stored_version", p, 0);
    const std::string action = jd::str_field(j, "action", p);
    if (!iteration_action_from_string(action, r.action)) jd::fail(p + ".action", "unknown action '" + printable(action, 40) + "'");
    if (const json* sec = jd::optional_field(j, "seconds")) r.seconds = jd::num(*sec, p + ".seconds");
    r.planner_calls = jd::int_or<int>(j, "planner_calls", p, 0);
    r.examples = jd::int_or<int>(j, "examples", p, 0);
    const json& usage = jd::object(jd::field(j, "usage", p), p + ".usage");
    for (const auto& [phase, u] : usage.items()) {
      const std::string up = jd::member_path(p + ".usage", phase);
      ModelUsage m;
      m.calls = static_cast<int>(jd::integer(jd::field(u, "calls", up), up + ".calls"));
      m.prompt_tokens = jd::int_or<long long>(u, "prompt_tokens", up, 0);
      m.completion_tokens = jd::int_or<long long>(u, "completion_tokens", up, 0);
      if (const json* sec = jd::optional_field(u, "seconds")) m.seconds = jd::num(*sec, up + ".seconds");
      m.failed = jd::int_or<int>(u, "failed", up, 0);
      r.usage[phase] = m;
    }
    if (const json* d = jd::optional_field(j, "diagnosis")) {
      auto diagnosis = jd::diagnosis_from_value(*d);
      if (!diagnosis) jd::fail(p + ".diagnosis", diagnosis.error().message);
      r.diagnosis = *diagnosis;
    }
    auto error_of = [&](const char* key) -> std::optional<Error> {
      const json* e = jd::optional_field(j, key);
      if (!e) return std::nullopt;
      const std::string ep = p + "." + key;
      Error err;
      const std::string code = jd::str_field(*e, "code", ep);
      if (!error_code_from_string(code, err.code)) jd::fail(ep + ".code", "unknown error code '" + printable(code, 40) + "'");
      err.message = jd::str_or(*e, "message", ep);
      return err;
    };
    r.error = error_of("error");
    r.response_error = error_of("response_error");
    return r;
  });
}

json to_value(const SnapshotScore& s) {
  return {{"task", s.task},           {"snapshot", s.snapshot},   {"has_skill", s.has_skill},
          {"skill_hash", s.skill_hash}, {"successes", s.successes}, {"trials", s.trials},
          {"rate", s.rate()},         {"reused", s.reused},       {"model_calls", s.model_calls}, {"planner_calls", s.planner_calls}, {"errors", s.errors},
          {"failure_kinds", s.failure_kinds}};
}

Result<SnapshotScore> score_from_value(const json& j) {
  namespace jd = json_detail;
  const std::string p = "score";
  return jd::read([&]() -> Result<SnapshotScore> {
    SnapshotScore s;
    s.task = jd::str_field(j, "task", p);
    s.snapshot = static_cast<int>(jd::integer(jd::field(j, "snapshot", p), p + ".snapshot"));
    s.has_skill = jd::boolean(jd::field(j, "has_skill", p), p + ".has_skill");
    s.skill_hash = jd::str_field(j, "skill_hash", p);
    s.successes = static_cast<int>(jd::integer(jd::field(j, "successes", p), p + ".successes"));
    s.trials = static_cast<int>(jd::integer(jd::field(j, "trials", p), p + ".trials"));
    if (const json* r = jd::optional_field(j, "reused")) s.reused = jd::boolean(*r, p + ".reused");
    s.model_calls = jd::int_or<int>(j, "model_calls", p, 0);
    s.planner_calls = jd::int_or<int>(j, "planner_calls", p, 0);
    s.errors = jd::int_or<int>(j, "errors", p, 0);
    const json& kinds = jd::array(jd::field(j, "failure_kinds", p), p + ".failure_kinds");
    for (std::size_t i = 0; i < kinds.size(); ++i) s.failure_kinds.push_back(jd::str(kinds[i], jd::element_path(p + ".failure_kinds", i)));
    if (s.snapshot < 1 || s.trials < 0 || s.successes < 0 || s.successes > s.trials)
      jd::fail(p, "counts out of range");
    return s;
  });
}

}  // namespace vireskill::loop::detail
