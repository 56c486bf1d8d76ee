#include "vireskill/testing/in_memory_skill_store.hpp"

#include <algorithm>
#include <mutex>

namespace vireskill::testing {

struct InMemorySkillStore::State {
  mutable std::mutex mutex;
  std::map<TaskId, std::vector<Entry>> versions;
};

InMemorySkillStore::InMemorySkillStore() : state_(std::make_unique<State>()) {}
InMemorySkillStore::~InMemorySkillStore() = default;

namespace {
int last_iteration(const std::vector<int>& its) { return its.empty() ? 0 : its.back(); }
}  // namespace

std::size_t InMemorySkillStore::version_count() const {
  std::lock_guard lock(state_->mutex);
  std::size_t n = 0;
  for (const auto& [task, v] : state_->versions) n += v.size();
  return n;
}

Result<SkillVersion> InMemorySkillStore::do_put(const Skill& skill, int iteration) {
  std::lock_guard lock(state_->mutex);
  auto& versions = state_->versions[skill.task_id];
  const std::string hash = skill.content_hash();
  if (!versions.empty()) {
    Entry& latest = versions.back();
    const int last = last_iteration(latest.meta.iterations);
    if (iteration < last)
      return make_error(ErrorCode::out_of_range, "task '" + skill.task_id + "' already has a skill at iteration " +
                                                     std::to_string(last) + "; cannot store one at iteration " +
                                                     std::to_string(iteration));
    if (latest.meta.content_hash == hash) {
      // Unchanged content: record the iteration, keep the code stored once.
      if (last != iteration) latest.meta.iterations.push_back(iteration);
      return latest.meta;
    }
  }
  Entry e;
  e.skill = skill;
  e.meta.task_id = skill.task_id;
  e.meta.version = versions.empty() ? 1 : versions.back().meta.version + 1;
  e.meta.iterations = {iteration};
  e.meta.content_hash = hash;
  e.meta.provenance = skill.provenance;
  versions.push_back(std::move(e));
  return versions.back().meta;
}

const InMemorySkillStore::Entry* InMemorySkillStore::as_of(const std::vector<Entry>& versions,
                                                          std::optional<int> iteration) const {
  if (versions.empty()) return nullptr;
  if (!iteration) return &versions.back();
  // The version current after the last put with iteration <= k.
  const Entry* best = nullptr;
  int best_it = 0;
  for (const auto& v : versions)
    for (int it : v.meta.iterations)
      if (it <= *iteration && it >= best_it) {
        best = &v;
        best_it = it;
      }
  return best;
}

Result<std::optional<Skill>> InMemorySkillStore::do_get(const TaskId& task, std::optional<int> as_of_iteration) {
  std::lock_guard lock(state_->mutex);
  auto it = state_->versions.find(task);
  if (it == state_->versions.end()) return std::optional<Skill>{};
  const Entry* e = as_of(it->second, as_of_iteration);
  return e ? std::optional<Skill>(e->skill) : std::optional<Skill>{};
}

Result<std::vector<Skill>> InMemorySkillStore::do_snapshot(std::optional<int> as_of_iteration) {
  std::lock_guard lock(state_->mutex);
  std::vector<Skill> out;
  for (const auto& [task, versions] : state_->versions)
    if (const Entry* e = as_of(versions, as_of_iteration)) out.push_back(e->skill);
  return out;
}

Result<std::vector<SkillVersion>> InMemorySkillStore::do_history(const TaskId& task) {
  std::lock_guard lock(state_->mutex);
  std::vector<SkillVersion> out;
  if (auto it = state_->versions.find(task); it != state_->versions.end())
    for (const auto& v : it->second) out.push_back(v.meta);
  return out;
}

Result<void> InMemorySkillStore::do_record_trial(const TaskId& task, int version, bool success,
                                                 const std::string& trial_key) {
  std::lock_guard lock(state_->mutex);
  auto it = state_->versions.find(task);
  if (it != state_->versions.end())
    for (auto& v : it->second)
      if (v.meta.version == version) {
        if (!trial_key.empty() && !v.trial_keys.insert(trial_key).second) return ok();  // counted already
        ++v.meta.trials;
        if (success) ++v.meta.successes;
        return ok();
      }
  return make_error(ErrorCode::not_found, "task '" + task + "' has no version " + std::to_string(version));
}

Result<std::vector<TaskId>> InMemorySkillStore::do_tasks() {
  std::lock_guard lock(state_->mutex);
  std::vector<TaskId> out;
  for (const auto& [task, versions] : state_->versions)
    if (!versions.empty()) out.push_back(task);
  return out;
}

}  // namespace vireskill::testing
