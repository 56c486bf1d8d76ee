#pragma once
// The driver a relational skill memory runs on (relational_skill_memory.cpp):
// statements, parameters, transactions, and the few places the SQL dialects
// differ. One driver per database engine (SQLite, PostgreSQL); the put
// semantics, trials, embeddings and the change feed live once, in the core.
//
// Statements name parameters `$1`, `$2`, ...; a driver sends only those the
// statement names, so one parameter list can serve two dialects' texts.
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "vireskill/core/error.hpp"

namespace vireskill::memory_detail {

/// Raw bytes bound as a BLOB / bytea.
struct SqlBlob {
  std::string bytes;
};
using SqlValue = std::variant<long long, std::string, SqlBlob>;

/// Thrown inside a store (by its driver and by the core) and turned into an
/// Error value at each public method (guarded_call): keeps the many
/// statements readable. Drivers derive their own with retry flags.
struct SqlError {
  Error error;
};

/// A statement's result, read in full: cells as bytes (a BLOB / bytea as its
/// raw bytes), NULL as no cell.
class SqlRows {
 public:
  void add_row(std::vector<std::optional<std::string>> cells) { rows_.push_back(std::move(cells)); }
  [[nodiscard]] int size() const { return static_cast<int>(rows_.size()); }
  [[nodiscard]] bool empty() const { return rows_.empty(); }
  [[nodiscard]] bool is_null(int row, int col) const { return !cell(row, col).has_value(); }
  /// The cell's bytes ("" for NULL).
  [[nodiscard]] const std::string& text(int row, int col) const;
  /// The cell as an integer (0 for NULL or a non-number).
  [[nodiscard]] long long integer(int row, int col) const;

 private:
  [[nodiscard]] const std::optional<std::string>& cell(int row, int col) const;
  std::vector<std::vector<std::optional<std::string>>> rows_;
};

enum class SqlTransaction {
  single,  ///< no transaction: the one statement in the body runs on its own
  read,    ///< one consistent snapshot, read only
  write,   ///< serialised with every other writer of the database
};

class SqlDriver {
 public:
  virtual ~SqlDriver() = default;
  SqlDriver() = default;
  SqlDriver(const SqlDriver&) = delete;
  SqlDriver& operator=(const SqlDriver&) = delete;

  /// Runs one statement and reads its rows; throws SqlError.
  virtual SqlRows query(const std::string& sql, std::span<const SqlValue> params) = 0;
  SqlRows query(const std::string& sql, std::initializer_list<SqlValue> params = {}) {
    return query(sql, std::span<const SqlValue>(params.begin(), params.size()));
  }

  /// Runs `body` in a transaction of `kind`: committed when it returns true,
  /// rolled back when it returns false or throws. The driver retries the
  /// whole body after failures its engine makes transient (a lock held too
  /// long, a lost connection) until its own timeout; a body whose COMMIT got
  /// no answer is retried only when `idempotent`.
  virtual void transaction(SqlTransaction kind, bool idempotent, const std::function<bool()>& body) = 0;

  // ---- where the dialects differ ------------------------------------------------

  /// Inside a write transaction: the next change-sequence number, taken so
  /// that numbers are given in commit order (the put lock).
  virtual long long take_change_sequence() = 0;
  /// The change sequence now (every put numbered <= it is visible).
  virtual long long change_sequence() = 0;
  /// Ids of `texts` (sorted, unique) in the `texts` table; with `insert`, the
  /// missing ones are inserted first, else they are left out of the map.
  virtual std::map<std::string, long long> text_ids(const std::vector<std::string>& texts, bool insert) = 0;
  /// A condition "`column` is one of the ids in parameter `$param`" and that
  /// parameter's value.
  virtual std::string id_in(const std::string& column, int param) const = 0;
  virtual SqlValue id_list(const std::vector<long long>& ids) const = 0;
  /// The ORDER BY suffix that sorts text by its bytes ("" where that is the
  /// default): task ids sort the same in every store.
  [[nodiscard]] virtual const char* byte_order() const = 0;
  /// Extra column and value of the `skill_versions` insert (", col" and
  /// ", $11" with $11 the time in Unix milliseconds) or "" for a default.
  [[nodiscard]] virtual std::pair<std::string, std::string> version_created() const = 0;
  /// Extra column and value of the `puts` insert for the writer ($5) or "".
  [[nodiscard]] virtual std::pair<std::string, std::string> put_writer() const = 0;
  /// Who writes (recorded with each put where the schema keeps it).
  [[nodiscard]] virtual std::string writer() const { return {}; }

  // ---- the store ------------------------------------------------------------------

  /// Where the store lives, for messages (a path, a URL without its password).
  [[nodiscard]] virtual std::string location() const = 0;
  [[nodiscard]] virtual bool read_only() const = 0;
  [[nodiscard]] virtual int schema_version() const = 0;
  /// The store's name in messages ("SQLite skill store").
  [[nodiscard]] virtual const char* store_name() const = 0;
};

}  // namespace vireskill::memory_detail
