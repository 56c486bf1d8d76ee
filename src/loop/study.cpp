#include "vireskill/loop/study.hpp"

#include <algorithm>

#include "loop/counting_planner.hpp"
#include "loop/evidence_files.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/run_directory.hpp"

namespace vireskill::loop {

namespace {

struct PartsUsed {
  std::string strategy, planner, reflector;  // the stack's planner_note and reflector_note
};

/// Each planner and each reflector once, with the strategies that use it
/// ("Planner: OfflinePlanner (...) — every strategy. Reflector: ... —
/// vireskill, reflexion."), not one sentence per strategy.
std::string parts_note(const std::vector<PartsUsed>& parts) {
  auto grouped = [&](std::string PartsUsed::*field, const std::string& prefix) {
    std::vector<std::pair<std::string, std::vector<std::string>>> groups;  // first-seen order
    for (const auto& p : parts) {
      const std::string& text = p.*field;
      if (text.empty()) continue;
      auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& x) { return x.first == text; });
      if (g == groups.end()) groups.push_back({text, {p.strategy}});
      else g->second.push_back(p.strategy);
    }
    std::string out;
    for (auto& [text, names] : groups) {
      std::string t = text;
      if (!t.empty() && t.back() == '.') t.pop_back();
      if (t.rfind(prefix, 0) != 0) t = prefix + t;
      std::string who;
      if (names.size() == parts.size() && parts.size() > 1) {
        who = "every strategy";
      } else {
        for (const auto& n : names) who += (who.empty() ? "" : ", ") + n;
      }
      out += (out.empty() ? "" : " ") + t + " \u2014 " + who + ".";
    }
    return out;
  };
  const std::string planners = grouped(&PartsUsed::planner, "Planner: ");
  const std::string reflectors = grouped(&PartsUsed::reflector, "Reflector: ");
  return planners + (planners.empty() || reflectors.empty() ? "" : " ") + reflectors;
}

}  // namespace

Result<std::string> study_store_for(const std::string& store, const std::filesystem::path& out,
                                   const std::string& strategy, std::size_t strategies) {
  if (store.empty()) return (out / (strategy + ".db")).string();
  auto parsed = parse_store_locator(store);
  if (!parsed) return std::move(parsed).error();
  if (parsed->kind == StoreLocator::Kind::postgresql && parsed->schema.empty()) {
    parsed->schema = schema_name_for(strategy);
    return to_string(*parsed);
  }
  if (strategies > 1)
    return make_error(ErrorCode::invalid_argument,
                      "the store '" + store + "' is one memory, but the study trains " + std::to_string(strategies) +
                          " strategies; give a postgresql:// URL without schema= (one schema per strategy) or "
                          "train one strategy");
  return store;
}

Result<ReportInput> run_study(const std::vector<Task>& tasks, const EnvironmentFactory& make_environment,
                              const StudyOptions& o) {
  if (!make_environment) return make_error(ErrorCode::invalid_argument, "run_study needs an environment factory");
  if (o.strategies.empty()) return make_error(ErrorCode::invalid_argument, "run_study needs at least one strategy");
  // Check every strategy before the first one trains.
  for (const auto& name : o.strategies)
    if (auto r = check_strategy(name, o.model || o.models); !r)
      return make_error(r.error().code, "strategy " + name + ": " + r.error().message);
  // Every strategy's store, checked before anything runs.
  std::vector<std::string> stores;
  if (o.make_store && !o.store.empty())
    return make_error(ErrorCode::invalid_argument, "a study takes a store locator or a store factory, not both");
  for (const auto& name : o.strategies) {
    auto s = study_store_for(o.store, o.out, name, o.strategies.size());
    if (!s) return std::move(s).error();
    stores.push_back(std::move(*s));
  }
  RunDirectoryLockOptions lo;
  lo.wait = o.wait;
  lo.holder_description = o.title;
  lo.wait_hint = o.wait_hint;
  lo.control = o.control;
  auto lock = RunDirectoryLock::acquire(o.out, lo);
  if (!lock) return lock.error();

  // "auto": the best reflector the world's declared sensors support, named in
  // every column's label (perception when its frames carry depth and masks,
  // else the labelled oracle when it gives state).
  std::string reflector = o.offline_reflector;
  if (reflector == "auto") {
    auto env = make_environment();
    if (!env) return make_error(env.error().code, "the environment factory: " + env.error().message);
    const auto sensors = (*env)->sensors();
    reflector = sensors && !sensors->perception && sensors->state ? "oracle" : "perception";
  }

  // The strategies share one world and one executor configuration, so a skill
  // version two of them stored is evaluated once (EvaluationOutcomes).
  const auto shared_outcomes = std::make_shared<EvaluationOutcomes>();
  const auto shared_rollouts = std::make_shared<SharedRollouts>();
  ReportInput report;
  report.title = o.title;
  report.tasks = tasks;
  report.snapshots = o.rounds * o.iterations;
  report.trials = o.trials;
  report.seed = o.seed;
  report.notes = o.notes;
  std::vector<PartsUsed> parts_used;
  for (std::size_t i = 0; i < o.strategies.size(); ++i) {
    const std::string& name = o.strategies[i];
    const auto db = o.out / (name + ".db");
    const auto journal = o.out / (name + ".journal.jsonl");
    const auto eval_journal = o.out / (name + ".eval.jsonl");
    if (o.fresh) {
      std::error_code ec;
      for (const auto& p : {journal, eval_journal}) std::filesystem::remove(p, ec);
      std::filesystem::remove_all(detail::EvidenceFiles::directory_of(journal), ec);
      if (o.store.empty() && !o.make_store)
        for (const auto& p : {db, std::filesystem::path(db.string() + "-wal"), std::filesystem::path(db.string() + "-shm")})
          std::filesystem::remove(p, ec);
    }
    StrategyStackOptions so;
    so.strategy = name;
    so.database = db;
    so.executor = o.executor;
    so.jobs = o.jobs;
    so.model = o.model;
    so.models = o.models;
    so.offline_reflector = reflector;
    so.store = stores[i];
    so.planner = o.planner;
    so.reflector = o.reflector;
    if (o.make_store) {
      auto made = o.make_store(name);
      if (!made) return make_error(made.error().code, "strategy " + name + ": the store factory: " + made.error().message);
      if (!*made) return make_error(ErrorCode::invalid_argument, "strategy " + name + ": the store factory returned no store");
      so.skill_store = std::move(*made);
    }
    auto stack = make_strategy_stack(so);
    if (!stack) return make_error(stack.error().code, "strategy " + name + ": " + stack.error().message);
    if (o.on_strategy) o.on_strategy(name, **stack);
    parts_used.push_back({name, (*stack)->planner_note, (*stack)->reflector_note});
    detail::CountingPlanner planner(*(*stack)->planner);
    LoopComponents parts{&planner, (*stack)->executor.get(), (*stack)->store.get(), make_environment};

    StrategyRun run;
    run.strategy = name;
    run.label = (*stack)->label;
    TrainerOptions to;
    to.rounds = o.rounds;
    to.iterations_per_round = o.iterations;
    to.seed = o.seed;
    to.jobs = o.jobs;
    to.journal = o.resume ? journal : std::filesystem::path();
    to.control = o.control;
    to.until_iteration = o.train_until;
    to.shared_rollouts = shared_rollouts;
    if (o.on_iteration) to.on_iteration = [&](const IterationRecord& r) { o.on_iteration(name, r); };
    auto t0 = Clock::now();
    auto trained = Trainer(parts, (*stack)->strategy, to).run(tasks);
    if (!trained) return make_error(trained.error().code, "training " + name + ": " + trained.error().message);
    run.training = std::move(*trained);
    run.training_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    planner.take();  // training's planner use is in its journaled records (StrategyRun::training_planner_calls)
    if (!run.training.complete) return make_error(ErrorCode::cancelled, "training " + name + " was stopped");
    // Reflection that never worked is an error, not a column of "kept"s.
    if ((*stack)->strategy.on_failure == FailureResponse::reflect_and_replan) {
      int answered = 0;
      const Error* first = nullptr;
      for (const auto& r : run.training.records) {
        answered += r.action == IterationAction::replanned;
        if (r.response_error && !first) first = &*r.response_error;
      }
      if (first && answered == 0)
        return make_error(first->code, "training " + name + ": none of its " + std::to_string(run.failures_not_diagnosed()) +
                                           " failed rollouts could be diagnosed and repaired (" + first->describe() + ")");
    }
    const bool partial = o.train_until > 0 && o.train_until < o.rounds * o.iterations;
    if (!o.evaluate || partial) {
      report.runs.push_back(std::move(run));
      continue;
    }

    EvaluatorOptions eo;
    eo.snapshots = o.rounds * o.iterations;
    eo.trials = o.trials;
    eo.seed = o.seed;
    eo.jobs = o.jobs;
    eo.journal = o.resume ? eval_journal : std::filesystem::path();
    eo.control = o.control;
    eo.shared_outcomes = shared_outcomes;
    // VoxPoser writes a line's programs when it first reaches it, in
    // evaluation too (its training rollout may have stopped early).
    eo.generate_missing_code = (*stack)->strategy.plan_once;
    if (o.on_snapshot)
      eo.on_snapshot = [&](const TaskId& t, int k, int s, int n) { o.on_snapshot(name, t, k, s, n); };
    t0 = Clock::now();
    auto evaluated = Evaluator(parts, eo).run(tasks);
    if (!evaluated) return make_error(evaluated.error().code, "evaluating " + name + ": " + evaluated.error().message);
    run.evaluation = std::move(*evaluated);
    run.evaluation_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    run.evaluation_planner_calls = planner.take();  // measured: 0 unless the strategy writes programs as it goes
    if (!run.evaluation.complete) return make_error(ErrorCode::cancelled, "evaluating " + name + " was stopped");
    report.runs.push_back(std::move(run));
  }
  report.notes += (report.notes.empty() ? "" : " ") + parts_note(parts_used);
  if (auto r = write_report(report, o.out); !r) return r.error();
  return report;
}

}  // namespace vireskill::loop
