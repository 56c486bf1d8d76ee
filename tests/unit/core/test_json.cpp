#include <catch2/catch.hpp>

#include "vireskill/core/json.hpp"

using namespace vireskill;

namespace {
Skill sample_skill() {
  Skill s;
  s.task_id = "builtin/red_on_blue";
  s.task_description = "put the red block on the blue block";
  s.plan.steps = {{"grasp the red block"}, {"back to default pose"}, {"move to 5cm on top of the blue block"},
                  {"open gripper"}};
  s.code[{LmpKind::composer, "grasp the red block"}] = "movable = parse_query_obj('gripper')\n";
  s.code[{LmpKind::affordance, "a point at the center of the red block"}] = "ret_val = m\n";
  s.provenance = {"offline", "vireskill", "v1", 2, 7, 1234567890123ULL};
  return s;
}
}  // namespace

TEST_CASE("Skill JSON round-trips exactly", "[core][json]") {
  const Skill s = sample_skill();
  const std::string text = to_json(s);
  CHECK(text.find("\"schema\":\"vireskill.skill/1\"") != std::string::npos);
  auto back = skill_from_json(text);
  REQUIRE(back.ok());
  CHECK(*back == s);
  CHECK(back->content_hash() == s.content_hash());
}

TEST_CASE("Task, Plan and Diagnosis JSON round-trip", "[core][json]") {
  Task t{"id/1", "open the top drawer", "builtin", "goal", {{"seed_base", "100"}}};
  auto t2 = task_from_json(to_json(t));
  REQUIRE(t2.ok());
  CHECK(*t2 == t);

  Plan p{{{"grasp the cup"}, {"open gripper"}}};
  auto p2 = plan_from_json(to_json(p));
  REQUIRE(p2.ok());
  CHECK(*p2 == p);

  Diagnosis d{DiagnosisKind::code_error, 1, 3, "NameError: 'foo' is not defined", {4, 9}, ErrorCode::code_error,
              FailureCause::code};
  auto d2 = diagnosis_from_json(to_json(d));
  REQUIRE(d2.ok());
  CHECK(*d2 == d);
  CHECK(d2->cause == FailureCause::code);

  // Older documents have no cause: unknown. An unknown name is a parse_error naming the field.
  auto old = diagnosis_from_json(R"({"schema":"vireskill.diagnosis/1","kind":"logic_error"})");
  REQUIRE(old.ok());
  CHECK(old->cause == FailureCause::unknown);
  auto bad = diagnosis_from_json(R"({"schema":"vireskill.diagnosis/1","kind":"logic_error","cause":"gremlins"})");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().code == ErrorCode::parse_error);
  CHECK(bad.error().message.find("diagnosis.cause") != std::string::npos);
  for (auto c : {FailureCause::unknown, FailureCause::slipped, FailureCause::goal_unmet, FailureCause::code})
    CHECK(failure_cause_from_string(to_string(c)) == c);
}

TEST_CASE("Rollout JSON keeps everything but pixels", "[core][json]") {
  Rollout r;
  r.success = false;
  r.seed = 42;
  Waypoint w;
  w.pose.position = {0.1, -0.2, 0.3};
  w.pose.orientation = Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5);
  w.gripper = 0.0;
  w.speed_scale = 0.5;
  w.time_from_start = 1.25;
  r.trajectory.waypoints = {w};
  StepRecord s;
  s.step_index = 0;
  s.instruction = "grasp the cup";
  s.frame_begin = 0;
  s.frame_end = 2;
  s.gripper_action = GripperAction::close;
  s.error = Error{ErrorCode::no_path, "blocked by 'box'"};
  s.seconds = 0.5;
  r.steps = {s};
  r.frames.resize(2);
  r.frames[0].step_index = 0;
  r.frames[1].step_index = 0;
  r.errors = {*s.error};
  r.model_usage["plan"] = {2, 100, 50, 0.25};
  r.timings["execute"] = 1.5;
  r.generated_code[{LmpKind::composer, "grasp the cup"}] = "x = 1\n";

  auto back = rollout_from_json(to_json(r));
  REQUIRE(back.ok());
  CHECK(back->success == r.success);
  CHECK(back->seed == 42);
  REQUIRE(back->trajectory.size() == 1);
  CHECK(back->trajectory.waypoints[0].pose.position.isApprox(w.pose.position));
  CHECK(back->trajectory.waypoints[0].pose.orientation.coeffs().isApprox(w.pose.orientation.coeffs()));
  CHECK(back->trajectory.waypoints[0].speed_scale == 0.5);
  CHECK(back->steps == r.steps);
  CHECK(back->frames.empty());
  CHECK(back->errors == r.errors);
  CHECK(back->model_usage == r.model_usage);
  CHECK(back->timings == r.timings);
  CHECK(back->generated_code == r.generated_code);
  CHECK(back->model_calls() == 2);
}

TEST_CASE("Malformed JSON gives parse_error naming the field", "[core][json]") {
  auto garbage = skill_from_json("{not json");
  REQUIRE_FALSE(garbage.ok());
  CHECK(garbage.error().code == ErrorCode::parse_error);

  auto missing = skill_from_json(R"({"task_id": "t"})");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().code == ErrorCode::parse_error);
  CHECK(missing.error().message.find("skill.plan") != std::string::npos);

  auto wrong_type = skill_from_json(R"({"task_id": "t", "plan": ["a", 3]})");
  REQUIRE_FALSE(wrong_type.ok());
  CHECK(wrong_type.error().message.find("skill.plan[1]") != std::string::npos);

  auto bad_kind = skill_from_json(R"({"task_id": "t", "plan": ["a"], "code": [{"kind": "exec", "query": "q", "code": ""}]})");
  REQUIRE_FALSE(bad_kind.ok());
  CHECK(bad_kind.error().message.find("unknown LMP kind 'exec'") != std::string::npos);

  auto not_object = diagnosis_from_json("[1, 2]");
  REQUIRE_FALSE(not_object.ok());
  CHECK(not_object.error().code == ErrorCode::parse_error);

  auto bad_diag = diagnosis_from_json(R"({"kind": "oops"})");
  REQUIRE_FALSE(bad_diag.ok());
  CHECK(bad_diag.error().message.find("diagnosis.kind") != std::string::npos);

  auto neg_seed = rollout_from_json(R"({"success": true, "seed": -1})");
  REQUIRE_FALSE(neg_seed.ok());
  CHECK(neg_seed.error().code == ErrorCode::parse_error);
}

TEST_CASE("A newer schema version is refused, an older type name is rejected", "[core][json]") {
  auto newer = plan_from_json(R"({"schema": "vireskill.plan/99", "steps": []})");
  REQUIRE_FALSE(newer.ok());
  CHECK(newer.error().code == ErrorCode::version_mismatch);

  auto other_type = plan_from_json(R"({"schema": "vireskill.skill/1", "steps": []})");
  REQUIRE_FALSE(other_type.ok());
  CHECK(other_type.error().code == ErrorCode::parse_error);
}

TEST_CASE("Invalid UTF-8 in model output does not break serialisation", "[core][json]") {
  Skill s = sample_skill();
  s.code[{LmpKind::composer, "x"}] = std::string("bad \xff\xfe bytes");
  const std::string text = to_json(s);
  auto back = skill_from_json(text);
  REQUIRE(back.ok());
  CHECK(back->code.size() == s.code.size());
}

TEST_CASE("Step end states round-trip through rollout JSON", "[core][json]") {
  Rollout r;
  StepRecord s;
  SceneState st;
  st.objects.push_back({"cup", Pose{{0.1, 0.2, 0.3}, Eigen::Quaterniond(1, 0, 0, 0)}, Aabb{{0, 0, 0}, {1, 1, 1}}});
  st.contacts.emplace_back("cup", "table");
  st.held = "cup";
  st.joints["drawer"] = 0.12;
  st.predicates["On(cup, plate)"] = false;
  st.end_effector.gripper_opening = 0.25;
  st.end_effector.holding = "cup";
  s.end_state = st;
  r.steps.push_back(s);
  auto back = rollout_from_json(to_json(r));
  REQUIRE(back.ok());
  REQUIRE(back->steps.size() == 1);
  REQUIRE(back->steps[0].end_state);
  const auto& b = *back->steps[0].end_state;
  REQUIRE(b.objects.size() == 1);
  CHECK(b.objects[0].pose.position.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  CHECK(b.objects[0].aabb.max.isApprox(Eigen::Vector3d(1, 1, 1)));
  CHECK(b.contacts == st.contacts);
  CHECK(b.held == st.held);
  CHECK(b.joints == st.joints);
  CHECK(b.predicates == st.predicates);
  CHECK(b.end_effector.gripper_opening == 0.25);
  CHECK(b.end_effector.holding == st.end_effector.holding);
  auto bad = rollout_from_json(R"({"success": false, "steps": [{"step_index": 0, "end_state": {"contacts": [["a"]]}}]})");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("rollout.steps[0].end_state.contacts[0]") != std::string::npos);
}

TEST_CASE("Scene states: errors name the element, values are range-checked", "[core][json]") {
  const auto step = [](const std::string& end_state) {
    return rollout_from_json(R"({"success": false, "steps": [{"step_index": 0, "end_state": )" + end_state + "}]}");
  };
  // A quaternion element that is not a number is named by its index.
  auto q = step(R"({"objects": [{"name": "cup", "pose": {"position": [0, 0, 0], "orientation": [1, 0, "x", 0]},
                                 "aabb": {"min": [0, 0, 0], "max": [1, 1, 1]}}]})");
  REQUIRE_FALSE(q.ok());
  CHECK(q.error().message.find("objects[0].pose.orientation[2]") != std::string::npos);
  // The gripper opening is a fraction.
  auto g = step(R"({"end_effector": {"pose": {"position": [0, 0, 0], "orientation": [1, 0, 0, 0]}, "gripper_opening": 3}})");
  REQUIRE_FALSE(g.ok());
  CHECK(g.error().message.find("end_effector.gripper_opening") != std::string::npos);
  // A number or an array is not an (empty) state.
  auto n = step("5");
  REQUIRE_FALSE(n.ok());
  CHECK(n.error().code == ErrorCode::parse_error);
  CHECK(step("null").ok());  // null: no end state
}
