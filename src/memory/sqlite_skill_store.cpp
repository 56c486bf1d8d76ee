// SqliteSkillStore: SQLite 3 + WAL, user_version schema migrations, one
// transaction per write, BEGIN IMMEDIATE + busy timeout for multi-process use.
#include "vireskill/memory/sqlite_skill_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <filesystem>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "memory/open_files.hpp"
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

long long now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Thrown only inside this file and turned into an Error at each public
// method's boundary: keeps the many SQLite calls readable.
struct DbError {
  Error error;
  bool busy = false;
};

}  // namespace

struct SqliteSkillStore::Impl {
  SqliteStoreOptions options;
  sqlite3* db = nullptr;
  int schema_version = 0;
  std::mutex mutex;
  std::unordered_map<std::string, sqlite3_stmt*> statements;
  std::uint64_t open_ticket = 0;  ///< the file in the write guard's registry (open_files.hpp)

  ~Impl() {
    for (auto& [sql, st] : statements) sqlite3_finalize(st);
    if (db) sqlite3_close_v2(db);
    md::forget_open_database(open_ticket);
  }

  [[noreturn]] void fail(int rc, const std::string& what) const {
    std::string msg = what + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)) + " (" + options.path + ")";
    if (is_busy(rc))
      msg = what + ": the database stayed locked by another connection for more than " +
            std::to_string(options.busy_timeout_ms) + " ms (" + options.path + ")";
    throw DbError{make_error(code_for(rc), msg), is_busy(rc)};
  }

  // A statement wrapper: bind by 1-based index, step, read columns, reset on scope exit.
  class Stmt {
   public:
    Stmt(Impl& impl, sqlite3_stmt* st) : impl_(impl), st_(st) {}
    Stmt(const Stmt&) = delete;
    Stmt& operator=(const Stmt&) = delete;
    ~Stmt() {
      sqlite3_reset(st_);
      sqlite3_clear_bindings(st_);
    }
    Stmt& bind(int i, long long v) { return check(sqlite3_bind_int64(st_, i, v)); }
    Stmt& bind(int i, int v) { return check(sqlite3_bind_int64(st_, i, v)); }
    Stmt& bind(int i, const std::string& v) {
      return check(sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    }
    Stmt& bind_blob(int i, const std::string& v) {
      return check(sqlite3_bind_blob(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    }
    /// true while there is a row.
    bool step() {
      const int rc = sqlite3_step(st_);
      if (rc == SQLITE_ROW) return true;
      if (rc == SQLITE_DONE) return false;
      impl_.fail(rc, std::string("SQL failed [") + sqlite3_sql(st_) + "]");
    }
    void run() {
      while (step()) {
      }
    }
    long long integer(int col) { return sqlite3_column_int64(st_, col); }
    std::string text(int col) {
      const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, col));
      return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(st_, col))) : std::string();
    }
    bool is_null(int col) { return sqlite3_column_type(st_, col) == SQLITE_NULL; }
    const void* blob(int col, std::size_t& size) {
      const void* p = sqlite3_column_blob(st_, col);
      size = static_cast<std::size_t>(sqlite3_column_bytes(st_, col));
      return p;
    }

   private:
    Stmt& check(int rc) {
      if (rc != SQLITE_OK) impl_.fail(rc, "binding a parameter failed");
      return *this;
    }
    Impl& impl_;
    sqlite3_stmt* st_;
  };

  Stmt sql(const std::string& text) {
    auto it = statements.find(text);
    if (it == statements.end()) {
      sqlite3_stmt* st = nullptr;
      const int rc = sqlite3_prepare_v3(db, text.c_str(), static_cast<int>(text.size()), SQLITE_PREPARE_PERSISTENT,
                                        &st, nullptr);
      if (rc != SQLITE_OK) fail(rc, "preparing [" + text + "]");
      it = statements.emplace(text, st).first;
    }
    return Stmt(*this, it->second);
  }

  void exec(const char* text) {
    char* err = nullptr;
    const int rc = sqlite3_exec(db, text, nullptr, nullptr, &err);
    if (err) sqlite3_free(err);
    if (rc != SQLITE_OK) fail(rc, std::string("SQL failed [") + text + "]");
  }

  long long pragma_int(const char* name) {
    auto st = sql(std::string("PRAGMA ") + name);
    return st.step() ? st.integer(0) : 0;
  }

  // Runs `body` in a transaction (IMMEDIATE for writes, so the write lock is
  // taken up front and waited for by the busy handler rather than failing
  // on upgrade). SQLITE_BUSY that outlives the busy handler is retried until
  // busy_timeout_ms has passed, then surfaces as io_error.
  template <class F>
  auto transaction(bool write, F&& body) -> decltype(body()) {
    using R = decltype(body());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options.busy_timeout_ms);
    for (int attempt = 0;; ++attempt) {
      try {
        exec(write ? "BEGIN IMMEDIATE" : "BEGIN");
        try {
          R r = body();
          // A body that returns an error value may have written part of its
          // work: never commit half a write.
          bool good = true;
          if constexpr (requires { r.ok(); }) good = r.ok();
          exec(good ? "COMMIT" : "ROLLBACK");
          return r;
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

  // Every public entry point: lock, run, turn thrown DbErrors into values.
  template <class F>
  auto guarded(F&& f) -> decltype(f()) {
    return md::guarded_call<DbError>(mutex, "SQLite skill store", options.path, std::forward<F>(f));
  }

  void require_writable() const {
    if (options.read_only)
      throw DbError{make_error(ErrorCode::unsupported, "the skill store was opened read-only (" + options.path + ")")};
  }

  long long text_id(const std::string& text) {
    sql("INSERT OR IGNORE INTO texts(text) VALUES (?1)").bind(1, text).run();
    auto st = sql("SELECT id FROM texts WHERE text = ?1");
    st.bind(1, text);
    if (!st.step()) throw DbError{make_error(ErrorCode::internal, "text row vanished inside a transaction")};
    return st.integer(0);
  }

  Skill skill_from_row(const std::string& task_id, const std::string& description, const std::string& plan_json,
                       const std::string& code_json, const std::string& provenance_json) {
    auto s = md::skill_from_columns(task_id, description, plan_json, code_json, provenance_json);
    if (!s) throw DbError{std::move(s).error()};
    return std::move(s).value();
  }

  std::optional<Skill> load_version(long long version_id) {
    auto st = sql(
        "SELECT task_id, task_description, plan_json, code_json, provenance_json FROM skill_versions WHERE id = ?1");
    st.bind(1, version_id);
    if (!st.step()) return std::nullopt;
    return skill_from_row(st.text(0), st.text(1), st.text(2), st.text(3), st.text(4));
  }

  SkillVersion version_row(const TaskId& task, long long version_id, int version, std::string hash,
                           const std::string& provenance_json, int trials, int successes) {
    SkillVersion v;
    v.task_id = task;
    v.version = version;
    v.content_hash = std::move(hash);
    v.trials = trials;
    v.successes = successes;
    auto prov = skill_from_row(task, "", "[]", "[]", provenance_json);
    v.provenance = prov.provenance;
    auto st = sql("SELECT DISTINCT iteration FROM puts WHERE version_id = ?1 ORDER BY iteration");
    st.bind(1, version_id);
    while (st.step()) v.iterations.push_back(static_cast<int>(st.integer(0)));
    return v;
  }
};

SqliteSkillStore::SqliteSkillStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SqliteSkillStore::~SqliteSkillStore() = default;

int SqliteSkillStore::schema_version() const noexcept { return impl_->schema_version; }
const std::string& SqliteSkillStore::path() const noexcept { return impl_->options.path; }
std::string SqliteSkillStore::location() const { return impl_->options.path; }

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
  auto connect = [&](bool read_only) -> Result<std::unique_ptr<Impl>> {
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    int flags = (read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)) |
                SQLITE_OPEN_NOMUTEX;  // our own mutex serialises the connection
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
    const int rc = sqlite3_open_v2(target.c_str(), &impl->db, flags, nullptr);
    if (rc != SQLITE_OK) {
      std::string msg = impl->db ? sqlite3_errmsg(impl->db) : sqlite3_errstr(rc);
      return make_error(code_for(rc) == ErrorCode::corrupt_data ? ErrorCode::corrupt_data : ErrorCode::io_error,
                        "cannot open skill store " + options.path + ": " + msg);
    }
    sqlite3_extended_result_codes(impl->db, 1);
    sqlite3_busy_timeout(impl->db, options.busy_timeout_ms);
    return impl;
  };

  // The checks that decide whether the file is ours, readable by this
  // build and undamaged; they only read. Returns the schema version.
  auto validate = [&](Impl& d, bool quick_check) -> Result<long long> {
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
    if (app_id == 0 && version == 0) {
      auto st = d.sql("SELECT count(*) FROM sqlite_master");
      if (st.step() && st.integer(0) > 0)
        return make_error(ErrorCode::corrupt_data,
                          "file " + options.path + " is a SQLite database with other tables, not a vireskill skill store");
    }
    if (quick_check && options.verify_on_open && version > 0) {
      auto st = d.sql("PRAGMA quick_check");
      std::string report;
      while (st.step()) {
        const std::string line = st.text(0);
        if (line != "ok") report += (report.empty() ? "" : "; ") + line;
      }
      if (!report.empty())
        return make_error(ErrorCode::corrupt_data, "skill store " + options.path + " is damaged: " + report);
    }
    return version;
  };
  auto named = [&](Error e) {
    if (e.code == ErrorCode::corrupt_data && e.message.find(options.path) == std::string::npos)
      e.message = "skill store " + options.path + ": " + e.message;
    return e;
  };

  std::unique_ptr<Impl> impl;
  bool checked = false;  // the full checks passed on a read-only connection
  if (!in_memory && exists && !empty) {
    auto reader = connect(true);
    if (!reader) return std::move(reader).error();
    Impl& d = **reader;
    auto version = d.guarded([&] { return validate(d, true); });
    if (version) {
      checked = true;
      if (options.read_only) {
        if (*version < kSchemaVersion)
          return make_error(ErrorCode::unsupported, "skill store " + options.path + " uses schema " +
                                                        std::to_string(*version) +
                                                        "; open it read-write once to migrate it to schema " +
                                                        std::to_string(kSchemaVersion));
        impl = std::move(*reader);
      }
    } else if (options.read_only || version.error().code != ErrorCode::unsupported) {
      return named(std::move(version).error());
    }
    // else: reading needs write access (a hot rollback journal to roll
    // back): the read-write connection below runs every check first.
  }
  if (!impl) {
    auto writer = connect(false);
    if (!writer) return std::move(writer).error();
    impl = std::move(*writer);
    Impl& d = *impl;
    auto opened = d.guarded([&]() -> Result<void> {
      // Again under this connection (another process may have changed the
      // file since); everything before the journal switch only reads.
      auto version = validate(d, !checked);
      if (!version) return std::move(version).error();
      if (!in_memory) {
        auto st = d.sql("PRAGMA journal_mode=WAL");
        const std::string mode = st.step() ? st.text(0) : std::string();
        if (mode != "wal")
          log(LogLevel::warning, kLogSource, "could not switch " + options.path + " to WAL (journal_mode=" + mode + ")");
      }
      d.exec(options.durability == SqliteStoreOptions::Durability::full ? "PRAGMA synchronous=FULL"
                                                                       : "PRAGMA synchronous=NORMAL");
      if (*version < kSchemaVersion) {
        // Forward migrations, one transaction per step; another process may be
        // migrating at the same moment, so re-read the version under the lock.
        for (;;) {
          const bool done = d.transaction(true, [&] {
            const long long v = d.pragma_int("user_version");
            if (v >= kSchemaVersion) return true;
            d.exec(kMigrations[v]);
            d.exec(("PRAGMA application_id=" + std::to_string(kApplicationId)).c_str());
            d.exec(("PRAGMA user_version=" + std::to_string(v + 1)).c_str());
            log(LogLevel::info, kLogSource, "migrated " + options.path + " to schema " + std::to_string(v + 1));
            return false;
          });
          if (done) break;
        }
      }
      return ok();
    });
    if (!opened) return named(std::move(opened).error());
  }
  Impl& d = *impl;
  auto finished = d.guarded([&]() -> Result<void> {
    d.exec("PRAGMA foreign_keys=ON");
    d.schema_version = static_cast<int>(d.pragma_int("user_version"));
    return ok();
  });
  if (!finished) return named(std::move(finished).error());
  if (!in_memory) impl->open_ticket = md::remember_open_database(options.path);
  return std::unique_ptr<SqliteSkillStore>(new SqliteSkillStore(std::move(impl)));
}

Result<SkillVersion> SqliteSkillStore::do_put(const Skill& skill, int iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<SkillVersion> {
    d.require_writable();
    const auto [plan_json, code_json, provenance_json, hash] = md::skill_columns(skill);
    return d.transaction(true, [&]() -> Result<SkillVersion> {
      {
        auto st = d.sql("SELECT max(iteration) FROM puts WHERE task_id = ?1");
        st.bind(1, skill.task_id);
        if (st.step() && !st.is_null(0) && st.integer(0) > iteration)
          return make_error(ErrorCode::out_of_range, "task '" + skill.task_id + "' already has iteration " +
                                                         std::to_string(st.integer(0)) + "; cannot store iteration " +
                                                         std::to_string(iteration));
      }
      // The task row: keep an existing description if this skill has none.
      if (!skill.task_description.empty()) {
        const long long desc_id = d.text_id(skill.task_description);
        d.sql("INSERT INTO tasks(id, description, description_text_id) VALUES (?1, ?2, ?3) "
              "ON CONFLICT(id) DO UPDATE SET description = excluded.description, "
              "description_text_id = excluded.description_text_id")
            .bind(1, skill.task_id)
            .bind(2, skill.task_description)
            .bind(3, desc_id)
            .run();
      } else {
        d.sql("INSERT OR IGNORE INTO tasks(id) VALUES (?1)").bind(1, skill.task_id).run();
      }
      long long version_id = 0;
      int version = 0;
      bool reuse = false;
      {
        auto st = d.sql(
            "SELECT id, version, content_hash, plan_json, code_json FROM skill_versions WHERE task_id = ?1 "
            "ORDER BY version DESC LIMIT 1");
        st.bind(1, skill.task_id);
        if (st.step()) {
          version_id = st.integer(0);
          version = static_cast<int>(st.integer(1));
          // Compare the content itself, not only the hash: a hash collision
          // must never drop a different skill.
          reuse = st.text(2) == hash && st.text(3) == plan_json && st.text(4) == code_json;
        }
      }
      if (!reuse) {
        ++version;
        d.sql("INSERT INTO skill_versions(task_id, version, content_hash, task_description, plan_json, code_json, "
              "provenance_json, strategy, round, training_iteration, created_unix_ms) "
              "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)")
            .bind(1, skill.task_id)
            .bind(2, version)
            .bind(3, hash)
            .bind(4, skill.task_description)
            .bind(5, plan_json)
            .bind(6, code_json)
            .bind(7, provenance_json)
            .bind(8, skill.provenance.strategy)
            .bind(9, skill.provenance.round)
            .bind(10, iteration)
            .bind(11, now_unix_ms())
            .run();
        version_id = sqlite3_last_insert_rowid(d.db);
        for (std::size_t i = 0; i < skill.plan.steps.size(); ++i) {
          const long long tid = d.text_id(skill.plan.steps[i].instruction);
          d.sql("INSERT INTO skill_lines(version_id, position, text_id) VALUES (?1, ?2, ?3)")
              .bind(1, version_id)
              .bind(2, static_cast<long long>(i))
              .bind(3, tid)
              .run();
        }
      }
      d.sql("INSERT INTO puts(task_id, iteration, version_id) VALUES (?1, ?2, ?3)")
          .bind(1, skill.task_id)
          .bind(2, iteration)
          .bind(3, version_id)
          .run();
      auto st = d.sql("SELECT content_hash, provenance_json, trials, successes FROM skill_versions WHERE id = ?1");
      st.bind(1, version_id);
      if (!st.step()) return make_error(ErrorCode::internal, "stored version vanished inside its transaction");
      return d.version_row(skill.task_id, version_id, version, st.text(0), st.text(1),
                           static_cast<int>(st.integer(2)), static_cast<int>(st.integer(3)));
    });
  });
}

Result<std::optional<Skill>> SqliteSkillStore::do_get(const TaskId& task, std::optional<int> as_of_iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<Skill>> {
    return d.transaction(false, [&]() -> Result<std::optional<Skill>> {
      auto st = d.sql(
          "SELECT version_id FROM puts WHERE task_id = ?1 AND iteration <= ?2 ORDER BY seq DESC LIMIT 1");
      st.bind(1, task).bind(2, as_of_iteration ? *as_of_iteration : INT_MAX);
      if (!st.step()) return std::optional<Skill>{};
      return d.load_version(st.integer(0));
    });
  });
}

Result<std::vector<Skill>> SqliteSkillStore::do_snapshot(std::optional<int> as_of_iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<Skill>> {
    return d.transaction(false, [&]() -> Result<std::vector<Skill>> {
      // SQLite returns the bare column (version_id) from the row holding max(seq).
      auto st = d.sql(
          "SELECT v.task_id, v.task_description, v.plan_json, v.code_json, v.provenance_json "
          "FROM (SELECT version_id, max(seq) FROM puts WHERE iteration <= ?1 GROUP BY task_id) AS latest "
          "JOIN skill_versions AS v ON v.id = latest.version_id ORDER BY v.task_id");
      st.bind(1, as_of_iteration ? *as_of_iteration : INT_MAX);
      std::vector<Skill> out;
      while (st.step()) out.push_back(d.skill_from_row(st.text(0), st.text(1), st.text(2), st.text(3), st.text(4)));
      return out;
    });
  });
}

Result<std::vector<SkillVersion>> SqliteSkillStore::do_history(const TaskId& task) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<SkillVersion>> {
    return d.transaction(false, [&]() -> Result<std::vector<SkillVersion>> {
      struct Row {
        long long id;
        int version;
        std::string hash, provenance;
        int trials, successes;
      };
      std::vector<Row> rows;
      {
        auto st = d.sql(
            "SELECT id, version, content_hash, provenance_json, trials, successes FROM skill_versions "
            "WHERE task_id = ?1 ORDER BY version");
        st.bind(1, task);
        while (st.step())
          rows.push_back({st.integer(0), static_cast<int>(st.integer(1)), st.text(2), st.text(3),
                          static_cast<int>(st.integer(4)), static_cast<int>(st.integer(5))});
      }
      std::vector<SkillVersion> out;
      for (auto& r : rows)
        out.push_back(d.version_row(task, r.id, r.version, std::move(r.hash), r.provenance, r.trials, r.successes));
      return out;
    });
  });
}

Result<void> SqliteSkillStore::do_record_trial(const TaskId& task, int version, bool success,
                                               const std::string& trial_key) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.transaction(true, [&]() -> Result<void> {
      if (!trial_key.empty()) {
        auto st = d.sql("SELECT id FROM skill_versions WHERE task_id = ?1 AND version = ?2");
        st.bind(1, task).bind(2, version);
        if (!st.step())
          return make_error(ErrorCode::not_found, "task '" + task + "' has no skill version " + std::to_string(version));
        const long long version_id = st.integer(0);
        d.sql("INSERT OR IGNORE INTO trials(version_id, trial_key, success) VALUES (?1, ?2, ?3)")
            .bind(1, version_id)
            .bind(2, trial_key)
            .bind(3, success ? 1 : 0)
            .run();
        if (sqlite3_changes(d.db) == 0) return ok();  // this trial was counted before
      }
      d.sql("UPDATE skill_versions SET trials = trials + 1, successes = successes + ?3 "
            "WHERE task_id = ?1 AND version = ?2")
          .bind(1, task)
          .bind(2, version)
          .bind(3, success ? 1 : 0)
          .run();
      if (sqlite3_changes(d.db) == 0)
        return make_error(ErrorCode::not_found,
                          "task '" + task + "' has no skill version " + std::to_string(version));
      return ok();
    });
  });
}

Result<std::vector<TaskId>> SqliteSkillStore::do_tasks() {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<TaskId>> {
    auto st = d.sql("SELECT DISTINCT task_id FROM skill_versions ORDER BY task_id");
    std::vector<TaskId> out;
    while (st.step()) out.push_back(st.text(0));
    return out;
  });
}

Result<StoreChanges> SqliteSkillStore::changes_since(std::uint64_t after) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<StoreChanges> {
    return d.transaction(false, [&]() -> Result<StoreChanges> {
      StoreChanges out;
      {
        auto st = d.sql("SELECT coalesce(max(seq), 0) FROM puts");
        if (st.step()) out.sequence = static_cast<std::uint64_t>(st.integer(0));
      }
      if (out.sequence <= after) return out;
      // A range of the rowid, deduplicated here: with DISTINCT or ORDER BY,
      // SQLite may walk the whole (task_id, ...) index instead.
      auto st = d.sql("SELECT task_id FROM puts WHERE seq > ?1");
      st.bind(1, static_cast<long long>(std::min<std::uint64_t>(after, LLONG_MAX)));
      while (st.step()) out.tasks.push_back(st.text(0));
      std::sort(out.tasks.begin(), out.tasks.end());
      out.tasks.erase(std::unique(out.tasks.begin(), out.tasks.end()), out.tasks.end());
      return out;
    });
  });
}

Result<void> SqliteSkillStore::put_task(const Task& task) {
  if (task.id.empty()) return make_error(ErrorCode::invalid_argument, "task has an empty id");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    const std::string metadata_json = md::metadata_to_json(task.metadata);
    return d.transaction(true, [&]() -> Result<void> {
      const long long desc_id = d.text_id(task.description);
      d.sql("INSERT INTO tasks(id, description, description_text_id, suite, grp, metadata_json) "
            "VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT(id) DO UPDATE SET description = excluded.description, "
            "description_text_id = excluded.description_text_id, suite = excluded.suite, grp = excluded.grp, "
            "metadata_json = excluded.metadata_json")
          .bind(1, task.id)
          .bind(2, task.description)
          .bind(3, desc_id)
          .bind(4, task.suite)
          .bind(5, task.group)
          .bind(6, metadata_json)
          .run();
      return ok();
    });
  });
}

Result<std::optional<Task>> SqliteSkillStore::task(const TaskId& id) {
  if (id.empty()) return make_error(ErrorCode::invalid_argument, "empty task id");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<Task>> {
    auto st = d.sql("SELECT description, suite, grp, metadata_json FROM tasks WHERE id = ?1");
    st.bind(1, id);
    if (!st.step()) return std::optional<Task>{};
    Task t;
    t.id = id;
    t.description = st.text(0);
    t.suite = st.text(1);
    t.group = st.text(2);
    auto metadata = md::metadata_from_json(id, st.text(3));
    if (!metadata) return std::move(metadata).error();
    t.metadata = std::move(metadata).value();
    return std::optional<Task>(std::move(t));
  });
}

Result<void> SqliteSkillStore::set_metadata(const std::string& key, const std::string& value) {
  if (key.empty()) return make_error(ErrorCode::invalid_argument, "empty metadata key");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.transaction(true, [&]() -> Result<void> {
      d.sql("INSERT INTO metadata(key, value) VALUES (?1, ?2) ON CONFLICT(key) DO UPDATE SET value = excluded.value")
          .bind(1, key)
          .bind(2, value)
          .run();
      return ok();
    });
  });
}

Result<std::optional<std::string>> SqliteSkillStore::metadata(const std::string& key) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<std::string>> {
    auto st = d.sql("SELECT value FROM metadata WHERE key = ?1");
    st.bind(1, key);
    if (!st.step()) return std::optional<std::string>{};
    return std::optional<std::string>(st.text(0));
  });
}

Result<void> SqliteSkillStore::check_integrity() {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    auto st = d.sql("PRAGMA integrity_check");
    std::string report;
    while (st.step()) {
      const std::string line = st.text(0);
      if (line != "ok") report += (report.empty() ? "" : "; ") + line;
    }
    if (!report.empty())
      return make_error(ErrorCode::corrupt_data, "integrity check of " + d.options.path + " failed: " + report);
    return ok();
  });
}

Result<std::vector<std::optional<Embedding>>> SqliteSkillStore::load_embeddings(const std::string& embedder,
                                                                                int dimension,
                                                                                std::span<const std::string> texts) {
  if (auto r = md::check_embedder(embedder, dimension); !r) return std::move(r).error();
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<std::optional<Embedding>>> {
    return d.transaction(false, [&]() -> Result<std::vector<std::optional<Embedding>>> {
      std::vector<std::optional<Embedding>> out(texts.size());
      for (std::size_t i = 0; i < texts.size(); ++i) {
        auto st = d.sql(
            "SELECT e.dimension, e.vector FROM texts AS t JOIN embeddings AS e ON e.text_id = t.id "
            "WHERE t.text = ?1 AND e.embedder = ?2");
        st.bind(1, texts[i]).bind(2, embedder);
        if (!st.step()) continue;
        const long long dim = st.integer(0);
        if (dim != dimension) return md::stored_dimension_differs(embedder, dim, dimension, false);
        std::size_t size = 0;
        const void* blob = st.blob(1, size);
        if (size != static_cast<std::size_t>(dim) * 4)
          return make_error(ErrorCode::corrupt_data, "stored embedding of '" + texts[i] + "' has " +
                                                         std::to_string(size) + " bytes, expected " +
                                                         std::to_string(dim * 4));
        out[i] = md::unpack_vector(blob, static_cast<std::size_t>(dim));
      }
      return out;
    });
  });
}

Result<void> SqliteSkillStore::save_embeddings(const std::string& embedder, int dimension,
                                               std::span<const std::string> texts,
                                               std::span<const Embedding> vectors) {
  if (auto r = md::check_vectors(embedder, dimension, texts, vectors); !r) return r;
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.transaction(true, [&]() -> Result<void> {
      {
        auto st = d.sql("SELECT dimension FROM embeddings WHERE embedder = ?1 LIMIT 1");
        st.bind(1, embedder);
        if (st.step() && st.integer(0) != dimension)
          return md::stored_dimension_differs(embedder, st.integer(0), dimension, true);
      }
      for (std::size_t i = 0; i < texts.size(); ++i) {
        const long long tid = d.text_id(texts[i]);
        d.sql("INSERT OR REPLACE INTO embeddings(embedder, text_id, dimension, vector) VALUES (?1, ?2, ?3, ?4)")
            .bind(1, embedder)
            .bind(2, tid)
            .bind(3, dimension)
            .bind_blob(4, md::pack_vector(vectors[i]))
            .run();
      }
      return ok();
    });
  });
}

Result<std::vector<std::string>> SqliteSkillStore::embedders() {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<std::string>> {
    auto st = d.sql("SELECT DISTINCT embedder FROM embeddings ORDER BY embedder");
    std::vector<std::string> out;
    while (st.step()) out.push_back(st.text(0));
    return out;
  });
}

}  // namespace vireskill
