// VoxelExecutor end to end on FakeEnvironment: the hand-written "red block on
// blue block" skill, replay without model calls, cache misses, generation,
// and failures that end the rollout cleanly (code_error, no_path, envelope).

#include <catch2/catch.hpp>

#include "vireskill/testing/spies.hpp"
#include "voxposer_test_support.hpp"

using namespace voxposer_test;
using namespace vireskill::lmp;
using vireskill::testing::RecordingPlanner;

namespace {

std::unique_ptr<VoxelExecutor> make_executor(VoxelExecutorConfig cfg = fake_config()) {
  auto e = VoxelExecutor::create(cfg);
  REQUIRE(e);
  return std::move(e).value();
}

Rollout run_ok(VoxelExecutor& exec, const Skill& skill, FakeEnvironment& env, ExecOptions opts = {}) {
  auto r = exec.run(skill, blocks_task(), env, opts);
  if (!r) FAIL("run failed: " << r.error().describe());
  return std::move(r).value();
}

/// The blocks scene's skill cut down to one plan line with its composer program.
Skill one_step_skill(const std::string& line, const std::string& code) {
  Skill skill = red_on_blue_skill();
  skill.plan.steps = {{line}};
  skill.code[{LmpKind::composer, line}] = code;
  return skill;
}

/// "push the <object> 10cm to the left": the object pushed 10 cm along -y (object-centric).
Skill push_left_skill(const std::string& object) {
  const std::string line = "push the " + object + " 10cm to the left";
  return one_step_skill(line, "movable = parse_query_obj('" + object + "')\n"
                              "affordance_map = get_empty_affordance_map()\n"
                              "x, y, z = movable.position\n"
                              "affordance_map[x, y - cm2index(10, 'y'), z] = 1\n"
                              "execute(movable, affordance_map=affordance_map)\n");
}

/// How far (m, horizontally) the rollout's path strays from where it starts.
double horizontal_stray(const Rollout& r) {
  const Eigen::Vector3d a = r.trajectory.waypoints.front().pose.position;
  double most = 0.0;
  for (const auto& w : r.trajectory.waypoints) most = std::max(most, (w.pose.position - a).head<2>().norm());
  return most;
}

std::string errors_of(const Rollout& r) {
  std::string s;
  for (const auto& e : r.errors) s += e.describe() + "\n";
  return s;
}

}  // namespace

TEST_CASE("executor: red block on blue block succeeds end to end", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  const Skill skill = red_on_blue_skill();
  const Rollout r = run_ok(*exec, skill, env, ExecOptions{.seed = 3});
  INFO(errors_of(r));
  REQUIRE(r.errors.empty());
  CHECK(r.success);
  CHECK(r.model_calls() == 0);
  REQUIRE(r.steps.size() == 4);
  // Step records: frame ranges tile the video, gripper actions mark the grasp and the release.
  CHECK(r.steps[0].gripper_action == GripperAction::close);
  CHECK(r.steps[1].gripper_action == GripperAction::none);
  CHECK(r.steps[2].gripper_action == GripperAction::none);
  CHECK(r.steps[3].gripper_action == GripperAction::open);
  int expected_begin = 0;
  for (const auto& s : r.steps) {
    CHECK(s.frame_begin == expected_begin);
    CHECK(s.frame_end > s.frame_begin);  // every step moved (open gripper: a hold-and-release waypoint pair)
    CHECK(s.end_state.has_value());
    CHECK(s.seconds > 0.0);
    expected_begin = s.frame_end;
  }
  CHECK(static_cast<std::size_t>(expected_begin) == r.frames.size());
  // The grasp held the red block after step 0, and the release put it down on blue.
  CHECK(r.steps[0].end_state->held == std::optional<std::string>("red block"));
  CHECK_FALSE(r.steps[3].end_state->held.has_value());
  const Aabb* red = env.box("red block");
  const Aabb* blue = env.box("blue block");
  REQUIRE(red);
  REQUIRE(blue);
  CHECK(red->min.z() == Approx(blue->max.z()).margin(1e-9));
  // Every waypoint sent to the environment is in the rollout trajectory, timed.
  CHECK(r.trajectory.size() == r.frames.size());
  for (std::size_t i = 1; i < r.trajectory.size(); ++i)
    CHECK(r.trajectory.waypoints[i].time_from_start >= 0.0);
  CHECK(r.timings.count("optimise") == 1);
  CHECK(r.timings.count("motion") == 1);
  CHECK(r.timings.count("follow") == 1);
}

TEST_CASE("executor: replay with a different seed makes zero model calls", "[lmp][executor]") {
  FakeSceneConfig scene = blocks_scene();
  scene.position_jitter = 0.03;
  FakeEnvironment env(scene);
  auto exec = make_executor();
  RecordingPlanner planner;
  const Skill skill = red_on_blue_skill();
  for (std::uint64_t seed : {11u, 12u}) {
    ExecOptions opts;
    opts.seed = seed;
    opts.code_generator = &planner;  // offered, but the cache has every program
    const Rollout r = run_ok(*exec, skill, env, opts);
    INFO("seed " << seed << "\n" << errors_of(r));
    CHECK(r.success);
    CHECK(r.model_calls() == 0);
    CHECK(r.generated_code.empty());
  }
  CHECK(planner.calls().empty());
  CHECK(env.last_seed() == 12u);
}

TEST_CASE("executor: a missing program in replay is a cache_miss failure", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  Skill skill = red_on_blue_skill();
  skill.code.erase({LmpKind::affordance, "a point 5cm above the blue block"});
  const Rollout r = run_ok(*exec, skill, env);
  CHECK_FALSE(r.success);
  REQUIRE(r.steps.size() == 3);  // ends at the step that needed the program
  REQUIRE(r.steps[2].error);
  CHECK(r.steps[2].error->code == ErrorCode::cache_miss);
  CHECK(r.steps[2].error->message.find("a point 5cm above the blue block") != std::string::npos);
  CHECK(r.terminal_error() == &*r.steps[2].error);
  CHECK(r.errors.size() == 1);
  CHECK(r.model_calls() == 0);
}

TEST_CASE("executor: generation asks the planner once per (kind, query) and records the code", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  const Skill full = red_on_blue_skill();
  RecordingPlanner planner;
  for (const auto& [key, code] : full.code) planner.script_lmp(key.kind, key.query, code);
  Skill bare = full;
  bare.code.clear();
  ExecOptions opts;
  opts.code_generator = &planner;
  const Rollout r = run_ok(*exec, bare, env, opts);
  INFO(errors_of(r));
  CHECK(r.success);
  // 4 composer programs + 3 parse_query_obj + 2 affordance + 2 gripper; 'red block' is parsed by two programs.
  CHECK(r.generated_code == full.code);
  const auto calls = planner.calls();
  CHECK(calls.size() == full.code.size());
  std::set<std::pair<LmpKind, std::string>> distinct;
  for (const auto& c : calls) distinct.insert({c.kind, c.query});
  CHECK(distinct.size() == calls.size());
  CHECK(r.model_calls() == static_cast<int>(full.code.size()));
  CHECK(r.model_usage.at("composer").calls == 4);

  // Replaying with the generated code makes no calls.
  Skill learned = bare;
  learned.code = r.generated_code;
  const Rollout again = run_ok(*exec, learned, env, ExecOptions{.seed = 5});
  CHECK(again.success);
  CHECK(again.model_calls() == 0);
  CHECK(planner.calls().size() == calls.size());
}

TEST_CASE("executor: a code_error ends the rollout cleanly", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  Skill skill = red_on_blue_skill();
  skill.code[{LmpKind::composer, "back to default pose"}] = "import os\nos.system('rm -rf /')\n";
  const Rollout r = run_ok(*exec, skill, env);
  CHECK_FALSE(r.success);
  REQUIRE(r.steps.size() == 2);
  CHECK_FALSE(r.steps[0].error);
  REQUIRE(r.steps[1].error);
  CHECK(r.steps[1].error->code == ErrorCode::code_error);
  CHECK(r.steps[1].error->message.find("back to default pose") != std::string::npos);
  CHECK(r.steps[1].frame_begin == r.steps[1].frame_end);
}

TEST_CASE("executor: hostile maps through execute are code_errors, nothing moves", "[lmp][executor]") {
  const char* hostile[] = {
      "m = get_empty_affordance_map()\nm[float('nan'), 0, 0] = 1\nexecute(parse_query_obj('gripper'), affordance_map=m)",
      "m = get_empty_affordance_map()\nexecute(parse_query_obj('gripper'), affordance_map=m)",
      "m = get_empty_affordance_map()\nm[50, 50, 10] = 1\nexecute(parse_query_obj('gripper'), affordance_map=m, "
      "gripper_map=get_empty_rotation_map())",
      "m = get_empty_affordance_map()\nm[50, 50, 10] = 1\nset_voxel_by_radius(m, [50, 50, 50], 1e9, 1)\n"
      "execute(parse_query_obj('gripper'), affordance_map=m)",
  };
  for (const char* src : hostile) {
    DYNAMIC_SECTION(src) {
      FakeEnvironment env(blocks_scene());
      auto exec = make_executor();
      const Rollout r = run_ok(*exec, one_step_skill("hostile", src), env);
      CHECK_FALSE(r.success);
      REQUIRE(r.steps.size() == 1);
      REQUIRE(r.steps[0].error);
      CHECK(r.steps[0].error->code == ErrorCode::code_error);
      CHECK(env.follow_count() == 0);
    }
  }
}

TEST_CASE("executor: an envelope rejection ends the rollout before follow", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  VoxelExecutorConfig cfg = fake_config();
  cfg.envelope_table_clearance = 0.05;  // the grasp at the block's centre (z = 2 cm) is below this
  auto exec = make_executor(cfg);
  const Rollout r = run_ok(*exec, red_on_blue_skill(), env);
  CHECK_FALSE(r.success);
  REQUIRE(r.steps.size() == 1);
  REQUIRE(r.steps[0].error);
  CHECK(r.steps[0].error->code == ErrorCode::envelope_violation);
  CHECK(r.steps[0].error->message.find("table") != std::string::npos);
  CHECK(env.follow_count() == 0);
  CHECK(r.trajectory.empty());
}

TEST_CASE("executor: no_path (improved mode, target walled in) ends the rollout cleanly", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  VoxelExecutorConfig cfg = fake_config();
  cfg.optimiser.mode = OptimiserMode::improved;
  auto exec = make_executor(cfg);
  const Skill skill = one_step_skill(
      "reach the walled point",
      "movable = parse_query_obj('gripper')\n"
      "affordance_map = get_empty_affordance_map()\n"
      "affordance_map[20, 20, 20] = 1\n"
      "avoidance_map = get_empty_avoidance_map()\n"
      "avoidance_map[10:31, 10:31, 10:31] = 1\n"
      "affordance_map[20, 20, 20] = 1\n"
      "avoidance_map[20, 20, 20] = 1\n"
      "execute(movable, affordance_map=affordance_map, avoidance_map=avoidance_map)\n");
  const Rollout r = run_ok(*exec, skill, env);
  CHECK_FALSE(r.success);
  REQUIRE(r.steps.size() == 1);
  REQUIRE(r.steps[0].error);
  CHECK(r.steps[0].error->code == ErrorCode::no_path);
  CHECK(env.follow_count() == 0);
}

TEST_CASE("executor: pushing an object follows the push model", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  const Rollout r = run_ok(*exec, push_left_skill("red block"), env);
  INFO(errors_of(r));
  REQUIRE(r.errors.empty());
  REQUIRE_FALSE(r.trajectory.empty());
  // The fingers close away from the block, then push along -y from behind (+y side) the block.
  double min_y = 1.0, max_y_at_push_height = -1.0;
  bool closed_throughout_push = true;
  for (const auto& w : r.trajectory.waypoints) {
    if (w.pose.position.z() < 0.03) {
      min_y = std::min(min_y, w.pose.position.y());
      max_y_at_push_height = std::max(max_y_at_push_height, w.pose.position.y());
      closed_throughout_push = closed_throughout_push && w.gripper < 0.5;
    }
  }
  CHECK(closed_throughout_push);
  // Contact starts 2 cm (half size) + 3 cm (push offset) behind the centre at y = -0.2.
  CHECK(max_y_at_push_height == Approx(-0.2 + 0.05).margin(0.011));
  // ... and ends behind the target centre (10 cm to the left, within a voxel).
  CHECK(min_y == Approx(-0.3 + 0.05).margin(0.011));
  CHECK(r.trajectory.waypoints.back().pose.position.z() > 0.04);  // retreated above the block
  CHECK(r.steps[0].gripper_action == GripperAction::close);
}

TEST_CASE("executor: invalid configuration is refused", "[lmp][executor]") {
  VoxelExecutorConfig cfg;
  cfg.optimiser.max_steps = -1;
  CHECK_FALSE(VoxelExecutor::create(cfg));
  VoxelExecutorConfig cfg2;
  cfg2.api.map_size = 1;
  CHECK_FALSE(VoxelExecutor::create(cfg2));
  VoxelExecutorConfig cfg3;
  cfg3.push_offset = -1;
  CHECK_FALSE(VoxelExecutor::create(cfg3));
}

TEST_CASE("executor: cancellation is an Error, not a rollout", "[lmp][executor]") {
  FakeEnvironment env(blocks_scene());
  auto exec = make_executor();
  std::stop_source stop;
  stop.request_stop();
  ExecOptions opts;
  opts.control.stop = stop.get_token();
  auto r = exec->run(red_on_blue_skill(), blocks_task(), env, opts);
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::cancelled);
}

TEST_CASE("executor: a gripper that starts against something leaves it first, then may not sweep through it",
          "[lmp][executor]") {
  // The hand starts with its +y finger inside a post (LIBERO's home pose
  // beside a bottle) and is sent to the far side of the post, past it. A
  // post it can rise above within 12 cm is left upwards (back along the
  // gripper's axis: it points down); a taller one sideways, away from it (-y).
  for (const double top : {0.42, 0.58}) {
    DYNAMIC_SECTION("post top " << top) {
      FakeSceneConfig scene = blocks_scene();
      const Aabb post{Eigen::Vector3d(-0.03, 0.035, 0.0), Eigen::Vector3d(0.03, 0.10, top)};
      scene.objects.push_back(FakeObject{"post", post, false});
      FakeEnvironment env(scene);
      const Skill skill = one_step_skill("go past the post",
                                         "movable = parse_query_obj('gripper')\n"
                                         "affordance_map = get_empty_affordance_map()\n"
                                         "affordance_map[50, 80, 50] = 1\n"
                                         "execute(movable, affordance_map=affordance_map)\n");
      auto exec = make_executor();
      const Rollout r = run_ok(*exec, skill, env);
      INFO(errors_of(r));
      REQUIRE(r.errors.empty());
      REQUIRE(r.trajectory.size() >= 3);
      const Eigen::Vector3d start = scene.default_pose.position;
      // The executor's view of the scene (detected boxes), the post not allowed.
      CollisionWorldOptions o = fake_config().collision;
      o.workspace = scene.workspace;
      o.table_height = 0.0;
      env.set_hidden({"red block", "blue block"});  // the test is about the post
      auto world = CollisionWorld::from_environment(env, o);
      REQUIRE(world);
      const double g = r.trajectory.waypoints[0].gripper;
      REQUIRE(world->first_collision(r.trajectory.waypoints[0].pose, g) == std::optional<std::string>("post"));
      // Straight out until free (the timed trajectory may hold samples on the
      // way). Without the way out the first motion heads +y and down, through
      // the post, to the target.
      const bool up = top < 0.5;
      std::size_t free_at = 0;
      while (free_at + 1 < r.trajectory.size() && world->first_collision(r.trajectory.waypoints[free_at].pose, g)) {
        const Eigen::Vector3d p = r.trajectory.waypoints[free_at + 1].pose.position;
        CHECK(p.x() == Approx(start.x()).margin(1e-9));
        if (up) CHECK(p.y() == Approx(start.y()).margin(1e-9));
        if (up) CHECK(p.z() >= start.z());
        if (!up) CHECK(p.z() == Approx(start.z()).margin(1e-9));
        if (!up) CHECK(p.y() <= start.y());
        ++free_at;
      }
      CHECK(free_at >= 1);
      CHECK((r.trajectory.waypoints[free_at].pose.position - start).norm() < 0.121);
      // Nor does the hand come back through it: no later TCP inside the post.
      for (std::size_t k = free_at; k < r.trajectory.size(); ++k) {
        const auto& w = r.trajectory.waypoints[k];
        INFO("waypoint " << k << " at " << w.pose.position.transpose());
        CHECK_FALSE(post.contains(w.pose.position));
      }
      CHECK(env.end_effector().pose.position.y() > 0.2);  // it got past
    }
  }
}

TEST_CASE("executor: jaws closing in place grasp what they close on, even where its seen box ends short of the hand",
          "[lmp][executor]") {
  // The camera sees less of an object the hand stands beside (the hand hides
  // a bottle's top): its box ends more than the target margin (2 cm) away
  // from the TCP, yet the closing fingers sweep into it. A close in place is
  // a grasp of what the jaws close on, not a collision with it.
  FakeSceneConfig scene = blocks_scene();
  const Eigen::Vector3d tcp = scene.default_pose.position;
  const Aabb part{tcp + Eigen::Vector3d(-0.02, -0.02, 0.025), tcp + Eigen::Vector3d(0.02, 0.02, 0.045)};
  scene.objects.push_back(FakeObject{"bottle", part, false});
  FakeEnvironment env(scene);
  CollisionWorldOptions o = fake_config().collision;
  o.workspace = scene.workspace;
  o.table_height = 0.0;
  auto world = CollisionWorld::from_environment(env, o);
  REQUIRE(world);
  REQUIRE_FALSE(world->first_collision(scene.default_pose, 1.0).has_value());                        // open: free
  REQUIRE(world->first_collision(scene.default_pose, 0.0, 1.0) == std::optional<std::string>("bottle"));  // closing: not
  REQUIRE_FALSE(part.contains(tcp, fake_config().target_contact_margin));
  const Skill skill = one_step_skill("close the gripper",
                                     "movable = parse_query_obj('gripper')\n"
                                     "gripper_map = get_gripper_map('close everywhere')\n"
                                     "execute(movable, gripper_map=gripper_map)\n");
  Skill closing = skill;
  closing.code[{LmpKind::gripper, "close everywhere"}] =
      "gripper_map = get_empty_gripper_map()\ngripper_map[:, :, :] = 0\nret_val = gripper_map\n";
  auto exec = make_executor();
  const Rollout r = run_ok(*exec, closing, env);
  INFO(errors_of(r));
  CHECK(r.errors.empty());
  CHECK(env.end_effector().gripper_opening < 0.5);
  CHECK((env.end_effector().pose.position - tcp).norm() < 1e-6);
}

TEST_CASE("executor: a push comes down where the trailing face has room", "[lmp][executor]") {
  // A 20 cm wide plate pushed along -y; a low post stands 3 cm behind the
  // middle of its +y face, where the closed fingers would come down.
  FakeSceneConfig scene = blocks_scene();
  scene.objects = {FakeObject{"plate", Aabb{Eigen::Vector3d(0.0, -0.23, 0.0), Eigen::Vector3d(0.2, -0.17, 0.02)}, true},
                   FakeObject{"post", Aabb{Eigen::Vector3d(0.07, -0.15, 0.0), Eigen::Vector3d(0.13, -0.12, 0.04)}, false}};
  FakeEnvironment env(scene);
  auto exec = make_executor();
  Skill skill = push_left_skill("plate");
  skill.code[{LmpKind::parse_query_obj, "plate"}] = "ret_val = detect('plate')\n";
  const Rollout r = run_ok(*exec, skill, env);
  INFO(errors_of(r));
  REQUIRE(r.errors.empty());
  const Aabb post = scene.objects[1].box;
  bool pushed = false;
  for (const auto& w : r.trajectory.waypoints) {
    if (w.pose.position.z() > 0.03) continue;
    pushed = true;
    CHECK(std::abs(w.pose.position.x() - 0.1) >= 0.04);  // off the middle, clear of the post
    CHECK_FALSE(post.contains(w.pose.position, 0.01));
  }
  CHECK(pushed);
}

TEST_CASE("executor: a descent from over its end goes straight down beside what the avoidance map bends it from",
          "[lmp][executor]") {
  // The hand starts 30 cm over its target; a shelf's edge stands 5 cm beside
  // the way down, clear of the hand: the value map's avoidance swings the
  // optimiser's path 10 cm and more away from it and back (beside a mug's
  // wall, the finger swinging back in over the rim lands on it). The
  // executor takes the straight line, which is free.
  FakeSceneConfig scene = blocks_scene();
  scene.objects.push_back(FakeObject{"shelf", Aabb{{0.05, -0.06, 0.15}, {0.06, 0.06, 0.3}}, false});
  const Skill skill = one_step_skill("go down beside the shelf",
                                     "movable = parse_query_obj('gripper')\n"
                                     "x, y, z = get_ee_pos()\n"
                                     "affordance_map = get_empty_affordance_map()\n"
                                     "affordance_map[x, y, z - cm2index(30, 'z')] = 1\n"
                                     "execute(movable, affordance_map=affordance_map)\n");
  auto stray = [&](double radius) {
    FakeEnvironment env(scene);
    VoxelExecutorConfig cfg = fake_config();
    cfg.straight_descent_radius = radius;
    auto exec = make_executor(cfg);
    const Rollout r = run_ok(*exec, skill, env);
    INFO(errors_of(r));
    REQUIRE(r.errors.empty());
    REQUIRE(r.trajectory.size() >= 3);
    const Eigen::Vector3d a = r.trajectory.waypoints.front().pose.position;
    const Eigen::Vector3d b = r.trajectory.waypoints.back().pose.position;
    CHECK(a.z() - b.z() > 0.2);
    return horizontal_stray(r);
  };
  const double bent = stray(0.0), straight = stray(0.02);
  INFO("optimiser's path strays " << bent << " m, the executor's " << straight << " m");
  CHECK(bent > 0.02);        // else this test could not fail
  CHECK(straight < 0.012);   // within a voxel of the line
}

TEST_CASE("executor: a greedy walk that stalls short of its target is searched again (search_when_stalled)",
          "[lmp][executor]") {
  // The walk is cut short (5 steps for a 30-voxel descent), as one that
  // stops in a well of the avoidance map's Gaussian between obstacles (an
  // open drawer and a bottle beside a bowl, in LIBERO) is. VoxPoser appends
  // the target to such a path: the jump goes straight through the program's
  // avoidance slab halfway down (the collision world has no slab, so it is
  // followed); the A* search goes round the slab.
  const Skill skill = one_step_skill("go down past the slab",
                                     "movable = parse_query_obj('gripper')\n"
                                     "x, y, z = get_ee_pos()\n"
                                     "affordance_map = get_empty_affordance_map()\n"
                                     "affordance_map[x, y, z - cm2index(30, 'z')] = 1\n"
                                     "avoidance_map = get_empty_avoidance_map()\n"
                                     "h = z - cm2index(15, 'z')\n"
                                     "avoidance_map[x - 25:x + 26, y - 25:y + 26, h - 2:h + 3] = 1\n"
                                     "execute(movable, affordance_map=affordance_map, avoidance_map=avoidance_map)\n");
  auto stray = [&](bool search) {
    FakeEnvironment env(blocks_scene());
    VoxelExecutorConfig cfg = fake_config();
    cfg.optimiser.max_steps = 5;
    cfg.straight_descent_radius = 0.0;  // the straight line down is free in the collision world: keep the paths
    cfg.search_when_stalled = search;
    auto exec = make_executor(cfg);
    const Rollout r = run_ok(*exec, skill, env);
    INFO(errors_of(r));
    REQUIRE(r.errors.empty());
    REQUIRE(r.trajectory.size() >= 2);
    const Eigen::Vector3d a = r.trajectory.waypoints.front().pose.position;
    const Eigen::Vector3d b = r.trajectory.waypoints.back().pose.position;
    CHECK(a.z() - b.z() == Approx(0.3).margin(0.015));  // both end at the target
    return horizontal_stray(r);
  };
  const double jumped = stray(false), searched = stray(true);
  FakeEnvironment env(blocks_scene());
  const Aabb w = env.workspace();
  const double half_slab = 25.5 * std::min(w.extent().x(), w.extent().y()) / 100;  // voxels of a 100-voxel map
  INFO("the walk's path strays " << jumped << " m from the line down, the search's " << searched << " m; the slab reaches "
                                 << half_slab << " m out");
  CHECK(jumped < half_slab);    // through the slab
  CHECK(searched > half_slab);  // round it
}
