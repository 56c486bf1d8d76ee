// What each strategy is given about a failure (loop/information_contract.hpp):
// the contract, the filter the Trainer applies, and — on one constructed
// two-object failure seen by each strategy's own offline reflector — that
// the repair inputs differ as the contract says and that the repairs differ.
#include <catch2/catch.hpp>

#include <set>

#include "unit/reflect/perception_scene.hpp"
#include "vireskill/loop/information_contract.hpp"
#include "vireskill/loop/report.hpp"
#include "vireskill/loop/strategy_stack.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::loop;
using reflect_test::LabelledBox;

namespace {

Diagnosis full_diagnosis() {
  Diagnosis d;
  d.kind = DiagnosisKind::logic_error;
  d.chunk_index = 1;
  d.step_index = 7;
  d.explanation = "the blue block is not on the plate";
  d.evidence_frames = {3, 4};
  d.error_code = ErrorCode::no_path;
  d.error_message = "no_path: the grasp point is inside the table";
  d.cause = FailureCause::grasp_missed;
  d.objects = {{"blue block", Aabb{{0, 0, 0}, {0.04, 0.04, 0.04}}}};
  d.expected = "the blue block between the fingers";
  d.observed = "the gripper is closed on nothing";
  d.measured = {{"grasp_height", 0.045}};
  d.earlier_reflections = {"an earlier reflection"};
  return d;
}

}  // namespace

TEST_CASE("information contract: each strategy's fields, and the filter honours them", "[loop][contract]") {
  const Diagnosis d = full_diagnosis();
  auto get = [](const char* name) {
    auto c = information_contract(name);
    REQUIRE(c.ok());
    return *c;
  };
  SECTION("voxposer is given nothing, retry only the error") {
    const Diagnosis v = filter_diagnosis(d, get("voxposer"));
    CHECK(v == Diagnosis{});
    CHECK(get("voxposer").sees == FailureView::nothing);
    const Diagnosis r = filter_diagnosis(d, get("retry"));
    CHECK(r.error_code == ErrorCode::no_path);
    CHECK(r.error_message == d.error_message);
    CHECK(r.step_index == -1);
    CHECK(r.cause == FailureCause::unknown);
    CHECK(r.explanation.empty());
    CHECK(get("retry").sees == FailureView::outcome);
  }
  SECTION("reflexion: its reflection, cause and memory; no step, no logic check, no grounding") {
    const Diagnosis r = filter_diagnosis(d, get("reflexion"));
    CHECK(get("reflexion").sees == FailureView::last_frame);
    CHECK(r.step_index == -1);
    CHECK(r.chunk_index == -1);
    CHECK(r.kind == DiagnosisKind::execution_failure);
    CHECK(r.cause == FailureCause::grasp_missed);
    CHECK(r.explanation == d.explanation);
    CHECK(r.earlier_reflections == d.earlier_reflections);
    CHECK(r.objects.empty());
    CHECK(r.measured.empty());
    CHECK(r.expected.empty());
  }
  SECTION("reflect: the first failed subgoal and its cause; no memory, no grounding") {
    const Diagnosis r = filter_diagnosis(d, get("reflect"));
    CHECK(get("reflect").sees == FailureView::step_summaries);
    CHECK(r.step_index == 7);
    CHECK(r.chunk_index == 1);
    CHECK(r.kind == DiagnosisKind::execution_failure);
    CHECK(r.cause == FailureCause::grasp_missed);
    CHECK(r.earlier_reflections.empty());
    CHECK(r.objects.empty());
    CHECK(r.measured.empty());
  }
  SECTION("vireskill and the ablation: everything but a memory") {
    for (const char* name : {"vireskill", "vireskill-no-transfer"}) {
      const Diagnosis r = filter_diagnosis(d, get(name));
      Diagnosis want = d;
      want.earlier_reflections.clear();
      CHECK(r == want);
      CHECK(get(name).sees == FailureView::video);
    }
  }
  SECTION("a code error stays a code error for anyone given the error text") {
    Diagnosis code = d;
    code.kind = DiagnosisKind::code_error;
    CHECK(filter_diagnosis(code, get("reflexion")).kind == DiagnosisKind::code_error);
    CHECK(filter_diagnosis(code, get("voxposer")).kind == DiagnosisKind::execution_failure);
  }
  SECTION("a host's strategy keeps everything; unknown names are refused") {
    CHECK(filter_diagnosis(d, InformationContract::everything()) == d);
    CHECK(information_contract("mine").error().code == ErrorCode::invalid_argument);
  }
}

TEST_CASE("Trainer: the repair receives the diagnosis through the strategy's contract", "[loop][contract]") {
  using namespace vireskill::testing;
  RecordingPlanner planner;
  planner.script_plans({Plan{{{"grasp the red block"}, {"open gripper"}}}})
      .script_replans({Plan{{{"grasp the red block"}, {"move to 5cm above the plate"}, {"open gripper"}}}});
  RecordingExecutor executor;
  executor.set_outcome([](const Skill&, const Task&, std::uint64_t) { return false; });
  RecordingReflector reflector;
  reflector.script({full_diagnosis()});
  InMemorySkillStore store;
  FakeSceneConfig scene;
  scene.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  LoopComponents parts{&planner, &executor, &store, [scene]() -> Result<std::unique_ptr<Environment>> {
                         return std::make_unique<FakeEnvironment>(scene);
                       }};
  Strategy s{"reflexion", FailureResponse::reflect_and_replan, &reflector, {}, true};
  s.contract = *information_contract("reflexion");
  TrainerOptions o;
  o.rounds = 1;
  o.iterations_per_round = 2;
  auto r = Trainer(parts, s, o).run({Task{"t", "put the red block on the plate", "test", "g", {}}});
  REQUIRE(r.ok());
  const auto calls = planner.calls();
  const auto replan = std::find_if(calls.begin(), calls.end(),
                                   [](const auto& c) { return c.what == RecordingPlanner::Call::What::replan; });
  REQUIRE(replan != calls.end());
  REQUIRE(replan->diagnosis);
  CHECK(*replan->diagnosis == filter_diagnosis(full_diagnosis(), s.contract));
  CHECK(replan->diagnosis->step_index == -1);
  CHECK(replan->diagnosis->objects.empty());
  // The record shows what the column knew, not more.
  REQUIRE(r->records.front().diagnosis);
  CHECK(*r->records.front().diagnosis == *replan->diagnosis);
}

// ---------------------------------------------------------------- one failure, six columns

namespace {

using reflect_test::box_at;
const Eigen::Vector3d kBlock{0.04, 0.04, 0.04};
const Eigen::Vector3d kRedStart{0.1, -0.2, 0.02}, kBlueStart{-0.05, -0.08, 0.02};
const Eigen::Vector3d kPlateAt{0.0, 0.12, 0.0075};

std::vector<LabelledBox> scene(const Eigen::Vector3d& red, const Eigen::Vector3d& blue) {
  return {{"table", box_at({0, 0, -0.025}, {1.2, 1.2, 0.05}), {120, 100, 80}, false},
          {"plate", box_at(kPlateAt, {0.2, 0.2, 0.015}), {230, 230, 230}},
          {"red block", box_at(red, kBlock), {220, 30, 30}},
          {"blue block", box_at(blue, kBlock), {30, 30, 220}}};
}

EndEffectorState gripper(const Eigen::Vector3d& tcp, double opening) { return reflect_test::gripper_at(tcp, opening); }

const Task kTask{"two", "put both the red block and the blue block on the plate", "test", "long", {}};
const std::vector<std::string> kObjects{"red block", "blue block", "plate"};

/// The plan the offline planner writes for kTask (two chunks of six lines).
Plan first_plan(planning::OfflinePlanner& planner) {
  PlanContext ctx;
  ctx.object_names = kObjects;
  ctx.seed = 11;
  auto p = planner.plan(kTask, ctx);
  REQUIRE(p.ok());
  REQUIRE(p->plan.steps.size() == 12);
  return p->plan;
}

/// The first chunk puts the red block on the plate; in the second the
/// gripper closes on nothing 2.5 cm above the blue block's top, and nothing
/// after it moves the blue block. No step ends on an error.
Rollout failed_rollout(const Plan& plan) {
  const Eigen::Vector3d red_on_plate{0.0, 0.08, 0.015 + 0.02};
  const double above_top = kBlueStart.z() + 0.02 + 0.025;
  struct Beat {
    Eigen::Vector3d red, blue;
    EndEffectorState g;
  };
  const std::vector<Beat> story{
      {kRedStart, kBlueStart, gripper(kRedStart + Eigen::Vector3d(0, 0, 0.12), 1.0)},
      {kRedStart, kBlueStart, gripper(kRedStart, 0.4)},
      {kRedStart + Eigen::Vector3d(0, 0, 0.15), kBlueStart, gripper(kRedStart + Eigen::Vector3d(0, 0, 0.15), 0.4)},
      {red_on_plate + Eigen::Vector3d(0, 0, 0.03), kBlueStart, gripper(red_on_plate + Eigen::Vector3d(0, 0, 0.03), 0.4)},
      {red_on_plate, kBlueStart, gripper(red_on_plate + Eigen::Vector3d(0, 0, 0.03), 1.0)},
      {red_on_plate, kBlueStart, gripper({0.0, 0.0, 0.3}, 1.0)},
      {red_on_plate, kBlueStart, gripper(kBlueStart + Eigen::Vector3d(0, 0, 0.12), 1.0)},
      {red_on_plate, kBlueStart, gripper({kBlueStart.x(), kBlueStart.y(), above_top}, 0.0)},
      {red_on_plate, kBlueStart, gripper(kBlueStart + Eigen::Vector3d(0, 0, 0.2), 0.0)},
      {red_on_plate, kBlueStart, gripper({0.0, 0.12, 0.1}, 0.0)},
      {red_on_plate, kBlueStart, gripper({0.0, 0.12, 0.1}, 1.0)},
      {red_on_plate, kBlueStart, gripper({0.0, 0.0, 0.3}, 1.0)},
  };
  Rollout r;
  r.seed = 5;
  for (int i = 0; i < 3; ++i) r.frames.push_back(reflect_test::render(scene(kRedStart, kBlueStart), 320, 240, -1));
  for (std::size_t s = 0; s < story.size(); ++s) {
    StepRecord rec;
    rec.step_index = static_cast<int>(s);
    rec.instruction = plan.steps[s].instruction;
    rec.frame_begin = static_cast<int>(r.frames.size());
    for (int i = 0; i < 3; ++i) r.frames.push_back(reflect_test::render(scene(story[s].red, story[s].blue), 320, 240, rec.step_index));
    rec.frame_end = static_cast<int>(r.frames.size());
    rec.end_effector = story[s].g;
    r.steps.push_back(rec);
  }
  return r;
}

/// Each column's offline stack, as make_strategy_stack builds it: the
/// reflector's mode and the contract.
struct Column {
  std::string name;
  std::optional<reflect::PerceptionMode> mode;  ///< none: the strategy does not reflect
};

}  // namespace

TEST_CASE("one constructed failure, six columns: repair inputs differ as the contract says, and the repairs differ",
          "[loop][contract]") {
  auto planner_made = planning::OfflinePlanner::create();
  REQUIRE(planner_made.ok());
  auto& planner = **planner_made;
  const Plan plan = first_plan(planner);
  Skill skill;
  skill.task_id = kTask.id;
  skill.task_description = kTask.description;
  skill.plan = plan;
  const Rollout rollout = failed_rollout(plan);

  // A successful skill of another task with another grasp of a block: what
  // skill transfer (vireskill) can use and the ablation cannot.
  Skill other;
  other.task_id = "other";
  other.task_description = "put the green block on the tray";
  other.plan = Plan{{{"move to 9cm on top of the green block"},
                     {"grasp the green block at 62% of its height"},
                     {"move up by 14cm"},
                     {"move the green block onto the tray, 2cm above its top"},
                     {"open gripper"},
                     {"back to default pose"}}};

  const std::vector<Column> columns{{"voxposer", std::nullopt},
                                    {"retry", std::nullopt},
                                    {"reflexion", reflect::PerceptionMode::last_frame},
                                    {"reflect", reflect::PerceptionMode::step_summaries},
                                    {"vireskill", reflect::PerceptionMode::hierarchical},
                                    {"vireskill-no-transfer", reflect::PerceptionMode::hierarchical}};
  std::map<std::string, Diagnosis> given;
  std::map<std::string, Plan> repaired;
  for (const auto& col : columns) {
    const InformationContract contract = *information_contract(col.name);
    PlanContext ctx;
    ctx.object_names = kObjects;
    ctx.seed = 11;
    ctx.attempt = 1;
    if (!col.mode) {
      // voxposer keeps its plan; retry plans afresh from the description.
      given[col.name] = filter_diagnosis(Diagnosis{}, contract);
      if (col.name == "voxposer") {
        repaired[col.name] = plan;
      } else {
        ctx.seed = 12;
        auto p = planner.plan(kTask, ctx);
        REQUIRE(p.ok());
        repaired[col.name] = p->plan;
      }
      continue;
    }
    reflect::PerceptionReflectorOptions o;
    o.mode = *col.mode;
    auto reflector = reflect::PerceptionReflector::create(o);
    REQUIRE(reflector.ok());
    if (col.name == "reflexion") {  // an earlier failed attempt with the same last frame: it is in the memory
      REQUIRE((*reflector)->diagnose(kTask, skill, rollout).ok());
    }
    auto d = (*reflector)->diagnose(kTask, skill, rollout);
    REQUIRE(d.ok());
    given[col.name] = filter_diagnosis(d->diagnosis, contract);
    if (col.name == "vireskill") ctx.examples = {RetrievedExample{other, 0.7, RetrievalRule::task_similarity}};
    auto p = planner.replan(kTask, plan, given[col.name], ctx);
    REQUIRE(p.ok());
    repaired[col.name] = p->plan;
  }

  // The inputs, as the contract says.
  CHECK(given["voxposer"] == Diagnosis{});
  CHECK(given["retry"] == Diagnosis{});  // no error ended this rollout: only that it failed
  const Diagnosis& rx = given["reflexion"];
  CHECK(rx.step_index == -1);
  CHECK(rx.chunk_index == -1);
  CHECK(rx.objects.empty());
  CHECK(rx.measured.empty());
  CHECK(rx.earlier_reflections.size() == 1);
  CHECK(rx.explanation.find("blue block") != std::string::npos);
  const Diagnosis& rf = given["reflect"];
  CHECK(rf.step_index == 7);  // the grasp of the blue block
  CHECK(rf.cause == FailureCause::grasp_missed);
  CHECK(rf.measured.empty());
  CHECK(rf.objects.empty());
  CHECK(rf.earlier_reflections.empty());
  const Diagnosis& vs = given["vireskill"];
  CHECK(vs.step_index == 7);
  CHECK(vs.cause == FailureCause::grasp_missed);
  CHECK(vs.measured.count("grasp_height") == 1);
  CHECK(vs.measured.count("object_height") == 1);
  CHECK(vs.measured.at("grasp_height") > vs.measured.at("object_height"));  // it closed above the top
  CHECK_FALSE(vs.objects.empty());
  CHECK_FALSE(vs.expected.empty());
  CHECK_FALSE(vs.observed.empty());
  CHECK(given["vireskill-no-transfer"] == vs);

  // The repairs: every pair of columns ends with a different plan.
  for (std::size_t i = 0; i < columns.size(); ++i)
    for (std::size_t j = i + 1; j < columns.size(); ++j) {
      INFO(columns[i].name << " vs " << columns[j].name);
      CHECK(repaired[columns[i].name] != repaired[columns[j].name]);
    }
  // Only the blue block's chunk changes for the columns that localise the failure.
  for (const char* name : {"reflect", "vireskill", "vireskill-no-transfer"})
    for (std::size_t s = 0; s < 6; ++s) CHECK(repaired[name].steps[s] == plan.steps[s]);
  // The measured repair aims lower than the rule's guess: the fingers closed above the top.
  auto grasp_percent = [](const Plan& p) {
    const std::string& l = p.steps[7].instruction;
    const auto at = l.find(" at ");
    return std::stoi(l.substr(at + 4));
  };
  CHECK(grasp_percent(repaired["vireskill-no-transfer"]) < grasp_percent(repaired["reflect"]));
  CHECK(grasp_percent(repaired["vireskill"]) == 62);  // the transferred grasp
}

TEST_CASE("run_errors: what went wrong other than the task, counted from the records", "[loop][report]") {
  ReportInput in;
  StrategyRun a;
  IterationRecord ok_rec, failed, error, undiagnosed;
  failed.action = IterationAction::replanned;  // a failed rollout, repaired: a result, not an error
  error.action = IterationAction::error;
  undiagnosed.action = IterationAction::kept;
  undiagnosed.response_error = make_error(ErrorCode::unsupported, "no frames");
  ok_rec.action = IterationAction::stored;
  a.training.records = {ok_rec, failed, error, undiagnosed};
  SnapshotScore s;
  s.trials = 5;
  s.errors = 2;
  a.evaluation.scores = {s, SnapshotScore{}};
  in.runs = {a, StrategyRun{}};
  const RunErrors e = run_errors(in);
  CHECK(e.iterations == 1);
  CHECK(e.not_diagnosed == 1);
  CHECK(e.evaluation_trials == 2);
  CHECK(e.total() == 4);
  CHECK(run_errors(ReportInput{}).total() == 0);
}
