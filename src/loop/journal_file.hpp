#pragma once
// Private: the journal files behind Trainer and Evaluator (appending lines,
// reading a whole file). The line formats are in vireskill/loop/journal.hpp.

#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "vireskill/core/error.hpp"

namespace vireskill::loop::detail {

/// Appends one JSON line per call, flushed before it returns. Thread-safe.
/// A default-constructed (never opened) appender ignores appends.
class JournalAppender {
 public:
  Result<void> open(const std::filesystem::path& path);
  Result<void> append(const nlohmann::json& line);

 private:
  std::mutex mutex_;
  std::ofstream out_;
};

/// The whole file as text; "" when `path` is empty or does not exist.
Result<std::string> read_journal_text(const std::filesystem::path& path);

}  // namespace vireskill::loop::detail
