#pragma once
// Reflector: a failed rollout -> where and why it failed.

#include <map>
#include <string>

#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

struct Reflection {
  Diagnosis diagnosis;
  std::map<std::string, ModelUsage> usage;
};

class VIRESKILL_EXPORT Reflector : public Interface {
 public:
  /// invalid_argument when the rollout succeeded (there is nothing to diagnose).
  Result<Reflection> diagnose(const Task& task, const Skill& skill, const Rollout& rollout);
  [[nodiscard]] virtual std::string name() const = 0;

 protected:
  virtual Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout) = 0;
};

}  // namespace vireskill
