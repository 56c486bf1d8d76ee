/* The C ABI's parts from C: embedders (a host's and the built-in ones), the
 * store's snapshot / export / import, the retriever, the value-map optimiser
 * on caller buffers, the collision world, motion planner and safety
 * envelope, rollouts with frames and the reflectors, evaluation alone and
 * the MuJoCo world. Every entry point's error paths too: NULL arguments,
 * wrong struct sizes and buffer sizes, host callbacks that fail or return
 * malformed data. C11, -Wall -Wextra -Werror -pedantic. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_world.h"
#include "check.h"
#include "vireskill/vireskill.h"

static const char* kSkillA =
    "{\"task_id\": \"c/drawer\", \"task_description\": \"open the top drawer\", \"plan\": [\"grasp the top "
    "drawer handle\", \"move the gripper back 20cm\", \"open gripper\"], \"code\": []}";
static const char* kSkillB =
    "{\"task_id\": \"c/cup\", \"task_description\": \"put the cup on the tray\", \"plan\": [\"grasp the cup\", "
    "\"move the cup above the tray\", \"open gripper\"], \"code\": []}";

/* ---- embedders ------------------------------------------------------------ */

typedef struct c_embedder {
  int mode; /* 0 answer, 1 fail, 2 NaN */
  int calls;
  int destroyed;
} c_embedder;

/* Bag of letters: vector[i] counts letter 'a' + i (dimension 26). */
static int c_embed(void* ud, const char* const* texts, size_t count, float* out) {
  c_embedder* e = (c_embedder*)ud;
  ++e->calls;
  if (e->mode == 1) return 5;
  for (size_t i = 0; i < count; ++i) {
    float* v = out + i * 26;
    for (int k = 0; k < 26; ++k) v[k] = 0.0f;
    for (const char* c = texts[i]; *c; ++c)
      if (*c >= 'a' && *c <= 'z') v[*c - 'a'] += 1.0f;
    if (e->mode == 2) v[0] = (float)NAN;
  }
  return 0;
}
static const char* c_embed_error(void* ud) { return ((c_embedder*)ud)->mode == 1 ? "embedding server down" : NULL; }
static void c_embed_destroy(void* ud) { ++((c_embedder*)ud)->destroyed; }

static void test_embedders(void) {
  c_embedder state;
  memset(&state, 0, sizeof state);
  vsk_embedder_vtable v = VSK_EMBEDDER_VTABLE_INIT;
  vsk_embedder* e = NULL;
  CHECK(vsk_embedder_create(&e, &v) == VSK_EINVAL); /* no embed */
  v.embed = c_embed;
  CHECK(vsk_embedder_create(&e, &v) == VSK_EINVAL); /* no name */
  CHECK(HAS(vsk_last_error_message(), "name"));
  v.name = "c-letters";
  CHECK(vsk_embedder_create(&e, &v) == VSK_EINVAL); /* dimension 0 */
  v.dimension = 26;
  v.user_data = &state;
  v.last_error = c_embed_error;
  v.destroy = c_embed_destroy;
  v.struct_size = 4;
  CHECK(vsk_embedder_create(&e, &v) == VSK_EVERSION);
  v.struct_size = sizeof v;
  CHECK(vsk_embedder_create(&e, &v) == VSK_OK);

  int32_t d = 0;
  CHECK(vsk_embedder_dimension(&d, e) == VSK_OK && d == 26);
  CHECK(vsk_embedder_dimension(NULL, e) == VSK_EINVAL);
  const char* texts[] = {"abc", "zz"};
  float out[52];
  CHECK(vsk_embedder_embed(out, 52, e, texts, 2) == VSK_OK);
  CHECK(out[0] == 1.0f && out[2] == 1.0f && out[26 + 25] == 2.0f);
  CHECK(vsk_embedder_embed(out, 51, e, texts, 2) == VSK_ERANGE); /* a buffer one float short */
  CHECK(HAS(vsk_last_error_message(), "52"));
  CHECK(vsk_embedder_embed(out, 52, e, texts, 0) == VSK_EINVAL);
  const char* with_null[] = {"abc", NULL};
  CHECK(vsk_embedder_embed(out, 52, e, with_null, 2) == VSK_EINVAL);
  state.mode = 1;
  CHECK(vsk_embedder_embed(out, 52, e, texts, 2) == VSK_EUSER);
  CHECK(HAS(vsk_last_error_message(), "code 5") && HAS(vsk_last_error_message(), "embedding server down"));
  state.mode = 2;
  CHECK(vsk_embedder_embed(out, 52, e, texts, 2) == VSK_EBADRESPONSE);
  state.mode = 0;
  vsk_embedder_destroy(e);
  CHECK(state.destroyed == 1);
  vsk_embedder_destroy(NULL);

  vsk_embedder* lexical = NULL;
  CHECK(vsk_embedder_create_lexical(&lexical, 3) == VSK_EINVAL); /* below 16 */
  CHECK(vsk_embedder_create_lexical(&lexical, 0) == VSK_OK);
  CHECK(vsk_embedder_dimension(&d, lexical) == VSK_OK && d == 256);
  float* big = (float*)malloc(sizeof(float) * 512);
  CHECK(vsk_embedder_embed(big, 512, lexical, texts, 2) == VSK_OK);
  free(big);
  vsk_embedder_destroy(lexical);

  /* The endpoint is only configured here: no call is made until it is used. */
  vsk_embedder* remote = NULL;
  CHECK(vsk_embedder_create_openai(&remote, "{\"base_url\": 7}") == VSK_EINVAL);
  CHECK(HAS(vsk_last_error_message(), "base_url"));
  CHECK(vsk_embedder_create_openai(&remote, "{\"base_url\": \"http://127.0.0.1:9/v1\", \"embedding_dimension\": 8}") ==
        VSK_OK);
  CHECK(vsk_embedder_dimension(&d, remote) == VSK_OK && d == 8);
  vsk_embedder_destroy(remote);
  vsk_language_model* model = NULL;
  CHECK(vsk_language_model_create_openai(&model, "{\"max_retries\": -3}") != VSK_OK);
  CHECK(vsk_language_model_create_openai(&model, "{\"base_url\": \"http://127.0.0.1:9/v1\"}") == VSK_OK);
  vsk_language_model_destroy(model);
}

/* ---- store and retriever -------------------------------------------------- */

static vsk_skill_store* memory_store(void) {
  vsk_skill_store_options o = VSK_SKILL_STORE_OPTIONS_INIT;
  o.path = ":memory:";
  vsk_skill_store* s = NULL;
  return vsk_skill_store_create_sql(&s, &o) == VSK_OK ? s : NULL;
}

static void test_store_io(const char* dir) {
  vsk_skill_store* store = memory_store();
  CHECK(store != NULL);
  int32_t version = 0;
  CHECK(vsk_skill_store_put(&version, store, kSkillA, 1) == VSK_OK);
  CHECK(vsk_skill_store_put(&version, store, kSkillB, 3) == VSK_OK);
  char* json = NULL;
  CHECK(vsk_skill_store_snapshot(&json, store, 2) == VSK_OK);
  CHECK(HAS(json, "\"c/drawer\"") && !HAS(json, "\"c/cup\"")); /* the cup's skill came at iteration 3 */
  vsk_free(json);
  CHECK(vsk_skill_store_snapshot(&json, store, -1) == VSK_OK);
  CHECK(HAS(json, "\"c/drawer\"") && HAS(json, "\"c/cup\""));
  vsk_free(json);
  CHECK(vsk_skill_store_snapshot(NULL, store, -1) == VSK_EINVAL);

  char path[1024];
  snprintf(path, sizeof path, "%s/skills.jsonl", dir);
  CHECK(vsk_skill_store_export(&json, store, path, 0) == VSK_OK);
  CHECK(HAS(json, "\"records\":2"));
  vsk_free(json);
  CHECK(vsk_skill_store_export(NULL, store, "/nonexistent-dir/x.jsonl", 0) == VSK_EIO);
  /* Flags: latest only and partial together; an unknown flag is refused, the file untouched. */
  CHECK(vsk_skill_store_export(&json, store, path, VSK_EXPORT_LATEST_ONLY | VSK_EXPORT_PARTIAL) == VSK_OK);
  CHECK(HAS(json, "\"records\":2") && HAS(json, "\"errors\":[]"));
  vsk_free(json);
  CHECK(vsk_skill_store_export(&json, store, path, 8) == VSK_EINVAL && json == NULL);
  CHECK(HAS(vsk_last_error_message(), "unknown flags"));
  CHECK(vsk_skill_store_export(&json, store, path, 0) == VSK_OK);
  vsk_free(json);

  vsk_skill_store* copy = memory_store();
  CHECK(vsk_skill_store_import(&json, copy, path, 0) == VSK_OK);
  CHECK(HAS(json, "\"records\":2"));
  vsk_free(json);
  CHECK(vsk_skill_store_tasks(&json, copy) == VSK_OK);
  CHECK(HAS(json, "c/drawer") && HAS(json, "c/cup"));
  vsk_free(json);
  CHECK(vsk_skill_store_import(NULL, copy, "/nonexistent-dir/x.jsonl", 0) == VSK_ENOTFOUND);

  /* A corrupt line: all-or-nothing imports store nothing; partial ones report the line. */
  char bad[1024];
  snprintf(bad, sizeof bad, "%s/bad.jsonl", dir);
  FILE* f = fopen(bad, "w");
  CHECK(f != NULL);
  if (f) {
    fprintf(f, "%s\n{\"task_id\": \n", kSkillA);
    fclose(f);
  }
  vsk_skill_store* fresh = memory_store();
  CHECK(vsk_skill_store_import(&json, fresh, bad, 0) == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "line 2"));
  CHECK(vsk_skill_store_tasks(&json, fresh) == VSK_OK && strcmp(json, "[]") == 0);
  vsk_free(json);
  CHECK(vsk_skill_store_import(&json, fresh, bad, 1) == VSK_OK);
  CHECK(HAS(json, "\"records\":1") && HAS(json, "\"line\":2"));
  vsk_free(json);
  vsk_skill_store_destroy(fresh);
  vsk_skill_store_destroy(copy);

  /* Retrieval over the store; the retriever keeps the store and embedder alive. */
  vsk_embedder* lexical = NULL;
  CHECK(vsk_embedder_create_lexical(&lexical, 0) == VSK_OK);
  vsk_retriever* r = NULL;
  CHECK(vsk_retriever_create(&r, NULL, lexical) == VSK_EINVAL);
  CHECK(vsk_retriever_create(&r, store, lexical) == VSK_OK);
  vsk_skill_store_destroy(store);
  vsk_embedder_destroy(lexical);
  CHECK(vsk_retriever_retrieve(&json, r, "{\"task_description\": \"open the bottom drawer\", \"k\": 1}") == VSK_OK);
  CHECK(HAS(json, "\"task_similarity\"") && HAS(json, "open the top drawer") && !HAS(json, "tray"));
  vsk_free(json);
  CHECK(vsk_retriever_retrieve(&json, r, "{\"task_description\": \"x\", \"k\": -1}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.k"));
  CHECK(vsk_retriever_retrieve(&json, r, "{\"task_descripton\": \"x\"}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.task_descripton") && HAS(vsk_last_error_message(), "unknown key"));
  CHECK(vsk_retriever_retrieve(&json, r, "{\"failed_plan\": {\"steps\": 3}}") == VSK_EPARSE);
  CHECK(vsk_retriever_retrieve(&json, r, "not json") == VSK_EPARSE);
  CHECK(vsk_retriever_refresh(r, "c/cup") == VSK_OK);
  CHECK(vsk_retriever_refresh(r, NULL) == VSK_OK);
  vsk_retriever_destroy(r);
  vsk_retriever_destroy(NULL);
}

/* ---- the optimiser ---------------------------------------------------------- */

#define N 30
static void test_optimiser(void) {
  static double affordance[N * N * N], avoidance[N * N * N];
  memset(affordance, 0, sizeof affordance);
  memset(avoidance, 0, sizeof avoidance);
  affordance[(25 * N + 25) * N + 20] = 1.0; /* target at (25, 25, 20) */
  for (int y = 10; y < 20; ++y)             /* a wall of obstacles half way */
    for (int z = 0; z < N; ++z) avoidance[(15 * N + y) * N + z] = 1.0;

  vsk_optimiser* opt = NULL;
  CHECK(vsk_optimiser_create(&opt, "{\"mode\": \"fastest\"}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.mode"));
  CHECK(vsk_optimiser_create(&opt, "{\"obstacle_map_gaussian_sigma\": 0}") == VSK_EINVAL);
  CHECK(vsk_optimiser_create(&opt, "{\"sigma\": 3}") == VSK_EPARSE);
  CHECK(vsk_optimiser_create(&opt, NULL) == VSK_OK);

  vsk_optimise_request req = VSK_OPTIMISE_REQUEST_INIT;
  req.start[0] = 2, req.start[1] = 2, req.start[2] = 5;
  vsk_voxel_map map = {N, N, N, affordance, (size_t)N * N * N};
  vsk_voxel_map obstacles = {N, N, N, avoidance, (size_t)N * N * N};
  vsk_optimise_result res = VSK_OPTIMISE_RESULT_INIT;
  double path[3 * 400];
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_EINVAL); /* no affordance map */
  req.affordance = map;
  req.avoidance = obstacles;
  req.avoidance.length = 7;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_EINVAL); /* length disagrees with the shape */
  CHECK(HAS(vsk_last_error_message(), "avoidance.length"));
  req.avoidance = obstacles;
  req.struct_size = 12;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_EVERSION);
  req.struct_size = sizeof req;
  res.struct_size = 3;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_EVERSION);
  res.struct_size = sizeof res;
  req.start[0] = N;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_ERANGE); /* start outside the grid */
  req.start[0] = 2;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_OK);
  CHECK(res.path_length >= 2 && res.path_length <= 400 && res.raw_path_length >= 2);
  const size_t last = res.path_length - 1;
  CHECK(fabs(path[3 * last] - 25) < 1.01 && fabs(path[3 * last + 1] - 25) < 1.01 && fabs(path[3 * last + 2] - 20) < 1.01);
  /* A buffer too small: the length needed, nothing written past it. */
  double small[3 * 2];
  vsk_optimise_result res2 = VSK_OPTIMISE_RESULT_INIT;
  CHECK(vsk_optimiser_run(&res2, small, 2, opt, &req, NULL) == VSK_ERANGE);
  CHECK(res2.path_length == res.path_length);
  CHECK(vsk_optimiser_run(&res2, NULL, 5, opt, &req, NULL) == VSK_EINVAL);
  affordance[0] = NAN;
  CHECK(vsk_optimiser_run(&res2, path, 400, opt, &req, NULL) == VSK_EINVAL);
  affordance[0] = 0.0;
  vsk_cancel* cancel = NULL;
  CHECK(vsk_cancel_create(&cancel) == VSK_OK);
  CHECK(vsk_cancel_request(cancel) == VSK_OK);
  CHECK(vsk_optimiser_run(&res2, path, 400, opt, &req, cancel) == VSK_ECANCELLED);
  vsk_cancel_destroy(cancel);
  vsk_optimiser_destroy(opt);

  /* Improved mode: an enclosed target has no path. */
  CHECK(vsk_optimiser_create(&opt, "{\"mode\": \"improved\"}") == VSK_OK);
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_OK);
  CHECK(res.reached_target == 1 && res.expansions > 0);
  for (int x = 23; x <= 27; ++x)
    for (int y = 23; y <= 27; ++y)
      for (int z = 18; z <= 22; ++z)
        if (x == 23 || x == 27 || y == 23 || y == 27 || z == 18 || z == 22) avoidance[(x * N + y) * N + z] = 1.0;
  CHECK(vsk_optimiser_run(&res, path, 400, opt, &req, NULL) == VSK_ENOPATH);
  vsk_optimiser_destroy(opt);
  vsk_optimiser_destroy(NULL);
}

/* ---- motion ----------------------------------------------------------------- */

static const char* pose_at(char* buf, size_t n, double x, double y, double z) {
  snprintf(buf, n, "{\"pose\": {\"position\": [%g, %g, %g], \"orientation\": [0, 1, 0, 0]}, \"gripper\": 1}", x, y, z);
  return buf;
}

static void test_motion(void) {
  vsk_collision_world* world = NULL;
  CHECK(vsk_collision_world_create(&world, "{}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.workspace"));
  CHECK(vsk_collision_world_create(&world, "{\"workspace\": {\"min\": [0, 0, 0], \"max\": [1, 1, 1]}, \"voxel\": 1}") ==
        VSK_EPARSE);
  CHECK(vsk_collision_world_create(&world, "{\"workspace\": {\"min\": [-0.5, -0.5, 0], \"max\": [0.5, 0.5, 0.8]}, "
                                           "\"table_height\": 0}") == VSK_OK);
  const double lo[3] = {-0.1, -0.3, 0.0}, hi[3] = {0.1, 0.3, 0.45};
  const double bad_hi[3] = {-0.2, 0.3, 0.45};
  CHECK(vsk_collision_world_add_box(world, "wall", lo, bad_hi) == VSK_EINVAL);
  CHECK(vsk_collision_world_add_box(world, "wall", lo, hi) == VSK_OK);
  CHECK(vsk_collision_world_add_box(world, "wall", lo, hi) == VSK_OK); /* replaced, not duplicated */
  CHECK(vsk_collision_world_remove(world, "no such box") == VSK_ENOTFOUND);
  CHECK(vsk_collision_world_allow_contact(world, "no such box") == VSK_ENOTFOUND);

  vsk_motion_planner* planner = NULL;
  CHECK(vsk_motion_planner_create(&planner, world, "{\"planner\": \"Dijkstra\"}") == VSK_EINVAL);
  CHECK(vsk_motion_planner_create(&planner, world, "{\"time_budget\": 2.0, \"seed\": 3}") == VSK_OK);
  vsk_motion_planner* passing = NULL;
  CHECK(vsk_motion_planner_create(&passing, world, "{\"skip_blocked_via_points\": 1}") == VSK_EPARSE);
  CHECK(vsk_motion_planner_create(&passing, world, "{\"skip_blocked_via_points\": true, \"time_budget\": 30}") == VSK_OK);
  vsk_safety_envelope* envelope = NULL;
  CHECK(vsk_safety_envelope_create(&envelope, "{\"workspace\": {\"min\": [-0.5, -0.5, 0], \"max\": [0.5, 0.5, 0.8]}, "
                                              "\"limits\": {\"max_linear_speed\": 0.5, \"top_speed\": 1}}",
                                   world) == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.limits.top_speed"));
  CHECK(vsk_safety_envelope_create(&envelope, "{\"workspace\": {\"min\": [-0.5, -0.5, 0], \"max\": [0.5, 0.5, 0.8]}, "
                                              "\"max_step_distance\": 0.5}",
                                   world) == VSK_OK);
  vsk_collision_world_destroy(world); /* both keep it alive */

  char a[256], b[256], request[1024];
  snprintf(request, sizeof request, "{\"waypoints\": [%s, ", pose_at(a, sizeof a, -0.3, 0.0, 0.2));
  snprintf(request + strlen(request), sizeof request - strlen(request), "%s]}", pose_at(b, sizeof b, 0.3, 0.0, 0.2));
  char* trajectory = NULL;
  CHECK(vsk_motion_planner_plan(&trajectory, planner, request, NULL) == VSK_OK);
  /* A detour goes over the wall: more than the two given waypoints. */
  CHECK(HAS(trajectory, "\"waypoints\""));
  size_t poses = 0;
  for (const char* p = trajectory; p && (p = strstr(p, "\"pose\"")) != NULL; p += 6) ++poses;
  CHECK(poses > 2);
  char* violation = NULL;
  /* Untimed paths break the envelope's time rule; timed, the detour passes. */
  CHECK(vsk_safety_envelope_check(&violation, envelope, trajectory) == VSK_OK);
  CHECK(HAS(violation, "\"time\""));
  vsk_free(violation);
  char* timed = NULL;
  CHECK(vsk_trajectory_time_parametrise(&timed, trajectory, "{\"limits\": {\"max_speed\": 1}}") == VSK_EPARSE);
  CHECK(vsk_trajectory_time_parametrise(&timed, trajectory, "{\"limit_fraction\": 0.9}") == VSK_OK);
  CHECK(HAS(timed, "time_from_start"));
  CHECK(vsk_safety_envelope_check(&violation, envelope, timed) == VSK_OK);
  CHECK(violation == NULL);
  vsk_free(violation);
  vsk_free(timed);
  /* The straight line through the wall, timed, breaks the collision rule. */
  CHECK(vsk_trajectory_time_parametrise(&timed, request, NULL) == VSK_OK);
  CHECK(vsk_safety_envelope_check(&violation, envelope, timed) == VSK_OK);
  CHECK(HAS(violation, "\"rule\":\"collision\"") && HAS(violation, "wall"));
  vsk_free(violation);
  vsk_free(timed);
  CHECK(vsk_trajectory_time_parametrise(&timed, "{\"waypoints\": []}", NULL) == VSK_EINVAL);
  vsk_free(trajectory);
  CHECK(vsk_motion_planner_plan(&trajectory, planner, "{\"waypoints\": [{\"pose\": 1}]}", NULL) == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.waypoints[0].pose"));
  snprintf(request, sizeof request, "{\"waypoints\": [%s, ", pose_at(a, sizeof a, -0.3, 0.0, 0.2));
  snprintf(request + strlen(request), sizeof request - strlen(request), "%s]}", pose_at(b, sizeof b, 2.0, 0.0, 0.2));
  CHECK(vsk_motion_planner_plan(&trajectory, planner, request, NULL) == VSK_EWORKSPACE);
  /* A via point inside the wall: refused, unless the planner may pass it by. */
  char c[256];
  snprintf(request, sizeof request, "{\"waypoints\": [%s, %s, ", pose_at(a, sizeof a, -0.3, 0.0, 0.2),
           pose_at(c, sizeof c, 0.0, 0.0, 0.2));
  snprintf(request + strlen(request), sizeof request - strlen(request), "%s]}", pose_at(b, sizeof b, 0.3, 0.0, 0.2));
  CHECK(vsk_motion_planner_plan(&trajectory, planner, request, NULL) == VSK_ENOPATH);
  CHECK(HAS(vsk_last_error_message(), "waypoint 1 collides with 'wall'"));
  CHECK(vsk_motion_planner_plan(&trajectory, passing, request, NULL) == VSK_OK);
  CHECK(HAS(trajectory, "\"waypoints\""));
  vsk_free(trajectory);
  vsk_motion_planner_destroy(passing);
  vsk_safety_envelope_destroy(envelope);
  vsk_motion_planner_destroy(planner);
  vsk_safety_envelope_destroy(NULL);
  vsk_motion_planner_destroy(NULL);
  vsk_collision_world_destroy(NULL);
}

/* ---- rollouts and reflectors ------------------------------------------------- */

typedef struct c_vlm {
  int calls;
  int saw_image;
} c_vlm;
static int vlm_complete(void* ud, const char* request_json, const char** out) {
  c_vlm* m = (c_vlm*)ud;
  ++m->calls;
  m->saw_image = strstr(request_json, "\"mime_type\":\"image/png\"") != NULL;
  *out = "{\"text\": \"{\\\"reflection\\\": \\\"the block was never released on the plate\\\", \\\"kind\\\": "
         "\\\"logic_error\\\", \\\"failing_step\\\": 0}\"}";
  return 0;
}

static void test_reflection(void) {
  c_world w;
  c_world_make(&w, (c_world_options){0, 0.0});
  vsk_environment_vtable v = c_world_vtable(&w);
  vsk_environment* env = NULL;
  CHECK(vsk_environment_create(&env, &v) == VSK_OK);
  vsk_planner* planner = NULL;
  vsk_executor* exec = NULL;
  CHECK(vsk_planner_create_offline(&planner) == VSK_OK);
  CHECK(vsk_executor_create(&exec, NULL) == VSK_OK);
  /* A plan that never places the block: the rollout fails without an error. */
  const char* skill = "{\"task_id\": \"c/block_on_plate\", \"plan\": [\"move to 12cm on top of the red block\", "
                      "\"grasp the red block at 75% of its height\", \"move up by 12cm at 66% speed\"], \"code\": []}";
  vsk_rollout* rollout = NULL;
  CHECK(vsk_executor_run_rollout(&rollout, exec, skill, kTask, env, 1, planner, NULL) == VSK_OK);
  char* json = NULL;
  CHECK(vsk_rollout_to_json(&json, rollout) == VSK_OK);
  CHECK(HAS(json, "\"success\":false"));
  vsk_free(json);
  size_t frames = 99;
  CHECK(vsk_rollout_frame_count(&frames, rollout) == VSK_OK && frames == 0); /* the C world records none */
  static uint8_t rgb[4 * 4 * 3];
  memset(rgb, 200, sizeof rgb);
  vsk_frame f = VSK_FRAME_INIT;
  f.width = f.height = 4;
  f.step_index = 0;
  f.timestamp = 0.5;
  f.rgb = rgb;
  CHECK(vsk_rollout_add_frame(rollout, &f) == VSK_OK);
  vsk_frame bad = f;
  bad.width = 0;
  CHECK(vsk_rollout_add_frame(rollout, &bad) == VSK_EINVAL);
  bad.width = 4;
  bad.rgb = NULL;
  CHECK(vsk_rollout_add_frame(rollout, &bad) == VSK_EINVAL);
  bad = f;
  bad.struct_size = 40; /* a header this library does not know */
  CHECK(vsk_rollout_add_frame(rollout, &bad) == VSK_EVERSION);
  CHECK(HAS(vsk_last_error_message(), "VSK_FRAME_INIT"));
  bad = f;
  static uint8_t masks[16];
  masks[3] = 2; /* names a second label, but there is one */
  static const char* one_label[] = {"red block"};
  bad.segments = masks;
  bad.labels = one_label;
  bad.label_count = 1;
  CHECK(vsk_rollout_add_frame(rollout, &bad) == VSK_EINVAL);
  CHECK(HAS(vsk_last_error_message(), "segments[3]"));
  bad = f;
  bad.has_camera = 1;
  bad.camera_rotation[0] = 2.0; /* not a rotation */
  CHECK(vsk_rollout_add_frame(rollout, &bad) == VSK_EINVAL);
  vsk_frame back = VSK_FRAME_INIT;
  CHECK(vsk_rollout_frame(&back, rollout, 0) == VSK_OK);
  CHECK(back.width == 4 && back.height == 4 && back.rgb != NULL && back.rgb != rgb && back.rgb[5] == 200);
  CHECK(back.depth_mm == NULL && back.segments == NULL && back.label_count == 0 && back.has_camera == 0);
  CHECK(vsk_rollout_frame(&back, rollout, 1) == VSK_ERANGE);
  vsk_frame old = VSK_FRAME_INIT;
  old.struct_size = 40;
  CHECK(vsk_rollout_frame(&old, rollout, 0) == VSK_EVERSION);

  /* The state reflector needs privileged state, which this world does not give. */
  vsk_reflector* state = NULL;
  CHECK(vsk_reflector_create_state(&state) == VSK_OK);
  int rc = vsk_reflector_diagnose(&json, state, kTask, skill, rollout, NULL);
  CHECK_JSON(rc == VSK_EUNSUPPORTED, json);
  vsk_reflector_destroy(state);

  /* The perception reflector reads depth and masks a host gives its frames. */
  vsk_reflector* seeing = NULL;
  CHECK(vsk_reflector_create_perception(&seeing, "{\"mode\": \"sideways\"}") == VSK_EPARSE);
  CHECK(vsk_reflector_create_perception(&seeing, "{\"noise\": {\"colour\": 1}}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "colour"));
  CHECK(vsk_reflector_create_perception(&seeing, "{\"mode\": \"hierarchical\", \"noise\": {\"missed_detection\": 0}}") ==
        VSK_OK);
  /* Frames without depth and masks: the perception reflector cannot see. */
  rc = vsk_reflector_diagnose(&json, seeing, kTask, skill, rollout, NULL);
  CHECK_JSON(rc == VSK_EUNSUPPORTED, json);
  static uint16_t depth[16];
  static uint8_t segments[16];
  for (int i = 0; i < 16; ++i) depth[i] = 900, segments[i] = i < 8 ? 1 : 0;
  const char* cam = "{\"labels\": [\"red block\"], \"camera\": {\"position\": [1, 0, 0.5], "
                    "\"rotation\": [0, 0, 1, 1, 0, 0, 0, 1, 0], \"fovy_degrees\": 45}}";
  CHECK(vsk_rollout_set_frame_perception(rollout, 0, depth, 15, segments, 16, cam) == VSK_EINVAL); /* wrong size */
  CHECK(HAS(vsk_last_error_message(), "16 values"));
  CHECK(vsk_rollout_set_frame_perception(rollout, 3, depth, 16, segments, 16, cam) == VSK_ERANGE);
  CHECK(vsk_rollout_set_frame_perception(rollout, 0, depth, 16, segments, 16, "{\"labels\": 3}") == VSK_EPARSE);
  segments[0] = 2; /* names a second label that is not there */
  CHECK(vsk_rollout_set_frame_perception(rollout, 0, depth, 16, segments, 16, cam) == VSK_EINVAL);
  segments[0] = 1;
  CHECK(vsk_rollout_set_frame_perception(rollout, 0, depth, 16, segments, 16, cam) == VSK_OK);
  vsk_frame seen = VSK_FRAME_INIT;
  CHECK(vsk_rollout_frame(&seen, rollout, 0) == VSK_OK);
  CHECK(seen.depth_mm != NULL && seen.depth_mm[2] == 900 && seen.segments != NULL && seen.segments[0] == 1);
  CHECK(seen.label_count == 1 && strcmp(seen.labels[0], "red block") == 0);
  CHECK(seen.has_camera == 1 && seen.camera_position[0] == 1.0 && seen.camera_rotation[2] == 1.0 &&
        seen.camera_fovy_degrees == 45.0);
  rc = vsk_reflector_diagnose(&json, seeing, kTask, skill, rollout, NULL);
  CHECK_JSON(rc == VSK_OK && HAS(json, "\"diagnosis\""), json);
  vsk_free(json);
  vsk_reflector_destroy(seeing);

  c_vlm m;
  memset(&m, 0, sizeof m);
  vsk_language_model_vtable mv = VSK_LANGUAGE_MODEL_VTABLE_INIT;
  mv.user_data = &m;
  mv.name = "c-vlm";
  mv.complete = vlm_complete;
  vsk_language_model* vlm = NULL;
  CHECK(vsk_language_model_create(&vlm, &mv) == VSK_OK);
  vsk_reflector* last = NULL;
  CHECK(vsk_reflector_create_last_frame(&last, NULL) == VSK_EINVAL);
  CHECK(vsk_reflector_create_last_frame(&last, vlm) == VSK_OK);
  CHECK(vsk_reflector_diagnose(&json, last, kTask, skill, rollout, NULL) == VSK_OK);
  CHECK_JSON(HAS(json, "never released") && HAS(json, "\"logic_error\"") && HAS(json, "\"reflect\""), json);
  CHECK(m.calls == 1 && m.saw_image == 1);
  vsk_free(json);
  CHECK(vsk_reflector_diagnose(&json, last, kTask, "{\"plan\": 1}", rollout, NULL) == VSK_EPARSE);
  vsk_reflector_destroy(last);
  vsk_reflector* others = NULL;
  CHECK(vsk_reflector_create_video(&others, vlm) == VSK_OK);
  vsk_reflector_destroy(others);
  CHECK(vsk_reflector_create_scene_summary(&others, vlm) == VSK_OK);
  vsk_reflector_destroy(others);
  vsk_reflector_destroy(NULL);
  vsk_language_model_destroy(vlm);
  vsk_rollout_destroy(rollout);

  CHECK(vsk_rollout_from_json(&rollout, "{\"success\": \"yes\"}") == VSK_EPARSE);
  vsk_rollout_destroy(NULL);
  vsk_executor_destroy(exec);
  vsk_planner_destroy(planner);
  vsk_environment_destroy(env);
}

/* ---- evaluation alone --------------------------------------------------------- */

static void test_evaluate(const char* dir) {
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\"], \"tasks\": [%s], \"out\": \"%s/eval_run\", \"rounds\": 1, "
           "\"iterations\": 2, \"trials\": 1, \"fresh\": true}",
           kTask, dir);
  vsk_run_options o = VSK_RUN_OPTIONS_INIT;
  o.make_environment = c_world_factory;
  char* report = NULL;
  CHECK(vsk_train(&report, "{\"strategies\": [\"vireskill\"], \"tasks\": [], \"out\": \"x\", \"round\": 1}", &o) ==
        VSK_EPARSE); /* a misspelt key is an error, not a default */
  CHECK(HAS(vsk_last_error_message(), "$.round"));
  CHECK(vsk_train(&report, config, &o) == VSK_OK);
  vsk_free(report);

  char* result = NULL;
  snprintf(config, sizeof config, "{\"store\": \"%s/eval_run/vireskill.db\", \"tasks\": [%s], \"trials\": 2}", dir,
           kTask);
  CHECK(vsk_evaluate(&result, "{\"tasks\": []}", &o) == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.store"));
  CHECK(vsk_evaluate(&result, "{\"store\": \"/nonexistent/x.db\", \"tasks\": []}", &o) != VSK_OK);
  CHECK(vsk_evaluate(&result, config, &o) == VSK_OK);
  CHECK(HAS(result, "\"learning_curve\"") && HAS(result, "\"snapshot\":2") && HAS(result, "\"trials\":2"));
  CHECK(HAS(result, "\"model_calls\":0") && HAS(result, "\"complete\":true"));
  vsk_free(result);
  vsk_run_options none = VSK_RUN_OPTIONS_INIT;
  CHECK(vsk_evaluate(&result, config, &none) == VSK_EINVAL); /* no factory */
}

/* ---- MuJoCo -------------------------------------------------------------------- */

static void test_mujoco(void) {
  char* tasks = NULL;
  vsk_environment* env = NULL;
  if (!vsk_have_mujoco()) {
    CHECK(vsk_mujoco_task_suite(&tasks, NULL) == VSK_EUNSUPPORTED);
    CHECK(vsk_environment_create_mujoco(&env, NULL) == VSK_EUNSUPPORTED);
    return;
  }
  CHECK(vsk_mujoco_task_suite(&tasks, NULL) == VSK_OK);
  CHECK_JSON(HAS(tasks, "\"object/red_block_in_basket\"") && HAS(tasks, "\"goal/open_top_drawer\""), tasks);
  vsk_free(tasks);
  CHECK(vsk_mujoco_task_suite(&tasks, "/nonexistent/tasks") != VSK_OK);
  CHECK(vsk_environment_create_mujoco(&env, "{\"image_width\": 2}") == VSK_EPARSE);
  CHECK(vsk_environment_create_mujoco(&env, "{\"renderin\": false}") == VSK_EPARSE);
  CHECK(vsk_environment_create_mujoco(&env, "{\"rendering\": false}") == VSK_OK);

  /* The offline planner's plan for a built-in task, run in the MuJoCo world. */
  const char* task =
      "{\"id\": \"object/red_block_in_basket\", \"description\": \"put the red block in the basket\", "
      "\"suite\": \"builtin\", \"group\": \"object\"}";
  vsk_planner* planner = NULL;
  vsk_executor* exec = NULL;
  CHECK(vsk_planner_create_offline(&planner) == VSK_OK);
  CHECK(vsk_executor_create(&exec, "{\"preset\": \"mujoco\", \"table_hieght\": 0}") == VSK_EPARSE);
  CHECK(vsk_executor_create(&exec, "{\"preset\": \"mujoco\"}") == VSK_OK);
  const char* skill = "{\"task_id\": \"object/red_block_in_basket\", \"plan\": [\"move to 12cm on top of the red "
                      "block\", \"grasp the red block at 75% of its height\", \"move up by 12cm\"], \"code\": []}";
  char* rollout = NULL;
  CHECK(vsk_executor_run(&rollout, exec, skill, task, env, 1, planner, NULL) == VSK_OK);
  CHECK_JSON(HAS(rollout, "\"steps\"") && HAS(rollout, "\"success\":false"), rollout); /* lifted, never placed */
  vsk_free(rollout);
  vsk_executor_destroy(exec);
  vsk_planner_destroy(planner);
  vsk_environment_destroy(env);
}

/* Robot models: the Panda, a URDF arm, FK, the Jacobian, IK and their errors. */
static void test_robot(const char* dir) {
  vsk_robot_model* panda = NULL;
  CHECK(vsk_robot_model_create_panda(&panda) == VSK_OK);
  char* json = NULL;
  CHECK(vsk_robot_model_describe(&json, panda) == VSK_OK);
  CHECK(HAS(json, "\"dof\":7") && HAS(json, "\"name\":\"joint4\"") && HAS(json, "\"upper\":-0.0698"));
  vsk_free(json);
  const double home[7] = {0, 0.19634954084936207, 0, -2.6179938779914944, 0, 2.941592653589793, 0.7853981633974483};
  double p[3], o[4];
  CHECK(vsk_robot_model_forward(panda, home, 7, p, o) == VSK_OK);
  CHECK(p[0] > 0.3 && fabs(p[1]) < 1e-6);
  /* IK back to the same pose from another seed. */
  const double seed[7] = {0.3, 0.0, 0.2, -2.0, 0.1, 2.5, 0.5};
  double q[7];
  CHECK(vsk_robot_model_inverse(panda, p, o, seed, 7, NULL, q, 7) == VSK_OK);
  double p2[3], o2[4];
  CHECK(vsk_robot_model_forward(panda, q, 7, p2, o2) == VSK_OK);
  CHECK(fabs(p2[0] - p[0]) < 1e-3 && fabs(p2[1] - p[1]) < 1e-3 && fabs(p2[2] - p[2]) < 1e-3);
  double jac[42];
  CHECK(vsk_robot_model_jacobian(panda, home, 7, jac, 42) == VSK_OK);
  CHECK(vsk_robot_model_jacobian(panda, home, 7, jac, 41) == VSK_EINVAL);
  CHECK(HAS(vsk_last_error_message(), "6 x 7"));
  CHECK(vsk_robot_model_forward(panda, home, 6, p, o) == VSK_EINVAL);
  /* Unreachable, a NaN target, bad options. */
  const double far[3] = {2.0, 0.0, 0.5};
  CHECK(vsk_robot_model_inverse(panda, far, o, NULL, 0, "{\"restarts\": 2}", q, 7) == VSK_EWORKSPACE);
  CHECK(HAS(vsk_last_error_message(), "unreachable"));
  const double nan_target[3] = {NAN, 0.0, 0.5};
  CHECK(vsk_robot_model_inverse(panda, nan_target, o, NULL, 0, NULL, q, 7) == VSK_EINVAL);
  CHECK(vsk_robot_model_inverse(panda, p, o, NULL, 0, "{\"restart\": 2}", q, 7) == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "$.restart"));
  vsk_robot_model_destroy(panda);

  /* A URDF arm: the test data's Panda; then one that does not parse. */
  vsk_robot_model* arm = NULL;
  const double tcp[3] = {0, 0, 0.1034};
  CHECK(vsk_robot_model_create_urdf(&arm, VSK_TEST_DATA_DIR "/robots/panda_arm.urdf", "panda_link0", "panda_hand", tcp,
                                    NULL) == VSK_OK);
  double p3[3];
  CHECK(vsk_robot_model_forward(arm, home, 7, p3, o2) == VSK_OK);
  CHECK(fabs(p3[0] - p[0]) < 1e-9 && fabs(p3[2] - p[2]) < 1e-9);
  vsk_robot_model_destroy(arm);
  char bad[1024];
  snprintf(bad, sizeof bad, "%s/broken.urdf", dir);
  FILE* f = fopen(bad, "w");
  if (f) {
    fputs("<robot name='x'><link name='a'>", f);
    fclose(f);
  }
  arm = NULL;
  CHECK(vsk_robot_model_create_urdf(&arm, bad, "a", "a", NULL, NULL) == VSK_EPARSE && arm == NULL);
  CHECK(HAS(vsk_last_error_message(), "broken.urdf"));
  CHECK(vsk_robot_model_create_urdf(&arm, VSK_TEST_DATA_DIR "/robots/panda_arm.urdf", "panda_link0", "nowhere", NULL,
                                    NULL) == VSK_ENOTFOUND);
  vsk_robot_model_destroy(NULL);

  /* Arm-aware motion from C: around a post a straight joint motion hits. */
  vsk_robot_model* robot = NULL;
  CHECK(vsk_robot_model_create_panda(&robot) == VSK_OK);
  vsk_collision_world* world = NULL;
  CHECK(vsk_collision_world_create(&world, "{\"workspace\": {\"min\": [-1.5, -1.5, -0.5], \"max\": [1.5, 1.5, 1.5]}}") ==
        VSK_OK);
  const double lo[3] = {0.46 * 0.7317 - 0.05, 0.46 * 0.6816 - 0.05, -0.05};
  const double hi[3] = {0.46 * 0.7317 + 0.05, 0.46 * 0.6816 + 0.05, 0.30};
  CHECK(vsk_collision_world_add_box(world, "post", lo, hi) == VSK_OK);
  char* path = NULL;
  CHECK(vsk_arm_plan(&path, robot, world,
                     "{\"goal\": [1.5, 0.19634954084936207, 0, -2.6179938779914944, 0, 2.941592653589793, "
                     "0.7853981633974483]}") == VSK_OK);
  CHECK(HAS(path, "\"joints\":[[") && HAS(path, "\"tool\":[{"));
  vsk_free(path);
  CHECK(vsk_arm_plan(&path, robot, world, "{\"goal\": [0.75, 0.19634954084936207, 0, -2.6179938779914944, 0, "
                                          "2.941592653589793, 0.7853981633974483]}") == VSK_EINVAL);
  CHECK(HAS(vsk_last_error_message(), "post"));
  CHECK(vsk_arm_plan(&path, robot, world, "{\"goal\": [1, 2]}") == VSK_EPARSE);
  CHECK(HAS(vsk_last_error_message(), "expected 7 joint values"));
  CHECK(vsk_arm_plan(&path, robot, world, "{}") == VSK_EPARSE);
  vsk_collision_world_destroy(world);
  vsk_robot_model_destroy(robot);
}

int main(int argc, char** argv) {
  const char* dir = argc > 1 ? argv[1] : ".";
  test_embedders();
  test_store_io(dir);
  test_optimiser();
  test_motion();
  test_reflection();
  test_evaluate(dir);
  test_mujoco();
  test_robot(dir);
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
