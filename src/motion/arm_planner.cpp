// ArmPlanner: joint-space RRTConnect (OMPL) over a RobotModel with link,
// gripper, held-object and self-collision checks; Cartesian segments through IK.
#include "vireskill/motion/arm_planner.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <chrono>
#include <functional>
#include <cmath>

#include "motion/ompl_support.hpp"
#include "motion/pose_math.hpp"

namespace vireskill {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
constexpr double kPi = 3.14159265358979323846;

// The model's TCP frame points out of the hand (approach +z); the waypoint
// convention's points up the hand (approach -z): a half turn about x apart.
const Eigen::Isometry3d kFlip(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()));

Eigen::VectorXd from_state(const ob::State* s, int n) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  Eigen::VectorXd q(n);
  for (int i = 0; i < n; ++i) q[i] = v->values[i];
  return q;
}

/// OMPL checks motions the way the planner's final check does (every joint
/// step at most joint_resolution), so a path OMPL accepts passes it.
class ArmMotionValidator final : public ob::MotionValidator {
 public:
  ArmMotionValidator(const ob::SpaceInformationPtr& si, std::function<bool(const Eigen::VectorXd&)> free, int n,
                     double resolution)
      : MotionValidator(si), free_(std::move(free)), n_(n), resolution_(resolution) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    std::pair<ob::State*, double> unused{nullptr, 0.0};
    return checkMotion(s1, s2, unused);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    const Eigen::VectorXd a = from_state(s1, n_), b = from_state(s2, n_);
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().maxCoeff() / resolution_)));
    for (int k = 1; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      if (!free_(a + (b - a) * t)) {
        last_valid.second = static_cast<double>(k - 1) / steps;
        if (last_valid.first) si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  std::function<bool(const Eigen::VectorXd&)> free_;
  int n_;
  double resolution_;
};

}  // namespace

Pose model_tcp_for_tool(const Pose& tool, const Eigen::Isometry3d& mount) {
  return motion_detail::from_isometry(mount.inverse() * motion_detail::to_isometry(tool) * kFlip);
}

Pose tool_for_model_tcp(const Pose& tcp, const Eigen::Isometry3d& mount) {
  return motion_detail::from_isometry(mount * motion_detail::to_isometry(tcp) * kFlip);
}

namespace {

/// The moving links' shapes and world poses at q. The base never moves, so
/// what it rests on (the table, a pedestal) is no obstacle a plan could avoid.
void moving_links(const RobotModel& robot, const Eigen::Isometry3d& mount, const Eigen::VectorXd& q,
                  std::vector<std::vector<CollisionShape>>& shapes, std::vector<Eigen::Isometry3d>& poses) {
  std::vector<Eigen::Isometry3d> frames = robot.link_frames(q);
  frames.pop_back();  // the TCP: the gripper's own query covers it
  for (std::size_t i = 0; i < robot.joints().size(); ++i) {
    shapes.push_back(robot.joints()[i].shapes);
    poses.push_back(mount * frames[i]);
  }
}

}  // namespace

std::optional<std::string> link_contact(const RobotModel& robot, const CollisionWorld& world, const Eigen::Isometry3d& mount,
                                        const Eigen::VectorXd& q) {
  std::vector<std::vector<CollisionShape>> shapes;
  std::vector<Eigen::Isometry3d> poses;
  moving_links(robot, mount, q, shapes, poses);
  return world.first_collision_of_links(shapes, poses);
}

std::optional<std::string> link_collision(const RobotModel& robot, const CollisionWorld& world,
                                          const Eigen::Isometry3d& mount, const Eigen::VectorXd& q) {
  std::vector<std::vector<CollisionShape>> shapes;
  std::vector<Eigen::Isometry3d> poses;
  moving_links(robot, mount, q, shapes, poses);
  const auto hit = world.first_collision_of_links(shapes, poses);
  if (!hit) return std::nullopt;
  for (std::size_t i = 0; i < shapes.size(); ++i)  // which link: the first whose shapes touch it
    if (world.first_collision_of_links({shapes[i]}, {poses[i]}))
      return robot.joints()[i].child_link + " touches '" + *hit + "'";
  return "the arm touches '" + *hit + "'";
}

Result<ArmPlanner> ArmPlanner::create(const RobotModel& robot, const CollisionWorld& world, ArmPlannerOptions o) {
  if (!(o.timeout_seconds > 0) || !(o.joint_resolution > 0) || !(o.cartesian_step > 0) || !(o.max_joint_jump > 0) ||
      !(o.gripper_opening >= 0 && o.gripper_opening <= 1) || !o.mount.matrix().allFinite() ||
      (o.tool_bounds && !(o.tool_bounds->min.allFinite() && o.tool_bounds->max.allFinite() &&
                          (o.tool_bounds->max - o.tool_bounds->min).minCoeff() > 0)))
    return make_error(ErrorCode::invalid_argument,
                      "ArmPlannerOptions: timeout, resolutions and steps must be > 0, the opening in [0, 1], the mount finite, "
                      "tool bounds finite and not empty");
  return ArmPlanner(robot, world, o);
}

Pose ArmPlanner::tool_pose(const Eigen::VectorXd& q) const {
  return tool_for_model_tcp(robot_->forward(q), options_.mount);
}

Result<Eigen::VectorXd> ArmPlanner::configuration_for(const Pose& tool, const Eigen::VectorXd& seed) const {
  IkOptions o;
  o.seed = options_.seed;
  return robot_->inverse(model_tcp_for_tool(tool, options_.mount), seed, o);
}

std::optional<std::string> ArmPlanner::collision(const Eigen::VectorXd& q) const {
  if (auto c = robot_->check(q); !c) return c.error().message;
  if (auto self = robot_->self_collision(q)) return self->first + " touches " + self->second;
  if (auto link = link_collision(*robot_, *world_, options_.mount, q)) return link;
  const Pose tool = tool_pose(q);
  if (options_.tool_bounds && !options_.tool_bounds->contains(tool.position)) return std::string("the TCP leaves the workspace");
  if (auto hit = world_->first_collision(tool, options_.gripper_opening)) return "the gripper touches '" + *hit + "'";
  return std::nullopt;
}

bool ArmPlanner::motion_free(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
  const double span = (b - a).cwiseAbs().maxCoeff();
  const int n = std::max(1, static_cast<int>(std::ceil(span / options_.joint_resolution)));
  for (int k = 0; k <= n; ++k)
    if (collision(a + (b - a) * (static_cast<double>(k) / n))) return false;
  return true;
}

Result<ArmPath> ArmPlanner::plan(const Eigen::VectorXd& start, const Eigen::VectorXd& goal, const CallControl& control) const {
  if (auto c = collision(start)) return make_error(ErrorCode::invalid_argument, "the arm's start: " + *c);
  if (auto c = collision(goal)) return make_error(ErrorCode::invalid_argument, "the arm's goal: " + *c);
  ArmPath out;
  if (motion_free(start, goal)) {  // the straight joint motion is free: nothing to plan
    out.joints = {start, goal};
  } else {
    motion_detail::route_ompl_output_once();
    const int n = robot_->dof();
    auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(n));
    ob::RealVectorBounds bounds(static_cast<unsigned>(n));
    for (int i = 0; i < n; ++i) {
      const auto& j = robot_->joints()[static_cast<std::size_t>(i)];
      bounds.setLow(static_cast<unsigned>(i), std::isfinite(j.lower) ? j.lower : -kPi);
      bounds.setHigh(static_cast<unsigned>(i), std::isfinite(j.upper) ? j.upper : kPi);
    }
    space->setBounds(bounds);
    const auto seed = motion_detail::mix_seed(options_.seed, 11);
    space->setStateSamplerAllocator([seed](const ob::StateSpace* s) {
      return std::make_shared<motion_detail::SeededSampler<ob::RealVectorStateSampler>>(s, seed);
    });
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([this, n](const ob::State* s) { return !collision(from_state(s, n)); });
    si->setMotionValidator(std::make_shared<ArmMotionValidator>(
        si, [this](const Eigen::VectorXd& q) { return !collision(q); }, n, options_.joint_resolution));
    si->setup();
    ob::ScopedState<> a(space), b(space);
    for (int i = 0; i < n; ++i) a[static_cast<unsigned>(i)] = start[i], b[static_cast<unsigned>(i)] = goal[i];
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(a, b);
    auto planner = std::make_shared<motion_detail::SeededPlanner<og::RRTConnect>>(si, motion_detail::mix_seed(options_.seed, 12));
    planner->setProblemDefinition(pdef);
    if (!planner->isSetup()) planner->setup();  // setNearestNeighbors() may have set it up already
    const auto t0 = std::chrono::steady_clock::now();
    const ob::PlannerTerminationCondition ptc([&] {
      return control.should_stop() ||
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > options_.timeout_seconds;
    });
    const ob::PlannerStatus status = planner->solve(ptc);
    if (control.stop_requested()) return make_error(ErrorCode::cancelled, "arm motion planning cancelled");
    if (status != ob::PlannerStatus::EXACT_SOLUTION)
      return make_error(ErrorCode::no_path, "no collision-free arm motion found within " +
                                                std::to_string(options_.timeout_seconds) + " s (robot '" +
                                                robot_->name() + "')");
    og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
    if (options_.simplify) {
      motion_detail::SeededSimplifier simplifier(si, motion_detail::mix_seed(options_.seed, 13));
      const ob::PlannerTerminationCondition simplify_ptc([&control] { return control.should_stop(); });
      simplifier.simplify(path, simplify_ptc);
    }
    for (std::size_t k = 0; k < path.getStateCount(); ++k) out.joints.push_back(from_state(path.getState(k), n));
    // Independent re-check of the final polyline (the simplifier's edits included).
    for (std::size_t k = 0; k + 1 < out.joints.size(); ++k)
      if (!motion_free(out.joints[k], out.joints[k + 1]))
        return make_error(ErrorCode::internal, "a planned arm motion collides between its waypoints " +
                                                   std::to_string(k) + " and " + std::to_string(k + 1));
  }
  for (const auto& q : out.joints) out.tool.push_back(tool_pose(q));
  return out;
}

Result<ArmPath> ArmPlanner::plan_to_pose(const Eigen::VectorXd& start, const Pose& tool, const CallControl& control) const {
  // Several IK solutions (the seed's, then restarts' with other seeds): the
  // free one nearest the start in joint space is planned to.
  std::optional<Eigen::VectorXd> best;
  std::string blocked;
  for (std::uint64_t k = 0; k < 6; ++k) {
    IkOptions o;
    o.seed = options_.seed + k;
    auto q = robot_->inverse(model_tcp_for_tool(tool, options_.mount), k == 0 ? start : robot_->home(), o);
    if (!q) {
      if (k == 0) blocked = q.error().message;
      continue;
    }
    if (auto c = collision(*q)) {
      blocked = "every solution found collides (" + *c + ")";
      continue;
    }
    if (!best || (*q - start).norm() < (*best - start).norm()) best = *q;
  }
  if (!best) return make_error(ErrorCode::no_path, "the arm cannot take the tool pose: " + blocked);
  return plan(start, *best, control);
}

Result<ArmPath> ArmPlanner::cartesian(const Eigen::VectorXd& start, const Pose& tool) const {
  if (auto c = collision(start)) return make_error(ErrorCode::invalid_argument, "the arm's start: " + *c);
  const Pose from = tool_pose(start);
  const double length = (tool.position - from.position).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / options_.cartesian_step)));
  ArmPath out;
  out.joints.push_back(start);
  out.tool.push_back(from);
  Eigen::VectorXd q = start;
  for (int k = 1; k <= n; ++k) {
    const Pose p = motion_detail::interpolate(from, tool, static_cast<double>(k) / n);
    auto next = configuration_for(p, q);
    if (!next) return make_error(next.error().code, "the Cartesian segment's sample " + std::to_string(k) + " of " +
                                                        std::to_string(n) + ": " + next.error().message);
    if ((*next - q).cwiseAbs().maxCoeff() > options_.max_joint_jump)
      return make_error(ErrorCode::no_path, "the Cartesian segment's sample " + std::to_string(k) +
                                                " needs the arm to jump (a joint moves more than " +
                                                std::to_string(options_.max_joint_jump) + " rad)");
    if (auto c = collision(*next))
      return make_error(ErrorCode::no_path, "the Cartesian segment's sample " + std::to_string(k) + ": " + *c);
    q = *next;
    out.joints.push_back(q);
    out.tool.push_back(tool_pose(q));
  }
  return out;
}

}  // namespace vireskill
