/* A C host brings its own planner, reflector and skill store (issue 33):
 * vsk_planner_create / vsk_reflector_create / vsk_skill_store_create under
 * vsk_train, on the C example world with its RGB-D camera. The planner and
 * reflector wrap the library's offline planner and perception reflector (as
 * a lab's would wrap its own model) and count their calls; the store is a
 * plain C store that keeps the store contract itself. Checked: every part is
 * used, ViReSkill repairs failures through the host's reflector and beats
 * Retry, the host's store holds the skills and works with the vsk_skill_store_*
 * functions, and bad vtables and bad replies are typed errors. C11, warnings
 * as errors. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_world.h"
#include "check.h"
#include "vireskill/vireskill.h"

/* ---- test helpers: strings the host hands back stay alive until destroy ---- */

typedef struct {
  char** items;
  size_t count, capacity;
  pthread_mutex_t mutex;
} keeper;

static void keeper_init(keeper* k) {
  memset(k, 0, sizeof *k);
  pthread_mutex_init(&k->mutex, NULL);
}
static const char* keep(keeper* k, char* text) {
  pthread_mutex_lock(&k->mutex);
  if (k->count == k->capacity) {
    k->capacity = k->capacity ? 2 * k->capacity : 64;
    k->items = realloc(k->items, k->capacity * sizeof *k->items);
  }
  k->items[k->count++] = text;
  pthread_mutex_unlock(&k->mutex);
  return text;
}
static void keeper_free(keeper* k) {
  for (size_t i = 0; i < k->count; ++i) free(k->items[i]);
  free(k->items);
  pthread_mutex_destroy(&k->mutex);
}
static char* copy_of(const char* s, size_t n) {
  char* out = malloc(n + 1);
  memcpy(out, s, n);
  out[n] = 0;
  return out;
}

/* The JSON value after `"key":` at `p` (array, object, string or scalar), malloc'd. */
static char* value_at(const char* p) {
  while (*p == ' ') ++p;
  const char* q = p;
  if (*q == '[' || *q == '{') {
    int depth = 0, in_string = 0;
    for (; *q; ++q) {
      if (in_string) {
        if (*q == '\\') ++q;
        else if (*q == '"') in_string = 0;
        continue;
      }
      if (*q == '"') in_string = 1;
      else if (*q == '[' || *q == '{') ++depth;
      else if ((*q == ']' || *q == '}') && --depth == 0) {
        ++q;
        break;
      }
    }
  } else if (*q == '"') {
    for (++q; *q && *q != '"'; ++q)
      if (*q == '\\') ++q;
    if (*q) ++q;
  } else {
    while (*q && *q != ',' && *q != '}' && *q != ']') ++q;
  }
  return copy_of(p, (size_t)(q - p));
}
/* The first (or, `last` = 1, the last) member `key` in `text`; the library
 * writes compact JSON with sorted keys, so a top-level member that sorts
 * after every nested object is the last occurrence. */
static char* member(const char* text, const char* key, int last) {
  char pattern[96];
  snprintf(pattern, sizeof pattern, "\"%s\":", key);
  const char* found = NULL;
  for (const char* p = strstr(text, pattern); p; p = strstr(p + 1, pattern)) {
    found = p;
    if (!last) break;
  }
  return found ? value_at(found + strlen(pattern)) : NULL;
}
/* A string member without its quotes. */
static void string_member(const char* text, const char* key, char* out, size_t size) {
  char* v = member(text, key, 0);
  out[0] = 0;
  if (v && v[0] == '"') snprintf(out, size, "%.*s", (int)(strlen(v) - 2), v + 1);
  free(v);
}

/* ---- the host's planner: the offline planner, counted ---- */

typedef struct {
  vsk_planner* inner;
  int plans, replans, garbage;
  int destroyed;
  char error[512];
  keeper replies;
  pthread_mutex_t mutex;
} host_planner;

static const char* keep_library_text(keeper* k, char* text) {
  char* copy = copy_of(text, strlen(text));
  vsk_free(text);
  return keep(k, copy);
}

static int planner_plan(void* ud, const char* task, const char* context, const char** out) {
  host_planner* h = ud;
  if (h->garbage) {
    *out = "{\"steps\": [oops";
    return 0;
  }
  char* names = member(context, "object_names", 1);
  char* seed = member(context, "seed", 1);
  char* plan = NULL;
  const int rc = vsk_planner_plan(&plan, h->inner, task, names, strtoull(seed, NULL, 10));
  free(names);
  free(seed);
  pthread_mutex_lock(&h->mutex);
  ++h->plans;
  if (rc) snprintf(h->error, sizeof h->error, "%s", vsk_last_error_message());
  pthread_mutex_unlock(&h->mutex);
  if (rc) return rc;
  *out = keep_library_text(&h->replies, plan);
  return 0;
}

static int planner_replan(void* ud, const char* task, const char* failed, const char* diagnosis, const char* context,
                          const char** out) {
  host_planner* h = ud;
  char* names = member(context, "object_names", 1);
  char* seed = member(context, "seed", 1);
  char* attempt = member(context, "attempt", 0);
  char* plan = NULL;
  const int rc = vsk_planner_replan(&plan, h->inner, task, failed, diagnosis, names, strtoull(seed, NULL, 10),
                                    (int32_t)atoi(attempt));
  free(names);
  free(seed);
  free(attempt);
  pthread_mutex_lock(&h->mutex);
  ++h->replans;
  if (rc) snprintf(h->error, sizeof h->error, "%s", vsk_last_error_message());
  pthread_mutex_unlock(&h->mutex);
  if (rc) return rc;
  *out = keep_library_text(&h->replies, plan);
  return 0;
}

static const char* planner_error(void* ud) { return ((host_planner*)ud)->error; }
static void planner_destroy(void* ud) { ++((host_planner*)ud)->destroyed; }

/* ---- the host's reflector: the perception reflector, counted ---- */

typedef struct {
  vsk_reflector* inner;
  int calls, destroyed;
  char error[512];
  keeper replies;
  pthread_mutex_t mutex;
} host_reflector;

static int reflector_diagnose(void* ud, const char* task, const char* skill, const vsk_rollout* rollout,
                              const char** out) {
  host_reflector* h = ud;
  size_t frames = 0;
  int rc = vsk_rollout_frame_count(&frames, rollout);
  char* reflection = NULL;
  if (rc == VSK_OK) rc = vsk_reflector_diagnose(&reflection, h->inner, task, skill, rollout, NULL);
  pthread_mutex_lock(&h->mutex);
  ++h->calls;
  if (rc) snprintf(h->error, sizeof h->error, "%s", vsk_last_error_message());
  pthread_mutex_unlock(&h->mutex);
  if (rc) return rc;
  *out = keep(&h->replies, member(reflection, "diagnosis", 0));
  vsk_free(reflection);
  return 0;
}
static const char* reflector_error(void* ud) { return ((host_reflector*)ud)->error; }
static void reflector_destroy(void* ud) { ++((host_reflector*)ud)->destroyed; }

/* ---- the host's skill store: versions and puts in arrays, the contract kept here ---- */

enum { kMaxVersions = 64, kMaxPuts = 512, kMaxKeys = 1024 };
typedef struct {
  char task[128];
  int version;
  char* skill;
  char hash[96];
  int trials, successes;
} store_version;
typedef struct {
  int version_index, iteration;
} store_put;
typedef struct {
  char name[64];
  store_version versions[kMaxVersions];
  int version_count;
  store_put puts[kMaxPuts];
  int put_count;
  char keys[kMaxKeys][80];
  int key_count;
  int destroyed;
  char error[256];
  keeper replies;
  pthread_mutex_t mutex;
} host_store;

/* The index of the task's version current after its last put at or before `as_of` (< 0: any), or -1. */
static int current_version(const host_store* s, const char* task, int as_of) {
  int found = -1;
  for (int i = 0; i < s->put_count; ++i) {
    const store_version* v = &s->versions[s->puts[i].version_index];
    if (strcmp(v->task, task) == 0 && (as_of < 0 || s->puts[i].iteration <= as_of)) found = s->puts[i].version_index;
  }
  return found;
}

static int store_put_skill(void* ud, const char* skill, int32_t iteration, int32_t* out_version) {
  host_store* s = ud;
  char task[128];
  string_member(skill, "task_id", task, sizeof task);
  char* hash = NULL;
  if (vsk_skill_content_hash(&hash, skill) != VSK_OK) {
    snprintf(s->error, sizeof s->error, "%s", vsk_last_error_message());
    return 1;
  }
  pthread_mutex_lock(&s->mutex);
  int rc = 0;
  int latest_iteration = 0;
  for (int i = 0; i < s->put_count; ++i)
    if (strcmp(s->versions[s->puts[i].version_index].task, task) == 0) latest_iteration = s->puts[i].iteration;
  const int current = current_version(s, task, -1);
  if (iteration < latest_iteration) {
    snprintf(s->error, sizeof s->error, "iteration %d is below the task's latest (%d)", iteration, latest_iteration);
    rc = 2;
  } else if (s->put_count == kMaxPuts || s->version_count == kMaxVersions) {
    snprintf(s->error, sizeof s->error, "the test store is full");
    rc = 3;
  } else {
    int index = current;
    if (current < 0 || strcmp(s->versions[current].hash, hash) != 0) {  /* new content: a new version */
      store_version* v = &s->versions[s->version_count];
      memset(v, 0, sizeof *v);
      snprintf(v->task, sizeof v->task, "%s", task);
      snprintf(v->hash, sizeof v->hash, "%s", hash);
      v->skill = copy_of(skill, strlen(skill));
      v->version = current < 0 ? 1 : s->versions[current].version + 1;
      index = s->version_count++;
    }
    s->puts[s->put_count].version_index = index;
    s->puts[s->put_count].iteration = iteration;
    ++s->put_count;
    *out_version = s->versions[index].version;
  }
  pthread_mutex_unlock(&s->mutex);
  vsk_free(hash);
  return rc;
}

static int store_get(void* ud, const char* task, int32_t as_of, const char** out) {
  host_store* s = ud;
  pthread_mutex_lock(&s->mutex);
  const int i = current_version(s, task, as_of);
  *out = i < 0 ? NULL : s->versions[i].skill; /* stable until the store is freed */
  pthread_mutex_unlock(&s->mutex);
  return 0;
}

static int store_history(void* ud, const char* task, const char** out) {
  host_store* s = ud;
  pthread_mutex_lock(&s->mutex);
  size_t size = 64 + (size_t)s->version_count * 256 + (size_t)s->put_count * 12;
  char* text = malloc(size);
  size_t n = (size_t)snprintf(text, size, "[");
  int first = 1;
  for (int i = 0; i < s->version_count; ++i) {
    const store_version* v = &s->versions[i];
    if (strcmp(v->task, task) != 0) continue;
    n += (size_t)snprintf(text + n, size - n, "%s{\"version\": %d, \"trials\": %d, \"successes\": %d, \"iterations\": [",
                          first ? "" : ", ", v->version, v->trials, v->successes);
    first = 0;
    int first_iteration = 1;
    for (int p = 0; p < s->put_count; ++p)
      if (s->puts[p].version_index == i) {
        n += (size_t)snprintf(text + n, size - n, "%s%d", first_iteration ? "" : ", ", s->puts[p].iteration);
        first_iteration = 0;
      }
    n += (size_t)snprintf(text + n, size - n, "]}"); /* no content_hash: the library computes it */
  }
  snprintf(text + n, size - n, "]");
  pthread_mutex_unlock(&s->mutex);
  *out = keep(&s->replies, text);
  return 0;
}

static int store_record_trial(void* ud, const char* task, int32_t version, int success, const char* key) {
  host_store* s = ud;
  pthread_mutex_lock(&s->mutex);
  int rc = 4;
  snprintf(s->error, sizeof s->error, "no version %d of '%s'", version, task);
  for (int i = 0; i < s->version_count; ++i) {
    store_version* v = &s->versions[i];
    if (strcmp(v->task, task) != 0 || v->version != version) continue;
    rc = 0;
    char slot[80];
    snprintf(slot, sizeof slot, "%d/%s", i, key ? key : "");
    int seen = 0;
    for (int k = 0; key && k < s->key_count && !seen; ++k) seen = strcmp(s->keys[k], slot) == 0;
    if (seen) break;
    if (key && s->key_count < kMaxKeys) snprintf(s->keys[s->key_count++], sizeof s->keys[0], "%s", slot);
    ++v->trials;
    v->successes += success != 0;
    break;
  }
  pthread_mutex_unlock(&s->mutex);
  return rc;
}

static int store_tasks(void* ud, const char** out) {
  host_store* s = ud;
  pthread_mutex_lock(&s->mutex);
  size_t size = 16 + (size_t)s->version_count * 140;
  char* text = malloc(size);
  size_t n = (size_t)snprintf(text, size, "[");
  /* sorted, unique: pick the smallest name above the last one written */
  const char* last = "";
  for (;;) {
    const char* next = NULL;
    for (int i = 0; i < s->version_count; ++i)
      if (strcmp(s->versions[i].task, last) > 0 && (!next || strcmp(s->versions[i].task, next) < 0))
        next = s->versions[i].task;
    if (!next) break;
    n += (size_t)snprintf(text + n, size - n, "%s\"%s\"", n > 1 ? ", " : "", next);
    last = next;
  }
  snprintf(text + n, size - n, "]");
  pthread_mutex_unlock(&s->mutex);
  *out = keep(&s->replies, text);
  return 0;
}

static const char* store_error(void* ud) { return ((host_store*)ud)->error; }
static void store_destroy(void* ud) { ++((host_store*)ud)->destroyed; }

static void store_init(host_store* s, const char* name) {
  memset(s, 0, sizeof *s);
  snprintf(s->name, sizeof s->name, "%s", name);
  keeper_init(&s->replies);
  pthread_mutex_init(&s->mutex, NULL);
}
static void store_free(host_store* s) {
  for (int i = 0; i < s->version_count; ++i) free(s->versions[i].skill);
  keeper_free(&s->replies);
  pthread_mutex_destroy(&s->mutex);
}
static vsk_skill_store_vtable store_vtable(host_store* s) {
  vsk_skill_store_vtable v = VSK_SKILL_STORE_VTABLE_INIT;
  v.user_data = s;
  v.name = s->name;
  v.put = store_put_skill;
  v.get = store_get;
  v.history = store_history;
  v.record_trial = store_record_trial;
  v.tasks = store_tasks;
  v.last_error = store_error;
  v.destroy = store_destroy;
  return v;
}

/* One store per strategy of each run: vireskill's and retry's. */
static host_store stores[2];
static int store_factory(void* ud, const char* strategy, vsk_skill_store** out) {
  (void)ud;
  host_store* s = strcmp(strategy, "vireskill") == 0 ? &stores[0] : &stores[1];
  store_free(s);
  store_init(s, strategy);
  vsk_skill_store_vtable v = store_vtable(s);
  return vsk_skill_store_create(out, &v);
}

static void test_bad_vtables(void) {
  vsk_planner* p = NULL;
  vsk_planner_vtable pv = VSK_PLANNER_VTABLE_INIT;
  pv.name = "x";
  pv.plan = planner_plan;
  CHECK(vsk_planner_create(&p, &pv) == VSK_EINVAL && p == NULL);
  CHECK(strstr(vsk_last_error_message(), "replan") != NULL);
  pv.replan = planner_replan;
  pv.struct_size = 8;
  CHECK(vsk_planner_create(&p, &pv) == VSK_EVERSION);
  pv.struct_size = sizeof pv;
  pv.name = "";
  CHECK(vsk_planner_create(&p, &pv) == VSK_EINVAL && strstr(vsk_last_error_message(), "name") != NULL);

  vsk_reflector* r = NULL;
  vsk_reflector_vtable rv = VSK_REFLECTOR_VTABLE_INIT;
  rv.name = "r";
  CHECK(vsk_reflector_create(&r, &rv) == VSK_EINVAL && strstr(vsk_last_error_message(), "diagnose") != NULL);
  rv.diagnose = reflector_diagnose;
  rv.needs = 1u << 9;
  CHECK(vsk_reflector_create(&r, &rv) == VSK_EINVAL && strstr(vsk_last_error_message(), "unknown bits") != NULL);

  host_store s;
  store_init(&s, "bad");
  vsk_skill_store_vtable sv = store_vtable(&s);
  sv.history = NULL;
  vsk_skill_store* st = NULL;
  CHECK(vsk_skill_store_create(&st, &sv) == VSK_EINVAL && strstr(vsk_last_error_message(), "history") != NULL);
  store_free(&s);
  char* hash = NULL;
  CHECK(vsk_skill_content_hash(&hash, "{\"task_id\": ") == VSK_EPARSE && hash == NULL);
}

/* A store the library filled, through the library's store functions:
 * history with the hashes it computed, snapshot, export, typed errors. */
static void check_store_functions(host_store* s, const char* dir) {
  vsk_skill_store_vtable sv = store_vtable(s);
  sv.destroy = NULL; /* this handle is the test's, not a run's */
  vsk_skill_store* handle = NULL;
  CHECK(vsk_skill_store_create(&handle, &sv) == VSK_OK);
  char* json = NULL;
  CHECK(vsk_skill_store_history(&json, handle, "c/block_on_plate") == VSK_OK);
  CHECK(json && strstr(json, "\"content_hash\":\"") != NULL && strstr(json, "\"content_hash\":\"\"") == NULL);
  vsk_free(json);
  CHECK(vsk_skill_store_snapshot(&json, handle, -1) == VSK_OK && strstr(json, "c/block_on_plate") != NULL);
  vsk_free(json);
  char path[1024];
  snprintf(path, sizeof path, "%s/host_store.jsonl", dir);
  CHECK(vsk_skill_store_export(&json, handle, path, 0) == VSK_OK && strstr(json, "\"records\":0") == NULL);
  vsk_free(json);
  /* The contract's errors come back typed, with the host's words. */
  int32_t version = 0;
  CHECK(vsk_skill_store_put(&version, handle, s->versions[0].skill, 0) == VSK_EINVAL);
  CHECK(vsk_skill_store_record_trial(handle, "c/block_on_plate", 99, 1, NULL) == VSK_EUSER);
  CHECK(strstr(vsk_last_error_message(), "no version 99") != NULL);
  vsk_skill_store_destroy(handle);
}

int main(int argc, char** argv) {
  const char* dir = argc > 1 ? argv[1] : ".";
  test_bad_vtables();
  store_init(&stores[0], "vireskill");
  store_init(&stores[1], "retry");

  host_planner planner;
  memset(&planner, 0, sizeof planner);
  keeper_init(&planner.replies);
  pthread_mutex_init(&planner.mutex, NULL);
  CHECK(vsk_planner_create_offline(&planner.inner) == VSK_OK);
  vsk_planner_vtable pv = VSK_PLANNER_VTABLE_INIT;
  pv.user_data = &planner;
  pv.name = "c-planner";
  pv.plan = planner_plan;
  pv.replan = planner_replan;
  pv.last_error = planner_error;
  pv.destroy = planner_destroy;
  vsk_planner* host_plans = NULL;
  CHECK(vsk_planner_create(&host_plans, &pv) == VSK_OK);

  host_reflector reflector;
  memset(&reflector, 0, sizeof reflector);
  keeper_init(&reflector.replies);
  pthread_mutex_init(&reflector.mutex, NULL);
  CHECK(vsk_reflector_create_perception(&reflector.inner, NULL) == VSK_OK);
  vsk_reflector_vtable rv = VSK_REFLECTOR_VTABLE_INIT;
  rv.user_data = &reflector;
  rv.name = "c-reflector";
  rv.needs = VSK_SENSORS_FRAMES | VSK_SENSORS_PERCEPTION;
  rv.diagnose = reflector_diagnose;
  rv.last_error = reflector_error;
  rv.destroy = reflector_destroy;
  vsk_reflector* host_reflects = NULL;
  CHECK(vsk_reflector_create(&host_reflects, &rv) == VSK_OK);

  c_world_options seeing = {2, 3.0};
  vsk_run_options o = VSK_RUN_OPTIONS_INIT;
  o.make_environment = c_world_factory;
  o.environment_user_data = &seeing;
  o.planner = host_plans;
  o.reflector = host_reflects;
  o.make_store = store_factory;

  double vireskill = 0, retry = 0;
  int repaired = 0, runs = 0, stored = 0, checked_functions = 0;
  for (int seed = 1; seed <= 6; ++seed) {
    char* report = train_vireskill_and_retry(dir, "host", seed, &o);
    CHECK(report != NULL);
    if (!report) continue;
    ++runs;
    CHECK(strstr(report, "host planner c-planner + host reflector c-reflector") != NULL);
    CHECK(strstr(report, "\"failures_not_diagnosed\":0") != NULL);
    const double v = last_rate(report, "vireskill"), r = last_rate(report, "retry");
    CHECK(v >= 0 && r >= 0);
    vireskill += v;
    retry += r;
    if (strstr(report, "\"action\":\"replanned\"")) ++repaired;
    stored += stores[0].put_count + stores[1].put_count;
    if (!checked_functions && stores[0].put_count) check_store_functions(&stores[0], dir), checked_functions = 1;
    vsk_free(report);
  }
  CHECK(runs == 6);
  printf("host planner: %d plans, %d repairs; host reflector: %d diagnoses; host stores: %d puts\n", planner.plans,
         planner.replans, reflector.calls, stored);
  printf("a C host's own parts over 6 seeds: vireskill %.2f, retry %.2f, %d runs repaired\n", vireskill / 6,
         retry / 6, repaired);
  CHECK(planner.plans > 0 && planner.replans > 0);
  CHECK(reflector.calls > 0);
  CHECK(stored > 0 && checked_functions);
  CHECK(repaired >= 1);
  CHECK(vireskill > retry);
  CHECK(stores[0].destroyed == 1 && stores[1].destroyed == 1); /* the run closed what the factory made */
  CHECK(planner.destroyed == 0 && reflector.destroyed == 0);   /* borrowed: still the host's */

  /* A reflector that needs what the world lacks is refused before training. */
  rv.needs = VSK_SENSORS_STATE;
  rv.destroy = NULL;
  vsk_reflector* state_reflector = NULL;
  CHECK(vsk_reflector_create(&state_reflector, &rv) == VSK_OK);
  o.reflector = state_reflector;
  const int plans_before = planner.plans;
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/needs\", \"rounds\": 1, \"iterations\": 1, "
           "\"trials\": 1, \"fresh\": true}",
           kTask, dir);
  char* report = NULL;
  CHECK(vsk_train(&report, config, &o) == VSK_EUNSUPPORTED && report == NULL);
  CHECK(strstr(vsk_last_error_message(), "state") != NULL);
  CHECK(planner.plans == plans_before);
  vsk_reflector_destroy(state_reflector);

  /* A planner whose reply is not a plan: a typed error naming it. */
  planner.garbage = 1;
  char* plan = NULL;
  CHECK(vsk_planner_plan(&plan, host_plans, kTask, "[\"red block\", \"plate\"]", 1) == VSK_EBADRESPONSE && plan == NULL);
  CHECK(strstr(vsk_last_error_message(), "host planner 'c-planner' plan") != NULL);
  planner.garbage = 0;

  vsk_planner_destroy(host_plans);
  vsk_reflector_destroy(host_reflects);
  CHECK(planner.destroyed == 1 && reflector.destroyed == 1);
  vsk_planner_destroy(planner.inner);
  vsk_reflector_destroy(reflector.inner);
  keeper_free(&planner.replies);
  keeper_free(&reflector.replies);
  store_free(&stores[0]);
  store_free(&stores[1]);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
