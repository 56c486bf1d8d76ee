// Offscreen rendering, recorded frames and camera-based perception.
#include <set>
#include <thread>

#include "sim_fixtures.hpp"
#include "solutions.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

std::array<int, 3> pixel(const Frame& f, const Eigen::Vector2d& uv) {
  const int c = static_cast<int>(uv.x()), r = static_cast<int>(uv.y());
  const std::size_t i = (static_cast<std::size_t>(r) * f.width + c) * 3;
  return {f.rgb[i], f.rgb[i + 1], f.rgb[i + 2]};
}

}  // namespace

TEST_CASE("frames: recorded at the configured rate - tagged with the plan step - non-trivial", "[sim][camera]") {
  for (int size : {256, 128}) {
    auto env = testing::make_env(true, 10.0, size);
    const auto def = testing::builtin("object/red_block_in_basket");
    REQUIRE(env->reset(def, 3).ok());
    CHECK(env->frame_count() == 0);
    scripted::Script s(*env);
    REQUIRE(s.pick("red block"));  // plan step 0
    const auto frames = env->frames();
    REQUIRE(frames.size() == env->frame_count());
    // 10 Hz of simulated time, first frame at t = 0.
    CHECK(std::abs(static_cast<double>(frames.size()) - (env->sim_time() * 10.0 + 1)) <= 1.0);
    for (const auto& f : frames) {
      REQUIRE(f.well_formed());
      CHECK(f.width == size);
      CHECK(f.height == size);
      CHECK(f.step_index == 0);
    }
    for (std::size_t i = 1; i < frames.size(); ++i) CHECK(frames[i].timestamp > frames[i - 1].timestamp);
    // Not blank: many distinct colours.
    std::set<int> colours;
    for (std::size_t i = 0; i < frames[0].rgb.size(); i += 3)
      colours.insert(frames[0].rgb[i] << 16 | frames[0].rgb[i + 1] << 8 | frames[0].rgb[i + 2]);
    CHECK(colours.size() > 50);
    // The next plan step's frames carry its index.
    Trajectory t;
    t.waypoints = {scripted::wp({0.1, 0.0, 0.3}, 0)};
    REQUIRE(env->follow(t, 1).ok());
    CHECK(env->frames().back().step_index == 1);
  }
}

TEST_CASE("render: the target object's pixels are where the camera model projects it", "[sim][camera]") {
  auto env = testing::make_env(true);
  REQUIRE(env->reset(testing::builtin("object/red_block_in_basket"), 5).ok());
  auto view = env->render("front");
  REQUIRE(view.ok());
  auto cam = env->camera("front");
  REQUIRE(cam.ok());
  const auto st = *env->state();
  const auto names = env->object_names();
  for (const std::string name : {"red block", "green can", "basket"}) {
    INFO(name);
    const auto* o = st.find(name);
    REQUIRE(o);
    // The top centre of the object is visible from the front camera.
    const Eigen::Vector3d top(o->aabb.center().x(), o->aabb.center().y(),
                              name == "basket" ? o->aabb.min.z() + 0.006 : o->aabb.max.z() - 0.002);
    auto uv = cam->project(top);
    REQUIRE(uv.has_value());
    REQUIRE(uv->x() >= 0);
    REQUIRE(uv->x() < view->color.width);
    REQUIRE(uv->y() >= 0);
    REQUIRE(uv->y() < view->color.height);
    const std::size_t idx = static_cast<std::size_t>(uv->y()) * view->color.width + static_cast<std::size_t>(uv->x());
    const int expected = static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
    CHECK(view->item[idx] == expected);
    // Depth agrees with the distance along the optical axis (the basket's floor may hide behind its wall).
    const double axial = -(cam->rotation.transpose() * (top - cam->position)).z();
    if (name != "basket") CHECK(std::abs(view->depth[idx] - axial) < 0.02);
  }
  // The red block looks red.
  const auto* block = st.find("red block");
  auto uv = cam->project({block->aabb.center().x(), block->aabb.center().y(), block->aabb.max.z() - 0.002});
  const auto rgb = pixel(view->color, *uv);
  CHECK(rgb[0] > rgb[1] + 40);
  CHECK(rgb[0] > rgb[2] + 40);
  CHECK(env->render("no_such_camera").error().code == ErrorCode::not_found);
}

TEST_CASE("detect: camera point clouds lie on the object's true geometry", "[sim][perception]") {
  auto env = testing::make_env(true);
  REQUIRE(env->reset(testing::builtin("goal/bowl_on_plate"), 2).ok());
  const auto st = *env->state();
  for (const std::string name : {"black bowl", "plate", "red bottle", "cabinet"}) {
    INFO(name);
    auto obs = env->detect(name);
    REQUIRE(obs.ok());
    const auto truth = st.find(name)->aabb;
    REQUIRE(obs->points.size() > 30);
    REQUIRE(obs->points.normals.size() == obs->points.size());
    std::size_t inside = 0;
    for (const auto& p : obs->points.points) inside += truth.contains(p, 0.006) ? 1 : 0;
    CHECK(static_cast<double>(inside) / obs->points.size() > 0.98);
    CHECK(truth.contains(obs->position, 0.01));
    CHECK(std::abs(obs->normal.norm() - 1.0) < 1e-6);
    // The observed box is within the true one and covers most of its footprint.
    CHECK(obs->aabb.extent().x() > 0.5 * truth.extent().x());
    CHECK(obs->aabb.extent().y() > 0.5 * truth.extent().y());
  }
  // A flat plate seen from above: its dominant normal points up.
  CHECK(env->detect("plate")->normal.z() > 0.8);
  // Ground truth mode gives points too, on the same geometry.
  MujocoEnvironmentOptions o;
  o.ground_truth_perception = true;
  o.frame_rate_hz = 0;
  auto gt_env = MujocoEnvironment::create(o);
  REQUIRE(gt_env.ok());
  REQUIRE((*gt_env)->reset(testing::builtin("goal/bowl_on_plate"), 2).ok());
  auto gt = (*gt_env)->detect("black bowl");
  REQUIRE(gt.ok());
  CHECK(st.find("black bowl")->aabb.contains(gt->position, 0.005));
  // scene_points: the table and objects, not the gripper, in the workspace.
  const auto cloud = env->scene_points();
  REQUIRE(cloud.size() > 500);
  const auto bowl = st.find("black bowl")->aabb;
  std::size_t near_bowl = 0, above_gripper = 0;
  const auto ee = env->end_effector().pose.position;
  for (const auto& p : cloud.points) {
    near_bowl += bowl.contains(p, 0.005) ? 1 : 0;
    above_gripper += (p - ee).norm() < 0.03 ? 1 : 0;
  }
  CHECK(near_bowl > 20);
  CHECK(above_gripper == 0);
}

TEST_CASE("detect: perception follows every change of the world, and repeats in one state", "[sim][perception]") {
  auto env = testing::make_env(true);
  REQUIRE(env->reset(testing::builtin("object/red_block_in_basket"), 1).ok());
  const auto before = env->detect("red block");
  REQUIRE(before.ok());
  // Same state: the same observation (served from the shared renders).
  const auto again = env->detect("red block");
  REQUIRE(again.ok());
  CHECK(again->points.points == before->points.points);
  CHECK(env->scene_points().size() > 500);

  // Moved by hand: the next detect sees the new pose, not the cached one.
  Pose moved;
  moved.position = before->position + Eigen::Vector3d(0.0, -0.08, 0.0);
  moved.position.z() = env->state()->find("red block")->aabb.extent().z() / 2 + 0.001;
  REQUIRE(env->set_object_pose("red block", moved).ok());
  const auto after_move = env->detect("red block");
  REQUIRE(after_move.ok());
  CHECK((after_move->position - before->position).y() < -0.06);

  // Physics steps invalidate too: dropped from 10 cm, the block is seen lower after a second.
  moved.position.z() += 0.10;
  REQUIRE(env->set_object_pose("red block", moved).ok());
  const double high = env->detect("red block")->position.z();
  REQUIRE(env->idle(1.0).ok());
  CHECK(env->detect("red block")->position.z() < high - 0.08);

  // A new episode: the renders of the old one are never served.
  REQUIRE(env->reset(testing::builtin("object/red_block_in_basket"), 2).ok());
  const auto next_episode = env->detect("red block");
  REQUIRE(next_episode.ok());
  CHECK(next_episode->points.points != before->points.points);
}

TEST_CASE("environments on two threads render independently", "[sim][camera]") {
  std::vector<std::size_t> counts(2, 0);
  std::vector<std::thread> workers;
  for (int w = 0; w < 2; ++w)
    workers.emplace_back([&counts, w] {
      MujocoEnvironmentOptions o;
      o.image_width = o.image_height = 128;
      auto env = MujocoEnvironment::create(o);
      if (!env) return;
      if (!(*env)->reset(testing::builtin("rlbench/push_button"), static_cast<std::uint64_t>(w)).ok()) return;
      Trajectory t;
      t.waypoints = {scripted::wp({0.1, 0.1, 0.3}, 0)};
      if ((*env)->follow(t, 0).ok()) counts[static_cast<std::size_t>(w)] = (*env)->frame_count();
    });
  for (auto& t : workers) t.join();
  CHECK(counts[0] > 0);
  CHECK(counts[1] > 0);
}

TEST_CASE("frames: the optional wrist camera doubles the recorded frames", "[sim][camera]") {
  MujocoEnvironmentOptions o;
  o.image_width = o.image_height = 128;
  o.frame_rate_hz = 10.0;
  o.wrist_camera = true;
  auto env = MujocoEnvironment::create(o);
  REQUIRE(env.ok());
  REQUIRE((*env)->reset(testing::builtin("object/red_block_in_basket"), 0).ok());
  Trajectory t;
  t.waypoints = {scripted::wp({0.05, 0.0, 0.2}, 1)};
  REQUIRE((*env)->follow(t, 0).ok());
  const auto frames = (*env)->frames();
  REQUIRE(frames.size() >= 4);
  CHECK(frames.size() % 2 == 0);
  // Front and wrist frames alternate and differ (different viewpoints).
  CHECK(frames[0].timestamp == frames[1].timestamp);
  CHECK(frames[0].rgb != frames[1].rgb);
  // Without rendering there are no frames, and perception falls back to ground truth.
  MujocoEnvironmentOptions off;
  off.rendering = false;
  auto headless = MujocoEnvironment::create(off);
  REQUIRE(headless.ok());
  REQUIRE((*headless)->reset(testing::builtin("object/red_block_in_basket"), 0).ok());
  REQUIRE((*headless)->follow(t, 0).ok());
  CHECK((*headless)->frame_count() == 0);
  CHECK((*headless)->render("front").error().code == ErrorCode::unsupported);
  CHECK((*headless)->detect("red block").ok());
}
