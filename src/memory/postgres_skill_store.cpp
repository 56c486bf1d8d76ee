// PostgresSkillStore: libpq, one connection per store, one schema per memory.
// Puts serialise on the memory's `state` row (see the header for why);
// lost connections are re-established and the operation retried.
#include "vireskill/memory/postgres_skill_store.hpp"

#include <libpq-fe.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <climits>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "memory/store_rows.hpp"
#include "vireskill/core/encoding.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {

namespace md = memory_detail;

constexpr const char* kLogSource = "memory.postgres";
constexpr const char* kApplication = "vireskill.skill_memory";

// Schema migrations: kMigrations[v] upgrades a memory from version v to v + 1.
// Append only; never edit a shipped step. All pending steps run in one
// transaction (PostgreSQL's DDL is transactional).
const char* const kMigrations[] = {
    // 0 -> 1: the first schema. `state` holds the change sequence; its one
    // row is the lock every put takes first.
    R"sql(
CREATE TABLE schema_info(
  application text NOT NULL,
  version integer NOT NULL);
INSERT INTO schema_info VALUES ('vireskill.skill_memory', 0);
CREATE TABLE state(
  id boolean PRIMARY KEY DEFAULT true CHECK (id),
  change_seq bigint NOT NULL);
INSERT INTO state VALUES (true, 0);
CREATE TABLE texts(
  id bigserial PRIMARY KEY,
  digest bytea NOT NULL UNIQUE,
  text text NOT NULL);
CREATE TABLE tasks(
  id text PRIMARY KEY,
  description text NOT NULL DEFAULT '',
  description_text_id bigint REFERENCES texts(id),
  suite text NOT NULL DEFAULT '',
  grp text NOT NULL DEFAULT '',
  metadata_json text NOT NULL DEFAULT '{}');
CREATE TABLE skill_versions(
  id bigserial PRIMARY KEY,
  task_id text NOT NULL REFERENCES tasks(id),
  version integer NOT NULL,
  content_hash text NOT NULL,
  task_description text NOT NULL,
  plan_json text NOT NULL,
  code_json text NOT NULL,
  provenance_json text NOT NULL,
  strategy text NOT NULL DEFAULT '',
  round integer NOT NULL DEFAULT 0,
  training_iteration integer NOT NULL DEFAULT 0,
  created_at timestamptz NOT NULL DEFAULT now(),
  trials integer NOT NULL DEFAULT 0,
  successes integer NOT NULL DEFAULT 0,
  UNIQUE(task_id, version));
CREATE TABLE skill_lines(
  version_id bigint NOT NULL REFERENCES skill_versions(id),
  position integer NOT NULL,
  text_id bigint NOT NULL REFERENCES texts(id),
  PRIMARY KEY(version_id, position));
CREATE TABLE puts(
  seq bigint PRIMARY KEY,
  task_id text NOT NULL,
  iteration integer NOT NULL,
  version_id bigint NOT NULL REFERENCES skill_versions(id),
  writer text NOT NULL DEFAULT '',
  created_at timestamptz NOT NULL DEFAULT now());
CREATE INDEX puts_by_task ON puts(task_id, iteration, seq);
CREATE INDEX puts_by_version ON puts(version_id);
CREATE TABLE trials(
  version_id bigint NOT NULL REFERENCES skill_versions(id),
  trial_key text NOT NULL,
  success boolean NOT NULL,
  PRIMARY KEY(version_id, trial_key));
CREATE TABLE embeddings(
  embedder text NOT NULL,
  text_id bigint NOT NULL REFERENCES texts(id),
  dimension integer NOT NULL,
  vector bytea NOT NULL,
  PRIMARY KEY(embedder, text_id));
CREATE TABLE metadata(
  key text PRIMARY KEY,
  value text NOT NULL);
)sql",
};
constexpr int kMigrationCount = static_cast<int>(sizeof kMigrations / sizeof kMigrations[0]);
static_assert(kMigrationCount == PostgresSkillStore::kSchemaVersion, "one migration per schema version");

// The text digest the `texts` table is unique on (a btree cannot index long texts themselves).
std::string digest_of(const std::string& expr) { return "sha256(convert_to(" + expr + ", 'UTF8'))"; }

long long to_ll(const char* s) {
  long long v = 0;
  if (s) std::from_chars(s, s + std::strlen(s), v);
  return v;
}

// A PostgreSQL array literal of texts: {"a","b \" c"}.
std::string text_array(const std::vector<std::string>& items) {
  std::string out = "{";
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += ',';
    out += '"';
    for (const char c : items[i]) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    out += '"';
  }
  return out + "}";
}

// bytea's hex output form ("\x0a1b...") back to bytes; false when malformed.
bool unhex_bytea(const char* s, std::size_t n, std::string& out) {
  if (n < 2 || s[0] != '\\' || s[1] != 'x' || (n - 2) % 2) return false;
  auto nib = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  out.resize((n - 2) / 2);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = nib(s[2 + 2 * i]), lo = nib(s[3 + 2 * i]);
    if (hi < 0 || lo < 0) return false;
    out[i] = static_cast<char>(hi * 16 + lo);
  }
  return true;
}

std::string hex_bytea(const std::string& bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "\\x";
  out.reserve(2 + bytes.size() * 2);
  for (const unsigned char c : bytes) {
    out += kHex[c >> 4];
    out += kHex[c & 15];
  }
  return out;
}


// A connection string for messages: the password removed from either form.
std::string redact(const std::string& connection) {
  if (connection.empty()) return "the PG* environment";
  std::string s = connection;
  const auto scheme = s.find("://");
  if (scheme != std::string::npos) {
    const auto start = scheme + 3;
    const auto end = s.find_first_of("/?", start);
    const auto at = s.rfind('@', end == std::string::npos ? s.size() : end);
    if (at != std::string::npos && at >= start) {
      const auto colon = s.find(':', start);
      if (colon != std::string::npos && colon < at) s.replace(colon, at - colon, "");
    }
  }
  for (std::size_t p = s.find("password="); p != std::string::npos; p = s.find("password=", p + 1)) {
    const auto v = p + 9;
    const auto e = s.find_first_of("& ", v);
    s.replace(v, (e == std::string::npos ? s.size() : e) - v, "***");
  }
  return s;
}

std::string writer_name() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "?");
  return std::string(host) + ":" + std::to_string(::getpid());
}

// Thrown only inside this file, turned into an Error at each public method.
struct PgError {
  Error error;
  bool connection_lost = false;  // the connection broke: reconnect and retry
  bool transient = false;        // deadlock / serialization failure: retry
};

ErrorCode code_for_sqlstate(const std::string& state) {
  if (state == "25006") return ErrorCode::unsupported;          // read_only_sql_transaction
  if (state == "3D000" || state == "3F000") return ErrorCode::not_found;  // no such database / schema
  if (state.rfind("22", 0) == 0) return ErrorCode::invalid_argument;     // data exceptions (bad UTF-8, NUL)
  if (state == "XX001" || state == "XX002") return ErrorCode::corrupt_data;
  return ErrorCode::io_error;
}

}  // namespace

struct PostgresSkillStore::Impl {
  PostgresStoreOptions options;
  std::string schema;  // lower-cased, as PostgreSQL folds it
  PGconn* conn = nullptr;
  int schema_version = 0;
  std::string where;   // location() without the password
  std::string writer;  // host:pid, recorded with each put
  std::mutex mutex;
  std::unordered_map<std::string, std::string> prepared;  // SQL -> statement name, per connection
  bool connected_once = false;

  ~Impl() {
    if (conn) PQfinish(conn);
  }

  // ---- connection ------------------------------------------------------------

  [[noreturn]] void fail_connect(const std::string& detail) const {
    ErrorCode code = ErrorCode::io_error;
    if (detail.find("does not exist") != std::string::npos && detail.find("database") != std::string::npos)
      code = ErrorCode::not_found;
    throw PgError{make_error(code, "cannot connect to PostgreSQL (" + where + "): " + detail), false, false};
  }

  void connect() {
    if (conn) {
      PQfinish(conn);
      conn = nullptr;
    }
    prepared.clear();
    const std::string timeout = std::to_string(options.connect_timeout_s);
    // Keywords before dbname are defaults the connection string may override.
    const char* keys[] = {"connect_timeout", "fallback_application_name", "dbname", nullptr};
    const char* values[] = {timeout.c_str(), "vireskill", options.connection.c_str(), nullptr};
    conn = PQconnectdbParams(keys, values, 1);
    if (!conn) fail_connect("out of memory");
    if (PQstatus(conn) != CONNECTION_OK) {
      std::string msg = PQerrorMessage(conn);
      while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
      fail_connect(msg);
    }
    PQsetNoticeProcessor(conn, [](void*, const char*) {}, nullptr);  // "already exists, skipping" and the like
    where = std::string("postgresql://") + PQuser(conn) + "@" + (PQhost(conn) ? PQhost(conn) : "") + ":" +
            PQport(conn) + "/" + PQdb(conn) + "?schema=" + schema;
    // Unqualified names mean this memory's tables; the quoting is safe (an identifier).
    exec_plain("SET search_path TO \"" + schema + "\"");
  }

  [[noreturn]] void fail(PGresult* res, const std::string& what) {
    const char* state = res ? PQresultErrorField(res, PG_DIAG_SQLSTATE) : nullptr;
    const std::string sqlstate = state ? state : "";
    std::string msg = res ? PQresultErrorMessage(res) : PQerrorMessage(conn);
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    if (res) PQclear(res);
    // No SQLSTATE: libpq's own error, the server never answered (it went away).
    const bool lost = PQstatus(conn) == CONNECTION_BAD || sqlstate.empty() || sqlstate.rfind("08", 0) == 0 ||
                      sqlstate == "57P01" || sqlstate == "57P02" || sqlstate == "57P03";
    const bool transient = sqlstate == "40001" || sqlstate == "40P01";
    ErrorCode code = lost ? ErrorCode::io_error : code_for_sqlstate(sqlstate);
    throw PgError{make_error(code, what + ": " + msg + (sqlstate.empty() ? "" : " [SQLSTATE " + sqlstate + "]") +
                                       " (" + where + ")"),
                  lost, transient};
  }

  // ---- statements --------------------------------------------------------------

  // A result that clears itself.
  class Rows {
   public:
    explicit Rows(PGresult* r) : r_(r) {}
    Rows(Rows&& o) noexcept : r_(std::exchange(o.r_, nullptr)) {}
    Rows(const Rows&) = delete;
    Rows& operator=(const Rows&) = delete;
    Rows& operator=(Rows&&) = delete;
    ~Rows() {
      if (r_) PQclear(r_);
    }
    [[nodiscard]] int size() const { return PQntuples(r_); }
    [[nodiscard]] bool is_null(int row, int col) const { return PQgetisnull(r_, row, col) != 0; }
    [[nodiscard]] std::string text(int row, int col) const {
      return std::string(PQgetvalue(r_, row, col), static_cast<std::size_t>(PQgetlength(r_, row, col)));
    }
    [[nodiscard]] long long integer(int row, int col) const { return to_ll(PQgetvalue(r_, row, col)); }
    [[nodiscard]] const char* raw(int row, int col, std::size_t& n) const {
      n = static_cast<std::size_t>(PQgetlength(r_, row, col));
      return PQgetvalue(r_, row, col);
    }

   private:
    PGresult* r_;
  };

  void exec_plain(const std::string& sql) {
    PGresult* r = PQexec(conn, sql.c_str());
    const auto st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) fail(r, "SQL failed [" + sql.substr(0, 80) + "]");
    PQclear(r);
  }

  // Runs a statement with text parameters, prepared once per connection.
  Rows query(const std::string& sql, const std::vector<std::string>& params = {}) {
    auto it = prepared.find(sql);
    if (it == prepared.end()) {
      const std::string name = "vsk" + std::to_string(prepared.size());
      PGresult* r = PQprepare(conn, name.c_str(), sql.c_str(), 0, nullptr);
      if (PQresultStatus(r) != PGRES_COMMAND_OK) fail(r, "preparing [" + sql + "]");
      PQclear(r);
      it = prepared.emplace(sql, name).first;
    }
    std::vector<const char*> values;
    values.reserve(params.size());
    for (const auto& p : params) {
      if (p.find('\0') != std::string::npos)  // libpq passes C strings: it would be cut short, silently
        throw PgError{make_error(ErrorCode::invalid_argument,
                                 "a text holds a NUL byte, which PostgreSQL cannot store (" + where + ")")};
      values.push_back(p.c_str());
    }
    PGresult* r = PQexecPrepared(conn, it->second.c_str(), static_cast<int>(params.size()), values.data(), nullptr,
                                 nullptr, 0);
    const auto st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) fail(r, "SQL failed [" + sql + "]");
    return Rows(r);
  }

  // ---- transactions --------------------------------------------------------------

  enum class Tx { single, read, write };

  // Runs `body` (reconnecting first if needed) in a transaction of the given
  // kind, retrying lost connections and transient failures until
  // reconnect_timeout_ms. A failed COMMIT whose outcome is unknown is retried
  // only when `idempotent`.
  template <class F>
  auto run(Tx kind, bool idempotent, F&& body) -> decltype(body()) {
    using R = decltype(body());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options.reconnect_timeout_ms);
    for (int attempt = 0;; ++attempt) {
      bool committing = false;
      try {
        if (!conn || PQstatus(conn) != CONNECTION_OK) {
          const bool again = connected_once;
          try {
            connect();
          } catch (PgError& e) {
            e.connection_lost = again;  // a server that was there comes back (restart): keep trying
            throw;
          }
          connected_once = true;
          if (again) log(LogLevel::info, kLogSource, "reconnected to " + where);
        }
        if (kind == Tx::single) return body();
        exec_plain(kind == Tx::read ? "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"
                                    : "BEGIN ISOLATION LEVEL READ COMMITTED");
        try {
          R r = body();
          bool good = true;  // a body that returns an error value must not commit half its work
          if constexpr (requires { r.ok(); }) good = r.ok();
          committing = good;
          exec_plain(good ? "COMMIT" : "ROLLBACK");
          return r;
        } catch (...) {
          if (conn && PQstatus(conn) == CONNECTION_OK && PQtransactionStatus(conn) != PQTRANS_IDLE)
            PQclear(PQexec(conn, "ROLLBACK"));
          throw;
        }
      } catch (PgError& e) {
        const bool retry = (e.connection_lost || e.transient) && (!committing || idempotent) &&
                           std::chrono::steady_clock::now() < deadline;
        if (!retry) {
          if (e.connection_lost && committing && !idempotent)
            e.error.message = "the connection was lost while committing; the change may or may not be stored: " +
                              e.error.message;
          else if (e.connection_lost)
            e.error.message = "lost the connection to PostgreSQL and could not reconnect within " +
                              std::to_string(options.reconnect_timeout_ms) + " ms: " + e.error.message;
          throw;
        }
        if (e.connection_lost && conn) {
          PQfinish(conn);
          conn = nullptr;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(std::min(500, 10 << std::min(attempt, 5))));
      }
    }
  }

  template <class F>
  auto guarded(F&& f) -> decltype(f()) {
    return md::guarded_call<PgError>(mutex, "PostgreSQL skill store", where, std::forward<F>(f));
  }

  void require_writable() const {
    if (options.read_only)
      throw PgError{make_error(ErrorCode::unsupported, "the skill store was opened read-only (" + where + ")")};
  }

  // ---- rows ------------------------------------------------------------------------

  Skill skill_from_row(const Rows& rows, int row, int first_col) {
    auto s = md::skill_from_columns(rows.text(row, first_col), rows.text(row, first_col + 1),
                                    rows.text(row, first_col + 2), rows.text(row, first_col + 3),
                                    rows.text(row, first_col + 4));
    if (!s) throw PgError{std::move(s).error()};
    return std::move(s).value();
  }

  // Text ids for distinct texts, inserting the missing ones in sorted order
  // (every writer locks `texts` rows in the same order: no deadlock).
  std::map<std::string, long long> text_ids(std::vector<std::string> texts) {
    std::sort(texts.begin(), texts.end());
    texts.erase(std::unique(texts.begin(), texts.end()), texts.end());
    std::map<std::string, long long> out;
    if (texts.empty()) return out;
    const std::string array = text_array(texts);
    query("INSERT INTO texts(digest, text) SELECT " + digest_of("t") +
              ", t FROM unnest($1::text[]) WITH ORDINALITY AS q(t, o) ORDER BY o ON CONFLICT (digest) DO NOTHING",
          {array});
    auto rows = query("SELECT q.t, x.id, x.text = q.t FROM unnest($1::text[]) AS q(t) JOIN texts AS x ON x.digest = " +
                          digest_of("q.t"),
                      {array});
    for (int i = 0; i < rows.size(); ++i) {
      if (rows.text(i, 2) != "t")
        throw PgError{make_error(ErrorCode::corrupt_data, "two stored texts share a SHA-256 digest (" + where + ")")};
      out[rows.text(i, 0)] = rows.integer(i, 1);
    }
    if (out.size() != texts.size())
      throw PgError{make_error(ErrorCode::internal, "a text row vanished inside its transaction")};
    return out;
  }

  SkillVersion version_row(const TaskId& task, const Rows& rows, int row,
                           const std::map<long long, std::vector<int>>& iterations) {
    // columns: id, version, content_hash, provenance_json, trials, successes
    SkillVersion v;
    v.task_id = task;
    v.version = static_cast<int>(rows.integer(row, 1));
    v.content_hash = rows.text(row, 2);
    auto prov = md::skill_from_columns(task, "", "[]", "[]", rows.text(row, 3));
    if (!prov) throw PgError{std::move(prov).error()};
    v.provenance = prov->provenance;
    v.trials = static_cast<int>(rows.integer(row, 4));
    v.successes = static_cast<int>(rows.integer(row, 5));
    if (auto it = iterations.find(rows.integer(row, 0)); it != iterations.end()) v.iterations = it->second;
    return v;
  }

  std::map<long long, std::vector<int>> iterations_of(const std::string& where_sql, const std::string& param) {
    std::map<long long, std::vector<int>> out;
    auto rows = query("SELECT version_id, iteration FROM puts WHERE " + where_sql +
                          " GROUP BY version_id, iteration ORDER BY version_id, iteration",
                      {param});
    for (int i = 0; i < rows.size(); ++i) out[rows.integer(i, 0)].push_back(static_cast<int>(rows.integer(i, 1)));
    return out;
  }

  // ---- opening -----------------------------------------------------------------------

  // The memory's schema version, or -1 when the schema does not exist.
  int read_version() {
    auto ns = query("SELECT 1 FROM pg_namespace WHERE nspname = $1", {schema});
    if (ns.size() == 0) return -1;
    auto info = query("SELECT to_regclass($1) IS NOT NULL", {"\"" + schema + "\".schema_info"});
    if (info.text(0, 0) != "t") {
      auto tables = query("SELECT count(*) FROM pg_tables WHERE schemaname = $1", {schema});
      if (tables.integer(0, 0) > 0)
        throw PgError{make_error(ErrorCode::corrupt_data, "schema '" + schema + "' holds " + tables.text(0, 0) +
                                                              " tables of something else, not a vireskill memory (" +
                                                              where + "); name another with schema=")};
      return 0;
    }
    auto row = query("SELECT application, version FROM schema_info");
    if (row.size() != 1 || row.text(0, 0) != kApplication)
      throw PgError{make_error(ErrorCode::corrupt_data,
                               "schema '" + schema + "' has a schema_info table that is not a vireskill memory's (" +
                                   where + ")")};
    return static_cast<int>(row.integer(0, 1));
  }

  void open() {
    run(Tx::single, false, [] { return 0; });  // connects; a dead server fails here, at once
    const int found = run(Tx::read, true, [&] { return read_version(); });
    if (found > kSchemaVersion)
      throw PgError{make_error(ErrorCode::version_mismatch,
                               "the memory " + where + " was written by a newer vireskill (schema " +
                                   std::to_string(found) + "; this build reads up to " +
                                   std::to_string(kSchemaVersion) +
                                   "); upgrade vireskill or use a copy exported as JSON lines")};
    if (found < 0 && (!options.create_if_missing || options.read_only))
      throw PgError{make_error(ErrorCode::not_found, "no vireskill memory at " + where)};
    if (found < kSchemaVersion) {
      if (options.read_only)
        throw PgError{make_error(ErrorCode::unsupported,
                                 "the memory " + where + " uses schema " + std::to_string(found) +
                                     "; open it read-write once to migrate it to schema " +
                                     std::to_string(kSchemaVersion))};
      run(Tx::write, true, [&] {
        // Another process may be creating or migrating the same memory: one at a time.
        query("SELECT pg_advisory_xact_lock(hashtext($1))", {"vireskill.migrate:" + schema});
        exec_plain("CREATE SCHEMA IF NOT EXISTS \"" + schema + "\"");
        exec_plain("SET search_path TO \"" + schema + "\"");
        for (int v = std::max(0, read_version()); v < kSchemaVersion; ++v) {
          exec_plain(kMigrations[v]);
          query("UPDATE schema_info SET version = $1", {std::to_string(v + 1)});
          log(LogLevel::info, kLogSource, "migrated " + where + " to schema " + std::to_string(v + 1));
        }
        return 0;
      });
    }
    schema_version = run(Tx::read, true, [&] { return read_version(); });
  }
};

PostgresSkillStore::PostgresSkillStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PostgresSkillStore::~PostgresSkillStore() = default;

int PostgresSkillStore::schema_version() const noexcept { return impl_->schema_version; }
std::string PostgresSkillStore::location() const { return impl_->where; }
const std::string& PostgresSkillStore::schema() const noexcept { return impl_->schema; }

Result<std::unique_ptr<PostgresSkillStore>> PostgresSkillStore::open(const PostgresStoreOptions& options) {
  if (!md::is_plain_identifier(options.schema))
    return make_error(ErrorCode::invalid_argument,
                      "schema '" + options.schema +
                          "' is not a plain identifier (letters, digits, '_', at most 63 bytes, not starting with a "
                          "digit)");
  if (options.connect_timeout_s < 1) return make_error(ErrorCode::invalid_argument, "connect_timeout_s must be >= 1");
  if (options.reconnect_timeout_ms < 0)
    return make_error(ErrorCode::invalid_argument, "reconnect_timeout_ms must be >= 0");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->schema = ascii_lower(options.schema);
  impl->writer = writer_name();
  impl->where = redact(options.connection) + " schema " + impl->schema;
  Impl& d = *impl;
  auto opened = d.guarded([&]() -> Result<void> {
    d.open();
    return ok();
  });
  if (!opened) return std::move(opened).error();
  return std::unique_ptr<PostgresSkillStore>(new PostgresSkillStore(std::move(impl)));
}

Result<SkillVersion> PostgresSkillStore::do_put(const Skill& skill, int iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<SkillVersion> {
    d.require_writable();
    const auto [plan_json, code_json, provenance_json, hash] = md::skill_columns(skill);
    // Idempotent: after an unanswered COMMIT, putting the same content at the
    // same iteration again records nothing new (the version is reused).
    return d.run(Impl::Tx::write, true, [&]() -> Result<SkillVersion> {
      const std::string seq = d.query("UPDATE state SET change_seq = change_seq + 1 RETURNING change_seq").text(0, 0);
      const std::string it = std::to_string(iteration);
      {
        auto last = d.query("SELECT max(iteration) FROM puts WHERE task_id = $1", {skill.task_id});
        if (!last.is_null(0, 0) && last.integer(0, 0) > iteration)
          return make_error(ErrorCode::out_of_range, "task '" + skill.task_id + "' already has iteration " +
                                                         last.text(0, 0) + "; cannot store iteration " + it);
      }
      std::vector<std::string> texts;
      for (const auto& st : skill.plan.steps) texts.push_back(st.instruction);
      if (!skill.task_description.empty()) texts.push_back(skill.task_description);
      const auto ids = d.text_ids(texts);
      // The task row: keep an existing description if this skill has none.
      if (!skill.task_description.empty())
        d.query("INSERT INTO tasks(id, description, description_text_id) VALUES ($1, $2, $3) "
                "ON CONFLICT (id) DO UPDATE SET description = excluded.description, "
                "description_text_id = excluded.description_text_id",
                {skill.task_id, skill.task_description, std::to_string(ids.at(skill.task_description))});
      else
        d.query("INSERT INTO tasks(id) VALUES ($1) ON CONFLICT (id) DO NOTHING", {skill.task_id});
      std::string version_id;
      int version = 0;
      bool reuse = false;
      {
        auto latest = d.query(
            "SELECT id, version, content_hash, plan_json, code_json FROM skill_versions WHERE task_id = $1 "
            "ORDER BY version DESC LIMIT 1",
            {skill.task_id});
        if (latest.size() > 0) {
          version_id = latest.text(0, 0);
          version = static_cast<int>(latest.integer(0, 1));
          // The content itself, not only the hash: a collision must never drop a skill.
          reuse = latest.text(0, 2) == hash && latest.text(0, 3) == plan_json && latest.text(0, 4) == code_json;
        }
      }
      if (!reuse) {
        ++version;
        version_id = d.query(
                          "INSERT INTO skill_versions(task_id, version, content_hash, task_description, plan_json, "
                          "code_json, provenance_json, strategy, round, training_iteration) "
                          "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10) RETURNING id",
                          {skill.task_id, std::to_string(version), hash, skill.task_description, plan_json, code_json,
                           provenance_json, skill.provenance.strategy, std::to_string(skill.provenance.round), it})
                         .text(0, 0);
        if (!skill.plan.steps.empty()) {
          std::vector<std::string> line_ids;
          for (const auto& st : skill.plan.steps) line_ids.push_back(std::to_string(ids.at(st.instruction)));
          d.query("INSERT INTO skill_lines(version_id, position, text_id) "
                  "SELECT $1, o - 1, t FROM unnest($2::bigint[]) WITH ORDINALITY AS q(t, o)",
                  {version_id, text_array(line_ids)});
        }
      }
      d.query("INSERT INTO puts(seq, task_id, iteration, version_id, writer) VALUES ($1, $2, $3, $4, $5)",
              {seq, skill.task_id, it, version_id, d.writer});
      auto row = d.query(
          "SELECT id, version, content_hash, provenance_json, trials, successes FROM skill_versions WHERE id = $1",
          {version_id});
      if (row.size() == 0) return make_error(ErrorCode::internal, "stored version vanished inside its transaction");
      return d.version_row(skill.task_id, row, 0, d.iterations_of("version_id = $1", version_id));
    });
  });
}

Result<std::optional<Skill>> PostgresSkillStore::do_get(const TaskId& task, std::optional<int> as_of_iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<Skill>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::optional<Skill>> {
      auto rows = d.query(
          "SELECT v.task_id, v.task_description, v.plan_json, v.code_json, v.provenance_json "
          "FROM puts AS p JOIN skill_versions AS v ON v.id = p.version_id "
          "WHERE p.task_id = $1 AND p.iteration <= $2 ORDER BY p.seq DESC LIMIT 1",
          {task, std::to_string(as_of_iteration ? *as_of_iteration : INT_MAX)});
      if (rows.size() == 0) return std::optional<Skill>{};
      return std::optional<Skill>(d.skill_from_row(rows, 0, 0));
    });
  });
}

Result<std::vector<Skill>> PostgresSkillStore::do_snapshot(std::optional<int> as_of_iteration) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<Skill>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::vector<Skill>> {
      // Byte order of task ids (COLLATE "C"), as SQLite and the in-memory store sort them.
      auto rows = d.query(
          "SELECT v.task_id, v.task_description, v.plan_json, v.code_json, v.provenance_json "
          "FROM (SELECT DISTINCT ON (task_id) version_id FROM puts WHERE iteration <= $1 ORDER BY task_id, seq DESC) "
          "AS latest JOIN skill_versions AS v ON v.id = latest.version_id ORDER BY v.task_id COLLATE \"C\"",
          {std::to_string(as_of_iteration ? *as_of_iteration : INT_MAX)});
      std::vector<Skill> out;
      out.reserve(static_cast<std::size_t>(rows.size()));
      for (int i = 0; i < rows.size(); ++i) out.push_back(d.skill_from_row(rows, i, 0));
      return out;
    });
  });
}

Result<std::vector<SkillVersion>> PostgresSkillStore::do_history(const TaskId& task) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<SkillVersion>> {
    return d.run(Impl::Tx::read, true, [&]() -> Result<std::vector<SkillVersion>> {
      auto rows = d.query(
          "SELECT id, version, content_hash, provenance_json, trials, successes FROM skill_versions "
          "WHERE task_id = $1 ORDER BY version",
          {task});
      std::vector<SkillVersion> out;
      if (rows.size() == 0) return out;
      const auto iterations = d.iterations_of("task_id = $1", task);
      for (int i = 0; i < rows.size(); ++i) out.push_back(d.version_row(task, rows, i, iterations));
      return out;
    });
  });
}

Result<void> PostgresSkillStore::do_record_trial(const TaskId& task, int version, bool success,
                                                 const std::string& trial_key) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    const std::string v = std::to_string(version);
    const std::string s = success ? "1" : "0";
    auto missing = [&] {
      return make_error(ErrorCode::not_found, "task '" + task + "' has no skill version " + v);
    };
    // A keyed trial is idempotent (its key row decides), so an unanswered
    // COMMIT may be retried; an unkeyed one may not.
    return d.run(Impl::Tx::write, !trial_key.empty(), [&]() -> Result<void> {
      if (!trial_key.empty()) {
        auto id = d.query("SELECT id FROM skill_versions WHERE task_id = $1 AND version = $2", {task, v});
        if (id.size() == 0) return missing();
        auto inserted = d.query(
            "INSERT INTO trials(version_id, trial_key, success) VALUES ($1, $2, $3::int::boolean) "
            "ON CONFLICT DO NOTHING RETURNING 1",
            {id.text(0, 0), trial_key, s});
        if (inserted.size() == 0) return ok();  // this trial was counted before
      }
      auto updated = d.query(
          "UPDATE skill_versions SET trials = trials + 1, successes = successes + $3 "
          "WHERE task_id = $1 AND version = $2 RETURNING 1",
          {task, v, s});
      if (updated.size() == 0) return missing();
      return ok();
    });
  });
}

Result<std::vector<TaskId>> PostgresSkillStore::do_tasks() {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<TaskId>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::vector<TaskId>> {
      auto rows = d.query("SELECT task_id FROM skill_versions GROUP BY task_id ORDER BY task_id COLLATE \"C\"");
      std::vector<TaskId> out;
      for (int i = 0; i < rows.size(); ++i) out.push_back(rows.text(i, 0));
      return out;
    });
  });
}

Result<StoreChanges> PostgresSkillStore::changes_since(std::uint64_t after) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<StoreChanges> {
    return d.run(Impl::Tx::read, true, [&]() -> Result<StoreChanges> {
      StoreChanges out;
      out.sequence = static_cast<std::uint64_t>(d.query("SELECT change_seq FROM state").integer(0, 0));
      if (out.sequence <= after) return out;
      auto rows = d.query(
          "SELECT task_id FROM puts WHERE seq > $1 GROUP BY task_id ORDER BY task_id COLLATE \"C\"",
          {std::to_string(std::min<std::uint64_t>(after, LLONG_MAX))});
      for (int i = 0; i < rows.size(); ++i) out.tasks.push_back(rows.text(i, 0));
      return out;
    });
  });
}

Result<void> PostgresSkillStore::put_task(const Task& task) {
  if (task.id.empty()) return make_error(ErrorCode::invalid_argument, "task has an empty id");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.run(Impl::Tx::write, true, [&]() -> Result<void> {
      const auto ids = d.text_ids({task.description});
      d.query("INSERT INTO tasks(id, description, description_text_id, suite, grp, metadata_json) "
              "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (id) DO UPDATE SET description = excluded.description, "
              "description_text_id = excluded.description_text_id, suite = excluded.suite, grp = excluded.grp, "
              "metadata_json = excluded.metadata_json",
              {task.id, task.description, std::to_string(ids.at(task.description)), task.suite, task.group,
               md::metadata_to_json(task.metadata)});
      return ok();
    });
  });
}

Result<std::optional<Task>> PostgresSkillStore::task(const TaskId& id) {
  if (id.empty()) return make_error(ErrorCode::invalid_argument, "empty task id");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<Task>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::optional<Task>> {
      auto rows = d.query("SELECT description, suite, grp, metadata_json FROM tasks WHERE id = $1", {id});
      if (rows.size() == 0) return std::optional<Task>{};
      Task t;
      t.id = id;
      t.description = rows.text(0, 0);
      t.suite = rows.text(0, 1);
      t.group = rows.text(0, 2);
      auto metadata = md::metadata_from_json(id, rows.text(0, 3));
      if (!metadata) return std::move(metadata).error();
      t.metadata = std::move(metadata).value();
      return std::optional<Task>(std::move(t));
    });
  });
}

Result<void> PostgresSkillStore::set_metadata(const std::string& key, const std::string& value) {
  if (key.empty()) return make_error(ErrorCode::invalid_argument, "empty metadata key");
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.run(Impl::Tx::single, true, [&]() -> Result<void> {
      d.query("INSERT INTO metadata(key, value) VALUES ($1, $2) ON CONFLICT (key) DO UPDATE SET value = excluded.value",
              {key, value});
      return ok();
    });
  });
}

Result<std::optional<std::string>> PostgresSkillStore::metadata(const std::string& key) {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::optional<std::string>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::optional<std::string>> {
      auto rows = d.query("SELECT value FROM metadata WHERE key = $1", {key});
      if (rows.size() == 0) return std::optional<std::string>{};
      return std::optional<std::string>(rows.text(0, 0));
    });
  });
}

namespace {
constexpr std::size_t kBatch = 4096;  // texts per array parameter: bounded messages
}

Result<std::vector<std::optional<Embedding>>> PostgresSkillStore::load_embeddings(const std::string& embedder,
                                                                                  int dimension,
                                                                                  std::span<const std::string> texts) {
  if (auto r = md::check_embedder(embedder, dimension); !r) return std::move(r).error();
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<std::optional<Embedding>>> {
    return d.run(Impl::Tx::read, true, [&]() -> Result<std::vector<std::optional<Embedding>>> {
      std::vector<std::optional<Embedding>> out(texts.size());
      std::string bytes;
      for (std::size_t b = 0; b < texts.size(); b += kBatch) {
        const std::size_t e = std::min(texts.size(), b + kBatch);
        auto rows = d.query("SELECT q.o, e.dimension, e.vector FROM unnest($1::text[]) WITH ORDINALITY AS q(t, o) "
                            "JOIN texts AS x ON x.digest = " + digest_of("q.t") +
                                " JOIN embeddings AS e ON e.text_id = x.id AND e.embedder = $2",
                            {text_array(std::vector<std::string>(texts.begin() + static_cast<std::ptrdiff_t>(b),
                                                                 texts.begin() + static_cast<std::ptrdiff_t>(e))),
                             embedder});
        for (int r = 0; r < rows.size(); ++r) {
          const std::size_t i = b + static_cast<std::size_t>(rows.integer(r, 0) - 1);
          const long long dim = rows.integer(r, 1);
          if (dim != dimension) return md::stored_dimension_differs(embedder, dim, dimension, false);
          std::size_t n = 0;
          const char* hex = rows.raw(r, 2, n);
          if (i >= e || !unhex_bytea(hex, n, bytes) || bytes.size() != static_cast<std::size_t>(dim) * 4)
            return make_error(ErrorCode::corrupt_data, "a stored embedding of '" + embedder + "' has " +
                                                           std::to_string(bytes.size()) + " bytes, expected " +
                                                           std::to_string(dim * 4));
          out[i] = md::unpack_vector(bytes.data(), static_cast<std::size_t>(dim));
        }
      }
      return out;
    });
  });
}

Result<void> PostgresSkillStore::save_embeddings(const std::string& embedder, int dimension,
                                                 std::span<const std::string> texts,
                                                 std::span<const Embedding> vectors) {
  if (auto r = md::check_vectors(embedder, dimension, texts, vectors); !r) return r;
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<void> {
    d.require_writable();
    return d.run(Impl::Tx::write, true, [&]() -> Result<void> {
      {
        auto rows = d.query("SELECT dimension FROM embeddings WHERE embedder = $1 LIMIT 1", {embedder});
        if (rows.size() > 0 && rows.integer(0, 0) != dimension)
          return md::stored_dimension_differs(embedder, rows.integer(0, 0), dimension, true);
      }
      // One row per text (the last vector given wins), rows locked in text order.
      std::map<std::string, const Embedding*> latest;
      for (std::size_t i = 0; i < texts.size(); ++i) latest[texts[i]] = &vectors[i];
      std::vector<std::string> all;
      for (const auto& [t, v] : latest) all.push_back(t);
      for (std::size_t b = 0; b < all.size(); b += kBatch) {
        const std::size_t e = std::min(all.size(), b + kBatch);
        const auto ids = d.text_ids(std::vector<std::string>(all.begin() + static_cast<std::ptrdiff_t>(b),
                                                             all.begin() + static_cast<std::ptrdiff_t>(e)));
        std::vector<std::string> id_list, blobs;
        for (std::size_t i = b; i < e; ++i) {
          id_list.push_back(std::to_string(ids.at(all[i])));
          blobs.push_back(hex_bytea(md::pack_vector(*latest[all[i]])));
        }
        d.query("INSERT INTO embeddings(embedder, text_id, dimension, vector) "
                "SELECT $1, i, $2, v FROM unnest($3::bigint[], $4::bytea[]) AS q(i, v) "
                "ON CONFLICT (embedder, text_id) DO UPDATE SET dimension = excluded.dimension, vector = excluded.vector",
                {embedder, std::to_string(dimension), text_array(id_list), text_array(blobs)});
      }
      return ok();
    });
  });
}

Result<std::vector<std::string>> PostgresSkillStore::embedders() {
  Impl& d = *impl_;
  return d.guarded([&]() -> Result<std::vector<std::string>> {
    return d.run(Impl::Tx::single, true, [&]() -> Result<std::vector<std::string>> {
      auto rows = d.query("SELECT embedder FROM embeddings GROUP BY embedder ORDER BY embedder COLLATE \"C\"");
      std::vector<std::string> out;
      for (int i = 0; i < rows.size(); ++i) out.push_back(rows.text(i, 0));
      return out;
    });
  });
}

}  // namespace vireskill
