#include "loop/records_json.hpp"

#include "core/json_internal.hpp"

namespace vireskill::loop::detail {
using nlohmann::json;

namespace {
json usage_value(const std::map<std::string, ModelUsage>& usage) {
  json u = json::object();
  for (const auto& [phase, x] : usage)
    u[phase] = {{"calls", x.calls},
                {"prompt_tokens", x.prompt_tokens},
                {"completion_tokens", x.completion_tokens},
                {"seconds", x.seconds},
                {"failed", x.failed}};
  return u;
}
}  // namespace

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
            {"usage", usage_value(r.usage)},
            {"seconds", r.seconds}};
  j["diagnosis"] = r.diagnosis ? json_detail::to_value(*r.diagnosis) : json(nullptr);
  j["error"] = r.error ? json_detail::to_value(*r.error) : json(nullptr);
  return j;
}

Result<IterationRecord> record_from_value(const json& j) {
  try {
    IterationRecord r;
    r.task = j.at("task").get<std::string>();
    r.round = j.at("round").get<int>();
    r.iteration = j.at("iteration").get<int>();
    r.k = j.at("k").get<int>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.success = j.at("success").get<bool>();
    r.from_memory = j.value("from_memory", false);
    r.skill_hash = j.value("skill_hash", "");
    r.stored_version = j.value("stored_version", 0);
    if (!iteration_action_from_string(j.at("action").get<std::string>(), r.action))
      return make_error(ErrorCode::parse_error, "iteration record: unknown action '" +
                                                    printable(j.at("action").get<std::string>(), 40) + "'");
    r.seconds = j.value("seconds", 0.0);
    for (const auto& [phase, u] : j.at("usage").items())
      r.usage[phase] = ModelUsage{u.at("calls").get<int>(), u.at("prompt_tokens").get<long long>(),
                                  u.at("completion_tokens").get<long long>(), u.value("seconds", 0.0),
                                  u.value("failed", 0)};
    if (j.contains("diagnosis") && !j["diagnosis"].is_null()) {
      auto d = json_detail::diagnosis_from_value(j["diagnosis"]);
      if (!d) return d.error();
      r.diagnosis = *d;
    }
    if (j.contains("error") && !j["error"].is_null()) {
      Error e;
      if (!error_code_from_string(j["error"].at("code").get<std::string>(), e.code))
        return make_error(ErrorCode::parse_error, "unknown error code in record");
      e.message = j["error"].value("message", "");
      r.error = e;
    }
    return r;
  } catch (const std::exception& e) {
    return make_error(ErrorCode::parse_error, std::string("iteration record: ") + e.what());
  }
}

json to_value(const SnapshotScore& s) {
  return {{"task", s.task},           {"snapshot", s.snapshot},   {"has_skill", s.has_skill},
          {"skill_hash", s.skill_hash}, {"successes", s.successes}, {"trials", s.trials},
          {"rate", s.rate()},         {"reused", s.reused},       {"model_calls", s.model_calls},
          {"failure_kinds", s.failure_kinds}};
}

Result<SnapshotScore> score_from_value(const json& j) {
  try {
    SnapshotScore s;
    s.task = j.at("task").get<std::string>();
    s.snapshot = j.at("snapshot").get<int>();
    s.has_skill = j.at("has_skill").get<bool>();
    s.skill_hash = j.at("skill_hash").get<std::string>();
    s.successes = j.at("successes").get<int>();
    s.trials = j.at("trials").get<int>();
    s.reused = j.value("reused", false);
    s.model_calls = j.value("model_calls", 0);
    s.failure_kinds = j.at("failure_kinds").get<std::vector<std::string>>();
    if (s.snapshot < 1 || s.trials < 0 || s.successes < 0 || s.successes > s.trials)
      return make_error(ErrorCode::parse_error, "snapshot score: counts out of range");
    return s;
  } catch (const std::exception& e) {
    return make_error(ErrorCode::parse_error, std::string("snapshot score: ") + e.what());
  }
}

}  // namespace vireskill::loop::detail
