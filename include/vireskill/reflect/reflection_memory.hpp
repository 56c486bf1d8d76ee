#pragma once
// ReflectionMemory: Reflexion's bounded memory of verbal reflections, per
// task. The last-frame reflectors (LastFrameReflector, PerceptionReflector in
// last_frame mode) keep one; every failure they reflect on is remembered,
// those that ended on an error too, so a repair can see that the same
// reflection came back and not repeat a change that failed. Thread-safe.

#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/task.hpp"
#include "vireskill/export.hpp"

namespace vireskill::reflect {

class VIRESKILL_EXPORT ReflectionMemory {
 public:
  /// Keeps the last `capacity` reflections per task (>= 1; smaller is taken as 1).
  explicit ReflectionMemory(int capacity);
  ~ReflectionMemory();
  /// Remembers `reflection` on `task`; returns the ones remembered before it,
  /// newest first (at most capacity - 1): Diagnosis::earlier_reflections.
  std::vector<std::string> add(const TaskId& task, std::string reflection);
  /// The remembered reflections of a task, oldest first.
  [[nodiscard]] std::vector<std::string> of(const TaskId& task) const;
  void clear();

 private:
  struct State;  // the reflections per task, under a lock
  std::unique_ptr<State> state_;
};

}  // namespace vireskill::reflect
