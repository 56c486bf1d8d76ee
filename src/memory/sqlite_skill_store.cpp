// SqliteSkillStore: SQLite 3 + WAL, user_version schema migrations, one
// transaction per write, BEGIN IMMEDIATE + busy timeout for multi-process use.
#include "vireskill/memory/sqlite_skill_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "memory/open_files.hpp"
#include "memory/sql_driver.hpp"
#include "memory/store_rows.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {

namespace md = memory_detail;

constexpr int kApplicationId = 0x56534B4D;  // "VSKM"
constexpr const char* kLogSource = "memory.sqlite";

// Schema migrations: kMigrations[v] upgrades a file from user_version v to
// v + 1. Append only; never edit a shipped step (files in the field were
// made by it). Each step runs in its own transaction.
const char* const kMigrations[] = {
    // 0 -> 1: the first schema.
    R"sql(
CREATE TABLE texts(
  id INTEGER PRIMARY KEY,
  text TEXT NOT NULL UNIQUE);
CREATE TABLE tasks(
  id TEXT PRIMARY KEY,
  description TEXT NOT NULL DEFAULT '',
  description_text_id INTEGER REFERENCES texts(id),
  suite TEXT NOT NULL DEFAULT '',
  grp TEXT NOT NULL DEFAULT '',
  metadata_json TEXT NOT NULL DEFAULT '{}');
CREATE TABLE skill_versions(
  id INTEGER PRIMARY KEY,
  task_id TEXT NOT NULL REFERENCES tasks(id),
  version INTEGER NOT NULL,
  content_hash TEXT NOT NULL,
  task_description TEXT NOT NULL,
  plan_json TEXT NOT NULL,
  code_json TEXT NOT NULL,
  provenance_json TEXT NOT NULL,
  strategy TEXT NOT NULL DEFAULT '',
  round INTEGER NOT NULL DEFAULT 0,
  training_iteration INTEGER NOT NULL DEFAULT 0,
  created_unix_ms INTEGER NOT NULL,
  trials INTEGER NOT NULL DEFAULT 0,
  successes INTEGER NOT NULL DEFAULT 0,
  UNIQUE(task_id, version));
CREATE TABLE skill_lines(
  version_id INTEGER NOT NULL REFERENCES skill_versions(id),
  position INTEGER NOT NULL,
  text_id INTEGER NOT NULL REFERENCES texts(id),
  PRIMARY KEY(version_id, position)) WITHOUT ROWID;
CREATE TABLE puts(
  seq INTEGER PRIMARY KEY,
  task_id TEXT NOT NULL,
  iteration INTEGER NOT NULL,
  version_id INTEGER NOT NULL REFERENCES skill_versions(id));
CREATE INDEX puts_by_task ON puts(task_id, iteration);
CREATE INDEX puts_by_version ON puts(version_id);
CREATE TABLE embeddings(
  embedder TEXT NOT NULL,
  text_id INTEGER NOT NULL REFERENCES texts(id),
  dimension INTEGER NOT NULL,
  vector BLOB NOT NULL,
  PRIMARY KEY(embedder, text_id)) WITHOUT ROWID;
CREATE TABLE metadata(
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL);
)sql",
    // 1 -> 2: keyed trials, so a repeated or resumed evaluation counts each
    // trial once (the counters in skill_versions stay the totals).
    R"sql(
CREATE TABLE trials(
  version_id INTEGER NOT NULL REFERENCES skill_versions(id),
  trial_key TEXT NOT NULL,
  success INTEGER NOT NULL,
  PRIMARY KEY(version_id, trial_key)) WITHOUT ROWID;
)sql",
};
constexpr int kMigrationCount = static_cast<int>(sizeof kMigrations / sizeof kMigrations[0]);
static_assert(kMigrationCount == SqliteSkillStore::kSchemaVersion, "one migration per schema version");

ErrorCode code_for(int rc) {
  switch (rc & 0xff) {
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return ErrorCode::corrupt_data;
    case SQLITE_READONLY:
      return ErrorCode::unsupported;
    case SQLITE_NOTFOUND:
      return ErrorCode::not_found;
    case SQLITE_TOOBIG:
    case SQLITE_RANGE:
    case SQLITE_MISMATCH:
      return ErrorCode::invalid_argument;
    case SQLITE_INTERNAL:
    case SQLITE_MISUSE:
      return ErrorCode::internal;
    default:
      return ErrorCode::io_error;  // BUSY, LOCKED, IOERR, FULL, CANTOPEN, PROTOCOL, NOMEM, ...
  }
}

bool is_busy(int rc) { return (rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED; }

// A path as a file: URI path (RFC 3986: '%', '?' and '#' would end or escape it).
std::string uri_escape(const std::string& path) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : path) {
    if (c == '%' || c == '?' || c == '#' || c < 0x21 || c >= 0x7F) {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

// Thrown only inside the store and turned into an Error at each public
// method's boundary; `busy`: the write lock stayed taken (retried until the timeout).
struct DbError : md::SqlError {
  bool busy = false;
};

// One SQLite connection: the driver of the relational core.
class SqliteDriver final : public md::SqlDriver {
 public:
  using md::SqlDriver::query;
  SqliteStoreOptions options;
  sqlite3* db = nullptr;
  int version = 0;
  std::unordered_map<std::string, sqlite3_stmt*> statements;
  std::uint64_t open_ticket = 0;  ///< the file in the write guard's registry (open_files.hpp)

  ~SqliteDriver() override {
    for (auto& [sql, st] : statements) sqlite3_finalize(st);
    if (db) sqlite3_close_v2(db);
    md::forget_open_database(open_ticket);
  }

  [[noreturn]] void fail(int rc, const std::string& what) const {
    std::string msg = what + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)) + " (" + options.path + ")";
    if (is_busy(rc))
      msg = what + ": the database stayed locked by another connection for more than " +
            std::to_string(options.busy_timeout_ms) + " ms (" + options.path + ")";
    DbError e;
    e.error = make_error(code_for(rc), msg);
    e.busy = is_busy(rc);
    throw e;
  }

  // Statements are prepared once per connection; parameters are bound by
  // their names ($1, $2, ...), and those the statement does not name are not bound.
  md::SqlRows query(const std::string& text, std::span<const md::SqlValue> params) override {
    auto it = statements.find(text);
    if (it == statements.end()) {
      sqlite3_stmt* st = nullptr;
      const int rc = sqlite3_prepare_v3(db, text.c_str(), static_cast<int>(text.size()), SQLITE_PREPARE_PERSISTENT,
                                        &st, nullptr);
      if (rc != SQLITE_OK) fail(rc, "preparing [" + text + "]");
      it = statements.emplace(text, st).first;
    }
    sqlite3_stmt* st = it->second;
    struct Reset {
      sqlite3_stmt* st;
      ~Reset() {
        sqlite3_reset(st);
        sqlite3_clear_bindings(st);
      }
    } reset{st};
    for (int i = 1; i <= sqlite3_bind_parameter_count(st); ++i) {
      const char* name = sqlite3_bind_parameter_name(st, i);
      std::size_t n = 0;
      if (name && name[0] == '$') std::from_chars(name + 1, name + std::strlen(name), n);
      if (n < 1 || n > params.size())
        fail(SQLITE_RANGE, std::string("statement parameter ") + (name ? name : "?") + " has no value [" + text + "]");
      const md::SqlValue& v = params[n - 1];
      int rc = SQLITE_OK;
      if (const auto* x = std::get_if<long long>(&v)) rc = sqlite3_bind_int64(st, i, *x);
      else if (const auto* s = std::get_if<std::string>(&v))
        rc = sqlite3_bind_text(st, i, s->data(), static_cast<int>(s->size()), SQLITE_TRANSIENT);
      else {
        const auto& b = std::get<md::SqlBlob>(v).bytes;
        rc = sqlite3_bind_blob(st, i, b.data(), static_cast<int>(b.size()), SQLITE_TRANSIENT);
      }
      if (rc != SQLITE_OK) fail(rc, "binding a parameter failed");
    }
    md::SqlRows rows;
    const int columns = sqlite3_column_count(st);
    for (;;) {
      const int rc = sqlite3_step(st);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) fail(rc, "SQL failed [" + text + "]");
      std::vector<std::optional<std::string>> cells(static_cast<std::size_t>(columns));
      for (int c = 0; c < columns; ++c) {
        const int type = sqlite3_column_type(st, c);
        if (type == SQLITE_NULL) continue;
        const void* p = type == SQLITE_BLOB ? sqlite3_column_blob(st, c) : sqlite3_column_text(st, c);
        const auto size = static_cast<std::size_t>(sqlite3_column_bytes(st, c));
        cells[static_cast<std::size_t>(c)] = p ? std::string(static_cast<const char*>(p), size) : std::string();
      }
      rows.add_row(std::move(cells));
    }
    return rows;
  }

  void exec(const char* text) {
    char* err = nullptr;
    const int rc = sqlite3_exec(db, text, nullptr, nullptr, &err);
    if (err) sqlite3_free(err);
    if (rc != SQLITE_OK) fail(rc, std::string("SQL failed [") + text + "]");
  }

  long long pragma_int(const char* name) { return query(std::string("PRAGMA ") + name, {}).integer(0, 0); }

  // A write takes the write lock up front (BEGIN IMMEDIATE), waited for by
  // the busy handler rather than failing on upgrade. SQLITE_BUSY that
  // outlives the busy handler is retried until busy_timeout_ms has passed,
  // then surfaces as io_error. A COMMIT's outcome is never unknown here.
  void transaction(md::SqlTransaction kind, bool /*idempotent*/, const std::function<bool()>& body) override {
    if (kind == md::SqlTransaction::single) {
      body();
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options.busy_timeout_ms);
    for (int attempt = 0;; ++attempt) {
      try {
        exec(kind == md::SqlTransaction::write ? "BEGIN IMMEDIATE" : "BEGIN");
        try {
          exec(body() ? "COMMIT" : "ROLLBACK");
          return;
        } catch (...) {
          if (!sqlite3_get_autocommit(db)) sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
          throw;
        }
      } catch (const DbError& e) {
        if (!e.busy || std::chrono::steady_clock::now() >= deadline) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(1 + (attempt % 10)));
      }
    }
  }

  // One writer at a time (BEGIN IMMEDIATE): the next number is the largest plus one.
  long long take_change_sequence() override { return change_sequence() + 1; }
  long long change_sequence() override { return query("SELECT coalesce(max(seq), 0) FROM puts", {}).integer(0, 0); }

  // `texts` is UNIQUE on the text itself.
  std::map<std::string, long long> text_ids(const std::vector<std::string>& texts, bool insert) override {
    std::map<std::string, long long> out;
    for (const auto& t : texts) {
      if (insert) query("INSERT INTO texts(text) VALUES ($1) ON CONFLICT (text) DO NOTHING", {t});
      auto rows = query("SELECT id FROM texts WHERE text = $1", {t});
      if (!rows.empty()) out[t] = rows.integer(0, 0);
      else if (insert) throw md::SqlError{make_error(ErrorCode::internal, "text row vanished inside a transaction")};
    }
    return out;
  }
  std::string id_in(const std::string& column, int param) const override {
    return column + " IN (SELECT value FROM json_each($" + std::to_string(param) + "))";
  }
  md::SqlValue id_list(const std::vector<long long>& ids) const override {
    std::string out = "[";
    for (std::size_t i = 0; i < ids.size(); ++i) out += (i ? "," : "") + std::to_string(ids[i]);
    return out + "]";
  }
  const char* byte_order() const override { return ""; }  // BINARY, SQLite's default
  std::pair<std::string, std::string> version_created() const override { return {", created_unix_ms", ", $11"}; }
  std::pair<std::string, std::string> put_writer() const override { return {}; }

  std::string location() const override { return options.path; }
  bool read_only() const override { return options.read_only; }
  int schema_version() const override { return version; }
  const char* store_name() const override { return "SQLite skill store"; }
};

// What PRAGMA quick_check / integrity_check found ("" when every row says "ok").
std::string check_report(const md::SqlRows& rows) {
  std::string report;
  for (int i = 0; i < rows.size(); ++i)
    if (rows.text(i, 0) != "ok") report += (report.empty() ? "" : "; ") + rows.text(i, 0);
  return report;
}


}  // namespace

SqliteSkillStore::SqliteSkillStore(std::unique_ptr<md::SqlDriver> driver) : RelationalSkillMemory(std::move(driver)) {}
SqliteSkillStore::~SqliteSkillStore() = default;

const std::string& SqliteSkillStore::path() const noexcept {
  return static_cast<const SqliteDriver&>(driver()).options.path;
}

// Opening never changes a file it refuses: the file is first opened
// read-only and checked (header, application, schema version, quick_check);
// only a file that passes, and only for a read-write store, is then opened
// for writing, switched to WAL and migrated.
Result<std::unique_ptr<SqliteSkillStore>> SqliteSkillStore::open(const SqliteStoreOptions& options) {
  if (options.path.empty()) return make_error(ErrorCode::invalid_argument, "skill store path is empty");
  if (options.busy_timeout_ms < 1) return make_error(ErrorCode::invalid_argument, "busy_timeout_ms must be >= 1");
  const bool in_memory = options.path == ":memory:";
  bool exists = false, empty = false;
  if (!in_memory) {
    std::error_code ec;
    exists = std::filesystem::exists(options.path, ec);
    if (exists && std::filesystem::is_directory(options.path, ec))
      return make_error(ErrorCode::invalid_argument, "skill store path is a directory: " + options.path);
    const auto size = exists ? std::filesystem::file_size(options.path, ec) : 0;
    empty = exists && !ec && size == 0;
    // Nothing to read: a missing file, or a 0-byte one (which SQLite would take for a new database).
    if ((!exists || empty) && (!options.create_if_missing || options.read_only))
      return make_error(ErrorCode::not_found, exists ? "skill store file is empty (0 bytes), no skill store: " + options.path
                                                     : "skill store file does not exist: " + options.path);
  }

  // A connection, read-only or read-write (creating the file).
  auto connect = [&](bool read_only) -> Result<std::unique_ptr<SqliteDriver>> {
    auto driver = std::make_unique<SqliteDriver>();
    driver->options = options;
    int flags = (read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)) |
                SQLITE_OPEN_NOMUTEX;  // the store's own mutex serialises the connection
    std::string target = options.path;
    if (read_only && !in_memory) {
      // A WAL database is read through its -shm index, which SQLite must be
      // able to create. In a directory the reader may not write, with no -wal
      // file (so no WAL writer is active), open it as immutable instead:
      // "attempt to write a readonly database" for a listing helps no one.
      std::error_code ec;
      const auto absolute = std::filesystem::absolute(options.path, ec);
      const auto dir = absolute.has_parent_path() ? absolute.parent_path() : std::filesystem::path(".");
      if (!ec && ::access(dir.c_str(), W_OK) != 0 && !std::filesystem::exists(options.path + "-wal", ec) &&
          !std::filesystem::exists(options.path + "-shm", ec)) {
        target = "file:" + uri_escape(absolute.string()) + "?immutable=1";
        flags |= SQLITE_OPEN_URI;
      }
    }
    const int rc = sqlite3_open_v2(target.c_str(), &driver->db, flags, nullptr);
    if (rc != SQLITE_OK) {
      std::string msg = driver->db ? sqlite3_errmsg(driver->db) : sqlite3_errstr(rc);
      return make_error(code_for(rc) == ErrorCode::corrupt_data ? ErrorCode::corrupt_data : ErrorCode::io_error,
                        "cannot open skill store " + options.path + ": " + msg);
    }
    sqlite3_extended_result_codes(driver->db, 1);
    sqlite3_busy_timeout(driver->db, options.busy_timeout_ms);
    return driver;
  };

  // The checks that decide whether the file is ours, readable by this
  // build and undamaged; they only read. Returns the schema version.
  auto validate = [&](SqliteDriver& d, bool quick_check) -> Result<long long> {
    long long app_id = 0, version = 0;
    try {
      app_id = d.pragma_int("application_id");
      version = d.pragma_int("user_version");
    } catch (const DbError& e) {
      if (e.error.code == ErrorCode::corrupt_data)
        return make_error(ErrorCode::corrupt_data,
                          "skill store " + options.path + " is not a SQLite database or is damaged: " + e.error.message);
      throw;
    }
    if (app_id != 0 && app_id != kApplicationId)
      return make_error(ErrorCode::corrupt_data, "file " + options.path +
                                                     " is a SQLite database of another application (application_id " +
                                                     std::to_string(app_id) + "), not a vireskill skill store");
    if (version > kSchemaVersion)
      return make_error(ErrorCode::version_mismatch,
                        "skill store " + options.path + " was written by a newer vireskill (schema " +
                            std::to_string(version) + "; this build reads up to " + std::to_string(kSchemaVersion) +
                            "); upgrade vireskill or use a copy exported as JSON lines");
    if (app_id == 0 && version == 0 && d.query("SELECT count(*) FROM sqlite_master", {}).integer(0, 0) > 0)
      return make_error(ErrorCode::corrupt_data,
                        "file " + options.path + " is a SQLite database with other tables, not a vireskill skill store");
    if (quick_check && options.verify_on_open && version > 0) {
      const std::string report = check_report(d.query("PRAGMA quick_check", {}));
      if (!report.empty())
        return make_error(ErrorCode::corrupt_data, "skill store " + options.path + " is damaged: " + report);
    }
    return version;
  };
  // Open's errors are named by `named` below, not by store_call.
  const std::string unnamed;
  auto named = [&](Error e) {
    if (e.code == ErrorCode::corrupt_data && e.message.find(options.path) == std::string::npos)
      e.message = "skill store " + options.path + ": " + e.message;
    return e;
  };

  std::unique_ptr<SqliteDriver> driver;
  bool checked = false;  // the full checks passed on a read-only connection
  if (!in_memory && exists && !empty) {
    auto reader = connect(true);
    if (!reader) return std::move(reader).error();
    SqliteDriver& d = **reader;
    auto version = md::store_call("SQLite skill store", unnamed, [&] { return validate(d, true); });
    if (version) {
      checked = true;
      if (options.read_only) {
        if (*version < kSchemaVersion)
          return make_error(ErrorCode::unsupported, "skill store " + options.path + " uses schema " +
                                                        std::to_string(*version) +
                                                        "; open it read-write once to migrate it to schema " +
                                                        std::to_string(kSchemaVersion));
        driver = std::move(*reader);
      }
    } else if (options.read_only || version.error().code != ErrorCode::unsupported) {
      return named(std::move(version).error());
    }
    // else: reading needs write access (a hot rollback journal to roll
    // back): the read-write connection below runs every check first.
  }
  if (!driver) {
    auto writer = connect(false);
    if (!writer) return std::move(writer).error();
    driver = std::move(*writer);
    SqliteDriver& d = *driver;
    auto opened = md::store_call("SQLite skill store", unnamed, [&]() -> Result<void> {
      // Again under this connection (another process may have changed the
      // file since); everything before the journal switch only reads.
      auto version = validate(d, !checked);
      if (!version) return std::move(version).error();
      if (!in_memory) {
        const std::string mode = d.query("PRAGMA journal_mode=WAL", {}).text(0, 0);
        if (mode != "wal")
          log(LogLevel::warning, kLogSource, "could not switch " + options.path + " to WAL (journal_mode=" + mode + ")");
      }
      d.exec(options.durability == SqliteStoreOptions::Durability::full ? "PRAGMA synchronous=FULL"
                                                                       : "PRAGMA synchronous=NORMAL");
      // Forward migrations, one transaction per step; another process may be
      // migrating at the same moment, so the version is re-read under the lock.
      for (bool done = *version >= kSchemaVersion; !done;) {
        d.transaction(md::SqlTransaction::write, true, [&] {
          const long long v = d.pragma_int("user_version");
          done = v >= kSchemaVersion;
          if (done) return true;
          d.exec(kMigrations[v]);
          d.exec(("PRAGMA application_id=" + std::to_string(kApplicationId)).c_str());
          d.exec(("PRAGMA user_version=" + std::to_string(v + 1)).c_str());
          log(LogLevel::info, kLogSource, "migrated " + options.path + " to schema " + std::to_string(v + 1));
          return true;
        });
      }
      return ok();
    });
    if (!opened) return named(std::move(opened).error());
  }
  SqliteDriver& d = *driver;
  auto finished = md::store_call("SQLite skill store", unnamed, [&]() -> Result<void> {
    d.exec("PRAGMA foreign_keys=ON");
    d.version = static_cast<int>(d.pragma_int("user_version"));
    return ok();
  });
  if (!finished) return named(std::move(finished).error());
  if (!in_memory) driver->open_ticket = md::remember_open_database(options.path);
  return std::unique_ptr<SqliteSkillStore>(new SqliteSkillStore(std::move(driver)));
}

Result<void> SqliteSkillStore::check_integrity() {
  return with_driver([&](md::SqlDriver& base) -> Result<void> {
    auto& d = static_cast<SqliteDriver&>(base);
    const std::string report = check_report(d.query("PRAGMA integrity_check", {}));
    if (!report.empty())
      return make_error(ErrorCode::corrupt_data, "integrity check of " + d.options.path + " failed: " + report);
    return ok();
  });
}

}  // namespace vireskill
