// Algorithm 1 and 2 semantics, checked with the shipped fakes.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <optional>
#include <fstream>

#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/run_directory.hpp"
#include "vireskill/loop/seeds.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::loop;
using namespace vireskill::testing;
using What = RecordingPlanner::Call::What;

namespace {
FakeSceneConfig scene() {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  return cfg;
}
EnvironmentFactory fake_envs() {
  return []() -> Result<std::unique_ptr<Environment>> { return std::make_unique<FakeEnvironment>(scene()); };
}
std::vector<Task> tasks(int n) {
  std::vector<Task> out;
  for (int i = 0; i < n; ++i)
    out.push_back({"task/" + std::to_string(i), "put block " + std::to_string(i) + " on the plate", "test", "g", {}});
  return out;
}
Plan short_plan() { return Plan{{{"grasp the red block"}, {"open gripper"}}}; }
Plan fixed_plan() { return Plan{{{"grasp the red block"}, {"move to 5cm above the plate"}, {"open gripper"}}}; }

// Executes successfully iff the plan has the "move ..." line (the repair).
bool needs_move(const Skill& s, const Task&, std::uint64_t) { return s.plan.steps.size() == 3; }

struct Rig {
  RecordingPlanner planner;
  RecordingExecutor executor;
  RecordingReflector reflector;
  InMemorySkillStore store;
  Rig() {
    planner.script_plans({short_plan()}).script_replans({fixed_plan()});
    executor.set_outcome(needs_move);
  }
  LoopComponents parts() { return {&planner, &executor, &store, fake_envs()}; }
  Strategy vireskill() { return Strategy{"vireskill", FailureResponse::reflect_and_replan, &reflector, {}, true}; }
};

int count_action(const TrainingResult& r, IterationAction action) {
  return static_cast<int>(std::count_if(r.records.begin(), r.records.end(),
                                        [&](const IterationRecord& x) { return x.action == action; }));
}
}  // namespace

TEST_CASE("Trainer: failure, reflection, replan, success, then replay from memory", "[loop][trainer]") {
  Rig rig;
  Trainer trainer(rig.parts(), rig.vireskill());
  auto r = trainer.run(tasks(1));
  REQUIRE(r.ok());
  REQUIRE(r->complete);
  REQUIRE(r->records.size() == 10);
  const auto& rec = r->records;
  CHECK_FALSE(rec[0].success);
  CHECK(rec[0].action == IterationAction::replanned);
  REQUIRE(rec[0].diagnosis);
  CHECK(rec[1].success);
  CHECK(rec[1].action == IterationAction::stored);
  CHECK(rec[1].stored_version == 1);
  // Unchanged code is re-stored, not re-made: still version 1.
  for (int i = 2; i < 10; ++i) {
    CHECK(rec[static_cast<std::size_t>(i)].success);
    CHECK(rec[static_cast<std::size_t>(i)].stored_version == 1);
  }
  // Round 2 starts from memory: no new plan, and no model calls at all.
  CHECK(rig.planner.count(What::plan) == 1);
  CHECK(rig.planner.count(What::replan) == 1);
  for (int i = 5; i < 10; ++i) {
    CHECK(rec[static_cast<std::size_t>(i)].from_memory);
    CHECK(rec[static_cast<std::size_t>(i)].model_calls() == 0);
  }
  CHECK(rec[0].model_calls() > 0);
  // Snapshot semantics: nothing at iteration 1, the repaired skill from 2 on.
  CHECK_FALSE(rig.store.get("task/0", 1)->has_value());
  REQUIRE(rig.store.get("task/0", 2)->has_value());
  CHECK((*rig.store.get("task/0", 2))->plan == fixed_plan());
  CHECK(rig.store.history("task/0")->front().iterations == std::vector<int>{2, 3, 4, 5, 6, 7, 8, 9, 10});
}

TEST_CASE("Trainer: at most iterations-1 replans per round", "[loop][trainer]") {
  Rig rig;
  rig.executor.set_outcome([](const Skill&, const Task&, std::uint64_t) { return false; });
  Trainer trainer(rig.parts(), rig.vireskill());
  auto r = trainer.run(tasks(2));
  REQUIRE(r.ok());
  CHECK(r->records.size() == 20);
  CHECK(rig.planner.count(What::replan) == 2 * 2 * 4);
  CHECK(count_action(*r, IterationAction::no_replan) == 4);
  CHECK(rig.reflector.calls().size() == 16);
  // Nothing succeeded, so the memory is empty and round 2 planned afresh.
  CHECK(rig.store.tasks()->empty());
  CHECK(rig.planner.count(What::plan) == 4);
}

TEST_CASE("Trainer: strategies differ only in the failure response", "[loop][trainer]") {
  SECTION("voxposer makes one plan per task, stores it whatever the outcome, and never plans again") {
    Rig rig;
    Strategy voxposer{"voxposer", FailureResponse::keep, nullptr, {}, true};
    voxposer.plan_once = true;
    Trainer t(rig.parts(), voxposer);
    auto r = t.run(tasks(2));
    REQUIRE(r.ok());
    CHECK(rig.planner.count(What::replan) == 0);
    CHECK(rig.planner.count(What::plan) == 2);  // one per task, over both rounds
    REQUIRE(r->records.size() == 2);            // only the first iteration of each task runs
    CHECK_FALSE(r->records[0].success);
    CHECK(r->records[0].action == IterationAction::kept);
    CHECK(r->records[0].stored_version == 1);
    // The failed plan is the task's skill at every snapshot: evaluation scores it.
    REQUIRE(rig.store.get("task/0", 10)->has_value());
    CHECK((*rig.store.get("task/0", 10))->plan == short_plan());
  }
  SECTION("retry regenerates from the description") {
    Rig rig;
    rig.planner.script_plans({short_plan(), short_plan(), fixed_plan()});
    Trainer t(rig.parts(), Strategy{"retry", FailureResponse::regenerate, nullptr, {}, true});
    auto r = t.run(tasks(1));
    REQUIRE(r.ok());
    CHECK(rig.planner.count(What::replan) == 0);
    CHECK(r->records[0].action == IterationAction::regenerated);
    CHECK(r->records[2].success);
    CHECK(rig.reflector.calls().empty());
  }
  SECTION("a reflecting strategy without a reflector is refused") {
    Rig rig;
    Trainer t(rig.parts(), Strategy{"broken", FailureResponse::reflect_and_replan, nullptr, {}, true});
    CHECK(t.run(tasks(1)).error().code == ErrorCode::invalid_argument);
  }
}

TEST_CASE("Trainer: retrieval is asked for the first plan and every replan", "[loop][trainer]") {
  Rig rig;
  std::vector<RetrievalRequest> seen;
  std::vector<std::optional<Plan>> failed;
  Strategy s = rig.vireskill();
  s.transfer = false;
  s.examples = [&](const RetrievalRequest& q) -> Result<std::vector<RetrievedExample>> {
    seen.push_back(q);
    failed.push_back(q.failed_plan ? std::optional<Plan>(*q.failed_plan) : std::nullopt);
    RetrievedExample e;
    e.skill.task_id = "other";
    e.skill.plan = fixed_plan();
    return std::vector<RetrievedExample>{e};
  };
  Trainer t(rig.parts(), s);
  auto r = t.run(tasks(1));
  REQUIRE(r.ok());
  REQUIRE(seen.size() == 2);  // the first plan, then the replan after iteration 1
  CHECK_FALSE(seen[0].transfer);
  CHECK_FALSE(failed[0]);
  CHECK(seen[0].other_tasks_as_of == 0);
  REQUIRE(failed[1]);
  CHECK(*failed[1] == short_plan());
  CHECK(seen[1].other_tasks_as_of == 0);  // iteration 1's replan: other tasks as of iteration 0
  const auto calls = rig.planner.calls();
  auto plan = std::find_if(calls.begin(), calls.end(), [](const auto& c) { return c.what == What::plan; });
  auto replan = std::find_if(calls.begin(), calls.end(), [](const auto& c) { return c.what == What::replan; });
  REQUIRE(plan != calls.end());
  REQUIRE(replan != calls.end());
  CHECK(plan->examples == 1);
  CHECK(replan->examples == 1);
  CHECK(r->records[0].examples == 1);
  // plan + replan + the two programs generated for the plan's lines in the rollout
  CHECK(r->records[0].planner_calls == 2 + 2);
}

namespace {
// A planner that adopts a retrieved skill that has the "move" line (the
// transfer), and otherwise finds that line by itself only at its
// `difficulty`-th replan of a task.
class LearningPlanner final : public Planner {
 public:
  [[nodiscard]] std::string name() const override { return "learning"; }

 protected:
  Result<PlanResult> do_plan(const Task&, const PlanContext& c) override { return adopt(c).value_or(PlanResult{short_plan(), {}}); }
  Result<PlanResult> do_replan(const Task& task, const Plan&, const Diagnosis&, const PlanContext& c) override {
    if (auto a = adopt(c)) return *a;
    const int difficulty = task.id == "task/0" ? 1 : 4;
    if (c.attempt >= difficulty) return PlanResult{fixed_plan(), {}};
    Plan p = short_plan();
    p.steps.push_back({"wait " + std::to_string(c.attempt)});
    return PlanResult{p, {}};
  }
  Result<LmpResult> do_generate_lmp(LmpKind, std::string_view, const LmpContext&) override { return LmpResult{"pass", {}}; }

 private:
  static std::optional<PlanResult> adopt(const PlanContext& c) {
    for (const auto& e : c.examples)
      if (e.skill.plan == fixed_plan()) return PlanResult{e.skill.plan, {}};
    return std::nullopt;
  }
};

/// Formula R's contract in miniature: other tasks' skills as of the request's
/// iteration when transfer is on, else only the task's own.
ExampleSource store_examples(SkillStore& store) {
  return [&store](const RetrievalRequest& q) -> Result<std::vector<RetrievedExample>> {
    std::vector<RetrievedExample> out;
    auto ids = store.tasks();
    if (!ids) return ids.error();
    for (const auto& id : *ids) {
      const bool own = id == q.task->id;
      if (!own && !q.transfer) continue;
      auto skill = own ? store.get(id) : store.get(id, q.other_tasks_as_of.value_or(1000000));
      if (!skill) return skill.error();
      if (*skill) out.push_back(RetrievedExample{**skill, own ? 1.0 : 0.5, RetrievalRule::task_similarity});
    }
    return out;
  };
}
}  // namespace

TEST_CASE("Trainer: skill transfer makes related tasks learn in fewer iterations (the ablation)", "[loop][trainer]") {
  auto first_success = [](bool transfer, int jobs) {
    LearningPlanner planner;
    RecordingExecutor executor;
    executor.set_outcome([](const Skill& s, const Task&, std::uint64_t) { return s.plan == fixed_plan(); });
    RecordingReflector reflector;
    InMemorySkillStore store;
    Strategy s{transfer ? "vireskill" : "vireskill-no-transfer", FailureResponse::reflect_and_replan, &reflector,
               store_examples(store), transfer};
    TrainerOptions o;
    o.rounds = 1;
    o.jobs = jobs;
    auto r = Trainer({&planner, &executor, &store, fake_envs()}, s, o).run(tasks(4));
    REQUIRE(r.ok());
    std::map<std::string, int> first;
    int successes = 0;
    for (const auto& x : r->records) {
      successes += x.success;
      if (x.success && !first.count(x.task)) first[x.task] = x.iteration;
    }
    return std::pair{first, successes};
  };
  const auto [with, with_successes] = first_success(true, 1);
  const auto [without, without_successes] = first_success(false, 1);
  // task/0 learns alone at iteration 2 either way; its siblings see its skill
  // from iteration 3 (P_2) and succeed at 4 with transfer, at 5 without.
  CHECK(with.at("task/0") == 2);
  CHECK(without.at("task/0") == 2);
  for (const char* t : {"task/1", "task/2", "task/3"}) {
    CHECK(with.at(t) == 4);
    CHECK(without.at(t) == 5);
  }
  CHECK(with_successes == 4 + 3 * 2);
  CHECK(without_successes == 4 + 3 * 1);
  // Iteration-synchronous: the same with parallel workers.
  CHECK(first_success(true, 3).first == with);
}

TEST_CASE("Trainer: results do not depend on --jobs", "[loop][trainer]") {
  auto run_with = [](int jobs) {
    Rig rig;
    // Outcome depends on the seed and the skill: a fixed pseudo-random mix of successes.
    rig.executor.set_outcome([](const Skill& s, const Task&, std::uint64_t seed) {
      return (seed ^ std::hash<std::string>{}(s.content_hash())) % 3 == 0;
    });
    TrainerOptions o;
    o.jobs = jobs;
    o.seed = 99;
    Trainer t(rig.parts(), rig.vireskill(), o);
    auto r = t.run(tasks(5));
    REQUIRE(r.ok());
    std::vector<std::tuple<std::string, int, bool, IterationAction, std::string>> key;
    for (const auto& x : r->records) key.emplace_back(x.task, x.iteration, x.success, x.action, x.skill_hash);
    return key;
  };
  const auto one = run_with(1);
  CHECK(one.size() == 50);
  CHECK(run_with(3) == one);
  CHECK(run_with(8) == one);
}

TEST_CASE("Trainer: an interrupted run resumes to the same result", "[loop][trainer]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vireskill_resume_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto journal = dir / "journal.jsonl";
  std::filesystem::remove(journal);

  auto outcome = [](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 4 != 0; };
  std::vector<std::tuple<std::string, int, bool, IterationAction>> full;
  {
    Rig rig;
    rig.executor.set_outcome(outcome);
    Trainer t(rig.parts(), rig.vireskill());
    auto r = t.run(tasks(2));
    REQUIRE(r.ok());
    for (const auto& x : r->records) full.emplace_back(x.task, x.iteration, x.success, x.action);
  }
  Rig rig;  // the same store survives the interruption, as a database would
  rig.executor.set_outcome(outcome);
  {
    std::stop_source stop;
    int seen = 0;
    TrainerOptions o;
    o.journal = journal;
    o.control.stop = stop.get_token();
    o.on_iteration = [&](const IterationRecord&) {
      if (++seen == 7) stop.request_stop();
    };
    Trainer t(rig.parts(), rig.vireskill(), o);
    auto r = t.run(tasks(2));
    REQUIRE(r.ok());
    CHECK_FALSE(r->complete);
    CHECK(r->records.size() < 20);
  }
  TrainerOptions o;
  o.journal = journal;
  Trainer t(rig.parts(), rig.vireskill(), o);
  auto r = t.run(tasks(2));
  REQUIRE(r.ok());
  CHECK(r->complete);
  std::vector<std::tuple<std::string, int, bool, IterationAction>> resumed;
  for (const auto& x : r->records) resumed.emplace_back(x.task, x.iteration, x.success, x.action);
  CHECK(resumed == full);

  // A journal from another strategy is refused, a corrupt middle line is a parse error.
  Trainer other(rig.parts(), Strategy{"retry", FailureResponse::regenerate, nullptr, {}, true}, o);
  CHECK(other.run(tasks(2)).error().code == ErrorCode::invalid_argument);
  {
    std::ofstream bad(dir / "bad.jsonl");
    bad << "{garbage\n{\"also\": 1}\n";
  }
  TrainerOptions ob;
  ob.journal = dir / "bad.jsonl";
  Trainer broken(rig.parts(), rig.vireskill(), ob);
  auto e = broken.run(tasks(2));
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().code == ErrorCode::parse_error);
  CHECK(e.error().message.find("bad.jsonl:1") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("Evaluator: scores 0 without a skill, replays with zero model calls, reuses versions", "[loop][evaluator]") {
  Rig rig;
  Trainer trainer(rig.parts(), rig.vireskill());
  REQUIRE(trainer.run(tasks(1)).ok());

  RecordingExecutor eval_exec;
  eval_exec.set_outcome([](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 2; });
  LoopComponents parts{nullptr, &eval_exec, &rig.store, fake_envs()};
  Evaluator ev(parts);
  auto r = ev.run(tasks(1));
  REQUIRE(r.ok());
  REQUIRE(r->scores.size() == 10);
  const auto* s1 = r->find("task/0", 1);
  REQUIRE(s1);
  CHECK_FALSE(s1->has_skill);
  CHECK(s1->rate() == 0.0);
  const auto* s2 = r->find("task/0", 2);
  CHECK(s2->has_skill);
  CHECK_FALSE(s2->reused);
  for (int k = 3; k <= 10; ++k) CHECK(r->find("task/0", k)->reused);
  for (const auto& s : r->scores) CHECK(s.model_calls == 0);
  // Only one version was executed: 5 trials, all replays (no code generator).
  const auto calls = eval_exec.calls();
  CHECK(calls.size() == 5);
  for (const auto& c : calls) {
    CHECK_FALSE(c.could_generate);
    CHECK((c.seed >> 63) == 1);  // evaluation seeds never equal training seeds
  }
  const auto curve = r->learning_curve();
  REQUIRE(curve.size() == 10);
  CHECK(curve[0] == 0.0);
  CHECK(curve[1] == s2->rate());
  CHECK(rig.store.history("task/0")->front().trials == 5);

  EvaluatorOptions no_reuse;
  no_reuse.reuse_identical_versions = false;
  RecordingExecutor exec2;
  exec2.set_outcome([](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 2; });
  Evaluator ev2(LoopComponents{nullptr, &exec2, &rig.store, fake_envs()}, no_reuse);
  auto r2 = ev2.run(tasks(1));
  REQUIRE(r2.ok());
  CHECK(exec2.calls().size() == 45);
  CHECK(r2->learning_curve() == curve);  // reuse changes cost, not results
}

TEST_CASE("Trainer: a replay another strategy ran is not run again", "[loop][trainer]") {
  // Two trainers of one study on the same tasks: the second finds every
  // rollout of the same skill content and seed already made.
  Rig a, b;
  TrainerOptions to;
  to.shared_rollouts = std::make_shared<SharedRollouts>();
  auto ra = Trainer(a.parts(), a.vireskill(), to).run(tasks(2));
  auto rb = Trainer(b.parts(), b.vireskill(), to).run(tasks(2));
  REQUIRE(ra.ok());
  REQUIRE(rb.ok());
  // The rollouts whose code generation called a model (the fake planner
  // reports one call per program: the first run of each new plan, 4 here)
  // run again; the other 16 are taken.
  CHECK(a.executor.calls().size() == 20);
  CHECK(to.shared_rollouts->hits() == 16);
  CHECK(b.executor.calls().size() == 4);
  REQUIRE(ra->records.size() == rb->records.size());
  for (std::size_t i = 0; i < ra->records.size(); ++i) {
    CHECK(rb->records[i].success == ra->records[i].success);
    CHECK(rb->records[i].action == ra->records[i].action);
    CHECK(rb->records[i].skill_hash == ra->records[i].skill_hash);
    CHECK(rb->records[i].stored_version == ra->records[i].stored_version);
    CHECK(rb->records[i].planner_calls == ra->records[i].planner_calls);  // the journal's counts stay exact
  }
  // The failures were reflected on in both, with the same frames.
  CHECK(b.reflector.calls().size() == a.reflector.calls().size());
  for (std::size_t i = 0; i < a.reflector.calls().size(); ++i)
    CHECK(b.reflector.calls()[i].frames == a.reflector.calls()[i].frames);
  CHECK(*b.store.history("task/0") == *a.store.history("task/0"));

  // Another seed base: other rollouts, all run.
  Rig c;
  TrainerOptions other = to;
  other.seed = 5;
  const std::size_t hits = to.shared_rollouts->hits();
  REQUIRE(Trainer(c.parts(), c.vireskill(), other).run(tasks(2)).ok());
  CHECK(to.shared_rollouts->hits() == hits);
  CHECK(c.executor.calls().size() == 20);
}

namespace {
// A planner that writes programs without a model (as the offline planner does):
// the fake planner's results with their usage removed.
class RuleBasedPlanner final : public Planner {
 public:
  explicit RuleBasedPlanner(Planner& inner) : inner_(inner) {}
  std::string name() const override { return "rule-based"; }
  int programs = 0;

 protected:
  Result<PlanResult> do_plan(const Task& t, const PlanContext& c) override { return inner_.plan(t, c); }
  Result<PlanResult> do_replan(const Task& t, const Plan& f, const Diagnosis& d, const PlanContext& c) override {
    return inner_.replan(t, f, d, c);
  }
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& c) override {
    auto r = inner_.generate_lmp(kind, query, c);
    if (r) r->usage.clear();
    ++programs;
    return r;
  }

 private:
  Planner& inner_;
};
}  // namespace

TEST_CASE("SharedRollouts: successes drop their frames, failures stay within the frame budget", "[loop][trainer]") {
  Frame frame;
  frame.width = frame.height = 10;
  frame.rgb.assign(300, 7);
  SharedRollouts shared(8, 500);  // room for one failure's frame (300 bytes), not two
  Rollout ok_run, failed;
  ok_run.success = true;
  ok_run.frames = {frame, frame};
  failed.frames = {frame};
  shared.put("ok", ok_run);
  shared.put("failed", failed);
  shared.put("failed again", failed);
  REQUIRE(shared.find("ok").has_value());
  CHECK(shared.find("ok")->frames.empty());
  REQUIRE(shared.find("failed").has_value());
  CHECK(shared.find("failed")->frames.size() == 1);
  CHECK_FALSE(shared.find("failed again").has_value());  // over the budget: run again, never frameless
  CHECK(shared.hits() == 4);  // every find that found one
}

TEST_CASE("Trainer: rollouts that wrote code without a model are shared with that code", "[loop][trainer]") {
  Rig a, b;
  RuleBasedPlanner pa(a.planner), pb(b.planner);
  TrainerOptions to;
  to.shared_rollouts = std::make_shared<SharedRollouts>();
  auto ra = Trainer(LoopComponents{&pa, &a.executor, &a.store, fake_envs()}, a.vireskill(), to).run(tasks(2));
  auto rb = Trainer(LoopComponents{&pb, &b.executor, &b.store, fake_envs()}, b.vireskill(), to).run(tasks(2));
  REQUIRE(ra.ok());
  REQUIRE(rb.ok());
  CHECK(a.executor.calls().size() == 20);
  CHECK(b.executor.calls().empty());
  CHECK(pa.programs > 0);
  CHECK(pb.programs == 0);  // the shared rollouts brought their programs
  REQUIRE(ra->records.size() == rb->records.size());
  for (std::size_t i = 0; i < ra->records.size(); ++i) {
    CHECK(rb->records[i].planner_calls == ra->records[i].planner_calls);
    CHECK(rb->records[i].skill_hash == ra->records[i].skill_hash);
  }
  CHECK(*b.store.history("task/1") == *a.store.history("task/1"));
}

namespace {
// Evaluates `store` (two tasks) with a fresh executor scripted by `outcome`:
// the number of rollouts it ran.
std::size_t evaluation_rollouts(SkillStore& store, const EvaluatorOptions& options, RecordingExecutor::Outcome outcome) {
  RecordingExecutor executor;
  executor.set_outcome(std::move(outcome));
  REQUIRE(Evaluator(LoopComponents{nullptr, &executor, &store, fake_envs()}, options).run(tasks(2)).ok());
  return executor.calls().size();
}
}  // namespace

TEST_CASE("Evaluator: a version another strategy evaluated is not run again", "[loop][evaluator]") {
  // Two strategies' memories holding the same skill versions (as two
  // strategies of a study whose first plans succeed), one set of shared outcomes.
  Rig a, b;
  REQUIRE(Trainer(a.parts(), a.vireskill()).run(tasks(2)).ok());
  REQUIRE(Trainer(b.parts(), b.vireskill()).run(tasks(2)).ok());
  auto outcome = [](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 2; };
  EvaluatorOptions eo;
  eo.shared_outcomes = std::make_shared<EvaluationOutcomes>();
  RecordingExecutor first, second;
  first.set_outcome(outcome);
  second.set_outcome(outcome);
  auto ra = Evaluator(LoopComponents{nullptr, &first, &a.store, fake_envs()}, eo).run(tasks(2));
  auto rb = Evaluator(LoopComponents{nullptr, &second, &b.store, fake_envs()}, eo).run(tasks(2));
  REQUIRE(ra.ok());
  REQUIRE(rb.ok());
  CHECK(first.calls().size() == 10);  // one version per task, 5 trials each
  CHECK(second.calls().empty());
  CHECK(eo.shared_outcomes->hits() == 2);
  REQUIRE(ra->scores.size() == rb->scores.size());
  for (std::size_t i = 0; i < ra->scores.size(); ++i) {
    CHECK(rb->scores[i].successes == ra->scores[i].successes);
    CHECK(rb->scores[i].failure_kinds == ra->scores[i].failure_kinds);
    CHECK(rb->scores[i].reused == ra->scores[i].reused);
  }
  // The second memory's trial counters are its own, as if it had run them.
  CHECK(*b.store.history("task/0") == *a.store.history("task/0"));
  CHECK(b.store.history("task/0")->front().trials == 5);

  // Other seeds are other trials: nothing is shared.
  EvaluatorOptions other = eo;
  other.seed = 7;
  CHECK(evaluation_rollouts(b.store, other, outcome) == 10);
}

TEST_CASE("Seeds: deterministic, distinct, disjoint halves", "[loop][seeds]") {
  CHECK(training_seed(1, "a", 1) == training_seed(1, "a", 1));
  CHECK(training_seed(1, "a", 1) != training_seed(1, "a", 2));
  CHECK(training_seed(1, "a", 1) != training_seed(1, "b", 1));
  CHECK(training_seed(1, "a", 1) != training_seed(2, "a", 1));
  for (int i = 1; i < 50; ++i) {
    CHECK((training_seed(3, "t", i) >> 63) == 0);
    CHECK((evaluation_seed(3, "t", i) >> 63) == 1);
  }
  CHECK(planner_seed(0, "t", 1, 0) != planner_seed(0, "t", 1, 1));
  CHECK(planner_seed(0, "t", 1, 0) != planner_seed(0, "t", 2, 0));
}

namespace {
// Every field a resumed run must reproduce (the timings aside).
std::string fingerprint(const IterationRecord& x) {
  std::string s = x.task + "|" + std::to_string(x.iteration) + "|" + std::to_string(x.success) + "|" +
                  std::to_string(x.from_memory) + "|" + x.skill_hash + "|" + std::to_string(x.stored_version) + "|" +
                  std::string(to_string(x.action)) + "|" + std::to_string(x.seed) + "|" + (x.diagnosis ? x.diagnosis->explanation : "-") + "|" +
                  (x.error ? x.error->describe() : "-");
  for (const auto& [phase, u] : x.usage) s += "|" + phase + ":" + std::to_string(u.calls);
  return s;
}
}  // namespace

TEST_CASE("Trainer: a stop after any iteration resumes to exactly the uninterrupted records", "[loop][trainer]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vireskill_cut_" + std::to_string(::getpid()));
  // Fails on some seeds whatever the plan, so round 2 starts from memory,
  // fails, and replans: the case whose from_memory a resume used to get wrong.
  auto outcome = [](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 3 != 0; };
  std::vector<std::string> full;
  bool replanned_from_memory = false;
  {
    Rig rig;
    rig.executor.set_outcome(outcome);
    auto r = Trainer(rig.parts(), rig.vireskill()).run(tasks(2));
    REQUIRE(r.ok());
    for (const auto& x : r->records) {
      full.push_back(fingerprint(x));
      replanned_from_memory |= x.from_memory && x.action == IterationAction::replanned;
    }
  }
  REQUIRE(full.size() == 20);
  REQUIRE(replanned_from_memory);  // the scenario is exercised
  for (int cut = 1; cut < 20; ++cut) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    Rig rig;
    rig.executor.set_outcome(outcome);
    {
      std::stop_source stop;
      int seen = 0;
      TrainerOptions o;
      o.journal = dir / "journal.jsonl";
      o.control.stop = stop.get_token();
      o.on_iteration = [&](const IterationRecord&) {
        if (++seen == cut) stop.request_stop();
      };
      REQUIRE(Trainer(rig.parts(), rig.vireskill(), o).run(tasks(2)).ok());
    }
    TrainerOptions o;
    o.journal = dir / "journal.jsonl";
    auto r = Trainer(rig.parts(), rig.vireskill(), o).run(tasks(2));
    REQUIRE(r.ok());
    std::vector<std::string> resumed;
    for (const auto& x : r->records) resumed.push_back(fingerprint(x));
    INFO("stopped after iteration " << cut);
    CHECK(resumed == full);
  }
  std::filesystem::remove_all(dir);
}

namespace {
/// Fails every rollout, with two small frames whose colour tells the seed.
class FramedFailures final : public Executor {
 public:
  [[nodiscard]] std::string name() const override { return "framed"; }

 protected:
  Result<Rollout> do_run(const Skill&, const Task&, Environment&, const ExecOptions& options) override {
    Rollout r;
    r.seed = options.seed;
    r.success = false;
    for (int k = 0; k < 2; ++k) {
      Frame f;
      f.width = 4;
      f.height = 3;
      f.step_index = k;
      f.rgb.assign(4 * 3 * 3, static_cast<std::uint8_t>((options.seed * 7 + static_cast<std::uint64_t>(k) * 50) % 251));
      r.frames.push_back(std::move(f));
    }
    return r;
  }
};

std::vector<std::vector<std::uint8_t>> evidence_pixels(const TrainingResult& r) {
  std::vector<std::vector<std::uint8_t>> out;
  for (const auto& x : r.records)
    for (const auto& f : x.evidence) out.push_back(f.rgb);
  return out;
}
}  // namespace

TEST_CASE("Trainer: a resumed run has the same evidence frames as an uninterrupted one", "[loop][trainer]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vireskill_evidence_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Diagnosis d;
  d.kind = DiagnosisKind::execution_failure;
  d.chunk_index = 0;
  d.evidence_frames = {0, 1};
  auto run = [&](const std::filesystem::path& journal, int stop_after, std::size_t budget) {
    RecordingPlanner planner;
    planner.script_plans({short_plan()}).script_replans({fixed_plan()});
    FramedFailures executor;
    RecordingReflector reflector;
    reflector.script({d});
    InMemorySkillStore store;
    LoopComponents parts{&planner, &executor, &store, fake_envs()};
    const Strategy vireskill{"vireskill", FailureResponse::reflect_and_replan, &reflector, {}, true};
    std::stop_source stop;
    int seen = 0;
    TrainerOptions o;
    o.journal = journal;
    o.evidence_bytes = budget;
    if (stop_after > 0) {
      o.control.stop = stop.get_token();
      o.on_iteration = [&](const IterationRecord&) {
        if (++seen == stop_after) stop.request_stop();
      };
    }
    auto r = Trainer(parts, vireskill, o).run(tasks(2));
    REQUIRE(r.ok());
    return std::move(*r);
  };
  const auto whole = run(dir / "whole.jsonl", 0, std::size_t{1} << 20);
  const auto expected = evidence_pixels(whole);
  REQUIRE(expected.size() >= 20);  // two frames for each diagnosed failure
  for (int cut : {1, 7, 13}) {
    const auto journal = dir / ("cut" + std::to_string(cut) + ".jsonl");
    CHECK_FALSE(run(journal, cut, std::size_t{1} << 20).complete);
    const auto resumed = run(journal, 0, std::size_t{1} << 20);
    INFO("stopped after " << cut);
    CHECK(resumed.complete);
    CHECK(evidence_pixels(resumed) == expected);
  }
  // A budget smaller than the frames' PNG bytes keeps the same frames either way: the first ones that fit.
  const auto small_whole = run(dir / "small_whole.jsonl", 0, 2000);
  CHECK(evidence_pixels(small_whole).size() < expected.size());
  CHECK_FALSE(evidence_pixels(small_whole).empty());
  CHECK_FALSE(run(dir / "small_cut.jsonl", 5, 2000).complete);
  CHECK(evidence_pixels(run(dir / "small_cut.jsonl", 0, 2000)) == evidence_pixels(small_whole));
  std::filesystem::remove_all(dir);
}

TEST_CASE("Evaluator: evaluating again counts no trial twice; a journal resumes it", "[loop][evaluator]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vireskill_eval_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Rig rig;
  REQUIRE(Trainer(rig.parts(), rig.vireskill()).run(tasks(2)).ok());
  auto outcome = [](const Skill& s, const Task&, std::uint64_t seed) { return s.plan.steps.size() == 3 && seed % 2; };

  RecordingExecutor first;
  first.set_outcome(outcome);
  EvaluatorOptions eo;
  eo.journal = dir / "eval.jsonl";
  auto a = Evaluator(LoopComponents{nullptr, &first, &rig.store, fake_envs()}, eo).run(tasks(2));
  REQUIRE(a.ok());
  const auto counters = *rig.store.history("task/0");
  CHECK(counters.front().trials == 5);

  // Again with the journal: nothing runs, the same scores come back.
  RecordingExecutor second;
  second.set_outcome(outcome);
  auto b = Evaluator(LoopComponents{nullptr, &second, &rig.store, fake_envs()}, eo).run(tasks(2));
  REQUIRE(b.ok());
  CHECK(second.calls().empty());
  REQUIRE(b->scores.size() == a->scores.size());
  for (std::size_t i = 0; i < a->scores.size(); ++i) {
    CHECK(b->scores[i].successes == a->scores[i].successes);
    CHECK(b->scores[i].reused == a->scores[i].reused);
    CHECK(b->scores[i].skill_hash == a->scores[i].skill_hash);
  }
  // Again without it: every trial reruns, and none is counted twice.
  RecordingExecutor third;
  third.set_outcome(outcome);
  auto c = Evaluator(LoopComponents{nullptr, &third, &rig.store, fake_envs()}, EvaluatorOptions{}).run(tasks(2));
  REQUIRE(c.ok());
  CHECK(third.calls().size() == 10);
  CHECK(*rig.store.history("task/0") == counters);
  CHECK(c->learning_curve() == a->learning_curve());

  // Another seed is another set of trials: those count.
  EvaluatorOptions other;
  other.seed = 99;
  CHECK(evaluation_rollouts(rig.store, other, outcome) == 10);
  CHECK(rig.store.history("task/0")->front().trials == 10);

  // A journal made with other settings is not taken.
  EvaluatorOptions three_trials = eo;
  three_trials.trials = 3;
  CHECK(evaluation_rollouts(rig.store, three_trials, outcome) == 6);
  std::filesystem::remove_all(dir);
}

TEST_CASE("RunDirectoryLock: one run per directory; released on destruction", "[loop][lock]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vireskill_lock_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  {
    auto first = RunDirectoryLock::acquire(dir, {.holder_description = "vireskill train (test)"});
    REQUIRE(first.ok());
    CHECK(std::filesystem::exists(first->lock_file()));
    auto second = RunDirectoryLock::acquire(dir);
    REQUIRE_FALSE(second.ok());
    CHECK(second.error().code == ErrorCode::busy);
    CHECK_THAT(second.error().message, Catch::Contains("pid " + std::to_string(::getpid())));
    CHECK_THAT(second.error().message, Catch::Contains("vireskill train (test)"));
    // Waiting ends when the caller stops waiting.
    RunDirectoryLockOptions wait;
    wait.wait = true;
    wait.control.deadline = Clock::now() + std::chrono::milliseconds(250);
    auto waited = RunDirectoryLock::acquire(dir, wait);
    REQUIRE_FALSE(waited.ok());
    CHECK(waited.error().code == ErrorCode::deadline_exceeded);
  }
  auto again = RunDirectoryLock::acquire(dir);
  CHECK(again.ok());
  std::filesystem::remove_all(dir);
}

TEST_CASE("Evaluator: VoxPoser writes a line's programs when a trial first reaches it", "[loop][evaluator]") {
  // A stored version whose second line never ran in training: no program for it.
  InMemorySkillStore store;
  Skill s;
  s.task_id = "task/0";
  s.task_description = "put block 0 on the plate";
  s.plan = fixed_plan();
  s.code[LmpKey{LmpKind::composer, "grasp the red block"}] = "# grasp\n";
  REQUIRE(store.put(s, 1).ok());
  RecordingPlanner planner;
  auto run = [&](bool generate) {
    RecordingExecutor exec;
    exec.set_outcome([](const Skill&, const Task&, std::uint64_t) { return true; });
    EvaluatorOptions o;
    o.snapshots = 2;
    o.trials = 3;
    o.generate_missing_code = generate;
    auto r = Evaluator(LoopComponents{&planner, &exec, &store, fake_envs()}, o).run(tasks(1));
    REQUIRE(r.ok());
    return std::make_pair(*r, exec.calls());
  };
  SECTION("replay only: the unreached line is a cache_miss in every trial") {
    auto [r, calls] = run(false);
    CHECK(r.find("task/0", 1)->successes == 0);
    CHECK(r.find("task/0", 1)->failure_kinds == std::vector<std::string>(3, "cache_miss"));
    CHECK(r.find("task/0", 1)->planner_calls == 0);
    CHECK(planner.count(What::generate_lmp) == 0);
  }
  SECTION("generate_missing_code: written once for the version, kept for its later trials, counted") {
    auto [r, calls] = run(true);
    const auto* s1 = r.find("task/0", 1);
    CHECK(s1->successes == 3);
    CHECK(s1->failure_kinds.empty());
    CHECK(s1->planner_calls == 2);  // "move to 5cm above the plate" and "open gripper", in trial 1 only
    CHECK(planner.count(What::generate_lmp) == 2);
    CHECK(r.find("task/0", 2)->reused);
    for (const auto& c : calls) CHECK(c.could_generate);
    // Nothing is stored: the version in memory is unchanged.
    CHECK((*store.get("task/0", 1))->code.size() == 1);
  }
  SECTION("refused without a planner") {
    EvaluatorOptions o;
    o.generate_missing_code = true;
    RecordingExecutor exec;
    CHECK(Evaluator(LoopComponents{nullptr, &exec, &store, fake_envs()}, o).run(tasks(1)).error().code ==
          ErrorCode::invalid_argument);
  }
}

#include "vireskill/loop/study.hpp"

TEST_CASE("study: the report names each planner and reflector once, with the strategies that use it", "[loop][study]") {
  const auto out = std::filesystem::temp_directory_path() / ("vsk_study_notes_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  StudyOptions o;
  o.strategies = {"vireskill", "voxposer", "reflexion", "retry"};
  o.out = out;
  o.rounds = 1;
  o.iterations = 1;
  o.trials = 1;
  o.evaluate = false;
  o.offline_reflector = "oracle";
  o.executor.api.table_height = 0.0;
  auto report = run_study(tasks(1), fake_envs(), o);
  std::filesystem::remove_all(out);
  INFO((report ? report->notes : report.error().describe()));
  REQUIRE(report);
  const std::string& n = report->notes;
  auto count = [&](const std::string& what) {
    int k = 0;
    for (auto at = n.find(what); at != std::string::npos; at = n.find(what, at + 1)) ++k;
    return k;
  };
  CHECK(count("Planner: OfflinePlanner") == 1);  // once for all four, not four times
  CHECK(n.find("every strategy") != std::string::npos);
  CHECK(count("Reflector: ") == 1);  // the reflecting strategies share the oracle; voxposer and retry have none
  CHECK(n.find("vireskill, reflexion.") != std::string::npos);
}
