// ArmPlanner: joint-space plans around an obstacle a straight joint motion
// hits, every link checked; Cartesian segments through IK; named refusals.
#include <catch2/catch.hpp>

#include <cmath>

#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"

using namespace vireskill;

namespace {

CollisionWorld world_with_wall() {
  CollisionWorldOptions o;
  o.workspace = Aabb{{-1.5, -1.5, -0.5}, {1.5, 1.5, 1.5}};
  auto w = CollisionWorld::create(o);
  REQUIRE(w.ok());
  // A post 30 cm tall on the arc the hand sweeps when only joint1 turns from home.
  const double a = 0.75, r = 0.46;
  REQUIRE(w->add_box("wall", Aabb{{r * std::cos(a) - 0.05, r * std::sin(a) - 0.05, -0.05},
                                  {r * std::cos(a) + 0.05, r * std::sin(a) + 0.05, 0.30}}).ok());
  return std::move(w).value();
}

}  // namespace

TEST_CASE("arm planner: plans over a post that the straight joint motion hits", "[motion][arm]") {
  const RobotModel panda = RobotModel::panda();
  const CollisionWorld world = world_with_wall();
  auto planner = ArmPlanner::create(panda, world, {});
  REQUIRE(planner.ok());
  const Eigen::VectorXd start = panda.home();
  Eigen::VectorXd goal = start;
  goal[0] = 1.5;  // the arm swung to its left, the hand low again
  REQUIRE_FALSE(planner->collision(start).has_value());
  REQUIRE_FALSE(planner->collision(goal).has_value());
  const Eigen::VectorXd middle = 0.5 * (start + goal);
  const auto blocked = planner->collision(middle);
  REQUIRE(blocked.has_value());
  CHECK_THAT(*blocked, Catch::Contains("'wall'"));

  auto path = planner->plan(start, goal);
  REQUIRE(path.ok());
  REQUIRE(path->joints.size() >= 3);  // not the straight motion
  CHECK((path->joints.front() - start).norm() < 1e-9);
  CHECK((path->joints.back() - goal).norm() < 1e-9);
  CHECK(path->tool.size() == path->joints.size());
  // Every motion of the path is free, checked densely and independently.
  for (std::size_t k = 0; k + 1 < path->joints.size(); ++k)
    for (int s = 0; s <= 100; ++s) {
      const Eigen::VectorXd q = path->joints[k] + (path->joints[k + 1] - path->joints[k]) * (s / 100.0);
      CHECK(panda.within_limits(q));
      CHECK_FALSE(planner->collision(q).has_value());
    }
  // The same seed, the same path.
  auto again = planner->plan(start, goal);
  REQUIRE(again.ok());
  REQUIRE(again->joints.size() == path->joints.size());
  CHECK((again->joints[1] - path->joints[1]).norm() < 1e-12);
}

TEST_CASE("arm planner: tool poses, Cartesian segments and refusals", "[motion][arm]") {
  const RobotModel panda = RobotModel::panda();
  const CollisionWorld world = world_with_wall();
  auto planner = ArmPlanner::create(panda, world, {});
  REQUIRE(planner.ok());
  const Eigen::VectorXd home = panda.home();
  // The tool at home points its fingers down (the waypoint convention: +z up the hand).
  const Pose at_home = planner->tool_pose(home);
  CHECK((at_home.orientation * Eigen::Vector3d::UnitZ()).z() > 0.95);
  auto back = planner->configuration_for(at_home, home);
  REQUIRE(back.ok());
  CHECK((planner->tool_pose(*back).position - at_home.position).norm() < 1e-3);

  // A straight 10 cm lift (a hair less, so that rounding cannot add a sample): every 5 mm sample solved, continuous.
  Pose up = at_home;
  up.position.z() += 0.0999;
  auto lift = planner->cartesian(home, up);
  REQUIRE(lift.ok());
  CHECK(lift->joints.size() == 21);
  CHECK((lift->tool.back().position - up.position).norm() < 2e-3);
  // Straight into the post: refused naming the sample and what it hits.
  Pose into = at_home;
  into.position = Eigen::Vector3d(0.46 * std::cos(0.75), 0.46 * std::sin(0.75), 0.1);
  auto crash = planner->cartesian(home, into);
  REQUIRE_FALSE(crash.ok());
  CHECK(crash.error().code == ErrorCode::no_path);
  CHECK_THAT(crash.error().message, Catch::Contains("'wall'"));

  // To a tool pose beyond the post: planned, ending at that pose.
  Pose beyond = at_home;
  beyond.position = Eigen::Vector3d(0.46 * std::cos(1.5), 0.46 * std::sin(1.5), at_home.position.z());
  beyond.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.5, Eigen::Vector3d::UnitZ())) * at_home.orientation;
  auto to_pose = planner->plan_to_pose(home, beyond);
  REQUIRE(to_pose.ok());
  CHECK((to_pose->tool.back().position - beyond.position).norm() < 2e-3);

  // A goal inside the post, and a pose out of reach, are named refusals.
  Eigen::VectorXd bad = home;
  bad[0] = 0.75;
  auto into_wall = planner->plan(home, bad);
  REQUIRE_FALSE(into_wall.ok());
  CHECK(into_wall.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(into_wall.error().message, Catch::StartsWith("the arm's goal: ") && Catch::Contains("'wall'"));
  Pose far = at_home;
  far.position = {2.0, 0.0, 0.3};
  auto unreachable = planner->plan_to_pose(home, far);
  REQUIRE_FALSE(unreachable.ok());
  CHECK(unreachable.error().code == ErrorCode::no_path);
  CHECK_THAT(unreachable.error().message, Catch::Contains("unreachable"));
  ArmPlannerOptions broken;
  broken.timeout_seconds = 0;
  CHECK(ArmPlanner::create(panda, world, broken).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("arm planner: tool bounds keep the TCP inside the workspace", "[motion][arm]") {
  const RobotModel panda = RobotModel::panda();
  const CollisionWorld world = world_with_wall();
  ArmPlannerOptions o;
  const Eigen::VectorXd home = panda.home();
  auto free = ArmPlanner::create(panda, world, o);
  REQUIRE(free.ok());
  const Eigen::Vector3d tcp = free->tool_pose(home).position;
  // A box that holds the TCP at home but not 10 cm higher.
  o.tool_bounds = Aabb{tcp - Eigen::Vector3d::Constant(0.05), tcp + Eigen::Vector3d::Constant(0.05)};
  auto bounded = ArmPlanner::create(panda, world, o);
  REQUIRE(bounded.ok());
  CHECK_FALSE(bounded->collision(home).has_value());
  Pose up = free->tool_pose(home);
  up.position.z() += 0.1;
  auto high = free->configuration_for(up, home);
  REQUIRE(high.ok());
  CHECK_FALSE(free->collision(*high).has_value());
  CHECK(bounded->collision(*high) == std::optional<std::string>("the TCP leaves the workspace"));
  auto refused = bounded->plan(home, *high);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error().message, Catch::Contains("leaves the workspace"));
  // Empty or non-finite bounds are refused.
  o.tool_bounds = Aabb{tcp, tcp};
  CHECK(ArmPlanner::create(panda, world, o).error().code == ErrorCode::invalid_argument);
  o.tool_bounds = Aabb{tcp, Eigen::Vector3d::Constant(std::nan(""))};
  CHECK(ArmPlanner::create(panda, world, o).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("safety envelope with an arm: reach, self-collision, the arm against the scene, joint speeds",
          "[motion][arm][envelope]") {
  const RobotModel panda = RobotModel::panda();
  const CollisionWorld world = world_with_wall();
  auto planner = ArmPlanner::create(panda, world, {});
  REQUIRE(planner.ok());
  SafetyEnvelopeConfig c;
  c.workspace = Aabb{{-1.5, -1.5, -0.5}, {1.5, 1.5, 1.5}};
  c.limits.max_linear_speed = 10;
  c.limits.max_angular_speed = 10;
  c.limits.max_linear_acceleration = 1000;
  c.limits.max_angular_acceleration = 1000;
  c.max_step_distance = 2.0;
  c.max_step_rotation = 3.2;
  c.arm = EnvelopeArm{&panda, Eigen::Isometry3d::Identity(), panda.home()};
  auto envelope = SafetyEnvelope::create(c, &world);
  REQUIRE(envelope.ok());
  auto waypoint = [](const Pose& p, double t) {
    Waypoint w;
    w.pose = p;
    w.time_from_start = t;
    return w;
  };
  // A slow 10 cm lift from home passes.
  const Pose home = planner->tool_pose(panda.home());
  Pose up = home;
  up.position.z() += 0.1;
  Trajectory lift;
  lift.waypoints = {waypoint(home, 0.0), waypoint(up, 2.0)};
  CHECK(envelope->validate(lift).ok());
  // The same lift in 10 ms: a joint far over its speed limit.
  lift.waypoints[1].time_from_start = 0.01;
  auto fast = envelope->first_violation(lift);
  REQUIRE(fast.has_value());
  CHECK(fast->rule == "joint_speed");
  CHECK_THAT(fast->detail, Catch::Contains("rad/s >"));
  // The stretch that makes it slow enough: 1 for the slow lift, > 1 here; with
  // the times grown by it the lift passes.
  const double s = envelope->joint_time_scale(lift);
  CHECK(s > 1.0);
  Trajectory stretched = lift;
  for (auto& w : stretched.waypoints) w.time_from_start *= 1.01 * s;
  CHECK(envelope->validate(stretched).ok());
  stretched.waypoints[1].time_from_start = 2.0;
  CHECK(envelope->joint_time_scale(stretched) == 1.0);
  // Out of the arm's reach (inside the workspace box).
  Pose far = home;
  far.position = {1.2, 0.0, 0.3};
  Trajectory reach;
  reach.waypoints = {waypoint(home, 0.0), waypoint(far, 5.0)};
  auto r = envelope->first_violation(reach);
  REQUIRE(r.has_value());
  CHECK(r->rule == "reach");
  CHECK(r->waypoint == 1);
  // The hand over the post with the arm's links in it: the tool is clear, a link is not.
  Eigen::VectorXd in_post = panda.home();
  in_post[0] = 0.75;
  const Pose over = planner->tool_pose(in_post);
  Trajectory through;
  through.waypoints = {waypoint(home, 0.0), waypoint(over, 5.0)};
  auto hit = envelope->first_violation(through);
  REQUIRE(hit.has_value());
  CHECK((hit->rule == "arm_collision" || hit->rule == "collision"));
  CHECK_THAT(hit->detail, Catch::Contains("wall"));

  SafetyEnvelopeConfig broken = c;
  broken.arm->robot = nullptr;
  CHECK(SafetyEnvelope::create(broken, &world).error().code == ErrorCode::invalid_argument);
}
