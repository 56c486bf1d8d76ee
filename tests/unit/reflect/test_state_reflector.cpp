// StateReflector on hand-made failing rollouts.
#include <catch2/catch.hpp>

#include "vireskill/reflect/state_reflector.hpp"

using namespace vireskill;
using namespace vireskill::reflect;

namespace {
SceneState::Object box(const std::string& name, Eigen::Vector3d min, Eigen::Vector3d max) {
  return {name, Pose{0.5 * (min + max), Eigen::Quaterniond::Identity()}, Aabb{min, max}};
}
// red block 4 cm cube, blue block 4 cm cube, plate 15 x 15 x 1 cm.
SceneState scene(std::optional<std::string> held, Eigen::Vector3d red_min, bool goal = false) {
  SceneState s;
  s.objects = {box("red block", red_min, red_min + Eigen::Vector3d(0.04, 0.04, 0.04)),
               box("blue block", {-0.2, 0.2, 0.0}, {-0.16, 0.24, 0.04}),
               box("plate", {0.1, -0.3, 0.0}, {0.25, -0.15, 0.01})};
  s.held = held;
  s.end_effector.holding = held;
  s.end_effector.pose.position = red_min + Eigen::Vector3d(0.02, 0.02, 0.03);
  s.predicates["On(red block, plate)"] = goal;
  return s;
}
const Eigen::Vector3d kStart(0.0, 0.0, 0.0);
const Eigen::Vector3d kOnPlate(0.155, -0.245, 0.01);
const Eigen::Vector3d kInAir(0.1, -0.2, 0.2);

Skill pick_place() {
  Skill s;
  s.task_id = "t";
  s.plan.steps = {{"grasp the red block"}, {"back to default pose"}, {"move to 5cm on top of the plate"}, {"open gripper"},
                  {"back to default pose"}};
  return s;
}
Rollout rollout_of(const std::vector<SceneState>& states) {
  Rollout r;
  int f = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    StepRecord s;
    s.step_index = static_cast<int>(i);
    s.frame_begin = f;
    f += 3;
    s.frame_end = f;
    s.end_state = states[i];
    r.steps.push_back(s);
  }
  return r;
}
Task task() { return Task{"t", "put the red block on the plate", "test", "test", {}}; }
}  // namespace

TEST_CASE("StateReflector: a missed grasp names the object and its size", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  auto r = refl.diagnose(task(), pick_place(), rollout_of({scene(std::nullopt, kStart)}));
  REQUIRE(r.ok());
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::execution_failure);
  CHECK(d.chunk_index == 0);
  CHECK(d.step_index == 0);
  CHECK(d.explanation.find("grasp of the red block failed") != std::string::npos);
  CHECK(d.cause == FailureCause::grasp_missed);
  CHECK(d.explanation.find("4.0 cm x 4.0 cm x 4.0 cm") != std::string::npos);
  CHECK(d.evidence_frames == std::vector<int>{0, 1, 2});
}

TEST_CASE("StateReflector: an object dropped in transit", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  auto r = refl.diagnose(task(), pick_place(),
                         rollout_of({scene("red block", kStart), scene("red block", kInAir), scene(std::nullopt, kStart)}));
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::execution_failure);
  CHECK(r->diagnosis.cause == FailureCause::slipped);
  CHECK(r->diagnosis.step_index == 2);
  CHECK(r->diagnosis.explanation.find("slipped out of the gripper") != std::string::npos);
}

TEST_CASE("StateReflector: placed off target gives the offsets", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  const Eigen::Vector3d off(0.3, -0.245, 0.0);  // beside the plate, on the table
  auto r = refl.diagnose(task(), pick_place(),
                         rollout_of({scene("red block", kStart), scene("red block", kInAir), scene("red block", kInAir),
                                     scene(std::nullopt, off), scene(std::nullopt, off)}));
  REQUIRE(r.ok());
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::execution_failure);
  CHECK(d.step_index == 3);
  CHECK(d.chunk_index == 0);
  CHECK(d.explanation.find("is not on the plate") != std::string::npos);
  CHECK(d.cause == FailureCause::placed_off_target);
  CHECK(d.explanation.find("14.5 cm (x)") != std::string::npos);
}

TEST_CASE("StateReflector: grasping a second object without opening is a logic error", "[reflect][state]") {
  Skill s;
  s.task_id = "t";
  s.plan.steps = {{"grasp the red block"}, {"move to 5cm on top of the plate"}, {"grasp the blue block"}};
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  auto r = refl.diagnose(task(), s,
                         rollout_of({scene("red block", kStart), scene("red block", kInAir), scene("red block", kInAir)}));
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::logic_error);
  CHECK(r->diagnosis.cause == FailureCause::not_released);
  CHECK(r->diagnosis.step_index == 2);
  CHECK(r->diagnosis.explanation.find("gripper must be opened first") != std::string::npos);
}

TEST_CASE("StateReflector: every chunk fine but the goal unmet is a logic error", "[reflect][state]") {
  // The plan puts the red block on the blue block, but the task wants it on the plate.
  Skill s;
  s.task_id = "t";
  s.plan.steps = {{"grasp the red block"}, {"move to 5cm on top of the blue block"}, {"open gripper"}};
  const Eigen::Vector3d on_blue(-0.2, 0.2, 0.04);
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  auto r = refl.diagnose(task(), s,
                         rollout_of({scene("red block", kStart), scene("red block", kInAir), scene(std::nullopt, on_blue)}));
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::logic_error);
  CHECK(r->diagnosis.chunk_index == -1);
  CHECK(r->diagnosis.explanation.find("On(red block, plate)") != std::string::npos);
  // A correct placement passes every chunk check: only the goal check can fail.
  auto placed = refl.diagnose(task(), pick_place(),
                              rollout_of({scene("red block", kStart), scene("red block", kInAir),
                                          scene("red block", kInAir), scene(std::nullopt, kOnPlate),
                                          scene(std::nullopt, kOnPlate)}));
  REQUIRE(placed.ok());
  CHECK(placed->diagnosis.kind == DiagnosisKind::logic_error);
  CHECK(placed->diagnosis.chunk_index == -1);
}

TEST_CASE("StateReflector: errors become diagnoses of their kind", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  Rollout r = rollout_of({scene("red block", kStart), scene("red block", kInAir)});
  r.steps[1].error = Error{ErrorCode::code_error, "line 3: name 'foo' is not defined"};
  auto d = refl.diagnose(task(), pick_place(), r);
  REQUIRE(d.ok());
  CHECK(d->diagnosis.kind == DiagnosisKind::code_error);
  CHECK(d->diagnosis.step_index == 1);
  CHECK(d->diagnosis.error_code == ErrorCode::code_error);
  CHECK(d->diagnosis.cause == FailureCause::code);
  CHECK(d->diagnosis.explanation.find("name 'foo' is not defined") != std::string::npos);

  r.steps[1].error = Error{ErrorCode::no_path, "blocked by 'blue block'"};
  d = refl.diagnose(task(), pick_place(), r);
  REQUIRE(d.ok());
  CHECK(d->diagnosis.kind == DiagnosisKind::execution_failure);
  CHECK(d->diagnosis.error_code == ErrorCode::no_path);
  CHECK(d->diagnosis.cause == FailureCause::unreachable);
}

TEST_CASE("StateReflector: a failure before the step that errored is the diagnosis", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  // The block slipped during step 1 (back to default pose); the carry of step 2 was then refused.
  Rollout r = rollout_of({scene("red block", kStart), scene(std::nullopt, kStart), scene(std::nullopt, kStart)});
  r.steps[2].error = Error{ErrorCode::no_path, "waypoint 5 collides with 'plate'"};
  auto d = refl.diagnose(task(), pick_place(), r);
  REQUIRE(d.ok());
  CHECK(d->diagnosis.cause == FailureCause::slipped);
  CHECK(d->diagnosis.step_index == 1);
  CHECK(d->diagnosis.explanation.find("slipped out of the gripper") != std::string::npos);
  // Held all the way: the refused carry itself is the diagnosis.
  r.steps[1].end_state = scene("red block", kInAir);
  d = refl.diagnose(task(), pick_place(), r);
  REQUIRE(d.ok());
  CHECK(d->diagnosis.cause == FailureCause::unreachable);
  CHECK(d->diagnosis.step_index == 2);
  CHECK(d->diagnosis.error_code == ErrorCode::no_path);
  // Without states the error is still diagnosed (nothing to check earlier steps with).
  for (auto& step : r.steps) step.end_state.reset();
  d = refl.diagnose(task(), pick_place(), r);
  REQUIRE(d.ok());
  CHECK(d->diagnosis.step_index == 2);
}

TEST_CASE("StateReflector: without privileged state it says so", "[reflect][state]") {
  auto refl_made = StateReflector::create();
  REQUIRE(refl_made.ok());
  auto& refl = **refl_made;
  Rollout r = rollout_of({scene("red block", kStart)});
  r.steps[0].end_state.reset();
  auto d = refl.diagnose(task(), pick_place(), r);
  REQUIRE_FALSE(d.ok());
  CHECK(d.error().code == ErrorCode::unsupported);
}
