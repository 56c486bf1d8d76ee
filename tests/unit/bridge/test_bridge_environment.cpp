// BridgeEnvironment over a scripted RobotLink: perception lifted from
// synthetic RGB-D images with known geometry (an independent projection
// checks it), parts counted with their owner, stale data refused, tool paths
// and joint trajectories (checked by forward kinematics) with the gripper
// acting where the MuJoCo world acts, controller errors and stalls.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>

#include "vireskill/bridge/bridge_environment.hpp"
#include "vireskill/motion/arm_planner.hpp"

using namespace vireskill;
using namespace vireskill::bridge;

namespace {

// A camera 1 m above the table looking straight down: optical x = world +y,
// optical y = world +x, optical z = world -z.
constexpr int kW = 40, kH = 30;
constexpr double kF = 40.0;

Pose camera_pose() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, 1, 0);
  r.col(1) = Eigen::Vector3d(1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return Pose{Eigen::Vector3d(0, 0, 1.0), Eigen::Quaterniond(r)};
}

// Where a world point lands (row, col), written from the geometry above.
std::pair<double, double> project(const Eigen::Vector3d& p) {
  const double depth = 1.0 - p.z();
  const double col = kF * p.y() / depth + 0.5 * (kW - 1);
  const double row = kF * p.x() / depth + 0.5 * (kH - 1);
  return {row, col};
}

/// The table at z = 0, a 10 cm tall block under rows 10-14 x cols 20-24, a
/// drawer (part of "cabinet") under rows 20-22 x cols 5-8 at 5 cm, the robot
/// under rows 0-2.
CameraImage scene_image(double stamp) {
  CameraImage im;
  im.camera = "front";
  im.stamp = stamp;
  im.width = kW;
  im.height = kH;
  im.rgb.assign(im.pixels() * 3, 128);
  im.depth_mm.assign(im.pixels(), 1000);
  im.segments.assign(im.pixels(), 0);
  im.labels = {"block", "top drawer", "robot", "cabinet"};
  im.part_of = {{"top drawer", "cabinet"}};
  im.intrinsics = {kF, kF, 0.5 * (kW - 1), 0.5 * (kH - 1)};
  im.optical_pose = camera_pose();
  auto paint = [&](int r0, int r1, int c0, int c1, std::uint8_t seg, std::uint16_t depth) {
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        im.segments[static_cast<std::size_t>(r * kW + c)] = seg;
        im.depth_mm[static_cast<std::size_t>(r * kW + c)] = depth;
      }
  };
  paint(10, 14, 20, 24, 1, 900);
  paint(20, 22, 5, 8, 2, 950);
  paint(0, 2, 0, kW - 1, 3, 500);
  return im;
}

struct ScriptedLink final : RobotLink {
  double clock = 100.0;
  double image_stamp = 100.0;
  RobotState state;
  std::vector<JointTrajectoryGoal> joint_goals;
  std::vector<ToolPathGoal> tool_goals;
  std::vector<std::pair<std::size_t, double>> gripper_calls;  // (motions so far, opening)
  std::optional<Error> controller_error;
  bool stall = false;
  std::shared_ptr<const RobotModel> arm;
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();

  Result<SceneInfo> reset_scene(const Task&, std::uint64_t) override { return SceneInfo{}; }
  Result<std::vector<CameraImage>> cameras(double max_age) override {
    if (clock - image_stamp > max_age)
      return make_error(ErrorCode::environment_error, "camera 'front': newest image is " + std::to_string(clock - image_stamp) + " s old");
    return std::vector<CameraImage>{scene_image(image_stamp)};
  }
  Result<RobotState> robot(double) override {
    state.stamp = clock;
    return state;
  }
  Result<MotionOutcome> follow_joints(const JointTrajectoryGoal& goal, double) override {
    if (controller_error) return *controller_error;
    joint_goals.push_back(goal);
    const auto& last = goal.positions.back();
    state.joint_positions = last;
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(last.data(), static_cast<Eigen::Index>(last.size()));
    state.tool = tool_for_model_tcp(arm->forward(q), mount);
    return MotionOutcome{};
  }
  Result<MotionOutcome> follow_tool(const ToolPathGoal& goal, double) override {
    if (controller_error) return *controller_error;
    tool_goals.push_back(goal);
    state.tool = goal.poses.back();
    if (stall) state.tool.position.z() += 0.05;
    return MotionOutcome{};
  }
  Result<MotionOutcome> set_gripper(double opening, double) override {
    gripper_calls.emplace_back(tool_goals.size() + joint_goals.size(), opening);
    state.gripper_opening = opening;
    return MotionOutcome{};
  }
  Result<bool> goal_reached(const Task&) override { return true; }
  double now() const override { return clock; }
};

BridgeOptions options_with_block() {
  BridgeOptions o;
  o.object_names = {"block", "cabinet", "top drawer"};
  o.workspace = Aabb{Eigen::Vector3d(-0.5, -0.5, -0.02), Eigen::Vector3d(0.5, 0.5, 0.6)};
  return o;
}

Waypoint waypoint(double x, double y, double z, double gripper) {
  Waypoint w;
  w.pose.position = {x, y, z};
  w.gripper = gripper;
  return w;
}

}  // namespace

TEST_CASE("bridge: a camera pixel lifts to the world point that projects onto it", "[bridge]") {
  const CameraImage im = scene_image(0.0);
  const Eigen::Vector3d p = lift_pixel(im, 12, 22, 0.9);
  const auto [row, col] = project(p);
  CHECK(row == Approx(12).margin(1e-9));
  CHECK(col == Approx(22).margin(1e-9));
  CHECK(p.z() == Approx(0.1));
}

TEST_CASE("bridge: detect() gives an object's points, box and upward normal from depth and masks", "[bridge]") {
  auto link = std::make_shared<ScriptedLink>();
  auto env = BridgeEnvironment::create(link, options_with_block());
  REQUIRE(env);
  REQUIRE((*env)->reset(Task{}, 1));
  auto block = (*env)->detect("block");
  REQUIRE(block);
  CHECK(block->points.size() == 25);
  CHECK(block->aabb.min.z() == Approx(0.1));
  CHECK(block->aabb.max.z() == Approx(0.1));
  CHECK(block->normal.z() > 0.99);
  // The block's pixels span rows 10-14, cols 20-24 at 0.9 m depth.
  CHECK(block->aabb.min.x() == Approx((10 - 0.5 * (kH - 1)) * 0.9 / kF));
  CHECK(block->aabb.max.y() == Approx((24 - 0.5 * (kW - 1)) * 0.9 / kF));

  SECTION("a part's pixels count for what carries it, not the other way") {
    auto cabinet = (*env)->detect("cabinet");
    REQUIRE(cabinet);
    CHECK(cabinet->points.size() == 12);
    auto drawer = (*env)->detect("top drawer");
    REQUIRE(drawer);
    CHECK(drawer->points.size() == 12);
  }
  SECTION("unknown names and unseen objects are not_found") {
    CHECK((*env)->detect("mug").error().code == ErrorCode::not_found);
  }
  SECTION("scene points leave out the robot, one per centimetre voxel") {
    const PointCloud scene = (*env)->scene_points();
    REQUIRE(!scene.empty());
    for (const auto& p : scene.points) CHECK(p.z() < 0.2);  // the robot stands at 0.5 m
    bool has_block = false;
    for (const auto& p : scene.points) has_block |= std::abs(p.z() - 0.1) < 1e-6;
    CHECK(has_block);
  }
}

TEST_CASE("bridge: stale camera images are refused, naming the camera", "[bridge]") {
  auto link = std::make_shared<ScriptedLink>();
  auto env = BridgeEnvironment::create(link, options_with_block());
  REQUIRE(env);
  REQUIRE((*env)->reset(Task{}, 1));
  link->clock += 2.0;  // no new images for 2 s
  auto block = (*env)->detect("block");
  REQUIRE(!block);
  CHECK(block.error().code == ErrorCode::environment_error);
  CHECK(block.error().message.find("front") != std::string::npos);
  CHECK((*env)->scene_points().empty());
}

TEST_CASE("bridge: a tool path goes out in runs that end where the gripper acts", "[bridge]") {
  auto link = std::make_shared<ScriptedLink>();
  link->state.tool.position = {0.0, 0.0, 0.3};
  auto env = BridgeEnvironment::create(link, options_with_block());
  REQUIRE(env);
  REQUIRE((*env)->reset(Task{}, 1));
  Trajectory t;
  t.waypoints = {waypoint(0.0, 0.0, 0.25, 1.0), waypoint(0.0, 0.0, 0.15, 1.0), waypoint(0.0, 0.0, 0.12, 0.0),
                 waypoint(0.0, 0.0, 0.3, 0.0)};
  t.waypoints[1].speed_scale = 0.5;
  auto report = (*env)->follow(t, 3);
  REQUIRE(report);
  CHECK(report->completed);
  CHECK(report->outcomes == std::vector<WaypointOutcome>(4, WaypointOutcome::reached));
  // After a reset the gripper's command is unknown: the first waypoint's is
  // sent there; the close acts at waypoint 2, after the run that reaches it.
  REQUIRE(link->tool_goals.size() == 3);
  CHECK(link->tool_goals[0].poses.size() == 1);
  CHECK(link->tool_goals[1].poses.size() == 2);
  CHECK(link->tool_goals[2].poses.size() == 1);
  REQUIRE(link->gripper_calls.size() == 2);
  CHECK(link->gripper_calls[0] == std::pair<std::size_t, double>{1, 1.0});
  CHECK(link->gripper_calls[1] == std::pair<std::size_t, double>{2, 0.0});
  // 10 cm at half of 0.35 m/s.
  CHECK(link->tool_goals[1].time_from_start[0] == Approx(0.10 / (0.35 * 0.5)));
  // Frames where the motion starts and ends, tagged with the step.
  REQUIRE((*env)->frame_count() == 2);
  CHECK((*env)->frames()[1].step_index == 3);
  CHECK((*env)->frames()[1].has_perception());

  SECTION("a controller that leaves the tool short is a stall") {
    link->stall = true;
    Trajectory up;
    up.waypoints = {waypoint(0.0, 0.1, 0.3, 0.0)};
    auto stalled = (*env)->follow(up, 4);
    REQUIRE(stalled);
    CHECK(stalled->outcomes == std::vector<WaypointOutcome>{WaypointOutcome::stalled});
  }
  SECTION("a controller's failure is the rollout's error") {
    link->controller_error = Error{ErrorCode::environment_error, "controller did not answer within 10 s"};
    auto failed = (*env)->follow(t, 4);
    REQUIRE(!failed);
    CHECK(failed.error().message.find("did not answer") != std::string::npos);
  }
  SECTION("waypoints outside the workspace or malformed are refused before anything moves") {
    const std::size_t before = link->tool_goals.size();
    Trajectory far;
    far.waypoints = {waypoint(0.9, 0.0, 0.2, 1.0)};
    CHECK((*env)->follow(far, 5).error().code == ErrorCode::out_of_workspace);
    far.waypoints = {waypoint(0.0, 0.0, 0.2, 1.5)};
    CHECK((*env)->follow(far, 5).error().code == ErrorCode::invalid_argument);
    CHECK(link->tool_goals.size() == before);
  }
}

TEST_CASE("bridge: with an arm model each run is a joint trajectory that reaches the waypoints", "[bridge]") {
  auto link = std::make_shared<ScriptedLink>();
  link->arm = std::make_shared<const RobotModel>(RobotModel::panda());
  Pose base;
  base.position = {-0.5, 0.0, 0.0};
  link->mount.translation() = base.position;
  const Eigen::VectorXd home = link->arm->home();
  link->state.joint_names = link->arm->joint_names();
  link->state.joint_names.push_back("finger_joint");  // a controller may report more joints
  link->state.joint_positions.assign(home.data(), home.data() + home.size());
  link->state.joint_positions.push_back(0.04);
  link->state.tool = tool_for_model_tcp(link->arm->forward(home), link->mount);

  BridgeOptions o = options_with_block();
  o.arm = link->arm;
  o.arm_base = base;
  auto env = BridgeEnvironment::create(link, o);
  REQUIRE(env);
  REQUIRE((*env)->reset(Task{}, 1));
  auto reading = (*env)->arm_reading();
  REQUIRE(reading);
  CHECK(reading->joints.size() == 7);

  const Pose start = link->state.tool;
  Trajectory t;
  Waypoint a = waypoint(start.position.x() + 0.05, start.position.y() - 0.05, start.position.z() - 0.1, 1.0);
  a.pose.orientation = start.orientation;
  Waypoint b = a;
  b.pose.position.z() -= 0.05;
  b.gripper = 0.0;
  t.waypoints = {a, b};
  auto report = (*env)->follow(t, 0);
  REQUIRE(report);
  CHECK(report->outcomes == std::vector<WaypointOutcome>(2, WaypointOutcome::reached));
  REQUIRE(link->joint_goals.size() == 2);
  for (const auto& goal : link->joint_goals) {
    CHECK(goal.joint_names == link->arm->joint_names());
    for (std::size_t i = 1; i < goal.time_from_start.size(); ++i) CHECK(goal.time_from_start[i] > goal.time_from_start[i - 1]);
  }
  const auto& q = link->joint_goals[1].positions.back();
  const Pose reached = tool_for_model_tcp(link->arm->forward(Eigen::Map<const Eigen::VectorXd>(q.data(), 7)), link->mount);
  CHECK((reached.position - b.pose.position).norm() < 2e-3);

  SECTION("a waypoint out of the arm's reach is out_of_workspace, before it is sent") {
    Trajectory far;
    far.waypoints = {waypoint(0.45, 0.45, 0.55, 1.0)};
    link->joint_goals.clear();
    BridgeOptions wide = o;
    wide.workspace = Aabb{Eigen::Vector3d(-2, -2, -1), Eigen::Vector3d(2, 2, 2)};
    auto env2 = BridgeEnvironment::create(link, wide);
    REQUIRE(env2);
    REQUIRE((*env2)->reset(Task{}, 1));
    far.waypoints[0].pose.position = {1.5, 1.5, 1.5};
    CHECK((*env2)->follow(far, 0).error().code == ErrorCode::out_of_workspace);
    CHECK(link->joint_goals.empty());
  }
}

TEST_CASE("bridge: options are checked, naming the field", "[bridge]") {
  BridgeOptions o;
  o.max_data_age = 0.0;
  auto v = validate(o);
  REQUIRE(!v);
  CHECK(v.error().message.find("max_data_age") != std::string::npos);
  o = BridgeOptions{};
  o.joint_names = {"a"};
  CHECK(!validate(o));
  o.arm = std::make_shared<const RobotModel>(RobotModel::panda());
  CHECK(validate(o).error().message.find("joint_names") != std::string::npos);
  CHECK(BridgeEnvironment::create(nullptr, {}).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("bridge: a camera image becomes a frame the reflectors can lift", "[bridge]") {
  const CameraImage im = scene_image(5.0);
  const Frame f = frame_of(im, 2, 1.5);
  REQUIRE(f.has_perception());
  CHECK(f.step_index == 2);
  CHECK(f.timestamp == 1.5);
  CHECK(f.camera->fovy_degrees == Approx(2 * std::atan(0.5 * kH / kF) * 180 / 3.14159265358979323846));
  // OpenGL's camera looks along -z: here straight down.
  CHECK(f.camera->rotation.col(2).z() == Approx(1.0));
  CHECK(f.segment_labels == im.labels);
}
