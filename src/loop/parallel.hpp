#pragma once
// Private: runs a body once per task over `jobs` worker threads, each with its
// own Environment (the Environment contract: one thread per instance).

#include <atomic>
#include <cstddef>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "vireskill/loop/trainer.hpp"

namespace vireskill::loop::detail {

/// One Environment per worker slot, made on first use and kept across calls
/// of for_each_task (a MuJoCo world costs a GL context to make).
class EnvironmentPool {
 public:
  EnvironmentPool(const EnvironmentFactory& make, int jobs) : make_(make), slots_(static_cast<std::size_t>(jobs < 1 ? 1 : jobs)) {}
  [[nodiscard]] std::size_t size() const { return slots_.size(); }
  Result<Environment*> slot(std::size_t w) {
    if (!slots_[w]) {
      auto made = make_();
      if (!made) return made.error();
      slots_[w] = std::move(*made);
    }
    return slots_[w].get();
  }

 private:
  const EnvironmentFactory& make_;
  std::vector<std::unique_ptr<Environment>> slots_;
};

/// body(task_index, env) -> Result<void> over the pool's workers. The error of
/// the lowest task index is returned (deterministic whatever the schedule);
/// other tasks still finish.
template <class Body>
Result<void> for_each_task(std::size_t count, EnvironmentPool& pool, Body&& body) {
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::optional<std::pair<std::size_t, Error>> first_error;
  auto note = [&](std::size_t i, Error e) {
    std::lock_guard lock(mutex);
    if (!first_error || i < first_error->first) first_error.emplace(i, std::move(e));
  };
  auto worker = [&](std::size_t w) {
    for (std::size_t i = next++; i < count; i = next++) {
      auto env = pool.slot(w);
      if (!env) {
        note(i, env.error());
        continue;
      }
      auto r = body(i, **env);
      if (!r) note(i, r.error());
    }
  };
  const std::size_t workers = std::min(count, pool.size());
  if (workers <= 1) {
    worker(0);
  } else {
    std::vector<std::jthread> pool_threads;
    for (std::size_t w = 0; w < workers; ++w) pool_threads.emplace_back(worker, w);
  }
  if (first_error) return first_error->second;
  return ok();
}

/// As above with environments made for this call only.
template <class Body>
Result<void> for_each_task(std::size_t count, int jobs, const EnvironmentFactory& make_env, Body&& body) {
  EnvironmentPool pool(make_env, jobs);
  return for_each_task(count, pool, std::forward<Body>(body));
}

}  // namespace vireskill::loop::detail
