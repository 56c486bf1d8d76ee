#include <catch2/catch.hpp>

#include <stop_token>

#include "motion_test_support.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

using namespace vireskill;
using namespace motion_test;

namespace {

CollisionWorld tabletop_world() {
  CollisionWorldOptions o;
  o.workspace = tabletop_workspace();
  o.table_height = 0.0;
  auto w = CollisionWorld::create(o);
  REQUIRE(w.ok());
  return std::move(w).value();
}

// Tests that expect a solution give the planner a generous budget: the
// planners stop as soon as they solve, and sanitizer builds on a loaded
// machine can be 20x slower than a release build.
MotionPlannerOptions patient() {
  MotionPlannerOptions o;
  o.time_budget = 30.0;
  return o;
}

MotionPlanner planner_for(const CollisionWorld& world, MotionPlannerOptions o = patient()) {
  auto p = MotionPlanner::create(world, std::move(o));
  REQUIRE(p.ok());
  return std::move(p).value();
}

std::vector<Box> obstacles_of(const std::vector<Aabb>& boxes) {
  std::vector<Box> out{box_of(Aabb{{-2, -2, -1}, {3, 3, 0.0}})};  // the table
  for (const auto& b : boxes) out.push_back(box_of(b));
  return out;
}

SafetyEnvelope envelope_for(const CollisionWorld& world) {
  SafetyEnvelopeConfig c;
  c.workspace = world.options().workspace;
  c.table_height = world.options().table_height;
  auto e = SafetyEnvelope::create(c, &world);
  REQUIRE(e.ok());
  return std::move(e).value();
}

const Aabb kWall{{0.45, -0.15, 0.0}, {0.55, 0.15, 0.35}};

}  // namespace

TEST_CASE("MotionPlanner keeps a free straight segment as it is", "[motion][planner]") {
  auto world = tabletop_world();
  auto planner = planner_for(world);
  const auto in = straight(at(0.2, 0.0, 0.2), at(0.8, 0.1, 0.3));
  auto out = planner.plan(in);
  REQUIRE(out.ok());
  REQUIRE(out->size() == 2);
  CHECK(out->waypoints[1].pose.position.isApprox(in.waypoints[1].pose.position));
}

TEST_CASE("MotionPlanner goes around a box between start and goal", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("wall", kWall).ok());
  auto planner = planner_for(world);
  const auto in = straight(at(0.25, 0.0, 0.15), at(0.75, 0.0, 0.15));
  REQUIRE(world.first_collision_on_segment(in.waypoints[0].pose, in.waypoints[1].pose, 1.0, 1.0));

  auto out = planner.plan(in);
  REQUIRE(out.ok());
  CHECK(out->size() > 2);
  CHECK(keeps_waypoints_in_order(in, *out));
  CHECK(first_colliding_segment(world.options().gripper, *out, obstacles_of({kWall})) == -1);
  for (const auto& w : out->waypoints) CHECK(tabletop_workspace().contains(w.pose.position));

  // The envelope re-validates the planned path independently once it is timed.
  auto timed = time_parametrise(*out);
  REQUIRE(timed.ok());
  auto envelope = envelope_for(world);
  const auto verdict = envelope.validate(*timed);
  CHECK(verdict.ok());
  // ...and would have rejected the straight line.
  auto straight_timed = time_parametrise(in);
  REQUIRE(straight_timed.ok());
  const auto v = envelope.first_violation(*straight_timed);
  REQUIRE(v);
  CHECK(v->rule == "collision");
}

TEST_CASE("MotionPlanner plans yaw changes and full rotations around obstacles", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("wall", kWall).ok());
  auto planner = planner_for(world);
  auto in = straight(at(0.25, 0.0, 0.15), at(0.75, 0.0, 0.15));
  in.waypoints[1].pose.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  auto yaw = planner.plan(in);
  REQUIRE(yaw.ok());
  CHECK(yaw->waypoints.back().pose.orientation.angularDistance(in.waypoints[1].pose.orientation) < 1e-9);
  for (const auto& w : yaw->waypoints) {  // yaw-only plan: the gripper keeps pointing down
    const Eigen::Vector3d approach = w.pose.orientation * Eigen::Vector3d(0, 0, -1);
    CHECK(approach.z() == Approx(-1.0).margin(1e-9));
  }
  CHECK(first_colliding_segment(world.options().gripper, *yaw, obstacles_of({kWall})) == -1);

  in.waypoints[1].pose.orientation = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitX());
  auto full = planner.plan(in);
  REQUIRE(full.ok());
  CHECK(full->waypoints.back().pose.orientation.angularDistance(in.waypoints[1].pose.orientation) < 1e-9);
  CHECK(first_colliding_segment(world.options().gripper, *full, obstacles_of({kWall})) == -1);
}

TEST_CASE("MotionPlanner reports unreachable goals with typed errors", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("blue box", Aabb{{0.6, -0.1, 0.0}, {0.8, 0.1, 0.2}}).ok());
  auto planner = planner_for(world);

  auto inside = planner.plan(straight(at(0.2, 0.0, 0.3), at(0.7, 0.0, 0.1)));
  REQUIRE_FALSE(inside.ok());
  CHECK(inside.error().code == ErrorCode::no_path);
  CHECK(inside.error().message.find("blue box") != std::string::npos);
  CHECK(inside.error().message.find("waypoint 1") != std::string::npos);

  auto outside = planner.plan(straight(at(0.2, 0.0, 0.3), at(1.2, 0.0, 0.3)));
  REQUIRE_FALSE(outside.ok());
  CHECK(outside.error().code == ErrorCode::out_of_workspace);
  CHECK(outside.error().message.find("waypoint 1") != std::string::npos);

  auto below = planner.plan(straight(at(0.2, 0.0, 0.3), at(0.3, 0.0, 0.001)));
  REQUIRE_FALSE(below.ok());
  CHECK(below.error().code == ErrorCode::no_path);
  CHECK(below.error().message.find("table") != std::string::npos);

  Trajectory bad = straight(at(0.2, 0.0, 0.3), at(0.3, 0.0, 0.3));
  bad.waypoints[1].pose.position.x() = std::nan("");
  CHECK(planner.plan(bad).error().code == ErrorCode::invalid_argument);
  bad = straight(at(0.2, 0.0, 0.3), at(0.3, 0.0, 0.3));
  bad.waypoints[1].gripper = 2.0;
  CHECK(planner.plan(bad).error().code == ErrorCode::invalid_argument);
  bad.waypoints[1].gripper = 1.0;
  bad.waypoints[1].speed_scale = 0.0;
  CHECK(planner.plan(bad).error().code == ErrorCode::invalid_argument);
  bad.waypoints[1].speed_scale = 1.0;
  bad.waypoints[1].pose.orientation.coeffs() << 0, 0, 0, 2;
  CHECK(planner.plan(bad).error().code == ErrorCode::invalid_argument);
  CHECK(planner.plan(Trajectory{}).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("MotionPlanner gives no_path naming the blocker when the goal is caged", "[motion][planner]") {
  auto world = tabletop_world();
  // A closed box of walls around a free goal: no path exists.
  const double lo = 0.55, hi = 0.85, t = 0.02;
  REQUIRE(world.add_box("cage floor", Aabb{{lo, -0.15, 0.0}, {hi, 0.15, t}}).ok());
  REQUIRE(world.add_box("cage roof", Aabb{{lo, -0.15, 0.5 - t}, {hi, 0.15, 0.5}}).ok());
  REQUIRE(world.add_box("cage left", Aabb{{lo, -0.15, 0.0}, {hi, -0.15 + t, 0.5}}).ok());
  REQUIRE(world.add_box("cage right", Aabb{{lo, 0.15 - t, 0.0}, {hi, 0.15, 0.5}}).ok());
  REQUIRE(world.add_box("cage front", Aabb{{lo, -0.15, 0.0}, {lo + t, 0.15, 0.5}}).ok());
  REQUIRE(world.add_box("cage back", Aabb{{hi - t, -0.15, 0.0}, {hi, 0.15, 0.5}}).ok());
  MotionPlannerOptions o;
  o.time_budget = 0.2;
  auto planner = planner_for(world, o);
  const auto in = straight(at(0.2, 0.0, 0.2), at(0.7, 0.0, 0.2));
  auto r = planner.plan(in);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::no_path);
  CHECK(r.error().message.find("cage front") != std::string::npos);

  SECTION("a deadline cuts planning short") {
    MotionPlannerOptions slow;
    slow.time_budget = 30.0;
    auto patient = planner_for(world, slow);
    CallControl control = CallControl{}.within(std::chrono::milliseconds(50));
    const auto started = Clock::now();
    auto d = patient.plan(in, control);
    REQUIRE_FALSE(d.ok());
    CHECK(d.error().code == ErrorCode::deadline_exceeded);
    CHECK(Clock::now() - started < std::chrono::seconds(10));  // far below the 30 s budget
  }
  SECTION("a stop request cancels") {
    std::stop_source source;
    source.request_stop();
    CallControl control;
    control.stop = source.get_token();
    auto c = planner.plan(in, control);
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == ErrorCode::cancelled);
  }
}

TEST_CASE("MotionPlanner is deterministic for a fixed seed", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("wall", kWall).ok());
  const auto in = straight(at(0.25, -0.05, 0.15), at(0.75, 0.05, 0.15));
  for (const std::string name : {"RRTConnect", "RRT", "BiTRRT"}) {
    MotionPlannerOptions o = patient();
    o.planner = name;
    o.seed = 42;
    auto a = planner_for(world, o).plan(in);
    auto b = planner_for(world, o).plan(in);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    REQUIRE(a->size() == b->size());
    for (std::size_t i = 0; i < a->size(); ++i)
      CHECK(a->waypoints[i].pose.position == b->waypoints[i].pose.position);
    CHECK(first_colliding_segment(world.options().gripper, *a, obstacles_of({kWall})) == -1);
  }
  // A different seed explores differently (the detours are not all identical).
  MotionPlannerOptions o1 = patient(), o2 = patient();
  o1.seed = 1;
  o2.seed = 2;
  o1.simplify = o2.simplify = false;
  auto p1 = planner_for(world, o1).plan(in);
  auto p2 = planner_for(world, o2).plan(in);
  REQUIRE(p1.ok());
  REQUIRE(p2.ok());
  const bool same = p1->size() == p2->size() &&
                    p1->waypoints[1].pose.position == p2->waypoints[1].pose.position;
  CHECK_FALSE(same);
}

TEST_CASE("MotionPlanner accepts each named planner and rejects unknown ones", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("wall", kWall).ok());
  const auto in = straight(at(0.25, 0.0, 0.15), at(0.75, 0.0, 0.15));
  for (const auto& name : available_motion_planners()) {
    MotionPlannerOptions o = patient();
    o.planner = name;
    // RRT* optimises until its budget ends; an unoptimised sanitizer build on
    // a loaded machine needs more than 2 s to find its first solution.
#if defined(__SANITIZE_ADDRESS__)
    if (name == "RRTstar") o.time_budget = 6.0;
#else
    if (name == "RRTstar") o.time_budget = 2.0;
#endif
    auto r = planner_for(world, o).plan(in);
    INFO(name);
    REQUIRE(r.ok());
    CHECK(first_colliding_segment(world.options().gripper, *r, obstacles_of({kWall})) == -1);
  }
  MotionPlannerOptions bad;
  bad.planner = "FMT-but-misspelt";
  CHECK(MotionPlanner::create(world, bad).error().code == ErrorCode::invalid_argument);
  bad = {};
  bad.time_budget = -1;
  CHECK(MotionPlanner::create(world, bad).error().code == ErrorCode::invalid_argument);
  bad = {};
  bad.workspace_margin = 0.5;  // would leave nothing of a 0.6 m high workspace
  CHECK(MotionPlanner::create(world, bad).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("MotionPlanner honours allowed contacts and held objects", "[motion][planner]") {
  auto world = tabletop_world();
  const Aabb cup{{0.48, -0.02, 0.0}, {0.52, 0.02, 0.1}};
  REQUIRE(world.add_box("cup", cup).ok());
  auto planner = planner_for(world);
  // Final approach: open gripper descends around the cup and closes on it.
  Trajectory approach = straight(at(0.5, 0.0, 0.25), at(0.5, 0.0, 0.05));
  approach.waypoints[1].gripper = 0.0;
  auto blocked = planner.plan(approach);
  REQUIRE_FALSE(blocked.ok());
  CHECK(blocked.error().code == ErrorCode::no_path);
  CHECK(blocked.error().message.find("cup") != std::string::npos);
  REQUIRE(world.allow_contact("cup").ok());
  CHECK(planner.plan(approach).ok());

  // Holding the cup, a shelf the bare gripper clears blocks the cup.
  REQUIRE(world.attach("cup", at(0.5, 0.0, 0.05)).ok());
  world.disallow_contact("cup");
  const Aabb shelf{{0.3, -0.3, 0.0}, {0.4, 0.3, 0.22}};
  REQUIRE(world.add_box("shelf", shelf).ok());
  const auto carry = straight(at(0.5, 0.0, 0.26), at(0.2, 0.0, 0.26), 0.0);
  REQUIRE(world.first_collision_on_segment(carry.waypoints[0].pose, carry.waypoints[1].pose, 0.0, 0.0));
  auto r = planner.plan(carry);
  REQUIRE(r.ok());
  CHECK(r->size() > 2);
  // The world's own check, then an independent one: the cup spans TCP z +-5 cm.
  for (std::size_t i = 0; i + 1 < r->size(); ++i)
    CHECK_FALSE(world.first_collision_on_segment(r->waypoints[i].pose, r->waypoints[i + 1].pose, 0.0, 0.0));
  const auto& g = world.options().gripper;
  CHECK(first_colliding_segment(g, *r, obstacles_of({shelf})) == -1);
  for (const auto& w : r->waypoints) {  // the cup (TCP-0.05 .. TCP+0.05 in z) never dips into the shelf
    const Aabb held{w.pose.position + Eigen::Vector3d(-0.02, -0.02, -0.05),
                    w.pose.position + Eigen::Vector3d(0.02, 0.02, 0.05)};
    CHECK_FALSE(held.overlaps(shelf));
  }
}

TEST_CASE("MotionPlanner resets to the default pose", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("wall", Aabb{{0.45, -0.5, 0.0}, {0.5, 0.5, 0.35}}).ok());
  auto planner = planner_for(world);
  const Pose home = planner.default_pose();
  CHECK(home.position.z() == Approx(0.45));
  EndEffectorState current;
  current.pose = at(0.8, 0.2, 0.05);
  current.gripper_opening = 0.3;
  auto r = planner.reset_to_default_pose(current);
  REQUIRE(r.ok());
  CHECK(r->waypoints.front().pose.position.isApprox(current.pose.position));
  CHECK(r->waypoints.back().pose.position.isApprox(home.position));
  // A straight retreat up first, retreat_distance (12 cm: clear of what was just let go).
  CHECK(r->waypoints[1].pose.position.isApprox(Eigen::Vector3d(0.8, 0.2, 0.05 + MotionPlannerOptions{}.retreat_distance)));
  CHECK(MotionPlannerOptions{}.retreat_distance == Approx(0.12));
  for (const auto& w : r->waypoints) CHECK(w.gripper == Approx(0.3));
  CHECK(first_colliding_segment(world.options().gripper, *r,
                                obstacles_of({Aabb{{0.45, -0.5, 0.0}, {0.5, 0.5, 0.35}}})) == -1);
  current.pose.position.x() = std::nan("");
  CHECK(planner.reset_to_default_pose(current).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("MotionPlanner passes by a blocked via point only when asked to", "[motion][planner]") {
  auto world = tabletop_world();
  REQUIRE(world.add_box("blue box", Aabb{{0.45, -0.05, 0.0}, {0.55, 0.05, 0.2}}).ok());
  // A coarse path whose middle point lies inside the box.
  Trajectory in = straight(at(0.2, 0.0, 0.15), at(0.8, 0.0, 0.15));
  Waypoint via = in.waypoints[0];
  via.pose = at(0.5, 0.0, 0.12);
  in.waypoints.insert(in.waypoints.begin() + 1, via);

  auto strict = planner_for(world).plan(in);
  REQUIRE_FALSE(strict.ok());
  CHECK(strict.error().code == ErrorCode::no_path);
  CHECK(strict.error().message.find("waypoint 1 collides with 'blue box'") != std::string::npos);

  MotionPlannerOptions o = patient();
  o.skip_blocked_via_points = true;
  auto planner = planner_for(world, o);
  auto passed = planner.plan(in);
  REQUIRE(passed.ok());
  CHECK(passed->waypoints.front().pose.position.isApprox(in.waypoints.front().pose.position));
  CHECK(passed->waypoints.back().pose.position.isApprox(in.waypoints.back().pose.position));
  for (const auto& w : passed->waypoints) CHECK_FALSE(w.pose.position.isApprox(via.pose.position));
  CHECK(first_colliding_segment(world.options().gripper, *passed, obstacles_of({Aabb{{0.45, -0.05, 0.0}, {0.55, 0.05, 0.2}}})) == -1);

  // The last waypoint is never passed by.
  Trajectory into = in;
  into.waypoints.back().pose = at(0.5, 0.0, 0.1);
  auto last = planner.plan(into);
  REQUIRE_FALSE(last.ok());
  CHECK(last.error().message.find("waypoint 2 collides with 'blue box'") != std::string::npos);

  // Nor is one where the gripper command changes: the change happens where it was asked.
  Trajectory closing = in;
  closing.waypoints[1].gripper = 0.0;
  closing.waypoints[2].gripper = 0.0;
  auto changed = planner.plan(closing);
  REQUIRE_FALSE(changed.ok());
  CHECK(changed.error().message.find("waypoint 1 collides with 'blue box'") != std::string::npos);

  // A new opening width on the way (still open) moves to the next kept waypoint.
  Trajectory narrowing = in;
  narrowing.waypoints[0].gripper = 1.0;
  narrowing.waypoints[1].gripper = 0.7;
  narrowing.waypoints[2].gripper = 0.7;
  auto narrowed = planner.plan(narrowing);
  REQUIRE(narrowed.ok());
  for (const auto& w : narrowed->waypoints) CHECK_FALSE(w.pose.position.isApprox(via.pose.position));
  CHECK(narrowed->waypoints.back().gripper == 0.7);
  // But not when the width would be lost: the next waypoint asks for another.
  narrowing.waypoints[2].gripper = 0.9;
  auto lost = planner.plan(narrowing);
  REQUIRE_FALSE(lost.ok());
  CHECK(lost.error().message.find("waypoint 1 collides with 'blue box'") != std::string::npos);
}
