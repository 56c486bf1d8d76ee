// Property test: over many random tabletop scenes, every path the planner
// returns is collision-free under an independent dense check (SAT, not FCL),
// stays in the workspace, and, once timed, passes the safety envelope.

#include <catch2/catch.hpp>

#include <random>

#include "motion_test_support.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

using namespace vireskill;
using namespace motion_test;

namespace {

// A pose with x in [x_lo, x_hi] and z low enough that boxes are in the way.
Pose random_pose(std::mt19937& rng, const Aabb& ws, double x_lo, double x_hi, bool tilt) {
  std::uniform_real_distribution<double> ux(x_lo, x_hi), uy(ws.min.y(), ws.max.y()), uz(0.03, 0.3),
      angle(-M_PI, M_PI), small(-0.5, 0.5);
  Pose p = at(ux(rng), uy(rng), uz(rng));
  p.orientation = Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ());
  if (tilt) p.orientation = p.orientation * Eigen::AngleAxisd(small(rng), Eigen::Vector3d::UnitX());
  return p;
}

}  // namespace

// The independent check is plain Eigen code: unoptimised (the asan preset is
// -O0) it takes ~4 s a scene, so sanitizer builds check the first 24 scenes.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kPropertyScenes = 24;
#else
constexpr int kPropertyScenes = 80;
#endif

TEST_CASE("Planned paths are collision-free under an independent dense check", "[motion][property]") {
  const Aabb ws = tabletop_workspace();
  std::mt19937 rng(20261214);  // fixed: the test is deterministic
  // Boxes in the middle band, start on one side and goal on the other.
  std::uniform_real_distribution<double> cx(0.35, 0.65), cy(-0.35, 0.35), half(0.02, 0.1), height(0.1, 0.4);
  std::uniform_int_distribution<int> box_count(1, 4), coin(0, 1);

  int scenes = 0, solved = 0, detours = 0;
  for (int scene = 0; scene < kPropertyScenes; ++scene) {
    CollisionWorldOptions o;
    o.workspace = ws;
    o.table_height = 0.0;
    auto world = CollisionWorld::create(o);
    REQUIRE(world.ok());
    std::vector<Box> obstacles{box_of(Aabb{{-2, -2, -1}, {3, 3, 0.0}})};
    const int n = box_count(rng);
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d c{cx(rng), cy(rng), 0.0};
      const Eigen::Vector3d h{half(rng), half(rng), 0.0};
      const Aabb b{c - h, c + h + Eigen::Vector3d(0, 0, height(rng))};
      REQUIRE(world->add_box("box " + std::to_string(k), b).ok());
      obstacles.push_back(box_of(b));
    }
    const bool tilt = scene % 3 == 0;  // a third of the queries need full SE(3)
    Trajectory query;
    const int count = 2 + scene % 2;
    for (int k = 0; k < count; ++k) {
      const bool near_side = (k % 2 == 0) == (scene % 4 < 2);
      Waypoint w;
      do w.pose = near_side ? random_pose(rng, ws, 0.0, 0.3, tilt) : random_pose(rng, ws, 0.7, 1.0, tilt);
      while (world->first_collision(w.pose, 0.0, 1.0));
      w.gripper = coin(rng);
      query.waypoints.push_back(w);
    }
    MotionPlannerOptions po;
    po.seed = static_cast<std::uint64_t>(scene);
    po.time_budget = 10.0;  // generous: sanitizer builds are slow; solvable scenes stop early
    auto planner = MotionPlanner::create(*world, po);
    REQUIRE(planner.ok());
    auto path = planner->plan(query);
    ++scenes;
    INFO("scene " << scene);
    if (!path.ok()) {
      // The only acceptable failure is "no path" with the blocker named.
      CHECK(path.error().code == ErrorCode::no_path);
      CHECK(path.error().message.find("'box ") != std::string::npos);
      continue;
    }
    ++solved;
    if (path->size() > query.size()) ++detours;
    CHECK(keeps_waypoints_in_order(query, *path));
    for (const auto& w : path->waypoints) CHECK(ws.contains(w.pose.position));
    CHECK(first_colliding_segment(o.gripper, *path, obstacles) == -1);

    auto timed = time_parametrise(*path);
    REQUIRE(timed.ok());
    CHECK(first_colliding_segment(o.gripper, *timed, obstacles) == -1);
    SafetyEnvelopeConfig ec;
    ec.workspace = ws;
    ec.table_height = 0.0;
    auto envelope = SafetyEnvelope::create(ec, &world.value());
    REQUIRE(envelope.ok());
    const auto v = envelope->first_violation(*timed);
    if (v) FAIL_CHECK("envelope: " << v->rule << " at " << v->waypoint << " of " << timed->size() << ": " << v->detail);
  }
  WARN("solved " << solved << " of " << scenes << " scenes, " << detours << " with detours");
  // A broken planner that always fails would pass the checks above vacuously.
  CHECK(solved >= scenes * 9 / 10);
  CHECK(detours >= scenes / 4);  // and the scenes really make it plan around things
}
