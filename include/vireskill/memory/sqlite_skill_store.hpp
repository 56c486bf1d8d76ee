#pragma once
// SqliteSkillStore: the default, durable SkillStore (one SQLite 3 file); the
// semantics are RelationalSkillMemory's, this is its SQLite driver and opening.
//
// * WAL journal, one transaction per write, synchronous=FULL by default: a
//   put() that returned is on disk and survives a process crash (and, with
//   `full`, a power loss).
// * The schema version lives in `PRAGMA user_version` and the file is marked
//   with `PRAGMA application_id` = 0x56534B4D ("VSKM"). Older schemas are
//   migrated forward on open (each step in its own transaction); a file
//   written by a newer schema is refused with version_mismatch; a file that
//   is not a vireskill store, or is damaged, is refused with corrupt_data.
//   An existing file is opened read-only and checked first (header,
//   application id, schema, quick_check): a refused file is left byte for
//   byte as it was; only then is a read-write store reopened for writing,
//   switched to WAL and migrated.
// * Several processes may open the same file: writers take the write lock
//   up front (BEGIN IMMEDIATE) and wait up to busy_timeout_ms for it;
//   SQLITE_BUSY only surfaces (as io_error) after that time.
// * Stores, besides skill versions (plan JSON, LMP code JSON, provenance,
//   iterations, trial counters): task records (description, suite, group,
//   metadata), a deduplicated text table of plan lines and task
//   descriptions with their embeddings per embedder (EmbeddingCache), and
//   key/value run metadata.
//
// Threading: every method is safe to call from several threads (one
// connection, serialised by a mutex). Use one store object per process and
// per file.

#include <memory>
#include <string>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/memory/relational_skill_memory.hpp"

namespace vireskill {

struct SqliteStoreOptions {
  std::string path{};               ///< file path; ":memory:" for a private in-memory store
  /// false: not_found when the file does not exist or is empty (0 bytes; a
  /// read-only open treats it so too); true: a read-write open makes it a new store.
  bool create_if_missing = true;
  bool read_only = false;           ///< open read-only (writes fail with unsupported)
  int busy_timeout_ms = 10000;      ///< how long a write waits for another process's lock
  /// full: fsync every commit (survives power loss). normal: survives a
  /// process crash, may lose the last commits on power loss; faster.
  enum class Durability { full, normal } durability = Durability::full;
  /// Run `PRAGMA quick_check` when opening (O(file size)); catches a
  /// truncated or damaged file up front instead of at the first bad read.
  bool verify_on_open = true;
};

class VIRESKILL_EXPORT SqliteSkillStore final : public RelationalSkillMemory {
 public:
  /// The schema version this build writes (PRAGMA user_version).
  static constexpr int kSchemaVersion = 2;

  /// Opens or creates the store. invalid_argument for an empty path or a
  /// non-positive busy timeout; not_found when the file is missing or empty
  /// and create_if_missing is false (or read_only); version_mismatch for a newer schema;
  /// corrupt_data for a damaged file or one that is not a vireskill store;
  /// io_error when SQLite cannot open or lock it.
  static Result<std::unique_ptr<SqliteSkillStore>> open(const SqliteStoreOptions& options);
  ~SqliteSkillStore() override;

  /// Full `PRAGMA integrity_check`; corrupt_data with SQLite's report if it fails.
  Result<void> check_integrity();
  [[nodiscard]] const std::string& path() const noexcept;
  // The change sequence is the `puts` table's largest number: SQLite has one
  // writer at a time, so numbers are given in commit order.

 private:
  explicit SqliteSkillStore(std::unique_ptr<memory_detail::SqlDriver> driver);
};

}  // namespace vireskill
