// PostgresSkillStore: libpq, one connection per store, one schema per memory.
// Puts serialise on the memory's `state` row (see the header for why);
// lost connections are re-established and the operation retried.
#include "vireskill/memory/postgres_skill_store.hpp"

#include <libpq-fe.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "memory/sql_driver.hpp"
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

std::string this_writer() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "?");
  return std::string(host) + ":" + std::to_string(::getpid());
}

// Thrown only inside the store, turned into an Error at each public method.
struct PgError : md::SqlError {
  bool connection_lost = false;  // the connection broke: reconnect and retry
  bool transient = false;        // deadlock / serialization failure: retry
};

[[noreturn]] void throw_pg(ErrorCode code, std::string message, bool lost = false, bool transient = false) {
  PgError e;
  e.error = make_error(code, std::move(message));
  e.connection_lost = lost;
  e.transient = transient;
  throw e;
}

ErrorCode code_for_sqlstate(const std::string& state) {
  if (state == "25006") return ErrorCode::unsupported;          // read_only_sql_transaction
  if (state == "3D000" || state == "3F000") return ErrorCode::not_found;  // no such database / schema
  if (state.rfind("22", 0) == 0) return ErrorCode::invalid_argument;     // data exceptions (bad UTF-8, NUL)
  if (state == "XX001" || state == "XX002") return ErrorCode::corrupt_data;
  return ErrorCode::io_error;
}

// The number of parameters a statement names: its largest $N.
std::size_t parameter_count(const std::string& sql) {
  std::size_t most = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    if (sql[i] != '$') continue;
    std::size_t n = 0, j = i + 1;
    for (; j < sql.size() && sql[j] >= '0' && sql[j] <= '9'; ++j) n = n * 10 + static_cast<std::size_t>(sql[j] - '0');
    most = std::max(most, n);
    i = j - 1;
  }
  return most;
}

constexpr Oid kByteaOid = 17;  // pg_type.oid of bytea: read back as raw bytes

// One libpq connection: the driver of the relational core.
class PgDriver final : public md::SqlDriver {
 public:
  using md::SqlDriver::query;
  PostgresStoreOptions options;
  std::string schema;  // lower-cased, as PostgreSQL folds it
  PGconn* conn = nullptr;
  int version = 0;
  std::string where;        // location() without the password
  std::string writer_name;  // host:pid, recorded with each put
  struct Prepared {
    std::string name;
    std::size_t parameters = 0;
  };
  std::unordered_map<std::string, Prepared> prepared;  // SQL -> statement, per connection
  bool connected_once = false;

  ~PgDriver() override {
    if (conn) PQfinish(conn);
  }

  // ---- connection ------------------------------------------------------------

  [[noreturn]] void fail_connect(const std::string& detail) const {
    ErrorCode code = ErrorCode::io_error;
    if (detail.find("does not exist") != std::string::npos && detail.find("database") != std::string::npos)
      code = ErrorCode::not_found;
    throw_pg(code, "cannot connect to PostgreSQL (" + where + "): " + detail);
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
    const ErrorCode code = lost ? ErrorCode::io_error : code_for_sqlstate(sqlstate);
    throw_pg(code, what + ": " + msg + (sqlstate.empty() ? "" : " [SQLSTATE " + sqlstate + "]") + " (" + where + ")",
             lost, transient);
  }

  // ---- statements --------------------------------------------------------------

  void exec_plain(const std::string& sql) {
    PGresult* r = PQexec(conn, sql.c_str());
    const auto st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) fail(r, "SQL failed [" + sql.substr(0, 80) + "]");
    PQclear(r);
  }

  // A statement with text parameters (bytea as its hex form), prepared once
  // per connection; only the parameters it names are sent.
  md::SqlRows query(const std::string& sql, std::span<const md::SqlValue> params) override {
    auto it = prepared.find(sql);
    if (it == prepared.end()) {
      Prepared p{"vsk" + std::to_string(prepared.size()), parameter_count(sql)};
      PGresult* r = PQprepare(conn, p.name.c_str(), sql.c_str(), 0, nullptr);
      if (PQresultStatus(r) != PGRES_COMMAND_OK) fail(r, "preparing [" + sql + "]");
      PQclear(r);
      it = prepared.emplace(sql, std::move(p)).first;
    }
    const std::size_t count = it->second.parameters;
    if (count > params.size())
      throw_pg(ErrorCode::internal, "statement names $" + std::to_string(count) + " but has " +
                                        std::to_string(params.size()) + " values [" + sql + "]");
    std::vector<std::string> texts(count);
    std::vector<const char*> values(count);
    for (std::size_t i = 0; i < count; ++i) {
      if (const auto* x = std::get_if<long long>(&params[i])) texts[i] = std::to_string(*x);
      else if (const auto* s = std::get_if<std::string>(&params[i])) texts[i] = *s;
      else texts[i] = hex_bytea(std::get<md::SqlBlob>(params[i]).bytes);
      if (texts[i].find('\0') != std::string::npos)  // libpq passes C strings: it would be cut short, silently
        throw_pg(ErrorCode::invalid_argument, "a text holds a NUL byte, which PostgreSQL cannot store (" + where + ")");
      values[i] = texts[i].c_str();
    }
    PGresult* r = PQexecPrepared(conn, it->second.name.c_str(), static_cast<int>(count), values.data(), nullptr,
                                 nullptr, 0);
    const auto st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) fail(r, "SQL failed [" + sql + "]");
    md::SqlRows rows;
    const int columns = PQnfields(r);
    std::string bytes;
    for (int row = 0; row < PQntuples(r); ++row) {
      std::vector<std::optional<std::string>> cells(static_cast<std::size_t>(columns));
      for (int c = 0; c < columns; ++c) {
        if (PQgetisnull(r, row, c)) continue;
        const char* v = PQgetvalue(r, row, c);
        const auto n = static_cast<std::size_t>(PQgetlength(r, row, c));
        if (PQftype(r, c) != kByteaOid) {
          cells[static_cast<std::size_t>(c)] = std::string(v, n);
        } else if (unhex_bytea(v, n, bytes)) {
          cells[static_cast<std::size_t>(c)] = bytes;
        } else {
          PQclear(r);
          throw_pg(ErrorCode::corrupt_data, "a stored bytea value is not in hex form (" + where + ")");
        }
      }
      rows.add_row(std::move(cells));
    }
    PQclear(r);
    return rows;
  }

  // ---- transactions --------------------------------------------------------------

  // Runs `body` (reconnecting first if needed) in a transaction of the given
  // kind, retrying lost connections and transient failures until
  // reconnect_timeout_ms. A failed COMMIT whose outcome is unknown is retried
  // only when `idempotent`.
  void transaction(md::SqlTransaction kind, bool idempotent, const std::function<bool()>& body) override {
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
        if (kind == md::SqlTransaction::single) {
          body();
          return;
        }
        exec_plain(kind == md::SqlTransaction::read ? "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY"
                                                    : "BEGIN ISOLATION LEVEL READ COMMITTED");
        try {
          const bool good = body();
          committing = good;
          exec_plain(good ? "COMMIT" : "ROLLBACK");
          return;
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
  int run_int(md::SqlTransaction kind, F&& f) {
    int out = 0;
    transaction(kind, true, [&] {
      out = f();
      return true;
    });
    return out;
  }

  // ---- the dialect ---------------------------------------------------------------

  // The state row: its lock serialises puts across every process and host.
  long long take_change_sequence() override {
    return query("UPDATE state SET change_seq = change_seq + 1 RETURNING change_seq", {}).integer(0, 0);
  }
  long long change_sequence() override { return query("SELECT change_seq FROM state", {}).integer(0, 0); }

  // `texts` is unique on the text's digest (a btree cannot index long texts);
  // missing ones are inserted in sorted order (every writer locks `texts`
  // rows in the same order: no deadlock).
  std::map<std::string, long long> text_ids(const std::vector<std::string>& texts, bool insert) override {
    std::map<std::string, long long> out;
    if (texts.empty()) return out;
    const std::string array = text_array(texts);
    if (insert)
      query("INSERT INTO texts(digest, text) SELECT " + digest_of("t") +
                ", t FROM unnest($1::text[]) WITH ORDINALITY AS q(t, o) ORDER BY o ON CONFLICT (digest) DO NOTHING",
            {array});
    auto rows = query("SELECT q.t, x.id, x.text = q.t FROM unnest($1::text[]) AS q(t) JOIN texts AS x ON x.digest = " +
                          digest_of("q.t"),
                      {array});
    for (int i = 0; i < rows.size(); ++i) {
      if (rows.text(i, 2) != "t")
        throw_pg(ErrorCode::corrupt_data, "two stored texts share a SHA-256 digest (" + where + ")");
      out[rows.text(i, 0)] = rows.integer(i, 1);
    }
    if (insert && out.size() != texts.size())
      throw_pg(ErrorCode::internal, "a text row vanished inside its transaction");
    return out;
  }
  std::string id_in(const std::string& column, int param) const override {
    return column + " = ANY($" + std::to_string(param) + "::bigint[])";
  }
  md::SqlValue id_list(const std::vector<long long>& ids) const override {
    std::string out = "{";
    for (std::size_t i = 0; i < ids.size(); ++i) out += (i ? "," : "") + std::to_string(ids[i]);
    return out + "}";
  }
  // Byte order of task ids, as SQLite and the in-memory store sort them.
  const char* byte_order() const override { return " COLLATE \"C\""; }
  std::pair<std::string, std::string> version_created() const override { return {}; }  // created_at DEFAULT now()
  std::pair<std::string, std::string> put_writer() const override { return {", writer", ", $5"}; }
  std::string writer() const override { return writer_name; }

  std::string location() const override { return where; }
  bool read_only() const override { return options.read_only; }
  int schema_version() const override { return version; }
  const char* store_name() const override { return "PostgreSQL skill store"; }

  // ---- opening -----------------------------------------------------------------------

  // The memory's schema version, or -1 when the schema does not exist.
  int read_version() {
    if (query("SELECT 1 FROM pg_namespace WHERE nspname = $1", {schema}).empty()) return -1;
    auto info = query("SELECT to_regclass($1) IS NOT NULL", {"\"" + schema + "\".schema_info"});
    if (info.text(0, 0) != "t") {
      auto tables = query("SELECT count(*) FROM pg_tables WHERE schemaname = $1", {schema});
      if (tables.integer(0, 0) > 0)
        throw_pg(ErrorCode::corrupt_data, "schema '" + schema + "' holds " + tables.text(0, 0) +
                                              " tables of something else, not a vireskill memory (" + where +
                                              "); name another with schema=");
      return 0;
    }
    auto row = query("SELECT application, version FROM schema_info", {});
    if (row.size() != 1 || row.text(0, 0) != kApplication)
      throw_pg(ErrorCode::corrupt_data,
               "schema '" + schema + "' has a schema_info table that is not a vireskill memory's (" + where + ")");
    return static_cast<int>(row.integer(0, 1));
  }

  void open() {
    run_int(md::SqlTransaction::single, [] { return 0; });  // connects; a dead server fails here, at once
    const int found = run_int(md::SqlTransaction::read, [&] { return read_version(); });
    if (found > PostgresSkillStore::kSchemaVersion)
      throw_pg(ErrorCode::version_mismatch, "the memory " + where + " was written by a newer vireskill (schema " +
                                                std::to_string(found) + "; this build reads up to " +
                                                std::to_string(PostgresSkillStore::kSchemaVersion) +
                                                "); upgrade vireskill or use a copy exported as JSON lines");
    if (found < 0 && (!options.create_if_missing || options.read_only))
      throw_pg(ErrorCode::not_found, "no vireskill memory at " + where);
    if (found < PostgresSkillStore::kSchemaVersion) {
      if (options.read_only)
        throw_pg(ErrorCode::unsupported, "the memory " + where + " uses schema " + std::to_string(found) +
                                             "; open it read-write once to migrate it to schema " +
                                             std::to_string(PostgresSkillStore::kSchemaVersion));
      run_int(md::SqlTransaction::write, [&] {
        // Another process may be creating or migrating the same memory: one at a time.
        query("SELECT pg_advisory_xact_lock(hashtext($1))", {"vireskill.migrate:" + schema});
        exec_plain("CREATE SCHEMA IF NOT EXISTS \"" + schema + "\"");
        exec_plain("SET search_path TO \"" + schema + "\"");
        for (int v = std::max(0, read_version()); v < PostgresSkillStore::kSchemaVersion; ++v) {
          exec_plain(kMigrations[v]);
          query("UPDATE schema_info SET version = $1", {static_cast<long long>(v + 1)});
          log(LogLevel::info, kLogSource, "migrated " + where + " to schema " + std::to_string(v + 1));
        }
        return 0;
      });
    }
    version = run_int(md::SqlTransaction::read, [&] { return read_version(); });
  }
};

}  // namespace

PostgresSkillStore::PostgresSkillStore(std::unique_ptr<md::SqlDriver> driver)
    : RelationalSkillMemory(std::move(driver)) {}
PostgresSkillStore::~PostgresSkillStore() = default;

const std::string& PostgresSkillStore::schema() const noexcept {
  return static_cast<const PgDriver&>(driver()).schema;
}

Result<std::unique_ptr<PostgresSkillStore>> PostgresSkillStore::open(const PostgresStoreOptions& options) {
  if (!md::is_plain_identifier(options.schema))
    return make_error(ErrorCode::invalid_argument,
                      "schema '" + options.schema +
                          "' is not a plain identifier (letters, digits, '_', at most 63 bytes, not starting with a "
                          "digit)");
  if (options.connect_timeout_s < 1) return make_error(ErrorCode::invalid_argument, "connect_timeout_s must be >= 1");
  if (options.reconnect_timeout_ms < 0)
    return make_error(ErrorCode::invalid_argument, "reconnect_timeout_ms must be >= 0");
  auto driver = std::make_unique<PgDriver>();
  driver->options = options;
  driver->schema = ascii_lower(options.schema);
  driver->writer_name = this_writer();
  driver->where = redact(options.connection) + " schema " + driver->schema;
  PgDriver& d = *driver;
  auto opened = md::store_call("PostgreSQL skill store", d.where, [&]() -> Result<void> {
    d.open();
    return ok();
  });
  if (!opened) return std::move(opened).error();
  return std::unique_ptr<PostgresSkillStore>(new PostgresSkillStore(std::move(driver)));
}

}  // namespace vireskill
