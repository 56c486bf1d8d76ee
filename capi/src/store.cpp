// vsk_skill_store: the skill memory (SQLite, or PostgreSQL by URL).
#include <fstream>

#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_skill_store_create_sql(vsk_skill_store** out, const vsk_skill_store_options* options) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(options, "options")) return rc;
    VSK_REQUIRE(options->path);
    auto locator = parse_store_locator(options->path);
    if (!locator) return set_error(locator.error());
    if (locator->kind == StoreLocator::Kind::postgresql) {
      auto s = open_skill_memory(options->path, {.create_if_missing = options->create_if_missing != 0,
                                                 .read_only = options->read_only != 0});
      if (!s) return set_error(s.error());
      *out = new vsk_skill_store{std::move(*s)};
      return VSK_OK;
    }
    SqliteStoreOptions o;
    o.path = options->path;
    o.create_if_missing = options->create_if_missing != 0;
    o.read_only = options->read_only != 0;
    o.busy_timeout_ms = options->busy_timeout_ms;
    auto s = SqliteSkillStore::open(o);
    if (!s) return set_error(s.error());
    *out = new vsk_skill_store{std::move(*s)};
    return VSK_OK;
  });
}

void vsk_skill_store_destroy(vsk_skill_store* store) { delete store; }

int vsk_skill_store_put(int32_t* out_version, vsk_skill_store* store, const char* skill_json, int32_t iteration) {
  return guarded([&]() -> int {
    VSK_REQUIRE(store);
    VSK_REQUIRE(skill_json);
    auto skill = skill_from_json(skill_json);
    if (!skill) return set_error(skill.error());
    auto v = store->store->put(*skill, iteration);
    if (!v) return set_error(v.error());
    if (out_version) *out_version = v->version;
    return VSK_OK;
  });
}

int vsk_skill_store_get(char** out_skill_json, vsk_skill_store* store, const char* task_id, int32_t as_of) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_skill_json);
    *out_skill_json = nullptr;
    VSK_REQUIRE(store);
    VSK_REQUIRE(task_id);
    auto s = store->store->get(task_id, as_of < 0 ? std::nullopt : std::optional<int>(as_of));
    if (!s) return set_error(s.error());
    if (*s) *out_skill_json = duplicate(to_json(**s));
    return VSK_OK;
  });
}

int vsk_skill_store_history(char** out_json, vsk_skill_store* store, const char* task_id) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(store);
    VSK_REQUIRE(task_id);
    auto h = store->store->history(task_id);
    if (!h) return set_error(h.error());
    json a = json::array();
    for (const auto& v : *h)
      a.push_back({{"version", v.version},
                   {"iterations", v.iterations},
                   {"content_hash", v.content_hash},
                   {"trials", v.trials},
                   {"successes", v.successes},
                   {"strategy", v.provenance.strategy}});
    *out_json = duplicate(dump(a));
    return VSK_OK;
  });
}

int vsk_skill_store_tasks(char** out_json, vsk_skill_store* store) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(store);
    auto t = store->store->tasks();
    if (!t) return set_error(t.error());
    *out_json = duplicate(dump(json(*t)));
    return VSK_OK;
  });
}

int vsk_skill_store_record_trial(vsk_skill_store* store, const char* task_id, int32_t version, int success,
                                 const char* trial_key) {
  return guarded([&]() -> int {
    VSK_REQUIRE(store);
    VSK_REQUIRE(task_id);
    auto r = store->store->record_trial(task_id, version, success != 0, trial_key ? trial_key : "");
    if (!r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_skill_store_snapshot(char** out_json, vsk_skill_store* store, int32_t iteration) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(store);
    auto skills = store->store->snapshot(iteration < 0 ? std::nullopt : std::optional<int>(iteration));
    if (!skills) return set_error(skills.error());
    json o = json::object();
    for (const auto& s : *skills) o[s.task_id] = jd::to_value(s);
    *out_json = duplicate(dump(o));
    return VSK_OK;
  });
}

int vsk_skill_store_export(char** out_report_json, vsk_skill_store* store, const char* path, int flags) {
  return guarded([&]() -> int {
    if (out_report_json) *out_report_json = nullptr;
    VSK_REQUIRE(store);
    VSK_REQUIRE(path);
    if (flags & ~(VSK_EXPORT_LATEST_ONLY | VSK_EXPORT_PARTIAL))
      return set_error(ErrorCode::invalid_argument, "vsk_skill_store_export: unknown flags " + std::to_string(flags) +
                                                        " (VSK_EXPORT_LATEST_ONLY | VSK_EXPORT_PARTIAL)");
    // Written beside the target and renamed, so a failed export never leaves half a file.
    const std::string temporary = std::string(path) + ".partial";
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) return set_error(ErrorCode::io_error, "cannot write '" + printable(path, 300) + "'");
    ExportOptions o;
    o.scope = (flags & VSK_EXPORT_LATEST_ONLY) ? ExportOptions::Scope::latest : ExportOptions::Scope::history;
    o.partial = (flags & VSK_EXPORT_PARTIAL) != 0;
    auto r = export_skills(*store->store, out, o);
    out.close();
    if (!r || !out) {
      std::remove(temporary.c_str());
      if (!r) return set_error(r.error());
      return set_error(ErrorCode::io_error, "writing '" + printable(path, 300) + "' failed");
    }
    if (std::rename(temporary.c_str(), path) != 0) {
      std::remove(temporary.c_str());
      return set_error(ErrorCode::io_error, "cannot rename the export into '" + printable(path, 300) + "'");
    }
    json problems = json::array();
    for (const auto& p : r->problems)
      problems.push_back({{"task", p.task}, {"iteration", p.iteration}, {"message", p.error.describe()}});
    if (out_report_json)
      *out_report_json = duplicate(dump({{"tasks", r->tasks}, {"records", r->records}, {"errors", problems}}));
    return VSK_OK;
  });
}

int vsk_skill_store_import(char** out_report_json, vsk_skill_store* store, const char* path, int partial) {
  return guarded([&]() -> int {
    if (out_report_json) *out_report_json = nullptr;
    VSK_REQUIRE(store);
    VSK_REQUIRE(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) return set_error(ErrorCode::not_found, "cannot read '" + printable(path, 300) + "'");
    ImportOptions o;
    o.partial = partial != 0;
    auto r = import_skills(*store->store, in, o);
    if (!r) return set_error(r.error());
    json problems = json::array();
    for (const auto& p : r->problems) problems.push_back({{"line", p.line}, {"message", p.error.describe()}});
    if (out_report_json)
      *out_report_json = duplicate(dump({{"records", r->records}, {"skipped", r->skipped}, {"errors", problems}}));
    return VSK_OK;
  });
}

}  // extern "C"
