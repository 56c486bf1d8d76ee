// Planner, Reflector and Executor conformance: the argument checks every
// implementation inherits and the stop contract, run over the recording
// spies (scripted and wrapping) and the real implementations (LlmPlanner,
// OfflinePlanner, VoxelExecutor, every reflector). The MuJoCo world's
// suites are in tests/sim/test_conformance.cpp.
#include <catch2/catch.hpp>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "unit/reflect/perception_scene.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::planning;
using namespace vireskill::testing;

namespace {
Task task() { return Task{"t", "put the red block on the plate", "test", "test", {}}; }

/// The three model-based reflectors over one model: video, last frame, scene summary.
std::vector<std::unique_ptr<Reflector>> model_reflectors(const std::shared_ptr<LanguageModel>& model) {
  std::vector<std::unique_ptr<Reflector>> out;
  auto video = reflect::VideoReflector::create(model, model);
  auto last_frame = reflect::LastFrameReflector::create(model);
  auto scene = reflect::SceneSummaryReflector::create(model);
  REQUIRE((video.ok() && last_frame.ok() && scene.ok()));
  out.push_back(std::move(*video));
  out.push_back(std::move(*last_frame));
  out.push_back(std::move(*scene));
  return out;
}
Plan plan() { return Plan{{{"grasp the red block"}, {"open gripper"}}}; }
}  // namespace

TEST_CASE("Planner conformance over RecordingPlanner (scripted and wrapping)", "[conformance][planner]") {
  RecordingPlanner scripted;
  scripted.script_plans({plan()});
  RecordingPlanner wrapping(&scripted);
  for (Planner* p : {static_cast<Planner*>(&scripted), static_cast<Planner*>(&wrapping)}) {
    auto r = p->plan(task(), {});
    REQUIRE(r.ok());
    CHECK(r->plan == plan());
    Task blank = task();
    blank.description.clear();
    CHECK(p->plan(blank, {}).error().code == ErrorCode::invalid_argument);
    CHECK(p->generate_lmp(LmpKind::affordance, "", {}).error().code == ErrorCode::invalid_argument);
    auto code = p->generate_lmp(LmpKind::affordance, "a point above the plate", {});
    REQUIRE(code.ok());
    CHECK_FALSE(code->code.empty());
    PlanContext cancelled;
    std::stop_source src;
    src.request_stop();
    cancelled.control.stop = src.get_token();
    CHECK(p->plan(task(), cancelled).error().code == ErrorCode::cancelled);
  }
  // The wrapping spy forwarded to the scripted one.
  CHECK(scripted.count(RecordingPlanner::Call::What::plan) == 2);
  CHECK(wrapping.count(RecordingPlanner::Call::What::plan) == 1);
  CHECK(wrapping.name() == "recording:recording");
}

TEST_CASE("Planner conformance over LlmPlanner (ScriptedModel)", "[conformance][planner]") {
  auto model = std::make_shared<ScriptedModel>();
  model->when([](const ChatRequest& r) { return r.phase == "plan"; },
              {"composer(\"grasp the red block\")\ncomposer(\"open gripper\")\n# done\n"});
  model->otherwise("affordance_map = get_empty_affordance_map()\nret_val = affordance_map\n");
  auto created = LlmPlanner::create(model);
  REQUIRE(created.ok());
  Planner& p = **created;
  auto r = p.plan(task(), {});
  REQUIRE(r.ok());
  CHECK(r->plan == plan());
  Task blank = task();
  blank.description.clear();
  CHECK(p.plan(blank, {}).error().code == ErrorCode::invalid_argument);
  CHECK(p.generate_lmp(LmpKind::affordance, "", {}).error().code == ErrorCode::invalid_argument);
  auto code = p.generate_lmp(LmpKind::affordance, "a point above the plate", {});
  REQUIRE(code.ok());
  CHECK_FALSE(code->code.empty());
  PlanContext cancelled;
  std::stop_source src;
  src.request_stop();
  cancelled.control.stop = src.get_token();
  CHECK(p.plan(task(), cancelled).error().code == ErrorCode::cancelled);
  CHECK(model->call_count() == 2);  // refused calls never reach the model
  CHECK_FALSE(p.prompt_version().empty());
}

TEST_CASE("Reflector conformance over RecordingReflector", "[conformance][reflector]") {
  RecordingReflector scripted;
  Diagnosis d{DiagnosisKind::logic_error, 1, 2, "the gripper never opened", {3}, std::nullopt};
  scripted.script({d});
  RecordingReflector wrapping(&scripted);
  Skill s;
  s.task_id = "t";
  s.plan = plan();
  for (Reflector* r : {static_cast<Reflector*>(&scripted), static_cast<Reflector*>(&wrapping)}) {
    Rollout good;
    good.success = true;
    CHECK(r->diagnose(task(), s, good).error().code == ErrorCode::invalid_argument);
    Rollout bad;
    auto got = r->diagnose(task(), s, bad);
    REQUIRE(got.ok());
    CHECK(got->diagnosis == d);
  }
  CHECK(scripted.calls().size() == 2);
}

TEST_CASE("Executor conformance over RecordingExecutor", "[conformance][executor]") {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  FakeEnvironment env(cfg);
  RecordingExecutor scripted;
  scripted.set_outcome([](const Skill&, const Task&, std::uint64_t seed) { return seed % 2 == 0; });
  RecordingExecutor wrapping(&scripted);
  Skill s;
  s.task_id = "t";
  s.plan = plan();
  for (const auto& step : s.plan.steps) s.code[{LmpKind::composer, step.instruction}] = "# cached";
  for (Executor* e : {static_cast<Executor*>(&scripted), static_cast<Executor*>(&wrapping)}) {
    Skill empty = s;
    empty.plan.steps.clear();
    CHECK(e->run(empty, task(), env, {}).error().code == ErrorCode::invalid_argument);
    ExecOptions even;
    even.seed = 4;
    auto r = e->run(s, task(), env, even);
    REQUIRE(r.ok());
    CHECK(r->success);
    CHECK(r->steps.size() == 2);
    CHECK(r->model_calls() == 0);
    ExecOptions odd;
    odd.seed = 5;
    CHECK_FALSE(e->run(s, task(), env, odd)->success);
  }
  CHECK(scripted.calls().size() == 4);
  CHECK(env.reset_count() == 4);
}

TEST_CASE("Executor and Reflector conformance over the real implementations", "[conformance][executor][reflector]") {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  FakeEnvironment env(cfg);
  auto made = lmp::VoxelExecutor::create();
  REQUIRE(made.ok());
  Executor& exec = **made;
  Skill empty;
  empty.task_id = "t";
  CHECK(exec.run(empty, task(), env, {}).error().code == ErrorCode::invalid_argument);
  Skill s;
  s.task_id = "t";
  s.plan = plan();
  ExecOptions cancelled;
  std::stop_source src;
  src.request_stop();
  cancelled.control.stop = src.get_token();
  CHECK(exec.run(s, task(), env, cancelled).error().code == ErrorCode::cancelled);
  // Replay of a skill without code: a failed rollout naming the miss, not an Error.
  auto r = exec.run(s, task(), env, {});
  REQUIRE(r.ok());
  CHECK_FALSE(r->success);
  REQUIRE(r->terminal_error());
  CHECK(r->terminal_error()->code == ErrorCode::cache_miss);

  // The offline reflectors: the oracle and every mode of the perception reflector.
  std::vector<std::unique_ptr<Reflector>> offline;
  auto oracle = reflect::StateReflector::create();
  REQUIRE(oracle.ok());
  offline.push_back(std::move(*oracle));
  for (auto mode : {reflect::PerceptionMode::hierarchical, reflect::PerceptionMode::step_summaries,
                    reflect::PerceptionMode::last_frame}) {
    reflect::PerceptionReflectorOptions o;
    o.mode = mode;
    auto p = reflect::PerceptionReflector::create(o);
    REQUIRE(p.ok());
    offline.push_back(std::move(*p));
  }
  for (auto& refl : offline) {
    INFO(refl->name());
    Rollout good;
    good.success = true;
    CHECK(refl->diagnose(task(), s, good).error().code == ErrorCode::invalid_argument);
    // An error-ended rollout is that error's diagnosis, whatever the reflector sees.
    auto d = refl->diagnose(task(), s, *r);
    REQUIRE(d.ok());
    CHECK(d->diagnosis.kind == DiagnosisKind::code_error);
    CHECK(d->diagnosis.error_code == ErrorCode::cache_miss);
  }
}

TEST_CASE("Reflector conformance over the model-based reflectors", "[conformance][reflector]") {
  auto model = std::make_shared<ScriptedModel>();  // no rules: any call would fail the diagnosis
  const auto reflectors = model_reflectors(model);
  Skill s;
  s.task_id = "t";
  s.plan = plan();
  Rollout good;
  good.success = true;
  Rollout miss;
  StepRecord rec;
  rec.step_index = 0;
  rec.error = make_error(ErrorCode::cache_miss, "no composer program");
  miss.steps.push_back(rec);
  std::vector<std::string> names;
  for (const auto& owned : reflectors) {
    Reflector* r = owned.get();
    CHECK(r->diagnose(task(), s, good).error().code == ErrorCode::invalid_argument);
    auto d = r->diagnose(task(), s, miss);
    REQUIRE(d.ok());
    CHECK(d->diagnosis.kind == DiagnosisKind::code_error);
    CHECK(d->diagnosis.error_code == ErrorCode::cache_miss);
    CHECK(d->usage.empty());
    names.push_back(r->name());
  }
  CHECK(model->call_count() == 0);
  CHECK(names == std::vector<std::string>{"video", "last_frame", "scene_summary"});
}

TEST_CASE("Planner conformance over OfflinePlanner", "[conformance][planner]") {
  auto created = OfflinePlanner::create();
  REQUIRE(created.ok());
  Planner& p = **created;
  PlanContext ctx;
  ctx.object_names = {"red block", "plate"};
  auto r = p.plan(task(), ctx);
  REQUIRE(r.ok());
  CHECK_FALSE(r->plan.steps.empty());
  CHECK(r->usage.empty());  // rules, no model
  Task blank = task();
  blank.description.clear();
  CHECK(p.plan(blank, ctx).error().code == ErrorCode::invalid_argument);
  CHECK(p.generate_lmp(LmpKind::affordance, "", {}).error().code == ErrorCode::invalid_argument);
  LmpContext lctx;
  lctx.object_names = ctx.object_names;
  auto code = p.generate_lmp(LmpKind::composer, r->plan.steps.front().instruction, lctx);
  REQUIRE(code.ok());
  CHECK_FALSE(code->code.empty());
  PlanContext cancelled = ctx;
  std::stop_source src;
  src.request_stop();
  cancelled.control.stop = src.get_token();
  CHECK(p.plan(task(), cancelled).error().code == ErrorCode::cancelled);
  Diagnosis d{DiagnosisKind::execution_failure, 0, 0, "the block slipped", {}, std::nullopt};
  CHECK(p.replan(task(), r->plan, d, cancelled).error().code == ErrorCode::cancelled);
  // Deterministic per seed (the loop's resume relies on it).
  ctx.seed = 5;
  auto a = p.plan(task(), ctx);
  auto b = p.plan(task(), ctx);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->plan == b->plan);
}

namespace {
/// A model whose every call waits for the caller's stop (up to 10 s, then
/// fails): a reflector that does not pass its control on never returns cancelled.
class WaitsForStop final : public LanguageModel {
 public:
  [[nodiscard]] std::string name() const override { return "waits-for-stop"; }
  std::atomic<int> calls{0};

 protected:
  Result<Completion> do_complete(const ChatRequest& r) override {
    ++calls;
    std::mutex m;
    std::condition_variable_any cv;
    std::unique_lock lock(m);
    if (cv.wait_for(lock, r.control.stop, std::chrono::seconds(10), [] { return false; }) || r.control.stop_requested())
      return make_error(ErrorCode::cancelled, "stopped by the caller");
    return make_error(ErrorCode::model_unavailable, "the caller's stop never reached the model call");
  }
};

Rollout silent_failure(const Plan& p) {
  // Every step ran and recorded frames; the task was not achieved: the
  // reflectors must ask their model.
  Rollout r;
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    StepRecord s;
    s.step_index = static_cast<int>(i);
    s.instruction = p.steps[i].instruction;
    s.frame_begin = static_cast<int>(r.frames.size());
    for (int k = 0; k < 2; ++k) {
      // RGB-D with instance masks: what every reflector may read.
      Frame f = reflect_test::render({{"red block", Aabb{{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, {220, 30, 30}}}, 80, 60,
                                     static_cast<int>(i));
      f.rgb[0] = static_cast<std::uint8_t>(40 * i + k);
      r.frames.push_back(f);
    }
    s.frame_end = static_cast<int>(r.frames.size());
    s.gripper_action = p.steps[i].instruction == "open gripper" ? GripperAction::open : GripperAction::none;
    SceneState state;
    state.objects.push_back({"red block", Pose{}, Aabb{{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}});
    s.end_state = state;
    r.steps.push_back(s);
  }
  return r;
}
}  // namespace

TEST_CASE("Reflector conformance: every model call honours the caller's stop", "[conformance][reflector][cancel]") {
  auto model = std::make_shared<WaitsForStop>();
  const auto reflectors = model_reflectors(model);
  Skill s;
  s.task_id = "t";
  s.plan = plan();
  const Rollout failed = silent_failure(s.plan);
  for (const auto& owned : reflectors) {
    Reflector* r = owned.get();
    INFO(r->name());
    const int before = model->calls;
    std::stop_source stop;
    CallControl control;
    control.stop = stop.get_token();
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      stop.request_stop();
    });
    auto d = r->diagnose(task(), s, failed, control);
    stopper.join();
    REQUIRE_FALSE(d.ok());
    CHECK(d.error().code == ErrorCode::cancelled);
    CHECK(model->calls == before + 1);  // the stop ended the diagnosis at its first call
    // A control stopped before the call never reaches the model.
    CHECK(r->diagnose(task(), s, failed, control).error().code == ErrorCode::cancelled);
    CHECK(model->calls == before + 1);
  }
}
