// Retriever: formula (R) with an in-memory index of distinct description and
// plan-line vectors.
#include "vireskill/memory/retriever.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <queue>
#include <shared_mutex>
#include <unordered_map>

#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {

// Vectors are stored in blocks of kBlock rows, interleaved by component
// (block[d * kBlock + r] = row r's component d). Scoring one query against a
// block is then kBlock independent multiply-adds per component: the compiler
// vectorises it at -O2 without -ffast-math, which a single dot product's
// serial reduction does not allow.
constexpr std::size_t kBlock = 8;

// On x86-64 Linux with GCC, an x86-64-v3 (AVX2/FMA) clone is picked at load
// time when the CPU supports it; the SSE2 baseline runs elsewhere.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define VIRESKILL_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define VIRESKILL_SIMD_CLONES
#endif

#if defined(__GNUC__)
#pragma GCC diagnostic push
// Lane8 never crosses a function boundary (see below): the ABI note does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
// Eight floats as one value (GCC/Clang vector extension): kept in registers
// (two SSE or one AVX register), which plain float[8] accumulators are not.
typedef float Lane8 __attribute__((vector_size(32)));
// Loads and stores are memcpy in the kernels themselves, never helper
// functions: a Lane8 passed or returned across a call between the SSE and
// AVX clones has two different ABIs (fatal at -O0, where nothing inlines).

// One query against one block; four partial sums keep four independent
// multiply-add chains in flight (one chain is latency-bound).
VIRESKILL_SIMD_CLONES
void score_block(const float* query, const float* block, std::size_t dim, float* out) {
  Lane8 a0 = {}, a1 = {}, a2 = {}, a3 = {}, c0, c1, c2, c3;
  std::size_t d = 0;
  for (; d + 4 <= dim; d += 4) {
    const float* c = block + d * kBlock;
    std::memcpy(&c0, c, sizeof c0);
    std::memcpy(&c1, c + kBlock, sizeof c1);
    std::memcpy(&c2, c + 2 * kBlock, sizeof c2);
    std::memcpy(&c3, c + 3 * kBlock, sizeof c3);
    a0 += query[d] * c0;
    a1 += query[d + 1] * c1;
    a2 += query[d + 2] * c2;
    a3 += query[d + 3] * c3;
  }
  for (; d < dim; ++d) {
    std::memcpy(&c0, block + d * kBlock, sizeof c0);
    a0 += query[d] * c0;
  }
  a0 = (a0 + a1) + (a2 + a3);
  std::memcpy(out, &a0, sizeof a0);
}

// Four queries against one block: each loaded block column feeds four
// independent chains. out[k * kBlock + r] = <query k, row r>.
VIRESKILL_SIMD_CLONES
void score_block4(const float* const* queries, const float* block, std::size_t dim, float* out) {
  Lane8 a0 = {}, a1 = {}, a2 = {}, a3 = {}, c;
  const float *q0 = queries[0], *q1 = queries[1], *q2 = queries[2], *q3 = queries[3];
  for (std::size_t d = 0; d < dim; ++d) {
    std::memcpy(&c, block + d * kBlock, sizeof c);
    a0 += q0[d] * c;
    a1 += q1[d] * c;
    a2 += q2[d] * c;
    a3 += q3[d] * c;
  }
  std::memcpy(out, &a0, sizeof a0);
  std::memcpy(out + kBlock, &a1, sizeof a1);
  std::memcpy(out + 2 * kBlock, &a2, sizeof a2);
  std::memcpy(out + 3 * kBlock, &a3, sizeof a3);
}

#pragma GCC diagnostic pop
#else
void score_block(const float* query, const float* block, std::size_t dim, float* out) {
  float acc[kBlock] = {};
  for (std::size_t d = 0; d < dim; ++d)
    for (std::size_t r = 0; r < kBlock; ++r) acc[r] += query[d] * block[d * kBlock + r];
  for (std::size_t r = 0; r < kBlock; ++r) out[r] = acc[r];
}
void score_block4(const float* const* queries, const float* block, std::size_t dim, float* out) {
  for (std::size_t k = 0; k < 4; ++k) score_block(queries[k], block, dim, out + k * kBlock);
}
#endif

// One query against one int8 block (the compressed screen); the caller
// scales each row. GCC 12 does not vectorise the int8 -> float widening of
// generic vectors, so x86-64 with AVX2 gets intrinsics, picked at run time.
void score_block8_portable(const float* query, const std::int8_t* block, std::size_t dim, float* out) {
  float acc[kBlock] = {};
  for (std::size_t d = 0; d < dim; ++d)
    for (std::size_t r = 0; r < kBlock; ++r) acc[r] += query[d] * static_cast<float>(block[d * kBlock + r]);
  for (std::size_t r = 0; r < kBlock; ++r) out[r] = acc[r];
}
#if defined(__x86_64__) && defined(__GNUC__)
// Eight int8 values widened to float (one block column).
__attribute__((target("avx2"), always_inline)) inline __m256 widen8(const std::int8_t* p) {
  return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}
__attribute__((target("avx2,fma"))) void score_block8_avx2(const float* query, const std::int8_t* block,
                                                            std::size_t dim, float* out) {
  __m256 a0 = _mm256_setzero_ps(), a1 = _mm256_setzero_ps();  // two chains in flight
  std::size_t d = 0;
  for (; d + 2 <= dim; d += 2) {
    a0 = _mm256_fmadd_ps(_mm256_set1_ps(query[d]), widen8(block + d * kBlock), a0);
    a1 = _mm256_fmadd_ps(_mm256_set1_ps(query[d + 1]), widen8(block + (d + 1) * kBlock), a1);
  }
  if (d < dim) a0 = _mm256_fmadd_ps(_mm256_set1_ps(query[d]), widen8(block + d * kBlock), a0);
  _mm256_storeu_ps(out, _mm256_add_ps(a0, a1));
}
void score_block8(const float* query, const std::int8_t* block, std::size_t dim, float* out) {
  static const bool have_avx2 = [] {
    __builtin_cpu_init();  // may run before the library's constructors have
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  if (have_avx2)
    score_block8_avx2(query, block, dim, out);
  else
    score_block8_portable(query, block, dim, out);
}
#else
void score_block8(const float* query, const std::int8_t* block, std::size_t dim, float* out) {
  score_block8_portable(query, block, dim, out);
}
#endif

// Cosine needs unit vectors; embedders are not required to normalise. A zero
// (or non-finite) vector stays zero: cosine 0 with everything.
void normalise(Embedding& v) {
  double n2 = 0;
  for (float x : v) n2 += static_cast<double>(x) * x;
  if (!(n2 > 0) || !std::isfinite(n2)) {
    std::fill(v.begin(), v.end(), 0.0f);
    return;
  }
  const float inv = static_cast<float>(1.0 / std::sqrt(n2));
  for (float& x : v) x *= inv;
}

// Distinct texts and their unit vectors, in blocks (see score_block).
struct VectorTable {
  std::size_t dim = 0;
  std::vector<float> blocks;  // size: ceil(rows / kBlock) * kBlock * dim; padding rows are zero
  std::unordered_map<std::string, std::uint32_t> rows;
  // The compressed screen (RetrieverOptions::compressed_descriptions): each
  // row also as int8 with its own scale (max |component| / 127), same layout.
  bool compressed = false;
  std::vector<std::int8_t> blocks8;
  std::vector<float> scale;  // per row (padding rows: 0)
  [[nodiscard]] std::size_t size() const { return rows.size(); }
  [[nodiscard]] std::size_t block_count() const { return (size() + kBlock - 1) / kBlock; }
  void append(const std::string& text, const Embedding& v) {
    const std::size_t r = size();
    if (r % kBlock == 0) blocks.resize(blocks.size() + kBlock * dim, 0.0f);
    float* block = blocks.data() + (r / kBlock) * kBlock * dim;
    for (std::size_t d = 0; d < dim; ++d) block[d * kBlock + r % kBlock] = v[d];
    rows.emplace(text, static_cast<std::uint32_t>(r));
    if (!compressed) return;
    if (r % kBlock == 0) {
      blocks8.resize(blocks8.size() + kBlock * dim, 0);
      scale.resize(scale.size() + kBlock, 0.0f);
    }
    float top = 0.0f;
    for (float x : v) top = std::max(top, std::fabs(x));
    const float sc = top > 0.0f ? top / 127.0f : 0.0f;
    scale[r] = sc;
    std::int8_t* b8 = blocks8.data() + (r / kBlock) * kBlock * dim;
    for (std::size_t d = 0; d < dim; ++d)
      b8[d * kBlock + r % kBlock] = sc > 0.0f ? static_cast<std::int8_t>(std::lround(v[d] / sc)) : 0;
  }
  /// Bound on |<q, v> - screen score| for a unit query: each component's
  /// rounding error is at most scale / 2, so the error vector's norm at most
  /// sqrt(dim) * scale / 2; plus a margin for the float sums.
  [[nodiscard]] float screen_error(std::size_t r) const {
    return 0.5f * scale[r] * std::sqrt(static_cast<float>(dim)) + 1e-4f;
  }
  /// out[r] = the exact score of every row whose screen score could reach
  /// `threshold`, and -infinity for the rest (whose exact score cannot reach
  /// it either). Reads about a quarter of the bytes score_all reads.
  void score_screened(const float* query, float threshold, float* out) const {
    float approx[kBlock];
    for (std::size_t b = 0; b < block_count(); ++b) {
      score_block8(query, blocks8.data() + b * kBlock * dim, dim, approx);
      bool any = false;
      for (std::size_t r = 0; r < kBlock; ++r)
        any = any || approx[r] * scale[b * kBlock + r] + screen_error(b * kBlock + r) >= threshold;
      if (any)
        score_block(query, blocks.data() + b * kBlock * dim, dim, out + b * kBlock);  // the exact kernel
      else
        std::fill(out + b * kBlock, out + (b + 1) * kBlock, -std::numeric_limits<float>::infinity());
    }
  }
  /// One row's exact score (the block kernel: bit-identical to score_all's).
  [[nodiscard]] float score_row(const float* query, std::uint32_t r) const {
    float out[kBlock];
    score_block(query, blocks.data() + (r / kBlock) * kBlock * dim, dim, out);
    return out[r % kBlock];
  }
  /// out[r] = <query, row r> for every row (out has block_count() * kBlock entries).
  void score_all(const float* query, float* out) const {
    for (std::size_t b = 0; b < block_count(); ++b)
      score_block(query, blocks.data() + b * kBlock * dim, dim, out + b * kBlock);
  }
  /// The same for four queries: out[(b * 4 + k) * kBlock + r] = <query k, row b * kBlock + r>.
  void score_all4(const float* const* queries, float* out) const {
    for (std::size_t b = 0; b < block_count(); ++b)
      score_block4(queries, blocks.data() + b * kBlock * dim, dim, out + b * 4 * kBlock);
  }
};

// One skill version that is a task's skill for iterations [valid_from, valid_until).
struct Entry {
  std::shared_ptr<const Skill> skill;  // null: replaced or removed
  std::uint32_t task = 0;              // dense task number
  int valid_from = 0;
  int valid_until = INT_MAX;           // INT_MAX: the task's latest version
  std::uint32_t desc_row = 0;
  bool has_desc = false;
  std::uint32_t line_begin = 0, line_count = 0;  // into line_ids
};

struct Versioned {
  Skill skill;
  int valid_from = 0, valid_until = INT_MAX;
};

struct Candidate {
  double score;
  std::size_t entry;
};

}  // namespace

struct Retriever::Impl {
  SkillStore& store;
  Embedder& embedder;
  RetrieverOptions options;
  std::string embedder_name;
  std::size_t dim = 0;

  mutable std::shared_mutex mutex;
  VectorTable descriptions, lines;
  std::vector<Entry> entries;
  std::vector<std::uint32_t> line_ids;
  std::unordered_map<TaskId, std::uint32_t> task_numbers;
  std::vector<std::vector<std::size_t>> task_entries;  // per task number: its live entries
  std::size_t live = 0;                                 // tasks with at least one live entry
  std::uint64_t synced = 0;  // the change sequence the index reflects (with options.changes)
  std::size_t dead = 0;      // entries replaced since the last full build

  Impl(SkillStore& s, Embedder& e, const RetrieverOptions& o) : store(s), embedder(e), options(o) {}

  // Vectors for texts not yet in `table`: from the cache, else the embedder.
  // `wanted` holds distinct texts.
  Result<void> add_texts(VectorTable& table, const std::vector<std::string>& wanted) {
    std::vector<std::string> fresh;
    for (const auto& t : wanted)
      if (!table.rows.count(t)) fresh.push_back(t);
    if (fresh.empty()) return ok();
    std::vector<std::optional<Embedding>> got(fresh.size());
    if (options.cache) {
      auto loaded = options.cache->load_embeddings(embedder_name, static_cast<int>(dim), fresh);
      if (!loaded) return loaded.error();
      got = std::move(loaded).value();
    }
    std::vector<std::string> missing;
    for (std::size_t i = 0; i < fresh.size(); ++i)
      if (!got[i]) missing.push_back(fresh[i]);
    if (!missing.empty() && options.missing_vectors == RetrieverOptions::MissingVectors::require_stored) {
      std::string have;
      if (options.cache) {
        auto names = options.cache->embedders();
        if (names)
          for (const auto& n : *names) have += (have.empty() ? "" : ", ") + n;
      }
      return make_error(ErrorCode::version_mismatch,
                        std::to_string(missing.size()) + " stored texts have no vector from embedder '" +
                            embedder_name + "' (the cache has vectors from: " + (have.empty() ? "none" : have) +
                            "); re-embedding is disabled (missing_vectors = require_stored)");
    }
    std::vector<Embedding> computed;
    for (std::size_t b = 0; b < missing.size(); b += options.embed_batch) {
      const std::size_t e = std::min(missing.size(), b + options.embed_batch);
      auto r = embedder.embed(std::span<const std::string>(missing.data() + b, e - b));
      if (!r) return r.error();
      for (auto& v : *r) computed.push_back(std::move(v));
    }
    if (options.cache && !missing.empty()) {
      if (auto s = options.cache->save_embeddings(embedder_name, static_cast<int>(dim), missing, computed); !s)
        return s.error();
    }
    std::size_t next_computed = 0;
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      Embedding v = got[i] ? std::move(*got[i]) : std::move(computed[next_computed++]);
      if (v.size() != dim)
        return make_error(ErrorCode::bad_response, "a vector for '" + fresh[i] + "' has dimension " +
                                                       std::to_string(v.size()) + ", expected " + std::to_string(dim));
      normalise(v);
      table.append(fresh[i], v);
    }
    return ok();
  }

  // Every version of `task` that is its skill at some iteration, with that
  // range. `latest` is the task's latest skill if the caller has it already.
  Result<std::vector<Versioned>> load_task(const TaskId& task, const Skill* latest) {
    auto hist = store.history(task);
    if (!hist) return hist.error();
    std::vector<Versioned> out;
    const auto& h = *hist;
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (h[i].iterations.empty()) continue;
      const int from = h[i].iterations.front();
      int until = INT_MAX;
      for (std::size_t j = i + 1; j < h.size(); ++j)
        if (!h[j].iterations.empty()) {
          until = h[j].iterations.front();
          break;
        }
      if (until <= from) continue;  // replaced at its own first iteration: in no snapshot
      Versioned v{{}, from, until};
      if (until == INT_MAX && latest) {
        v.skill = *latest;
      } else {
        auto got = store.get(task, from);
        if (!got) return got.error();
        if (!*got || (*got)->content_hash() != h[i].content_hash) continue;  // changed under us: next refresh
        v.skill = std::move(**got);
      }
      out.push_back(std::move(v));
    }
    return out;
  }

  // Replaces the indexed versions of each given task (caller holds the exclusive lock).
  Result<void> index(const std::vector<std::pair<TaskId, std::vector<Versioned>>>& tasks) {
    std::vector<std::string> descs, plan_lines;
    for (const auto& [task, versions] : tasks)
      for (const auto& v : versions) {
        if (!v.skill.task_description.empty()) descs.push_back(v.skill.task_description);
        for (const auto& st : v.skill.plan.steps) plan_lines.push_back(st.instruction);
      }
    std::sort(descs.begin(), descs.end());
    descs.erase(std::unique(descs.begin(), descs.end()), descs.end());
    std::sort(plan_lines.begin(), plan_lines.end());
    plan_lines.erase(std::unique(plan_lines.begin(), plan_lines.end()), plan_lines.end());
    if (auto r = add_texts(descriptions, descs); !r) return r;
    if (auto r = add_texts(lines, plan_lines); !r) return r;
    for (const auto& [task, versions] : tasks) {
      auto [it, inserted] = task_numbers.emplace(task, static_cast<std::uint32_t>(task_entries.size()));
      if (inserted) task_entries.emplace_back();
      auto& mine = task_entries[it->second];
      if (!mine.empty()) --live;
      for (std::size_t idx : mine) entries[idx].skill.reset();  // their line ids stay as garbage until refresh()
      dead += mine.size();
      mine.clear();
      for (const auto& v : versions) {
        Entry e;
        e.skill = std::make_shared<const Skill>(v.skill);
        e.task = it->second;
        e.valid_from = v.valid_from;
        e.valid_until = v.valid_until;
        e.has_desc = !v.skill.task_description.empty();
        if (e.has_desc) e.desc_row = descriptions.rows.at(v.skill.task_description);
        e.line_begin = static_cast<std::uint32_t>(line_ids.size());
        e.line_count = static_cast<std::uint32_t>(v.skill.plan.steps.size());
        for (const auto& st : v.skill.plan.steps) line_ids.push_back(lines.rows.at(st.instruction));
        mine.push_back(entries.size());
        entries.push_back(std::move(e));
      }
      if (!mine.empty()) ++live;
    }
    return ok();
  }

  void clear() {
    descriptions = {};
    lines = {};
    descriptions.dim = lines.dim = dim;
    descriptions.compressed = options.compressed_descriptions;
    entries.clear();
    line_ids.clear();
    task_numbers.clear();
    task_entries.clear();
    live = 0;
    dead = 0;
  }
};

Retriever::Retriever(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Retriever::~Retriever() = default;

Result<std::unique_ptr<Retriever>> Retriever::create(SkillStore& store, Embedder& embedder,
                                                     const RetrieverOptions& options) {
  if (options.embed_batch == 0) return make_error(ErrorCode::invalid_argument, "embed_batch must be >= 1");
  if (embedder.dimension() < 1)
    return make_error(ErrorCode::invalid_argument, "embedder '" + embedder.name() + "' reports dimension < 1");
  auto impl = std::make_unique<Impl>(store, embedder, options);
  impl->embedder_name = embedder.name();
  impl->dim = static_cast<std::size_t>(embedder.dimension());
  impl->clear();
  std::unique_ptr<Retriever> r(new Retriever(std::move(impl)));
  if (auto s = r->refresh(); !s) return s.error();
  return r;
}

std::size_t Retriever::size() const {
  std::shared_lock lock(impl_->mutex);
  return impl_->live;
}

Result<void> Retriever::refresh() {
  // The sequence first: a put that lands while the snapshot is read is then
  // read again by the next sync, never missed.
  std::optional<std::uint64_t> sequence;
  if (impl_->options.changes) {
    auto c = impl_->options.changes->changes_since(UINT64_MAX);
    if (!c) return c.error();
    sequence = c->sequence;
  }
  // The latest skills in one read; history() per task for the iteration
  // ranges, and get() only for older versions (other_tasks_as_of needs them).
  auto snap = impl_->store.snapshot();
  if (!snap) return snap.error();
  std::vector<std::pair<TaskId, std::vector<Versioned>>> tasks;
  tasks.reserve(snap->size());
  for (const auto& latest : *snap) {
    auto versions = impl_->load_task(latest.task_id, &latest);
    if (!versions) return versions.error();
    tasks.emplace_back(latest.task_id, std::move(versions).value());
  }
  std::unique_lock lock(impl_->mutex);
  impl_->clear();
  auto r = impl_->index(tasks);
  if (!r) {
    impl_->clear();  // never leave a half-built index behind
    impl_->synced = 0;
    return r;
  }
  impl_->synced = sequence.value_or(0);
  return r;
}

Result<void> Retriever::sync() {
  if (!impl_->options.changes) return refresh();
  std::uint64_t after;
  {
    std::shared_lock lock(impl_->mutex);
    after = impl_->synced;
  }
  auto changes = impl_->options.changes->changes_since(after);
  if (!changes) return changes.error();
  if (changes->sequence < after) return refresh();  // the store was replaced or rebuilt under us
  if (changes->tasks.empty()) return ok();
  {
    // Replaced entries are skipped by queries but still scanned: rebuild
    // once they are most of the index.
    std::shared_lock lock(impl_->mutex);
    if (impl_->dead > 4096 && impl_->dead > impl_->entries.size() / 2) {
      lock.unlock();
      return refresh();
    }
  }
  std::vector<std::pair<TaskId, std::vector<Versioned>>> tasks;
  for (const auto& task : changes->tasks) {
    auto versions = impl_->load_task(task, nullptr);
    if (!versions) return versions.error();
    tasks.emplace_back(task, std::move(versions).value());
  }
  std::unique_lock lock(impl_->mutex);
  if (auto r = impl_->index(tasks); !r) return r;
  impl_->synced = std::max(impl_->synced, changes->sequence);
  return ok();
}

Result<void> Retriever::refresh_task(const TaskId& task) {
  if (task.empty()) return make_error(ErrorCode::invalid_argument, "empty task id");
  auto versions = impl_->load_task(task, nullptr);
  if (!versions) return versions.error();
  std::unique_lock lock(impl_->mutex);
  return impl_->index({{task, std::move(versions).value()}});
}

Result<std::vector<RetrievalHit>> Retriever::retrieve(const RetrievalQuery& q) {
  if (q.k < 0 || q.k > 1000) return make_error(ErrorCode::invalid_argument, "k must be in 0..1000");
  if (!std::isfinite(q.task_threshold) || q.task_threshold < -1.0 || q.task_threshold > 1.0)
    return make_error(ErrorCode::invalid_argument, "task_threshold must be in [-1, 1]");
  if ((!q.skill_transfer || q.exclude_current_task) && q.task_id.empty())
    return make_error(ErrorCode::invalid_argument,
                      "exclude_current_task and skill_transfer=false need the query's task_id");
  std::vector<RetrievalHit> hits;
  if (q.k == 0 || (!q.skill_transfer && q.exclude_current_task)) return hits;
  const bool by_task = !q.task_description.empty();
  const bool by_lines = !q.failed_plan.steps.empty();
  if (!by_task && !by_lines) return hits;

  // Embed the query (one call) before taking the lock.
  std::vector<std::string> texts;
  if (by_task) texts.push_back(q.task_description);
  for (const auto& s : q.failed_plan.steps) texts.push_back(s.instruction);
  auto embedded = impl_->embedder.embed(texts);
  if (!embedded) return embedded.error();
  for (auto& v : *embedded) normalise(v);
  const Embedding* qdesc = by_task ? &(*embedded)[0] : nullptr;
  const std::size_t n = q.failed_plan.steps.size();
  const Embedding* qlines = embedded->data() + (by_task ? 1 : 0);

  std::shared_lock lock(impl_->mutex);
  const Impl& d = *impl_;

  std::vector<float> desc_score;
  if (by_task) {
    desc_score.resize(d.descriptions.block_count() * kBlock);
    // Compressed: exact scores only where the int8 screen says the threshold
    // can be reached; every hit of the task rule is among them.
    if (d.descriptions.compressed)
      d.descriptions.score_screened(qdesc->data(), static_cast<float>(q.task_threshold), desc_score.data());
    else
      d.descriptions.score_all(qdesc->data(), desc_score.data());
  }
  // line_sim[u * stride + i] = cos(stored line u, failed line i), rows padded
  // to a multiple of kBlock with -inf so the per-skill max runs in fixed-size,
  // vectorisable chunks over contiguous memory.
  const std::size_t stride = (n + kBlock - 1) / kBlock * kBlock;
  std::vector<float> line_sim;
  if (by_lines) {
    const std::size_t rows = d.lines.block_count() * kBlock;
    line_sim.assign(rows * stride, -std::numeric_limits<float>::infinity());
    std::vector<float> scores(rows * 4);
    for (std::size_t i0 = 0; i0 < n; i0 += 4) {
      const float* four[4];
      for (std::size_t k = 0; k < 4; ++k) four[k] = qlines[std::min(i0 + k, n - 1)].data();  // pad by repeating
      d.lines.score_all4(four, scores.data());
      for (std::size_t u = 0; u < rows; ++u)
        for (std::size_t k = 0; k < 4 && i0 + k < n; ++k)
          line_sim[u * stride + i0 + k] = scores[((u / kBlock) * 4 + k) * kBlock + u % kBlock];
    }
  }

  // Best first; equal scores: smaller task id first.
  auto better = [&](const Candidate& a, const Candidate& b) {
    if (a.score != b.score) return a.score > b.score;
    return d.entries[a.entry].skill->task_id < d.entries[b.entry].skill->task_id;
  };
  // Min-heaps of the best kt / kl (the top is the worst kept).
  std::priority_queue<Candidate, std::vector<Candidate>, decltype(better)> top_task(better), top_line(better);
  const std::size_t kt = static_cast<std::size_t>((q.k + 1) / 2), kl = static_cast<std::size_t>(q.k / 2);
  auto offer = [&](auto& heap, std::size_t cap, Candidate c) {
    if (cap == 0) return;
    if (heap.size() < cap) {
      heap.push(c);
    } else if (better(c, heap.top())) {
      heap.pop();
      heap.push(c);
    }
  };

  std::vector<float> best(stride);
  auto line_score = [&](const Entry& e) -> double {
    if (!by_lines || e.line_count == 0) return 0.0;
    std::fill(best.begin(), best.end(), -std::numeric_limits<float>::infinity());
    for (std::uint32_t j = 0; j < e.line_count; ++j) {
      const float* row = line_sim.data() + static_cast<std::size_t>(d.line_ids[e.line_begin + j]) * stride;
      for (std::size_t c = 0; c < stride; c += kBlock)
        for (std::size_t i = 0; i < kBlock; ++i) best[c + i] = std::max(best[c + i], row[c + i]);
    }
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += best[i];
    return sum / static_cast<double>(n);
  };

  // The own task's number, so the scan never dereferences a Skill (one
  // cache miss per stored skill otherwise).
  std::uint32_t own_task = UINT32_MAX;
  if (auto it = d.task_numbers.find(q.task_id); it != d.task_numbers.end()) own_task = it->second;
  for (std::size_t idx = 0; idx < d.entries.size(); ++idx) {
    const Entry& e = d.entries[idx];
    if (!e.skill) continue;
    const bool own = e.task == own_task;
    if ((own && q.exclude_current_task) || (!own && !q.skill_transfer)) continue;
    // One version per task: the one current at the iteration asked for
    // (own_task_as_of, other_tasks_as_of), else the task's latest.
    const std::optional<int>& as_of = own ? q.own_task_as_of : q.other_tasks_as_of;
    if (!as_of) {
      if (e.valid_until != INT_MAX) continue;
    } else if (e.valid_from > *as_of || e.valid_until <= *as_of) {
      continue;
    }
    if (by_task && e.has_desc) {
      const double ts = desc_score[e.desc_row];
      if (ts >= q.task_threshold) offer(top_task, kt, {ts, idx});
    }
    if (by_lines) offer(top_line, kl, {line_score(e), idx});
  }

  auto drain = [&](auto& heap) {
    std::vector<Candidate> v;
    while (!heap.empty()) {
      v.push_back(heap.top());
      heap.pop();
    }
    std::reverse(v.begin(), v.end());
    return v;
  };
  auto make_hit = [&](const Candidate& c, RetrievalRule rule) {
    const Entry& e = d.entries[c.entry];
    RetrievalHit h;
    h.skill = e.skill;
    h.rule = rule;
    h.score = c.score;
    if (by_task && e.has_desc)
      h.task_score = d.descriptions.compressed ? d.descriptions.score_row(qdesc->data(), e.desc_row)
                                               : desc_score[e.desc_row];
    h.line_score = rule == RetrievalRule::line_similarity ? c.score : line_score(e);
    return h;
  };
  std::vector<std::size_t> chosen;
  for (const auto& c : drain(top_task)) {
    hits.push_back(make_hit(c, RetrievalRule::task_similarity));
    chosen.push_back(c.entry);
  }
  for (const auto& c : drain(top_line))
    if (std::find(chosen.begin(), chosen.end(), c.entry) == chosen.end())
      hits.push_back(make_hit(c, RetrievalRule::line_similarity));
  return hits;
}

std::vector<RetrievedExample> to_examples(const std::vector<RetrievalHit>& hits) {
  std::vector<RetrievedExample> out;
  out.reserve(hits.size());
  for (const auto& h : hits) {
    RetrievedExample ex;
    ex.skill = *h.skill;
    ex.score = h.score;
    ex.rule = h.rule;
    out.push_back(std::move(ex));
  }
  return out;
}

}  // namespace vireskill
