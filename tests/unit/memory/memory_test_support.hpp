#pragma once
// Helpers shared by the memory tests: temporary files and small skills.
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

#include "vireskill/core/plan.hpp"

namespace vireskill::test {

/// A fresh directory under the system temp dir, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("vireskill_memory_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// Waits for a forked child; true when it exited with status 0.
inline bool exited_cleanly(pid_t pid) {
  int status = 0;
  return ::waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

inline Skill make_skill(const std::string& task, std::vector<std::string> lines, const std::string& description = "") {
  Skill s;
  s.task_id = task;
  s.task_description = description.empty() ? "do " + task : description;
  for (auto& l : lines) {
    s.code[{LmpKind::composer, l}] = "composer_code_for('" + l + "')";
    s.plan.steps.push_back({std::move(l)});
  }
  s.code[{LmpKind::affordance, "a point 5cm above the cup"}] = "affordance_map = get_empty_affordance_map()";
  s.provenance = {.planner = "offline", .strategy = "vireskill", .prompt_version = "1", .round = 1, .iteration = 1, .seed = 42};
  return s;
}

}  // namespace vireskill::test
