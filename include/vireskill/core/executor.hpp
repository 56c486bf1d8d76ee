#pragma once
// Executor: runs a skill in an Environment (the paper's verify(c, T)).
//
// Threading: implementations must allow concurrent run() calls on one
// executor, each with its own Environment (the loop shares one executor
// between its workers). `control` is honoured between plan steps and inside
// every model call and motion plan: a stop ends the run with cancelled /
// deadline_exceeded.

#include <cstdint>

#include "vireskill/core/control.hpp"
#include "vireskill/core/environment.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

class Planner;

struct ExecOptions {
  std::uint64_t seed = 0;     ///< passed to Environment::reset
  bool reset = true;          ///< reset the environment before running
  /// Generates LMP programs missing from the skill's code cache. nullptr =
  /// replay only: a missing program is a cache_miss failure, never a model call.
  Planner* code_generator = nullptr;
  CallControl control;
  /// false: the rollout's frames are not needed (evaluation), so the
  /// environment is told it may skip recording them (Environment::set_frame_recording).
  bool record_frames = true;
};

/// A failed rollout is a Rollout with success = false, not an Error: an Error
/// means the rollout could not be carried out at all (the environment failed
/// to reset, the call was cancelled).
class VIRESKILL_EXPORT Executor : public Interface {
 public:
  Result<Rollout> run(const Skill& skill, const Task& task, Environment& env, const ExecOptions& options);
  [[nodiscard]] virtual std::string name() const = 0;

 protected:
  virtual Result<Rollout> do_run(const Skill& skill, const Task& task, Environment& env,
                                 const ExecOptions& options) = 0;
};

}  // namespace vireskill
