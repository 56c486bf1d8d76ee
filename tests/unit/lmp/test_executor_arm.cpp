// VoxelExecutor with a host's arm (VoxelExecutorConfig::arm): where the
// gripper's own path is free but the arm's links would meet something on
// it, the motion becomes a joint-space plan of the arm, every link checked.

#include <catch2/catch.hpp>

#include <mutex>

#include "vireskill/core/log.hpp"
#include "vireskill/motion/arm_planner.hpp"
#include "voxposer_test_support.hpp"

using namespace voxposer_test;
using namespace vireskill::lmp;

namespace {

/// A FakeEnvironment carried by an arm: the arm's encoders follow the hand
/// through IK, seeded where the arm was (as a servoed arm's would).
class ArmCarriedEnvironment final : public Environment {
 public:
  ArmCarriedEnvironment(FakeSceneConfig scene, const RobotModel& arm, const Eigen::Isometry3d& base)
      : inner_(std::move(scene)), arm_(arm), base_(base), joints_(arm.home()) {}

  Result<SceneInfo> reset(const Task& task, std::uint64_t seed) override {
    auto r = inner_.reset(task, seed);
    joints_ = arm_.home();
    track();
    return r;
  }
  [[nodiscard]] std::vector<std::string> object_names() const override { return inner_.object_names(); }
  [[nodiscard]] Aabb workspace() const override { return inner_.workspace(); }
  Result<ObjectObservation> detect(std::string_view name) override { return inner_.detect(name); }
  PointCloud scene_points() override { return inner_.scene_points(); }
  [[nodiscard]] EndEffectorState end_effector() const override { return inner_.end_effector(); }
  Result<FollowReport> follow(const Trajectory& trajectory, int step_index) override {
    auto r = inner_.follow(trajectory, step_index);
    track();
    return r;
  }
  [[nodiscard]] std::vector<Frame> frames() const override { return inner_.frames(); }
  bool success() override { return inner_.success(); }
  [[nodiscard]] std::optional<ArmReading> arm_reading() const override {
    ArmReading a;
    a.joints.assign(joints_.data(), joints_.data() + joints_.size());
    a.base = Pose{base_.translation(), Eigen::Quaterniond(base_.linear())};
    return a;
  }

 private:
  void track() {
    IkOptions o;
    o.restarts = 4;
    if (auto q = arm_.inverse(model_tcp_for_tool(inner_.end_effector().pose, base_), joints_, o)) joints_ = *q;
  }

  FakeEnvironment inner_;
  const RobotModel& arm_;
  Eigen::Isometry3d base_;
  Eigen::VectorXd joints_;
};

/// An empty collision world large enough for any arm pose.
CollisionWorld empty_world() {
  CollisionWorldOptions o;
  o.workspace = Aabb{{-1.5, -1.5, -0.5}, {1.5, 1.5, 1.5}};
  auto w = CollisionWorld::create(o);
  REQUIRE(w.ok());
  return std::move(w).value();
}

/// The base of an arm whose hand at home is at `hand` (for the Panda,
/// LIBERO's mount: 45 cm behind and 25 cm below it), and the tool pose there.
std::pair<Eigen::Isometry3d, Pose> mount_with_hand_at(const RobotModel& arm, const Eigen::Vector3d& hand) {
  const CollisionWorld empty = empty_world();
  auto probe = ArmPlanner::create(arm, empty, {});
  REQUIRE(probe.ok());
  Pose tool = probe->tool_pose(arm.home());
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = hand - tool.position;
  tool.position = hand;
  return {base, tool};
}

/// The arm's configurations along the hand's straight line from `from` to
/// `to` in the orientation of `tool` (21 samples, each IK seeded from the
/// one before, from home).
std::vector<Eigen::VectorXd> straight_line_ik(const RobotModel& arm, const Eigen::Isometry3d& base, const Pose& tool,
                                              const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const CollisionWorld empty = empty_world();
  ArmPlannerOptions mounted;
  mounted.mount = base;
  auto planner = ArmPlanner::create(arm, empty, mounted);
  REQUIRE(planner.ok());
  Eigen::VectorXd q = arm.home();
  std::vector<Eigen::VectorXd> along;
  for (int k = 0; k <= 20; ++k) {
    Pose p = tool;
    p.position = from + (to - from) * (k / 20.0);
    auto next = planner->configuration_for(p, q);
    REQUIRE(next.ok());
    q = *next;
    along.push_back(q);
  }
  return along;
}

/// One plan line with its composer program, run by an executor given `arm`'s model.
Rollout run_line_on(const RobotModel& arm, Environment& env, const std::string& line, const std::string& code) {
  Skill skill = red_on_blue_skill();
  skill.plan.steps = {{line}};
  skill.code[{LmpKind::composer, line}] = code;
  VoxelExecutorConfig config = fake_config();
  config.arm = std::make_shared<const RobotModel>(arm);
  auto exec = VoxelExecutor::create(config);
  REQUIRE(exec.ok());
  auto r = (*exec)->run(skill, blocks_task(), env, {});
  REQUIRE(r.ok());
  return std::move(r).value();
}

std::string errors_of(const Rollout& r) {
  std::string s;
  for (const auto& e : r.errors) s += e.describe() + "\n";
  return s;
}

/// The library's log lines, every level, while it lives.
class LogLines {
 public:
  LogLines() : level_(vireskill::log_level()) {
    vireskill::set_log_sink([this](LogLevel level, std::string_view message, std::string_view) {
      const std::lock_guard<std::mutex> lock(mutex_);
      lines_.emplace_back(level, message);
    });
    vireskill::set_log_level(LogLevel::debug);
  }
  ~LogLines() {
    vireskill::set_log_sink(nullptr);
    vireskill::set_log_level(level_);
  }
  LogLines(const LogLines&) = delete;
  LogLines& operator=(const LogLines&) = delete;
  /// Whether a line at `level` or above holds `text`.
  bool said(const std::string& text, LogLevel level = LogLevel::debug) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return std::any_of(lines_.begin(), lines_.end(),
                       [&](const auto& l) { return l.first >= level && l.second.find(text) != std::string::npos; });
  }

 private:
  LogLevel level_;
  mutable std::mutex mutex_;
  std::vector<std::pair<LogLevel, std::string>> lines_;
};

}  // namespace

TEST_CASE("executor: where only the arm meets something on the gripper's path, the arm plans around it in joint space",
          "[lmp][executor][arm]") {
  const RobotModel panda = RobotModel::panda();
  const Eigen::Vector3d start(0.0, -0.15, 0.25), goal(0.0, 0.15, 0.25);
  const auto [base, home_tool] = mount_with_hand_at(panda, start);
  ArmPlannerOptions mounted;
  mounted.mount = base;
  // The hand's straight path, solved through IK along the way.
  const std::vector<Eigen::VectorXd> along = straight_line_ik(panda, base, home_tool, start, goal);
  // Halfway, the link high above the gripper that is farthest from where it
  // is at either end (the elbow, swinging with the hand).
  const auto world_links = [&](const Eigen::VectorXd& c) {
    std::vector<Eigen::Vector3d> w;
    for (const auto& f : panda.link_frames(c)) w.push_back(base * f.translation());
    return w;
  };
  const auto first = world_links(along.front()), middle = world_links(along[10]), last = world_links(along.back());
  Eigen::Vector3d elbow = Eigen::Vector3d::Zero();
  double moved = 0.0;
  for (std::size_t i = 0; i < middle.size(); ++i)
    if (const double m = std::min((middle[i] - first[i]).norm(), (middle[i] - last[i]).norm()); middle[i].z() > 0.45 && m > moved)
      moved = m, elbow = middle[i];
  INFO("the link halfway at " << elbow.transpose() << ", " << moved << " m from its ends");
  REQUIRE(moved > 0.08);  // room for a 6 cm block between
  // A 6 cm block there, hanging above the gripper's path (the fake world has no gravity).
  FakeSceneConfig scene = blocks_scene();
  scene.workspace = Aabb{{-0.5, -0.5, 0.0}, {0.5, 0.5, 1.0}};
  scene.default_pose = Pose{start, home_tool.orientation};
  const Aabb block{elbow - Eigen::Vector3d::Constant(0.03), elbow + Eigen::Vector3d::Constant(0.03)};
  scene.objects.push_back(FakeObject{"lamp shade", block, false});

  // What the test stands on: the arm's straight motion meets the block, its ends do not.
  CollisionWorldOptions wo;
  wo.workspace = scene.workspace;
  auto blocked_world = CollisionWorld::create(wo);
  REQUIRE(blocked_world.ok());
  REQUIRE(blocked_world->add_box("lamp shade", block).ok());
  auto blocked = ArmPlanner::create(panda, *blocked_world, mounted);
  REQUIRE(blocked.ok());
  INFO(blocked->collision(along.front()).value_or("start free") << "; " << blocked->collision(along.back()).value_or("end free"));
  CHECK_FALSE(blocked->collision(along.front()).has_value());
  CHECK_FALSE(blocked->collision(along.back()).has_value());
  const auto hit = blocked->collision(along[10]);
  REQUIRE(hit.has_value());
  CHECK_THAT(*hit, Catch::Contains("'lamp shade'"));

  LogLines log;

  // One motion of the hand to the goal, 30 cm along +y at the same height.
  ArmCarriedEnvironment env(scene, panda, base);
  const auto index = [&](double v, double lo, double hi) { return static_cast<int>(std::lround((v - lo) / (hi - lo) * 99)); };
  const std::string target = std::to_string(index(goal.x(), -0.5, 0.5)) + ", " + std::to_string(index(goal.y(), -0.5, 0.5)) +
                             ", " + std::to_string(index(goal.z(), 0.0, 1.0));
  const Rollout r = run_line_on(panda, env, "move the hand to the right",
                                "movable = parse_query_obj('gripper')\n"
                                "affordance_map = get_empty_affordance_map()\n"
                                "affordance_map[" + target + "] = 1\n"
                                "execute(movable, affordance_map=affordance_map)\n");
  INFO(errors_of(r));
  REQUIRE(r.errors.empty());
  CHECK((env.end_effector().pose.position - goal).norm() < 0.02);
  CHECK(log.said("'lamp shade'): the arm follows a joint-space plan", LogLevel::info));
  // Every commanded pose, solved from the one before as the arm's servos would,
  // keeps every link off the block.
  REQUIRE(r.trajectory.size() >= 2);
  Eigen::VectorXd c = panda.home();
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    const auto& w = r.trajectory.waypoints[k];
    auto next = blocked->configuration_for(w.pose, c);
    INFO("waypoint " << k << " at " << w.pose.position.transpose());
    REQUIRE(next.ok());
    c = *next;
    CHECK_FALSE(blocked->collision(c).has_value());
  }
}

TEST_CASE("executor: a push the arm cannot make is refused, not replaced by a joint-space motion that skips it",
          "[lmp][executor][arm]") {
  // A joint-space plan goes to the motion's end by any way: for a push, whose
  // contact is the point, that would leave the object where it was and
  // report nothing wrong.
  const RobotModel panda = RobotModel::panda();
  const auto [base, home_tool] = mount_with_hand_at(panda, Eigen::Vector3d(0.0, -0.15, 0.25));
  ArmPlannerOptions mounted;
  mounted.mount = base;
  // The push: the red block (at (0.1, -0.2)) 45 cm along +y, the hand behind
  // it near the table. Halfway, 22 cm above the hand, the wrist passes: the
  // block goes there (the palm's top is 13 cm above the table).
  const Eigen::Vector3d push_from(0.1, -0.25, 0.03), push_to(0.1, 0.2, 0.03);
  const std::vector<Eigen::VectorXd> along = straight_line_ik(panda, base, home_tool, push_from, push_to);
  const Eigen::Vector3d elbow = 0.5 * (push_from + push_to) + Eigen::Vector3d(0, 0, 0.22);
  const Aabb block{elbow - Eigen::Vector3d::Constant(0.03), elbow + Eigen::Vector3d::Constant(0.03)};
  {  // the arm meets it halfway, not at either end
    CollisionWorldOptions wo;
    wo.workspace = Aabb{{-0.5, -0.5, 0.0}, {0.5, 0.5, 1.0}};
    auto w = CollisionWorld::create(wo);
    REQUIRE(w.ok());
    REQUIRE(w->add_box("lamp shade", block).ok());
    auto blocked = ArmPlanner::create(panda, *w, mounted);
    REQUIRE(blocked.ok());
    CHECK_FALSE(blocked->collision(along.front()).has_value());
    CHECK_FALSE(blocked->collision(along.back()).has_value());
    CHECK(blocked->collision(along[10]).has_value());
  }
  FakeSceneConfig scene = blocks_scene();
  scene.objects.erase(scene.objects.begin() + 1);  // the blue block, in the push's way
  scene.workspace = Aabb{{-0.5, -0.5, 0.0}, {0.5, 0.5, 1.0}};
  scene.default_pose = home_tool;
  scene.objects.push_back(FakeObject{"lamp shade", block, false});

  LogLines log;

  ArmCarriedEnvironment env(scene, panda, base);
  const Rollout r = run_line_on(panda, env, "push the red block 45cm to the right",
                                "movable = parse_query_obj('red block')\n"
                                "affordance_map = get_empty_affordance_map()\n"
                                "x, y, z = movable.position\n"
                                "affordance_map[x, y + cm2index(45, 'y'), z] = 1\n"
                                "execute(movable, affordance_map=affordance_map)\n");
  const std::string errors = errors_of(r);
  INFO(errors);
  REQUIRE_FALSE(r.errors.empty());
  CHECK(r.errors.front().code == ErrorCode::envelope_violation);
  CHECK_THAT(errors, Catch::Contains("lamp shade"));
  CHECK_FALSE(log.said("the arm follows a joint-space plan"));
}

TEST_CASE("executor: a world that reports an arm to an executor without a robot model says so", "[lmp][executor][arm]") {
  const RobotModel panda = RobotModel::panda();
  ArmCarriedEnvironment env(blocks_scene(), panda, Eigen::Isometry3d::Identity());
  LogLines log;
  auto exec = VoxelExecutor::create(fake_config());  // no arm
  REQUIRE(exec.ok());
  ExecOptions opts;
  auto r = (*exec)->run(red_on_blue_skill(), blocks_task(), env, opts);
  REQUIRE(r.ok());  // it runs: the gripper alone is planned for
  CHECK(log.said("reports an arm", LogLevel::warning));
  CHECK(log.said("give VoxelExecutorConfig::arm", LogLevel::warning));
}
