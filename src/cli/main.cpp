// vireskill — the command line: demo, train, eval, report, skills, tasks.
//
// Offline by default: the OfflinePlanner and the StateReflector stand in for
// the LLM and VLM (docs/cli.md). Strategies whose reflector needs a vision or
// language model say so instead of pretending. What a strategy runs on is
// built by loop::make_strategy_stack; this file parses options, runs one
// function per subcommand and prints.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "vireskill/core/json.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/report.hpp"
#include "vireskill/loop/run_directory.hpp"
#include "vireskill/loop/strategy_stack.hpp"
#include "vireskill/loop/study.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"
#include "vireskill/version.hpp"

using namespace vireskill;
namespace fs = std::filesystem;

namespace {

constexpr int kUsageError = 2;

// Messages quote paths, task files and stored bytes: keep the terminal safe.
int fail(const std::string& what, const Error& e) {
  std::fprintf(stderr, "vireskill: %s: %s\n", printable(what, 400).c_str(), printable(e.describe(), 2000).c_str());
  return 1;
}
int fail(const std::string& what) {
  std::fprintf(stderr, "vireskill: %s\n", printable(what, 2000).c_str());
  return kUsageError;
}

// ---- option values ------------------------------------------------------------

/// A CLI11 check that the value is a finite number of type T within [lo, hi],
/// with a message that says which of the three it is not.
template <class T>
CLI::Validator number_in(T lo, T hi) {
  auto range = [lo, hi] {
    if constexpr (std::is_floating_point_v<T>) {
      char a[32], b[32];
      std::snprintf(a, sizeof a, "%g", static_cast<double>(lo));
      std::snprintf(b, sizeof b, "%g", static_cast<double>(hi));
      return std::string(a) + ".." + b;
    } else {
      return std::to_string(lo) + ".." + std::to_string(hi);
    }
  };
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const std::string shown = "'" + printable(text, 40) + "'";
        T v{};
        const char* b = text.data();
        const char* e = text.data() + text.size();
        if constexpr (std::is_floating_point_v<T>) {
          char* end = nullptr;
          const double d = std::strtod(text.c_str(), &end);
          if (text.empty() || end != e) return shown + " is not a number";
          if (!std::isfinite(d)) return shown + " is not a finite number";
          v = static_cast<T>(d);
        } else {
          auto [p, ec] = std::from_chars(b, e, v);
          if (ec == std::errc::result_out_of_range) return shown + " is not in " + range();
          if (text.empty() || ec != std::errc() || p != e) return shown + " is not a whole number";
        }
        if (v < lo || v > hi) return shown + " is not in " + range();
        return {};
      },
      std::is_floating_point_v<T> ? "NUMBER in " + range() : "INT in " + range());
}

/// A CLI11 check that a path or locator is not empty (`--store ""` is no store).
CLI::Validator non_empty() {
  return CLI::Validator([](std::string& text) -> std::string { return text.empty() ? "must not be empty" : ""; },
                        "NON-EMPTY");
}

// ---- tasks -----------------------------------------------------------------

struct TaskSelection {
  std::vector<std::string> ids;
  std::vector<std::string> groups;
  std::string directory;  // "" = built-in suite
  std::string libero;     // LIBERO BDDL files (with `directory`: both)
};

Result<std::vector<sim::TaskDefinition>> select_tasks(const TaskSelection& sel) {
  auto suite = sim::load_task_sources(sel.directory, sel.libero);
  if (!suite) return suite;
  std::vector<sim::TaskDefinition> out;
  std::set<std::string> known, groups;
  for (const auto& d : *suite) known.insert(d.task.id), groups.insert(d.task.group);
  for (const auto& g : sel.groups)
    if (!groups.count(g)) {
      std::string all;
      for (const auto& x : groups) all += (all.empty() ? "" : ", ") + x;
      return make_error(ErrorCode::not_found, "unknown task group '" + g + "' (groups: " + all + ")");
    }
  for (const auto& id : sel.ids)
    if (!known.count(id))
      return make_error(ErrorCode::not_found, "unknown task '" + id + "' (see `vireskill tasks list`)");
  for (const auto& d : *suite) {
    const bool by_id = std::find(sel.ids.begin(), sel.ids.end(), d.task.id) != sel.ids.end();
    const bool by_group = std::find(sel.groups.begin(), sel.groups.end(), d.task.group) != sel.groups.end();
    if ((sel.ids.empty() && sel.groups.empty()) || by_id || by_group) out.push_back(d);
  }
  return out;
}

std::vector<Task> tasks_of(const std::vector<sim::TaskDefinition>& defs) {
  std::vector<Task> out;
  for (const auto& d : defs) out.push_back(d.task);
  return out;
}

// ---- the components of a run -------------------------------------------------

struct WorldOptions {
  int image = 0;  ///< --image; 0 = the default: 256 (the paper's) with LIBERO's tasks, else 128
  double frame_rate = 2.0;
  std::string tasks_directory;
  std::string libero_directory;
  std::string robot = "auto";  ///< --robot: what carries the gripper (docs/sim.md "The arm")
  /// The robot the executor plans for: --robot, or with "auto" what the
  /// run's tasks run on (the Panda unless they say otherwise; one for all).
  [[nodiscard]] Result<std::string> planned_robot(const std::vector<sim::TaskDefinition>& defs) const {
    return sim::robot_for_run(defs, robot);
  }
};

loop::EnvironmentFactory environment_factory(const WorldOptions& w) {
  return [w]() -> Result<std::unique_ptr<Environment>> {
    sim::MujocoEnvironmentOptions o;
    o.image_width = o.image_height = w.image;
    o.frame_rate_hz = w.frame_rate;
    o.tasks_directory = w.tasks_directory;
    o.libero_directory = w.libero_directory;
    o.robot = w.robot;
    auto env = sim::MujocoEnvironment::create(o);
    if (!env) return std::move(env).error();
    return std::unique_ptr<Environment>(std::move(*env));
  };
}

/// Where plans and reflections come from: offline rules, or a model endpoint.
struct ModelChoice {
  bool use_models = false;
  std::string config_file;  ///< "" = environment variables only
  std::string offline_reflector = "perception";  ///< without a model: "perception" or "oracle"
};

Result<ModelConfig> model_config(const ModelChoice& models) {
  ModelConfig cfg;
  if (!models.config_file.empty()) {
    auto f = model_config_from_file(models.config_file);
    if (!f) return std::move(f).error();
    cfg = *f;
  }
  return model_config_from_env(cfg);
}

/// `store` is a locator (a SQLite path or postgresql://...): memory/skill_memory.hpp.
Result<std::unique_ptr<loop::StrategyStack>> make_stack(const std::string& strategy, const std::string& store, int jobs,
                                                        const ModelChoice& models, bool read_only = false,
                                                        const std::string& robot = "auto") {
  loop::StrategyStackOptions o;
  o.strategy = strategy;
  o.store = store;
  o.read_only = read_only;
  o.executor = sim::executor_config(robot);
  o.jobs = jobs;
  o.offline_reflector = models.offline_reflector;
  if (models.use_models) {
    auto cfg = model_config(models);
    if (!cfg) return std::move(cfg).error();
    o.models = *cfg;
  }
  return loop::make_strategy_stack(o);
}

/// The memory `locator` names for `strategy` (a postgresql:// URL without
/// schema= means the strategy's schema); `must_exist`: a missing SQLite file
/// (or a 0-byte one, which SQLite would take for a new database) is
/// not_found instead of created.
Result<StoreLocator> memory_of(const std::string& locator, const std::string& strategy, bool must_exist) {
  auto named = loop::study_store_for(locator, {}, strategy, 1);
  if (!named) return std::move(named).error();
  auto parsed = parse_store_locator(*named);
  if (!parsed) return std::move(parsed).error();
  if (must_exist && parsed->kind == StoreLocator::Kind::sqlite && parsed->path != ":memory:") {
    std::error_code ec;
    if (!fs::exists(parsed->path, ec))
      return make_error(ErrorCode::not_found, "no skill database at '" + parsed->path + "'");
    if (fs::is_regular_file(parsed->path, ec) && fs::file_size(parsed->path, ec) == 0 && !ec)
      return make_error(ErrorCode::not_found, "no skill database at '" + parsed->path + "' (the file is empty, 0 bytes)");
  }
  return parsed;
}

/// `--db FILE` or `--store LOCATOR`, exactly one of them.
Result<std::string> db_or_store(const fs::path& db, const std::string& store) {
  if (store.empty() == db.empty())
    return make_error(ErrorCode::invalid_argument, "give the skill memory as --db FILE or --store LOCATOR (one of them)");
  return store.empty() ? db.string() : store;
}

// ---- progress ----------------------------------------------------------------

/// Text from task files, stored rows or the command line, as it may be shown
/// on a terminal: control characters, invalid UTF-8 and NUL escaped (`\x1b`),
/// cut at `max_bytes` — the one printer for such text (error messages use it too).
std::string shown(std::string_view untrusted, std::size_t max_bytes = 200) { return printable(untrusted, max_bytes); }

class Progress {
 public:
  Progress(std::string label, int total) : label_(shown(label, 80)), total_(total), tty_(isatty(2) != 0) {}
  /// `what` names a task (untrusted text): it is shown escaped.
  void tick(const std::string& what_raw, bool success) {
    const std::string what = shown(what_raw, 200);
    std::lock_guard lock(mutex_);
    ++done_;
    successes_ += success;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double eta = done_ > 0 ? elapsed / done_ * (total_ - done_) : 0.0;
    if (tty_) {
      const int width = 24, filled = total_ > 0 ? width * done_ / total_ : width;
      std::fprintf(stderr, "\r\033[K%s [%s%s] %d/%d  success %d/%d  ETA %4.0fs  %s", label_.c_str(),
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done_, total_, successes_, done_,
                   eta, what.c_str());
      if (done_ == total_) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "%s %d/%d %s %s (success %d/%d, ETA %.0f s)\n", label_.c_str(), done_, total_, what.c_str(),
                   success ? "ok" : "failed", successes_, done_, eta);
    }
  }

 private:
  std::string label_;
  int total_;
  bool tty_;
  std::mutex mutex_;
  int done_ = 0;
  int successes_ = 0;
  Clock::time_point start_ = Clock::now();
};

// ---- train / eval --------------------------------------------------------------

struct RunOptions {
  int rounds = 2;
  int iterations = 5;
  int trials = 5;
  int jobs = 1;
  std::uint64_t seed = 0;
  bool resume = true;
  bool reuse = true;
};

/// `label` names the memory in the progress lines (its name or locator; the
/// stack itself is only a vehicle for the executor and store).
Result<loop::EvaluationResult> evaluate(loop::StrategyStack& s, const std::vector<Task>& tasks, const WorldOptions& w,
                                        const RunOptions& o, const std::string& label) {
  loop::LoopComponents parts{s.planner.get(), s.executor.get(), s.store.get(), environment_factory(w)};
  loop::EvaluatorOptions eo;
  eo.snapshots = o.rounds * o.iterations;
  eo.trials = o.trials;
  eo.seed = o.seed;
  eo.jobs = o.jobs;
  eo.reuse_identical_versions = o.reuse;
  Progress progress("eval  " + label, static_cast<int>(tasks.size()) * eo.snapshots);
  eo.on_snapshot = [&](const TaskId& t, int k, int succ, int n) {
    progress.tick(t + " snapshot " + std::to_string(k) + " " + std::to_string(succ) + "/" + std::to_string(n), succ > 0);
  };
  loop::Evaluator ev(parts, eo);
  return ev.run(tasks);
}

struct StrategiesRun {
  std::vector<std::string> strategies;
  fs::path out;
  bool fresh = false;
  bool wait = false;  ///< wait for another run's lock on `out` instead of refusing
  std::string title;
  std::string store;  ///< "" = <out>/<strategy>.db; else loop::StudyOptions::store
};

/// Trains and evaluates each strategy into `out/<strategy>.db` (loop::run_study),
/// writes the report and prints the table: the body of `demo` and `train`.
/// The one place the exit status of a run that ran is decided (docs/cli.md
/// "Exit status"): 0 when it did what was asked, kRanWithErrors when some
/// iterations or evaluations failed for reasons other than the task itself,
/// with the counts as the last line.
constexpr int kRanWithErrors = 3;
int exit_status(const loop::RunErrors& e) {
  if (e.total() == 0) return 0;
  std::printf("completed with %d errors: %d iterations could not run, %d failures not diagnosed, %d evaluation "
              "trials could not run\n",
              e.total(), e.iterations, e.not_diagnosed, e.evaluation_trials);
  return kRanWithErrors;
}

int run_strategies(const StrategiesRun& job, const std::vector<sim::TaskDefinition>& defs, const WorldOptions& w,
                   const RunOptions& o, const ModelChoice& models) {
  const auto t0 = Clock::now();
  loop::StudyOptions so;
  so.strategies = job.strategies;
  so.out = job.out;
  so.rounds = o.rounds;
  so.iterations = o.iterations;
  so.trials = o.trials;
  so.jobs = o.jobs;
  so.seed = o.seed;
  so.fresh = job.fresh;
  so.resume = o.resume;
  so.wait = job.wait;
  so.wait_hint = "--wait";
  so.title = job.title;
  so.store = job.store;
  std::string sources = w.tasks_directory;
  if (!w.libero_directory.empty())
    sources += (sources.empty() ? "" : " and ") + std::string("LIBERO's BDDL files in ") + w.libero_directory +
               ", planner settings frozen (not tuned on them)";
  auto robot = w.planned_robot(defs);
  if (!robot) return fail("--robot", robot.error());
  so.notes = "World: MuJoCo (" + (sources.empty() ? std::string("built-in suite") : sources) + "), " +
             (*robot == "panda" ? std::string("the Franka Panda arm") : std::string("the floating gripper")) + ".";
  so.executor = sim::executor_config(*robot);
  so.offline_reflector = models.offline_reflector;
  if (models.use_models) {
    auto cfg = model_config(models);
    if (!cfg) return fail("model config", cfg.error());
    so.models = *cfg;
  }
  const int total = static_cast<int>(defs.size()) * o.rounds * o.iterations;
  std::unique_ptr<Progress> training, evaluation;
  std::atomic<int> errors_shown{0};
  so.on_strategy = [&](const std::string& name, const loop::StrategyStack&) {
    training = std::make_unique<Progress>("train " + name, total);
    evaluation = std::make_unique<Progress>("eval  " + name, static_cast<int>(defs.size()) * o.rounds * o.iterations);
  };
  so.on_iteration = [&](const std::string&, const loop::IterationRecord& r) {
    training->tick(r.task + " it " + std::to_string(r.iteration) + " " + std::string(to_string(r.action)), r.success);
    // Nothing could run (a dead endpoint, a bad task): say why, a few times.
    if (r.action == loop::IterationAction::error && r.error && errors_shown.fetch_add(1) < 3)
      std::fprintf(stderr, "\n  %s iteration %d: %s\n", shown(r.task).c_str(), r.iteration,
                   printable(r.error->describe(), 1000).c_str());
  };
  so.on_snapshot = [&](const std::string&, const TaskId& t, int k, int succ, int n) {
    evaluation->tick(t + " snapshot " + std::to_string(k) + " " + std::to_string(succ) + "/" + std::to_string(n), succ > 0);
  };
  if (job.wait) std::fprintf(stderr, "waiting for the lock on %s ...\n", job.out.string().c_str());
  auto report = loop::run_study(tasks_of(defs), environment_factory(w), so);
  if (!report) return fail(report.error().code == ErrorCode::busy ? "output directory" : "study", report.error());
  std::printf("\nSuccess rate at the last iteration (%d trials per task):\n\n%s\n", o.trials,
              loop::format_table(loop::last_iteration_table(*report)).c_str());
  for (const auto& run : report->runs) {
    int calls = 0, replans = 0;
    for (const auto& r : run.training.records) calls += r.model_calls(), replans += r.action == loop::IterationAction::replanned;
    std::printf("  %-22s training %6.1f s, evaluation %6.1f s, %d replans, %d model calls, planner calls %d in training "
                "and %d in evaluation%s\n",
                run.strategy.c_str(), run.training_seconds, run.evaluation_seconds, replans, calls,
                run.training_planner_calls(), run.evaluation_planner_calls,
                run.failures_not_diagnosed() ? (", " + std::to_string(run.failures_not_diagnosed()) + " failures not diagnosed").c_str()
                                             : "");
  }
  std::printf("\nReport: %s\nTotal time: %.1f s\n", (job.out / "report.html").string().c_str(),
              std::chrono::duration<double>(Clock::now() - t0).count());
  return exit_status(loop::run_errors(*report));
}

std::vector<std::string> split_list(const std::vector<std::string>& in) {
  std::vector<std::string> out;
  for (const auto& s : in) {
    std::size_t b = 0;
    while (b <= s.size()) {
      const auto e = s.find(',', b);
      const std::string part = s.substr(b, e == std::string::npos ? std::string::npos : e - b);
      if (!part.empty()) out.push_back(part);
      if (e == std::string::npos) break;
      b = e + 1;
    }
  }
  return out;
}

/// The --strategy list, each strategy once (two identical columns compare nothing).
Result<std::vector<std::string>> strategy_list(const std::vector<std::string>& in) {
  auto out = split_list(in);
  std::set<std::string> seen;
  for (const auto& name : out)
    if (!seen.insert(name).second)
      return make_error(ErrorCode::invalid_argument, "--strategy: '" + printable(name, 80) + "' is given twice");
  return out;
}

// ---- subcommands -----------------------------------------------------------------

/// Every option of every subcommand, filled by the parser.
struct CommandLine {
  WorldOptions world;
  RunOptions run;
  TaskSelection tasks;
  std::string models_file;
  bool offline = false;
  std::string reflector = "perception";
  bool wait = false;
  // demo
  fs::path demo_out = "out/demo";
  bool demo_full = false;
  // train
  std::vector<std::string> strategies{"vireskill"};
  fs::path out = "out/run";
  bool fresh = false;
  // eval
  fs::path eval_db;
  std::string store;  ///< --store of train, eval and skills
  std::string strategy = "vireskill";  ///< eval and skills: whose schema a bare postgresql:// URL means
  // report
  std::vector<std::string> report_dbs;
  std::vector<std::string> report_stores;
  fs::path report_out = "out/report";
  // skills
  fs::path skills_db;
  std::string show_task;
  std::optional<int> as_of;
  fs::path export_file;
  fs::path import_file;
  bool partial = false;
  std::string copy_from, copy_to;
  bool copy_latest = false;
  // tasks
  std::string task_id;
  fs::path png;
  std::uint64_t show_seed = 0;
  fs::path import_out;
  std::vector<std::string> import_sources;

  [[nodiscard]] ModelChoice model_choice() const {
    ModelChoice m;
    m.config_file = models_file;
    m.use_models = !offline && (!models_file.empty() || model_configured_in_env());
    m.offline_reflector = reflector;
    return m;
  }
};

int cmd_tasks(const CommandLine& c, bool list) {
  auto suite = select_tasks(c.tasks);
  if (!suite) return fail("tasks", suite.error());
  if (list) {
    for (const auto& d : *suite)
      std::printf("%-40s %-8s %s\n", shown(d.task.id).c_str(), shown(d.task.group, 80).c_str(),
                  shown(d.task.description, 1000).c_str());
    return 0;
  }
  for (const auto& d : *suite)
    if (d.task.id == c.task_id) {
      std::printf("%s\n", d.source_json.c_str());
      if (c.png.empty()) return 0;
      // The world lives, renders and is destroyed on a thread of its own, as
      // in train and eval: no GL state stays on the main thread.
      Result<Frame> view = make_error(ErrorCode::internal, "not rendered");
      std::string what = "tasks show --png";
      std::thread([&] {
        sim::MujocoEnvironmentOptions o;
        o.image_width = o.image_height = c.world.image;
        o.robot = c.world.robot;
        auto env = sim::MujocoEnvironment::create(o);
        if (!env) return void(view = std::move(env).error());
        if (auto r = (*env)->reset(d, c.show_seed); !r) {
          what = "building " + d.task.id;
          view = std::move(r).error();
          return;
        }
        auto rendered = (*env)->render("front", false);
        if (!rendered) return void(view = std::move(rendered).error());
        view = std::move(rendered->color);
      }).join();
      if (!view) return fail(what, view.error());
      if (auto g = check_write_destination(c.png); !g) return fail("tasks show --png", g.error());
      if (auto w = sim::write_png(c.png.string(), *view); !w) return fail("tasks show --png", w.error());
      std::fprintf(stderr, "wrote %s (seed %llu)\n", shown(c.png.string(), 400).c_str(), static_cast<unsigned long long>(c.show_seed));
      return 0;
    }
  return fail("unknown task '" + c.task_id + "' (see `vireskill tasks list`)");
}

/// `tasks import`: LIBERO BDDL files (or directories of them) -> task JSON files under --out/<group>/.
int cmd_tasks_import(const CommandLine& c) {
  std::vector<sim::TaskDefinition> defs;
  for (const auto& source : c.import_sources) {
    std::error_code ec;
    if (fs::is_directory(source, ec)) {
      auto all = sim::load_libero_directory(source);
      if (!all) return fail("tasks import", all.error());
      for (auto& d : *all) defs.push_back(std::move(d));
    } else {
      auto one = sim::import_bddl_file(source);
      if (!one) return fail("tasks import", one.error());
      defs.push_back(std::move(*one));
    }
  }
  for (const auto& d : defs) {
    const fs::path file = c.import_out / (d.task.id + ".json");
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    std::ofstream out(file);
    if (!out || !(out << d.source_json << "\n")) return fail("cannot write '" + file.string() + "'");
  }
  std::map<std::string, int> per_group;
  for (const auto& d : defs) ++per_group[d.task.group];
  std::string groups;
  for (const auto& [g, n] : per_group) groups += (groups.empty() ? "" : ", ") + g + " " + std::to_string(n);
  std::printf("imported %zu tasks (%s) into %s\n", defs.size(), shown(groups, 2000).c_str(),
              shown(c.import_out.string(), 400).c_str());
  return 0;
}

enum class SkillsAction { list, show, export_lines, import_lines, copy };

/// `skills copy FROM TO`: every version at every iteration (or the latest
/// only), with trial counters, through the JSON-lines form both stores share.
int cmd_skills_copy(const CommandLine& c) {
  auto from_locator = memory_of(c.copy_from, c.strategy, true);
  if (!from_locator) return fail("skills copy: FROM", from_locator.error());
  auto from = open_skill_memory(to_string(*from_locator), {.create_if_missing = false, .read_only = true});
  if (!from) return fail("skills copy: opening " + c.copy_from, from.error());
  auto to_locator = memory_of(c.copy_to, c.strategy, false);
  if (!to_locator) return fail("skills copy: TO", to_locator.error());
  // Copying a memory onto itself would replay every trial twice: a SQLite TO
  // that is FROM's file (by inode, whatever its spelling), or a PostgreSQL TO
  // on the same server, database and schema, is refused before any write.
  if (to_locator->kind == StoreLocator::Kind::sqlite)
    if (auto g = check_write_destination(to_locator->path); !g) return fail("skills copy: TO", g.error());
  auto to = open_skill_memory(to_string(*to_locator));
  if (!to) return fail("skills copy: opening " + c.copy_to, to.error());
  if (to_locator->kind == StoreLocator::Kind::postgresql && (*to)->location() == (*from)->location())
    return fail("skills copy: TO", make_error(ErrorCode::invalid_argument,
                                              "'" + c.copy_to + "' is the memory FROM names ('" + c.copy_from + "', " +
                                                  (*from)->location() + "); copy into another one"));
  std::stringstream lines;
  ExportOptions eo;
  eo.scope = c.copy_latest ? ExportOptions::Scope::latest : ExportOptions::Scope::history;
  auto out = export_skills(**from, lines, eo);
  if (!out) return fail("skills copy: reading " + (*from)->location(), out.error());
  auto in = import_skills(**to, lines);  // all or nothing: every record is checked before the first put
  if (!in) return fail("skills copy: writing " + (*to)->location(), in.error());
  std::printf("copied %zu records of %zu tasks from %s to %s\n", in->records, out->tasks,
              printable((*from)->location()).c_str(), printable((*to)->location()).c_str());
  return 0;
}

int cmd_skills(const CommandLine& c, SkillsAction action) {
  if (action == SkillsAction::copy) return cmd_skills_copy(c);
  const bool reading = action != SkillsAction::import_lines;
  auto chosen = db_or_store(c.skills_db, c.store);
  if (!chosen) return fail("skills", chosen.error());
  auto locator = memory_of(*chosen, c.strategy, reading);
  if (!locator) return fail("skills", locator.error());
  const std::string where = to_string(*locator);
  // Listing, showing and exporting never write: they work on a memory the user may only read.
  auto store = open_skill_memory(where, {.create_if_missing = !reading, .read_only = reading});
  if (!store) return fail("opening " + where, store.error());
  switch (action) {
    case SkillsAction::list: {
      auto ids = (*store)->tasks();
      if (!ids) return fail("skills list", ids.error());
      for (const auto& id : *ids) {
        auto h = (*store)->history(id);
        if (!h) return fail("skills list", h.error());
        for (const auto& v : *h) {
          std::string its;
          for (int i : v.iterations) its += (its.empty() ? "" : ",") + std::to_string(i);
          std::printf("%-40s v%-3d iterations %-14s %s by %s/%s, trials %d/%d\n", printable(id, 80).c_str(), v.version,
                      its.c_str(), v.content_hash.c_str(), printable(v.provenance.planner, 60).c_str(),
                      printable(v.provenance.strategy, 60).c_str(), v.successes, v.trials);
        }
      }
      return 0;
    }
    case SkillsAction::show: {
      auto s = (*store)->get(c.show_task, c.as_of);
      if (!s) return fail("skills show", s.error());
      if (!*s) return fail("no skill for task '" + c.show_task + "' in " + (*store)->location());
      std::printf("%s\n", to_json(**s).c_str());
      return 0;
    }
    case SkillsAction::export_lines: {
      std::ofstream file;
      std::ostream* os = &std::cout;
      // Written beside the destination and renamed over it at the end, so a
      // failed export leaves whatever the file held before.
      const fs::path temporary = c.export_file.string() + ".partial";
      if (c.export_file != "-") {
        // Never truncate the database being read (or any other one open here), however its path is spelled.
        if (auto g = check_write_destination(c.export_file); !g) return fail("skills export", g.error());
        if (auto g = check_write_destination(temporary); !g) return fail("skills export", g.error());
        file.open(temporary, std::ios::binary | std::ios::trunc);
        if (!file) return fail("cannot write '" + printable(temporary.string()) + "'");
        os = &file;
      }
      ExportOptions eo;
      eo.partial = c.partial;
      auto r = export_skills(**store, *os, eo);
      if (file.is_open()) {
        file.close();
        std::error_code ec;
        if (r && !file) r = Error{ErrorCode::io_error, "writing '" + printable(temporary.string()) + "' failed"};
        if (r) fs::rename(temporary, c.export_file, ec);
        if (r && ec) r = Error{ErrorCode::io_error, "cannot rename the export into '" + printable(c.export_file.string()) + "': " + ec.message()};
        if (!r) fs::remove(temporary, ec);
      }
      if (!r) return fail("skills export", r.error());
      std::fprintf(stderr, "exported %zu records of %zu tasks\n", r->records, r->tasks);
      for (const auto& p : r->problems)
        std::fprintf(stderr, "  %s%s: %s\n", printable(p.task, 200).c_str(),
                     p.iteration > 0 ? (" as of iteration " + std::to_string(p.iteration)).c_str() : "",
                     printable(p.error.describe()).c_str());
      if (r->problems.empty()) return 0;
      std::fprintf(stderr, "completed with %zu errors: %zu records could not be read\n", r->problems.size(),
                   r->problems.size());
      return kRanWithErrors;
    }
    case SkillsAction::import_lines: {
      std::ifstream in(c.import_file);
      ImportOptions io;
      io.partial = c.partial;
      auto r = import_skills(**store, in, io);
      if (!r) return fail("skills import", r.error());
      std::printf("imported %zu records (%zu skipped)\n", r->records, r->skipped);
      for (const auto& p : r->problems) std::printf("  line %zu: %s\n", p.line, printable(p.error.describe()).c_str());
      if (r->problems.empty()) return 0;
      std::printf("completed with %zu errors: %zu lines could not be imported\n", r->problems.size(),
                  r->problems.size());
      return kRanWithErrors;
    }
    case SkillsAction::copy:
      break;
  }
  return 0;
}

int cmd_demo(CommandLine& c) {
  TaskSelection subset;
  subset.libero = c.tasks.libero;
  if (!c.demo_full && subset.libero.empty())
    subset.ids = {"object/red_block_in_basket", "spatial/bowl_left_of_plate_on_plate", "goal/push_plate_to_front",
                  "long/both_cups_on_tray", "rlbench/rubbish_in_bin", "rlbench/push_button"};
  auto defs = select_tasks(subset);
  if (!defs) return fail("tasks", defs.error());
  if (!c.demo_full && !subset.libero.empty()) {
    // LIBERO: the first task of each suite.
    std::vector<sim::TaskDefinition> firsts;
    std::set<std::string> seen;
    for (auto& d : *defs)
      if (seen.insert(d.task.group).second) firsts.push_back(std::move(d));
    *defs = std::move(firsts);
  }
  std::printf("vireskill %s demo: %zu tasks x the six strategies of the paper's Table I, %d rounds x %d iterations, %d "
              "trials, %d jobs\n",
              version_string(), defs->size(), c.run.rounds, c.run.iterations, c.run.trials, c.run.jobs);
  StrategiesRun job{loop::known_strategy_names(), c.demo_out, true, c.wait, "vireskill demo"};
  return run_strategies(job, *defs, c.world, c.run, c.model_choice());
}

int cmd_train(const CommandLine& c, const std::vector<sim::TaskDefinition>& defs) {
  auto strategies = strategy_list(c.strategies);
  if (!strategies) return fail("train", strategies.error());
  StrategiesRun job{*strategies, c.out, c.fresh, c.wait, "vireskill train", c.store};
  return run_strategies(job, defs, c.world, c.run, c.model_choice());
}

int cmd_eval(const CommandLine& c, const std::vector<sim::TaskDefinition>& defs) {
  auto chosen = db_or_store(c.eval_db, c.store);
  if (!chosen) return fail("eval", chosen.error());
  auto memory = memory_of(*chosen, c.strategy, true);
  if (!memory) return fail("eval", memory.error());
  // Evaluation only reads (docs/cli.md): no trial counters, no embedding cache rows.
  auto robot = c.world.planned_robot(defs);
  if (!robot) return fail("--robot", robot.error());
  auto stack = make_stack("voxposer", to_string(*memory), c.run.jobs, {}, /*read_only=*/true, *robot);
  if (!stack) return fail("eval", stack.error());
  auto r = evaluate(**stack, tasks_of(defs), c.world, c.run, shown(*chosen));
  if (!r) return fail("eval", r.error());
  for (const auto& d : defs) {
    const auto* last = r->find(d.task.id, c.run.rounds * c.run.iterations);
    std::printf("%-40s %s\n", shown(d.task.id).c_str(),
                last && last->has_skill ? (std::to_string(last->successes) + "/" + std::to_string(last->trials)).c_str()
                                        : "no skill");
  }
  const auto curve = r->learning_curve();
  std::printf("mean success rate by snapshot:");
  for (double v : curve) std::printf(" %.2f", v);
  std::printf("\n");
  loop::RunErrors errors;
  for (const auto& s : r->scores) errors.evaluation_trials += s.errors;
  return exit_status(errors);
}

int cmd_report(const CommandLine& c, const std::vector<sim::TaskDefinition>& defs) {
  loop::ReportInput report;
  report.title = "vireskill report";
  report.tasks = tasks_of(defs);
  report.snapshots = c.run.rounds * c.run.iterations;
  report.trials = c.run.trials;
  report.seed = c.run.seed;
  loop::RunDirectoryLockOptions lo;
  lo.wait = c.wait;
  lo.wait_hint = "--wait";
  lo.holder_description = "vireskill report";
  auto lock = loop::RunDirectoryLock::acquire(c.report_out, lo);
  if (!lock) return fail("output directory", lock.error());
  // NAME=LOCATOR from --db and --store; a bare postgresql:// URL in --store
  // stands for the memories of the --strategy list (one schema each).
  std::vector<std::pair<std::string, std::string>> memories;
  for (const auto& spec : c.report_dbs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0) return fail("--db takes NAME=PATH, got '" + spec + "'");
    memories.emplace_back(spec.substr(0, eq), spec.substr(eq + 1));
  }
  for (const auto& spec : c.report_stores) {
    const auto eq = spec.find('='), colon = spec.find(':');
    if (eq != std::string::npos && eq > 0 && (colon == std::string::npos || eq < colon)) {
      memories.emplace_back(spec.substr(0, eq), spec.substr(eq + 1));
      continue;
    }
    auto strategies = strategy_list(c.strategies);
    if (!strategies) return fail("report", strategies.error());
    for (const auto& name : *strategies) memories.emplace_back(name, spec);
  }
  if (memories.empty()) return fail("report: give the memories as --db NAME=PATH or --store [NAME=]LOCATOR");
  std::set<std::string> names;
  for (const auto& m : memories)
    if (!names.insert(m.first).second)
      return fail("report", make_error(ErrorCode::invalid_argument,
                                       "the memory name '" + printable(m.first, 80) + "' is given twice"));
  for (const auto& [name, spec] : memories) {
    auto memory = memory_of(spec, name, true);
    if (!memory) return fail("report: " + name, memory.error());
    auto robot = c.world.planned_robot(defs);
    if (!robot) return fail("--robot", robot.error());
    auto stack = make_stack("voxposer", to_string(*memory), c.run.jobs, {}, /*read_only=*/true, *robot);
    if (!stack) return fail("report", stack.error());
    loop::StrategyRun sr;
    sr.strategy = name;
    auto r = evaluate(**stack, report.tasks, c.world, c.run, shown(name));
    if (!r) return fail("report", r.error());
    sr.evaluation = std::move(*r);
    report.runs.push_back(std::move(sr));
  }
  if (auto w = loop::write_report(report, c.report_out); !w) return fail("writing the report", w.error());
  std::printf("%s\nReport: %s\n", loop::format_table(loop::last_iteration_table(report)).c_str(),
              (c.report_out / "report.html").string().c_str());
  return exit_status(loop::run_errors(report));
}

/// An unknown first word gets named, with the commands there are (CLI11
/// alone says only that a subcommand is required).
std::optional<int> unknown_command(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return std::nullopt;
  const std::string word = argv[1];
  std::string all;
  for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_name() == word) return std::nullopt;
    all += (all.empty() ? "" : ", ") + sub->get_name();
  }
  return fail("unknown command '" + word + "' (commands: " + all + "; see vireskill --help)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vireskill — LLM-based lifelong robot manipulation planning with skill memory"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version_string()));

  CommandLine c;
  auto add_tasks = [&](CLI::App* s) {
    s->add_option("--tasks", c.tasks.ids, "task ids (comma-separated or repeated); default: all")->delimiter(',');
    s->add_option("--group", c.tasks.groups, "task groups (object, spatial, goal, long, rlbench; LIBERO: libero_object, libero_spatial, libero_goal, libero_10, ...)")->delimiter(',');
    s->add_option("--tasks-dir", c.tasks.directory, "a directory of task JSON files instead of the built-in suite");
    s->add_option("--libero", c.tasks.libero,
                  "a directory of LIBERO BDDL task files (recursively; groups are their directories' names)")
        ->check(CLI::ExistingDirectory);
  };
  auto add_models = [&](CLI::App* s) {
    s->add_option("--models", c.models_file, "model endpoint config (JSON, docs/models.md); default: environment variables")
        ->check(CLI::ExistingFile);
    s->add_flag("--offline", c.offline,
                "ignore any configured endpoint: the offline planner, and perception from the frames for reflection");
    s->add_option("--reflector", c.reflector,
                  "offline reflection: perception (depth + instance masks of the frames, default), oracle "
                  "(privileged simulator state) or auto (the best the world's sensors support)")
        ->check(CLI::IsMember({"perception", "oracle", "auto"}));
  };
  auto add_wait = [&](CLI::App* s) {
    s->add_flag("--wait", c.wait, "if another run holds the output directory, wait for it instead of refusing");
  };
  auto add_run = [&](CLI::App* s) {
    s->add_option("--rounds", c.run.rounds, "training rounds")->check(number_in(1, 100));
    s->add_option("--iterations", c.run.iterations, "iterations per round")->check(number_in(1, 100));
    s->add_option("--trials", c.run.trials, "evaluation trials per snapshot")->check(number_in(1, 1000));
    s->add_option("--jobs,-j", c.run.jobs, "parallel workers (one MuJoCo world each)")->check(number_in(1, 64));
    s->add_option("--seed", c.run.seed, "base seed of every environment and planner seed")
        ->check(number_in<std::uint64_t>(0, UINT64_MAX));
    s->add_option("--image", c.world.image,
                  "camera resolution (square; default 256 with --libero, LIBERO's agentview as the paper uses it, else 128)")
        ->check(number_in(32, 1024));
    s->add_option("--robot", c.world.robot,
                  "what carries the gripper: auto (default: what the tasks say, the Franka Panda arm unless they say "
                  "otherwise), panda or floating (the floating gripper)")
        ->check(CLI::IsMember({"auto", "floating", "panda"}));
    s->add_option("--frame-rate", c.world.frame_rate, "recorded frames per simulated second")
        ->check(number_in(0.0, 60.0));
  };

  auto* demo = app.add_subcommand("demo", "train and evaluate the six strategies of the paper's Table I on a representative subset");
  demo->add_option("--out", c.demo_out, "output directory (databases, journals, report)");
  demo->add_flag("--full", c.demo_full, "the whole built-in suite instead of the subset (slow)");
  demo->add_option("--libero", c.tasks.libero, "LIBERO BDDL files: the first task of each suite instead of the built-in subset")
      ->check(CLI::ExistingDirectory);
  add_run(demo);
  add_models(demo);
  add_wait(demo);
  c.run.jobs = 2;

  auto* tr = app.add_subcommand("train", "train strategies and evaluate their snapshots (Algorithms 1 and 2)");
  tr->add_option("--strategy,-s", c.strategies,
                 "strategies (comma-separated): voxposer, retry, reflexion, reflect, vireskill, vireskill-no-transfer")
      ->delimiter(',');
  tr->add_option("--out", c.out, "output directory: <strategy>.db, journals, report.html/json");
  tr->add_flag("--fresh", c.fresh, "delete earlier databases and journals in --out (default: resume; a --store is never deleted)");
  tr->add_option("--store", c.store,
                 "keep the skill memories in this store instead of <out>/<strategy>.db: postgresql://... (shared "
                 "by many trainers; one schema per strategy unless the URL names one with schema=), or a SQLite "
                 "file for one strategy")->check(non_empty());
  add_tasks(tr);
  add_run(tr);
  add_models(tr);
  add_wait(tr);

  auto* ev = app.add_subcommand("eval", "evaluate the snapshots of one skill database (Algorithm 2)");
  ev->add_option("--db", c.eval_db, "skill database file")->check(non_empty());
  ev->add_option("--store", c.store, "or a store locator: a SQLite path or postgresql://...[?schema=NAME]")->check(non_empty());
  ev->add_option("--strategy", c.strategy, "with a postgresql:// URL without schema=: the strategy whose schema to read");
  add_tasks(ev);
  add_run(ev);
  ev->add_flag("!--no-reuse", c.run.reuse, "evaluate identical skill versions again in every snapshot");

  auto* rep = app.add_subcommand("report", "evaluate databases and write a comparison report");
  rep->add_option("--db", c.report_dbs, "NAME=PATH of a strategy's skill database (repeat)")->check(non_empty());
  rep->add_option("--store", c.report_stores,
                  "NAME=LOCATOR of a strategy's memory, or a postgresql:// URL holding the --strategy list's "
                  "memories (repeat)")->check(non_empty());
  rep->add_option("--strategy,-s", c.strategies, "with a bare --store URL: the strategies to report (comma-separated)")
      ->delimiter(',');
  rep->add_option("--out", c.report_out, "output directory");
  add_tasks(rep);
  add_run(rep);
  add_wait(rep);

  auto* skills = app.add_subcommand("skills", "inspect, export and import a skill database");
  skills->require_subcommand(1);
  skills->add_option("--db", c.skills_db, "skill database file")->check(non_empty());
  skills->add_option("--store", c.store, "or a store locator: a SQLite path or postgresql://...[?schema=NAME]")->check(non_empty());
  skills->add_option("--strategy", c.strategy,
                     "with a postgresql:// URL without schema=: the strategy whose schema to use (default vireskill)");
  auto* sk_list = skills->add_subcommand("list", "every task's versions");
  auto* sk_show = skills->add_subcommand("show", "one task's latest skill (plan and code) as JSON");
  sk_show->add_option("task", c.show_task, "task id")->required();
  sk_show->add_option("--as-of", c.as_of, "the version stored as of this training iteration")
      ->check(number_in(0, 1'000'000));
  auto* sk_export = skills->add_subcommand("export", "write every version as JSON lines");
  sk_export->add_option("file", c.export_file, "output file ('-' = standard output)")->required();
  sk_export->add_flag("--partial", c.partial, "export the readable records and list the unreadable ones");
  auto* sk_import = skills->add_subcommand("import", "read JSON lines written by export");
  sk_import->add_option("file", c.import_file, "input file")->required()->check(CLI::ExistingFile);
  sk_import->add_flag("--partial", c.partial, "import the good lines and list the bad ones");
  auto* sk_copy = skills->add_subcommand("copy", "copy every version (and trial counters) from one store to another");
  sk_copy->add_option("from", c.copy_from, "source: a SQLite path or postgresql://...")->required();
  sk_copy->add_option("to", c.copy_to, "destination (created if missing)")->required();
  sk_copy->add_flag("--latest", c.copy_latest, "only each task's latest skill");

  auto* tasks = app.add_subcommand("tasks", "the task suite");
  tasks->require_subcommand(1);
  auto* tk_list = tasks->add_subcommand("list", "every task: id, group, instruction");
  auto* tk_show = tasks->add_subcommand("show", "one task's definition");
  tk_show->add_option("task", c.task_id, "task id")->required();
  add_tasks(tk_list);
  tk_show->add_option("--tasks-dir", c.tasks.directory, "a directory of task JSON files");
  tk_show->add_option("--libero", c.tasks.libero, "a directory of LIBERO BDDL task files")->check(CLI::ExistingDirectory);
  tk_show->add_option("--png", c.png, "also build the scene and write the front camera's view as PNG");
  tk_show->add_option("--seed", c.show_seed, "the scene's seed (with --png)")->check(number_in<std::uint64_t>(0, UINT64_MAX));
  tk_show->add_option("--image", c.world.image, "PNG size (square)")->check(number_in(32, 1024));
  tk_show->add_option("--robot", c.world.robot, "auto (the task's own), floating or panda: what holds the gripper in the picture")
      ->check(CLI::IsMember({"auto", "floating", "panda"}));
  auto* tk_import = tasks->add_subcommand("import", "convert LIBERO BDDL files into task JSON files (with libero_source)");
  tk_import->add_option("--out", c.import_out, "output directory: <out>/<group>/<task>.json")->required();
  tk_import->add_option("sources", c.import_sources, "BDDL files or directories of them")->required();

  if (auto bad = unknown_command(app, argc, argv)) return *bad;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  if (c.world.image == 0) c.world.image = c.tasks.libero.empty() ? 128 : 256;
  if (*tk_import) return cmd_tasks_import(c);
  if (*tasks) return cmd_tasks(c, static_cast<bool>(*tk_list));
  if (*skills) {
    const SkillsAction a = *sk_list     ? SkillsAction::list
                           : *sk_show   ? SkillsAction::show
                           : *sk_export ? SkillsAction::export_lines
                           : *sk_copy   ? SkillsAction::copy
                                        : SkillsAction::import_lines;
    return cmd_skills(c, a);
  }
  c.world.tasks_directory = c.tasks.directory;
  c.world.libero_directory = c.tasks.libero;
  if (*demo) return cmd_demo(c);

  auto defs = select_tasks(c.tasks);
  if (!defs) return fail("tasks", defs.error());
  if (defs->empty()) {
    std::string why = "the selection matched nothing";
    if (!c.tasks.libero.empty())
      why = "the LIBERO directory '" + c.tasks.libero + "' holds no task files (LIBERO's .bddl files, in suite folders)";
    else if (!c.tasks.directory.empty())
      why = "the tasks directory '" + c.tasks.directory + "' holds no task files (*.json, docs/sim.md \"Task files\")";
    return fail("no tasks selected: " + why);
  }
  if (*tr) return cmd_train(c, *defs);
  if (*ev) return cmd_eval(c, *defs);
  return cmd_report(c, *defs);
}
