/* A host written in C: its own tabletop world (c_world.h) behind the
 * vsk_environment_vtable, the offline planner writing a plan and its
 * programs, the executor running it, then one short training run of the
 * lifelong loop (Algorithm 1 + 2) on the same world. docs/c-api.md walks
 * through it.
 *
 *   c_host [OUTPUT_DIR]      exit 0 when the block ends on the plate
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_world.h"
#include "vireskill/vireskill.h"

static const char* kTask =
    "{\"id\": \"c/block_on_plate\", \"description\": \"put the red block on the plate\", \"group\": \"object\"}";

/* Every call returns VSK_OK or a negative code; the message is thread-local. */
static int check(int rc, const char* what) {
  if (rc != VSK_OK) fprintf(stderr, "%s: %s (%s)\n", what, vsk_last_error_message(), vsk_error_code_name(rc));
  return rc == VSK_OK;
}

static void on_progress(void* user_data, const char* event_json) {
  (void)user_data;
  printf("  progress %s\n", event_json);
}

int main(int argc, char** argv) {
  const char* out_dir = argc > 1 ? argv[1] : "out/c_host";
  if (vsk_version_number() != VSK_VERSION_NUMBER) {
    fprintf(stderr, "header %s but library %s\n", VSK_VERSION_STRING, vsk_version_string());
    return 1;
  }

  /* 1. One rollout: plan, then execute with the planner writing the missing programs. */
  c_world world;
  c_world_make(&world, (c_world_options){0, 0.0});
  vsk_environment_vtable vtable = c_world_vtable(&world);
  vsk_environment* env = NULL;
  vsk_planner* planner = NULL;
  vsk_executor* executor = NULL;
  char* plan = NULL;
  char* rollout = NULL;
  int ok = check(vsk_environment_create(&env, &vtable), "environment") &&
           check(vsk_planner_create_offline(&planner), "planner") &&
           check(vsk_executor_create(&executor, NULL), "executor") &&
           check(vsk_planner_plan(&plan, planner, kTask, "[\"red block\", \"plate\"]", 1), "plan");
  if (ok) {
    printf("plan: %s\n", plan);
    const char* steps = strstr(plan, "\"steps\":");
    const char* end = strrchr(plan, ']');
    char skill[8192];
    snprintf(skill, sizeof skill, "{\"task_id\": \"c/block_on_plate\", \"plan\": %.*s, \"code\": []}",
             (int)(end - (steps + 8) + 1), steps + 8);
    ok = check(vsk_executor_run(&rollout, executor, skill, kTask, env, 3, planner, NULL), "run");
  }
  const int success = ok && strstr(rollout, "\"success\":true") != NULL;
  printf("rollout: %s; the block is at (%.3f, %.3f, %.3f)\n", success ? "success" : "failed",
         (world.boxes[0].min[0] + world.boxes[0].max[0]) / 2, (world.boxes[0].min[1] + world.boxes[0].max[1]) / 2,
         world.boxes[0].min[2]);
  vsk_free(plan);
  vsk_free(rollout);
  vsk_executor_destroy(executor);
  vsk_planner_destroy(planner);
  vsk_environment_destroy(env);

  /* 2. The lifelong loop: one round of two iterations, then evaluation. */
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s\", \"rounds\": 1, \"iterations\": 2, "
           "\"trials\": 2, \"fresh\": true}",
           kTask, out_dir);
  vsk_run_options options = VSK_RUN_OPTIONS_INIT;
  options.make_environment = c_world_factory;
  options.progress = on_progress;
  char* report = NULL;
  if (!check(vsk_train(&report, config, &options), "train")) return 1;
  const char* curve = strstr(report, "\"learning_curve\"");
  printf("report written to %s/report.json (%zu bytes)%s\n", out_dir, strlen(report), curve ? "" : ", without a learning curve");
  vsk_free(report);
  return success ? 0 : 1;
}
