// Fuzz target for run journals (vireskill/loop/journal.hpp): a journal is
// read back after a crash, so any bytes — torn lines, edited files, another
// program's output — must parse to entries or a typed error, never a crash.
// The first byte picks the training or the evaluation journal reader.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vireskill/loop/journal.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 0) {
    auto r = loop::parse_training_journal(text, "fuzz");
    if (r) {
      for (const auto& e : *r)
        if (e.record.task.empty() || e.record.iteration < 1) __builtin_trap();
    } else if (r.error().message.empty()) {
      __builtin_trap();
    }
  } else {
    auto r = loop::parse_evaluation_journal(text, "fuzz");
    if (r) {
      for (const auto& e : *r)
        if (e.score.successes > e.score.trials || e.score.successes < 0) __builtin_trap();
    } else if (r.error().message.empty()) {
      __builtin_trap();
    }
  }
  return 0;
}
