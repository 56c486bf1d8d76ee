#pragma once
// RunDirectoryLock: one run at a time per output directory.
//
// A training run writes databases, journals and reports into one directory;
// two runs there would duplicate work, double trial counters and overwrite
// each other's report. The lock is an advisory lock (flock) on
// `<directory>/.vireskill.lock`, held for the lifetime of the object; the
// file names the holder (pid and what it is doing) for the message a second
// run gets. The kernel releases the lock when the holder exits or is killed,
// so a killed run never leaves a stale lock behind.
//
// Threading: one object per run; not shared between threads.

#include <filesystem>
#include <memory>
#include <string>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"

namespace vireskill::loop {

struct RunDirectoryLockOptions {
  /// false: busy at once when another run holds the directory. true: wait
  /// for it (polling every 100 ms; `control` ends the wait with cancelled /
  /// deadline_exceeded).
  bool wait = false;
  std::string holder_description = "vireskill run";  ///< written into the lock file for the other run's message
  /// How the caller's user asks to wait, for the busy message: the CLI's
  /// "--wait", the C run config's "\"wait\": true", Python's "wait=True".
  std::string wait_hint = "RunDirectoryLockOptions::wait";
  CallControl control;
};

class VIRESKILL_EXPORT RunDirectoryLock {
 public:
  /// Creates `directory` if needed and takes its lock. busy (naming the
  /// holder's pid and description) when another run holds it and `wait` is
  /// false; io_error when the directory or lock file cannot be made.
  static Result<RunDirectoryLock> acquire(const std::filesystem::path& directory,
                                          const RunDirectoryLockOptions& options = {});

  RunDirectoryLock(RunDirectoryLock&&) noexcept;
  RunDirectoryLock& operator=(RunDirectoryLock&&) noexcept;
  ~RunDirectoryLock();  ///< releases the lock

  [[nodiscard]] const std::filesystem::path& lock_file() const noexcept { return path_; }

 private:
  RunDirectoryLock(int fd, std::filesystem::path path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::filesystem::path path_;
};

}  // namespace vireskill::loop
