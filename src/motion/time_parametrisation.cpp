// Time parametrisation: resample, then a forward/backward velocity pass in a
// path coordinate s that merges translation and rotation (see below), then a
// final check in the envelope's own discrete model that slows the whole
// trajectory down uniformly if any limit is still exceeded.

#include "vireskill/motion/time_parametrisation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "motion/kinematics.hpp"
#include "motion/pose_math.hpp"

namespace vireskill {
namespace {

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

struct Sample {
  Waypoint waypoint;
  bool rest = false;  // the motion must stop here (ends, gripper changes)
};

}  // namespace

Result<Trajectory> time_parametrise(const Trajectory& path, const TimeParametrisationOptions& options) {
  if (path.empty()) return make_error(ErrorCode::invalid_argument, "time parametrisation needs at least one waypoint");
  if (!options.limits.valid())
    return make_error(ErrorCode::invalid_argument, "time parametrisation limits must be finite and > 0");
  if (!positive(options.max_sample_distance) || !positive(options.max_sample_rotation))
    return make_error(ErrorCode::invalid_argument, "time parametrisation sample spacings must be finite and > 0");
  if (!positive(options.gripper_dwell))
    return make_error(ErrorCode::invalid_argument, "time parametrisation gripper_dwell must be finite and > 0");
  if (!(options.limit_fraction > 0.0 && options.limit_fraction <= 1.0))
    return make_error(ErrorCode::invalid_argument, "time parametrisation limit_fraction must be in (0, 1]");
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Waypoint& w = path.waypoints[i];
    const std::string at = "waypoint " + std::to_string(i);
    if (!w.pose.is_finite() || !std::isfinite(w.gripper) || !std::isfinite(w.speed_scale))
      return make_error(ErrorCode::invalid_argument, at + " has a non-finite number");
    if (!motion_detail::is_unit(w.pose.orientation))
      return make_error(ErrorCode::invalid_argument, at + " orientation is not a unit quaternion");
    if (w.gripper < 0.0 || w.gripper > 1.0)
      return make_error(ErrorCode::invalid_argument, at + " gripper command is outside [0, 1]");
    if (!(w.speed_scale > 0.0 && w.speed_scale <= 1.0))
      return make_error(ErrorCode::invalid_argument, at + " speed_scale is outside (0, 1]");
  }

  const double f = options.limit_fraction;
  const double v_lin = f * options.limits.max_linear_speed;
  const double v_ang = f * options.limits.max_angular_speed;
  const double a_lin = f * options.limits.max_linear_acceleration;
  const double a_ang = f * options.limits.max_angular_acceleration;
  // s = max(distance, angle * v_lin / v_ang): |ds/dt| <= v_lin keeps both
  // speeds under their limits; this s-acceleration keeps both accelerations
  // (along the path) under theirs.
  const double metres_per_rad = v_lin / v_ang;
  const double a_s = std::min(a_lin, a_ang * metres_per_rad);

  // 1. Resample.
  std::vector<Sample> samples;
  {
    Sample first{path.waypoints.front(), true};
    first.waypoint.pose.orientation.normalize();
    samples.push_back(first);
  }
  std::vector<bool> dwell_before;  // dwell_before[j]: segment j-1 -> j is a gripper dwell
  dwell_before.push_back(false);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    Waypoint a = samples.back().waypoint;
    Waypoint b = path.waypoints[i + 1];
    b.pose.orientation.normalize();
    const double d = (b.pose.position - a.pose.position).norm();
    const double th = motion_detail::rotation_angle(a.pose.orientation, b.pose.orientation);
    const bool gripper_changes = b.gripper != a.gripper;
    if (d > 1e-12 || th > 1e-12) {
      const auto n = static_cast<std::size_t>(
          std::max({1.0, std::ceil(d / options.max_sample_distance), std::ceil(th / options.max_sample_rotation)}));
      for (std::size_t m = 1; m <= n; ++m) {
        Sample s;
        s.waypoint.pose = m == n ? b.pose : motion_detail::interpolate(a.pose, b.pose, double(m) / double(n));
        s.waypoint.gripper = m == n ? b.gripper : a.gripper;
        s.waypoint.speed_scale = b.speed_scale;
        samples.push_back(s);
        dwell_before.push_back(false);
      }
    } else if (!gripper_changes) {
      continue;  // an exact duplicate adds nothing
    }
    if (gripper_changes) {
      // Stop where the command changes, then wait there for the fingers.
      if (d > 1e-12 || th > 1e-12) {
        samples.back().rest = true;
        samples.back().waypoint.gripper = a.gripper;  // arrive with the old command...
      } else {
        samples.back().rest = true;
      }
      Sample hold;
      hold.waypoint = b;  // ...and hold the pose with the new one
      hold.waypoint.pose = samples.back().waypoint.pose;
      hold.rest = true;
      samples.push_back(hold);
      dwell_before.push_back(true);
    }
  }
  samples.back().rest = true;
  const std::size_t n = samples.size();
  Trajectory out;
  if (n == 1) {
    out.waypoints.push_back(samples.front().waypoint);
    out.waypoints.front().time_from_start = 0.0;
    return out;
  }

  // 2. Path lengths, caps, and the velocity profile at the samples.
  std::vector<double> length(n - 1), cap(n, 0.0), speed(n, 0.0);
  std::vector<Eigen::Vector3d> dir_lin(n - 1), dir_ang(n - 1);
  for (std::size_t j = 0; j + 1 < n; ++j) {
    const Waypoint& a = samples[j].waypoint;
    const Waypoint& b = samples[j + 1].waypoint;
    const Eigen::Vector3d dp = b.pose.position - a.pose.position;
    const Eigen::Vector3d dr = motion_detail::rotation_vector(a.pose.orientation, b.pose.orientation);
    length[j] = dwell_before[j + 1] ? 0.0 : std::max(dp.norm(), dr.norm() * metres_per_rad);
    dir_lin[j] = length[j] > 0.0 ? Eigen::Vector3d(dp / length[j]) : Eigen::Vector3d::Zero();
    dir_ang[j] = length[j] > 0.0 ? Eigen::Vector3d(dr / length[j]) : Eigen::Vector3d::Zero();
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (samples[j].rest) continue;  // cap stays 0
    double c = std::numeric_limits<double>::infinity();
    if (j > 0) c = std::min(c, v_lin * samples[j].waypoint.speed_scale);
    if (j + 1 < n) c = std::min(c, v_lin * samples[j + 1].waypoint.speed_scale);
    if (j > 0 && j + 1 < n && length[j - 1] > 0.0 && length[j] > 0.0) {
      // A corner turns the velocity vector: speed u over a turn of |de| per
      // unit s within mean length L accelerates by about u^2 |de| / L.
      const double mean_length = 0.5 * (length[j - 1] + length[j]);
      const double turn_lin = (dir_lin[j] - dir_lin[j - 1]).norm();
      const double turn_ang = (dir_ang[j] - dir_ang[j - 1]).norm();
      if (turn_lin > 1e-12) c = std::min(c, std::sqrt(a_lin * mean_length / turn_lin));
      if (turn_ang > 1e-12) c = std::min(c, std::sqrt(a_ang * mean_length / turn_ang));
    }
    cap[j] = c;
  }
  for (std::size_t j = 0; j + 1 < n; ++j)  // forward: accelerate at most a_s
    speed[j + 1] = std::min(cap[j + 1], std::sqrt(speed[j] * speed[j] + 2.0 * a_s * length[j]));
  for (std::size_t j = n - 1; j-- > 0;)  // backward: decelerate at most a_s
    speed[j] = std::min(speed[j], std::sqrt(speed[j + 1] * speed[j + 1] + 2.0 * a_s * length[j]));

  std::vector<double> dt(n - 1);
  for (std::size_t j = 0; j + 1 < n; ++j) {
    if (length[j] <= 0.0)
      dt[j] = options.gripper_dwell;
    else if (speed[j] + speed[j + 1] > 0.0)
      dt[j] = 2.0 * length[j] / (speed[j] + speed[j + 1]);
    else
      dt[j] = 2.0 * std::sqrt(length[j] / a_s);  // rest to rest: accelerate, then brake
  }

  // 3. Check in the envelope's model; slow everything down uniformly if needed
  // (time scaling by k divides speeds by k and accelerations by k^2).
  out.waypoints.reserve(n);
  for (const auto& s : samples) out.waypoints.push_back(s.waypoint);
  const auto assign_times = [&](double scale) {
    double t = 0.0;
    out.waypoints[0].time_from_start = 0.0;
    for (std::size_t j = 0; j + 1 < n; ++j) {
      t += dt[j] * scale;
      out.waypoints[j + 1].time_from_start = t;
    }
  };
  assign_times(1.0);
  double worst_speed = 0.0, worst_acc = 0.0;
  motion_detail::SegmentVelocity before;
  for (std::size_t j = 0; j < n; ++j) {
    const motion_detail::SegmentVelocity after =
        j + 1 < n ? motion_detail::segment_velocity(out.waypoints[j], out.waypoints[j + 1])
                  : motion_detail::SegmentVelocity{};
    worst_speed = std::max({worst_speed, after.linear.norm() / v_lin, after.angular.norm() / v_ang});
    const auto acc = motion_detail::acceleration_between(before, after);
    worst_acc = std::max({worst_acc, acc.linear / a_lin, acc.angular / a_ang});
    before = after;
  }
  const double scale = std::max({1.0, worst_speed, std::sqrt(worst_acc)});
  if (scale > 1.0) assign_times(scale * (1.0 + 1e-9));
  return out;
}

}  // namespace vireskill
