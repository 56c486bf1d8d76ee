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

/// body(task_index, env) -> Result<void>. The error of the lowest task index
/// is returned (deterministic whatever the schedule); other tasks still finish.
template <class Body>
Result<void> for_each_task(std::size_t count, int jobs, const EnvironmentFactory& make_env, Body&& body) {
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::optional<std::pair<std::size_t, Error>> first_error;
  auto note = [&](std::size_t i, Error e) {
    std::lock_guard lock(mutex);
    if (!first_error || i < first_error->first) first_error.emplace(i, std::move(e));
  };
  auto worker = [&] {
    std::unique_ptr<Environment> env;
    for (std::size_t i = next++; i < count; i = next++) {
      if (!env) {
        auto made = make_env();
        if (!made) {
          note(i, made.error());
          continue;
        }
        env = std::move(*made);
      }
      auto r = body(i, *env);
      if (!r) note(i, r.error());
    }
  };
  const std::size_t workers = std::min<std::size_t>(count, static_cast<std::size_t>(jobs < 1 ? 1 : jobs));
  if (workers <= 1) {
    worker();
  } else {
    std::vector<std::jthread> pool;
    for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(worker);
  }
  if (first_error) return first_error->second;
  return ok();
}

}  // namespace vireskill::loop::detail
