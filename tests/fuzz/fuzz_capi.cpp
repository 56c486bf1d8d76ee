// Fuzz target for the C ABI's JSON entry points: a skill put into a store,
// an executor config, a task and an object-name list given to the planner,
// a retrieval query, optimiser / collision-world / motion-planner / envelope
// configs, a trajectory checked by the envelope, a rollout, an evaluation config and perception-reflector
// options. Any bytes end in VSK_OK or a negative code with
// a message — never a crash or an exception through the ABI. The first byte
// picks the entry point. (vsk_train is left out: a valid config would run a
// study in the working directory.)
#include <cstddef>
#include <cstdint>
#include <string>

#include "vireskill/vireskill.h"

namespace {
void expect_message(int rc) {
  if (rc != VSK_OK && (rc > 0 || vsk_last_error_message()[0] == '\0')) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);  // NUL-terminated copy
  static vsk_skill_store* store = [] {
    vsk_skill_store* s = nullptr;
    vsk_skill_store_options o = VSK_SKILL_STORE_OPTIONS_INIT;
    o.path = ":memory:";
    if (vsk_skill_store_create_sql(&s, &o) != VSK_OK) __builtin_trap();
    return s;
  }();
  static vsk_planner* planner = [] {
    vsk_planner* p = nullptr;
    if (vsk_planner_create_offline(&p) != VSK_OK) __builtin_trap();
    return p;
  }();
  static vsk_retriever* retriever = [] {
    vsk_embedder* e = nullptr;
    vsk_retriever* r = nullptr;
    if (vsk_embedder_create_lexical(&e, 0) != VSK_OK || vsk_retriever_create(&r, store, e) != VSK_OK) __builtin_trap();
    vsk_embedder_destroy(e);
    return r;
  }();
  static vsk_collision_world* world = [] {
    vsk_collision_world* w = nullptr;
    if (vsk_collision_world_create(&w, "{\"workspace\": {\"min\": [-1, -1, 0], \"max\": [1, 1, 1]}}") != VSK_OK)
      __builtin_trap();
    return w;
  }();
  static vsk_safety_envelope* envelope = [] {
    vsk_safety_envelope* e = nullptr;
    if (vsk_safety_envelope_create(&e, "{\"workspace\": {\"min\": [-1, -1, 0], \"max\": [1, 1, 1]}}", world) != VSK_OK)
      __builtin_trap();
    return e;
  }();
  switch (data[0] % 12) {
    case 3: {
      char* hits = nullptr;
      expect_message(vsk_retriever_retrieve(&hits, retriever, text.c_str()));
      vsk_free(hits);
      break;
    }
    case 4: {
      vsk_optimiser* o = nullptr;
      expect_message(vsk_optimiser_create(&o, text.c_str()));
      vsk_optimiser_destroy(o);
      break;
    }
    case 5: {
      vsk_collision_world* w = nullptr;
      expect_message(vsk_collision_world_create(&w, text.c_str()));
      vsk_collision_world_destroy(w);
      break;
    }
    case 6: {
      vsk_motion_planner* p = nullptr;
      expect_message(vsk_motion_planner_create(&p, world, text.c_str()));
      vsk_motion_planner_destroy(p);
      break;
    }
    case 7: {
      vsk_safety_envelope* e = nullptr;
      expect_message(vsk_safety_envelope_create(&e, text.c_str(), nullptr));
      vsk_safety_envelope_destroy(e);
      break;
    }
    case 8: {
      char* violation = nullptr;
      expect_message(vsk_safety_envelope_check(&violation, envelope, text.c_str()));
      vsk_free(violation);
      break;
    }
    case 9: {
      vsk_rollout* r = nullptr;
      expect_message(vsk_rollout_from_json(&r, text.c_str()));
      char* back = nullptr;
      if (r) expect_message(vsk_rollout_to_json(&back, r));
      vsk_free(back);
      vsk_rollout_destroy(r);
      break;
    }
    case 10: {
      // The store must already exist (create_if_missing is off), so no input
      // gets past opening it into a run; the factory fails if one ever does.
      char* result = nullptr;
      vsk_run_options o = VSK_RUN_OPTIONS_INIT;
      o.make_environment = [](void*, vsk_environment**) { return 1; };
      expect_message(vsk_evaluate(&result, text.c_str(), &o));
      vsk_free(result);
      break;
    }
    case 11: {
      vsk_reflector* r = nullptr;
      expect_message(vsk_reflector_create_perception(&r, text.c_str()));
      vsk_reflector_destroy(r);
      break;
    }
    case 0: {
      int32_t version = 0;
      expect_message(vsk_skill_store_put(&version, store, text.c_str(), 1 + data[0] / 3));
      break;
    }
    case 1: {
      vsk_executor* e = nullptr;
      expect_message(vsk_executor_create(&e, text.c_str()));
      vsk_executor_destroy(e);
      break;
    }
    default: {
      char* plan = nullptr;
      const auto split = text.find('\n');
      const std::string task = text.substr(0, split);
      const std::string names = split == std::string::npos ? "[]" : text.substr(split + 1);
      expect_message(vsk_planner_plan(&plan, planner, task.c_str(), names.c_str(), 7));
      vsk_free(plan);
      break;
    }
  }
  return 0;
}
