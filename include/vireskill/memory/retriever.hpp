#pragma once
// Retriever: formula (R) over a SkillStore, with an in-memory index.
//
//   R = top-ceil(k/2) stored skills by cos(emb(D), emb(D')) with cos >= threshold
//     ∪ top-floor(k/2) stored skills by (1/n) Σ_i max_j cos(emb(d_i), emb(d'_j))
//
// where D is the query's task description, d_1..d_n the failed plan's lines,
// and D', d'_j a stored task's description and its skill's lines (the
// task's latest skill). The union is deduplicated by task: a task selected by
// both rules appears once, under the task rule. Ties break by task id.
//
// The index holds one normalised vector per distinct description and per
// distinct plan line (many skills share "open gripper"), so a query costs
// (distinct descriptions + distinct lines × n) dot products plus one pass
// over the stored skills' line ids.
//
// Embeddings of stored texts are computed once and, when an EmbeddingCache
// is given (SqliteSkillStore is one), persisted with the embedder's name and
// dimension; a later process with the same embedder reuses them, one with a
// different embedder re-embeds (or fails, under require_stored). Vectors of
// two embedders are never mixed.
//
// The index does not follow the store by itself: call sync() (what changed
// since the last sync, by the store's change sequence; everything when the
// store has no change feed), refresh() (everything) or refresh_task() (one
// task, e.g. right after a put) to bring it up to date. With a change feed,
// a query sees another process's or host's new skills after one sync that
// reads only the tasks they touched.
//
// Threading: retrieve() may run on several threads at once; refresh and
// refresh_task take an exclusive lock. The store, embedder and cache must
// outlive the Retriever.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/noncopyable.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/export.hpp"
#include "vireskill/memory/embedding_cache.hpp"
#include "vireskill/memory/skill_memory.hpp"

namespace vireskill {

struct RetrievalQuery {
  TaskId task_id{};                ///< the task being planned or repaired ("" = none)
  std::string task_description{};  ///< D; empty: the task rule selects nothing
  Plan failed_plan{};              ///< d_1..d_n; empty: the line rule selects nothing
  int k = 4;                       ///< examples wanted: ceil(k/2) by task, floor(k/2) by lines; 0..1000
  double task_threshold = 0.5;     ///< task-rule hits below this cosine are dropped; in [-1, 1]
  bool exclude_current_task = false;  ///< never return task_id's own skill
  bool skill_transfer = true;      ///< false ("without skill transfer"): nothing from other tasks
  /// Other tasks' skills as of this training iteration (their version
  /// current at it; tasks with none yet are left out), so parallel workers
  /// see the same memory whatever order they finish in. nullopt: latest.
  std::optional<int> other_tasks_as_of{};
  /// The own task's skill as of this iteration; nullopt: its latest. The
  /// loop sets it with other_tasks_as_of: a retried or resumed iteration then
  /// reads what its first attempt read, even after that attempt's put.
  std::optional<int> own_task_as_of{};
};

struct RetrievalHit {
  std::shared_ptr<const Skill> skill{};  ///< shared with the index; never modified
  RetrievalRule rule = RetrievalRule::task_similarity;  ///< the rule that selected it
  double score = 0.0;        ///< its score under `rule`
  double task_score = 0.0;   ///< description cosine (computed for every hit)
  double line_score = 0.0;   ///< mean-max line cosine (0 when the query has no failed plan)
};

struct RetrieverOptions {
  /// Persistent store of stored-text embeddings; nullptr: embed in memory only.
  EmbeddingCache* cache = nullptr;
  /// reembed: texts without a vector from this embedder are embedded (and
  /// saved to the cache). require_stored: that is an error (version_mismatch
  /// naming the embedders the cache has), for costly remote embedders.
  enum class MissingVectors { reembed, require_stored } missing_vectors = MissingVectors::reembed;
  std::size_t embed_batch = 512;  ///< texts per Embedder::embed call when indexing; >= 1
  /// The store's change sequence (SqliteSkillStore and PostgresSkillStore
  /// are feeds of their own); nullptr: sync() rebuilds the whole index.
  StoreChangeFeed* changes = nullptr;
  /// An int8 copy of every description vector screens the task rule: exact
  /// scores are computed only for the blocks of rows the screen cannot rule
  /// out (its error is bounded), so results equal the exact index's while a
  /// query reads about a quarter of the description bytes. Memory: +25 % for
  /// the description vectors.
  bool compressed_descriptions = false;
};

class VIRESKILL_EXPORT Retriever : public Interface {
 public:
  /// Builds the index from the store: every task's versions that are its
  /// skill at some iteration (snapshot() plus history() per task).
  /// invalid_argument for embed_batch == 0; errors of the store, embedder or
  /// cache are passed through.
  static Result<std::unique_ptr<Retriever>> create(SkillStore& store, Embedder& embedder,
                                                   const RetrieverOptions& options = {});
  ~Retriever() override;

  /// Formula (R). invalid_argument for k outside 0..1000 or a threshold
  /// outside [-1, 1]; the embedder's errors are passed through.
  Result<std::vector<RetrievalHit>> retrieve(const RetrievalQuery& query);
  /// Brings the index up to date: with a change feed, re-reads only the
  /// tasks put since the last sync (or refresh); without one, refresh().
  Result<void> sync();
  /// Rebuilds the whole index from the store.
  Result<void> refresh();
  /// Re-reads one task's versions from the store (e.g. right after a put;
  /// removes the task from the index if the store has none).
  Result<void> refresh_task(const TaskId& task);
  /// Tasks in the index.
  [[nodiscard]] std::size_t size() const;

 private:
  struct Impl;
  explicit Retriever(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The planner's form of the hits (copies the skills).
VIRESKILL_EXPORT std::vector<RetrievedExample> to_examples(const std::vector<RetrievalHit>& hits);

}  // namespace vireskill
