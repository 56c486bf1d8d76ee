/* vireskill — the stable C ABI (libvireskill_c.so, CMake target vireskill::c).
 *
 * Conventions (docs/c-api.md):
 *  - Every function returns an int: VSK_OK (0) or a negative VSK_E* code,
 *    one per vireskill ErrorCode. vsk_last_error_message() then describes
 *    the failure; it is thread-local and valid until the next vsk_* call on
 *    the same thread.
 *  - Out-parameters come first. A pointer returned through `char** out` is
 *    the caller's and is freed with vsk_free(); never with free().
 *  - Handles are opaque; every create has a destroy, and destroy(NULL) is a
 *    no-op.
 *  - Options structs start with `uint32_t struct_size` and are initialised
 *    with their VSK_*_INIT macro; a struct_size the library does not know is
 *    refused with VSK_EVERSION. Structs only ever grow at the end.
 *  - Structured data (tasks, plans, skills, rollouts, run configs, reports)
 *    crosses as UTF-8 JSON in the schema of docs/schema.md, checked on the
 *    way in with path-precise VSK_EPARSE errors ("$.plan.steps[2]: ...").
 *  - Host callbacks are per-instance vtables with a user_data pointer; a
 *    callback returning non-zero fails the calling operation with VSK_EUSER
 *    and the host's code and message in the last error.
 *
 * Threading: see each handle. Nothing in this header uses process-global
 * callback slots.
 */
#ifndef VIRESKILL_VIRESKILL_H
#define VIRESKILL_VIRESKILL_H

#include <stddef.h>
#include <stdint.h>

/* The version of this header. capi/CMakeLists.txt refuses to configure when
 * these differ from the project's version, so they cannot drift. */
#define VSK_VERSION_MAJOR 0
#define VSK_VERSION_MINOR 1
#define VSK_VERSION_PATCH 0
/** M * 1000000 + m * 1000 + p: compare with vsk_version_number() at run time. */
#define VSK_VERSION_NUMBER (VSK_VERSION_MAJOR * 1000000 + VSK_VERSION_MINOR * 1000 + VSK_VERSION_PATCH)
#define VSK_VERSION_STRING "0.1.0"

#if defined(_WIN32)
#  define VSK_API
#else
#  define VSK_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- errors and versions ------------------------------------------------ */

/** Return codes: 0 or minus the C++ ErrorCode (core/error.hpp). */
enum {
  VSK_OK = 0,
  VSK_EINVAL = -1,          /**< invalid argument (NULL where not allowed, NaN, empty id) */
  VSK_ERANGE = -2,          /**< a value outside its documented range */
  VSK_ENOTFOUND = -3,       /**< a named thing does not exist */
  VSK_EEXISTS = -4,
  VSK_EUNSUPPORTED = -5,    /**< not available in this build or implementation */
  VSK_EPARSE = -6,          /**< malformed JSON or text */
  VSK_EVERSION = -7,        /**< a newer schema, or a struct_size this library does not know */
  VSK_EIO = -8,
  VSK_ECORRUPT = -9,
  VSK_ECANCELLED = -10,
  VSK_EDEADLINE = -11,
  VSK_ECODE = -12,          /**< generated LMP code failed */
  VSK_ENOPATH = -13,
  VSK_EWORKSPACE = -14,
  VSK_EENVELOPE = -15,
  VSK_EMODEL = -16,         /**< model endpoint unavailable */
  VSK_ERATELIMIT = -17,
  VSK_EBADRESPONSE = -18,
  VSK_EBUDGET = -19,
  VSK_EINSTRUCTION = -20,
  VSK_ECACHEMISS = -21,
  VSK_EENVIRONMENT = -22,
  VSK_EUSER = -23,          /**< a host callback failed */
  VSK_EINTERNAL = -24,      /**< a bug in vireskill: please report it */
  VSK_EBUSY = -25           /**< held by another run (an output directory's lock) */
};

/** VSK_VERSION_NUMBER of the library actually loaded (M*1000000 + m*1000 + p). */
VSK_API int vsk_version_number(void);
/** "0.1.0": static storage. */
VSK_API const char* vsk_version_string(void);
/** The message of the last failed call on this thread ("" if none). Borrowed:
 *  valid until the next vsk_* call on this thread. */
VSK_API const char* vsk_last_error_message(void);
/** The code of the last failed call on this thread (VSK_OK if none). */
VSK_API int vsk_last_error_code(void);
/** "invalid_argument" for VSK_EINVAL, "ok" for VSK_OK, "unknown" otherwise. Static storage. */
VSK_API const char* vsk_error_code_name(int code);
/** Frees anything this library returned through an out-parameter. NULL is a no-op. */
VSK_API void vsk_free(void* pointer);

/* ---- cancellation -------------------------------------------------------- */

/** A stop request another thread can make while a long call runs. Thread-safe. */
typedef struct vsk_cancel vsk_cancel;
VSK_API int vsk_cancel_create(vsk_cancel** out);
/** Requests a stop: the calls given this handle end with VSK_ECANCELLED at their next check. */
VSK_API int vsk_cancel_request(vsk_cancel* cancel);
VSK_API void vsk_cancel_destroy(vsk_cancel* cancel);

/* ---- host environments ----------------------------------------------------- */

/** A recorded camera frame as the host gives it. `rgb` is width*height*3
 *  bytes, row-major, top row first, owned by the host and valid until the
 *  next callback on the same environment. */
typedef struct vsk_frame {
  int32_t width;
  int32_t height;
  int32_t step_index;   /**< the plan step it was recorded in (-1: none) */
  double timestamp;     /**< seconds since reset */
  const uint8_t* rgb;
} vsk_frame;

/**
 * A host's world (simulator or robot). Every callback receives `user_data`
 * and returns 0 on success, any non-zero host code on failure (then
 * `last_error`, if set, gives the message). A JSON string a callback returns
 * through `const char** out` is owned by the host and must stay valid until
 * the next callback on the same environment.
 *
 * JSON forms (docs/c-api.md): scene {"object_names": [...], "workspace":
 * {"min": [x,y,z], "max": [x,y,z]}}; observation {"name", "position": [..],
 * "aabb": {"min", "max"}, "normal": [..]?, "points": [[x,y,z]...]?};
 * end effector {"pose": {"position": [..], "orientation": [w,x,y,z]},
 * "gripper_opening": 0..1, "holding": name|null}; trajectory (given to the
 * host) {"waypoints": [{"pose", "gripper", "speed_scale",
 * "time_from_start"}...]}; follow report {"outcomes": ["reached"|"stalled"|
 * "collided"...], "completed": bool}; points {"points": [[x,y,z]...]}.
 *
 * Threading: the library calls one environment from one thread at a time
 * (the thread of the call that uses it).
 */
typedef struct vsk_environment_vtable {
  uint32_t struct_size;
  void* user_data;
  /* required */
  int (*reset)(void* user_data, const char* task_json, uint64_t seed, const char** out_scene_json);
  int (*detect)(void* user_data, const char* name, const char** out_observation_json);
  int (*end_effector)(void* user_data, const char** out_end_effector_json);
  int (*follow)(void* user_data, const char* trajectory_json, int32_t step_index, const char** out_report_json);
  int (*success)(void* user_data, int* out_success);
  /* optional: NULL means "none" (no scene points, no frames, no privileged state) */
  int (*scene_points)(void* user_data, const char** out_points_json);
  int (*frame_count)(void* user_data, size_t* out_count);
  int (*frame)(void* user_data, size_t index, vsk_frame* out_frame);
  int (*state)(void* user_data, const char** out_state_json); /* docs/schema.md SceneState; NULL json = none */
  const char* (*last_error)(void* user_data);                 /* the message of the last failed callback */
  void (*destroy)(void* user_data);                           /* called once by vsk_environment_destroy */
} vsk_environment_vtable;
#define VSK_ENVIRONMENT_VTABLE_INIT {sizeof(vsk_environment_vtable), NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL}

typedef struct vsk_environment vsk_environment;
/** Wraps the host's vtable (copied; user_data must outlive the handle). VSK_EINVAL if a required member is NULL. */
VSK_API int vsk_environment_create(vsk_environment** out, const vsk_environment_vtable* vtable);
VSK_API void vsk_environment_destroy(vsk_environment* environment);

/* ---- host language models -------------------------------------------------- */

/**
 * A host's language (or vision-language) model. `complete` gets a chat
 * request and returns the reply, both JSON (docs/c-api.md "Models"):
 * request {"messages": [{"role": "system"|"user"|"assistant", "content": text,
 * "images": [{"mime_type": "image/png", "base64": ...}]}], "model": name or "",
 * "temperature", "max_tokens", "seed": n|null, "stop": [...], "response_format":
 * {"name", "schema"}|null, "phase": "plan"|"compose"|...}; reply {"text": ...,
 * "model"?, "finish_reason"?, "prompt_tokens"?, "completion_tokens"?}. The
 * reply string is the host's, valid until the next call of `complete` on the
 * same thread. Return non-zero on failure (then `last_error` gives the text).
 *
 * Threading: `complete` may be called from several threads at once (the
 * loop's workers); it must be thread-safe.
 */
typedef struct vsk_language_model_vtable {
  uint32_t struct_size;
  void* user_data;
  const char* name;  /**< for logs and provenance, e.g. "my-lab:llama3"; copied */
  int (*complete)(void* user_data, const char* request_json, const char** out_reply_json); /* required */
  const char* (*last_error)(void* user_data);                                            /* optional */
  void (*destroy)(void* user_data);  /* optional: called once when the last user of the model is gone */
} vsk_language_model_vtable;
#define VSK_LANGUAGE_MODEL_VTABLE_INIT {sizeof(vsk_language_model_vtable), NULL, NULL, NULL, NULL, NULL}

typedef struct vsk_language_model vsk_language_model;
VSK_API int vsk_language_model_create(vsk_language_model** out, const vsk_language_model_vtable* vtable);
/** Releases this handle; planners made from the model keep it alive until they are destroyed. */
VSK_API void vsk_language_model_destroy(vsk_language_model* model);

/* ---- skill store ------------------------------------------------------------ */

/** The SQLite skill store. Thread-safe: one handle may be shared by threads. */
typedef struct vsk_skill_store vsk_skill_store;
typedef struct vsk_skill_store_options {
  uint32_t struct_size;
  const char* path;          /**< file path, or ":memory:" */
  int32_t create_if_missing; /**< default 1 */
  int32_t read_only;         /**< default 0 */
  int32_t busy_timeout_ms;   /**< default 10000 */
} vsk_skill_store_options;
#define VSK_SKILL_STORE_OPTIONS_INIT {sizeof(vsk_skill_store_options), NULL, 1, 0, 10000}

VSK_API int vsk_skill_store_open(vsk_skill_store** out, const vsk_skill_store_options* options);
VSK_API void vsk_skill_store_close(vsk_skill_store* store);
/** Stores a skill (docs/schema.md "skill") as of training iteration `iteration` (>= 1). */
VSK_API int vsk_skill_store_put(int32_t* out_version, vsk_skill_store* store, const char* skill_json, int32_t iteration);
/** The task's skill as of iteration `as_of` (< 0: the latest). *out is NULL when there is none. */
VSK_API int vsk_skill_store_get(char** out_skill_json, vsk_skill_store* store, const char* task_id, int32_t as_of);
/** Every version of a task, oldest first: [{"version", "iterations", "content_hash", "trials", "successes"}...]. */
VSK_API int vsk_skill_store_history(char** out_json, vsk_skill_store* store, const char* task_id);
/** Ids of the tasks with a skill: ["task/a", ...]. */
VSK_API int vsk_skill_store_tasks(char** out_json, vsk_skill_store* store);
/** Adds a trial outcome; a non-empty `trial_key` counts once per version. NULL key = unkeyed. */
VSK_API int vsk_skill_store_record_trial(vsk_skill_store* store, const char* task_id, int32_t version, int success,
                                         const char* trial_key);

/* ---- planning and execution ------------------------------------------------------ */

/** A planner. Thread-safe: may be shared by threads. */
typedef struct vsk_planner vsk_planner;
/** The rule-based offline planner (no model). */
VSK_API int vsk_planner_create_offline(vsk_planner** out);
/** The LLM planner (VoxPoser prompts) over a host model; it keeps the model alive. */
VSK_API int vsk_planner_create_llm(vsk_planner** out, vsk_language_model* model);
VSK_API void vsk_planner_destroy(vsk_planner* planner);
/** A plan (docs/schema.md "plan") for `task_json` given the scene's object names (a JSON array). */
VSK_API int vsk_planner_plan(char** out_plan_json, vsk_planner* planner, const char* task_json,
                             const char* object_names_json, uint64_t seed);

/** The VoxPoser executor. Thread-safe: concurrent runs, one environment each. */
typedef struct vsk_executor vsk_executor;
/** `config_json`: NULL for the defaults, or {"table_height": z, "map_size": n}. */
VSK_API int vsk_executor_create(vsk_executor** out, const char* config_json);
VSK_API void vsk_executor_destroy(vsk_executor* executor);
/** Runs a skill on the environment (reset with `seed` first) and returns the
 *  rollout (docs/schema.md "rollout"). `code_generator` may be NULL (replay
 *  only: a missing program is a failed rollout, never a model call).
 *  `cancel` may be NULL. */
VSK_API int vsk_executor_run(char** out_rollout_json, vsk_executor* executor, const char* skill_json,
                             const char* task_json, vsk_environment* environment, uint64_t seed,
                             vsk_planner* code_generator, vsk_cancel* cancel);

/* ---- the lifelong loop ------------------------------------------------------------ */

/** Makes one environment per worker (called from the worker's thread). Return 0 and set *out. */
typedef int (*vsk_environment_factory)(void* user_data, vsk_environment** out);
/** Progress: a JSON object {"phase": "train"|"eval", "task", "iteration"|"snapshot", ...} per unit. */
typedef void (*vsk_progress_callback)(void* user_data, const char* event_json);

typedef struct vsk_run_options {
  uint32_t struct_size;
  vsk_environment_factory make_environment;  /**< required */
  void* environment_user_data;
  vsk_progress_callback progress;            /**< may be NULL; called on worker threads, serialised */
  void* progress_user_data;
  vsk_cancel* cancel;                        /**< may be NULL */
  vsk_language_model* model;                 /**< NULL: offline; else the LLM planner and the model-based reflectors */
} vsk_run_options;
#define VSK_RUN_OPTIONS_INIT {sizeof(vsk_run_options), NULL, NULL, NULL, NULL, NULL, NULL}

/**
 * Trains and evaluates (Algorithms 1 and 2) offline, as `vireskill train`:
 * `config_json` = {"strategies": ["vireskill", ...], "tasks": [task...],
 * "out": "dir", "rounds": 2, "iterations": 5, "trials": 5, "jobs": 1,
 * "seed": 0, "fresh": false, "executor": {...}}. With options->model the
 * planner is the LLM planner and the reflectors the model-based ones
 * (docs/loop.md "Strategies"); without, offline. Writes <out>/<strategy>.db,
 * journals and report.json/html (resumable, one run per directory) and
 * returns the report (docs/report.md) through *out_report_json.
 */
VSK_API int vsk_train(char** out_report_json, const char* config_json, const vsk_run_options* options);

#ifdef __cplusplus
}
#endif

#endif /* VIRESKILL_VIRESKILL_H */
