#pragma once
// PostgresSkillStore: the skill memory in a PostgreSQL database, shared by
// every robot and trainer that connects to it (libpq; docs/memory.md); the
// semantics are RelationalSkillMemory's, this is its libpq driver and opening.
//
// * Exactly the semantics of core/skill_store.hpp, the same JSON-lines
//   export/import as SqliteSkillStore, and the same extras (SkillMemory:
//   task records, metadata, embeddings, change sequence).
// * One memory is one PostgreSQL schema (default "vireskill"): its tables,
//   its schema version (table schema_info) and its change sequence. A
//   database holds as many memories as it has schemas.
// * Concurrency: puts run at READ COMMITTED and first take the memory's
//   single `state` row (UPDATE ... RETURNING). That row lock serialises puts
//   across every process and host, so each put numbers its version and its
//   change sequence from committed data only: no duplicate version, no gap,
//   numbers in commit order, and no serialization failures to retry. Puts
//   happen once per training iteration, so one at a time costs nothing.
//   Trial records do not take it: the keyed insert (ON CONFLICT DO NOTHING)
//   and the counter update are each atomic under READ COMMITTED. Reads of
//   several statements run in REPEATABLE READ READ ONLY transactions (one
//   snapshot). Deadlocks (40P01) and serialization failures (40001) are
//   retried all the same.
// * A lost connection (server restart, network) is re-established and the
//   operation retried until reconnect_timeout_ms has passed, then io_error.
//   A put or a keyed trial whose COMMIT got no answer is retried too (both
//   are idempotent); an unkeyed trial is not, and fails with io_error.
// * A schema written by a newer vireskill is refused (version_mismatch),
//   untouched; older ones are migrated forward in one transaction under an
//   advisory lock, so two processes opening a fresh memory at once are safe.
//
// Threading: every method is safe to call from several threads (one
// connection per store, serialised by a mutex). Open one store per process;
// do not share one across fork().

#include <memory>
#include <string>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/memory/relational_skill_memory.hpp"

namespace vireskill {

struct PostgresStoreOptions {
  /// A libpq connection URI ("postgresql://user@host:5432/db?sslmode=require")
  /// or key=value string; "" uses only the PG* environment variables.
  std::string connection{};
  /// The schema that holds this memory: a plain identifier (letters, digits,
  /// '_', at most 63 bytes, not starting with a digit). Unquoted, so any
  /// upper-case letters are folded to lower case as PostgreSQL does.
  std::string schema = "vireskill";
  bool create_if_missing = true;  ///< false: not_found when the schema has no memory yet
  bool read_only = false;         ///< writes fail with unsupported
  /// libpq's connect_timeout, unless the connection string sets its own.
  int connect_timeout_s = 10;
  /// How long an operation keeps reconnecting after the connection is lost
  /// (and retrying deadlocks) before it fails with io_error. >= 0.
  int reconnect_timeout_ms = 30000;
};

class VIRESKILL_EXPORT PostgresSkillStore final : public RelationalSkillMemory {
 public:
  /// The schema version this build writes (table schema_info).
  static constexpr int kSchemaVersion = 1;

  /// Connects and opens (or creates) the memory. invalid_argument for a bad
  /// schema name or timeouts; io_error when the server cannot be reached or
  /// refuses the login (libpq's message, password removed); not_found for a
  /// missing database, or a missing memory with create_if_missing = false
  /// or read_only; version_mismatch for a newer schema; corrupt_data for a
  /// schema that holds tables of something else; unsupported when a
  /// read-only open finds an older schema that needs migrating.
  static Result<std::unique_ptr<PostgresSkillStore>> open(const PostgresStoreOptions& options);
  ~PostgresSkillStore() override;

  /// location(): "postgresql://user@host:port/db?schema=NAME" (never the password).
  [[nodiscard]] const std::string& schema() const noexcept;

 private:
  explicit PostgresSkillStore(std::unique_ptr<memory_detail::SqlDriver> driver);
};

}  // namespace vireskill
