// Fuzz target for task files (docs/sim.md): any text is a validated task or a
// parse_error with a message. A task that parses has finite, bounded numbers
// everywhere (the validation the MuJoCo scene builder relies on).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vireskill/sim/task_suite.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto t = sim::parse_task(text, "fuzz.json");
  if (!t) {
    if (t.error().code != ErrorCode::parse_error || t.error().message.empty()) __builtin_trap();
    return 0;
  }
  if (t->task.id.empty()) __builtin_trap();
  return 0;
}
