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
 *    with their VSK_*_INIT macro or vsk_*_init(&s, sizeof s); a struct_size
 *    the library does not know is refused with VSK_EVERSION. Structs only
 *    ever grow at the end.
 *  - Structured data (tasks, plans, skills, rollouts, run configs, reports)
 *    crosses as UTF-8 JSON in the schema of docs/schema.md, checked on the
 *    way in with path-precise VSK_EPARSE errors ("$.plan.steps[2]: ...").
 *  - Host callbacks are per-instance vtables with a user_data pointer; a
 *    callback returning non-zero fails the calling operation with VSK_EUSER
 *    and the host's code and message in the last error.
 *
 * Threading: see each handle. Nothing in this header uses process-global
 * callback slots.
 *
 * Version history (docs/c-api.md "Version history"; test VSK_VERSION_NUMBER):
 *  0.1.0  the first ABI: errors, cancellation, host environments and models,
 *         the skill store, planners, the executor, vsk_train / vsk_evaluate,
 *         and every part as a handle (embedders, retrieval, the optimiser,
 *         motion, rollouts and reflectors, the MuJoCo world and task suite).
 *  0.2.0  vsk_frame versioned, with perception (depth, masks, labels,
 *         camera), sensors, vsk_planner_replan, the perception reflector; a
 *         host's own planner, reflector and skill store; robot models and
 *         vsk_arm_plan, the environment's arm_reading; the vsk_*_init
 *         functions; the vsk_error_code enum; one naming rule (a noun, then
 *         _create / _destroy or a verb): vsk_skill_store_create_sql /
 *         _destroy, vsk_rollout_to_json, vsk_optimiser_run,
 *         vsk_trajectory_time_parametrise, vsk_mujoco_task_suite, the old
 *         names kept as deprecated aliases.
 */
#ifndef VIRESKILL_VIRESKILL_H
#define VIRESKILL_VIRESKILL_H

#include <stddef.h>
#include <stdint.h>

/* The version of this header. capi/CMakeLists.txt refuses to configure when
 * these differ from the project's version, so they cannot drift. */
#define VSK_VERSION_MAJOR 0
#define VSK_VERSION_MINOR 2
#define VSK_VERSION_PATCH 0
/** M * 1000000 + m * 1000 + p: compare with vsk_version_number() at run time. */
#define VSK_VERSION_NUMBER (VSK_VERSION_MAJOR * 1000000 + VSK_VERSION_MINOR * 1000 + VSK_VERSION_PATCH)
#define VSK_VERSION_STRING "0.2.0"

#if defined(_WIN32)
#  define VSK_API
#else
#  define VSK_API __attribute__((visibility("default")))
#endif

/* A name kept for hosts written against an older header; a host that
 * defines VSK_NO_DEPRECATED before including this header does not see them. */
#if defined(__GNUC__) || defined(__clang__)
#  define VSK_DEPRECATED(replacement) __attribute__((deprecated("use " replacement)))
#else
#  define VSK_DEPRECATED(replacement)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- errors and versions ------------------------------------------------ */

/** Return codes: 0 or minus the C++ ErrorCode (core/error.hpp). Functions
 *  return them as an int; the enum names the values (0.2). */
typedef enum vsk_error_code {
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
} vsk_error_code;

/** VSK_VERSION_NUMBER of the library actually loaded (M*1000000 + m*1000 + p). */
VSK_API int vsk_version_number(void);
/** "0.2.0": static storage. */
VSK_API const char* vsk_version_string(void);
/** The message of the last failed call on this thread ("" if none). Borrowed:
 *  valid until the next vsk_* call on this thread that can fail (every call
 *  returning an int code clears it when it succeeds; vsk_version_number,
 *  vsk_version_string, vsk_last_error_*, vsk_error_code_name, vsk_free and
 *  the *_destroy functions leave it as it is). */
VSK_API const char* vsk_last_error_message(void);
/** The code of the last failed call on this thread (VSK_OK if none). */
VSK_API int vsk_last_error_code(void);
/** "invalid_argument" for VSK_EINVAL, "ok" for VSK_OK, "unknown" otherwise. Static storage. */
VSK_API const char* vsk_error_code_name(int code);
/** Frees anything this library returned through an out-parameter. NULL is a no-op. */
VSK_API void vsk_free(void* pointer);

/** Log levels of vsk_set_log_callback. */
#define VSK_LOG_DEBUG 0
#define VSK_LOG_INFO 1
#define VSK_LOG_WARNING 2
#define VSK_LOG_ERROR 3
/** A host's log sink: `source` names the module ("loop.trainer"), both strings valid for the call only. */
typedef void (*vsk_log_callback)(void* user_data, int32_t level, const char* source, const char* message);
/**
 * Routes the library's log messages (by default warnings and errors go to
 * stderr) to `callback`; NULL restores stderr. `min_level` (VSK_LOG_*) drops
 * what is below it before the callback. The callback is called from any
 * thread that calls into the library (the loop's workers too): it must be
 * thread-safe and must not call back into vireskill. VSK_EINVAL for a level
 * outside 0..3.
 */
VSK_API int vsk_set_log_callback(vsk_log_callback callback, void* user_data, int32_t min_level);

/* ---- cancellation -------------------------------------------------------- */

/** A stop request another thread can make while a long call runs. Thread-safe. */
typedef struct vsk_cancel vsk_cancel;
VSK_API int vsk_cancel_create(vsk_cancel** out);
/** Requests a stop: the calls given this handle end with VSK_ECANCELLED at their next check. */
VSK_API int vsk_cancel_request(vsk_cancel* cancel);
VSK_API void vsk_cancel_destroy(vsk_cancel* cancel);

/* ---- host environments ----------------------------------------------------- */

/**
 * A recorded camera frame. Every buffer is row-major, top row first, owned by
 * whoever filled the struct (the host in the environment's `frame` callback,
 * valid until the next callback on the same environment; the rollout in
 * vsk_rollout_frame, valid while it lives).
 *
 * `rgb` (width*height*3 bytes) is required. What an RGB-D camera with an
 * instance segmenter adds is optional, and it is what the perception-grounded
 * reflectors need (docs/c-api.md "What each reflector needs"):
 *   `depth_mm`   width*height values, millimetres along the optical axis, 0 = no reading;
 *   `segments`   width*height bytes, 0 = nothing, k = labels[k - 1];
 *   `labels`     label_count names (at most 255), the scene's object names;
 *   the camera   position (world, metres), rotation (row-major 3x3: its columns
 *                are the camera's x (right), y (up) and z axes; it looks along
 *                -z), fovy_degrees (pinhole, square pixels, principal point at
 *                the centre). has_camera = 0: no camera.
 * A frame carries perception when depth_mm, segments, labels and the camera
 * are all given.
 *
 * Versioned: `struct_size` first (VSK_FRAME_INIT). In the `frame` callback
 * the library passes a zeroed struct with struct_size set to its own size;
 * a host fills the fields its header has. A frame the host gives
 * (vsk_rollout_add_frame) or asks for (vsk_rollout_frame) with a struct_size
 * the library does not know is VSK_EVERSION. Grows only at the end.
 */
typedef struct vsk_frame {
  uint32_t struct_size;
  int32_t width;
  int32_t height;
  int32_t step_index;   /**< the plan step it was recorded in (-1: none) */
  double timestamp;     /**< seconds since reset */
  const uint8_t* rgb;
  const uint16_t* depth_mm;
  const uint8_t* segments;
  const char* const* labels;
  uint32_t label_count;
  int32_t has_camera;
  double camera_position[3];
  double camera_rotation[9];
  double camera_fovy_degrees;
} vsk_frame;
#define VSK_FRAME_INIT {sizeof(vsk_frame), 0, 0, -1, 0.0, NULL, NULL, NULL, NULL, 0, 0, {0, 0, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 1}, 45.0}
/** The defaults of VSK_FRAME_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_frame) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_frame_init(vsk_frame* out, size_t struct_size);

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
 * "gripper_opening": 0..1, "holding": name|null} — gripper_opening is the
 * *measured* jaw gap over the maximum: 1 open, 0 closed on nothing, > 0 while
 * an object is between the closed fingers (the perception reflector tells a
 * grasp from a miss by it; the executor warns once when a world reports 0
 * while `holding` names an object); trajectory (given to the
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
  int (*state)(void* user_data, const char** out_state_json); /* docs/schema.md "Scene state"; NULL json = none */
  const char* (*last_error)(void* user_data);                 /* the message of the last failed callback */
  void (*destroy)(void* user_data);                           /* called once by vsk_environment_destroy */
  /* What the world's sensors give reflection: VSK_SENSORS_DECLARED plus any of
   * VSK_SENSORS_FRAMES, _PERCEPTION and _STATE; 0 = not declared. Declared,
   * a reflector that cannot work with this world is refused before training
   * (vsk_train's "reflector"); undeclared, the first failure it cannot
   * diagnose tells. */
  uint32_t sensors;
  /* optional: the arm carrying the gripper, as the robot reports it:
   * {"joints": [rad...], "base": {"position": [x, y, z], "orientation": [w, x, y, z]}}
   * (joints in the robot model's order, base in the world frame). NULL, or a
   * NULL json: no arm. An executor given a robot model ("arm" in its config)
   * checks every motion against the arm from it, and refuses a world whose
   * reading does not fit the model at the rollout's start. */
  int (*arm_reading)(void* user_data, const char** out_arm_json);
} vsk_environment_vtable;
#define VSK_ENVIRONMENT_VTABLE_INIT {sizeof(vsk_environment_vtable), NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, 0u, NULL}
/** The defaults of VSK_ENVIRONMENT_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_environment_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_environment_vtable_init(vsk_environment_vtable* out, size_t struct_size);
#define VSK_SENSORS_DECLARED 1u   /**< the host says what it has (vsk_environment_vtable.sensors) */
#define VSK_SENSORS_FRAMES 2u     /**< frame_count / frame give camera frames */
#define VSK_SENSORS_PERCEPTION 4u /**< ...with depth_mm, segments, labels and the camera (vsk_frame) */
#define VSK_SENSORS_STATE 8u      /**< the state callback gives privileged simulator state */

typedef struct vsk_environment vsk_environment;
/** Wraps the host's vtable (copied; user_data must outlive the handle). VSK_EINVAL if a required member is NULL. */
VSK_API int vsk_environment_create(vsk_environment** out, const vsk_environment_vtable* vtable);
VSK_API void vsk_environment_destroy(vsk_environment* environment);

/* ---- host language models -------------------------------------------------- */

/**
 * A host's language (or vision-language) model. `complete` gets a chat
 * request and returns the reply, both JSON (docs/c-api.md "Host models"):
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
/** The defaults of VSK_LANGUAGE_MODEL_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_language_model_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_language_model_vtable_init(vsk_language_model_vtable* out, size_t struct_size);

typedef struct vsk_language_model vsk_language_model;
VSK_API int vsk_language_model_create(vsk_language_model** out, const vsk_language_model_vtable* vtable);
/** Releases this handle; planners made from the model keep it alive until they are destroyed. */
VSK_API void vsk_language_model_destroy(vsk_language_model* model);

/* ---- skill store ------------------------------------------------------------ */

/** The skill store: a SQLite file, or a PostgreSQL memory shared by many
 * robots and trainers. Thread-safe: one handle may be shared by threads. */
typedef struct vsk_skill_store vsk_skill_store;
typedef struct vsk_skill_store_options {
  uint32_t struct_size;
  /** file path, ":memory:", "sqlite:PATH", or "postgresql://...[?schema=NAME]" (libpq's URI; docs/memory.md) */
  const char* path;
  int32_t create_if_missing; /**< default 1 */
  int32_t read_only;         /**< default 0 */
  int32_t busy_timeout_ms;   /**< default 10000 (SQLite: how long a write waits for another process's lock) */
} vsk_skill_store_options;
#define VSK_SKILL_STORE_OPTIONS_INIT {sizeof(vsk_skill_store_options), NULL, 1, 0, 10000}
/** The defaults of VSK_SKILL_STORE_OPTIONS_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_skill_store_options) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_skill_store_options_init(vsk_skill_store_options* out, size_t struct_size);

/** Opens (or creates) a built-in store: SQLite or PostgreSQL, as `options->path` names it (0.2). */
VSK_API int vsk_skill_store_create_sql(vsk_skill_store** out, const vsk_skill_store_options* options);
VSK_API void vsk_skill_store_destroy(vsk_skill_store* store);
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

/** Every task's skill as of iteration `iteration` (< 0: the latest): {"task/a": skill, ...}. */
VSK_API int vsk_skill_store_snapshot(char** out_json, vsk_skill_store* store, int32_t iteration);
/** Flags of vsk_skill_store_export (or them together; 0 = every version, all or nothing). */
#define VSK_EXPORT_LATEST_ONLY 1 /**< one record per task: its latest skill */
#define VSK_EXPORT_PARTIAL 2     /**< write every readable record; list the unreadable ones in "errors" */
/** Writes the store as JSON lines (docs/memory.md "Export") to `path` (through a
 *  temporary file, renamed at the end). `flags`: VSK_EXPORT_* (1 was and is
 *  "latest only"). Without VSK_EXPORT_PARTIAL a record that cannot be read (a
 *  damaged row) fails the export and leaves `path` as it was. Returns
 *  {"tasks", "records", "errors": [{"task", "iteration", "message"}...]}
 *  (iteration 0 = the task's history; out_report_json may be NULL). */
VSK_API int vsk_skill_store_export(char** out_report_json, vsk_skill_store* store, const char* path, int flags);
/** Reads JSON lines from `path` into the store. `partial` = 0: all or nothing
 *  (a bad line stores nothing and names its line number). Returns
 *  {"records", "skipped", "errors": [{"line", "message"}...]} (out_report_json may be NULL). */
VSK_API int vsk_skill_store_import(char** out_report_json, vsk_skill_store* store, const char* path, int partial);

/* ---- planning and execution ------------------------------------------------------ */

/** A planner. Thread-safe: may be shared by threads. */
typedef struct vsk_planner vsk_planner;
/** A failure diagnoser (below). */
typedef struct vsk_reflector vsk_reflector;
/** The rule-based offline planner (no model). */
VSK_API int vsk_planner_create_offline(vsk_planner** out);
/** The LLM planner (VoxPoser prompts) over a host model; it keeps the model alive. */
VSK_API int vsk_planner_create_llm(vsk_planner** out, vsk_language_model* model);
VSK_API void vsk_planner_destroy(vsk_planner* planner);
/** A plan (docs/schema.md "plan") for `task_json` given the scene's object names (a JSON array). */
VSK_API int vsk_planner_plan(char** out_plan_json, vsk_planner* planner, const char* task_json,
                             const char* object_names_json, uint64_t seed);
/**
 * A repaired plan: `failed_plan_json` (docs/schema.md "plan") failed as
 * `diagnosis_json` says (docs/schema.md "diagnosis"; vsk_reflector_diagnose
 * gives one). `attempt` counts the replans (1 for the first); `seed` as for
 * vsk_planner_plan. The diagnosis is used as given: pass only what your
 * strategy's method has (docs/loop.md "What each strategy is given").
 */
VSK_API int vsk_planner_replan(char** out_plan_json, vsk_planner* planner, const char* task_json,
                               const char* failed_plan_json, const char* diagnosis_json,
                               const char* object_names_json, uint64_t seed, int32_t attempt);

/** The VoxPoser executor. Thread-safe: concurrent runs, one environment each. */
typedef struct vsk_executor vsk_executor;
/** `config_json`: NULL for the defaults, or {"preset": "default"|"mujoco"|"mujoco-panda"|
 *  "mujoco-floating", "table_height": z, "map_size": n, "arm": "panda" | {"urdf": path,
 *  "base_link": name, "tip_link": name}}: "mujoco" starts from the MuJoCo world's settings
 *  for its default robot, the Panda (its table, hand and arm; VSK_EUNSUPPORTED without
 *  MuJoCo), "mujoco-panda" the same, "mujoco-floating" for its floating gripper (a world
 *  made with "robot": "floating"); the other keys override. "arm": the host's robot model —
 *  every motion is then checked against the arm (reach, joint speeds, self-collision,
 *  links against the scene) from the environment's arm_reading. */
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
/** Makes the skill store of one strategy (called once per strategy, before it
 *  trains, on the calling thread). Return 0 and set *out; the run destroys the
 *  handle when it is done with it. */
typedef int (*vsk_store_factory)(void* user_data, const char* strategy, vsk_skill_store** out);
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
  /* added in 0.2: a host's own parts (vsk_planner_create, vsk_reflector_create,
   * vsk_skill_store_create, or any built-in handle). The run borrows the
   * planner and reflector: they must outlive the call. */
  vsk_planner* planner;              /**< NULL: built in; else plans, repairs and programs for every strategy */
  vsk_reflector* reflector;          /**< NULL: built in; else diagnoses for every strategy that reflects */
  vsk_store_factory make_store;      /**< NULL: <out>/<strategy>.db; else each strategy's store */
  void* store_user_data;
} vsk_run_options;
#define VSK_RUN_OPTIONS_INIT {sizeof(vsk_run_options), NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL}
/** The defaults of VSK_RUN_OPTIONS_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_run_options) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_run_options_init(vsk_run_options* out, size_t struct_size);

/**
 * Trains and evaluates (Algorithms 1 and 2) offline, as `vireskill train`:
 * `config_json` = {"strategies": ["vireskill", ...], "tasks": [task...],
 * "out": "dir", "rounds": 2, "iterations": 5, "trials": 5, "jobs": 1,
 * "seed": 0, "fresh": false, "wait": false, "title": "...", "executor":
 * {...}, "models": {model config}?} (unknown keys are VSK_EPARSE).
 * "models" selects the built-in OpenAI-compatible endpoint (docs/models.md). With options->model the
 * planner is the LLM planner and the reflectors the model-based ones
 * (docs/loop.md "Strategies"); without, offline. options->planner /
 * reflector / make_store replace those parts with the host's (0.2). Writes <out>/<strategy>.db,
 * journals and report.json/html (resumable, one run per directory) and
 * returns the report (docs/report.md) through *out_report_json.
 */
VSK_API int vsk_train(char** out_report_json, const char* config_json, const vsk_run_options* options);

/* ==== every part of the library as a handle ==== */

/* ---- evaluation alone ------------------------------------------------------ */

/**
 * Evaluates (Algorithm 2) the skills of one store, as the second half of
 * vsk_train: `config_json` = {"store": "path.db" (must exist), "tasks":
 * [task...], "snapshots": K (default: the last iteration at which any of
 * these tasks got a version), "trials": 5, "jobs": 1, "seed": 0, "journal":
 * "path.jsonl"? (resumable when set), "executor": {...}}. Only replays: no
 * model is ever called (options->model is ignored). Returns {"complete":
 * true, "learning_curve": [rate per snapshot], "scores": [{"task",
 * "snapshot", "has_skill", "skill_hash", "successes", "trials", "reused",
 * "model_calls", "failure_kinds"}...]}; a stopped run returns
 * VSK_ECANCELLED and no result (rerun with the same journal to resume).
 */
VSK_API int vsk_evaluate(char** out_result_json, const char* config_json, const vsk_run_options* options);

/* ---- built-in models ------------------------------------------------------- */

/** The OpenAI-compatible endpoint (OpenAI, vLLM, Ollama, llama.cpp server)
 *  from a model config (docs/models.md "Configuration": {"base_url",
 *  "api_key", "code_model", "vision_model", ...}); NULL config = the
 *  VIRESKILL_* / OPENAI_* environment variables. Makes no call until used.
 *  Thread-safe. */
VSK_API int vsk_language_model_create_openai(vsk_language_model** out, const char* config_json);

/* ---- embedders ------------------------------------------------------------- */

/**
 * A host's text embedder. `embed` writes `count` vectors of `dimension`
 * floats, one after another, into `out_vectors` (the library's buffer of
 * exactly count * dimension floats). `name` identifies the vectors in the
 * store (vectors of different embedders are never compared). Threading:
 * `embed` may be called from several threads at once.
 */
typedef struct vsk_embedder_vtable {
  uint32_t struct_size;
  void* user_data;
  const char* name;   /**< required, copied, e.g. "my-lab:e5-small" */
  int32_t dimension;  /**< required, 1..65536 */
  int (*embed)(void* user_data, const char* const* texts, size_t count, float* out_vectors); /* required */
  const char* (*last_error)(void* user_data);                                            /* optional */
  void (*destroy)(void* user_data); /* optional: called once when the last user of the embedder is gone */
} vsk_embedder_vtable;
#define VSK_EMBEDDER_VTABLE_INIT {sizeof(vsk_embedder_vtable), NULL, NULL, 0, NULL, NULL, NULL}
/** The defaults of VSK_EMBEDDER_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_embedder_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_embedder_vtable_init(vsk_embedder_vtable* out, size_t struct_size);

/** An embedder. Thread-safe. Retrievers made from it keep it alive. */
typedef struct vsk_embedder vsk_embedder;
VSK_API int vsk_embedder_create(vsk_embedder** out, const vsk_embedder_vtable* vtable);
/** The built-in lexical embedder (hashed words, word pairs and character trigrams; no model). `dimension` 0 = 256. */
VSK_API int vsk_embedder_create_lexical(vsk_embedder** out, int32_t dimension);
/** The OpenAI-compatible /embeddings endpoint from a model config (as vsk_language_model_create_openai). */
VSK_API int vsk_embedder_create_openai(vsk_embedder** out, const char* config_json);
VSK_API void vsk_embedder_destroy(vsk_embedder* embedder);
/** Vector length (0 for an endpoint that has not answered yet and was given no embedding_dimension). */
VSK_API int vsk_embedder_dimension(int32_t* out_dimension, vsk_embedder* embedder);
/** Embeds `count` texts into `out_vectors` (caller's buffer of `capacity` floats).
 *  VSK_ERANGE, writing nothing, when capacity < count * dimension. */
VSK_API int vsk_embedder_embed(float* out_vectors, size_t capacity, vsk_embedder* embedder, const char* const* texts,
                               size_t count);

/* ---- retrieval (formula R) ------------------------------------------------- */

/** An index of a store's skills. One thread at a time (hold a lock to share it);
 *  the store and embedder it uses may be used by other threads meanwhile. */
typedef struct vsk_retriever vsk_retriever;
/** Indexes every skill of `store` with `embedder`; both are kept alive by the retriever. */
VSK_API int vsk_retriever_create(vsk_retriever** out, vsk_skill_store* store, vsk_embedder* embedder);
VSK_API void vsk_retriever_destroy(vsk_retriever* retriever);
/** Re-reads one task from the store (NULL: the whole store), e.g. after a put. */
VSK_API int vsk_retriever_refresh(vsk_retriever* retriever, const char* task_id);
/**
 * Formula (R): query {"task_id": "", "task_description": "...",
 * "failed_plan": plan|null, "k": 4, "task_threshold": 0.5,
 * "exclude_current_task": false, "skill_transfer": true,
 * "other_tasks_as_of": n|null} -> [{"rule": "task_similarity"|
 * "line_similarity", "score", "task_score", "line_score", "skill": skill}...].
 */
VSK_API int vsk_retriever_retrieve(char** out_hits_json, vsk_retriever* retriever, const char* query_json);

/* ---- the value-map optimiser ----------------------------------------------- */

/** A voxel map the caller owns: size_x * size_y * size_z doubles in C order
 *  (index (x * size_y + y) * size_z + z; numpy's default), `length` elements.
 *  Borrowed for the call only; never copied. */
typedef struct vsk_voxel_map {
  int32_t size_x;
  int32_t size_y;
  int32_t size_z;
  const double* data;
  size_t length; /**< must equal size_x * size_y * size_z */
} vsk_voxel_map;

typedef struct vsk_optimise_request {
  uint32_t struct_size;
  int32_t start[3];          /**< voxel of the movable; inside the grid */
  int32_t object_centric;    /**< non-zero: pushing an object (planar moves) */
  vsk_voxel_map affordance;  /**< required: voxels equal to 1 are targets */
  vsk_voxel_map avoidance;   /**< data NULL: no obstacles; else the affordance map's shape */
} vsk_optimise_request;
#define VSK_OPTIMISE_REQUEST_INIT {sizeof(vsk_optimise_request), {0, 0, 0}, 0, {0, 0, 0, NULL, 0}, {0, 0, 0, NULL, 0}}
/** The defaults of VSK_OPTIMISE_REQUEST_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_optimise_request) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_optimise_request_init(vsk_optimise_request* out, size_t struct_size);

typedef struct vsk_optimise_result {
  uint32_t struct_size;
  size_t path_length;      /**< points in the path (also set when VSK_ERANGE: the capacity needed) */
  size_t raw_path_length;  /**< voxels the walk or search visited, start included */
  int32_t reached_target;  /**< the raw path ends on a target voxel */
  int32_t stopped;         /**< voxposer mode: the stop rule fired */
  int64_t expansions;      /**< improved mode: A* nodes expanded */
} vsk_optimise_result;
#define VSK_OPTIMISE_RESULT_INIT {sizeof(vsk_optimise_result), 0, 0, 0, 0, 0}
/** The defaults of VSK_OPTIMISE_RESULT_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_optimise_result) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_optimise_result_init(vsk_optimise_result* out, size_t struct_size);

/** VoxPoser's path optimiser. One thread at a time; make one per thread. */
typedef struct vsk_optimiser vsk_optimiser;
/** `config_json`: NULL for VoxPoser's defaults, or {"mode": "voxposer"|"improved",
 *  "target_map_weight", "obstacle_map_weight", "obstacle_map_gaussian_sigma",
 *  "max_steps", "stop_threshold", "threads", ...} (docs/voxel.md). */
VSK_API int vsk_optimiser_create(vsk_optimiser** out, const char* config_json);
VSK_API void vsk_optimiser_destroy(vsk_optimiser* optimiser);
/**
 * Plans one path: writes the post-processed path as x, y, z triples
 * (fractional voxel coordinates) into `out_path` (caller's buffer of
 * 3 * `path_capacity` doubles). VSK_ERANGE, with result->path_length set
 * to the points needed (> 0), when path_capacity is too small; VSK_ERANGE
 * with path_length 0 when the start voxel is outside the grid. `out_result`
 * (struct_size set) may be NULL only if the path's length is not needed.
 * `cancel` may be NULL. VSK_ENOPATH (improved mode) when every target is blocked.
 */
VSK_API int vsk_optimiser_run(vsk_optimise_result* out_result, double* out_path, size_t path_capacity,
                              vsk_optimiser* optimiser, const vsk_optimise_request* request, vsk_cancel* cancel);

/* ---- motion: collision world, planner, safety envelope ---------------------- */

/** Obstacles for motion planning. Not thread-safe while being changed. */
typedef struct vsk_collision_world vsk_collision_world;
/** `options_json` = {"workspace": {"min": [x,y,z], "max": [x,y,z]} (required),
 *  "table_height": z|null, "safety_margin": 0.005, "voxel_size": 0.01}. */
VSK_API int vsk_collision_world_create(vsk_collision_world** out, const char* options_json);
VSK_API void vsk_collision_world_destroy(vsk_collision_world* world);
/** Adds (or replaces) an axis-aligned box obstacle. */
VSK_API int vsk_collision_world_add_box(vsk_collision_world* world, const char* name, const double min[3],
                                        const double max[3]);
VSK_API int vsk_collision_world_remove(vsk_collision_world* world, const char* name);
/** The gripper may touch this object (e.g. the one it grasps next). */
VSK_API int vsk_collision_world_allow_contact(vsk_collision_world* world, const char* name);

/** OMPL over FCL: collision-free paths through waypoints. Thread-safe for plan calls. */
typedef struct vsk_motion_planner vsk_motion_planner;
/** Keeps `world` alive. `options_json`: NULL or {"planner": "RRTConnect"|"RRT"|"BiTRRT"|"RRTstar",
 *  "time_budget": 1.0, "seed": 1, "simplify": true, "range": 0, "rotation_weight": 0.1,
 *  "workspace_margin": 0}. */
VSK_API int vsk_motion_planner_create(vsk_motion_planner** out, vsk_collision_world* world, const char* options_json);
VSK_API void vsk_motion_planner_destroy(vsk_motion_planner* planner);
/** waypoints {"waypoints": [{"pose", "gripper", "speed_scale"}...]} (the first is the current pose)
 *  -> the same form with detours inserted, untimed (time it with
 *  vsk_trajectory_time_parametrise). VSK_ENOPATH (a waypoint in collision, no detour in
 *  the budget), VSK_EWORKSPACE (a waypoint outside the workspace). */
VSK_API int vsk_motion_planner_plan(char** out_trajectory_json, vsk_motion_planner* planner, const char* waypoints_json,
                                    vsk_cancel* cancel);
/** Times a path under speed and acceleration limits (the same as the envelope's):
 *  `options_json` NULL or {"limits": {"max_linear_speed", "max_angular_speed",
 *  "max_linear_acceleration", "max_angular_acceleration"}, "max_sample_distance",
 *  "max_sample_rotation", "gripper_dwell", "limit_fraction"} -> the sampled,
 *  timed trajectory (time_from_start set). */
VSK_API int vsk_trajectory_time_parametrise(char** out_trajectory_json, const char* path_json, const char* options_json);

/** The last check before a trajectory reaches the robot. Thread-safe. */
typedef struct vsk_safety_envelope vsk_safety_envelope;
/** `config_json` = {"workspace": {...} (required), "workspace_margin", "table_height",
 *  "table_clearance", "max_step_distance", "max_step_rotation", "limits": {"max_linear_speed",
 *  ...}}; `world` may be NULL (no collision rule), else it is kept alive. */
VSK_API int vsk_safety_envelope_create(vsk_safety_envelope** out, const char* config_json, vsk_collision_world* world);
VSK_API void vsk_safety_envelope_destroy(vsk_safety_envelope* envelope);
/** *out_violation_json = NULL when the trajectory passes, else {"waypoint", "rule", "detail"}. */
VSK_API int vsk_safety_envelope_check(char** out_violation_json, vsk_safety_envelope* envelope,
                                      const char* trajectory_json);

/* ---- rollouts (with their video) and reflection ----------------------------- */

/** A rollout with its recorded frames. Not thread-safe while frames are added. */
typedef struct vsk_rollout vsk_rollout;
/** As vsk_executor_run, keeping the frames (for a reflector). */
VSK_API int vsk_executor_run_rollout(vsk_rollout** out, vsk_executor* executor, const char* skill_json,
                                     const char* task_json, vsk_environment* environment, uint64_t seed,
                                     vsk_planner* code_generator, vsk_cancel* cancel);
/** A rollout from its JSON (docs/schema.md "rollout"), with no frames yet. */
VSK_API int vsk_rollout_from_json(vsk_rollout** out, const char* rollout_json);
VSK_API void vsk_rollout_destroy(vsk_rollout* rollout);
/** The rollout's JSON (docs/schema.md "rollout"; frames summarised). */
VSK_API int vsk_rollout_to_json(char** out_json, const vsk_rollout* rollout);
VSK_API int vsk_rollout_frame_count(size_t* out_count, const vsk_rollout* rollout);
/** Frame `index`; out_frame->rgb is borrowed: valid until the rollout is changed or destroyed. */
VSK_API int vsk_rollout_frame(vsk_frame* out_frame, const vsk_rollout* rollout, size_t index);
/** Appends a copy of a host's frame (width*height*3 bytes of rgb). */
VSK_API int vsk_rollout_add_frame(vsk_rollout* rollout, const vsk_frame* frame);

/* A failure diagnoser (vsk_reflector, declared above). Thread-safe. */
/** From privileged simulator state (the rollout's scene states); no model. */
VSK_API int vsk_reflector_create_state(vsk_reflector** out);
/** The paper's video reflector: the first failing chunk in the video, then its explanation (a VLM). */
VSK_API int vsk_reflector_create_video(vsk_reflector** out, vsk_language_model* vlm);
/** Reflexion's last-frame reflector (a VLM). */
VSK_API int vsk_reflector_create_last_frame(vsk_reflector** out, vsk_language_model* vlm);
/** REFLECT's scene-summary reflector (a text model over scene relations). */
VSK_API int vsk_reflector_create_scene_summary(vsk_reflector** out, vsk_language_model* llm);
VSK_API void vsk_reflector_destroy(vsk_reflector* reflector);
/* added in 0.2 ------------------------------------------------------------- */

/**
 * Gives frame `index` what an RGB-D camera with a segmenter adds to colour,
 * which vsk_reflector_create_perception reads: `depth_mm` (width*height
 * values, millimetres along the optical axis, 0 = no reading), `segments`
 * (width*height bytes: 0 = nothing, k = the k-th label) and
 * `labels_and_camera_json` {"labels": ["red block", ...] (at most 255),
 * "camera": {"position": [x,y,z], "rotation": [9 numbers, row-major; its
 * columns are the camera's x (right), y (up) and z axes, the camera looks
 * along -z], "fovy_degrees": f}}. VSK_EINVAL for a count that is not
 * width*height (nothing is changed), VSK_ERANGE for an index out of range,
 * VSK_EPARSE for bad JSON.
 */
VSK_API int vsk_rollout_set_frame_perception(vsk_rollout* rollout, size_t index, const uint16_t* depth_mm,
                                             size_t depth_count, const uint8_t* segments, size_t segment_count,
                                             const char* labels_and_camera_json);
/**
 * The offline, vision-grounded reflector (docs/reflect.md): reads only the
 * frames' depth, masks and camera and the gripper's pose and opening, never
 * privileged state. `options_json` may be NULL or {"mode": "hierarchical" |
 * "step_summaries" | "last_frame", "frames", "evidence_frames", "memory_size",
 * "on_tolerance", "footprint_margin", "near_distance", "hold_distance",
 * "min_held_opening", "press_depth", "noise": {"mask_erosion_px",
 * "depth_noise_mm", "depth_noise_per_m", "missed_detection", "min_pixels",
 * "box_percentile"}}; an unknown key is VSK_EPARSE naming its path.
 */
VSK_API int vsk_reflector_create_perception(vsk_reflector** out, const char* options_json);

/** Diagnoses a failed rollout -> {"diagnosis": diagnosis (docs/schema.md), "usage": {phase: {"calls", ...}}}.
 *  VSK_EINVAL for a successful rollout. */
VSK_API int vsk_reflector_diagnose(char** out_reflection_json, vsk_reflector* reflector, const char* task_json,
                                   const char* skill_json, const vsk_rollout* rollout, vsk_cancel* cancel);

/* ---- a host's own planner, reflector and skill store (added in 0.2) ------- */

/*
 * Each vtable follows vsk_language_model_vtable's rules: struct_size first
 * (its VSK_*_VTABLE_INIT macro), user_data passed back, a string the host
 * returns is the host's and must stay valid until the next call of the same
 * callback on the same thread, a non-zero return is a failure whose text
 * `last_error` gives, `destroy` is called once when the last user is gone.
 * Every callback may be called from several threads at once (the loop's
 * workers): it must be thread-safe. What a host returns is checked like any
 * untrusted input: malformed JSON fails the call with VSK_EPARSE-class
 * errors naming the callback, never a crash.
 */

/**
 * A host's planner. `context_json` of plan and replan: {"object_names":
 * [...], "examples": [{"skill": skill, "score": s, "rule":
 * "task_similarity"|"line_similarity"}...] (formula R's retrieved skills;
 * empty for strategies without retrieval), "seed": n, "attempt": n (0 for a
 * first plan, k for the k-th repair)}. `diagnosis_json`: docs/schema.md
 * "diagnosis", already filtered to what the strategy is given (docs/loop.md).
 * `generate_code` writes the program of one LMP call: `kind` is "composer",
 * "parse_query_obj", "get_affordance_map", "get_avoidance_map",
 * "get_rotation_map", "get_velocity_map" or "get_gripper_map", `query` the
 * plan line or sub-query, context {"object_names",
 * "parent_query", "seed"}; NULL: the offline planner writes the programs.
 */
typedef struct vsk_planner_vtable {
  uint32_t struct_size;
  void* user_data;
  const char* name; /**< required, copied; named in reports and provenance */
  int (*plan)(void* user_data, const char* task_json, const char* context_json, const char** out_plan_json); /* required */
  int (*replan)(void* user_data, const char* task_json, const char* failed_plan_json, const char* diagnosis_json,
                const char* context_json, const char** out_plan_json); /* required */
  int (*generate_code)(void* user_data, const char* kind, const char* query, const char* context_json,
                       const char** out_code); /* optional */
  const char* (*last_error)(void* user_data); /* optional */
  void (*destroy)(void* user_data);           /* optional */
} vsk_planner_vtable;
#define VSK_PLANNER_VTABLE_INIT {sizeof(vsk_planner_vtable), NULL, NULL, NULL, NULL, NULL, NULL, NULL}
/** The defaults of VSK_PLANNER_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_planner_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_planner_vtable_init(vsk_planner_vtable* out, size_t struct_size);
VSK_API int vsk_planner_create(vsk_planner** out, const vsk_planner_vtable* vtable);

/**
 * A host's reflector. `diagnose` gets the failed rollout as a handle (its
 * JSON through vsk_rollout_to_json, its frames through vsk_rollout_frame, valid
 * during the call) and returns a diagnosis (docs/schema.md "diagnosis").
 * `needs`: the VSK_SENSORS_FRAMES / _PERCEPTION / _STATE bits it reads,
 * checked against the world's declared sensors before training.
 */
typedef struct vsk_reflector_vtable {
  uint32_t struct_size;
  void* user_data;
  const char* name; /**< required, copied */
  uint32_t needs;
  int (*diagnose)(void* user_data, const char* task_json, const char* skill_json, const vsk_rollout* rollout,
                  const char** out_diagnosis_json); /* required */
  const char* (*last_error)(void* user_data);      /* optional */
  void (*destroy)(void* user_data);                /* optional */
} vsk_reflector_vtable;
#define VSK_REFLECTOR_VTABLE_INIT {sizeof(vsk_reflector_vtable), NULL, NULL, 0u, NULL, NULL, NULL}
/** The defaults of VSK_REFLECTOR_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_reflector_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_reflector_vtable_init(vsk_reflector_vtable* out, size_t struct_size);
VSK_API int vsk_reflector_create(vsk_reflector** out, const vsk_reflector_vtable* vtable);

/**
 * A host's skill store, held to the store contract (docs/memory.md
 * "Semantics"): put(skill, k) stores the skill as its task's at training
 * iteration k (non-decreasing per task; content equal to the latest
 * version makes no new version) and sets *out_version; get returns the
 * task's skill as of iteration `as_of` (< 0: the latest), *out NULL when
 * there is none; history [{"version", "iterations": [k...],
 * "content_hash"? (computed from the version's skill when absent),
 * "trials", "successes"}...] oldest first; tasks ["task/a", ...] sorted;
 * record_trial counts once per (version, non-empty key). vsk_skill_store_*
 * functions, export and retrieval work on it like on a built-in store.
 */
typedef struct vsk_skill_store_vtable {
  uint32_t struct_size;
  void* user_data;
  const char* name; /**< required, copied; the store's location in messages */
  int (*put)(void* user_data, const char* skill_json, int32_t iteration, int32_t* out_version);   /* required */
  int (*get)(void* user_data, const char* task_id, int32_t as_of, const char** out_skill_json);  /* required */
  int (*history)(void* user_data, const char* task_id, const char** out_history_json);          /* required */
  int (*record_trial)(void* user_data, const char* task_id, int32_t version, int success,
                      const char* trial_key);                                                     /* required */
  int (*tasks)(void* user_data, const char** out_tasks_json);                                    /* required */
  const char* (*last_error)(void* user_data);                                                    /* optional */
  void (*destroy)(void* user_data);                                                              /* optional */
} vsk_skill_store_vtable;
#define VSK_SKILL_STORE_VTABLE_INIT {sizeof(vsk_skill_store_vtable), NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL}
/** The defaults of VSK_SKILL_STORE_VTABLE_INIT (as its macro) into a struct of `struct_size` bytes
 *  (sizeof(vsk_skill_store_vtable) of the host's header; 0.2). VSK_EVERSION for a size
 *  this library does not read, VSK_EINVAL for NULL. */
VSK_API int vsk_skill_store_vtable_init(vsk_skill_store_vtable* out, size_t struct_size);
VSK_API int vsk_skill_store_create(vsk_skill_store** out, const vsk_skill_store_vtable* vtable);
/** The content hash of a skill (its plan and code; what "equal to the latest
 *  version" compares), as a hex string: for a host store's put. */
VSK_API int vsk_skill_content_hash(char** out_hash, const char* skill_json);

/* ---- robot models: an arm's kinematics (added in 0.2) ------------------------- */

/** An arm as a serial chain (docs/motion.md "Robot models"): joints with
 *  limits, capsule links, a tool centre point (TCP). Poses are in the chain's
 *  base frame; positions in metres, orientations as unit quaternions (w, x,
 *  y, z). Immutable: one handle may be used from several threads. */
typedef struct vsk_robot_model vsk_robot_model;
/** The built-in Franka Emika Panda with its hand. */
VSK_API int vsk_robot_model_create_panda(vsk_robot_model** out);
/** The chain from `base_link` to `tip_link` of a URDF file; the TCP sits at
 *  `tool_position` / `tool_orientation_wxyz` in the tip link's frame (NULL:
 *  the tip frame itself). VSK_EPARSE (does not parse), VSK_ENOTFOUND (no
 *  such file, link or chain), VSK_EINVAL (a revolute or prismatic joint
 *  without limits), each naming the file and the element. */
VSK_API int vsk_robot_model_create_urdf(vsk_robot_model** out, const char* path, const char* base_link,
                                        const char* tip_link, const double tool_position[3],
                                        const double tool_orientation_wxyz[4]);
VSK_API void vsk_robot_model_destroy(vsk_robot_model* model);
/** {"name", "dof", "joints": [{"name", "type": "revolute"|"prismatic"|"continuous",
 *  "lower", "upper", "max_velocity", "link"}...], "home": [...], "notes": [...]}
 *  (continuous joints' limits are null). */
VSK_API int vsk_robot_model_describe(char** out_json, const vsk_robot_model* model);
/** The TCP pose at configuration `q` (`q_count` = dof values within the limits). */
VSK_API int vsk_robot_model_forward(const vsk_robot_model* model, const double* q, size_t q_count,
                                    double out_position[3], double out_orientation_wxyz[4]);
/** The TCP's geometric Jacobian at `q`, row-major 6 x dof (linear rows first)
 *  into `out_jacobian`, whose size `out_count` must be 6 * dof. */
VSK_API int vsk_robot_model_jacobian(const vsk_robot_model* model, const double* q, size_t q_count,
                                     double* out_jacobian, size_t out_count);
/** Inverse kinematics: a configuration within the limits putting the TCP at
 *  the target, starting from `seed` (dof values; NULL: the home pose), into
 *  `out_q` (`out_count` = dof). `options_json`: NULL or {"position_tolerance"
 *  (m, 1e-3), "orientation_tolerance" (rad, 1e-2), "orientation" (true),
 *  "restarts" (20), "max_iterations" (100), "seed" (0)}. VSK_EWORKSPACE
 *  ("unreachable: ...") when no attempt converges; VSK_EINVAL for a
 *  non-finite target or seed or a wrong count. */
VSK_API int vsk_robot_model_inverse(const vsk_robot_model* model, const double position[3],
                                    const double orientation_wxyz[4], const double* seed, size_t seed_count,
                                    const char* options_json, double* out_q, size_t out_count);
/** Arm-aware motion (docs/motion.md "ArmPlanner"): a joint path with every
 *  link, the gripper and self-collision checked against `world`.
 *  `request_json`: {"start": [dof values] (default: home), exactly one of
 *  "goal": [dof values] | "goal_pose": {"position", "orientation"} (a tool
 *  pose in the waypoint convention), "cartesian": true (the straight tool
 *  line to goal_pose through IK), "mount": {"position", "orientation"} (the
 *  base in the world), "timeout_seconds", "seed", "gripper_opening"}.
 *  Returns {"joints": [[...]...], "tool": [pose...]}. VSK_ENOPATH when no
 *  motion is found (naming what blocks), VSK_EINVAL naming what the start or
 *  goal touches, VSK_EPARSE for a bad request. */
VSK_API int vsk_arm_plan(char** out_path_json, const vsk_robot_model* model, const vsk_collision_world* world,
                         const char* request_json);

/* ---- the MuJoCo world and task suite (builds with MuJoCo) -------------------- */

/** 1 when this library was built with the MuJoCo world, else 0. */
VSK_API int vsk_have_mujoco(void);
/** The MuJoCo tabletop world. `options_json`: NULL or {"image_width", "image_height",
 *  "frame_rate_hz", "rendering", "ground_truth_perception", ...} (docs/sim.md).
 *  VSK_EUNSUPPORTED without MuJoCo. One thread at a time. */
VSK_API int vsk_environment_create_mujoco(vsk_environment** out, const char* options_json);
/** A vsk_environment_factory for vsk_train / vsk_evaluate: `user_data` is
 *  NULL or an options JSON string (as vsk_environment_create_mujoco) that
 *  outlives the run. */
VSK_API int vsk_mujoco_environment_factory(void* user_data, vsk_environment** out);
/** The task suite: [task...] (docs/schema.md "task") from `directory` (NULL: the built-in 18 tasks). */
VSK_API int vsk_mujoco_task_suite(char** out_tasks_json, const char* directory);

/* ---- deprecated names (0.1), kept as aliases of the 0.2 names ---------------- */

#ifndef VSK_NO_DEPRECATED
VSK_API VSK_DEPRECATED("vsk_skill_store_create_sql") int vsk_skill_store_open(vsk_skill_store** out,
                                                                            const vsk_skill_store_options* options);
VSK_API VSK_DEPRECATED("vsk_skill_store_destroy") void vsk_skill_store_close(vsk_skill_store* store);
VSK_API VSK_DEPRECATED("vsk_rollout_to_json") int vsk_rollout_json(char** out_json, const vsk_rollout* rollout);
VSK_API VSK_DEPRECATED("vsk_optimiser_run") int vsk_optimise(vsk_optimise_result* out_result, double* out_path,
                                                             size_t path_capacity, vsk_optimiser* optimiser,
                                                             const vsk_optimise_request* request, vsk_cancel* cancel);
VSK_API VSK_DEPRECATED("vsk_trajectory_time_parametrise") int vsk_time_parametrise(char** out_trajectory_json,
                                                                                 const char* path_json,
                                                                                 const char* options_json);
VSK_API VSK_DEPRECATED("vsk_mujoco_task_suite") int vsk_task_suite(char** out_tasks_json, const char* directory);
#endif

#ifdef __cplusplus
}
#endif

#endif /* VIRESKILL_VIRESKILL_H */
