#pragma once
// Run journals: what a training or evaluation run has finished, one JSON line
// per unit of work, appended and flushed as each unit ends. A rerun reads
// its journal and continues after the last finished unit, so a run killed at
// any moment and resumed gives exactly the records of an uninterrupted run
// (docs/loop.md, "Resumable").
//
// * Training (schema "vireskill.journal/1"): one line per finished
//   iteration, with the record, the skill to continue from and whether that
//   skill is still the one the round started from memory with.
// * Evaluation (schema "vireskill.eval-journal/1"): one line per evaluated
//   (task, snapshot), with the seed, trial count and reuse setting it was
//   made with; a rerun takes a line only when all three and the snapshot's
//   skill hash still match.
//
// A run killed mid-write leaves a partial last line: it is dropped (that unit
// reruns). Any other malformed line is a parse_error naming `source:line`.
// Journal text is untrusted input (tests/fuzz/fuzz_journal.cpp).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop {

inline constexpr const char* kTrainingJournalSchema = "vireskill.journal/1";
inline constexpr const char* kEvaluationJournalSchema = "vireskill.eval-journal/1";

/// One finished training iteration.
struct TrainingJournalEntry {
  std::string strategy;
  IterationRecord record;
  std::optional<Skill> next_skill;     ///< the skill the task continues with
  /// Whether next_skill is still the skill the round started from memory
  /// with (absent in journals of older builds: then the record's own flag).
  bool next_from_memory = false;
};

/// Parses a training journal's text. Lines of one task must have consecutive
/// iterations (corrupt_data otherwise).
[[nodiscard]] VIRESKILL_EXPORT Result<std::vector<TrainingJournalEntry>> parse_training_journal(
    std::string_view text, const std::string& source = "journal");

/// One evaluated (task, snapshot).
struct EvaluationJournalEntry {
  std::uint64_t seed = 0;
  int trials = 0;
  bool reuse_identical_versions = true;
  SnapshotScore score;
};

[[nodiscard]] VIRESKILL_EXPORT Result<std::vector<EvaluationJournalEntry>> parse_evaluation_journal(
    std::string_view text, const std::string& source = "journal");

}  // namespace vireskill::loop
