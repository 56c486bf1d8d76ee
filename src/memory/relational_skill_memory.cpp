// RelationalSkillMemory: the SkillMemory semantics once, in SQL both
// dialects accept, over a driver (memory/sql_driver.hpp).
#include "vireskill/memory/relational_skill_memory.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <climits>
#include <map>
#include <mutex>

#include "memory/sql_driver.hpp"
#include "memory/store_rows.hpp"

namespace vireskill {

namespace md = memory_detail;
using md::SqlTransaction;

// ---- SqlRows ----------------------------------------------------------------------

namespace memory_detail {

const std::optional<std::string>& SqlRows::cell(int row, int col) const {
  static const std::optional<std::string> kNone;
  if (row < 0 || row >= size()) return kNone;
  const auto& r = rows_[static_cast<std::size_t>(row)];
  if (col < 0 || col >= static_cast<int>(r.size())) return kNone;
  return r[static_cast<std::size_t>(col)];
}

const std::string& SqlRows::text(int row, int col) const {
  static const std::string kEmpty;
  const auto& c = cell(row, col);
  return c ? *c : kEmpty;
}

long long SqlRows::integer(int row, int col) const {
  const std::string& s = text(row, col);
  long long v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

}  // namespace memory_detail

namespace {

constexpr std::size_t kBatch = 4096;  // texts per id list: bounded statements

long long now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::vector<std::string> sorted_unique(std::vector<std::string> texts) {
  std::sort(texts.begin(), texts.end());
  texts.erase(std::unique(texts.begin(), texts.end()), texts.end());
  return texts;
}

// Columns: task_id, task_description, plan_json, code_json, provenance_json.
constexpr const char* kSkillColumns = "v.task_id, v.task_description, v.plan_json, v.code_json, v.provenance_json";

Skill skill_from_row(const md::SqlRows& rows, int row) {
  auto s = md::skill_from_columns(rows.text(row, 0), rows.text(row, 1), rows.text(row, 2), rows.text(row, 3),
                                  rows.text(row, 4));
  if (!s) throw md::SqlError{std::move(s).error()};
  return std::move(s).value();
}

// Columns: id, version, content_hash, provenance_json, trials, successes.
constexpr const char* kVersionColumns = "id, version, content_hash, provenance_json, trials, successes";

SkillVersion version_row(const TaskId& task, const md::SqlRows& rows, int row,
                         const std::map<long long, std::vector<int>>& iterations) {
  SkillVersion v;
  v.task_id = task;
  v.version = static_cast<int>(rows.integer(row, 1));
  v.content_hash = rows.text(row, 2);
  auto prov = md::skill_from_columns(task, "", "[]", "[]", rows.text(row, 3));
  if (!prov) throw md::SqlError{std::move(prov).error()};
  v.provenance = prov->provenance;
  v.trials = static_cast<int>(rows.integer(row, 4));
  v.successes = static_cast<int>(rows.integer(row, 5));
  if (auto it = iterations.find(rows.integer(row, 0)); it != iterations.end()) v.iterations = it->second;
  return v;
}

}  // namespace

struct RelationalSkillMemory::Core {
  std::unique_ptr<md::SqlDriver> driver;
  std::mutex mutex;

  // Every public entry point: lock, run, turn thrown SqlErrors into values.
  template <class F>
  auto guarded(F&& f) -> decltype(f()) {
    std::lock_guard lock(mutex);
    return md::store_call(driver->store_name(), driver->location(), std::forward<F>(f));
  }

  void require_writable() const {
    if (driver->read_only())
      throw md::SqlError{
          make_error(ErrorCode::unsupported, "the skill store was opened read-only (" + driver->location() + ")")};
  }

  // `body` in a transaction; a body that returns an error value rolls back
  // (it may have written part of its work: never commit half a write).
  template <class F>
  auto in(SqlTransaction kind, bool idempotent, F&& body) -> decltype(body()) {
    std::optional<decltype(body())> out;
    driver->transaction(kind, idempotent, [&] {
      out.reset();
      out.emplace(body());
      if constexpr (requires { out->ok(); })
        return out->ok();
      else
        return true;
    });
    return std::move(*out);
  }

  // The training iterations each version was stored at, for versions matching `where_sql` ($1 = param).
  std::map<long long, std::vector<int>> iterations_of(const std::string& where_sql, const md::SqlValue& param) {
    std::map<long long, std::vector<int>> out;
    auto rows = driver->query("SELECT version_id, iteration FROM puts WHERE " + where_sql +
                                  " GROUP BY version_id, iteration ORDER BY version_id, iteration",
                              {param});
    for (int i = 0; i < rows.size(); ++i) out[rows.integer(i, 0)].push_back(static_cast<int>(rows.integer(i, 1)));
    return out;
  }

  Error missing_version(const TaskId& task, int version) const {
    return make_error(ErrorCode::not_found, "task '" + task + "' has no skill version " + std::to_string(version));
  }
};

RelationalSkillMemory::RelationalSkillMemory(std::unique_ptr<md::SqlDriver> driver) : core_(std::make_unique<Core>()) {
  core_->driver = std::move(driver);
}
RelationalSkillMemory::~RelationalSkillMemory() = default;

int RelationalSkillMemory::schema_version() const noexcept { return core_->driver->schema_version(); }
std::string RelationalSkillMemory::location() const { return core_->driver->location(); }
const md::SqlDriver& RelationalSkillMemory::driver() const noexcept { return *core_->driver; }

Result<void> RelationalSkillMemory::with_driver(const std::function<Result<void>(md::SqlDriver&)>& f) {
  Core& c = *core_;
  return c.guarded([&] { return f(*c.driver); });
}

// ---- SkillStore -------------------------------------------------------------------

Result<SkillVersion> RelationalSkillMemory::do_put(const Skill& skill, int iteration) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<SkillVersion> {
    c.require_writable();
    const auto [plan_json, code_json, provenance_json, hash] = md::skill_columns(skill);
    // Idempotent: after an unanswered COMMIT, putting the same content at the
    // same iteration again records nothing new (the version is reused).
    return c.in(SqlTransaction::write, true, [&]() -> Result<SkillVersion> {
      md::SqlDriver& d = *c.driver;
      const long long seq = d.take_change_sequence();
      const long long it = iteration;
      {
        auto last = d.query("SELECT max(iteration) FROM puts WHERE task_id = $1", {skill.task_id});
        if (!last.is_null(0, 0) && last.integer(0, 0) > it)
          return make_error(ErrorCode::out_of_range, "task '" + skill.task_id + "' already has iteration " +
                                                         last.text(0, 0) + "; cannot store iteration " +
                                                         std::to_string(it));
      }
      std::vector<std::string> texts;
      for (const auto& st : skill.plan.steps) texts.push_back(st.instruction);
      if (!skill.task_description.empty()) texts.push_back(skill.task_description);
      const auto ids = d.text_ids(sorted_unique(std::move(texts)), true);
      // The task row: keep an existing description if this skill has none.
      if (!skill.task_description.empty())
        d.query("INSERT INTO tasks(id, description, description_text_id) VALUES ($1, $2, $3) "
                "ON CONFLICT (id) DO UPDATE SET description = excluded.description, "
                "description_text_id = excluded.description_text_id",
                {skill.task_id, skill.task_description, ids.at(skill.task_description)});
      else
        d.query("INSERT INTO tasks(id) VALUES ($1) ON CONFLICT (id) DO NOTHING", {skill.task_id});
      long long version_id = 0;
      long long version = 0;
      bool reuse = false;
      {
        auto latest = d.query(
            "SELECT id, version, content_hash, plan_json, code_json FROM skill_versions WHERE task_id = $1 "
            "ORDER BY version DESC LIMIT 1",
            {skill.task_id});
        if (!latest.empty()) {
          version_id = latest.integer(0, 0);
          version = latest.integer(0, 1);
          // The content itself, not only the hash: a collision must never drop a skill.
          reuse = latest.text(0, 2) == hash && latest.text(0, 3) == plan_json && latest.text(0, 4) == code_json;
        }
      }
      if (!reuse) {
        ++version;
        const auto [created_column, created_value] = d.version_created();
        version_id = d.query("INSERT INTO skill_versions(task_id, version, content_hash, task_description, plan_json, "
                             "code_json, provenance_json, strategy, round, training_iteration" +
                                 created_column + ") VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10" + created_value +
                                 ") RETURNING id",
                             {skill.task_id, version, hash, skill.task_description, plan_json, code_json,
                              provenance_json, skill.provenance.strategy,
                              static_cast<long long>(skill.provenance.round), it, now_unix_ms()})
                         .integer(0, 0);
        for (std::size_t i = 0; i < skill.plan.steps.size(); ++i)
          d.query("INSERT INTO skill_lines(version_id, position, text_id) VALUES ($1, $2, $3)",
                  {version_id, static_cast<long long>(i), ids.at(skill.plan.steps[i].instruction)});
      }
      const auto [writer_column, writer_value] = d.put_writer();
      d.query("INSERT INTO puts(seq, task_id, iteration, version_id" + writer_column + ") VALUES ($1, $2, $3, $4" +
                  writer_value + ")",
              {seq, skill.task_id, it, version_id, d.writer()});
      auto row = d.query(std::string("SELECT ") + kVersionColumns + " FROM skill_versions WHERE id = $1", {version_id});
      if (row.empty()) return make_error(ErrorCode::internal, "stored version vanished inside its transaction");
      return version_row(skill.task_id, row, 0, c.iterations_of("version_id = $1", version_id));
    });
  });
}

Result<std::optional<Skill>> RelationalSkillMemory::do_get(const TaskId& task, std::optional<int> as_of_iteration) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::optional<Skill>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::optional<Skill>> {
      auto rows = c.driver->query(std::string("SELECT ") + kSkillColumns +
                                      " FROM puts AS p JOIN skill_versions AS v ON v.id = p.version_id "
                                      "WHERE p.task_id = $1 AND p.iteration <= $2 ORDER BY p.seq DESC LIMIT 1",
                                  {task, static_cast<long long>(as_of_iteration.value_or(INT_MAX))});
      if (rows.empty()) return std::optional<Skill>{};
      return std::optional<Skill>(skill_from_row(rows, 0));
    });
  });
}

Result<std::vector<Skill>> RelationalSkillMemory::do_snapshot(std::optional<int> as_of_iteration) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::vector<Skill>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::vector<Skill>> {
      // One statement: one consistent view in every engine.
      auto rows = c.driver->query(std::string("SELECT ") + kSkillColumns +
                                      " FROM (SELECT max(seq) AS seq FROM puts WHERE iteration <= $1 GROUP BY task_id) "
                                      "AS latest JOIN puts AS p ON p.seq = latest.seq "
                                      "JOIN skill_versions AS v ON v.id = p.version_id ORDER BY v.task_id" +
                                      c.driver->byte_order(),
                                  {static_cast<long long>(as_of_iteration.value_or(INT_MAX))});
      std::vector<Skill> out;
      out.reserve(static_cast<std::size_t>(rows.size()));
      for (int i = 0; i < rows.size(); ++i) out.push_back(skill_from_row(rows, i));
      return out;
    });
  });
}

Result<std::vector<SkillVersion>> RelationalSkillMemory::do_history(const TaskId& task) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::vector<SkillVersion>> {
    return c.in(SqlTransaction::read, true, [&]() -> Result<std::vector<SkillVersion>> {
      auto rows = c.driver->query(
          std::string("SELECT ") + kVersionColumns + " FROM skill_versions WHERE task_id = $1 ORDER BY version",
          {task});
      std::vector<SkillVersion> out;
      if (rows.empty()) return out;
      const auto iterations = c.iterations_of("task_id = $1", task);
      for (int i = 0; i < rows.size(); ++i) out.push_back(version_row(task, rows, i, iterations));
      return out;
    });
  });
}

Result<void> RelationalSkillMemory::do_record_trial(const TaskId& task, int version, bool success,
                                                    const std::string& trial_key) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<void> {
    c.require_writable();
    const long long v = version;
    const long long s = success ? 1 : 0;
    // A keyed trial is idempotent (its key row decides), so an unanswered
    // COMMIT may be retried; an unkeyed one may not.
    return c.in(SqlTransaction::write, !trial_key.empty(), [&]() -> Result<void> {
      md::SqlDriver& d = *c.driver;
      if (!trial_key.empty()) {
        auto id = d.query("SELECT id FROM skill_versions WHERE task_id = $1 AND version = $2", {task, v});
        if (id.empty()) return c.missing_version(task, version);
        auto inserted = d.query(
            "INSERT INTO trials(version_id, trial_key, success) VALUES ($1, $2, $3) "
            "ON CONFLICT DO NOTHING RETURNING 1",
            {id.integer(0, 0), trial_key, s});
        if (inserted.empty()) return ok();  // this trial was counted before
      }
      auto updated = d.query(
          "UPDATE skill_versions SET trials = trials + 1, successes = successes + $3 "
          "WHERE task_id = $1 AND version = $2 RETURNING 1",
          {task, v, s});
      if (updated.empty()) return c.missing_version(task, version);
      return ok();
    });
  });
}

Result<std::vector<TaskId>> RelationalSkillMemory::do_tasks() {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::vector<TaskId>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::vector<TaskId>> {
      auto rows = c.driver->query(std::string("SELECT task_id FROM skill_versions GROUP BY task_id ORDER BY task_id") +
                                  c.driver->byte_order());
      std::vector<TaskId> out;
      for (int i = 0; i < rows.size(); ++i) out.push_back(rows.text(i, 0));
      return out;
    });
  });
}

// ---- SkillMemory ------------------------------------------------------------------

Result<StoreChanges> RelationalSkillMemory::changes_since(std::uint64_t after) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<StoreChanges> {
    return c.in(SqlTransaction::read, true, [&]() -> Result<StoreChanges> {
      StoreChanges out;
      out.sequence = static_cast<std::uint64_t>(c.driver->change_sequence());
      if (out.sequence <= after) return out;
      // A range of the sequence, deduplicated here: with DISTINCT or ORDER BY
      // an engine may walk the whole (task_id, ...) index instead.
      auto rows = c.driver->query("SELECT task_id FROM puts WHERE seq > $1",
                                  {static_cast<long long>(std::min<std::uint64_t>(after, LLONG_MAX))});
      for (int i = 0; i < rows.size(); ++i) out.tasks.push_back(rows.text(i, 0));
      out.tasks = sorted_unique(std::move(out.tasks));
      return out;
    });
  });
}

Result<void> RelationalSkillMemory::do_put_task(const Task& task) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<void> {
    c.require_writable();
    const std::string metadata_json = md::metadata_to_json(task.metadata);
    return c.in(SqlTransaction::write, true, [&]() -> Result<void> {
      md::SqlDriver& d = *c.driver;
      const auto ids = d.text_ids({task.description}, true);
      d.query("INSERT INTO tasks(id, description, description_text_id, suite, grp, metadata_json) "
              "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (id) DO UPDATE SET description = excluded.description, "
              "description_text_id = excluded.description_text_id, suite = excluded.suite, grp = excluded.grp, "
              "metadata_json = excluded.metadata_json",
              {task.id, task.description, ids.at(task.description), task.suite, task.group, metadata_json});
      return ok();
    });
  });
}

Result<std::optional<Task>> RelationalSkillMemory::do_task(const TaskId& id) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::optional<Task>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::optional<Task>> {
      auto rows = c.driver->query("SELECT description, suite, grp, metadata_json FROM tasks WHERE id = $1", {id});
      if (rows.empty()) return std::optional<Task>{};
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

Result<void> RelationalSkillMemory::do_set_metadata(const std::string& key, const std::string& value) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<void> {
    c.require_writable();
    return c.in(SqlTransaction::write, true, [&]() -> Result<void> {
      c.driver->query(
          "INSERT INTO metadata(key, value) VALUES ($1, $2) ON CONFLICT (key) DO UPDATE SET value = excluded.value",
          {key, value});
      return ok();
    });
  });
}

Result<std::optional<std::string>> RelationalSkillMemory::do_metadata(const std::string& key) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::optional<std::string>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::optional<std::string>> {
      auto rows = c.driver->query("SELECT value FROM metadata WHERE key = $1", {key});
      if (rows.empty()) return std::optional<std::string>{};
      return std::optional<std::string>(rows.text(0, 0));
    });
  });
}

// ---- EmbeddingCache ---------------------------------------------------------------

Result<std::vector<std::optional<Embedding>>> RelationalSkillMemory::do_load_embeddings(
    const std::string& embedder, int dimension, std::span<const std::string> texts) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::vector<std::optional<Embedding>>> {
    return c.in(SqlTransaction::read, true, [&]() -> Result<std::vector<std::optional<Embedding>>> {
      md::SqlDriver& d = *c.driver;
      std::vector<std::optional<Embedding>> out(texts.size());
      const auto wanted = sorted_unique(std::vector<std::string>(texts.begin(), texts.end()));
      std::map<std::string, Embedding> found;
      for (std::size_t b = 0; b < wanted.size(); b += kBatch) {
        const auto ids = d.text_ids(std::vector<std::string>(wanted.begin() + static_cast<std::ptrdiff_t>(b),
                                                             wanted.begin() + static_cast<std::ptrdiff_t>(
                                                                                  std::min(wanted.size(), b + kBatch))),
                                    false);
        if (ids.empty()) continue;
        std::map<long long, const std::string*> text_of;
        std::vector<long long> id_list;
        for (const auto& [text, id] : ids) {
          text_of[id] = &text;
          id_list.push_back(id);
        }
        auto rows = d.query("SELECT text_id, dimension, vector FROM embeddings WHERE embedder = $1 AND " +
                                d.id_in("text_id", 2),
                            {embedder, d.id_list(id_list)});
        for (int r = 0; r < rows.size(); ++r) {
          const auto t = text_of.find(rows.integer(r, 0));
          if (t == text_of.end()) continue;
          const long long dim = rows.integer(r, 1);
          if (dim != dimension) return md::stored_dimension_differs(embedder, dim, dimension, false);
          const std::string& bytes = rows.text(r, 2);
          if (bytes.size() != static_cast<std::size_t>(dim) * 4)
            return make_error(ErrorCode::corrupt_data, "stored embedding of '" + *t->second + "' under '" + embedder +
                                                           "' has " + std::to_string(bytes.size()) +
                                                           " bytes, expected " + std::to_string(dim * 4));
          found[*t->second] = md::unpack_vector(bytes.data(), static_cast<std::size_t>(dim));
        }
      }
      for (std::size_t i = 0; i < texts.size(); ++i)
        if (auto f = found.find(texts[i]); f != found.end()) out[i] = f->second;
      return out;
    });
  });
}

Result<void> RelationalSkillMemory::do_save_embeddings(const std::string& embedder, int dimension,
                                                       std::span<const std::string> texts,
                                                       std::span<const Embedding> vectors) {
  Core& c = *core_;
  return c.guarded([&]() -> Result<void> {
    c.require_writable();
    return c.in(SqlTransaction::write, true, [&]() -> Result<void> {
      md::SqlDriver& d = *c.driver;
      {
        auto rows = d.query("SELECT dimension FROM embeddings WHERE embedder = $1 LIMIT 1", {embedder});
        if (!rows.empty() && rows.integer(0, 0) != dimension)
          return md::stored_dimension_differs(embedder, rows.integer(0, 0), dimension, true);
      }
      // One row per text (the last vector given wins), written in text order
      // (every writer locks rows in the same order: no deadlock).
      std::map<std::string, const Embedding*> latest;
      for (std::size_t i = 0; i < texts.size(); ++i) latest[texts[i]] = &vectors[i];
      std::vector<std::string> all;
      for (const auto& [t, v] : latest) all.push_back(t);
      for (std::size_t b = 0; b < all.size(); b += kBatch) {
        const std::size_t e = std::min(all.size(), b + kBatch);
        const auto ids = d.text_ids(std::vector<std::string>(all.begin() + static_cast<std::ptrdiff_t>(b),
                                                             all.begin() + static_cast<std::ptrdiff_t>(e)),
                                    true);
        for (std::size_t i = b; i < e; ++i)
          d.query("INSERT INTO embeddings(embedder, text_id, dimension, vector) VALUES ($1, $2, $3, $4) "
                  "ON CONFLICT (embedder, text_id) DO UPDATE SET dimension = excluded.dimension, "
                  "vector = excluded.vector",
                  {embedder, ids.at(all[i]), static_cast<long long>(dimension),
                   md::SqlBlob{md::pack_vector(*latest[all[i]])}});
      }
      return ok();
    });
  });
}

Result<std::vector<std::string>> RelationalSkillMemory::embedders() {
  Core& c = *core_;
  return c.guarded([&]() -> Result<std::vector<std::string>> {
    return c.in(SqlTransaction::single, true, [&]() -> Result<std::vector<std::string>> {
      auto rows = c.driver->query(std::string("SELECT embedder FROM embeddings GROUP BY embedder ORDER BY embedder") +
                                  c.driver->byte_order());
      std::vector<std::string> out;
      for (int i = 0; i < rows.size(); ++i) out.push_back(rows.text(i, 0));
      return out;
    });
  });
}

}  // namespace vireskill
