#include "vireskill/reflect/reflection_memory.hpp"

#include <deque>
#include <map>
#include <mutex>

namespace vireskill::reflect {

struct ReflectionMemory::State {
  std::size_t capacity = 1;
  mutable std::mutex mutex;
  std::map<TaskId, std::deque<std::string>> memory;
};

ReflectionMemory::ReflectionMemory(int capacity) : state_(std::make_unique<State>()) {
  state_->capacity = capacity < 1 ? 1 : static_cast<std::size_t>(capacity);
}
ReflectionMemory::~ReflectionMemory() = default;

std::vector<std::string> ReflectionMemory::add(const TaskId& task, std::string reflection) {
  std::lock_guard lock(state_->mutex);
  auto& m = state_->memory[task];
  std::vector<std::string> prior;
  for (auto it = m.rbegin(); it != m.rend() && prior.size() + 1 < state_->capacity; ++it) prior.push_back(*it);
  m.push_back(std::move(reflection));
  while (m.size() > state_->capacity) m.pop_front();
  return prior;
}

std::vector<std::string> ReflectionMemory::of(const TaskId& task) const {
  std::lock_guard lock(state_->mutex);
  auto it = state_->memory.find(task);
  return it == state_->memory.end() ? std::vector<std::string>{} : std::vector<std::string>(it->second.begin(), it->second.end());
}

void ReflectionMemory::clear() {
  std::lock_guard lock(state_->mutex);
  state_->memory.clear();
}

}  // namespace vireskill::reflect
