#include "vireskill/loop/trainer.hpp"

#include <chrono>
#include <map>
#include <mutex>
#include <set>

#include "core/json_internal.hpp"
#include "loop/evidence_files.hpp"
#include "loop/journal_file.hpp"
#include "loop/parallel.hpp"
#include "loop/records_json.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/core/usage.hpp"
#include "vireskill/loop/journal.hpp"
#include "vireskill/loop/seeds.hpp"

namespace vireskill::loop {

namespace {
constexpr std::pair<IterationAction, std::string_view> kActionNames[] = {
    {IterationAction::stored, "stored"},       {IterationAction::kept, "kept"},
    {IterationAction::regenerated, "regenerated"}, {IterationAction::replanned, "replanned"},
    {IterationAction::no_replan, "no_replan"}, {IterationAction::error, "error"},
};
}  // namespace

std::string_view to_string(IterationAction action) noexcept {
  for (const auto& [a, n] : kActionNames)
    if (a == action) return n;
  return "unknown";
}

bool iteration_action_from_string(std::string_view name, IterationAction& out) noexcept {
  for (const auto& [a, n] : kActionNames)
    if (n == name) {
      out = a;
      return true;
    }
  return false;
}

namespace {
using nlohmann::json;

Error invalid(std::string m) { return make_error(ErrorCode::invalid_argument, std::move(m)); }

void add_usage(std::map<std::string, ModelUsage>& into, const std::map<std::string, ModelUsage>& from) {
  for (const auto& [phase, u] : from) into[phase] += u;
}

// An iteration's usage: what its meter counted (every LanguageModel call,
// failed ones included), plus what components reported for phases the meter
// never saw (a host planner that calls its model through another API).
std::map<std::string, ModelUsage> iteration_usage(const UsageMeter& meter,
                                                  const std::map<std::string, ModelUsage>& reported) {
  auto out = meter.totals();
  for (const auto& [phase, u] : reported)
    if (!out.count(phase)) out[phase] = u;
  return out;
}

// The repaired skill keeps generated code that still applies: composer
// programs of lines still in the plan, and the low-level programs (keyed by
// their query, so a changed query is simply regenerated). After a code_error
// nothing generated is trusted and all code is dropped.
Skill repaired(const Skill& failed, Plan plan, const Diagnosis& d) {
  Skill s;
  s.task_id = failed.task_id;
  s.task_description = failed.task_description;
  s.plan = std::move(plan);
  if (d.kind == DiagnosisKind::code_error) return s;
  std::set<std::string> lines;
  for (const auto& st : s.plan.steps) lines.insert(st.instruction);
  for (const auto& [key, code] : failed.code)
    if (key.kind != LmpKind::composer || lines.count(key.query)) s.code.emplace(key, code);
  return s;
}

json journal_line(const IterationRecord& r, const std::optional<Skill>& next, bool next_from_memory,
                  const std::string& strategy) {
  json line = {{"schema", kTrainingJournalSchema}, {"strategy", strategy}, {"record", detail::to_value(r)}};
  line["next_skill"] = next ? json_detail::to_value(*next) : json(nullptr);
  line["next_from_memory"] = next_from_memory;
  return line;
}

struct Resumed {
  std::vector<IterationRecord> records;
  std::optional<Skill> next;
  bool next_from_memory = false;
};

Result<std::map<TaskId, Resumed>> read_journal(const std::filesystem::path& path, const std::string& strategy) {
  std::map<TaskId, Resumed> out;
  auto text = detail::read_journal_text(path);
  if (!text) return text.error();
  auto entries = parse_training_journal(*text, path.string());
  if (!entries) return entries.error();
  for (auto& e : *entries) {
    if (e.strategy != strategy)
      return make_error(ErrorCode::invalid_argument, "the journal '" + path.string() + "' was written by strategy '" +
                                                         e.strategy + "', not '" + strategy + "'");
    Resumed& r = out[e.record.task];
    if (r.records.empty() && e.record.iteration != 1)
      return make_error(ErrorCode::corrupt_data, "the journal '" + path.string() + "' starts task '" + e.record.task +
                                                     "' at iteration " + std::to_string(e.record.iteration));
    r.next = std::move(e.next_skill);
    r.next_from_memory = e.next_from_memory;
    r.records.push_back(std::move(e.record));
  }
  return out;
}

}  // namespace

struct Trainer::TaskState {
  std::vector<IterationRecord> records;
  std::optional<Skill> current;  ///< the skill to continue with after the last finished iteration
  bool from_memory = false;
  detail::JournalAppender* journal = nullptr;
  detail::EvidenceFiles* evidence = nullptr;  ///< beside the journal (null: none)
  std::mutex* progress_mutex = nullptr;
  [[nodiscard]] int done() const { return records.empty() ? 0 : records.back().iteration; }
};

struct SharedRollouts::State {
  mutable std::mutex mutex;
  std::size_t capacity = 0;
  std::size_t frame_budget = 0;
  std::size_t frame_bytes = 0;
  std::map<std::string, Rollout> rollouts;
  std::size_t hits = 0;
};

SharedRollouts::SharedRollouts(std::size_t capacity, std::size_t frame_bytes) : state_(std::make_unique<State>()) {
  state_->capacity = capacity;
  state_->frame_budget = frame_bytes;
}
SharedRollouts::~SharedRollouts() = default;

std::optional<Rollout> SharedRollouts::find(const std::string& key) const {
  std::lock_guard lock(state_->mutex);
  auto it = state_->rollouts.find(key);
  if (it == state_->rollouts.end()) return std::nullopt;
  ++state_->hits;
  return it->second;
}

void SharedRollouts::put(const std::string& key, const Rollout& rollout) {
  std::lock_guard lock(state_->mutex);
  if (state_->rollouts.size() >= state_->capacity || state_->rollouts.count(key)) return;
  std::size_t bytes = 0;
  if (!rollout.success)  // only a failure is reflected on: successes keep no frames
    for (const Frame& f : rollout.frames)
      bytes += f.rgb.size() + f.depth_mm.size() * sizeof(std::uint16_t) + f.segments.size();
  if (state_->frame_bytes + bytes > state_->frame_budget) return;
  Rollout kept = rollout;
  if (kept.success) kept.frames.clear();
  state_->frame_bytes += bytes;
  state_->rollouts.emplace(key, std::move(kept));
}

std::size_t SharedRollouts::hits() const {
  std::lock_guard lock(state_->mutex);
  return state_->hits;
}

Result<void> check_sensors(const Strategy& strategy, const Environment& env) {
  if (!strategy.reflector) return ok();
  const auto sensors = env.sensors();
  if (!sensors) return ok();  // not declared: the first failure it cannot diagnose tells (response_error)
  const std::string gap = missing_sensors(strategy.reflector->needs(), *sensors);
  if (gap.empty()) return ok();
  std::string instead;
  if (sensors->state) instead = "reflector \"oracle\" (privileged state, labelled so)";
  if (sensors->frames) instead += std::string(instead.empty() ? "" : ", or ") + "a model's video or last-frame reflector";
  return make_error(ErrorCode::unsupported,
                    "strategy '" + strategy.name + "': its reflector '" + strategy.reflector->name() + "' needs " + gap +
                        ", which this environment does not give (it declares frames: " + (sensors->frames ? "yes" : "no") +
                        ", depth and masks: " + (sensors->perception ? "yes" : "no") + ", state: " +
                        (sensors->state ? "yes" : "no") + "). " +
                        (instead.empty() ? std::string("Give frames with depth, instance masks and the camera "
                                                       "(docs/c-api.md, docs/python.md: \"What each reflector needs\")")
                                         : "Give frames with depth, instance masks and the camera, or use " + instead) +
                        ".");
}

Trainer::Trainer(LoopComponents components, Strategy strategy, TrainerOptions options)
    : parts_(std::move(components)), strategy_(std::move(strategy)), options_(std::move(options)) {}

Result<TrainingResult> Trainer::run(const std::vector<Task>& tasks) {
  if (!parts_.planner || !parts_.executor || !parts_.store || !parts_.make_environment)
    return invalid("Trainer needs a planner, an executor, a skill store and an environment factory");
  if (auto v = validate(strategy_); !v) return v.error();
  if (options_.rounds < 1 || options_.iterations_per_round < 1 || options_.jobs < 1)
    return invalid("rounds, iterations_per_round and jobs must be >= 1");
  if (options_.until_iteration < 0) return invalid("until_iteration must be >= 0");
  std::set<TaskId> ids;
  for (const auto& t : tasks) {
    if (t.id.empty()) return invalid("a task has an empty id");
    if (!ids.insert(t.id).second) return invalid("task id '" + t.id + "' appears twice");
  }

  // A reflector that cannot work with what the world's sensors give is
  // refused before the first rollout, not discovered as silent "kept"s.
  detail::EnvironmentPool pool(parts_.make_environment, options_.jobs);
  if (strategy_.on_failure == FailureResponse::reflect_and_replan) {
    auto env = pool.slot(0);
    if (!env) return env.error();
    if (auto e = check_sensors(strategy_, **env); !e) return e.error();
  }

  auto resumed = read_journal(options_.journal, strategy_.name);
  if (!resumed) return resumed.error();
  detail::JournalAppender journal;
  if (auto o = journal.open(options_.journal); !o) return o.error();
  std::optional<detail::EvidenceFiles> evidence;
  if (!options_.journal.empty()) evidence.emplace(options_.journal, options_.evidence_bytes);

  std::mutex progress_mutex;
  std::vector<TaskState> states(tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    states[i].journal = &journal;
    states[i].evidence = evidence ? &*evidence : nullptr;
    states[i].progress_mutex = &progress_mutex;
    if (auto it = resumed->find(tasks[i].id); it != resumed->end()) {
      states[i].records = std::move(it->second.records);
      if (evidence)
        for (auto& rec : states[i].records) evidence->load(rec);
      states[i].current = std::move(it->second.next);
      states[i].from_memory = it->second.next_from_memory;
    }
  }

  // Iteration-synchronous: every task finishes iteration i before any starts
  // i + 1, so retrieval at iteration i sees the memory P_{i-1} of every task,
  // as Algorithm 1 reads it, whatever the number of workers.
  TrainingResult result;
  for (int round = 1; round <= options_.rounds && result.complete; ++round) {
    for (int k = 1; k <= options_.iterations_per_round && result.complete; ++k) {
      if (options_.until_iteration > 0 && (round - 1) * options_.iterations_per_round + k > options_.until_iteration)
        break;
      auto r = detail::for_each_task(tasks.size(), pool, [&](std::size_t i, Environment& env) {
        return run_iteration(tasks[i], round, k, env, states[i]);
      });
      if (!r) {
        if (!is_stop(r.error())) return r.error();
        result.complete = false;
      }
    }
  }
  for (auto& s : states)
    for (auto& rec : s.records) result.records.push_back(std::move(rec));
  return result;
}

Result<std::vector<RetrievedExample>> Trainer::examples_for(const Task& task, const Plan* failed, int iteration) const {
  if (!strategy_.examples) return std::vector<RetrievedExample>{};
  // Other tasks' skills as of the previous iteration: those are complete
  // whatever the schedule (this iteration's are still being written).
  const RetrievalRequest req{&task, failed, strategy_.transfer, iteration - 1};
  auto ex = strategy_.examples(req);
  if (!ex) log(LogLevel::warning, "loop.trainer", "retrieval failed, planning without examples: " + ex.error().describe());
  return ex;
}

Result<void> Trainer::run_iteration(const Task& task, int round, int k, Environment& env, TaskState& state) {
  const int iters = options_.iterations_per_round;
  const int base = (round - 1) * iters;
  if (state.done() >= base + k) return ok();  // finished before a resume
  if (strategy_.plan_once && state.done() >= 1) return ok();  // VoxPoser: its one plan is made

  Planner& planner = *parts_.planner;
  std::optional<Skill>& c = state.current;
  if (state.done() <= base) {  // the round starts: from the stored skill, if any (exploitation)
    auto stored = parts_.store->get(task.id, base);
    if (!stored) return stored.error();
    c = *stored;
    state.from_memory = c.has_value();
  }

  if (options_.control.should_stop()) return make_error(ErrorCode::cancelled, "training cancelled");
  const auto t0 = Clock::now();
  IterationRecord rec;
  rec.task = task.id;
  rec.round = round;
  rec.k = k;
  rec.iteration = base + k;
  rec.seed = training_seed(options_.seed, task.id, rec.iteration);
  // Every model call of this iteration is counted here, failed ones included.
  CallControl control = options_.control;
  control.usage = std::make_shared<UsageMeter>();

  auto finish = [&]() -> Result<void> {
    rec.usage = iteration_usage(*control.usage, rec.usage);
    rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    // The frames first: a journaled record always has its evidence beside it.
    if (state.evidence)
      if (auto e = state.evidence->save(rec); !e) return e.error();
    if (auto j = state.journal->append(journal_line(rec, c, state.from_memory, strategy_.name)); !j) return j.error();
    if (options_.on_iteration) {
      std::lock_guard lock(*state.progress_mutex);
      options_.on_iteration(rec);
    }
    state.records.push_back(std::move(rec));
    return ok();
  };

  bool planned_now = false;
  if (!c) {  // no skill yet: plan from the description (the paper's C.planning(D)), with retrieved examples
    PlanContext ctx;
    ctx.control = control;
    auto info = env.reset(task, rec.seed);
    if (!info) {
      rec.action = IterationAction::error;
      rec.error = info.error();
      return finish();
    }
    ctx.object_names = info->object_names;
    ctx.seed = planner_seed(options_.seed, task.id, round, k - 1);
    if (auto ex = examples_for(task, nullptr, rec.iteration)) ctx.examples = std::move(*ex);
    rec.examples = static_cast<int>(ctx.examples.size());
    auto p = planner.plan(task, ctx);
    ++rec.planner_calls;
    if (!p) {
      if (is_stop(p.error())) return p.error();
      rec.action = IterationAction::error;
      rec.error = p.error();
      return finish();
    }
    add_usage(rec.usage, p->usage);
    c = Skill{task.id, task.description, std::move(p->plan), {}, {}};
    state.from_memory = false;
    planned_now = true;
  }
  rec.from_memory = state.from_memory;

  ExecOptions exec;
  exec.seed = rec.seed;
  exec.code_generator = &planner;  // only called for programs missing from the cache
  exec.control = control;
  // A rollout another strategy of this study already ran: the same rollout
  // (with the code it generated, if any). The environment is still reset, so
  // it shows this task's scene afterwards.
  const std::string shared_key = options_.shared_rollouts
                                     ? task.id + '\n' + c->content_hash() + '\n' + std::to_string(rec.seed) + '\n' +
                                           parts_.executor->name() + '\n' + planner.name() + '\n' +
                                           planner.prompt_version()
                                     : std::string();
  auto run_or_share = [&]() -> Result<Rollout> {
    if (options_.shared_rollouts)
      if (auto shared = options_.shared_rollouts->find(shared_key)) {
        if (auto info = env.reset(task, rec.seed); !info) return info.error();
        return std::move(*shared);
      }
    auto r = parts_.executor->run(*c, task, env, exec);
    if (r && options_.shared_rollouts && r->model_calls() == 0) options_.shared_rollouts->put(shared_key, *r);
    return r;
  };
  auto rollout = run_or_share();
  if (!rollout) {
    if (is_stop(rollout.error())) return rollout.error();
    rec.action = IterationAction::error;
    rec.error = rollout.error();
    rec.skill_hash = c->content_hash();
    return finish();
  }
  add_usage(rec.usage, rollout->model_usage);
  rec.planner_calls += static_cast<int>(rollout->generated_code.size());  // programs the planner wrote
  for (auto& [key, code] : rollout->generated_code) c->code.insert_or_assign(key, code);
  rec.skill_hash = c->content_hash();
  rec.success = rollout->success;
  if (const Error* e = rollout->terminal_error()) rec.error = *e;

  if (rollout->success || (strategy_.plan_once && planned_now)) {
    // The prompt version of whatever wrote this skill: the planner's when it
    // planned or repaired it in this round or generated code for it now, else
    // the version the stored skill came with.
    const bool planner_wrote = !state.from_memory || !rollout->generated_code.empty();
    c->provenance = Provenance{planner.name(), strategy_.name,
                               planner_wrote ? planner.prompt_version() : c->provenance.prompt_version, round,
                               rec.iteration, rec.seed};
    auto v = parts_.store->put(*c, rec.iteration);
    if (!v) return v.error();  // the memory must not silently miss a success
    rec.stored_version = v->version;
    rec.action = rollout->success ? IterationAction::stored : IterationAction::kept;
  } else if (k == iters) {
    rec.action = IterationAction::no_replan;  // a repair now would never be verified in this round
  } else {
    if (auto r = respond_to_failure(task, round, k, env, *rollout, control, rec, c, state); !r) return r;
  }
  return finish();
}

Result<void> Trainer::respond_to_failure(const Task& task, int round, int k, Environment& env, const Rollout& rollout,
                                         const CallControl& control, IterationRecord& rec, std::optional<Skill>& c,
                                         TaskState& state) {
  // Failing to respond (a planner or reflector error) keeps the current skill
  // for the next iteration; only a stop request ends the round.
  auto keep_after = [&](const Error& e) -> Result<void> {
    if (is_stop(e)) return e;
    rec.action = IterationAction::kept;
    rec.response_error = e;
    log(LogLevel::warning, "loop.trainer", task.id + ": could not respond to the failure: " + e.describe());
    return ok();
  };
  Planner& planner = *parts_.planner;
  PlanContext ctx;
  ctx.control = control;
  ctx.object_names = env.object_names();
  ctx.seed = planner_seed(options_.seed, task.id, round, k);
  ctx.attempt = k;
  switch (strategy_.on_failure) {
    case FailureResponse::keep:
      rec.action = IterationAction::kept;
      return ok();
    case FailureResponse::regenerate: {
      auto p = planner.plan(task, ctx);  // a new planner seed: a fresh plan, not a resend
      ++rec.planner_calls;
      if (!p) return keep_after(p.error());
      add_usage(rec.usage, p->usage);
      c = Skill{task.id, task.description, std::move(p->plan), {}, {}};
      state.from_memory = false;
      rec.action = IterationAction::regenerated;
      return ok();
    }
    case FailureResponse::reflect_and_replan: {
      auto refl = strategy_.reflector->diagnose(task, *c, rollout, control);
      if (!refl) return keep_after(refl.error());
      add_usage(rec.usage, refl->usage);
      // The repair gets what the strategy's method has, nothing more; the
      // record keeps the same (what this column knew about the failure).
      const Diagnosis given = filter_diagnosis(refl->diagnosis, strategy_.contract);
      rec.diagnosis = given;
      for (int f : given.evidence_frames) {
        if (static_cast<int>(rec.evidence.size()) >= options_.evidence_frames) break;
        if (f >= 0 && f < static_cast<int>(rollout.frames.size()))
          rec.evidence.push_back(rollout.frames[static_cast<std::size_t>(f)]);
      }
      if (auto ex = examples_for(task, &c->plan, rec.iteration)) ctx.examples = std::move(*ex);
      rec.examples = static_cast<int>(ctx.examples.size());
      auto p = planner.replan(task, c->plan, given, ctx);
      ++rec.planner_calls;
      if (!p) return keep_after(p.error());
      add_usage(rec.usage, p->usage);
      c = repaired(*c, std::move(p->plan), given);
      state.from_memory = false;
      rec.action = IterationAction::replanned;
      return ok();
    }
  }
  return ok();
}

}  // namespace vireskill::loop
