// Store locators: a SQLite path or a PostgreSQL URI, opened behind SkillMemory.
#include "vireskill/memory/skill_memory.hpp"

#include "memory/store_rows.hpp"
#include "vireskill/memory/postgres_skill_store.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

namespace vireskill {
namespace {

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

Result<StoreLocator> parse_store_locator(const std::string& locator) {
  if (locator.empty()) return make_error(ErrorCode::invalid_argument, "the skill store locator is empty");
  StoreLocator out;
  if (starts_with(locator, "postgresql://") || starts_with(locator, "postgres://")) {
    out.kind = StoreLocator::Kind::postgresql;
    const auto q = locator.find('?');
    out.connection = locator.substr(0, q);
    if (q == std::string::npos) return out;
    // Keep libpq's parameters in order; take out our own.
    std::string kept;
    std::size_t b = q + 1;
    while (b <= locator.size()) {
      const auto e = std::min(locator.find('&', b), locator.size());
      const std::string param = locator.substr(b, e - b);
      if (starts_with(param, "schema=")) {
        out.schema = param.substr(7);
        if (!memory_detail::is_plain_identifier(out.schema))
          return make_error(ErrorCode::invalid_argument,
                            "schema '" + out.schema +
                                "' in the store URL is not a plain identifier (letters, digits, '_', at most 63 "
                                "bytes, not starting with a digit)");
      } else if (!param.empty()) {
        kept += (kept.empty() ? "?" : "&") + param;
      }
      b = e + 1;
    }
    out.connection += kept;
    return out;
  }
  out.kind = StoreLocator::Kind::sqlite;
  out.path = starts_with(locator, "sqlite:") ? locator.substr(7) : locator;
  if (out.path.empty()) return make_error(ErrorCode::invalid_argument, "'sqlite:' names no file");
  return out;
}

std::string to_string(const StoreLocator& locator) {
  if (locator.kind == StoreLocator::Kind::sqlite) return locator.path;
  if (locator.schema.empty()) return locator.connection;
  return locator.connection + (locator.connection.find('?') == std::string::npos ? "?" : "&") +
         "schema=" + locator.schema;
}

Result<std::unique_ptr<SkillMemory>> open_skill_memory(const std::string& locator, const SkillMemoryOptions& options) {
  auto parsed = parse_store_locator(locator);
  if (!parsed) return std::move(parsed).error();
  if (parsed->kind == StoreLocator::Kind::postgresql) {
    PostgresStoreOptions o;
    o.connection = parsed->connection;
    if (!parsed->schema.empty()) o.schema = parsed->schema;
    o.create_if_missing = options.create_if_missing;
    o.read_only = options.read_only;
    auto s = PostgresSkillStore::open(o);
    if (!s) return std::move(s).error();
    return std::unique_ptr<SkillMemory>(std::move(*s));
  }
  SqliteStoreOptions o;
  o.path = parsed->path;
  o.create_if_missing = options.create_if_missing;
  o.read_only = options.read_only;
  auto s = SqliteSkillStore::open(o);
  if (!s) return std::move(s).error();
  return std::unique_ptr<SkillMemory>(std::move(*s));
}

// ---- the public methods' argument checks (NVI) ----------------------------------

Result<void> SkillMemory::put_task(const Task& task) {
  if (task.id.empty()) return make_error(ErrorCode::invalid_argument, "task has an empty id");
  return do_put_task(task);
}

Result<std::optional<Task>> SkillMemory::task(const TaskId& id) {
  if (id.empty()) return make_error(ErrorCode::invalid_argument, "empty task id");
  return do_task(id);
}

Result<void> SkillMemory::set_metadata(const std::string& key, const std::string& value) {
  if (key.empty()) return make_error(ErrorCode::invalid_argument, "empty metadata key");
  return do_set_metadata(key, value);
}

Result<std::optional<std::string>> SkillMemory::metadata(const std::string& key) { return do_metadata(key); }

Result<std::vector<std::optional<Embedding>>> EmbeddingCache::load_embeddings(const std::string& embedder,
                                                                              int dimension,
                                                                              std::span<const std::string> texts) {
  if (auto r = memory_detail::check_embedder(embedder, dimension); !r) return std::move(r).error();
  return do_load_embeddings(embedder, dimension, texts);
}

Result<void> EmbeddingCache::save_embeddings(const std::string& embedder, int dimension,
                                             std::span<const std::string> texts, std::span<const Embedding> vectors) {
  if (auto r = memory_detail::check_vectors(embedder, dimension, texts, vectors); !r) return r;
  return do_save_embeddings(embedder, dimension, texts, vectors);
}

std::string schema_name_for(const std::string& name) {
  std::string out;
  for (const char c : name) {
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_') out += c;
    else if (c >= 'A' && c <= 'Z') out += static_cast<char>(c - 'A' + 'a');
    else out += '_';
  }
  if (out.empty() || (out[0] >= '0' && out[0] <= '9')) out = "_" + out;
  if (out.size() > 63) out.resize(63);
  return out;
}

}  // namespace vireskill
