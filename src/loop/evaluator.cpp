#include "vireskill/loop/evaluator.hpp"

#include <map>
#include <mutex>

#include "loop/journal_file.hpp"
#include "loop/parallel.hpp"
#include "loop/records_json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/loop/journal.hpp"
#include "vireskill/loop/seeds.hpp"

namespace vireskill::loop {

std::vector<double> EvaluationResult::learning_curve(const std::vector<TaskId>& task_ids) const {
  std::map<int, std::pair<double, int>> sum;  // snapshot -> (sum of rates, tasks)
  for (const auto& s : scores) {
    if (!task_ids.empty() && std::find(task_ids.begin(), task_ids.end(), s.task) == task_ids.end()) continue;
    auto& [total, n] = sum[s.snapshot];
    total += s.rate();
    ++n;
  }
  std::vector<double> curve;
  for (const auto& [k, tn] : sum) curve.push_back(tn.second ? tn.first / tn.second : 0.0);
  return curve;
}

const SnapshotScore* EvaluationResult::find(const TaskId& task, int snapshot) const {
  for (const auto& s : scores)
    if (s.task == task && s.snapshot == snapshot) return &s;
  return nullptr;
}

struct EvaluationOutcomes::State {
  mutable std::mutex mutex;
  std::map<std::string, Outcome> outcomes;
  std::size_t hits = 0;
};

EvaluationOutcomes::EvaluationOutcomes() : state_(std::make_unique<State>()) {}
EvaluationOutcomes::~EvaluationOutcomes() = default;

std::optional<EvaluationOutcomes::Outcome> EvaluationOutcomes::find(const std::string& key) const {
  std::lock_guard lock(state_->mutex);
  auto it = state_->outcomes.find(key);
  if (it == state_->outcomes.end()) return std::nullopt;
  ++state_->hits;
  return it->second;
}

void EvaluationOutcomes::put(const std::string& key, Outcome outcome) {
  std::lock_guard lock(state_->mutex);
  state_->outcomes.emplace(key, std::move(outcome));
}

std::size_t EvaluationOutcomes::hits() const {
  std::lock_guard lock(state_->mutex);
  return state_->hits;
}

Evaluator::Evaluator(LoopComponents components, EvaluatorOptions options)
    : parts_(std::move(components)), options_(std::move(options)) {}

Result<EvaluationResult> Evaluator::run(const std::vector<Task>& tasks) {
  if (!parts_.executor || !parts_.store || !parts_.make_environment)
    return make_error(ErrorCode::invalid_argument, "Evaluator needs an executor, a skill store and an environment factory");
  if (options_.generate_missing_code && !parts_.planner)
    return make_error(ErrorCode::invalid_argument, "Evaluator: generate_missing_code needs a planner");
  if (options_.snapshots < 1 || options_.trials < 1 || options_.jobs < 1)
    return make_error(ErrorCode::invalid_argument, "snapshots, trials and jobs must be >= 1");

  // Scores a killed run already journaled, by (task, snapshot), when they
  // were made with this run's settings.
  std::map<std::pair<TaskId, int>, SnapshotScore> journaled;
  auto text = detail::read_journal_text(options_.journal);
  if (!text) return text.error();
  auto entries = parse_evaluation_journal(*text, options_.journal.string());
  if (!entries) return entries.error();
  for (auto& e : *entries)
    if (e.seed == options_.seed && e.trials == options_.trials &&
        e.reuse_identical_versions == options_.reuse_identical_versions)
      journaled.insert_or_assign({e.score.task, e.score.snapshot}, std::move(e.score));
  detail::JournalAppender journal;
  if (auto o = journal.open(options_.journal); !o) return o.error();

  std::vector<std::vector<SnapshotScore>> per_task(tasks.size());
  std::mutex progress_mutex;
  auto body = [&](std::size_t i, Environment& env) -> Result<void> {
    const Task& task = tasks[i];
    auto history = parts_.store->history(task.id);
    if (!history) return history.error();
    std::map<std::string, int> version_of;  // content hash -> version, for trial counters
    for (const auto& v : *history) version_of[v.content_hash] = v.version;
    std::map<std::string, SnapshotScore> evaluated;  // content hash -> first evaluation
    for (int k = 1; k <= options_.snapshots; ++k) {
      if (options_.control.should_stop()) return make_error(ErrorCode::cancelled, "evaluation cancelled");
      SnapshotScore score;
      score.task = task.id;
      score.snapshot = k;
      score.trials = options_.trials;
      auto skill = parts_.store->get(task.id, k);
      if (!skill) return skill.error();
      const std::string hash = skill->has_value() ? (*skill)->content_hash() : std::string();
      const auto done = journaled.find({task.id, k});
      const bool from_journal =
          done != journaled.end() && done->second.has_skill == skill->has_value() && done->second.skill_hash == hash;
      if (from_journal) {
        score = done->second;
        if (score.has_skill && !score.reused) evaluated.emplace(score.skill_hash, score);
      } else if (skill->has_value()) {
        score.has_skill = true;
        score.skill_hash = hash;
        auto seen = evaluated.find(score.skill_hash);
        if (options_.reuse_identical_versions && seen != evaluated.end()) {
          score.successes = seen->second.successes;
          score.failure_kinds = seen->second.failure_kinds;
          score.reused = true;
        } else {
          // Another evaluator of this study may have run this very version
          // with these seeds: its outcomes are this run's (the rollouts are deterministic).
          const std::string shared_key = task.id + '\n' + score.skill_hash + '\n' + std::to_string(options_.seed) +
                                         '\n' + std::to_string(options_.trials) + '\n' + parts_.executor->name() +
                                         (options_.generate_missing_code ? "\ngenerates:" + parts_.planner->name() : "");
          Skill version = **skill;  // with generate_missing_code: the programs written so far
          const std::optional<EvaluationOutcomes::Outcome> shared =
              options_.shared_outcomes ? options_.shared_outcomes->find(shared_key) : std::nullopt;
          EvaluationOutcomes::Outcome outcome;
          for (int n = 1; n <= options_.trials; ++n) {
            ExecOptions exec;
            exec.seed = evaluation_seed(options_.seed, task.id, n);
            exec.control = options_.control;
            // Replay only, unless the strategy writes programs as it reaches lines (VoxPoser).
            exec.code_generator = options_.generate_missing_code ? parts_.planner : nullptr;
            exec.record_frames = false;     // only success counts here
            bool ok_run = false;
            if (shared) {
              ok_run = shared->successes[static_cast<std::size_t>(n - 1)];
            } else if (auto r = parts_.executor->run(version, task, env, exec); !r) {
              if (r.error().code == ErrorCode::cancelled || r.error().code == ErrorCode::deadline_exceeded)
                return r.error();
              score.failure_kinds.emplace_back(to_string(r.error().code));
              ++score.errors;
            } else {
              ok_run = r->success;
              score.model_calls += r->model_calls();
              score.planner_calls += static_cast<int>(r->generated_code.size());
              for (auto& [key, code] : r->generated_code) version.code.insert_or_assign(key, std::move(code));
              if (!ok_run) {
                const Error* e = r->terminal_error();
                score.failure_kinds.emplace_back(e ? std::string(to_string(e->code)) : "goal_not_met");
              }
            }
            outcome.successes.push_back(ok_run);
            if (ok_run) ++score.successes;
            if (auto v = version_of.find(score.skill_hash); v != version_of.end())
              if (auto rt = parts_.store->record_trial(task.id, v->second, ok_run, "eval:" + std::to_string(exec.seed));
                  !rt)
                log(LogLevel::warning, "loop.evaluator", task.id + ": trial counter not updated: " + rt.error().describe());
          }
          if (shared) {
            score.failure_kinds = shared->failure_kinds;
            score.model_calls = shared->model_calls;
            score.planner_calls = shared->planner_calls;
            score.errors = shared->errors;
          } else if (options_.shared_outcomes) {
            outcome.failure_kinds = score.failure_kinds;
            outcome.model_calls = score.model_calls;
            outcome.planner_calls = score.planner_calls;
            outcome.errors = score.errors;
            options_.shared_outcomes->put(shared_key, std::move(outcome));
          }
          evaluated.emplace(score.skill_hash, score);
        }
      }
      if (!from_journal) {
        nlohmann::json line = {{"schema", kEvaluationJournalSchema},
                               {"seed", options_.seed},
                               {"trials", options_.trials},
                               {"reuse", options_.reuse_identical_versions},
                               {"score", detail::to_value(score)}};
        if (auto j = journal.append(line); !j) return j.error();
      }
      if (options_.on_snapshot) {
        std::lock_guard lock(progress_mutex);
        options_.on_snapshot(task.id, k, score.successes, score.trials);
      }
      per_task[i].push_back(std::move(score));
    }
    return ok();
  };
  EvaluationResult result;
  auto r = detail::for_each_task(tasks.size(), options_.jobs, parts_.make_environment, body);
  if (!r) {
    if (r.error().code != ErrorCode::cancelled && r.error().code != ErrorCode::deadline_exceeded) return r.error();
    result.complete = false;
  }
  for (auto& v : per_task)
    for (auto& s : v) result.scores.push_back(std::move(s));
  return result;
}

}  // namespace vireskill::loop
