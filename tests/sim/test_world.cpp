// Task format, reset determinism, follow(), predicates and grasp physics.
#include <cstring>
#include <thread>

#include <mujoco/mujoco.h>

#include "sim/mujoco_errors.hpp"
#include "sim_fixtures.hpp"
#include "solutions.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

// A small scene used to check predicates on hand-placed states.
const char* kBlocksTask = R"({
  "id": "test/blocks", "group": "test", "language": "stack the blocks",
  "regions": {
    "a_region": {"ranges": [[0.0, -0.2, 0.0, -0.2]]},
    "b_region": {"ranges": [[0.0, 0.0, 0.0, 0.0]]},
    "c_region": {"ranges": [[0.0, 0.2, 0.0, 0.2]]},
    "front_zone": {"ranges": [[0.2, -0.3, 0.4, 0.3]]}
  },
  "fixtures": [{"name": "cabinet", "kind": "cabinet"}],
  "objects": [
    {"name": "red block", "kind": "block", "colour": "red"},
    {"name": "blue block", "kind": "block", "colour": "blue"},
    {"name": "basket", "kind": "basket", "colour": "brown"}
  ],
  "$comment": "a comment is allowed in every object",
  "init": [["On", "red block", "a_region"], ["On", "blue block", "b_region"], ["On", "basket", "c_region"],
           ["On", "cabinet", "cab_region"]],
  "goal": ["And", ["On", "red block", "blue block"], ["Not", ["Open", "top drawer"]]]
})";

std::string blocks_task() {
  std::string t = kBlocksTask;
  // The cabinet stands at the back.
  const std::string key = "\"front_zone\"";
  t.insert(t.find(key), "\"cab_region\": {\"ranges\": [[-0.3, 0.0, -0.3, 0.0]]},\n    ");
  return t;
}

Pose at(double x, double y, double z) {
  Pose p;
  p.position = {x, y, z};
  return p;
}

Trajectory one(const Eigen::Vector3d& p, double gripper = 1.0) {
  Trajectory t;
  t.waypoints.push_back(scripted::wp(p, gripper));
  return t;
}

}  // namespace

TEST_CASE("task format: every malformed document is a parse_error naming the problem", "[sim][format]") {
  const std::string good = blocks_task();
  REQUIRE(parse_task(good).ok());
  auto expect_error = [](const std::string& text, const char* needle) {
    auto r = parse_task(text);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::parse_error);
    INFO(r.error().message);
    CHECK(r.error().message.find(needle) != std::string::npos);
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto pos = t.find(from);
    REQUIRE(pos != std::string::npos);
    return t.replace(pos, from.size(), to);
  };
  // The task with one more top-level member (before its "$comment").
  auto with_member = [&](const std::string& member) { return replaced("\"$comment\"", member + ",\n  \"$comment\""); };
  expect_error("{not json", "malformed JSON");
  expect_error("[1, 2]", "$: expected an object");
  expect_error(replaced("\"kind\": \"block\", \"colour\": \"red\"", "\"kind\": \"spaceship\""), "unknown kind");
  expect_error(replaced("\"colour\": \"red\"", "\"colour\": \"mauve\""), "unknown colour");
  expect_error(replaced("[\"On\", \"red block\", \"blue block\"]", "[\"Atop\", \"red block\", \"blue block\"]"),
               "unknown predicate");
  expect_error(replaced("[\"On\", \"red block\", \"blue block\"]", "[\"On\", \"red block\"]"), "argument");
  expect_error(replaced("[\"On\", \"red block\", \"blue block\"]", "[\"On\", \"red block\", \"green block\"]"),
               "unknown 'green block'");
  expect_error(replaced("\"name\": \"blue block\"", "\"name\": \"red block\""), "duplicate name");
  expect_error(replaced("[\"On\", \"blue block\", \"b_region\"], ", ""), "no init placement");
  expect_error(replaced("\"id\": \"test/blocks\", ", ""), "$.id: missing");
  expect_error(replaced("[[0.0, 0.0, 0.0, 0.0]]", "[[0.1, 0.0, 0.0, 0.0]]"), "min > max");
  expect_error(replaced("{\"name\": \"cabinet\", \"kind\": \"cabinet\"}", "{\"name\": \"cabinet\", \"kind\": \"block\"}"),
               "belongs in 'objects'");
  expect_error(replaced("\"kind\": \"block\", \"colour\": \"red\"", "\"kind\": \"block\", \"colour\": \"red\", \"size\": [0, 1, 1]"),
               "size");
  // Numbers within stated ranges, checked when the file is read (not when training first uses it).
  expect_error(replaced("[[0.0, 0.0, 0.0, 0.0]]", "[[-1e308, 0.0, 1e308, 0.0]]"),
               "$.regions.b_region.ranges[0][0]: must lie in [-2, 2] metres, got -1e+308");
  expect_error(replaced("[[0.2, -0.3, 0.4, 0.3]]", "[[0.2, -0.3, 2.5, 0.3]]"), "[-2, 2] metres");
  expect_error(with_member("\"init_joints\": {\"top drawer\": 5.0}"),
               "init_joints: 'top drawer' must lie in [0, ");
  expect_error(with_member("\"init_joints\": {\"red block\": 0.0}"),
               "'red block' is not a drawer, button or lamp switch");
  expect_error(with_member("\"init_joints\": {\"top drawer\": -0.01}"),
               "must lie in");
  CHECK(parse_task(with_member("\"init_joints\": {\"top drawer\": 0.1}")).ok());
  // Unknown keys (a misspelling would otherwise pass silently) and keys given twice, by path.
  expect_error(replaced("\"kind\": \"block\", \"colour\": \"red\"", "\"kind\": \"block\", \"colour\": \"red\", \"weight\": 0.1"),
               "$.objects[0].weight: unknown key (known here: name, kind, colour, size, mass, friction)");
  expect_error(with_member("\"langauge\": \"stack\""), "$.langauge: unknown key");
  expect_error(replaced("{\"ranges\": [[0.0, 0.0, 0.0, 0.0]]}", "{\"ranges\": [[0.0, 0.0, 0.0, 0.0]], \"yaww\": [0, 1]}"),
               "$.regions.b_region.yaww: unknown key");
  expect_error(replaced("\"colour\": \"blue\"", "\"colour\": \"blue\", \"colour\": \"red\""),
               "task: $.objects[1].colour: duplicate key");
  expect_error(with_member("\"id\": \"test/again\""), "task: $.id: duplicate key");
  expect_error(replaced("\"language\": \"stack the blocks\"", "\"language\": \" \""), "$.language: must not be empty");
}

TEST_CASE("MuJoCo errors: a host's own handler survives; ours are typed values", "[sim][errors]") {
  static std::vector<std::string> host_errors;
  host_errors.clear();
  auto* before = mju_user_error;
  mju_user_error = [](const char* msg) { host_errors.emplace_back(msg); };  // returns: fine for a direct mju_error test
  {
    auto env = testing::make_env(false);
    Task by_id;
    by_id.id = "rlbench/push_button";
    REQUIRE(env->reset(by_id, 0).ok());  // our calls ran (and chained the hook)
    // The host's MuJoCo error outside our calls reaches the host's handler.
    mju_error("the host's own error");
    REQUIRE(host_errors.size() == 1);
    CHECK(host_errors[0] == "the host's own error");
    // An error inside our call is a value, not a jump into the host's handler or an exception.
    auto e = sim::detail::mujoco_call([] { mju_error("raised inside vireskill"); });
    REQUIRE(e.has_value());
    CHECK(*e == "raised inside vireskill");
    CHECK(host_errors.size() == 1);
    // A host that installs its handler after us is chained again at our next call.
    mju_user_error = [](const char* msg) { host_errors.emplace_back(std::string("second: ") + msg); };
    REQUIRE(env->reset(by_id, 1).ok());
    mju_error("again");
    REQUIRE(host_errors.size() == 2);
    CHECK(host_errors[1] == "second: again");
    auto nested = sim::detail::mujoco_call([] {
      auto inner = sim::detail::mujoco_call([] { mju_error("inner"); });
      if (!inner || *inner != "inner") mju_error("the inner trap missed");
    });
    CHECK_FALSE(nested.has_value());
  }
  mju_user_error = before;
}

TEST_CASE("task loading: files - directories and unknown ids give typed errors", "[sim][format]") {
  CHECK(load_task_file("/nonexistent/task.json").error().code == ErrorCode::io_error);
  CHECK(load_task_directory("/nonexistent/dir").error().code == ErrorCode::io_error);
  auto dir = builtin_tasks_directory();
  REQUIRE(dir.ok());
  auto one_file = load_task_file(*dir + "/object/red_block_in_basket.json");
  REQUIRE(one_file.ok());
  CHECK(one_file->task.id == "object/red_block_in_basket");
  CHECK(one_file->task.group == "object");

  auto env = testing::make_env(false);
  Task unknown;
  unknown.id = "object/no_such_task";
  CHECK(env->reset(unknown, 0).error().code == ErrorCode::not_found);
  Task inline_json;
  inline_json.metadata["task_json"] = blocks_task();
  auto info = env->reset(inline_json, 0);
  REQUIRE(info.ok());
  CHECK(info->object_names.size() == 6);  // cabinet, top drawer, bottom drawer, two blocks, basket
  Task by_id;
  by_id.id = "rlbench/push_button";
  REQUIRE(env->reset(by_id, 0).ok());
  CHECK(env->object_names() == std::vector<std::string>{"red button", "green block"});
}

TEST_CASE("calls before reset and bad follow() input are typed errors", "[sim][follow]") {
  auto env = testing::make_env(false);
  CHECK(env->follow(one({0, 0, 0.2}), 0).error().code == ErrorCode::invalid_argument);
  CHECK(env->detect("red block").error().code == ErrorCode::invalid_argument);
  CHECK_FALSE(env->success());
  CHECK_FALSE(env->state().has_value());
  REQUIRE(env->reset(testing::from_json(blocks_task()), 1).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(env->follow(one({nan, 0, 0.2}), 0).error().code == ErrorCode::invalid_argument);
  auto bad_gripper = one({0, 0, 0.2});
  bad_gripper.waypoints[0].gripper = 2.0;
  CHECK(env->follow(bad_gripper, 0).error().code == ErrorCode::invalid_argument);
  auto bad_speed = one({0, 0, 0.2});
  bad_speed.waypoints[0].speed_scale = 0.0;
  CHECK(env->follow(bad_speed, 0).error().code == ErrorCode::invalid_argument);
  CHECK(env->follow(one({0, 0, 5.0}), 0).error().code == ErrorCode::out_of_workspace);
  CHECK(env->detect("purple elephant").error().code == ErrorCode::not_found);
  CHECK(env->set_object_pose("cabinet", at(0, 0, 0)).error().code == ErrorCode::unsupported);
  CHECK(env->set_joint("top drawer", 5.0).error().code == ErrorCode::out_of_range);
  CHECK(env->set_joint("red block", 0.0).error().code == ErrorCode::unsupported);
  CHECK(MujocoEnvironment::create([] { MujocoEnvironmentOptions o; o.image_width = 3; return o; }()).error().code ==
        ErrorCode::invalid_argument);
  // An empty trajectory is a no-op that completes.
  auto empty = env->follow(Trajectory{}, 0);
  REQUIRE(empty.ok());
  CHECK(empty->completed);
  CHECK(empty->outcomes.empty());
}

TEST_CASE("follow: reached - collided with the table - and the report per waypoint", "[sim][follow]") {
  auto env = testing::make_env(false);
  REQUIRE(env->reset(testing::from_json(blocks_task()), 0).ok());
  Trajectory t;
  t.waypoints = {scripted::wp({0.1, -0.1, 0.25}, 1), scripted::wp({0.15, -0.1, 0.2}, 0)};
  auto r = env->follow(t, 3);
  REQUIRE(r.ok());
  REQUIRE(r->outcomes.size() == 2);
  CHECK(r->outcomes[0] == WaypointOutcome::reached);
  CHECK(r->outcomes[1] == WaypointOutcome::reached);
  CHECK(r->completed);
  const auto ee = env->end_effector();
  CHECK((ee.pose.position - Eigen::Vector3d(0.15, -0.1, 0.2)).norm() < 0.015);
  CHECK(ee.gripper_opening < 0.05);
  // Driving the fingertips into the table is a collision and stops following
  // (where the arm reaches: the Panda's base stands 61 cm behind the middle).
  Trajectory down;
  down.waypoints = {scripted::wp({0.05, -0.2, 0.0}, 0), scripted::wp({0.05, -0.2, 0.2}, 0)};
  auto crash = env->follow(down, 4);
  REQUIRE(crash.ok());
  CHECK_FALSE(crash->completed);
  REQUIRE(crash->outcomes.size() == 1);
  CHECK(crash->outcomes[0] == WaypointOutcome::collided);
}

TEST_CASE("reset is deterministic per seed and varies across seeds", "[sim][determinism]") {
  auto env = testing::make_env(false);
  const auto def = testing::builtin("object/red_block_in_basket");
  auto rollout = [&](std::uint64_t seed) {
    REQUIRE(env->reset(def, seed).ok());
    const auto initial = *env->state();
    scripted::Script s(*env);
    scripted::solutions().at(def.task.id)(s);
    std::vector<double> out;
    for (const auto* st : {&initial}) {
      for (const auto& o : st->objects) {
        for (int k = 0; k < 3; ++k) out.push_back(o.pose.position[k]);
      }
    }
    const auto final_state = *env->state();
    for (const auto& o : final_state.objects) {
      for (int k = 0; k < 3; ++k) out.push_back(o.pose.position[k]);
      out.push_back(o.pose.orientation.w());
    }
    out.push_back(env->sim_time());
    return out;
  };
  const auto a = rollout(7);
  const auto b = rollout(7);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);  // bit-identical
  const auto c = rollout(8);
  CHECK(a != c);
  // The scene itself (sizes, frictions, masses) differs across seeds too.
  REQUIRE(env->reset(def, 1).ok());
  const std::string xml1 = env->scene_xml();
  REQUIRE(env->reset(def, 2).ok());
  CHECK(xml1 != env->scene_xml());
  REQUIRE(env->reset(def, 1).ok());
  CHECK(xml1 == env->scene_xml());
}

TEST_CASE("predicates on hand-placed states", "[sim][predicates]") {
  auto env = testing::make_env(false);
  REQUIRE(env->reset(testing::from_json(blocks_task()), 0).ok());
  auto holds = [&](const std::string& predicate) {
    const auto st = *env->state();
    auto it = st.predicates.find(predicate);
    REQUIRE(it != st.predicates.end());
    return it->second;
  };
  CHECK_FALSE(env->success());
  CHECK_FALSE(holds("On(red block, blue block)"));
  CHECK(holds("Not(Open(top drawer))"));
  CHECK(env->goal_predicates() == std::vector<std::string>{"On(red block, blue block)", "Open(top drawer)"});

  const auto initial = *env->state();
  const auto blue = initial.find("blue block")->aabb;
  REQUIRE(env->set_object_pose("red block", at(blue.center().x(), blue.center().y(), blue.max.z() + 0.001)).ok());
  REQUIRE(env->idle(0.4).ok());
  CHECK(holds("On(red block, blue block)"));
  CHECK(env->success());
  REQUIRE(env->set_joint("top drawer", 0.12).ok());
  CHECK_FALSE(env->success());  // the drawer is now open
  REQUIRE(env->set_joint("top drawer", 0.0).ok());
  CHECK(env->success());
  // Off to the side: no longer On.
  REQUIRE(env->set_object_pose("red block", at(blue.center().x(), blue.center().y() - 0.15, 0.0005)).ok());
  REQUIRE(env->idle(0.3).ok());
  CHECK_FALSE(env->success());

  // The other predicates, through a goal written for them.
  std::string t = blocks_task();
  t.replace(t.find("\"goal\""), std::string::npos,
            R"("goal": ["And", ["LeftOf", "red block", "blue block"], ["NextTo", "red block", "blue block"],
                     ["In", "red block", "basket"], ["RightOf", "basket", "blue block"], ["InFrontOf", "red block", "blue block"],
                     ["InRegion", "red block", "front_zone"], ["On", "red block", "table"], ["Open", "top drawer"],
                     ["Close", "top drawer"], ["Grasped", "red block"], ["Lifted", "red block"]]})");
  REQUIRE(env->reset(testing::from_json(t), 0).ok());
  CHECK(holds("LeftOf(red block, blue block)"));
  CHECK_FALSE(holds("NextTo(red block, blue block)"));  // 20 cm apart
  CHECK(holds("RightOf(basket, blue block)"));
  CHECK(holds("On(red block, table)"));
  CHECK(holds("Close(top drawer)"));
  CHECK_FALSE(holds("Open(top drawer)"));
  CHECK_FALSE(holds("In(red block, basket)"));
  CHECK_FALSE(holds("InRegion(red block, front_zone)"));
  REQUIRE(env->set_object_pose("red block", at(0.0, -0.06, 0.0005)).ok());
  REQUIRE(env->idle(0.2).ok());
  CHECK(holds("NextTo(red block, blue block)"));
  REQUIRE(env->set_object_pose("red block", at(0.3, 0.0, 0.0005)).ok());
  REQUIRE(env->idle(0.2).ok());
  CHECK(holds("InFrontOf(red block, blue block)"));
  CHECK(holds("InRegion(red block, front_zone)"));
  const auto placed = *env->state();
  const auto basket = placed.find("basket")->aabb;
  REQUIRE(env->set_object_pose("red block", at(basket.center().x(), basket.center().y(), basket.min.z() + 0.012)).ok());
  REQUIRE(env->idle(0.3).ok());
  CHECK(holds("In(red block, basket)"));
  CHECK_FALSE(holds("On(red block, table)"));
  REQUIRE(env->set_joint("top drawer", 0.12).ok());
  CHECK(holds("Open(top drawer)"));
  // Grasp and lift it: Grasped and Lifted, no longer In.
  scripted::Script s(*env);
  REQUIRE(s.pick("red block", 0.25));
  CHECK(holds("Grasped(red block)"));
  CHECK(holds("Lifted(red block)"));
  CHECK_FALSE(holds("In(red block, basket)"));
  const auto st = *env->state();
  REQUIRE(st.held.has_value());
  CHECK(*st.held == "red block");
  CHECK(st.end_effector.holding == std::optional<std::string>("red block"));
}

TEST_CASE("grasps hold light objects and a heavy slippery one slips", "[sim][physics]") {
  auto env = testing::make_env(false);
  auto pick_lifts = [&](const std::string& extra) {
    std::string t = blocks_task();
    const std::string key = "\"colour\": \"red\"";
    t.insert(t.find(key) + key.size(), extra);
    REQUIRE(env->reset(testing::from_json(t), 0).ok());
    scripted::Script s(*env);
    s.pick("red block", 0.25);
    REQUIRE(env->idle(0.5).ok());
    const auto st = *env->state();
    return st.find("red block")->aabb.min.z() > 0.1 && st.held == std::optional<std::string>("red block");
  };
  CHECK(pick_lifts(""));
  CHECK_FALSE(pick_lifts(R"(, "mass": 6.0, "friction": 0.2)"));
}

TEST_CASE("a world made on one thread renders on others, one after another", "[sim][render][threads]") {
  // A GL context can be current on one thread only: the world makes its
  // context current for each use, so hosts may hand it between threads (a
  // Python host runs long calls on a worker thread; the loop's workers).
  auto env = sim::testing::make_env(true, 0.0, 64);
  REQUIRE(env->reset(sim::testing::builtin("object/red_block_in_basket"), 1).ok());
  auto here = env->render("front", false);
  REQUIRE(here.ok());
  for (int round = 0; round < 2; ++round) {
    Result<RenderedView> there = make_error(ErrorCode::internal, "not run");
    std::thread worker([&] { there = env->render("front", false); });
    worker.join();
    REQUIRE(there.ok());
    CHECK(there->color.rgb == here->color.rgb);
  }
  CHECK(env->detect("red block").ok());  // and back on the first thread
}

TEST_CASE("the Panda: starts at LIBERO's home pose, picks and lifts, is seen, refuses what it cannot reach",
          "[sim][arm]") {
  MujocoEnvironmentOptions o;
  o.robot = "panda";
  o.frame_rate_hz = 0.0;
  o.image_width = o.image_height = 96;
  auto made = MujocoEnvironment::create(o);
  REQUIRE(made.ok());
  auto& env = **made;
  // (The blocks task's cabinet stands at the back, where the arm's base is: a
  // pick-and-place task with its objects in front.)
  REQUIRE(env.reset(testing::builtin("object/red_block_in_basket"), 1).ok());
  // Home: the hand points down 25 cm above the table, in front of the base.
  const auto start = env.end_effector();
  CHECK(start.pose.position.z() > 0.2);
  CHECK(start.pose.position.z() < 0.3);
  CHECK((start.pose.orientation * Eigen::Vector3d::UnitZ()).z() > 0.95);  // the palm's +z: up the hand
  CHECK(start.gripper_opening > 0.95);
  // A pick on the arm: the servos track the IK of each waypoint.
  scripted::Script s(env);
  s.pick("red block", 0.2);
  REQUIRE(env.idle(0.5).ok());
  const auto st = *env.state();
  CHECK(st.held == std::optional<std::string>("red block"));
  CHECK(st.find("red block")->aabb.min.z() > 0.1);
  // The arm is in the scene the camera renders.
  auto view = env.render("front", true);
  REQUIRE(view.ok());
  // Far beyond the arm's reach (but inside the workspace box): the waypoint ends stalled, nothing breaks.
  const Aabb ws = env.workspace();
  Trajectory far;
  far.waypoints = {scripted::wp({ws.max.x() - 0.01, ws.max.y() - 0.01, ws.max.z() - 0.01}, 0)};
  const Eigen::Vector3d before_far = env.end_effector().pose.position;
  auto r = env.follow(far, 1);
  REQUIRE(r.ok());
  CHECK(r->outcomes.front() == WaypointOutcome::stalled);
  // A goal out of reach is not moved towards (the arm does not flail).
  CHECK((env.end_effector().pose.position - before_far).norm() < 0.02);
  // A turn the straight line through IK cannot take (fingers down to fingers
  // forward, the jaws horizontal): a joint-space move gets there.
  Trajectory turn;
  Waypoint forward;
  forward.pose.position = Eigen::Vector3d(-0.15, 0.0, 0.25);
  Eigen::Matrix3d r_forward;
  r_forward.col(2) = -Eigen::Vector3d::UnitX();  // the hand's +z back towards the wrist
  r_forward.col(1) = Eigen::Vector3d::UnitY();
  r_forward.col(0) = r_forward.col(1).cross(r_forward.col(2));
  forward.pose.orientation = Eigen::Quaterniond(r_forward);
  forward.gripper = 0;
  turn.waypoints = {forward};
  auto turned = env.follow(turn, 2);
  REQUIRE(turned.ok());
  CHECK(turned->outcomes.front() == WaypointOutcome::reached);
  const auto ee = env.end_effector();
  CHECK((ee.pose.position - forward.pose.position).norm() < 0.02);
  CHECK(ee.pose.orientation.angularDistance(forward.pose.orientation) < 0.1);

  // The robot is seen: its pixels are labelled "robot" in the recorded masks.
  MujocoEnvironmentOptions seen_o = o;
  seen_o.frame_rate_hz = 2.0;
  auto seen = MujocoEnvironment::create(seen_o);
  REQUIRE(seen.ok());
  REQUIRE((*seen)->reset(testing::builtin("object/red_block_in_basket"), 1).ok());
  Trajectory lift;
  lift.waypoints = {scripted::wp({-0.1, 0.0, 0.3}, 1)};
  REQUIRE((*seen)->follow(lift, 0).ok());
  const auto frames = (*seen)->frames();
  REQUIRE_FALSE(frames.empty());
  const auto& labels = frames.back().segment_labels;
  const auto robot = std::find(labels.begin(), labels.end(), Frame::kRobotSegmentLabel);
  REQUIRE(robot != labels.end());
  const auto id = static_cast<std::uint8_t>(robot - labels.begin() + 1);
  CHECK(std::count(frames.back().segments.begin(), frames.back().segments.end(), id) > 50);

  o.robot = "ufo";
  auto bad = MujocoEnvironment::create(o);
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("floating") && Catch::Contains("panda"));
}
