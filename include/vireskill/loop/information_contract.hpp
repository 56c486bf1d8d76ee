#pragma once
// What each strategy is given about a failure: the information contract.
//
// The six columns of the paper's Table I differ in what each method knows
// when a rollout fails. The contract says it once, in code: what the
// strategy's reflection may look at, and which fields of the Diagnosis its
// repair receives. The Trainer passes every diagnosis through
// filter_diagnosis() before the planner sees it, so a field a method does
// not have cannot reach its repair by accident (docs/loop.md, "What each
// strategy is given").
//
//   field                          voxposer retry reflexion reflect vireskill(-no-transfer)
//   reflection looks at            -        -     last frame step ends 30-frame video
//   that it failed, error text     -        yes   yes       yes     yes
//   step and chunk                 -        -     -         yes     yes
//   kind (execution vs logic)      -        -     -         -       yes
//   cause                          -        -     yes       yes     yes
//   explanation (text)             -        -     yes       yes     yes
//   expected / observed / measured -        -     -         -       yes
//   object properties              -        -     -         -       yes
//   earlier reflections (memory)   -        -     yes       -       -
//   evidence frames                -        -     yes       yes     yes

#include <string>
#include <string_view>

#include "vireskill/core/rollout.hpp"
#include "vireskill/export.hpp"

namespace vireskill::loop {

/// What a strategy's reflection looks at when a rollout fails.
enum class FailureView {
  nothing,         ///< no reflection (VoxPoser)
  outcome,         ///< that it failed, and the executor's error text (Retry)
  last_frame,      ///< the final frame (Reflexion)
  step_summaries,  ///< the scene at each step's end, from perception (REFLECT)
  video,           ///< the execution video, chunk by chunk (ViReSkill)
};

VIRESKILL_EXPORT std::string_view to_string(FailureView view) noexcept;

/// Which Diagnosis fields a strategy's repair receives. The default passes
/// everything (a host's own strategy keeps what its reflector says).
struct InformationContract {
  FailureView sees = FailureView::video;
  bool error_text = true;   ///< Diagnosis::error_code and error_message
  bool step = true;         ///< step_index and chunk_index
  bool kind = true;         ///< execution_failure vs logic_error (code errors are known from the error text)
  bool cause = true;
  bool explanation = true;
  bool structured = true;   ///< expected, observed, measured
  bool objects = true;      ///< object properties
  bool memory = true;       ///< earlier_reflections
  bool evidence = true;     ///< evidence_frames

  /// Everything passes (a host's strategy).
  static InformationContract everything() { return {}; }
  friend bool operator==(const InformationContract&, const InformationContract&) = default;
};

/// The contract of one of known_strategy_names(); invalid_argument otherwise.
VIRESKILL_EXPORT Result<InformationContract> information_contract(std::string_view strategy);

/// The diagnosis as the contract lets a repair receive it: fields the
/// strategy does not have are reset to their defaults (step -1, cause
/// unknown, kind execution_failure unless the error text says code_error,
/// empty texts, no objects or measurements).
[[nodiscard]] VIRESKILL_EXPORT Diagnosis filter_diagnosis(const Diagnosis& diagnosis, const InformationContract& contract);

}  // namespace vireskill::loop
