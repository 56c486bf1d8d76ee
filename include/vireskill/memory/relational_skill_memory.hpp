#pragma once
// RelationalSkillMemory: the SkillMemory semantics written once, in SQL, over
// a database driver — the base of SqliteSkillStore and PostgresSkillStore.
//
// What lives here, for every SQL store: the put semantics of
// core/skill_store.hpp (monotonic iterations, a version reused when its plan
// and code are unchanged — compared by content, not only by hash — and
// nothing stored ever overwritten), plan lines and task descriptions kept
// once each in a shared text table, keyed trials counted once, task records,
// run metadata, the embedding cache per embedder and dimension, and the
// change sequence the Retriever follows. A write that returns an error rolls
// back whole.
//
// What a driver adds (src/memory/sql_driver.hpp, private): the connection,
// statements and parameters, its transactions and their retries (SQLite:
// the write lock and busy timeout; PostgreSQL: the state-row lock,
// reconnects, deadlock retries), opening and migrating its schema, and the
// dialect's few differences (how the change sequence is taken, how texts are
// keyed, id lists, byte-order sorting). A third engine is a third driver.
//
// Threading: every method is safe to call from several threads (one
// connection, serialised by a mutex).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/memory/skill_memory.hpp"

namespace vireskill {

namespace memory_detail {
class SqlDriver;
}

class VIRESKILL_EXPORT RelationalSkillMemory : public SkillMemory {
 public:
  ~RelationalSkillMemory() override;

  Result<StoreChanges> changes_since(std::uint64_t after) final;
  Result<std::vector<std::string>> embedders() final;
  [[nodiscard]] int schema_version() const noexcept final;
  [[nodiscard]] std::string location() const final;

 protected:
  explicit RelationalSkillMemory(std::unique_ptr<memory_detail::SqlDriver> driver);
  /// Runs `f` on the driver under the store's lock, thrown driver errors
  /// turned into values (for a store's own extras, e.g. an integrity check).
  Result<void> with_driver(const std::function<Result<void>(memory_detail::SqlDriver&)>& f);
  [[nodiscard]] const memory_detail::SqlDriver& driver() const noexcept;

  // SkillStore
  Result<SkillVersion> do_put(const Skill& skill, int iteration) final;
  Result<std::optional<Skill>> do_get(const TaskId& task, std::optional<int> as_of_iteration) final;
  Result<std::vector<Skill>> do_snapshot(std::optional<int> as_of_iteration) final;
  Result<std::vector<SkillVersion>> do_history(const TaskId& task) final;
  Result<void> do_record_trial(const TaskId& task, int version, bool success, const std::string& trial_key) final;
  Result<std::vector<TaskId>> do_tasks() final;
  // SkillMemory
  Result<void> do_put_task(const Task& task) final;
  Result<std::optional<Task>> do_task(const TaskId& id) final;
  Result<void> do_set_metadata(const std::string& key, const std::string& value) final;
  Result<std::optional<std::string>> do_metadata(const std::string& key) final;
  // EmbeddingCache
  Result<std::vector<std::optional<Embedding>>> do_load_embeddings(const std::string& embedder, int dimension,
                                                                   std::span<const std::string> texts) final;
  Result<void> do_save_embeddings(const std::string& embedder, int dimension, std::span<const std::string> texts,
                                  std::span<const Embedding> vectors) final;

 private:
  struct Core;
  std::unique_ptr<Core> core_;
};

}  // namespace vireskill
