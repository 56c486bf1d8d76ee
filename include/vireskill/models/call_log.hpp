#pragma once
// The call log: every model request and response as one JSON line, so a run
// can be audited and re-run offline (ReplayModel). Format in docs/models.md:
// prompts in full, images as FNV-1a 64 hashes + sizes (never pixels), reply,
// tokens, latency, retries, error. Never the API key: requests carry none.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/encoding.hpp"  // fnv1a64_hex, formerly declared here
#include "vireskill/core/language_model.hpp"

namespace vireskill {

inline constexpr const char* kCallLogSchema = "vireskill.model_call/1";


/// The content key ReplayModel matches on: a hash over the messages (role,
/// text, image hashes), model, temperature, max_tokens, seed, stop and
/// response_format. The phase label and the CallControl are not part of it.
VIRESKILL_EXPORT std::string request_key(const ChatRequest& request);

class VIRESKILL_EXPORT CallLog {
 public:
  /// Appends to (or, with append = false, truncates) `path`. io_error when it cannot be opened.
  static Result<std::shared_ptr<CallLog>> open(const std::string& path, bool append = true);
  /// A log kept in memory only (tests, hosts that ship lines elsewhere).
  static std::shared_ptr<CallLog> in_memory();
  ~CallLog();
  CallLog(const CallLog&) = delete;
  CallLog& operator=(const CallLog&) = delete;

  /// One chat call. `model_name` is the LanguageModel's name(); `outcome` its
  /// result; latency and retries for failed calls (a Completion carries its own).
  /// io_error when the line cannot be written (the line is then lost).
  Result<void> record_chat(std::string_view model_name, const ChatRequest& request, const Result<Completion>& outcome,
                           double latency_seconds = 0.0, int retries = 0);
  /// One embedding call (texts in full, vectors summarised as count x dimension).
  Result<void> record_embedding(std::string_view model_name, std::span<const std::string> texts,
                                const Result<std::vector<Embedding>>& outcome, double latency_seconds, int retries);

  /// Lines written so far by this object (in-memory logs keep all; file logs keep them too, for tests and reports).
  [[nodiscard]] std::vector<std::string> lines() const;
  [[nodiscard]] std::size_t size() const;
  /// "" for an in-memory log.
  [[nodiscard]] const std::string& path() const;

 private:
  CallLog(std::string path, std::FILE* file);
  Result<void> write_line(std::string line);
  struct State;  // the file and the lines written, under a lock
  std::unique_ptr<State> state_;
};

/// Records every call of any LanguageModel into a CallLog and passes the
/// result through unchanged. `inner` is borrowed: it must outlive this object.
class VIRESKILL_EXPORT RecordingModel final : public LanguageModel {
 public:
  RecordingModel(LanguageModel& inner, std::shared_ptr<CallLog> log);
  /// The inner model's name: a recording is transparent.
  [[nodiscard]] std::string name() const override { return inner_.name(); }

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override;

 private:
  LanguageModel& inner_;
  std::shared_ptr<CallLog> log_;
};

struct ReplayOptions {
  /// When a request has been answered as often as it was recorded, answer it
  /// again with its last recorded reply (true) or fail with not_found (false).
  bool repeat_last = true;
  /// The name() to report; "" = "replay:<name recorded in the log>".
  std::string name;
};

/// Serves a recorded call log deterministically: each request is matched by
/// request_key(); identical requests get their recorded replies in recorded
/// order; recorded errors are replayed as the same errors. A request that was
/// never recorded is not_found with the phase, a snippet of the prompt and
/// the key. Makes no network calls. Thread-safe.
class VIRESKILL_EXPORT ReplayModel final : public LanguageModel {
 public:
  /// io_error when unreadable; parse_error naming the line for a malformed
  /// line; version_mismatch for a newer schema. Embedding lines are skipped.
  static Result<std::unique_ptr<ReplayModel>> open(const std::string& path, ReplayOptions options = {});
  static Result<std::unique_ptr<ReplayModel>> from_lines(std::span<const std::string> lines,
                                                         ReplayOptions options = {});
  ~ReplayModel() override;
  [[nodiscard]] std::string name() const override;
  /// Recorded chat calls.
  [[nodiscard]] std::size_t recorded_calls() const;
  /// Requests served so far (hits only).
  [[nodiscard]] std::size_t served_calls() const;

  struct Entries;

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override;

 private:
  ReplayModel(std::unique_ptr<Entries> entries, ReplayOptions options);
  std::unique_ptr<Entries> entries_;  ///< with its lock
  ReplayOptions options_;
};

}  // namespace vireskill
