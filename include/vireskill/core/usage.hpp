#pragma once
// Model usage: what model calls cost, by phase, and a meter that counts every
// call made under one CallControl.

#include <map>
#include <memory>
#include <string>

#include "vireskill/export.hpp"

namespace vireskill {

/// Model usage of one phase ("plan", "replan", "composer", "affordance",
/// "repair_code", "summarise", "reflect", ...).
struct ModelUsage {
  int calls = 0;                ///< logical calls (one per LanguageModel::complete), failed ones included (not those the budget refused: they never reached the model)
  long long prompt_tokens = 0;
  long long completion_tokens = 0;
  double seconds = 0.0;
  int failed = 0;               ///< of `calls`, those that returned an error

  ModelUsage& operator+=(const ModelUsage& o) {
    calls += o.calls;
    prompt_tokens += o.prompt_tokens;
    completion_tokens += o.completion_tokens;
    seconds += o.seconds;
    failed += o.failed;
    return *this;
  }
  friend bool operator==(const ModelUsage&, const ModelUsage&) = default;
};

/// Counts model calls by phase. Attach one to CallControl::usage and every
/// LanguageModel::complete() made under that control (by a planner, the
/// executor's code generation, a reflector) is added to it, failed calls
/// included — the count a call log of the same calls shows. A model that
/// wraps another (RecordingModel) is counted once. Thread-safe.
class VIRESKILL_EXPORT UsageMeter {
 public:
  UsageMeter();
  ~UsageMeter();
  void add(const std::string& phase, const ModelUsage& usage);
  [[nodiscard]] std::map<std::string, ModelUsage> totals() const;
  [[nodiscard]] int calls() const;

 private:
  struct State;  // the totals, under a lock
  std::unique_ptr<State> state_;
};

}  // namespace vireskill
