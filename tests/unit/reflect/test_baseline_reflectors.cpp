// The baselines' reflectors: LastFrameReflector (Reflexion) and
// SceneSummaryReflector (REFLECT), over ScriptedModel and synthetic rollouts.
#include <catch2/catch.hpp>

#include <atomic>
#include <algorithm>
#include <thread>

#include "reflect_test_support.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

using namespace vireskill;
using namespace vireskill::reflect;
using namespace reflect_test;
using vireskill::testing::ScriptedModel;

namespace {

const std::vector<std::string> kPickPlace = {"grasp the red block", "move to 5cm on top of the plate", "open gripper",
                                             "back to default pose"};

std::string reflection_json(const std::string& text, const std::string& kind = "execution_failure", int step = 1,
                            const std::string& cause = "placed_off_target") {
  return R"({"reflection": ")" + text + R"(", "kind": ")" + kind + R"(", "failing_step": )" + std::to_string(step) +
         R"(, "cause": ")" + cause + R"("})";
}

}  // namespace

// ------------------------------------------------------------------ LastFrameReflector

TEST_CASE("LastFrameReflector: the failed plan and the last frame only", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->when(phase_is("reflect"), {reflection_json("The block landed beside the plate; aim 4 cm further in y.")});
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = rollout_of(skill.plan, {3, 3, 3, 3});
  auto r = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  REQUIRE(vlm->call_count() == 1);
  const auto req = vlm->requests().at(0);
  CHECK(frames_shown(req, rollout) == std::vector<int>{11});
  const std::string text = user_text(req);
  CHECK(has(text, "[1] move to 5cm on top of the plate"));
  CHECK(has(text, "put the blocks on the plate"));
  CHECK_FALSE(has(text, "earlier failed attempts"));
  REQUIRE(req.response_format);
  CHECK(has(req.response_format->schema_json, "reflection"));
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::execution_failure);
  CHECK(d.step_index == 1);
  CHECK(d.chunk_index == 0);
  CHECK(d.cause == FailureCause::placed_off_target);
  CHECK(d.explanation == "The block landed beside the plate; aim 4 cm further in y.");
  CHECK(d.evidence_frames == std::vector<int>{11});
  CHECK(r->usage.at("reflect").calls == 1);
  CHECK(refl.name() == "last_frame");
}

TEST_CASE("LastFrameReflector: a logic error with defaults for the optional fields", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->when(phase_is("reflect"), {R"({"reflection": "The plan never opens the gripper.", "kind": "logic_error"})"});
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  auto r = refl.diagnose(task_of(), skill, rollout_of(skill.plan, {1, 1, 1, 1}));
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::logic_error);
  CHECK(r->diagnosis.cause == FailureCause::goal_unmet);
  CHECK(r->diagnosis.step_index == -1);
  CHECK(r->diagnosis.chunk_index == -1);
}

TEST_CASE("LastFrameReflector: the reflection memory is per task and bounded at 3", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->when_contains("Task: put the blocks on the plate",
                     std::vector<std::string>{reflection_json("r1"), reflection_json("r2"), reflection_json("r3"),
                                              reflection_json("r4"), reflection_json("r5")});
  vlm->otherwise(reflection_json("other task"));
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1});
  Result<Reflection> last = make_error(ErrorCode::internal, "not run");
  for (int i = 0; i < 5; ++i) {
    last = refl.diagnose(task_of("t"), skill, rollout);
    REQUIRE(last.ok());
  }
  CHECK(refl.memory("t") == std::vector<std::string>{"r3", "r4", "r5"});
  // The fifth prompt saw the three remembered before it.
  const std::string fifth = user_text(vlm->requests().at(4));
  CHECK(has(fifth, "earlier failed attempts"));
  CHECK(has(fifth, "1. r2\n2. r3\n3. r4\n"));
  CHECK_FALSE(has(fifth, "r1"));
  // Its explanation is the memory as the next planner prompt should see it: r5, then r4, r3.
  CHECK(last->diagnosis.explanation == "r5");
  CHECK(last->diagnosis.earlier_reflections == std::vector<std::string>{"r4", "r3"});

  // Another task has its own memory.
  Task other{"u", "stack the cups", "test", "test", {}};
  auto o = refl.diagnose(other, skill, rollout);
  REQUIRE(o.ok());
  CHECK(o->diagnosis.explanation == "other task");
  CHECK_FALSE(has(user_text(vlm->requests().back()), "r5"));
  CHECK(refl.memory("u") == std::vector<std::string>{"other task"});
  refl.clear_memory();
  CHECK(refl.memory("t").empty());
}

TEST_CASE("LastFrameReflector: a memory of 1 keeps only the newest", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->when(phase_is("reflect"), {reflection_json("a"), reflection_json("b")});
  LastFrameReflectorOptions o;
  o.memory_size = 1;
  auto refl_made = LastFrameReflector::create(vlm, o);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = rollout_of(skill.plan, {1});
  REQUIRE(refl.diagnose(task_of(), skill, rollout).ok());
  auto second = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(second.ok());
  CHECK(second->diagnosis.explanation == "b");
  CHECK(refl.memory("t") == std::vector<std::string>{"b"});
}

TEST_CASE("LastFrameReflector: error-ended rollouts make no call and are remembered", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  Rollout rollout = rollout_of(skill.plan, {2, 2});
  rollout.steps[1].error = make_error(ErrorCode::code_error, "SyntaxError in line 3");
  auto r = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::code_error);
  CHECK(r->diagnosis.step_index == 1);
  CHECK(r->diagnosis.evidence_frames == std::vector<int>{2, 3});
  CHECK(vlm->call_count() == 0);
  CHECK(refl.memory("t") == std::vector<std::string>{r->diagnosis.explanation});
  CHECK(r->diagnosis.earlier_reflections.empty());
  auto again = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(again.ok());
  CHECK(again->diagnosis.earlier_reflections == std::vector<std::string>{r->diagnosis.explanation});
}

TEST_CASE("LastFrameReflector: bad answers are retried once, then bad_response", "[reflect][last_frame]") {
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1});
  SECTION("retry succeeds") {
    auto vlm = std::make_shared<ScriptedModel>();
    vlm->when(phase_is("reflect"), {R"({"reflection": "x", "kind": "bad_kind"})", reflection_json("fixed")});
    auto refl_made = LastFrameReflector::create(vlm);
    REQUIRE(refl_made.ok());
    auto& refl = **refl_made;
    auto r = refl.diagnose(task_of(), skill, rollout);
    REQUIRE(r.ok());
    CHECK(r->diagnosis.explanation == "fixed");
    CHECK(r->usage.at("reflect").calls == 2);
    CHECK(refl.memory("t") == std::vector<std::string>{"fixed"});
  }
  SECTION("twice bad") {
    auto vlm = std::make_shared<ScriptedModel>();
    vlm->when(phase_is("reflect"), {reflection_json("x", "execution_failure", 9)});  // step out of range
    auto refl_made = LastFrameReflector::create(vlm);
    REQUIRE(refl_made.ok());
    auto& refl = **refl_made;
    auto r = refl.diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(vlm->call_count() == 2);
    CHECK(refl.memory("t").empty());
  }
}

TEST_CASE("LastFrameReflector: without frames it reflects from the plan alone", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->when(phase_is("reflect"), {reflection_json("blind")});
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  Rollout rollout = rollout_of(skill.plan, {1, 1});
  rollout.frames.clear();
  auto r = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  CHECK(image_count(vlm->requests().at(0)) == 0);
  CHECK(has(user_text(vlm->requests().at(0)), "No camera frame was recorded"));
  CHECK(r->diagnosis.evidence_frames.empty());
  CHECK(LastFrameReflector::create(nullptr).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("LastFrameReflector: concurrent diagnoses keep every task's memory bounded", "[reflect][last_frame]") {
  auto vlm = std::make_shared<ScriptedModel>();
  vlm->otherwise(reflection_json("same"));
  auto refl_made = LastFrameReflector::create(vlm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = rollout_of(skill.plan, {1, 1});
  std::atomic<int> good{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 10; ++i)
        if (refl.diagnose(task_of("task" + std::to_string(t % 2)), skill, rollout).ok()) ++good;
    });
  for (auto& th : threads) th.join();
  CHECK(good == 40);
  CHECK(refl.memory("task0").size() == 3);
  CHECK(refl.memory("task1").size() == 3);
}

// ------------------------------------------------------------------ spatial relations

TEST_CASE("spatial_relations: on, in, next to and directions from boxes", "[reflect][scene_summary]") {
  SceneState st;
  st.objects = {box("plate", {0.0, 0.0, 0.0}, {0.2, 0.2, 0.01}),
                box("red block", {0.08, 0.08, 0.01}, {0.12, 0.12, 0.05}),      // on the plate
                box("basket", {0.5, 0.5, 0.0}, {0.7, 0.7, 0.12}),
                box("cup", {0.57, 0.57, 0.02}, {0.63, 0.63, 0.1}),            // in the basket
                box("blue block", {0.08, 0.2, 0.0}, {0.12, 0.24, 0.04}),       // beside the plate, on the right
                box("green block", {-0.2, 0.2, 0.0}, {-0.16, 0.24, 0.04})};    // behind the blue block
  const auto rel = spatial_relations(st);
  const std::vector<std::string> expected{
      "the red block is on the plate",
      "the plate is next to the blue block",
      "the plate is left of the blue block",
      "the red block is next to the blue block",
      "the red block is left of the blue block",
      "the cup is in the basket",
      "the blue block is in front of the green block",
  };
  // Each expected relation is present and nothing contradicts them.
  for (const auto& e : expected) CHECK(std::find(rel.begin(), rel.end(), e) != rel.end());
  CHECK(std::find(rel.begin(), rel.end(), "the plate is on the red block") == rel.end());
  CHECK(std::find(rel.begin(), rel.end(), "the basket is in the cup") == rel.end());
  CHECK(std::count_if(rel.begin(), rel.end(), [](const std::string& s) { return has(s, "the cup is"); }) == 1);
  // Far-apart pairs get no relation at all.
  CHECK(std::none_of(rel.begin(), rel.end(), [](const std::string& s) { return has(s, "basket") && has(s, "plate"); }));
}

TEST_CASE("spatial_relations: the relations flip with the geometry", "[reflect][scene_summary]") {
  SceneState st;
  st.objects = {box("a", {0.0, 0.0, 0.0}, {0.04, 0.04, 0.04}), box("b", {0.1, 0.0, 0.0}, {0.14, 0.04, 0.04})};
  CHECK(spatial_relations(st) == std::vector<std::string>{"the a is next to the b", "the a is behind the b"});
  st.objects[1] = box("b", {-0.1, 0.0, 0.0}, {-0.06, 0.04, 0.04});
  CHECK(spatial_relations(st) == std::vector<std::string>{"the a is next to the b", "the a is in front of the b"});
  st.objects[1] = box("b", {0.0, -0.25, 0.0}, {0.04, -0.21, 0.04});
  CHECK(spatial_relations(st) == std::vector<std::string>{"the a is right of the b"});
  st.objects[1] = box("b", {0.0, 0.0, 0.04}, {0.04, 0.04, 0.08});
  CHECK(spatial_relations(st) == std::vector<std::string>{"the b is on the a"});
}

TEST_CASE("describe_scene: objects, the held object, fixtures, relations, never predicates", "[reflect][scene_summary]") {
  SceneState st;
  st.objects = {box("red block", {0.1, 0.1, 0.0}, {0.14, 0.14, 0.04})};
  st.held = "red block";
  st.end_effector.pose.position = {0.12, 0.12, 0.03};
  st.end_effector.gripper_opening = 0.0;
  st.joints["drawer"] = 0.125;
  st.predicates["On(red block, plate)"] = false;
  const std::string text = describe_scene(st);
  CHECK(has(text, "red block (size 4.0 cm x 4.0 cm x 4.0 cm, centre (0.120, 0.120, 0.020) m)"));
  CHECK(has(text, "holding the red block"));
  CHECK(has(text, "opening 0.00"));
  CHECK(has(text, "drawer = 0.125"));
  CHECK(has(text, "Relations: none."));
  CHECK_FALSE(has(text, "On(red block, plate)"));
}

// ------------------------------------------------------------------ SceneSummaryReflector

namespace {

/// A failed pick-and-place: the block is carried (steps 0-1) and released
/// beside the plate (steps 2-3). Every frame is an RGB-D frame with instance
/// masks ray-cast from those boxes; the gripper reads its pose and opening.
/// With `lies`, the steps' privileged end_state says something else entirely.
Rollout with_states(const Skill& skill, bool lies = false) {
  Rollout r = rollout_of(skill.plan, {4, 4, 4, 4});
  const Aabb plate{{0.0, 0.0, 0.0}, {0.2, 0.2, 0.01}};
  auto block_at = [](double x, double y, double z) { return Aabb{{x, y, z}, {x + 0.04, y + 0.04, z + 0.04}}; };
  const std::vector<Aabb> blocks{block_at(0.08, 0.08, 0.1), block_at(0.05, 0.13, 0.2), block_at(0.2, 0.05, 0.0),
                                 block_at(0.2, 0.05, 0.0)};
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    auto& s = r.steps[i];
    for (int f = s.frame_begin; f < s.frame_end; ++f)
      r.frames[static_cast<std::size_t>(f)] =
          reflect_test::render({{"plate", plate, {230, 230, 230}}, {"red block", blocks[i], {220, 30, 30}}}, 160, 120, s.step_index);
    EndEffectorState ee;
    ee.pose.position = i < 2 ? blocks[i].center() : Eigen::Vector3d(0.0, 0.0, 0.35);
    ee.gripper_opening = i < 2 ? 0.4 : 1.0;
    s.end_effector = ee;
    SceneState st;
    st.objects = {box("plate", plate.min, plate.max), box("red block", blocks[i].min, blocks[i].max)};
    if (i < 2) st.held = "red block";
    st.predicates["On(red block, plate)"] = false;
    if (lies) {  // what a simulator could know and a camera could not
      st.objects = {box("plate", {0.5, 0.5, 0.3}, {0.6, 0.6, 0.31}), box("red block", {-0.4, -0.4, 0.5}, {-0.3, -0.3, 0.6}),
                    box("hidden gem", {0, 0, 0}, {0.01, 0.01, 0.01})};
      st.held = "hidden gem";
      st.joints["secret drawer"] = 0.42;
      st.end_effector.gripper_opening = 0.77;
    }
    s.end_state = st;
  }
  return r;
}

}  // namespace

TEST_CASE("SceneSummaryReflector: per-step scene summaries, the first failed subgoal", "[reflect][scene_summary]") {
  auto llm = std::make_shared<ScriptedModel>();
  llm->when(phase_is("reflect_steps"),
            {R"({"first_failed_step": 2, "explanation": "The block was released 10 cm beside the plate.", "cause": "placed_off_target"})"});
  auto refl_made = SceneSummaryReflector::create(llm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  CHECK(refl.name() == "scene_summary");
  const Skill skill = skill_of(kPickPlace);
  const Rollout rollout = with_states(skill);
  auto r = refl.diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  REQUIRE(llm->call_count() == 1);
  const auto req = llm->requests().at(0);
  const std::string text = user_text(req);
  CHECK(image_count(req) == 0);
  CHECK(has(text, "(as perceived by the camera)"));
  CHECK(has(text, "After [0] grasp the red block:\nObjects: plate"));
  CHECK(has(text, "holding the red block"));  // the heuristic from the gripper's opening and the boxes
  CHECK(has(text, "After [2] open gripper:"));
  CHECK(has(text, "holding nothing"));
  CHECK(has(text, "the plate is next to the red block; the plate is behind the red block"));
  CHECK_FALSE(has(text, "On(red block, plate)"));
  CHECK_FALSE(has(text, "Fixtures"));
  REQUIRE(req.response_format);
  CHECK(has(req.response_format->schema_json, "first_failed_step"));
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::execution_failure);
  CHECK(d.step_index == 2);
  CHECK(d.chunk_index == 0);
  CHECK(d.cause == FailureCause::placed_off_target);
  CHECK(d.explanation == "The block was released 10 cm beside the plate.");
  CHECK(d.evidence_frames == std::vector<int>{8, 9, 10, 11});
  CHECK(r->usage.at("reflect_steps").calls == 1);
  CHECK(r->usage.count("reflect_logic") == 0);
}

TEST_CASE("SceneSummaryReflector: every subgoal passed -> a plan-level explanation", "[reflect][scene_summary]") {
  auto llm = std::make_shared<ScriptedModel>();
  llm->when(phase_is("reflect_steps"), {R"({"first_failed_step": -1, "explanation": "each step did its part"})"})
      .when(phase_is("reflect_logic"), {R"({"explanation": "The plan places the block on the wrong object."})"});
  SceneSummaryReflectorOptions o;
  o.evidence_frames = 2;
  auto refl_made = SceneSummaryReflector::create(llm, o);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  auto r = refl.diagnose(task_of(), skill, with_states(skill));
  REQUIRE(r.ok());
  const auto logic = of_phase(*llm, "reflect_logic");
  REQUIRE(logic.size() == 1);
  CHECK(has(user_text(logic[0]), "each step did its part"));
  CHECK(has(user_text(logic[0]), "[3] back to default pose"));
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::logic_error);
  CHECK(d.cause == FailureCause::goal_unmet);
  CHECK(d.step_index == -1);
  CHECK(d.chunk_index == -1);
  CHECK(d.explanation == "The plan places the block on the wrong object.");
  CHECK(d.evidence_frames == std::vector<int>{12, 15});
  CHECK(r->usage.at("reflect_steps").calls == 1);
  CHECK(r->usage.at("reflect_logic").calls == 1);
}

TEST_CASE("SceneSummaryReflector: unexecuted steps and bad answers", "[reflect][scene_summary]") {
  const Skill skill = skill_of(kPickPlace);
  Rollout rollout = with_states(skill);
  rollout.steps.pop_back();  // the last step never ran
  SECTION("the prompt says so") {
    auto llm = std::make_shared<ScriptedModel>();
    llm->when(phase_is("reflect_steps"), {R"({"first_failed_step": 3, "explanation": "never ran"})"});
    auto r = (*SceneSummaryReflector::create(llm))->diagnose(task_of(), skill, rollout);
    REQUIRE(r.ok());
    CHECK(has(user_text(llm->requests().at(0)), "After [3] back to default pose:\n(this step was not executed)"));
    CHECK(r->diagnosis.step_index == 3);
    CHECK(r->diagnosis.chunk_index == 1);
    CHECK(r->diagnosis.evidence_frames.empty());
  }
  SECTION("a step out of range twice") {
    auto llm = std::make_shared<ScriptedModel>();
    llm->when(phase_is("reflect_steps"), {R"({"first_failed_step": 4, "explanation": "x"})"});
    auto r = (*SceneSummaryReflector::create(llm))->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(llm->call_count() == 2);
  }
  SECTION("not JSON, then good") {
    auto llm = std::make_shared<ScriptedModel>();
    llm->when(phase_is("reflect_steps"), {"step 2 failed", R"({"first_failed_step": 1, "explanation": "dropped"})"});
    auto r = (*SceneSummaryReflector::create(llm))->diagnose(task_of(), skill, rollout);
    REQUIRE(r.ok());
    CHECK(r->diagnosis.step_index == 1);
    CHECK(r->usage.at("reflect_steps").calls == 2);
  }
}

TEST_CASE("SceneSummaryReflector: error rollouts make no call; no state is unsupported", "[reflect][scene_summary]") {
  auto llm = std::make_shared<ScriptedModel>();
  auto refl_made = SceneSummaryReflector::create(llm);
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Skill skill = skill_of(kPickPlace);
  Rollout failed = with_states(skill);
  failed.steps[1].error = make_error(ErrorCode::cache_miss, "no composer program for 'move ...'");
  auto r = refl.diagnose(task_of(), skill, failed);
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::code_error);
  CHECK(r->diagnosis.error_code == ErrorCode::cache_miss);
  CHECK(r->diagnosis.evidence_frames == std::vector<int>{4, 5, 6, 7});
  Rollout blind = rollout_of(skill.plan, {1, 1, 1, 1});
  CHECK(refl.diagnose(task_of(), skill, blind).error().code == ErrorCode::unsupported);
  CHECK(llm->call_count() == 0);
  CHECK(SceneSummaryReflector::create(nullptr).error().code == ErrorCode::invalid_argument);
}

// ------------------------------------------------------------------ no privileged state in any prompt

TEST_CASE("No model prompt reads privileged state: lies in end_state change nothing", "[reflect][privileged]") {
  const Skill skill = skill_of(kPickPlace);
  auto prompts = [&](bool lies) {
    std::vector<std::string> out;
    auto llm = std::make_shared<ScriptedModel>();
    llm->when(phase_is("reflect_steps"), {R"({"first_failed_step": 2, "explanation": "beside the plate", "cause": "placed_off_target"})"})
        .when(phase_is("summarise"), {"Puts the red block on the plate."})
        .when(phase_is("reflect_video"), {R"({"first_failing_chunk": 0, "reason": "the block landed beside the plate"})"})
        .when(phase_is("reflect_chunk"), {R"({"explanation": "released beside it", "cause": "placed_off_target", "failing_step": 2})"})
        .when(phase_is("reflect"), {R"({"reflection": "it is beside the plate", "kind": "execution_failure"})"});
    const Rollout rollout = with_states(skill, lies);
    REQUIRE((*SceneSummaryReflector::create(llm))->diagnose(task_of(), skill, rollout).ok());
    auto video = VideoReflector::create(llm, llm);
    REQUIRE(video.ok());
    auto v = (*video)->diagnose(task_of(), skill, rollout);
    REQUIRE(v.ok());
    REQUIRE((*LastFrameReflector::create(llm))->diagnose(task_of(), skill, rollout).ok());
    for (const auto& r : llm->requests()) out.push_back(user_text(r));
    // The repair prompt's object properties come from the same perception.
    for (const auto& o : v->diagnosis.objects) {
      char b[160];
      std::snprintf(b, sizeof b, "%s %.4f %.4f %.4f", o.name.c_str(), o.box.center().x(), o.box.center().y(), o.box.center().z());
      out.emplace_back(b);
    }
    return out;
  };
  const auto honest = prompts(false);
  const auto lied = prompts(true);
  REQUIRE(honest.size() >= 5);
  CHECK(honest == lied);
  for (const auto& text : lied) {
    CHECK_FALSE(has(text, "hidden gem"));
    CHECK_FALSE(has(text, "secret drawer"));
    CHECK_FALSE(has(text, "0.77"));
  }
}
