#pragma once
// The evidence frames of a training journal's diagnoses, kept beside it as
// PNG files (<journal>.evidence/), so that a resumed run's report shows the
// same failure gallery as an uninterrupted one. Bounded by a byte budget: a
// frame that would pass it is not kept, neither on disk nor in the record,
// so both runs keep the same frames. Thread-safe.
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <string>

#include "vireskill/core/error.hpp"
#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop::detail {

class EvidenceFiles {
 public:
  /// The directory beside `journal` (made on the first save), with what is
  /// already in it counted against `budget_bytes`.
  EvidenceFiles(const std::filesystem::path& journal, std::size_t budget_bytes);

  /// Writes `record.evidence` (each frame through a temporary file) and
  /// keeps in the record only the frames written. io_error when a file
  /// cannot be written.
  Result<void> save(IterationRecord& record);
  /// Fills `record.evidence` of a journaled record from its files (none: empty).
  void load(IterationRecord& record) const;

  /// The directory of `journal`'s evidence frames.
  static std::filesystem::path directory_of(const std::filesystem::path& journal);

 private:
  [[nodiscard]] std::filesystem::path file_of(const IterationRecord& record, std::size_t index) const;
  std::filesystem::path directory_;
  std::size_t budget_;
  std::size_t used_ = 0;
  mutable std::mutex mutex_;
};

}  // namespace vireskill::loop::detail
