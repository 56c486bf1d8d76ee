#pragma once
// LastFrameReflector: the Reflexion baseline. The VLM gets the task, the
// failed plan and the rollout's last frame (no video, no chunking) and
// reasons about the failure (phase "reflect"), answering with a JSON schema
//   {"reflection": str, "kind": "execution_failure" | "logic_error",
//    "failing_step": plan step (optional, -1 = unknown), "cause": FailureCause name (optional)}.
//
// The reflector keeps a bounded memory per task (Task::id) of its last
// `memory_size` reflections (default 3). Earlier reflections are included
// in the prompt; the Diagnosis's explanation is this reflection and its
// earlier_reflections the ones before it (newest first), so the planner's
// next repair prompt sees every remembered reflection. The VLM's
// failing_step and kind are its own guesses from the last frame; the
// reflexion strategy's information contract does not pass them on.
//
// A rollout that ended on an error gives a Diagnosis of that kind without a
// model call (as StateReflector); it is remembered like any reflection. A
// rollout without frames is reflected on from the plan alone. Bad replies
// are asked again once, then bad_response. Thread-safe (the memory is locked).

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/reflect/reflection_memory.hpp"

namespace vireskill::reflect {

struct LastFrameReflectorOptions {
  int memory_size = 3;      ///< reflections remembered per task (>= 1)
  int image_width = 256;    ///< the last frame is shrunk to fit (aspect kept)
  int image_height = 256;
  std::string vlm_model;    ///< ChatRequest::model ("" = the model's configured one)
  int max_tokens = 512;
};

class VIRESKILL_EXPORT LastFrameReflector final : public Reflector {
 public:
  /// invalid_argument for a null `vlm` or a non-positive option.
  [[nodiscard]] static Result<std::unique_ptr<LastFrameReflector>> create(std::shared_ptr<LanguageModel> vlm,
                                                                         LastFrameReflectorOptions options = {});
  [[nodiscard]] std::string name() const override { return "last_frame"; }
  /// Reflects from the plan alone without frames: needs nothing.
  [[nodiscard]] ReflectorNeeds needs() const override { return {}; }

  /// The remembered reflections of a task, oldest first.
  [[nodiscard]] std::vector<std::string> memory(const TaskId& task) const;
  void clear_memory();

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  LastFrameReflector(std::shared_ptr<LanguageModel> vlm, LastFrameReflectorOptions options);
  std::shared_ptr<LanguageModel> vlm_;
  LastFrameReflectorOptions options_;
  ReflectionMemory memory_;
};

}  // namespace vireskill::reflect
