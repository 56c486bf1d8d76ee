// Retriever: formula (R) with an in-memory index of distinct description and
// plan-line vectors.
#include "vireskill/memory/retriever.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <queue>
#include <shared_mutex>
#include <unordered_map>

#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {

// Eight independent sums let the compiler vectorise without -ffast-math
// (a single running sum is a serial dependency chain).
float dot(const float* a, const float* b, std::size_t n) {
  float s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
    s4 += a[i + 4] * b[i + 4];
    s5 += a[i + 5] * b[i + 5];
    s6 += a[i + 6] * b[i + 6];
    s7 += a[i + 7] * b[i + 7];
  }
  for (; i < n; ++i) s0 += a[i] * b[i];
  return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7));
}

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

// Distinct texts and their unit vectors, stored row-major.
struct VectorTable {
  std::vector<float> data;
  std::unordered_map<std::string, std::uint32_t> rows;
  [[nodiscard]] std::size_t size() const { return rows.size(); }
};

struct Entry {
  std::shared_ptr<const Skill> skill;  // null: removed
  std::uint32_t desc_row = 0;
  bool has_desc = false;
  std::uint32_t line_begin = 0, line_count = 0;  // into line_ids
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
  std::unordered_map<TaskId, std::size_t> by_task;
  std::size_t live = 0;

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
      table.rows.emplace(fresh[i], static_cast<std::uint32_t>(table.size()));
      table.data.insert(table.data.end(), v.begin(), v.end());
    }
    return ok();
  }

  // Adds or replaces skills (caller holds the exclusive lock).
  Result<void> index(const std::vector<Skill>& skills) {
    std::vector<std::string> descs, plan_lines;
    for (const auto& s : skills) {
      if (!s.task_description.empty()) descs.push_back(s.task_description);
      for (const auto& st : s.plan.steps) plan_lines.push_back(st.instruction);
    }
    std::sort(descs.begin(), descs.end());
    descs.erase(std::unique(descs.begin(), descs.end()), descs.end());
    std::sort(plan_lines.begin(), plan_lines.end());
    plan_lines.erase(std::unique(plan_lines.begin(), plan_lines.end()), plan_lines.end());
    if (auto r = add_texts(descriptions, descs); !r) return r;
    if (auto r = add_texts(lines, plan_lines); !r) return r;
    for (const auto& s : skills) {
      Entry e;
      e.skill = std::make_shared<const Skill>(s);
      e.has_desc = !s.task_description.empty();
      if (e.has_desc) e.desc_row = descriptions.rows.at(s.task_description);
      e.line_begin = static_cast<std::uint32_t>(line_ids.size());
      e.line_count = static_cast<std::uint32_t>(s.plan.steps.size());
      for (const auto& st : s.plan.steps) line_ids.push_back(lines.rows.at(st.instruction));
      auto [it, inserted] = by_task.emplace(s.task_id, entries.size());
      if (inserted) {
        entries.push_back(std::move(e));
        ++live;
      } else {
        if (!entries[it->second].skill) ++live;
        entries[it->second] = std::move(e);  // old line ids stay as garbage until the next refresh()
      }
    }
    return ok();
  }

  void clear() {
    descriptions = {};
    lines = {};
    entries.clear();
    line_ids.clear();
    by_task.clear();
    live = 0;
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
  std::unique_ptr<Retriever> r(new Retriever(std::move(impl)));
  if (auto s = r->refresh(); !s) return s.error();
  return r;
}

std::size_t Retriever::size() const {
  std::shared_lock lock(impl_->mutex);
  return impl_->live;
}

Result<void> Retriever::refresh() {
  auto snap = impl_->store.snapshot();
  if (!snap) return snap.error();
  std::unique_lock lock(impl_->mutex);
  impl_->clear();
  auto r = impl_->index(*snap);
  if (!r) impl_->clear();  // never leave a half-built index behind
  return r;
}

Result<void> Retriever::refresh_task(const TaskId& task) {
  if (task.empty()) return make_error(ErrorCode::invalid_argument, "empty task id");
  auto s = impl_->store.get(task);
  if (!s) return s.error();
  std::unique_lock lock(impl_->mutex);
  if (!*s) {
    auto it = impl_->by_task.find(task);
    if (it != impl_->by_task.end() && impl_->entries[it->second].skill) {
      impl_->entries[it->second].skill.reset();
      --impl_->live;
    }
    return ok();
  }
  return impl_->index({**s});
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
  const std::size_t dim = d.dim;

  std::vector<float> desc_score;
  if (by_task) {
    desc_score.resize(d.descriptions.size());
    for (std::size_t r = 0; r < desc_score.size(); ++r)
      desc_score[r] = dot(qdesc->data(), d.descriptions.data.data() + r * dim, dim);
  }
  // line_sim[u * n + i] = cos(stored line u, failed line i): transposed so
  // the per-skill max runs over contiguous memory.
  std::vector<float> line_sim;
  if (by_lines) {
    line_sim.resize(d.lines.size() * n);
    for (std::size_t u = 0; u < d.lines.size(); ++u)
      for (std::size_t i = 0; i < n; ++i)
        line_sim[u * n + i] = dot(qlines[i].data(), d.lines.data.data() + u * dim, dim);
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

  std::vector<float> best(n);
  auto line_score = [&](const Entry& e) -> double {
    if (!by_lines || e.line_count == 0) return 0.0;
    std::fill(best.begin(), best.end(), -std::numeric_limits<float>::infinity());
    for (std::uint32_t j = 0; j < e.line_count; ++j) {
      const float* row = line_sim.data() + static_cast<std::size_t>(d.line_ids[e.line_begin + j]) * n;
      for (std::size_t i = 0; i < n; ++i) best[i] = std::max(best[i], row[i]);
    }
    double sum = 0;
    for (float b : best) sum += b;
    return sum / static_cast<double>(n);
  };

  for (std::size_t idx = 0; idx < d.entries.size(); ++idx) {
    const Entry& e = d.entries[idx];
    if (!e.skill) continue;
    const bool own = e.skill->task_id == q.task_id;
    if ((own && q.exclude_current_task) || (!own && !q.skill_transfer)) continue;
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
    h.task_score = (by_task && e.has_desc) ? desc_score[e.desc_row] : 0.0;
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
    ex.rule = h.rule == RetrievalRule::task_similarity ? RetrievedExample::Rule::task_similarity
                                                       : RetrievedExample::Rule::line_similarity;
    out.push_back(std::move(ex));
  }
  return out;
}

}  // namespace vireskill
