// vsk_skill_store: the SQLite skill memory.
#include "capi/src/internal.hpp"
#include "core/json_internal.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

struct vsk_skill_store {
  std::unique_ptr<vireskill::SqliteSkillStore> store;
};

using namespace vireskill;
using namespace vireskill::capi;
namespace jd = vireskill::json_detail;

extern "C" {

int vsk_skill_store_open(vsk_skill_store** out, const vsk_skill_store_options* options) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(options, "options")) return rc;
    VSK_REQUIRE(options->path);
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

void vsk_skill_store_close(vsk_skill_store* store) { delete store; }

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
    jd::json a = jd::json::array();
    for (const auto& v : *h)
      a.push_back({{"version", v.version},
                   {"iterations", v.iterations},
                   {"content_hash", v.content_hash},
                   {"trials", v.trials},
                   {"successes", v.successes},
                   {"strategy", v.provenance.strategy}});
    *out_json = duplicate(a.dump(-1, ' ', false, jd::json::error_handler_t::replace));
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
    *out_json = duplicate(jd::json(*t).dump(-1, ' ', false, jd::json::error_handler_t::replace));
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

}  // extern "C"
