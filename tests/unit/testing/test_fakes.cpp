// Behaviour of the shipped fakes beyond the interface contracts.
#include <catch2/catch.hpp>

#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::testing;

namespace {
FakeSceneConfig blocks_scene() {
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.10, 0.10, 0.0}, {0.14, 0.14, 0.04}}, true},
                 {"blue block", {{-0.10, -0.10, 0.0}, {-0.06, -0.06, 0.04}}, true}};
  cfg.success = FakeEnvironment::on("red block", "blue block");
  cfg.predicates["on(red block, blue block)"] = cfg.success;
  return cfg;
}

Waypoint at(double x, double y, double z, double gripper) {
  Waypoint w;
  w.pose.position = {x, y, z};
  w.gripper = gripper;
  return w;
}

Trajectory pick_and_place_red_on_blue() {
  return Trajectory{{at(0.12, 0.12, 0.10, 1.0), at(0.12, 0.12, 0.02, 1.0), at(0.12, 0.12, 0.02, 0.0),
                     at(0.12, 0.12, 0.15, 0.0), at(-0.08, -0.08, 0.15, 0.0), at(-0.08, -0.08, 0.08, 1.0)}};
}
}  // namespace

TEST_CASE("FakeEnvironment: a pick and place succeeds and is visible in state", "[testing][fake_environment]") {
  FakeEnvironment env(blocks_scene());
  REQUIRE(env.reset({}, 1).ok());
  CHECK_FALSE(env.success());
  REQUIRE(env.follow(pick_and_place_red_on_blue(), 0).ok());
  CHECK(env.success());
  const Aabb* red = env.box("red block");
  REQUIRE(red);
  CHECK(red->min.z() == Approx(0.04));  // resting on the blue block's top
  auto s = env.state();
  REQUIRE(s);
  CHECK(s->predicates.at("on(red block, blue block)"));
  CHECK_FALSE(s->held);
  CHECK(env.frame_count() == 6);
}

TEST_CASE("FakeEnvironment: a slippery object is not carried", "[testing][fake_environment]") {
  FakeEnvironment env(blocks_scene());
  env.set_slippery({"red block"});
  REQUIRE(env.reset({}, 1).ok());
  REQUIRE(env.follow(pick_and_place_red_on_blue(), 0).ok());
  CHECK_FALSE(env.success());
  CHECK(env.box("red block")->min.z() == Approx(0.0));
}

TEST_CASE("FakeEnvironment: holding is reported and frames change", "[testing][fake_environment]") {
  FakeEnvironment env(blocks_scene());
  REQUIRE(env.reset({}, 1).ok());
  Trajectory grasp{{at(0.12, 0.12, 0.02, 1.0), at(0.12, 0.12, 0.02, 0.0), at(-0.3, -0.3, 0.3, 0.0)}};
  REQUIRE(env.follow(grasp, 2).ok());
  REQUIRE(env.end_effector().holding);
  CHECK(*env.end_effector().holding == "red block");
  CHECK(FakeEnvironment::held("red block")(env));
  const auto frames = env.frames();
  REQUIRE(frames.size() == 3);
  CHECK(frames.front().rgb != frames.back().rgb);
  // The held object is not part of the collision scene.
  CHECK(env.scene_points().size() == 27);
}

TEST_CASE("FakeEnvironment: jitter is deterministic per seed", "[testing][fake_environment]") {
  auto cfg = blocks_scene();
  cfg.position_jitter = 0.05;
  FakeEnvironment env(cfg);
  REQUIRE(env.reset({}, 3).ok());
  const Eigen::Vector3d a = env.box("red block")->center();
  REQUIRE(env.reset({}, 4).ok());
  const Eigen::Vector3d b = env.box("red block")->center();
  REQUIRE(env.reset({}, 3).ok());
  CHECK(env.box("red block")->center() == a);
  CHECK((a - b).norm() > 1e-6);
  CHECK(std::abs(a.x() - 0.12) <= 0.05);
}

TEST_CASE("ScriptedModel: rules in order, sequences, failures, records", "[testing][scripted_model]") {
  ScriptedModel m;
  m.when_contains("plan", std::vector<std::string>{"first", "second"})
      .fail_when([](const ChatRequest& r) { return r.phase == "broken"; }, Error{ErrorCode::rate_limited, "429"});
  ChatRequest r;
  r.messages = {{"user", "make a plan"}};
  r.phase = "plan";
  CHECK(m.complete(r)->text == "first");
  CHECK(m.complete(r)->text == "second");
  CHECK(m.complete(r)->text == "second");
  ChatRequest other;
  other.messages = {{"user", "something else"}};
  other.phase = "other";
  CHECK(m.complete(other).error().code == ErrorCode::bad_response);
  m.otherwise("fallback");
  CHECK(m.complete(other)->text == "fallback");
  other.phase = "broken";
  CHECK(m.complete(other).error().code == ErrorCode::rate_limited);
  CHECK(m.call_count() == 6);
  CHECK(m.call_count("plan") == 3);
  CHECK(m.requests()[0].messages[0].content == "make a plan");
  m.clear_requests();
  CHECK(m.call_count() == 0);
}

TEST_CASE("InMemorySkillStore counts stored versions", "[testing][skill_store]") {
  InMemorySkillStore store;
  Skill s;
  s.task_id = "t";
  s.plan.steps = {{"open gripper"}};
  REQUIRE(store.put(s, 1).ok());
  REQUIRE(store.put(s, 2).ok());
  CHECK(store.version_count() == 1);
  s.plan.steps.push_back({"back to default pose"});
  REQUIRE(store.put(s, 3).ok());
  CHECK(store.version_count() == 2);
}

TEST_CASE("RecordingExecutor: replay misses are cache_miss, generation is counted", "[testing][executor]") {
  FakeEnvironment env(blocks_scene());
  RecordingExecutor exec;
  exec.set_outcome([](const Skill&, const Task&, std::uint64_t) { return true; });
  Skill s;
  s.task_id = "t";
  s.plan.steps = {{"grasp the red block"}, {"open gripper"}};
  auto replay = exec.run(s, {}, env, {});
  REQUIRE(replay.ok());
  CHECK_FALSE(replay->success);
  REQUIRE(replay->terminal_error());
  CHECK(replay->terminal_error()->code == ErrorCode::cache_miss);

  RecordingPlanner gen;
  ExecOptions opts;
  opts.code_generator = &gen;
  auto first = exec.run(s, {}, env, opts);
  REQUIRE(first.ok());
  CHECK(first->success);
  CHECK(first->model_calls() == 2);
  CHECK(first->generated_code.size() == 2);
  CHECK(first->steps[1].gripper_action == GripperAction::open);
}
