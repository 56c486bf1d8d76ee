/* The C ABI from C: conventions, errors, the skill store, a C world under the
 * executor and the offline planner, a training run with progress and a
 * cancelled one, and two threads. Compiled as C11 with -Wall -Wextra
 * -Werror -pedantic. Exit 0 when every check passes; prints "N passed,
 * M failed". */
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_world.h"
#include "check.h"
#include "vireskill/vireskill.h"


static void test_conventions(void) {
  CHECK(vsk_version_number() == VSK_VERSION_NUMBER);
  CHECK(strcmp(vsk_version_string(), VSK_VERSION_STRING) == 0);
  CHECK(strcmp(vsk_error_code_name(VSK_OK), "ok") == 0);
  CHECK(strcmp(vsk_error_code_name(VSK_EINVAL), "invalid_argument") == 0);
  CHECK(strcmp(vsk_error_code_name(VSK_EUSER), "user") == 0);
  CHECK(strcmp(vsk_error_code_name(VSK_EBUSY), "busy") == 0);
  CHECK(strcmp(vsk_error_code_name(-999), "unknown") == 0);
  CHECK(strcmp(vsk_error_code_name(7), "unknown") == 0);
  vsk_free(NULL);
  vsk_environment_destroy(NULL);
  vsk_skill_store_destroy(NULL);
  vsk_planner_destroy(NULL);
  vsk_executor_destroy(NULL);
  vsk_cancel_destroy(NULL);
  vsk_language_model_destroy(NULL);
  CHECK(vsk_cancel_create(NULL) == VSK_EINVAL);
  CHECK(strstr(vsk_last_error_message(), "out is NULL") != NULL);
  CHECK(vsk_last_error_code() == VSK_EINVAL);
  /* A successful call clears the last error. */
  vsk_cancel* c = NULL;
  CHECK(vsk_cancel_create(&c) == VSK_OK);
  CHECK(vsk_last_error_code() == VSK_OK);
  CHECK(strcmp(vsk_last_error_message(), "") == 0);
  vsk_cancel_destroy(c);
}

/* 0.2: the vsk_*_init functions, the named error enum, the 0.1 names as aliases. */
static void test_versions(void) {
  CHECK(VSK_VERSION_NUMBER >= 2000);
  vsk_error_code code = VSK_ENOPATH;
  CHECK(code == -13);
  vsk_skill_store_options o;
  memset(&o, 0xff, sizeof o);
  CHECK(vsk_skill_store_options_init(&o, sizeof o) == VSK_OK);
  CHECK(o.struct_size == sizeof o && o.path == NULL && o.create_if_missing == 1 && o.read_only == 0 &&
        o.busy_timeout_ms == 10000);
  vsk_frame f;
  memset(&f, 0xff, sizeof f);
  CHECK(vsk_frame_init(&f, sizeof f) == VSK_OK);
  CHECK(f.struct_size == sizeof f && f.step_index == -1 && f.rgb == NULL && f.camera_rotation[0] == 1.0 &&
        f.camera_fovy_degrees == 45.0);
  /* A host's older, shorter vsk_run_options (the library reads it): only its bytes are written. */
  unsigned char raw[sizeof(vsk_run_options) + 8];
  memset(raw, 0xab, sizeof raw);
  const size_t old_size = offsetof(vsk_run_options, model);
  CHECK(vsk_run_options_init((vsk_run_options*)raw, old_size) == VSK_OK);
  CHECK(((vsk_run_options*)raw)->struct_size == old_size && ((vsk_run_options*)raw)->make_environment == NULL);
  CHECK(raw[old_size] == 0xab);
  CHECK(vsk_run_options_init((vsk_run_options*)raw, sizeof(vsk_run_options) + 8) == VSK_EVERSION);
  CHECK(strstr(vsk_last_error_message(), "vsk_run_options") != NULL);
  CHECK(vsk_run_options_init((vsk_run_options*)raw, 3) == VSK_EVERSION);
  CHECK(vsk_skill_store_options_init(&o, sizeof o - 4) == VSK_EVERSION);
  CHECK(vsk_planner_vtable_init(NULL, sizeof(vsk_planner_vtable)) == VSK_EINVAL);
  vsk_optimise_request req;
  CHECK(vsk_optimise_request_init(&req, sizeof req) == VSK_OK && req.struct_size == sizeof req && req.affordance.data == NULL);
  /* The 0.1 names still work (deprecated: they warn where used). */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  vsk_skill_store* store = NULL;
  o.path = ":memory:";
  CHECK(vsk_skill_store_open(&store, &o) == VSK_OK && store != NULL);
  char* tasks = NULL;
  CHECK(vsk_skill_store_tasks(&tasks, store) == VSK_OK && strcmp(tasks, "[]") == 0);
  vsk_free(tasks);
  vsk_skill_store_close(store);
  char* timed = NULL;
  CHECK(vsk_time_parametrise(&timed, "{", NULL) == VSK_EPARSE);
  CHECK(timed == NULL);
#pragma GCC diagnostic pop
}

static void test_store(void) {
  vsk_skill_store* store = NULL;
  vsk_skill_store_options o = VSK_SKILL_STORE_OPTIONS_INIT;
  CHECK(vsk_skill_store_create_sql(&store, &o) == VSK_EINVAL); /* no path */
  o.path = ":memory:";
  o.struct_size = 4;
  CHECK(vsk_skill_store_create_sql(&store, &o) == VSK_EVERSION);
  CHECK(strstr(vsk_last_error_message(), "struct_size") != NULL);
  o.struct_size = sizeof o;
  CHECK(vsk_skill_store_create_sql(&store, &o) == VSK_OK);
  int32_t version = 0;
  const char* skill =
      "{\"task_id\": \"c/a\", \"task_description\": \"open the drawer\", \"plan\": [\"grasp the handle\", "
      "\"open gripper\"], \"code\": [], \"provenance\": {}}";
  CHECK(vsk_skill_store_put(&version, store, skill, 1) == VSK_OK);
  CHECK(version == 1);
  CHECK(vsk_skill_store_put(&version, store, "{\"task_id\": 5}", 2) == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "task_id") != NULL);
  CHECK(vsk_skill_store_put(&version, store, skill, 0) == VSK_EINVAL);
  char* json = NULL;
  CHECK(vsk_skill_store_get(&json, store, "c/a", -1) == VSK_OK);
  CHECK(json != NULL && strstr(json, "grasp the handle") != NULL);
  vsk_free(json);
  CHECK(vsk_skill_store_get(&json, store, "c/none", -1) == VSK_OK);
  CHECK(json == NULL);
  CHECK(vsk_skill_store_record_trial(store, "c/a", 1, 1, "seed:1") == VSK_OK);
  CHECK(vsk_skill_store_record_trial(store, "c/a", 1, 1, "seed:1") == VSK_OK);
  CHECK(vsk_skill_store_record_trial(store, "c/a", 9, 1, NULL) == VSK_ENOTFOUND);
  CHECK(vsk_skill_store_history(&json, store, "c/a") == VSK_OK);
  CHECK(json != NULL && strstr(json, "\"trials\":1") != NULL);
  vsk_free(json);
  CHECK(vsk_skill_store_tasks(&json, store) == VSK_OK);
  CHECK(json != NULL && strcmp(json, "[\"c/a\"]") == 0);
  vsk_free(json);
  CHECK(vsk_skill_store_get(NULL, store, "c/a", -1) == VSK_EINVAL);
  vsk_skill_store_destroy(store);
}

static int three_joints(void* user_data, const char** out_arm_json) {
  (void)user_data;
  *out_arm_json = "{\"joints\": [0.0, 0.1, 0.2], \"base\": {\"position\": [-0.6, 0, 0], \"orientation\": [1, 0, 0, 0]}}";
  return 0;
}

/* An executor given an arm's model refuses a host world that reports no arm,
   or one with another number of joints, before anything moves. */
static void test_executor_with_an_arm(void) {
  c_world w;
  c_world_make(&w, (c_world_options){0, 0.0});
  vsk_environment_vtable v = c_world_vtable(&w);
  vsk_environment* no_arm = NULL;
  CHECK(vsk_environment_create(&no_arm, &v) == VSK_OK);
  v.arm_reading = three_joints;
  v.destroy = NULL; /* one c_world behind both handles */
  vsk_environment* three = NULL;
  CHECK(vsk_environment_create(&three, &v) == VSK_OK);
  vsk_executor* exec = NULL;
  CHECK(vsk_executor_create(&exec, "{\"arm\": \"tank\"}") == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "$.arm") != NULL);
  CHECK(vsk_executor_create(&exec, "{\"arm\": {\"urdf\": \"/nonexistent/robot.urdf\", \"base_link\": \"a\", \"tip_link\": \"b\"}}") != VSK_OK);
  CHECK(strstr(vsk_last_error_message(), "/nonexistent/robot.urdf") != NULL);
  CHECK(vsk_executor_create(&exec, "{\"arm\": \"panda\"}") == VSK_OK);
  const char* skill = "{\"task_id\": \"c/block_on_plate\", \"plan\": [\"open gripper\"], \"code\": []}";
  char* rollout = NULL;
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, no_arm, 1, NULL, NULL) == VSK_EINVAL);
  CHECK(strstr(vsk_last_error_message(), "arm_reading") != NULL);
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, three, 1, NULL, NULL) == VSK_EINVAL);
  CHECK(strstr(vsk_last_error_message(), "reports 3 joints") != NULL);
  CHECK(rollout == NULL);
  vsk_executor_destroy(exec);
  vsk_environment_destroy(three);
  vsk_environment_destroy(no_arm);
}

static void test_environment_errors(void) {
  vsk_environment* env = NULL;
  vsk_environment_vtable v = VSK_ENVIRONMENT_VTABLE_INIT;
  CHECK(vsk_environment_create(&env, &v) == VSK_EINVAL); /* required callbacks missing */
  CHECK(strstr(vsk_last_error_message(), "reset") != NULL);
  c_world w;
  c_world_make(&w, (c_world_options){0, 0.0});
  v = c_world_vtable(&w);
  v.struct_size = sizeof v + 8;
  CHECK(vsk_environment_create(&env, &v) == VSK_EVERSION);
  v.struct_size = sizeof v;
  CHECK(vsk_environment_create(&env, &v) == VSK_OK);

  vsk_executor* exec = NULL;
  CHECK(vsk_executor_create(&exec, "{\"map_size\": \"big\"}") == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "$.map_size") != NULL);
  CHECK(vsk_executor_create(&exec, "{\"remember_hidden_parts\": 1}") == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "$.remember_hidden_parts") != NULL);
  CHECK(vsk_executor_create(&exec, "{\"remember_hidden_parts\": false}") == VSK_OK);
  vsk_executor_destroy(exec);
  exec = NULL;
  CHECK(vsk_executor_create(&exec, NULL) == VSK_OK);
  const char* skill = "{\"task_id\": \"c/block_on_plate\", \"plan\": [\"open gripper\"], \"code\": []}";
  char* rollout = NULL;
  /* A host callback that fails: VSK_EUSER with the host's code and message. */
  w.fail_reset = 1;
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, env, 1, NULL, NULL) == VSK_EUSER);
  CHECK(strstr(vsk_last_error_message(), "code 42") != NULL);
  CHECK(strstr(vsk_last_error_message(), "the simulator is not running") != NULL);
  CHECK(rollout == NULL);
  /* A callback that returns malformed JSON: a parse error naming the callback. */
  w.fail_reset = 0;
  w.malformed_reset = 1;
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, env, 1, NULL, NULL) == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "reset") != NULL);
  w.malformed_reset = 0;
  /* Replay without code: a failed rollout, not an error. */
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, env, 1, NULL, NULL) == VSK_OK);
  CHECK(rollout != NULL && strstr(rollout, "cache_miss") != NULL);
  vsk_free(rollout);
  /* A failing follow fails the step, not the call: the rollout ends there,
     its terminal error naming the callback (reflection diagnoses it). */
  w.fail_follow = 1;
  vsk_planner* writer = NULL;
  CHECK(vsk_planner_create_offline(&writer) == VSK_OK);
  const char* lift = "{\"task_id\": \"c/block_on_plate\", \"plan\": [\"move up by 5cm\"], \"code\": []}";
  CHECK(vsk_executor_run(&rollout, exec, lift, kTask, env, 1, writer, NULL) == VSK_OK);
  CHECK(rollout != NULL && strstr(rollout, "\"success\":false") != NULL);
  CHECK(rollout != NULL && strstr(rollout, "host environment's follow failed with code 7") != NULL);
  vsk_free(rollout);
  vsk_planner_destroy(writer);
  w.fail_follow = 0;
  /* A stop requested before the call. */
  vsk_cancel* cancel = NULL;
  CHECK(vsk_cancel_create(&cancel) == VSK_OK);
  CHECK(vsk_cancel_request(cancel) == VSK_OK);
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, env, 1, NULL, cancel) == VSK_ECANCELLED);
  vsk_cancel_destroy(cancel);
  CHECK(vsk_executor_run(&rollout, exec, "not json", kTask, env, 1, NULL, NULL) == VSK_EPARSE);
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, NULL, 1, NULL, NULL) == VSK_EINVAL);
  vsk_executor_destroy(exec);
  vsk_environment_destroy(env);
  CHECK(w.destroyed == 1);
}

/* Plan with the offline planner, then execute with it as the code generator. */
static int plan_and_run(c_world* w, int* out_success) {
  vsk_environment* env = NULL;
  vsk_environment_vtable v = c_world_vtable(w);
  if (vsk_environment_create(&env, &v) != VSK_OK) return -1;
  vsk_planner* planner = NULL;
  vsk_executor* exec = NULL;
  char* plan = NULL;
  char* rollout = NULL;
  int rc = vsk_planner_create_offline(&planner);
  if (rc == VSK_OK) rc = vsk_executor_create(&exec, NULL);
  if (rc == VSK_OK) rc = vsk_planner_plan(&plan, planner, kTask, "[\"red block\", \"plate\"]", 1);
  char skill[8192];
  if (rc == VSK_OK) {
    /* plan is {"schema": ..., "steps": [...]}: a skill takes the steps as its plan. */
    const char* steps = strstr(plan, "\"steps\":");
    const char* end = steps ? strrchr(steps, ']') : NULL;
    if (!steps || !end) rc = -2;
    else
      snprintf(skill, sizeof skill, "{\"task_id\": \"c/block_on_plate\", \"plan\": %.*s, \"code\": []}",
               (int)(end - (steps + 8) + 1), steps + 8);
  }
  if (rc == VSK_OK) rc = vsk_executor_run(&rollout, exec, skill, kTask, env, 3, planner, NULL);
  if (rc == VSK_OK) *out_success = strstr(rollout, "\"success\":true") != NULL;
  vsk_free(plan);
  vsk_free(rollout);
  vsk_executor_destroy(exec);
  vsk_planner_destroy(planner);
  vsk_environment_destroy(env);
  return rc;
}

static void test_plan_and_execute(void) {
  c_world w;
  c_world_make(&w, (c_world_options){0, 0.0});
  int success = 0;
  CHECK(plan_and_run(&w, &success) == VSK_OK);
  CHECK(success == 1);
  CHECK(w.held == -1);
}

/* A scripted host model: plans come from a fixed reply; modes test the error paths. */
typedef struct c_model {
  int mode; /* 0 answer, 1 fail with code 7, 2 malformed reply */
  int calls;
  int destroyed;
  char reply[1024];
} c_model;

static int model_complete(void* ud, const char* request_json, const char** out) {
  c_model* m = (c_model*)ud;
  ++m->calls;
  if (m->mode == 1) return 7;
  if (m->mode == 2) {
    *out = "{\"txt\": 1}";
    return 0;
  }
  if (!strstr(request_json, "\"phase\":\"plan\"") || !strstr(request_json, "put the red block on the plate"))
    return 9;
  snprintf(m->reply, sizeof m->reply,
           "{\"text\": \"composer(\\\"grasp the red block\\\")\\ncomposer(\\\"open gripper\\\")\\n# done\\n\", "
           "\"prompt_tokens\": 100, \"completion_tokens\": 12}");
  *out = m->reply;
  return 0;
}
static const char* model_error(void* ud) { return ((c_model*)ud)->mode == 1 ? "the lab's GPU is busy" : ""; }
static void model_destroy(void* ud) { ++((c_model*)ud)->destroyed; }

static void test_llm_planner(void) {
  c_model m;
  memset(&m, 0, sizeof m);
  vsk_language_model_vtable v = VSK_LANGUAGE_MODEL_VTABLE_INIT;
  vsk_language_model* model = NULL;
  CHECK(vsk_language_model_create(&model, &v) == VSK_EINVAL); /* no complete */
  v.user_data = &m;
  v.name = "c-scripted";
  v.complete = model_complete;
  v.last_error = model_error;
  v.destroy = model_destroy;
  CHECK(vsk_language_model_create(&model, &v) == VSK_OK);
  vsk_planner* planner = NULL;
  CHECK(vsk_planner_create_llm(&planner, NULL) == VSK_EINVAL);
  CHECK(vsk_planner_create_llm(&planner, model) == VSK_OK);
  vsk_language_model_destroy(model); /* the planner keeps the model alive */
  CHECK(m.destroyed == 0);
  char* plan = NULL;
  CHECK(vsk_planner_plan(&plan, planner, kTask, "[\"red block\", \"plate\"]", 1) == VSK_OK);
  CHECK(plan != NULL && strstr(plan, "grasp the red block") != NULL && strstr(plan, "open gripper") != NULL);
  vsk_free(plan);
  m.mode = 1;
  CHECK(vsk_planner_plan(&plan, planner, kTask, "[]", 1) == VSK_EUSER);
  CHECK(strstr(vsk_last_error_message(), "code 7") != NULL);
  CHECK(strstr(vsk_last_error_message(), "the lab's GPU is busy") != NULL);
  m.mode = 2;
  CHECK(vsk_planner_plan(&plan, planner, kTask, "[]", 1) == VSK_EBADRESPONSE);
  CHECK(strstr(vsk_last_error_message(), "$.text") != NULL);
  CHECK(m.calls == 3);
  vsk_planner_destroy(planner);
  CHECK(m.destroyed == 1);
}

static void* thread_body(void* arg) {
  int* result = (int*)arg;
  c_world w;
  c_world_make(&w, (c_world_options){0, 0.0});
  int success = 0;
  result[0] = plan_and_run(&w, &success);
  result[1] = success;
  /* The last error is per thread: a failure here is not seen by the other thread. */
  result[2] = vsk_cancel_create(NULL) == VSK_EINVAL && vsk_last_error_code() == VSK_EINVAL;
  return NULL;
}

static void test_two_threads(void) {
  vsk_cancel* c = NULL;
  CHECK(vsk_cancel_create(&c) == VSK_OK); /* this thread's last error is now clear */
  vsk_cancel_destroy(c);
  pthread_t a, b;
  int ra[3] = {0}, rb[3] = {0};
  CHECK(pthread_create(&a, NULL, thread_body, ra) == 0);
  CHECK(pthread_create(&b, NULL, thread_body, rb) == 0);
  pthread_join(a, NULL);
  pthread_join(b, NULL);
  CHECK(ra[0] == VSK_OK && rb[0] == VSK_OK);
  CHECK(ra[1] == 1 && rb[1] == 1);
  CHECK(ra[2] == 1 && rb[2] == 1);
  CHECK(vsk_last_error_code() == VSK_OK); /* the threads' failures stayed theirs */
}

static int progress_events = 0;
static void on_progress(void* user_data, const char* event_json) {
  (void)user_data;
  if (strstr(event_json, "\"phase\"")) ++progress_events;
}

static int stop_after_first(void* user_data, vsk_environment** out) {
  vsk_cancel_request((vsk_cancel*)user_data);  /* the run is stopped as soon as it starts */
  return c_world_factory(NULL, out);
}

static void test_train(const char* dir) {
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\", \"voxposer\"], \"tasks\": [%s], \"out\": \"%s/run\", \"rounds\": 1, "
           "\"iterations\": 2, \"trials\": 1, \"seed\": 3, \"fresh\": true}",
           kTask, dir);
  vsk_run_options o = VSK_RUN_OPTIONS_INIT;
  char* report = NULL;
  CHECK(vsk_train(&report, config, &o) == VSK_EINVAL); /* no factory */
  o.struct_size = 8;
  CHECK(vsk_train(&report, config, &o) == VSK_EVERSION);
  o.struct_size = sizeof o + 8;
  CHECK(vsk_train(&report, config, &o) == VSK_EVERSION);
  o.struct_size = sizeof o;
  o.make_environment = c_world_factory;
  o.progress = on_progress;
  CHECK(vsk_train(&report, "{\"strategies\": [\"vireskill\"]}", &o) == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "$.tasks") != NULL);
  CHECK(vsk_train(&report, "{\"strategies\": [\"bogus\"], \"tasks\": [], \"out\": \"x\"}", &o) == VSK_EINVAL);
  CHECK(strstr(vsk_last_error_message(), "unknown strategy 'bogus'") != NULL);
  CHECK(vsk_train(&report, config, &o) == VSK_OK);
  CHECK(report != NULL && strstr(report, "\"vireskill.report/1\"") != NULL);
  CHECK(report != NULL && strstr(report, "\"voxposer\"") != NULL);
  /* vireskill: 2 iterations + 2 snapshots; voxposer: its one plan's iteration + 2 snapshots */
  CHECK(progress_events == (2 + 2) + (1 + 2));
  vsk_free(report);

  /* Cancelled from the host: VSK_ECANCELLED, and a rerun resumes. */
  vsk_cancel* cancel = NULL;
  CHECK(vsk_cancel_create(&cancel) == VSK_OK);
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/cancelled\", \"rounds\": 1, "
           "\"iterations\": 2, \"trials\": 1, \"fresh\": true}",
           kTask, dir);
  vsk_run_options stopped = VSK_RUN_OPTIONS_INIT;
  stopped.make_environment = stop_after_first;
  stopped.environment_user_data = cancel;
  stopped.cancel = cancel;
  CHECK(vsk_train(&report, config, &stopped) == VSK_ECANCELLED);
  CHECK(report == NULL);
  vsk_cancel_destroy(cancel);
}

/* Reflection from a C host: a world whose frames carry depth, instance masks
 * and the camera, and whose blocks bounce off when dropped from high up. The
 * perception reflector sees the block beside the plate, the repair lowers the
 * release, and ViReSkill beats Retry on the same seeds. Without depth, the
 * run is refused before training. */
static int logged_warnings = 0;
static void count_log(void* user_data, int32_t level, const char* source, const char* message) {
  (void)user_data;
  if (level >= VSK_LOG_INFO && source && *source && message && *message) ++logged_warnings;
}

/* The library logs through the host's callback, not stderr. */
static void test_log_callback(void) {
  CHECK(vsk_set_log_callback(count_log, NULL, 7) == VSK_EINVAL);
  CHECK(vsk_set_log_callback(count_log, NULL, VSK_LOG_INFO) == VSK_OK);
  c_world w;
  c_world_make(&w, (c_world_options){2, 0.0});
  vsk_environment_vtable v = c_world_vtable(&w);
  v.frame_count = NULL; /* frames need both callbacks: none now */
  vsk_environment* env = NULL;
  CHECK(vsk_environment_create(&env, &v) == VSK_OK);
  vsk_executor* exec = NULL;
  CHECK(vsk_executor_create(&exec, NULL) == VSK_OK);
  char* rollout = NULL;
  /* A program that fails (an unknown name): the failed step is logged (info). */
  const char* skill = "{\"task_id\": \"c/block_on_plate\", \"plan\": [\"grasp the unicorn\"], \"code\": "
                      "[{\"kind\": \"composer\", \"query\": \"grasp the unicorn\", \"code\": \"u = no_such_name\\n\"}]}";
  const int before = logged_warnings;
  CHECK(vsk_executor_run(&rollout, exec, skill, kTask, env, 1, NULL, NULL) == VSK_OK);
  vsk_free(rollout);
  CHECK(vsk_set_log_callback(NULL, NULL, VSK_LOG_WARNING) == VSK_OK); /* stderr again */
  vsk_executor_destroy(exec);
  vsk_environment_destroy(env);
  c_world_free(&w);
  CHECK(logged_warnings > before);
}

/* The planner's other half: a repair from a diagnosis. */
static void test_replan(void) {
  vsk_planner* planner = NULL;
  CHECK(vsk_planner_create_offline(&planner) == VSK_OK);
  char* plan = NULL;
  CHECK(vsk_planner_plan(&plan, planner, kTask, "[\"red block\", \"plate\"]", 7) == VSK_OK);
  const char* diagnosis =
      "{\"kind\": \"execution_failure\", \"step_index\": 3, \"chunk_index\": 0, \"cause\": \"placed_off_target\", "
      "\"measured\": {\"place_offset_x\": 0.09, \"place_offset_y\": 0.0}}";
  char* repaired = NULL;
  CHECK(vsk_planner_replan(&repaired, planner, kTask, plan, diagnosis, "[\"red block\", \"plate\"]", 7, 1) == VSK_OK);
  CHECK(repaired != NULL && plan != NULL && strcmp(repaired, plan) != 0);
  vsk_free(repaired);
  repaired = NULL;
  CHECK(vsk_planner_replan(&repaired, planner, kTask, plan, "{\"kind\": \"sideways\"}", "[]", 7, 1) == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "diagnosis.kind") != NULL);
  CHECK(vsk_planner_replan(&repaired, planner, kTask, plan, diagnosis, "[]", 7, 0) == VSK_EINVAL);
  CHECK(vsk_planner_replan(&repaired, planner, kTask, NULL, diagnosis, "[]", 7, 1) == VSK_EINVAL);
  CHECK(repaired == NULL);
  vsk_free(plan);
  vsk_planner_destroy(planner);
}

static void test_reflection(const char* dir) {
  c_world_options seeing = {2, 3.0};
  vsk_run_options o = VSK_RUN_OPTIONS_INIT;
  o.make_environment = c_world_factory;
  o.environment_user_data = &seeing;
  double vireskill = 0, retry = 0;
  int repaired = 0;
  for (int seed = 1; seed <= 6; ++seed) {
    char* report = train_vireskill_and_retry(dir, "seeing", seed, &o);
    CHECK(report != NULL);
    if (!report) continue;
    const double v = last_rate(report, "vireskill"), r = last_rate(report, "retry");
    CHECK(v >= 0 && r >= 0);
    vireskill += v;
    retry += r;
    if (strstr(report, "\"cause\":\"placed_off_target\"") && strstr(report, "\"action\":\"replanned\"")) ++repaired;
    CHECK(strstr(report, "\"failures_not_diagnosed\":0") != NULL);
    vsk_free(report);
  }
  printf("reflection from a C host over 6 seeds: vireskill %.2f, retry %.2f, %d repaired from perception\n",
         vireskill / 6, retry / 6, repaired);
  CHECK(repaired >= 1);
  CHECK(vireskill > retry);

  /* RGB only, declared: the perception reflector is refused before any rollout. */
  c_world_options rgb_only = {1, 3.0};
  o.environment_user_data = &rgb_only;
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/rgb\", \"rounds\": 1, \"iterations\": 2, "
           "\"trials\": 1, \"fresh\": true}",
           kTask, dir);
  char* report = NULL;
  CHECK(vsk_train(&report, config, &o) == VSK_EUNSUPPORTED);
  CHECK(strstr(vsk_last_error_message(), "depth, instance masks and the camera") != NULL);
  CHECK(report == NULL);
  /* ...and "oracle" is not offered: this world gives no state. "reflector": "auto" cannot help either. */
  CHECK(strstr(vsk_last_error_message(), "oracle") == NULL);
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/rgb\", \"rounds\": 1, \"iterations\": 2, "
           "\"trials\": 1, \"fresh\": true, \"reflector\": \"sideways\"}",
           kTask, dir);
  CHECK(vsk_train(&report, config, &o) == VSK_EPARSE);
  CHECK(strstr(vsk_last_error_message(), "$.reflector") != NULL);

  /* Undeclared and blind: failures that cannot be diagnosed fail the run, never silently "kept". */
  c_world_options blind = {0, 3.0};
  o.environment_user_data = &blind;
  int refused = 0;
  for (int seed = 1; seed <= 6 && !refused; ++seed) {
    snprintf(config, sizeof config,
             "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/blind%d\", \"rounds\": 1, "
             "\"iterations\": 2, \"trials\": 1, \"seed\": %d, \"fresh\": true}",
             kTask, dir, seed, seed);
    const int rc = vsk_train(&report, config, &o);
    if (rc == VSK_OK) {
      vsk_free(report);
      continue;
    }
    CHECK(rc == VSK_EUNSUPPORTED);
    CHECK(strstr(vsk_last_error_message(), "could be diagnosed") != NULL);
    refused = 1;
  }
  CHECK(refused);
}

int main(int argc, char** argv) {
  const char* dir = argc > 1 ? argv[1] : ".";
  test_conventions();
  test_versions();
  test_store();
  test_environment_errors();
  test_executor_with_an_arm();
  test_plan_and_execute();
  test_llm_planner();
  test_two_threads();
  test_train(dir);
  test_replan();
  test_log_callback();
  test_reflection(dir);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
