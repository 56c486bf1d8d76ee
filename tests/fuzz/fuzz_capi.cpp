// Fuzz target for the C ABI's JSON entry points: a skill put into a store,
// an executor config, a task and an object-name list given to the planner.
// Any bytes end in VSK_OK or a negative code with a message — never a crash
// or an exception through the ABI. The first byte picks the entry point.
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
    if (vsk_skill_store_open(&s, &o) != VSK_OK) __builtin_trap();
    return s;
  }();
  static vsk_planner* planner = [] {
    vsk_planner* p = nullptr;
    if (vsk_planner_create_offline(&p) != VSK_OK) __builtin_trap();
    return p;
  }();
  switch (data[0] % 3) {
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
