// What the ABI keeps across versions: the vsk_*_init functions (a struct's
// defaults for the size a host's header gave it) and the 0.1 names, as
// aliases of the 0.2 ones.
#include <cstddef>
#include <cstring>

#include "capi/src/internal.hpp"

using namespace vireskill;
using namespace vireskill::capi;

namespace {

/// `defaults` (the struct's VSK_*_INIT) into the host's `size` bytes: the
/// sizes this library reads are `oldest` (a struct read with read_grown:
/// its first release's size) up to its own.
template <class T>
int init_struct(T* out, std::size_t size, const T& defaults, const char* name, std::size_t oldest = sizeof(T)) {
  VSK_REQUIRE(out);
  if (size < oldest || size > sizeof(T))
    return set_error(ErrorCode::version_mismatch, std::string(name) + ": struct_size " + std::to_string(size) +
                                                      " is not one this library reads (" + std::to_string(oldest) +
                                                      " to " + std::to_string(sizeof(T)) + ")");
  std::memcpy(static_cast<void*>(out), &defaults, size);
  out->struct_size = static_cast<uint32_t>(size);
  clear_error();
  return VSK_OK;
}

}  // namespace

extern "C" {

int vsk_frame_init(vsk_frame* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_frame VSK_FRAME_INIT, "vsk_frame");
}
int vsk_environment_vtable_init(vsk_environment_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_environment_vtable VSK_ENVIRONMENT_VTABLE_INIT, "vsk_environment_vtable");
}
int vsk_language_model_vtable_init(vsk_language_model_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_language_model_vtable VSK_LANGUAGE_MODEL_VTABLE_INIT,
                     "vsk_language_model_vtable");
}
int vsk_skill_store_options_init(vsk_skill_store_options* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_skill_store_options VSK_SKILL_STORE_OPTIONS_INIT, "vsk_skill_store_options");
}
int vsk_run_options_init(vsk_run_options* out, size_t struct_size) {
  // vsk_train and vsk_evaluate read hosts' older, shorter vsk_run_options (read_grown).
  return init_struct(out, struct_size, vsk_run_options VSK_RUN_OPTIONS_INIT, "vsk_run_options",
                     offsetof(vsk_run_options, model));
}
int vsk_embedder_vtable_init(vsk_embedder_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_embedder_vtable VSK_EMBEDDER_VTABLE_INIT, "vsk_embedder_vtable");
}
int vsk_optimise_request_init(vsk_optimise_request* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_optimise_request VSK_OPTIMISE_REQUEST_INIT, "vsk_optimise_request");
}
int vsk_optimise_result_init(vsk_optimise_result* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_optimise_result VSK_OPTIMISE_RESULT_INIT, "vsk_optimise_result");
}
int vsk_planner_vtable_init(vsk_planner_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_planner_vtable VSK_PLANNER_VTABLE_INIT, "vsk_planner_vtable");
}
int vsk_reflector_vtable_init(vsk_reflector_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_reflector_vtable VSK_REFLECTOR_VTABLE_INIT, "vsk_reflector_vtable");
}
int vsk_skill_store_vtable_init(vsk_skill_store_vtable* out, size_t struct_size) {
  return init_struct(out, struct_size, vsk_skill_store_vtable VSK_SKILL_STORE_VTABLE_INIT, "vsk_skill_store_vtable");
}

// ---- the 0.1 names ------------------------------------------------------------

int vsk_skill_store_open(vsk_skill_store** out, const vsk_skill_store_options* options) {
  return vsk_skill_store_create_sql(out, options);
}
void vsk_skill_store_close(vsk_skill_store* store) { vsk_skill_store_destroy(store); }
int vsk_rollout_json(char** out_json, const vsk_rollout* rollout) { return vsk_rollout_to_json(out_json, rollout); }
int vsk_optimise(vsk_optimise_result* out_result, double* out_path, size_t path_capacity, vsk_optimiser* optimiser,
                 const vsk_optimise_request* request, vsk_cancel* cancel) {
  return vsk_optimiser_run(out_result, out_path, path_capacity, optimiser, request, cancel);
}
int vsk_time_parametrise(char** out_trajectory_json, const char* path_json, const char* options_json) {
  return vsk_trajectory_time_parametrise(out_trajectory_json, path_json, options_json);
}
int vsk_task_suite(char** out_tasks_json, const char* directory) {
  return vsk_mujoco_task_suite(out_tasks_json, directory);
}

}  // extern "C"
