// Loading task files and finding the built-in suite; PNG output.
#include "vireskill/sim/task_suite.hpp"

#include <stb/stb_image_write.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/task_files.hpp"
#include "sim/task_spec.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

namespace vireskill::sim {

namespace fs = std::filesystem;

Result<TaskDefinition> parse_task(std::string_view json_text, std::string_view source_path) {
  auto spec = detail::parse_task_spec(json_text);
  if (!spec) {
    if (source_path.empty()) return spec.error();
    return make_error(spec.error().code, std::string(source_path) + ": " + spec.error().message);
  }
  TaskDefinition def;
  def.task = spec->task;
  def.source_json = std::string(json_text);
  def.source_path = std::string(source_path);
  def.robot = spec->robot;
  return def;
}

std::string robot_for(const TaskDefinition& def, std::string_view option) {
  if (option != "auto") return option == "floating" ? "floating" : "panda";
  return def.robot == "floating" ? "floating" : "panda";
}

Result<std::string> robot_for_run(const std::vector<TaskDefinition>& defs, std::string_view option) {
  std::string robot = robot_for(TaskDefinition{}, option);
  const TaskDefinition* first = nullptr;
  for (const auto& d : defs) {
    const std::string r = robot_for(d, option);
    if (!first) {
      first = &d, robot = r;
    } else if (r != robot) {
      return make_error(ErrorCode::invalid_argument, "sim: task '" + first->task.id + "' runs on " + robot + " and '" + d.task.id +
                                                         "' on " + r + "; one run plans for one robot (give the robot: panda or floating)");
    }
  }
  return robot;
}

Result<TaskDefinition> load_task_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "sim: cannot read task file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return make_error(ErrorCode::io_error, "sim: error reading '" + path + "'");
  return parse_task(text.str(), path);
}

Result<std::vector<TaskDefinition>> load_task_directory(const std::string& directory) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec))
    return make_error(ErrorCode::io_error, "sim: task directory '" + directory + "' does not exist");
  auto files = detail::files_below(directory, ".json", "sim");
  if (!files) return files.error();
  std::vector<TaskDefinition> out;
  for (const auto& f : *files) {
    auto def = load_task_file(f.string());
    if (!def) return def.error();
    out.push_back(std::move(*def));
  }
  return detail::sorted_by_id(std::move(out), directory);
}

namespace detail {

Result<std::vector<fs::path>> files_below(const std::string& directory, const std::string& extension, const std::string& what) {
  std::error_code ec;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(directory, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_regular_file() && it->path().extension() == extension) files.push_back(it->path());
  if (ec) return make_error(ErrorCode::io_error, what + ": cannot list '" + directory + "': " + ec.message());
  return files;
}

Result<std::vector<TaskDefinition>> sorted_by_id(std::vector<TaskDefinition> tasks, const std::string& where) {
  std::sort(tasks.begin(), tasks.end(), [](const TaskDefinition& a, const TaskDefinition& b) { return a.task.id < b.task.id; });
  for (std::size_t i = 1; i < tasks.size(); ++i)
    if (tasks[i].task.id == tasks[i - 1].task.id)
      return make_error(ErrorCode::already_exists, "sim: task id '" + tasks[i].task.id + "' appears twice in " + where);
  return tasks;
}

}  // namespace detail

Result<std::string> builtin_tasks_directory() {
  std::error_code ec;
  if (const char* env = std::getenv("VIRESKILL_TASKS_DIR"); env && *env) {
    if (fs::is_directory(env, ec)) return std::string(env);
    return make_error(ErrorCode::not_found, std::string("sim: VIRESKILL_TASKS_DIR '") + env + "' is not a directory");
  }
  for (const char* dir : {VIRESKILL_SIM_BUILD_TASKS_DIR, VIRESKILL_SIM_INSTALL_TASKS_DIR})
    if (fs::is_directory(dir, ec)) return std::string(dir);
  return make_error(ErrorCode::not_found, "sim: the built-in task suite was not found; set VIRESKILL_TASKS_DIR");
}

Result<std::vector<TaskDefinition>> load_builtin_suite() {
  auto dir = builtin_tasks_directory();
  if (!dir) return dir.error();
  return load_task_directory(*dir);
}

Result<void> write_png(const std::string& path, const Frame& frame) {
  if (!frame.well_formed()) return make_error(ErrorCode::invalid_argument, "sim: malformed frame");
  if (!stbi_write_png(path.c_str(), frame.width, frame.height, 3, frame.rgb.data(), frame.width * 3))
    return make_error(ErrorCode::io_error, "sim: cannot write '" + path + "'");
  return ok();
}

}  // namespace vireskill::sim
