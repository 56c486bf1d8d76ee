#pragma once
// Reflector: a failed rollout -> where and why it failed.

#include <map>
#include <string>

#include "vireskill/core/control.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// What a reflector needs of an environment (Sensors) to diagnose more than
/// the failures that ended on an error.
struct ReflectorNeeds {
  bool frames = false;
  bool perception = false;  ///< frames with depth, instance masks and the camera
  bool state = false;       ///< privileged simulator state
};

/// What `sensors` lacks of `needs`, in words ("frames with depth, instance
/// masks and the camera"); "" when nothing is missing.
VIRESKILL_EXPORT std::string missing_sensors(const ReflectorNeeds& needs, const Sensors& sensors);

struct Reflection {
  Diagnosis diagnosis;
  std::map<std::string, ModelUsage> usage;
};

/// Threading: implementations must be safe to call from several threads at
/// once (the loop shares one reflector between its workers).
class VIRESKILL_EXPORT Reflector : public Interface {
 public:
  /// invalid_argument when the rollout succeeded (there is nothing to diagnose).
  /// Every model call honours `control` (stop token, deadline) and is
  /// counted in its usage meter; a stop ends the diagnosis with cancelled /
  /// deadline_exceeded.
  Result<Reflection> diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                              const CallControl& control = {});
  [[nodiscard]] virtual std::string name() const = 0;
  /// What it needs of the environment (default: nothing declared).
  [[nodiscard]] virtual ReflectorNeeds needs() const { return {}; }

 protected:
  virtual Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) = 0;
};

}  // namespace vireskill
