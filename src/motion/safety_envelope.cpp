#include "vireskill/motion/safety_envelope.hpp"

#include "vireskill/motion/arm_planner.hpp"

#include <cmath>
#include <sstream>

#include "motion/kinematics.hpp"
#include "motion/pose_math.hpp"

namespace vireskill {
namespace {

bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

Result<SafetyEnvelope> SafetyEnvelope::create(SafetyEnvelopeConfig config, const CollisionWorld* world) {
  const Aabb& ws = config.workspace;
  if (!ws.valid() || !(ws.extent().array() > 0.0).all())
    return make_error(ErrorCode::invalid_argument, "safety envelope workspace must be a finite box with volume");
  if (!finite_non_negative(config.workspace_margin) ||
      !((ws.extent().array() > 2.0 * config.workspace_margin).all()))
    return make_error(ErrorCode::invalid_argument,
                      "safety envelope workspace_margin must be >= 0 and leave a non-empty box");
  if (config.table_height && !std::isfinite(*config.table_height))
    return make_error(ErrorCode::invalid_argument, "safety envelope table_height must be finite");
  if (!finite_non_negative(config.table_clearance))
    return make_error(ErrorCode::invalid_argument, "safety envelope table_clearance must be finite and >= 0");
  if (!config.limits.valid())
    return make_error(ErrorCode::invalid_argument, "safety envelope speed/acceleration limits must be finite and > 0");
  if (!(config.max_step_distance > 0.0) || !std::isfinite(config.max_step_distance) ||
      !(config.max_step_rotation > 0.0) || !std::isfinite(config.max_step_rotation))
    return make_error(ErrorCode::invalid_argument, "safety envelope step bounds must be finite and > 0");
  if (!finite_non_negative(config.limit_tolerance))
    return make_error(ErrorCode::invalid_argument, "safety envelope limit_tolerance must be finite and >= 0");
  if (config.arm) {
    if (!config.arm->robot) return make_error(ErrorCode::invalid_argument, "safety envelope arm: robot is null");
    if (!config.arm->mount.matrix().allFinite())
      return make_error(ErrorCode::invalid_argument, "safety envelope arm: the mount is not finite");
    if (config.arm->start.size() > 0)
      if (auto c = config.arm->robot->check(config.arm->start); !c)
        return make_error(ErrorCode::invalid_argument, "safety envelope arm: the start: " + c.error().message);
  }
  return SafetyEnvelope(std::move(config), world);
}

Result<Eigen::VectorXd> SafetyEnvelope::arm_ik(const Pose& tool, const Eigen::VectorXd& seed) const {
  IkOptions o;
  o.restarts = 2;
  return config_.arm->robot->inverse(model_tcp_for_tool(tool, config_.arm->mount), seed, o);
}

double SafetyEnvelope::joint_time_scale(const Trajectory& trajectory) const {
  if (!config_.arm) return 1.0;
  const RobotModel& robot = *config_.arm->robot;
  const auto& w = trajectory.waypoints;
  Eigen::VectorXd q = config_.arm->start.size() > 0 ? config_.arm->start : robot.home();
  const Eigen::ArrayXd limits = robot.velocity_limits().array();
  double scale = 1.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!w[k].pose.is_finite()) return scale;
    auto next = arm_ik(w[k].pose, q);
    if (!next) return scale;  // validate() names it
    const double dt = k > 0 ? w[k].time_from_start - w[k - 1].time_from_start : 0.0;
    if (k > 0 && dt > 0) scale = std::max(scale, ((*next - q).array().abs() / (limits * dt)).maxCoeff());
    q = *next;
  }
  return scale;
}

std::optional<EnvelopeViolation> SafetyEnvelope::first_violation(const Trajectory& trajectory) const {
  using motion_detail::Acceleration;
  using motion_detail::SegmentVelocity;
  const auto& w = trajectory.waypoints;
  const SafetyEnvelopeConfig& c = config_;
  const double slack = 1.0 + c.limit_tolerance;
  Aabb allowed = c.workspace;
  allowed.min.array() += c.workspace_margin;
  allowed.max.array() -= c.workspace_margin;

  Eigen::VectorXd arm_q;  // the IK of the previous waypoint (the arm's rules' seed)
  if (c.arm) arm_q = c.arm->start.size() > 0 ? c.arm->start : c.arm->robot->home();
  const auto violation = [](std::size_t i, const char* rule, std::string detail) {
    return EnvelopeViolation{i, rule, std::move(detail)};
  };
  // Acceleration at waypoint k from its two neighbouring segments.
  const auto check_acceleration = [&](std::size_t k, const SegmentVelocity& before,
                                      const SegmentVelocity& after) -> std::optional<EnvelopeViolation> {
    const Acceleration a = motion_detail::acceleration_between(before, after);
    if (a.linear > c.limits.max_linear_acceleration * slack)
      return violation(k, "linear_acceleration",
                       fmt(a.linear) + " m/s^2 > " + fmt(c.limits.max_linear_acceleration) + " m/s^2");
    if (a.angular > c.limits.max_angular_acceleration * slack)
      return violation(k, "angular_acceleration",
                       fmt(a.angular) + " rad/s^2 > " + fmt(c.limits.max_angular_acceleration) + " rad/s^2");
    return std::nullopt;
  };

  SegmentVelocity previous;  // segment into waypoint k-1 (none before the first)
  for (std::size_t k = 0; k < w.size(); ++k) {
    const Waypoint& p = w[k];
    if (!p.pose.is_finite() || !std::isfinite(p.gripper) || !std::isfinite(p.speed_scale) ||
        !std::isfinite(p.time_from_start))
      return violation(k, "non_finite", "NaN or infinite value");
    if (k == 0 && p.time_from_start < 0.0)
      return violation(k, "time", "time_from_start " + fmt(p.time_from_start) + " s is negative");
    if (k > 0 && !(p.time_from_start > w[k - 1].time_from_start))
      return violation(k, "time",
                       "time_from_start " + fmt(p.time_from_start) + " s does not increase from " +
                           fmt(w[k - 1].time_from_start) + " s (not time-parametrised?)");
    SegmentVelocity current;
    if (k > 0) current = motion_detail::segment_velocity(w[k - 1], p);
    if (!motion_detail::is_unit(p.pose.orientation))
      return violation(k, "orientation", "quaternion norm " + fmt(p.pose.orientation.norm()) + " is not 1");
    if (p.gripper < 0.0 || p.gripper > 1.0)
      return violation(k, "gripper", "command " + fmt(p.gripper) + " outside [0, 1]");
    if (!(p.speed_scale > 0.0 && p.speed_scale <= 1.0))
      return violation(k, "speed_scale", fmt(p.speed_scale) + " outside (0, 1]");
    if (!allowed.contains(p.pose.position)) {
      std::ostringstream m;
      m << "TCP (" << fmt(p.pose.position.x()) << ", " << fmt(p.pose.position.y()) << ", "
        << fmt(p.pose.position.z()) << ") outside the workspace less a " << fmt(c.workspace_margin) << " m margin";
      return violation(k, "workspace", m.str());
    }
    if (c.table_height && p.pose.position.z() < *c.table_height + c.table_clearance)
      return violation(k, "table",
                       "TCP z " + fmt(p.pose.position.z()) + " m below table top " + fmt(*c.table_height) +
                           " m + clearance " + fmt(c.table_clearance) + " m");
    if (k > 0) {
      const Waypoint& q = w[k - 1];
      const double step = (p.pose.position - q.pose.position).norm();
      const double turn = motion_detail::rotation_angle(q.pose.orientation, p.pose.orientation);
      if (step > c.max_step_distance)
        return violation(k, "jump", fmt(step) + " m from the previous waypoint > " + fmt(c.max_step_distance) + " m");
      if (turn > c.max_step_rotation)
        return violation(k, "jump",
                         fmt(turn) + " rad from the previous waypoint > " + fmt(c.max_step_rotation) + " rad");
      const double speed = current.linear.norm();
      const double spin = current.angular.norm();
      if (speed > c.limits.max_linear_speed * slack)
        return violation(k, "linear_speed", fmt(speed) + " m/s > " + fmt(c.limits.max_linear_speed) + " m/s");
      if (spin > c.limits.max_angular_speed * slack)
        return violation(k, "angular_speed", fmt(spin) + " rad/s > " + fmt(c.limits.max_angular_speed) + " rad/s");
    }
    if (c.arm) {
      // The arm's rules: reach within the limits, no self or scene contact, joint speeds.
      const RobotModel& robot = *c.arm->robot;
      auto q = arm_ik(p.pose, arm_q);
      if (!q) return violation(k, "reach", q.error().message);
      if (auto self = robot.self_collision(*q)) return violation(k, "self_collision", self->first + " touches " + self->second);
      if (world_ != nullptr)
        if (auto hit = link_collision(robot, *world_, c.arm->mount, *q)) return violation(k, "arm_collision", *hit);
      if (k > 0 && current.dt > 0)
        for (int j = 0; j < robot.dof(); ++j) {
          const double speed = std::abs((*q)[j] - arm_q[j]) / current.dt;
          const double limit = robot.joints()[static_cast<std::size_t>(j)].max_velocity;
          if (speed > limit * slack)
            return violation(k, "joint_speed", robot.joints()[static_cast<std::size_t>(j)].name + " moves " + fmt(speed) +
                                                   " rad/s > " + fmt(limit) + " rad/s");
        }
      arm_q = *q;
    }
    if (world_ != nullptr) {
      if (k == 0 && w.size() == 1) {
        if (auto hit = world_->first_collision(p.pose, p.gripper, p.gripper, SegmentCheck::verify))
          return violation(k, "collision", "gripper touches '" + *hit + "'");
      } else if (k > 0) {
        const Waypoint& q = w[k - 1];
        if (auto hit = world_->first_collision_on_segment(q.pose, p.pose, q.gripper, p.gripper, SegmentCheck::verify))
          return violation(hit->fraction > 0.0 ? k : k - 1, "collision",
                           "motion from waypoint " + std::to_string(k - 1) + " touches '" + hit->object + "' at " +
                               fmt(hit->fraction) + " of the segment");
      }
    }
    // Waypoint k is fine on its own; the segment into it now completes the
    // acceleration at k-1 (a bad waypoint is blamed before its neighbour's
    // acceleration, so a teleport reads as "jump", not as a braking error).
    if (k > 0)
      if (auto v = check_acceleration(k - 1, previous, current)) return v;
    previous = current;
  }
  if (!w.empty())
    if (auto v = check_acceleration(w.size() - 1, previous, SegmentVelocity{})) return v;
  return std::nullopt;
}

Result<void> SafetyEnvelope::validate(const Trajectory& trajectory) const {
  if (trajectory.empty()) return make_error(ErrorCode::invalid_argument, "safety envelope: empty trajectory");
  if (auto v = first_violation(trajectory)) return v->to_error();
  return ok();
}

}  // namespace vireskill
