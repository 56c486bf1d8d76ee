// JSON-lines export/import of skill memories.
#include "vireskill/memory/skill_io.hpp"

#include <algorithm>
#include <istream>
#include <map>
#include <ostream>
#include <set>
#include <string>

#include "core/json_internal.hpp"

namespace vireskill {
namespace {

namespace jd = json_detail;
using jd::json;

constexpr int kRecordSchema = 1;
constexpr const char* kRecordPrefix = "vireskill.skill_record/";
constexpr long long kMaxTrials = 10'000'000;  // bounds the record_trial replay of a hostile file

struct Record {
  std::size_t line = 0;
  Skill skill;
  int iteration = 1;
  long long trials = 0, successes = 0;
};

Error at_line(std::size_t line, const Error& e) { return Error{e.code, "line " + std::to_string(line) + ": " + e.message}; }

Result<Record> parse_record(const std::string& text, std::size_t line, int default_iteration) {
  auto parsed = jd::parse(text);
  if (!parsed) return parsed.error();
  const json& j = *parsed;
  if (!j.is_object()) return make_error(ErrorCode::parse_error, "expected a JSON object");
  Record r;
  r.line = line;
  const auto schema = j.find("schema");
  const bool is_record =
      schema != j.end() && schema->is_string() && schema->get<std::string>().rfind(kRecordPrefix, 0) == 0;
  if (!is_record) {  // a bare skill document
    auto s = jd::skill_from_value(j);
    if (!s) return s.error();
    r.skill = std::move(s).value();
    r.iteration = default_iteration;
    return r;
  }
  const std::string tag = schema->get<std::string>();
  int version = 0;
  try {
    version = std::stoi(tag.substr(std::string(kRecordPrefix).size()));
  } catch (...) {
    return make_error(ErrorCode::parse_error, "bad schema tag '" + tag + "'");
  }
  if (version > kRecordSchema)
    return make_error(ErrorCode::version_mismatch, "record schema " + std::to_string(version) +
                                                       " is newer than this library supports (" +
                                                       std::to_string(kRecordSchema) + ")");
  if (version < 1) return make_error(ErrorCode::parse_error, "bad schema tag '" + tag + "'");
  auto int_field = [&](const char* key, long long fallback, long long lo, long long hi) -> Result<long long> {
    auto it = j.find(key);
    if (it == j.end()) return fallback;
    if (!it->is_number_integer()) return make_error(ErrorCode::parse_error, std::string(key) + ": expected an integer");
    const long long v = it->get<long long>();
    if (v < lo || v > hi)
      return make_error(ErrorCode::parse_error, std::string(key) + ": " + std::to_string(v) + " is outside " +
                                                    std::to_string(lo) + ".." + std::to_string(hi));
    return v;
  };
  auto it = int_field("iteration", -1, 1, 1'000'000'000);
  if (!it) return it.error();
  if (*it < 0) return make_error(ErrorCode::parse_error, "iteration: missing");
  r.iteration = static_cast<int>(*it);
  auto trials = int_field("trials", 0, 0, kMaxTrials);
  if (!trials) return trials.error();
  auto successes = int_field("successes", 0, 0, kMaxTrials);
  if (!successes) return successes.error();
  if (*successes > *trials) return make_error(ErrorCode::parse_error, "successes exceed trials");
  r.trials = *trials;
  r.successes = *successes;
  const auto sk = j.find("skill");
  if (sk == j.end()) return make_error(ErrorCode::parse_error, "skill: missing");
  auto s = jd::skill_from_value(*sk);
  if (!s) return Error{s.error().code, "skill: " + s.error().message};
  r.skill = std::move(s).value();
  if (r.skill.task_id.empty()) return make_error(ErrorCode::parse_error, "skill.task_id: empty");
  if (r.skill.plan.steps.empty()) return make_error(ErrorCode::parse_error, "skill.plan: empty");
  return r;
}

Result<void> store_record(SkillStore& store, const Record& r) {
  auto v = store.put(r.skill, r.iteration);
  if (!v) return v.error();
  for (long long i = 0; i < r.trials; ++i)
    if (auto t = store.record_trial(r.skill.task_id, v->version, i < r.successes); !t) return t;
  return ok();
}

}  // namespace

Result<ExportReport> export_skills(SkillStore& store, std::ostream& out, const ExportOptions& options) {
  std::vector<TaskId> tasks = options.tasks;
  if (tasks.empty()) {
    auto all = store.tasks();
    if (!all) return all.error();
    tasks = std::move(all).value();
  }
  ExportReport report;
  auto write = [&](const Skill& skill, int iteration, int version, int trials, int successes) -> Result<void> {
    json rec = {{"schema", std::string(kRecordPrefix) + std::to_string(kRecordSchema)},
                {"iteration", iteration},
                {"version", version},
                {"trials", trials},
                {"successes", successes},
                {"skill", jd::to_value(skill)}};
    out << json_detail::dump(rec) << '\n';
    if (!out) return make_error(ErrorCode::io_error, "writing the export stream failed");
    ++report.records;
    return ok();
  };
  // A read error either fails the export or, in partial mode, is listed and
  // the export goes on with the next record. Stream errors always fail.
  auto unreadable = [&](const TaskId& task, int iteration, const Error& e) -> Result<void> {
    if (!options.partial) return e;
    report.problems.push_back({task, iteration, e});
    return ok();
  };
  for (const auto& task : tasks) {
    const std::size_t before = report.records;
    auto hist = store.history(task);
    if (!hist) {
      if (auto u = unreadable(task, 0, hist.error()); !u) return u.error();
      continue;
    }
    if (hist->empty()) {
      if (auto u = unreadable(task, 0, Error{ErrorCode::not_found, "task '" + task + "' has no skill to export"}); !u)
        return u.error();
      continue;
    }
    if (options.scope == ExportOptions::Scope::latest) {
      const SkillVersion& v = hist->back();
      const int it = v.iterations.empty() ? 1 : v.iterations.back();
      auto s = store.get(task);
      if (s && !*s) s = Error{ErrorCode::internal, "task '" + task + "' has history but no skill"};
      if (!s) {
        if (auto u = unreadable(task, it, s.error()); !u) return u.error();
      } else if (auto w = write(**s, it, v.version, v.trials, v.successes); !w) {
        return w.error();
      }
    } else {
      for (const SkillVersion& v : *hist) {
        bool first = true;
        for (int it : v.iterations) {
          auto s = store.get(task, it);
          if (!s) {
            if (auto u = unreadable(task, it, s.error()); !u) return u.error();
            continue;
          }
          // A version replaced by a later one at the same iteration is in no
          // snapshot and cannot be read back through SkillStore: skip it.
          if (!*s || (*s)->content_hash() != v.content_hash) continue;
          if (auto w = write(**s, it, v.version, first ? v.trials : 0, first ? v.successes : 0); !w)
            return w.error();
          first = false;
        }
      }
    }
    if (report.records > before) ++report.tasks;
  }
  out.flush();
  if (!out) return make_error(ErrorCode::io_error, "flushing the export stream failed");
  return report;
}

Result<ImportReport> import_skills(SkillStore& store, std::istream& in, const ImportOptions& options) {
  if (options.default_iteration < 1) return make_error(ErrorCode::invalid_argument, "default_iteration must be >= 1");
  const std::set<TaskId> wanted(options.tasks.begin(), options.tasks.end());
  ImportReport report;
  std::vector<Record> records;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos) continue;
    auto r = parse_record(text, line, options.default_iteration);
    if (!r) {
      if (!options.partial) return at_line(line, r.error());
      report.problems.push_back({line, r.error()});
      continue;
    }
    if (!wanted.empty() && !wanted.count(r->skill.task_id)) {
      ++report.skipped;
      continue;
    }
    records.push_back(std::move(r).value());
  }
  if (in.bad()) return make_error(ErrorCode::io_error, "reading the import stream failed after line " + std::to_string(line));

  if (!options.partial) {
    // Predict put()'s out_of_range before writing anything: iterations must
    // not go below the store's latest for the task, nor decrease in the file.
    std::map<TaskId, int> latest;
    for (const auto& r : records) {
      auto it = latest.find(r.skill.task_id);
      if (it == latest.end()) {
        auto hist = store.history(r.skill.task_id);
        if (!hist) return at_line(r.line, hist.error());
        int max_it = 0;
        for (const auto& v : *hist)
          for (int i : v.iterations) max_it = std::max(max_it, i);
        it = latest.emplace(r.skill.task_id, max_it).first;
      }
      if (r.iteration < it->second)
        return at_line(r.line, make_error(ErrorCode::out_of_range,
                                          "task '" + r.skill.task_id + "' is at iteration " +
                                              std::to_string(it->second) + "; cannot import iteration " +
                                              std::to_string(r.iteration)));
      it->second = r.iteration;
    }
  }
  for (const auto& r : records) {
    if (auto s = store_record(store, r); !s) {
      if (!options.partial) return at_line(r.line, s.error());
      report.problems.push_back({r.line, s.error()});
      continue;
    }
    ++report.records;
  }
  return report;
}

}  // namespace vireskill
