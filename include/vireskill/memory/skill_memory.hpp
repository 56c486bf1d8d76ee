#pragma once
// SkillMemory: a durable skill store — SQLite (one machine) or PostgreSQL (a
// fleet) — behind one interface, and the locator that names one.
//
// A SkillMemory is a SkillStore (the snapshot semantics of
// core/skill_store.hpp) that also keeps task records, run metadata, the
// embeddings of stored texts (EmbeddingCache) and a change sequence
// (StoreChangeFeed) the Retriever follows instead of reloading.
//
// Locators (open_skill_memory, the CLI's --store, the C ABI's store path):
//   PATH, sqlite:PATH          a SQLite file (SqliteSkillStore)
//   postgresql://..., postgres://...
//                              a PostgreSQL database (PostgresSkillStore),
//                              libpq's URI form; host, port, user, password
//                              and database left out of the URI come from
//                              the PG* environment variables. vireskill adds
//                              one parameter of its own, `schema=NAME`: the
//                              PostgreSQL schema that holds this memory
//                              (default "vireskill"); one database holds many.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"
#include "vireskill/memory/embedding_cache.hpp"

namespace vireskill {

/// What changed in a store since a sequence number the reader saw before.
struct StoreChanges {
  /// The store's sequence now: every put numbered <= it is visible, and no
  /// put numbered <= it can commit later. Pass it back to the next call.
  std::uint64_t sequence = 0;
  /// Tasks that received a put numbered in (after, sequence], sorted, unique.
  std::vector<TaskId> tasks{};
  friend bool operator==(const StoreChanges&, const StoreChanges&) = default;
};

/// A store's change sequence: every committed put gets the next number, in
/// commit order, across every process and host writing the store.
class VIRESKILL_EXPORT StoreChangeFeed : public Interface {
 public:
  /// The tasks put since `after` (0: since the store was created).
  virtual Result<StoreChanges> changes_since(std::uint64_t after) = 0;
};

class VIRESKILL_EXPORT SkillMemory : public SkillStore, public EmbeddingCache, public StoreChangeFeed {
 public:
  /// Records or updates a task (description, suite, group, metadata).
  /// put() also records the task from the skill's id and description.
  /// invalid_argument for an empty id.
  Result<void> put_task(const Task& task);
  /// The task record, or nullopt when the store has none. invalid_argument for an empty id.
  Result<std::optional<Task>> task(const TaskId& id);
  /// Key/value run metadata (e.g. "model", "suite", "trainer.seed").
  /// invalid_argument for an empty key.
  Result<void> set_metadata(const std::string& key, const std::string& value);
  Result<std::optional<std::string>> metadata(const std::string& key);
  /// The schema version of the open store (its implementation's kSchemaVersion after open).
  [[nodiscard]] virtual int schema_version() const noexcept = 0;
  /// Where the store lives, for messages: a path, or a URL without its password.
  [[nodiscard]] virtual std::string location() const = 0;

 protected:
  // What an implementation provides; the public methods check the arguments first.
  virtual Result<void> do_put_task(const Task& task) = 0;
  virtual Result<std::optional<Task>> do_task(const TaskId& id) = 0;
  virtual Result<void> do_set_metadata(const std::string& key, const std::string& value) = 0;
  virtual Result<std::optional<std::string>> do_metadata(const std::string& key) = 0;
};

struct SkillMemoryOptions {
  bool create_if_missing = true;  ///< false: not_found when the store does not exist yet
  bool read_only = false;         ///< writes fail with unsupported
};

/// A parsed locator.
struct StoreLocator {
  enum class Kind { sqlite, postgresql } kind = Kind::sqlite;
  std::string path{};        ///< sqlite: the file (or ":memory:")
  std::string connection{};  ///< postgresql: the URI for libpq, without `schema=`
  std::string schema{};      ///< postgresql: the schema named by `schema=`; "" = not named
};

/// Parses a locator (see the top of this file). invalid_argument for an empty
/// one, an empty `sqlite:` path, or a `schema=` that is not a plain SQL
/// identifier (letters, digits, '_', at most 63 bytes, not starting with a digit).
VIRESKILL_EXPORT Result<StoreLocator> parse_store_locator(const std::string& locator);

/// The locator written back as text (the URI with `schema=` when named).
VIRESKILL_EXPORT std::string to_string(const StoreLocator& locator);

/// Opens the store a locator names. The errors of parse_store_locator and of
/// the store's own open() (SqliteSkillStore::open, PostgresSkillStore::open).
VIRESKILL_EXPORT Result<std::unique_ptr<SkillMemory>> open_skill_memory(const std::string& locator,
                                                                        const SkillMemoryOptions& options = {});

/// The write guard every command that writes a file runs first: invalid_argument,
/// naming both paths, when `destination` is a database file a store of this
/// process has open (a SqliteSkillStore, from open() to its destructor) or
/// the -wal, -shm or -journal file beside one. Files are compared by device
/// and inode, so a symlink, a hard link or another spelling of the path is
/// caught. ok() for a file that does not exist yet. Thread-safe.
VIRESKILL_EXPORT Result<void> check_write_destination(const std::filesystem::path& destination);

/// A PostgreSQL schema name for `name` (a strategy's name, say): lower-case
/// letters, digits and '_', other characters as '_', "_" prefixed when it
/// would start with a digit, cut at 63 bytes.
VIRESKILL_EXPORT std::string schema_name_for(const std::string& name);

}  // namespace vireskill
