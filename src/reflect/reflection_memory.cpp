#include "vireskill/reflect/reflection_memory.hpp"

namespace vireskill::reflect {

std::vector<std::string> ReflectionMemory::add(const TaskId& task, std::string reflection) {
  std::lock_guard lock(mutex_);
  auto& m = memory_[task];
  std::vector<std::string> prior;
  for (auto it = m.rbegin(); it != m.rend() && prior.size() + 1 < capacity_; ++it) prior.push_back(*it);
  m.push_back(std::move(reflection));
  while (m.size() > capacity_) m.pop_front();
  return prior;
}

std::vector<std::string> ReflectionMemory::of(const TaskId& task) const {
  std::lock_guard lock(mutex_);
  auto it = memory_.find(task);
  return it == memory_.end() ? std::vector<std::string>{} : std::vector<std::string>(it->second.begin(), it->second.end());
}

void ReflectionMemory::clear() {
  std::lock_guard lock(mutex_);
  memory_.clear();
}

}  // namespace vireskill::reflect
