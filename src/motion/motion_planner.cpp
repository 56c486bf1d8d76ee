// MotionPlanner on OMPL 1.5: keeps free segments, plans around blocked ones.

#include "vireskill/motion/motion_planner.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>
#include <ompl/base/spaces/SO3StateSpace.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <cmath>
#include <exception>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>

#include "motion/ompl_support.hpp"
#include "motion/pose_math.hpp"
#include "vireskill/core/log.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace vireskill {
namespace {

using motion_detail::mix_seed;
using motion_detail::route_ompl_output_once;
using motion_detail::SeededPlanner;
using motion_detail::SeededSampler;
using motion_detail::SeededSimplifier;

class SeededCompoundSampler final : public ob::CompoundStateSampler {
 public:
  SeededCompoundSampler(const ob::StateSpace* space, bool full_rotation, std::uint_fast32_t seed)
      : CompoundStateSampler(space) {
    rng_.setLocalSeed(seed);
    const auto* compound = space->as<ob::CompoundStateSpace>();
    addSampler(std::make_shared<SeededSampler<ob::RealVectorStateSampler>>(compound->getSubspace(0).get(),
                                                                            mix_seed(seed, 1)),
               1.0);
    if (full_rotation)
      addSampler(std::make_shared<SeededSampler<ob::SO3StateSampler>>(compound->getSubspace(1).get(),
                                                                       mix_seed(seed, 2)),
                 1.0);
    else
      addSampler(std::make_shared<SeededSampler<ob::SO2StateSampler>>(compound->getSubspace(1).get(),
                                                                       mix_seed(seed, 2)),
                 1.0);
  }
};

class DeterministicBiTRRT final : public og::BiTRRT {  // BiTRRT draws only from its (seeded) sampler
 public:
  explicit DeterministicBiTRRT(const ob::SpaceInformationPtr& si) : BiTRRT(si) {
    setNearestNeighbors<ompl::NearestNeighborsLinear>();
  }
};


template <class P>
void set_range(P& p, double range) {
  if (range > 0.0) p.setRange(range);
}

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si, std::uint_fast32_t seed,
                            double range) {
  if (name == "RRTConnect") {
    auto p = std::make_shared<SeededPlanner<og::RRTConnect>>(si, seed);
    set_range(*p, range);
    return p;
  }
  if (name == "RRT") {
    auto p = std::make_shared<SeededPlanner<og::RRT>>(si, seed);
    set_range(*p, range);
    return p;
  }
  if (name == "RRTstar") {
    auto p = std::make_shared<SeededPlanner<og::RRTstar>>(si, seed);
    set_range(*p, range);
    return p;
  }
  if (name == "BiTRRT") {
    auto p = std::make_shared<DeterministicBiTRRT>(si);
    set_range(*p, range);
    return p;
  }
  return nullptr;
}

// --- one segment's planning problem ---
struct SegmentProblem {
  const CollisionWorld* world = nullptr;
  bool full_rotation = false;
  Eigen::Quaterniond base = Eigen::Quaterniond::Identity();  // yaw-only: orientation = Rz(yaw) * base
  double opening_lo = 0.0;
  double opening_hi = 1.0;

  Pose to_pose(const ob::State* s) const {
    const auto* cs = s->as<ob::CompoundState>();
    const auto* r = cs->as<ob::RealVectorStateSpace::StateType>(0);
    Pose p;
    p.position = {r->values[0], r->values[1], r->values[2]};
    if (full_rotation) {
      const auto* q = cs->as<ob::SO3StateSpace::StateType>(1);
      p.orientation = Eigen::Quaterniond(q->w, q->x, q->y, q->z).normalized();
    } else {
      const double yaw = cs->as<ob::SO2StateSpace::StateType>(1)->value;
      p.orientation = (Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * base).normalized();
    }
    return p;
  }
};

// Motion checks use the world's conservative dense segment test, so every
// edge OMPL accepts carries the same guarantee as a kept input segment.
class WorldMotionValidator final : public ob::MotionValidator {
 public:
  WorldMotionValidator(ob::SpaceInformation* si, const SegmentProblem* problem)
      : MotionValidator(si), problem_(problem) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool free = si_->satisfiesBounds(s2) &&
                      problem_->world->is_segment_free(problem_->to_pose(s1), problem_->to_pose(s2),
                                                       problem_->opening_lo, problem_->opening_hi);
    (free ? valid_ : invalid_)++;
    return free;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Pose a = problem_->to_pose(s1);
    const Pose b = problem_->to_pose(s2);
    const auto hit = problem_->world->first_collision_on_segment(a, b, problem_->opening_lo, problem_->opening_hi);
    if (!hit && si_->satisfiesBounds(s2)) {
      valid_++;
      return true;
    }
    double t = 0.0;
    if (hit) {
      const double step = 1.0 / static_cast<double>(problem_->world->segment_samples(a, b) - 1);
      t = std::max(0.0, hit->fraction - step);  // the last sample known to be free
    }
    if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(s1, s2, t, last_valid.first);
    last_valid.second = t;
    invalid_++;
    return false;
  }

 private:
  const SegmentProblem* problem_;
};

bool is_unit_interval(double v) { return v >= 0.0 && v <= 1.0; }

std::string index_text(std::size_t i) { return "waypoint " + std::to_string(i); }

}  // namespace

std::vector<std::string> available_motion_planners() { return {"RRTConnect", "RRT", "BiTRRT", "RRTstar"}; }

struct MotionPlanner::Impl {
  const CollisionWorld* world = nullptr;
  MotionPlannerOptions options;

  Aabb planning_bounds() const {
    Aabb b = world->options().workspace;
    b.min.array() += options.workspace_margin;
    b.max.array() -= options.workspace_margin;
    return b;
  }

  Result<void> validate_input(const Trajectory& in) const {
    if (in.empty()) return make_error(ErrorCode::invalid_argument, "motion planning needs at least one waypoint");
    const Aabb& ws = world->options().workspace;
    for (std::size_t i = 0; i < in.size(); ++i) {
      const Waypoint& w = in.waypoints[i];
      if (!w.pose.is_finite() || !std::isfinite(w.gripper) || !std::isfinite(w.speed_scale))
        return make_error(ErrorCode::invalid_argument, index_text(i) + " has a non-finite number");
      if (!motion_detail::is_unit(w.pose.orientation))
        return make_error(ErrorCode::invalid_argument, index_text(i) + " orientation is not a unit quaternion");
      if (!is_unit_interval(w.gripper))
        return make_error(ErrorCode::invalid_argument, index_text(i) + " gripper command is outside [0, 1]");
      if (!(w.speed_scale > 0.0 && w.speed_scale <= 1.0))
        return make_error(ErrorCode::invalid_argument, index_text(i) + " speed_scale is outside (0, 1]");
      if (!ws.contains(w.pose.position)) {
        std::ostringstream m;
        m << index_text(i) << " at (" << w.pose.position.x() << ", " << w.pose.position.y() << ", "
          << w.pose.position.z() << ") is outside the workspace";
        return make_error(ErrorCode::out_of_workspace, m.str());
      }
    }
    return ok();
  }

  // Plan around the obstacle between a and b; the detour's inner poses on success.
  Result<std::vector<Pose>> plan_segment(const Waypoint& a, const Waypoint& b, std::size_t index, std::size_t to_index,
                                         const std::string& blocker, const CallControl& control) const {
    SegmentProblem problem;
    problem.world = world;
    problem.opening_lo = std::min(a.gripper, b.gripper);
    problem.opening_hi = std::max(a.gripper, b.gripper);
    const Eigen::Quaterniond qa = a.pose.orientation.normalized();
    const Eigen::Quaterniond qb = b.pose.orientation.normalized();
    Eigen::Quaterniond rel = qb * qa.conjugate();
    if (rel.w() < 0) rel.coeffs() *= -1.0;
    problem.full_rotation = std::abs(rel.x()) > 1e-6 || std::abs(rel.y()) > 1e-6;
    problem.base = qa;

    auto position = std::make_shared<ob::RealVectorStateSpace>(3);
    Aabb bounds = planning_bounds();
    // The waypoints themselves may sit inside the margin band; never exclude them.
    bounds.min = bounds.min.cwiseMin(a.pose.position).cwiseMin(b.pose.position);
    bounds.max = bounds.max.cwiseMax(a.pose.position).cwiseMax(b.pose.position);
    ob::RealVectorBounds rb(3);
    for (int k = 0; k < 3; ++k) {
      rb.setLow(static_cast<unsigned>(k), bounds.min[k]);
      rb.setHigh(static_cast<unsigned>(k), std::max(bounds.max[k], bounds.min[k] + 1e-9));
    }
    position->setBounds(rb);
    ob::StateSpacePtr rotation;
    if (problem.full_rotation)
      rotation = std::make_shared<ob::SO3StateSpace>();
    else
      rotation = std::make_shared<ob::SO2StateSpace>();
    auto space = std::make_shared<ob::CompoundStateSpace>();
    space->addSubspace(position, 1.0);
    space->addSubspace(rotation, options.rotation_weight);
    const std::uint_fast32_t seed = mix_seed(options.seed, index);
    const bool full = problem.full_rotation;
    space->setStateSamplerAllocator([full, seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
      return std::make_shared<SeededCompoundSampler>(s, full, seed);
    });

    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([&problem, si_raw = si.get()](const ob::State* s) {
      return si_raw->satisfiesBounds(s) &&
             !problem.world->first_collision(problem.to_pose(s), problem.opening_lo, problem.opening_hi);
    });
    si->setMotionValidator(std::make_shared<WorldMotionValidator>(si.get(), &problem));
    si->setup();

    const auto fill = [&](ob::State* s, const Pose& p, double yaw) {
      auto* cs = s->as<ob::CompoundState>();
      auto* r = cs->as<ob::RealVectorStateSpace::StateType>(0);
      for (int k = 0; k < 3; ++k) r->values[k] = p.position[k];
      if (full) {
        auto* q = cs->as<ob::SO3StateSpace::StateType>(1);
        const Eigen::Quaterniond o = p.orientation.normalized();
        q->w = o.w();
        q->x = o.x();
        q->y = o.y();
        q->z = o.z();
      } else {
        cs->as<ob::SO2StateSpace::StateType>(1)->value = yaw;
      }
    };
    ob::ScopedState<> start(space), goal(space);
    fill(start.get(), a.pose, 0.0);
    fill(goal.get(), b.pose, 2.0 * std::atan2(rel.z(), rel.w()));  // rel.w() >= 0: yaw in [-pi, pi]
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(start, goal);

    const ob::PlannerPtr planner = make_planner(options.planner, si, seed, options.range);
    if (!planner) return make_error(ErrorCode::invalid_argument, "unknown planner '" + options.planner + "'");
    planner->setProblemDefinition(pdef);
    if (!planner->isSetup()) planner->setup();  // setNearestNeighbors() may have set it up already
    const Clock::time_point budget_end =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_budget));
    const ob::PlannerTerminationCondition ptc(
        [&control, budget_end] { return control.should_stop() || Clock::now() >= budget_end; });
    const ob::PlannerStatus status = planner->solve(ptc);
    if (control.stop_requested())
      return make_error(ErrorCode::cancelled, "motion planning cancelled at segment " + std::to_string(index));
    if (control.expired())
      return make_error(ErrorCode::deadline_exceeded,
                        "motion planning deadline passed at segment " + std::to_string(index));
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      std::ostringstream m;
      m << "no collision-free path from " << index_text(index) << " to " << index_text(to_index)
        << " around '" << blocker << "' within " << options.time_budget << " s (" << options.planner << ")";
      return make_error(ErrorCode::no_path, m.str());
    }
    og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
    if (options.simplify) {
      SeededSimplifier simplifier(si, mix_seed(seed, 7));
      // Cancellable but not time-bounded: a time bound would make the result depend on machine load.
      const ob::PlannerTerminationCondition simplify_ptc([&control] { return control.should_stop(); });
      simplifier.simplify(path, simplify_ptc);
      if (control.stop_requested())
        return make_error(ErrorCode::cancelled, "motion planning cancelled while simplifying");
      if (control.expired()) return make_error(ErrorCode::deadline_exceeded, "motion planning deadline passed");
    }
    std::vector<Pose> poses;
    for (std::size_t k = 0; k < path.getStateCount(); ++k) poses.push_back(problem.to_pose(path.getState(k)));
    // Independent re-check of the final polyline (the simplifier's edits included).
    for (std::size_t k = 0; k + 1 < poses.size(); ++k)
      if (auto hit = world->first_collision_on_segment(poses[k], poses[k + 1], problem.opening_lo,
                                                       problem.opening_hi))
        return make_error(ErrorCode::internal, "planned detour collides with '" + hit->object + "'");
    if (poses.size() < 2) return std::vector<Pose>{};
    return std::vector<Pose>(poses.begin() + 1, poses.end() - 1);
  }

  Result<Trajectory> plan(const Trajectory& in, const CallControl& control) const {
    if (auto v = validate_input(in); !v) return std::move(v).error();
    if (control.stop_requested()) return make_error(ErrorCode::cancelled, "motion planning cancelled");
    if (control.expired()) return make_error(ErrorCode::deadline_exceeded, "motion planning deadline passed");
    Trajectory out;
    out.waypoints.push_back(in.waypoints.front());
    out.waypoints.front().time_from_start = 0.0;
    if (in.size() == 1) {
      const Waypoint& w = in.waypoints.front();
      if (auto hit = world->first_collision(w.pose, w.gripper))
        return make_error(ErrorCode::no_path, index_text(0) + " collides with '" + *hit + "'");
    }
    std::size_t from = 0;  // the last waypoint kept
    for (std::size_t j = 1; j < in.size(); ++j) {
      const Waypoint& a = in.waypoints[from];
      const Waypoint& b = in.waypoints[j];
      // A via point in collision is passed by: the detour from the last kept
      // waypoint goes to the next free one. Never the last, nor a grasp or a
      // release (the gripper crossing half open), which must happen where it
      // was asked for; a new opening width that the next waypoint keeps
      // (a uniform gripper map's) takes effect there instead.
      const bool via = j + 1 < in.size();
      const bool droppable = b.gripper == a.gripper || (via && (a.gripper >= 0.5) == (b.gripper >= 0.5) &&
                                                        in.waypoints[j + 1].gripper == b.gripper);
      if (options.skip_blocked_via_points && via && droppable && world->first_collision(b.pose, b.gripper)) continue;
      const auto hit = world->first_collision_on_segment(a.pose, b.pose, a.gripper, b.gripper);
      if (hit) {
        const double lo = std::min(a.gripper, b.gripper);
        const double hi = std::max(a.gripper, b.gripper);
        // An end of the segment in collision cannot be planned around.
        if (auto s = world->first_collision(a.pose, lo, hi))
          return make_error(ErrorCode::no_path, index_text(from) + " collides with '" + *s + "'");
        if (auto g = world->first_collision(b.pose, lo, hi))
          return make_error(ErrorCode::no_path, index_text(j) + " collides with '" + *g + "'");
        auto detour = plan_segment(a, b, from, j, hit->object, control);
        if (!detour) return std::move(detour).error();
        for (const Pose& p : *detour) {
          Waypoint w;
          w.pose = p;
          w.gripper = a.gripper;
          w.speed_scale = b.speed_scale;
          out.waypoints.push_back(w);
        }
      }
      Waypoint w = b;
      w.time_from_start = 0.0;
      out.waypoints.push_back(w);
      from = j;
      if (control.should_stop() && j + 1 < in.size())
        return control.stop_requested()
                   ? make_error(ErrorCode::cancelled, "motion planning cancelled")
                   : make_error(ErrorCode::deadline_exceeded, "motion planning deadline passed");
    }
    return out;
  }
};

MotionPlanner::MotionPlanner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MotionPlanner::MotionPlanner(MotionPlanner&&) noexcept = default;
MotionPlanner& MotionPlanner::operator=(MotionPlanner&&) noexcept = default;
MotionPlanner::~MotionPlanner() = default;

Result<MotionPlanner> MotionPlanner::create(const CollisionWorld& world, MotionPlannerOptions options) {
  route_ompl_output_once();
  const auto names = available_motion_planners();
  if (std::find(names.begin(), names.end(), options.planner) == names.end())
    return make_error(ErrorCode::invalid_argument, "unknown planner '" + options.planner +
                                                       "' (use RRTConnect, RRT, BiTRRT or RRTstar)");
  if (!(options.time_budget > 0.0) || !std::isfinite(options.time_budget))
    return make_error(ErrorCode::invalid_argument, "time_budget must be finite and > 0");
  if (!(options.range >= 0.0) || !std::isfinite(options.range))
    return make_error(ErrorCode::invalid_argument, "range must be finite and >= 0");
  if (!(options.rotation_weight > 0.0) || !std::isfinite(options.rotation_weight))
    return make_error(ErrorCode::invalid_argument, "rotation_weight must be finite and > 0");
  if (!(options.retreat_distance >= 0.0) || !std::isfinite(options.retreat_distance))
    return make_error(ErrorCode::invalid_argument, "retreat_distance must be finite and >= 0");
  const Aabb& ws = world.options().workspace;
  if (!(options.workspace_margin >= 0.0) || !((ws.extent().array() > 2.0 * options.workspace_margin).all()))
    return make_error(ErrorCode::invalid_argument, "workspace_margin must be >= 0 and leave a non-empty space");
  if (options.default_pose) {
    if (!options.default_pose->is_finite() || !motion_detail::is_unit(options.default_pose->orientation))
      return make_error(ErrorCode::invalid_argument, "default_pose must be finite with a unit quaternion");
    if (!ws.contains(options.default_pose->position))
      return make_error(ErrorCode::out_of_workspace, "default_pose is outside the workspace");
  }
  auto impl = std::make_unique<Impl>();
  impl->world = &world;
  impl->options = std::move(options);
  return MotionPlanner(std::move(impl));
}

Result<Trajectory> MotionPlanner::plan(const Trajectory& waypoints, const CallControl& control) const {
  try {
    return impl_->plan(waypoints, control);
  } catch (const std::exception& e) {  // OMPL reports misuse by throwing; never let it escape
    return make_error(ErrorCode::internal, std::string("motion planning failed: ") + e.what());
  }
}

Pose MotionPlanner::default_pose() const {
  if (impl_->options.default_pose) return *impl_->options.default_pose;
  const Aabb& ws = impl_->world->options().workspace;
  Pose p;
  p.position = ws.center();
  p.position.z() = ws.min.z() + 0.75 * ws.extent().z();
  return p;
}

Result<Trajectory> MotionPlanner::reset_to_default_pose(const EndEffectorState& current,
                                                        const CallControl& control) const {
  if (!current.pose.is_finite() || !std::isfinite(current.gripper_opening))
    return make_error(ErrorCode::invalid_argument, "end effector state has a non-finite number");
  Waypoint start;
  start.pose = current.pose;
  start.pose.orientation.normalize();
  start.gripper = std::clamp(current.gripper_opening, 0.0, 1.0);
  Trajectory request;
  request.waypoints.push_back(start);
  // Back away along the gripper's +z first, so the fingers leave the object
  // before any sideways motion (when that straight retreat is free).
  Waypoint retreat = start;
  retreat.pose.position += start.pose.orientation * Eigen::Vector3d(0.0, 0.0, impl_->options.retreat_distance);
  if (impl_->options.retreat_distance > 0.0 && impl_->world->options().workspace.contains(retreat.pose.position) &&
      !impl_->world->first_collision_on_segment(start.pose, retreat.pose, start.gripper, start.gripper))
    request.waypoints.push_back(retreat);
  Waypoint home = start;
  home.pose = default_pose();
  request.waypoints.push_back(home);
  return plan(request, control);
}

}  // namespace vireskill
