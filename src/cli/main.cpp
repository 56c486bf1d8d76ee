// vireskill — the command line: demo, train, eval, report, skills, tasks.
//
// Offline by default: the OfflinePlanner and the StateReflector stand in for
// the LLM and VLM (docs/cli.md). Strategies whose reflector needs a vision or
// language model say so instead of pretending.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "vireskill/core/json.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/report.hpp"
#include "vireskill/loop/retrieval_source.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"
#include "vireskill/version.hpp"

using namespace vireskill;
namespace fs = std::filesystem;

namespace {

constexpr int kUsageError = 2;

int fail(const std::string& what, const Error& e) {
  std::fprintf(stderr, "vireskill: %s: %s\n", what.c_str(), e.describe().c_str());
  return 1;
}
int fail(const std::string& what) {
  std::fprintf(stderr, "vireskill: %s\n", what.c_str());
  return kUsageError;
}

// ---- tasks -----------------------------------------------------------------

struct TaskSelection {
  std::vector<std::string> ids;
  std::vector<std::string> groups;
  std::string directory;  // "" = built-in suite
};

Result<std::vector<sim::TaskDefinition>> load_suite(const std::string& directory) {
  return directory.empty() ? sim::load_builtin_suite() : sim::load_task_directory(directory);
}

Result<std::vector<sim::TaskDefinition>> select_tasks(const TaskSelection& sel) {
  auto suite = load_suite(sel.directory);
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

// ---- the components of a run -------------------------------------------------

struct WorldOptions {
  int image = 128;
  double frame_rate = 2.0;
  std::string tasks_directory;
};

loop::EnvironmentFactory environment_factory(const WorldOptions& w) {
  return [w]() -> Result<std::unique_ptr<Environment>> {
    sim::MujocoEnvironmentOptions o;
    o.image_width = o.image_height = w.image;
    o.frame_rate_hz = w.frame_rate;
    o.tasks_directory = w.tasks_directory;
    auto env = sim::MujocoEnvironment::create(o);
    if (!env) return std::move(env).error();
    return std::unique_ptr<Environment>(std::move(*env));
  };
}

/// Where plans and reflections come from: offline rules, or a model endpoint.
struct ModelChoice {
  bool use_models = false;
  std::string config_file;  ///< "" = environment variables only
};

/// Everything one strategy's training and evaluation run on.
struct Stack {
  std::unique_ptr<Planner> planner;
  std::unique_ptr<lmp::VoxelExecutor> executor;
  std::unique_ptr<SqliteSkillStore> store;
  std::unique_ptr<Embedder> embedder;
  std::unique_ptr<Retriever> retriever;
  std::unique_ptr<Reflector> reflector;
  std::shared_ptr<OpenAiEndpoint> endpoint;
  loop::Strategy strategy;
  std::string notes;
};

/// A known strategy that can run with the models at hand, else the error to show.
Result<void> check_strategy(const std::string& strategy, const ModelChoice& models) {
  const auto& known = loop::known_strategy_names();
  if (std::find(known.begin(), known.end(), strategy) == known.end()) {
    std::string all;
    for (const auto& n : known) all += (all.empty() ? "" : ", ") + n;
    return make_error(ErrorCode::invalid_argument, "unknown strategy '" + strategy + "' (known: " + all + ")");
  }
  if (!models.use_models && (strategy == "reflexion" || strategy == "reflect"))
    return make_error(ErrorCode::unsupported,
                      "strategy '" + strategy + "' needs a " + (strategy == "reflexion" ? "vision" : "language") +
                          " model for its reflector (" +
                          (strategy == "reflexion" ? "LastFrameReflector" : "SceneSummaryReflector") +
                          "), and none is configured: set OPENAI_BASE_URL / VIRESKILL_MODEL or pass --models FILE "
                          "(docs/models.md), or use voxposer, retry, vireskill, vireskill-no-transfer");
  return ok();
}

/// The executor for `jobs` parallel workers: with fewer workers than cores the
/// value-map optimiser's filters use the spare ones (results are bit-identical).
Result<std::unique_ptr<lmp::VoxelExecutor>> make_executor(int jobs) {
  auto config = sim::MujocoEnvironment::executor_config();
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  config.optimiser.threads = std::max(1, cores / std::max(1, jobs));
  return lmp::VoxelExecutor::create(config);
}

Result<std::unique_ptr<Stack>> make_stack(const std::string& strategy, const fs::path& db, int jobs,
                                          const ModelChoice& models = {}) {
  if (auto r = check_strategy(strategy, models); !r) return std::move(r).error();
  auto s = std::make_unique<Stack>();
  std::shared_ptr<LanguageModel> llm;
  if (models.use_models) {
    ModelConfig cfg;
    if (!models.config_file.empty()) {
      auto f = model_config_from_file(models.config_file);
      if (!f) return std::move(f).error();
      cfg = *f;
    }
    cfg = model_config_from_env(cfg);
    if (cfg.call_log_path.empty()) cfg.call_log_path = db.parent_path() / (strategy + ".calls.jsonl");
    auto endpoint = OpenAiEndpoint::create(cfg);
    if (!endpoint) return std::move(endpoint).error();
    s->endpoint = *endpoint;
    llm = std::make_shared<OpenAiClient>(s->endpoint);
    auto planner = planning::LlmPlanner::create(llm);
    if (!planner) return std::move(planner).error();
    s->planner = std::move(*planner);
    s->notes = "Planner: " + s->planner->name() + " at " + cfg.base_url + ". Calls logged to " + cfg.call_log_path + ".";
  } else {
    auto planner = planning::OfflinePlanner::create();
    if (!planner) return std::move(planner).error();
    s->planner = std::move(*planner);
    s->notes = "Planner: OfflinePlanner (rule-based, sampled physical choices).";
  }
  auto ex = make_executor(jobs);
  if (!ex) return std::move(ex).error();
  s->executor = std::move(*ex);
  if (db.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(db.parent_path(), ec);
  }
  auto store = SqliteSkillStore::open({.path = db.string()});
  if (!store)
    return make_error(store.error().code,
                      "cannot open the skill database '" + db.string() + "': " + store.error().message);
  s->store = std::move(*store);
  auto emb = LexicalEmbedder::create();
  if (!emb) return std::move(emb).error();
  s->embedder = std::move(*emb);
  auto ret = Retriever::create(*s->store, *s->embedder);
  if (!ret) return std::move(ret).error();
  s->retriever = std::move(*ret);

  loop::Strategy& st = s->strategy;
  st.name = strategy;
  if (strategy == "voxposer") {
    st.on_failure = loop::FailureResponse::keep;
  } else if (strategy == "retry") {
    st.on_failure = loop::FailureResponse::regenerate;
  } else {
    st.on_failure = loop::FailureResponse::reflect_and_replan;
    if (strategy == "reflexion") {
      s->reflector = std::make_unique<reflect::LastFrameReflector>(llm);
    } else if (strategy == "reflect") {
      s->reflector = std::make_unique<reflect::SceneSummaryReflector>(llm);
    } else {  // vireskill, vireskill-no-transfer: hierarchical reflection + retrieval
      if (llm) s->reflector = std::make_unique<reflect::VideoReflector>(llm, llm);
      else s->reflector = std::make_unique<reflect::StateReflector>();
      st.transfer = strategy == "vireskill";
      st.examples = loop::retriever_examples(*s->retriever);
    }
    st.reflector = s->reflector.get();
    s->notes += " Reflector for " + strategy + ": " + s->reflector->name() +
                (llm ? "." : " (privileged simulator state stands in for the VLM).");
  }
  return s;
}

// ---- progress ----------------------------------------------------------------

class Progress {
 public:
  Progress(std::string label, int total) : label_(std::move(label)), total_(total), tty_(isatty(2) != 0) {}
  void tick(const std::string& what, bool success) {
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

Result<loop::TrainingResult> train(Stack& s, const std::vector<Task>& tasks, const WorldOptions& w, const RunOptions& o,
                                   const fs::path& journal) {
  loop::LoopComponents parts{s.planner.get(), s.executor.get(), s.store.get(), environment_factory(w)};
  loop::TrainerOptions to;
  to.rounds = o.rounds;
  to.iterations_per_round = o.iterations;
  to.seed = o.seed;
  to.jobs = o.jobs;
  to.journal = o.resume ? journal : fs::path();
  Progress progress("train " + s.strategy.name, static_cast<int>(tasks.size()) * o.rounds * o.iterations);
  std::atomic<int> errors_shown{0};
  to.on_iteration = [&](const loop::IterationRecord& r) {
    progress.tick(r.task + " it " + std::to_string(r.iteration) + " " + r.action, r.success);
    // Nothing could run (a dead endpoint, a bad task): say why, a few times.
    if (r.action == "error" && r.error && errors_shown.fetch_add(1) < 3)
      std::fprintf(stderr, "\n  %s iteration %d: %s\n", r.task.c_str(), r.iteration, r.error->describe().c_str());
  };
  loop::Trainer trainer(parts, s.strategy, to);
  return trainer.run(tasks);
}

Result<loop::EvaluationResult> evaluate(Stack& s, const std::vector<Task>& tasks, const WorldOptions& w,
                                        const RunOptions& o) {
  loop::LoopComponents parts{s.planner.get(), s.executor.get(), s.store.get(), environment_factory(w)};
  loop::EvaluatorOptions eo;
  eo.snapshots = o.rounds * o.iterations;
  eo.trials = o.trials;
  eo.seed = o.seed;
  eo.jobs = o.jobs;
  eo.reuse_identical_versions = o.reuse;
  Progress progress("eval  " + s.strategy.name, static_cast<int>(tasks.size()) * eo.snapshots);
  eo.on_snapshot = [&](const TaskId& t, int k, int succ, int n) {
    progress.tick(t + " snapshot " + std::to_string(k) + " " + std::to_string(succ) + "/" + std::to_string(n), succ > 0);
  };
  loop::Evaluator ev(parts, eo);
  return ev.run(tasks);
}

std::vector<Task> tasks_of(const std::vector<sim::TaskDefinition>& defs) {
  std::vector<Task> out;
  for (const auto& d : defs) out.push_back(d.task);
  return out;
}

/// Trains and evaluates each strategy into `out/<strategy>.db`, writes the
/// report and prints the table. The shared body of `demo` and `train --eval`.
int run_strategies(const std::vector<std::string>& strategies, const std::vector<sim::TaskDefinition>& defs,
                   const fs::path& out, const WorldOptions& w, const RunOptions& o, bool fresh, const std::string& title,
                   const ModelChoice& models) {
  const auto t0 = Clock::now();
  loop::ReportInput report;
  report.title = title;
  report.tasks = tasks_of(defs);
  report.snapshots = o.rounds * o.iterations;
  report.trials = o.trials;
  report.seed = o.seed;
  report.notes = "World: MuJoCo (" + (w.tasks_directory.empty() ? std::string("built-in suite") : w.tasks_directory) + ").";
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return fail("cannot create the output directory '" + out.string() + "': " + ec.message());
  // Check every strategy before the first one trains.
  for (const auto& name : strategies)
    if (auto r = check_strategy(name, models); !r) return fail("strategy " + name, r.error());
  for (const auto& name : strategies) {
    const fs::path db = out / (name + ".db");
    const fs::path journal = out / (name + ".journal.jsonl");
    if (fresh) {
      for (const auto& p : {db, journal, fs::path(db.string() + "-wal"), fs::path(db.string() + "-shm")}) fs::remove(p, ec);
    }
    auto stack = make_stack(name, db, o.jobs, models);
    if (!stack) return fail("strategy " + name, stack.error());
    report.notes += " " + name + ": " + (*stack)->notes;
    loop::StrategyRun run;
    run.strategy = name;
    auto ts = Clock::now();
    auto trained = train(**stack, report.tasks, w, o, journal);
    if (!trained) return fail("training " + name, trained.error());
    run.training = std::move(*trained);
    run.training_seconds = std::chrono::duration<double>(Clock::now() - ts).count();
    ts = Clock::now();
    auto evaluated = evaluate(**stack, report.tasks, w, o);
    if (!evaluated) return fail("evaluating " + name, evaluated.error());
    run.evaluation = std::move(*evaluated);
    run.evaluation_seconds = std::chrono::duration<double>(Clock::now() - ts).count();
    report.runs.push_back(std::move(run));
  }
  if (auto r = loop::write_report(report, out); !r) return fail("writing the report", r.error());
  std::printf("\nSuccess rate at the last iteration (%d trials per task):\n\n%s\n", o.trials,
              loop::format_table(loop::last_iteration_table(report)).c_str());
  for (const auto& run : report.runs) {
    int calls = 0, replans = 0;
    for (const auto& r : run.training.records) calls += r.model_calls(), replans += r.action == "replanned";
    std::printf("  %-22s training %6.1f s, evaluation %6.1f s, %d replans, %d model calls\n", run.strategy.c_str(),
                run.training_seconds, run.evaluation_seconds, replans, calls);
  }
  std::printf("\nReport: %s\nTotal time: %.1f s\n", (out / "report.html").string().c_str(),
              std::chrono::duration<double>(Clock::now() - t0).count());
  return 0;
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vireskill — LLM-based lifelong robot manipulation planning with skill memory"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(version_string()));

  WorldOptions world;
  RunOptions run;
  TaskSelection sel;
  auto add_tasks = [&](CLI::App* c) {
    c->add_option("--tasks", sel.ids, "task ids (comma-separated or repeated); default: all")->delimiter(',');
    c->add_option("--group", sel.groups, "task groups (object, spatial, goal, long, rlbench)")->delimiter(',');
    c->add_option("--tasks-dir", sel.directory, "a directory of task JSON files instead of the built-in suite");
  };
  std::string models_file;
  bool offline = false;
  auto model_choice = [&] {
    ModelChoice m;
    m.config_file = models_file;
    m.use_models = !offline && (!models_file.empty() || model_configured_in_env());
    return m;
  };
  auto add_models = [&](CLI::App* c) {
    c->add_option("--models", models_file, "model endpoint config (JSON, docs/models.md); default: environment variables")
        ->check(CLI::ExistingFile);
    c->add_flag("--offline", offline, "ignore any configured endpoint: offline planner and state reflector");
  };
  auto add_run = [&](CLI::App* c) {
    c->add_option("--rounds", run.rounds, "training rounds")->check(CLI::Range(1, 100));
    c->add_option("--iterations", run.iterations, "iterations per round")->check(CLI::Range(1, 100));
    c->add_option("--trials", run.trials, "evaluation trials per snapshot")->check(CLI::Range(1, 1000));
    c->add_option("--jobs,-j", run.jobs, "parallel workers (one MuJoCo world each)")->check(CLI::Range(1, 64));
    c->add_option("--seed", run.seed, "base seed of every environment and planner seed");
    c->add_option("--image", world.image, "camera resolution (square)")->check(CLI::Range(32, 1024));
    c->add_option("--frame-rate", world.frame_rate, "recorded frames per simulated second")->check(CLI::Range(0.0, 60.0));
  };

  // demo
  auto* demo = app.add_subcommand("demo", "train and evaluate voxposer, retry and vireskill on a representative subset");
  fs::path demo_out = "out/demo";
  bool demo_full = false;
  demo->add_option("--out", demo_out, "output directory (databases, journals, report)");
  demo->add_flag("--full", demo_full, "the whole built-in suite instead of the subset (slow)");
  add_run(demo);
  add_models(demo);
  run.jobs = 2;

  // train
  auto* tr = app.add_subcommand("train", "train strategies and evaluate their snapshots (Algorithms 1 and 2)");
  std::vector<std::string> strategies{"vireskill"};
  fs::path out = "out/run";
  bool fresh = false;
  tr->add_option("--strategy,-s", strategies, "strategies (comma-separated): voxposer, retry, reflexion, reflect, vireskill, vireskill-no-transfer")
      ->delimiter(',');
  tr->add_option("--out", out, "output directory: <strategy>.db, journals, report.html/json");
  tr->add_flag("--fresh", fresh, "delete earlier databases and journals in --out (default: resume)");
  add_tasks(tr);
  add_run(tr);
  add_models(tr);

  // eval
  auto* ev = app.add_subcommand("eval", "evaluate the snapshots of one skill database (Algorithm 2)");
  fs::path eval_db;
  ev->add_option("--db", eval_db, "skill database")->required();
  add_tasks(ev);
  add_run(ev);
  ev->add_flag("!--no-reuse", run.reuse, "evaluate identical skill versions again in every snapshot");

  // report
  auto* rep = app.add_subcommand("report", "evaluate databases and write a comparison report");
  std::vector<std::string> report_dbs;
  fs::path report_out = "out/report";
  rep->add_option("--db", report_dbs, "NAME=PATH of a strategy's skill database (repeat)")->required();
  rep->add_option("--out", report_out, "output directory");
  add_tasks(rep);
  add_run(rep);

  // skills
  auto* skills = app.add_subcommand("skills", "inspect, export and import a skill database");
  skills->require_subcommand(1);
  fs::path skills_db;
  skills->add_option("--db", skills_db, "skill database")->required();
  auto* sk_list = skills->add_subcommand("list", "every task's versions");
  auto* sk_show = skills->add_subcommand("show", "one task's latest skill (plan and code) as JSON");
  std::string show_task;
  std::optional<int> as_of;
  sk_show->add_option("task", show_task, "task id")->required();
  sk_show->add_option("--as-of", as_of, "the version stored as of this training iteration");
  auto* sk_export = skills->add_subcommand("export", "write every version as JSON lines");
  fs::path export_file;
  sk_export->add_option("file", export_file, "output file ('-' = standard output)")->required();
  auto* sk_import = skills->add_subcommand("import", "read JSON lines written by export");
  fs::path import_file;
  bool partial = false;
  sk_import->add_option("file", import_file, "input file")->required()->check(CLI::ExistingFile);
  sk_import->add_flag("--partial", partial, "import the good lines and list the bad ones");

  // tasks
  auto* tasks = app.add_subcommand("tasks", "the task suite");
  tasks->require_subcommand(1);
  auto* tk_list = tasks->add_subcommand("list", "every task: id, group, instruction");
  auto* tk_show = tasks->add_subcommand("show", "one task's definition");
  std::string task_id;
  tk_show->add_option("task", task_id, "task id")->required();
  add_tasks(tk_list);
  tk_show->add_option("--tasks-dir", sel.directory, "a directory of task JSON files");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  if (*tasks) {
    auto suite = select_tasks(sel);
    if (!suite) return fail("tasks", suite.error());
    if (*tk_list) {
      for (const auto& d : *suite) std::printf("%-40s %-8s %s\n", d.task.id.c_str(), d.task.group.c_str(), d.task.description.c_str());
      return 0;
    }
    for (const auto& d : *suite)
      if (d.task.id == task_id) {
        std::printf("%s\n", to_json(d.task).c_str());
        auto it = d.task.metadata.find("task_json");
        if (it != d.task.metadata.end()) std::printf("%s\n", it->second.c_str());
        return 0;
      }
    return fail("unknown task '" + task_id + "' (see `vireskill tasks list`)");
  }

  if (*skills) {
    if ((*sk_list || *sk_show || *sk_export) && !fs::exists(skills_db)) return fail("no skill database at '" + skills_db.string() + "'");
    auto store = SqliteSkillStore::open({.path = skills_db.string(), .create_if_missing = static_cast<bool>(*sk_import)});
    if (!store) return fail("opening " + skills_db.string(), store.error());
    if (*sk_list) {
      auto ids = (*store)->tasks();
      if (!ids) return fail("skills list", ids.error());
      for (const auto& id : *ids) {
        auto h = (*store)->history(id);
        if (!h) return fail("skills list", h.error());
        for (const auto& v : *h) {
          std::string its;
          for (int i : v.iterations) its += (its.empty() ? "" : ",") + std::to_string(i);
          std::printf("%-40s v%-3d iterations %-14s %s by %s/%s, trials %d/%d\n", id.c_str(), v.version, its.c_str(),
                      v.content_hash.c_str(), v.provenance.planner.c_str(), v.provenance.strategy.c_str(), v.successes,
                      v.trials);
        }
      }
      return 0;
    }
    if (*sk_show) {
      auto s = (*store)->get(show_task, as_of);
      if (!s) return fail("skills show", s.error());
      if (!*s) return fail("no skill for task '" + show_task + "' in " + skills_db.string());
      std::printf("%s\n", to_json(**s).c_str());
      return 0;
    }
    if (*sk_export) {
      std::ofstream file;
      std::ostream* os = &std::cout;
      if (export_file != "-") {
        file.open(export_file);
        if (!file) return fail("cannot write '" + export_file.string() + "'");
        os = &file;
      }
      auto r = export_skills(**store, *os);
      if (!r) return fail("skills export", r.error());
      std::fprintf(stderr, "exported %zu records of %zu tasks\n", r->records, r->tasks);
      return 0;
    }
    std::ifstream in(import_file);
    ImportOptions io;
    io.partial = partial;
    auto r = import_skills(**store, in, io);
    if (!r) return fail("skills import", r.error());
    std::printf("imported %zu records (%zu skipped)\n", r->records, r->skipped);
    for (const auto& p : r->problems) std::printf("  line %zu: %s\n", p.line, p.error.describe().c_str());
    return r->problems.empty() ? 0 : 1;
  }

  world.tasks_directory = sel.directory;
  if (*demo) {
    TaskSelection subset;
    if (!demo_full)
      subset.ids = {"object/red_block_in_basket", "spatial/bowl_left_of_plate_on_plate", "goal/push_plate_to_front",
                    "long/both_cups_on_tray", "rlbench/rubbish_in_bin", "rlbench/push_button"};
    auto defs = select_tasks(subset);
    if (!defs) return fail("tasks", defs.error());
    std::printf("vireskill %s demo: %zu tasks x {voxposer, retry, vireskill}, %d rounds x %d iterations, %d trials, %d jobs\n",
                version_string(), defs->size(), run.rounds, run.iterations, run.trials, run.jobs);
    return run_strategies({"voxposer", "retry", "vireskill"}, *defs, demo_out, world, run, true, "vireskill demo",
                          model_choice());
  }

  auto defs = select_tasks(sel);
  if (!defs) return fail("tasks", defs.error());
  if (defs->empty()) return fail("no tasks selected");

  if (*tr) return run_strategies(split_list(strategies), *defs, out, world, run, fresh, "vireskill train", model_choice());

  if (*ev) {
    if (!fs::exists(eval_db)) return fail("no skill database at '" + eval_db.string() + "'");
    auto stack = make_stack("voxposer", eval_db, run.jobs);
    if (!stack) return fail("eval", stack.error());
    auto r = evaluate(**stack, tasks_of(*defs), world, run);
    if (!r) return fail("eval", r.error());
    for (const auto& d : *defs) {
      const auto* last = r->find(d.task.id, run.rounds * run.iterations);
      std::printf("%-40s %s\n", d.task.id.c_str(),
                  last && last->has_skill ? (std::to_string(last->successes) + "/" + std::to_string(last->trials)).c_str()
                                          : "no skill");
    }
    const auto curve = r->learning_curve();
    std::printf("mean success rate by snapshot:");
    for (double v : curve) std::printf(" %.2f", v);
    std::printf("\n");
    return 0;
  }

  // report
  loop::ReportInput report;
  report.title = "vireskill report";
  report.tasks = tasks_of(*defs);
  report.snapshots = run.rounds * run.iterations;
  report.trials = run.trials;
  report.seed = run.seed;
  for (const auto& spec : report_dbs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0) return fail("--db takes NAME=PATH, got '" + spec + "'");
    const fs::path db = spec.substr(eq + 1);
    if (!fs::exists(db)) return fail("no skill database at '" + db.string() + "'");
    auto stack = make_stack("voxposer", db, run.jobs);
    if (!stack) return fail("report", stack.error());
    loop::StrategyRun sr;
    sr.strategy = spec.substr(0, eq);
    auto r = evaluate(**stack, report.tasks, world, run);
    if (!r) return fail("report", r.error());
    sr.evaluation = std::move(*r);
    report.runs.push_back(std::move(sr));
  }
  if (auto w = loop::write_report(report, report_out); !w) return fail("writing the report", w.error());
  std::printf("%s\nReport: %s\n", loop::format_table(loop::last_iteration_table(report)).c_str(),
              (report_out / "report.html").string().c_str());
  return 0;
}
