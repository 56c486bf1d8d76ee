#include <catch2/catch.hpp>

#include <limits>

#include "motion_test_support.hpp"
#include "vireskill/motion/collision_world.hpp"

using namespace vireskill;
using namespace motion_test;

namespace {

CollisionWorldOptions options_with(std::optional<double> table = 0.0) {
  CollisionWorldOptions o;
  o.workspace = tabletop_workspace();
  o.table_height = table;
  return o;
}

CollisionWorld make_world(std::optional<double> table = 0.0) {
  auto w = CollisionWorld::create(options_with(table));
  REQUIRE(w.ok());
  return std::move(w).value();
}

// A minimal Environment: two objects, a scene cloud, holding one object.
class StaticEnvironment final : public Environment {
 public:
  Result<SceneInfo> reset(const Task&, std::uint64_t) override { return SceneInfo{object_names(), workspace()}; }
  std::vector<std::string> object_names() const override { return {"cup", "ghost", "block"}; }
  Aabb workspace() const override { return tabletop_workspace(); }
  Result<ObjectObservation> detect(std::string_view name) override {
    ObjectObservation o;
    o.name = std::string(name);
    if (name == "cup") o.aabb = {{0.5, 0.0, 0.0}, {0.56, 0.06, 0.1}};
    else if (name == "block") o.aabb = {{0.3, -0.3, 0.0}, {0.34, -0.26, 0.04}};
    else return make_error(ErrorCode::not_found, "ghost is not visible");
    return o;
  }
  PointCloud scene_points() override {
    PointCloud c;
    c.points = {{0.53, 0.03, 0.05}, {0.8, 0.3, 0.2}, {0.8, 0.3, 0.001}};
    return c;
  }
  EndEffectorState end_effector() const override {
    EndEffectorState e;
    e.pose = at(0.32, -0.28, 0.03);
    e.holding = "block";
    return e;
  }
  Result<FollowReport> follow(const Trajectory&, int) override { return FollowReport{}; }
  std::vector<Frame> frames() const override { return {}; }
  bool success() override { return false; }
};

}  // namespace

TEST_CASE("CollisionWorld rejects bad options and bad entities", "[motion][collision]") {
  CHECK(CollisionWorld::create({}).error().code == ErrorCode::invalid_argument);  // empty workspace
  auto bad_voxel = options_with();
  bad_voxel.voxel_size = 0.0;
  CHECK(CollisionWorld::create(bad_voxel).error().code == ErrorCode::invalid_argument);
  auto bad_margin = options_with();
  bad_margin.safety_margin = -1.0;
  CHECK(CollisionWorld::create(bad_margin).error().code == ErrorCode::invalid_argument);
  auto bad_table = options_with(std::numeric_limits<double>::infinity());
  CHECK(CollisionWorld::create(bad_table).error().code == ErrorCode::invalid_argument);
  auto bad_gripper = options_with();
  bad_gripper.gripper.finger_length = std::numeric_limits<double>::quiet_NaN();
  CHECK(CollisionWorld::create(bad_gripper).error().code == ErrorCode::invalid_argument);

  auto world = make_world();
  CHECK(world.add_box("", Aabb{{0, 0, 0}, {1, 1, 1}}).error().code == ErrorCode::invalid_argument);
  CHECK(world.add_box("inverted", Aabb{{1, 0, 0}, {0, 1, 1}}).error().code == ErrorCode::invalid_argument);
  CHECK(world.add_box("nan", Aabb{{std::nan(""), 0, 0}, {1, 1, 1}}).error().code == ErrorCode::invalid_argument);
  REQUIRE(world.add_box("box", Aabb{{0.4, 0, 0}, {0.5, 0.1, 0.1}}).ok());
  CHECK(world.add_box("box", Aabb{{0.6, 0, 0}, {0.7, 0.1, 0.1}}).error().code == ErrorCode::invalid_argument);
  CHECK(world.add_box("table", Aabb{{0.6, 0, 0}, {0.7, 0.1, 0.1}}).error().code == ErrorCode::invalid_argument);
  CHECK(world.remove("nope").error().code == ErrorCode::not_found);
  CHECK(world.allow_contact("nope").error().code == ErrorCode::not_found);
  CHECK(world.attach("nope", Pose{}).error().code == ErrorCode::not_found);
  CHECK(world.attach("table", Pose{}).error().code == ErrorCode::invalid_argument);
  CHECK(world.detach(Pose{}).error().code == ErrorCode::not_found);
}

TEST_CASE("CollisionWorld finds the gripper touching the table and named boxes", "[motion][collision]") {
  auto world = make_world();
  REQUIRE(world.add_box("red box", Aabb{{0.45, -0.05, 0.0}, {0.55, 0.05, 0.1}}).ok());
  CHECK(world.entity_names() == std::vector<std::string>{"table", "red box"});

  CHECK_FALSE(world.first_collision(at(0.2, 0.2, 0.2), 1.0));
  CHECK(world.first_collision(at(0.2, 0.2, 0.002), 1.0) == std::optional<std::string>("table"));  // within margin
  CHECK(world.first_collision(at(0.5, 0.0, 0.05), 1.0) == std::optional<std::string>("red box"));
  // Fingertips 4 mm above the box top are inside the 5 mm safety margin.
  CHECK(world.first_collision(at(0.5, 0.0, 0.104), 1.0) == std::optional<std::string>("red box"));
  CHECK_FALSE(world.first_collision(at(0.5, 0.0, 0.12), 1.0));

  // Open fingers straddle a narrow box; closed fingers hit it.
  REQUIRE(world.add_box("pen", Aabb{{0.19, 0.29, 0.0}, {0.21, 0.31, 0.18}}).ok());
  const Pose over_pen = at(0.2, 0.3, 0.15);
  CHECK_FALSE(world.first_collision(over_pen, 1.0));
  CHECK(world.first_collision(over_pen, 0.0) == std::optional<std::string>("pen"));
  CHECK(world.first_collision(over_pen, 0.0, 1.0) == std::optional<std::string>("pen"));  // sweep covers closed

  Pose broken = at(0.2, 0.2, 0.2);
  broken.position.y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(world.first_collision(broken, 1.0) == std::optional<std::string>(CollisionWorld::invalid_pose_name));
  CHECK(world.first_collision_on_segment(at(0.2, 0.2, 0.2), broken, 1.0, 1.0)->object ==
        CollisionWorld::invalid_pose_name);
  CHECK_FALSE(world.is_segment_free(broken, at(0.2, 0.2, 0.2), 1.0, 1.0));
  REQUIRE(world.remove("red box").ok());
  CHECK_FALSE(world.first_collision(at(0.5, 0.0, 0.05), 1.0));
  CHECK_FALSE(world.contains("red box"));
}

TEST_CASE("CollisionWorld adds an object with a handle as its body and what stands out of its face",
          "[motion][collision]") {
  // A drawer front facing +x at x = 0.5 (20 cm wide, 6 cm high, 10 cm above
  // the table), its 8 cm bar standing 3 cm out of it at mid-height.
  ObjectObservation drawer;
  drawer.name = "drawer";
  drawer.normal = Eigen::Vector3d(0.9, 0.1, 0.4).normalized();
  for (int j = 0; j <= 40; ++j)
    for (int k = 0; k <= 12; ++k) drawer.points.points.emplace_back(0.5, -0.1 + 0.005 * j, 0.1 + 0.005 * k);
  for (int j = 0; j <= 16; ++j)
    for (double d = 0.015; d <= 0.03 + 1e-9; d += 0.0025) drawer.points.points.emplace_back(0.5 + d, -0.04 + 0.005 * j, 0.13);
  drawer.aabb = Aabb::of(drawer.points.points);
  auto world = make_world();
  REQUIRE(world.add_object(drawer).ok());
  CHECK(world.entity_names() == std::vector<std::string>{"table", "drawer"});
  // Fingertips 2 cm in front of the face, beside the bar: free (inside the
  // object's whole box, which reaches out to the bar).
  CHECK_FALSE(world.first_collision(at(0.52, 0.08, 0.14), 0.0));
  CHECK(drawer.aabb.contains(Eigen::Vector3d(0.52, 0.08, 0.14)));
  CHECK(world.first_collision(at(0.52, 0.0, 0.128), 0.0) == std::optional<std::string>("drawer"));  // on the bar
  CHECK(world.first_collision(at(0.49, 0.08, 0.16), 0.0) == std::optional<std::string>("drawer"));  // the face

  // Without a handle the object is its box.
  ObjectObservation box = drawer;
  box.name = "box";
  box.points.points.clear();
  auto plain = make_world();
  REQUIRE(plain.add_object(box).ok());
  CHECK(plain.first_collision(at(0.52, 0.08, 0.14), 0.0) == std::optional<std::string>("box"));
}

TEST_CASE("CollisionWorld allowed contacts are skipped until disallowed", "[motion][collision]") {
  auto world = make_world();
  REQUIRE(world.add_box("cup", Aabb{{0.45, -0.05, 0.0}, {0.55, 0.05, 0.1}}).ok());
  const Pose inside = at(0.5, 0.0, 0.05);
  REQUIRE(world.first_collision(inside, 1.0) == std::optional<std::string>("cup"));
  REQUIRE(world.allow_contact("cup").ok());
  CHECK(world.allowed_contacts() == std::vector<std::string>{"cup"});
  CHECK_FALSE(world.first_collision(inside, 1.0));
  CHECK(world.first_collision(at(0.5, 0.0, 0.001), 1.0) == std::optional<std::string>("table"));
  REQUIRE(world.allow_contact("table").ok());
  CHECK_FALSE(world.first_collision(at(0.5, 0.0, 0.001), 1.0));
  world.disallow_contact("cup");
  CHECK(world.first_collision(inside, 1.0) == std::optional<std::string>("cup"));
  world.clear_allowed_contacts();
  CHECK(world.allowed_contacts().empty());
}

TEST_CASE("CollisionWorld segment checks catch walls thinner than the sampling step", "[motion][collision]") {
  auto world = make_world();
  // 1 mm wall, far thinner than the gripper: only dense sampling with the
  // margin guarantee can catch it.
  REQUIRE(world.add_box("sheet", Aabb{{0.5, -0.4, 0.0}, {0.501, 0.4, 0.5}}).ok());
  const Pose a = at(0.2, 0.0, 0.2), b = at(0.8, 0.0, 0.2);
  REQUIRE_FALSE(world.first_collision(a, 1.0));
  REQUIRE_FALSE(world.first_collision(b, 1.0));
  const auto hit = world.first_collision_on_segment(a, b, 1.0, 1.0);
  REQUIRE(hit);
  CHECK(hit->object == "sheet");
  CHECK(hit->fraction > 0.0);
  CHECK(hit->fraction < 1.0);
  CHECK(world.segment_samples(a, b) >= 0.6 / 0.0025);  // plan: points move <= m/2 between samples
  CHECK(world.segment_samples(a, b, SegmentCheck::verify) >= 0.6 / 0.002);
  CHECK(world.first_collision_on_segment(a, b, 1.0, 1.0, SegmentCheck::verify));
  // A pure rotation also moves the fingers: its samples depend on the reach radius.
  Pose turned = a;
  turned.orientation = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ());
  CHECK(world.segment_samples(a, turned) > 10);
  CHECK_FALSE(world.first_collision_on_segment(a, at(0.45, 0.0, 0.2), 1.0, 1.0));
  CHECK_FALSE(world.is_segment_free(a, b, 1.0, 1.0));
  CHECK_FALSE(world.is_segment_free(a, b, 1.0, 1.0, SegmentCheck::verify));
  CHECK(world.is_segment_free(a, at(0.45, 0.0, 0.2), 1.0, 1.0));
}

TEST_CASE("CollisionWorld voxelises clouds and drops table, object and invalid points", "[motion][collision]") {
  auto world = make_world();
  REQUIRE(world.add_box("cup", Aabb{{0.45, -0.05, 0.0}, {0.55, 0.05, 0.1}}).ok());
  PointCloud cloud;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cloud.points = {{0.5, 0.0, 0.05},   {0.505, 0.0, 0.05},  // inside the cup
                  {0.2, 0.2, 0.005},                        // on the table
                  {nan, 0.0, 0.1},    {1e9, 0.0, 0.1},      // unusable
                  {0.301, 0.301, 0.101}, {0.302, 0.302, 0.102},  // one voxel
                  {0.351, 0.301, 0.101},                    // another voxel
                  {0.311, 0.301, 0.101}};                   // next to the first: merged into one box
  auto stats = world.add_point_cloud("scene", cloud);
  REQUIRE(stats.ok());
  CHECK(stats->voxels == 3);
  CHECK(stats->boxes == 2);
  CHECK(stats->dropped_in_objects == 2);
  CHECK(stats->dropped_table == 1);
  CHECK(stats->dropped_non_finite == 2);
  CHECK(world.first_collision(at(0.305, 0.305, 0.06), 1.0) == std::optional<std::string>("scene"));
  CHECK_FALSE(world.first_collision(at(0.2, -0.3, 0.2), 1.0));
  // The merged run (x 0.30 .. 0.32) is hit from its far end as well.
  CHECK(world.first_collision(at(0.318, 0.305, 0.06), 1.0) == std::optional<std::string>("scene"));
  CHECK(world.attach("scene", Pose{}).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("CollisionWorld held objects move with the gripper and are checked", "[motion][collision]") {
  auto world = make_world();
  // A long bar hanging below the fingertips once grasped.
  REQUIRE(world.add_box("bar", Aabb{{0.19, -0.01, 0.01}, {0.21, 0.01, 0.2}}).ok());
  REQUIRE(world.add_box("shelf", Aabb{{0.5, -0.2, 0.0}, {0.6, 0.2, 0.1}}).ok());
  const Pose grasp = at(0.2, 0.0, 0.15);
  REQUIRE(world.allow_contact("bar").ok());
  REQUIRE(world.attach("bar", grasp).ok());
  CHECK(world.held() == std::optional<std::string>("bar"));
  CHECK(world.attach("shelf", grasp).error().code == ErrorCode::invalid_argument);  // already holding
  // Fingertips at 0.23 clear the 0.1 m shelf, but the bar reaches 0.14 m lower.
  const Pose above_shelf = at(0.55, 0.0, 0.23);
  CHECK(world.first_collision(above_shelf, 0.0) == std::optional<std::string>("shelf"));
  CHECK_FALSE(world.first_collision(at(0.55, 0.0, 0.4), 0.0));
  // Held objects also follow rotation: turned 90 deg about x, the bar points
  // along +y, into a wall that the upright bar misses.
  world.disallow_contact("bar");
  REQUIRE(world.add_box("wall", Aabb{{0.5, 0.13, 0.25}, {0.6, 0.15, 0.35}}).ok());
  Pose tilted = at(0.55, 0.0, 0.30);
  CHECK_FALSE(world.first_collision(tilted, 0.0));
  tilted.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
  CHECK(world.first_collision(tilted, 0.0) == std::optional<std::string>("wall"));
  REQUIRE(world.remove("wall").ok());

  REQUIRE(world.detach(at(0.8, 0.0, 0.3)).ok());
  CHECK_FALSE(world.held());
  CHECK_FALSE(world.first_collision(above_shelf, 0.0));
  CHECK(world.first_collision(at(0.8, 0.0, 0.2), 1.0) == std::optional<std::string>("bar"));  // where it was put down
}

TEST_CASE("CollisionWorld builds from an Environment", "[motion][collision]") {
  StaticEnvironment env;
  auto world = CollisionWorld::from_environment(env, options_with(0.0));
  REQUIRE(world.ok());
  CHECK(world->contains("cup"));
  CHECK_FALSE(world->contains("ghost"));      // failed detection is skipped
  CHECK(world->held() == std::optional<std::string>("block"));
  CHECK(world->contains("scene"));              // only the free-standing point became a voxel
  CHECK(world->first_collision(at(0.8, 0.3, 0.15), 1.0) == std::optional<std::string>("scene"));
}
