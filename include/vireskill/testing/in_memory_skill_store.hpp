#pragma once
// InMemorySkillStore: the full SkillStore semantics (versions, iterations,
// snapshots, trial counters) kept in memory. For users' tests, and as the
// reference the SQLite store is checked against (tests/conformance/).
// Thread-safe.

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "vireskill/core/skill_store.hpp"

namespace vireskill::testing {

class VIRESKILL_EXPORT InMemorySkillStore final : public SkillStore {
 public:
  InMemorySkillStore();
  ~InMemorySkillStore() override;
  [[nodiscard]] std::size_t version_count() const;

 protected:
  Result<SkillVersion> do_put(const Skill& skill, int iteration) override;
  Result<std::optional<Skill>> do_get(const TaskId& task, std::optional<int> as_of_iteration) override;
  Result<std::vector<Skill>> do_snapshot(std::optional<int> as_of_iteration) override;
  Result<std::vector<SkillVersion>> do_history(const TaskId& task) override;
  Result<void> do_record_trial(const TaskId& task, int version, bool success, const std::string& trial_key) override;
  Result<std::vector<TaskId>> do_tasks() override;

 private:
  struct Entry {
    Skill skill;
    SkillVersion meta;
    std::set<std::string> trial_keys;  ///< keys of the trials counted in meta
  };
  const Entry* as_of(const std::vector<Entry>& versions, std::optional<int> iteration) const;

  struct State;  // the versions per task, under a lock
  std::unique_ptr<State> state_;
  std::map<TaskId, std::vector<Entry>> versions_;
};

}  // namespace vireskill::testing
