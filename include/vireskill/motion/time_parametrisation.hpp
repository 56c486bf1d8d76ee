#pragma once
// Time parametrisation: a geometric path -> a timed, densely sampled trajectory.
//
// The path is resampled (linear position, slerp orientation) so consecutive
// samples are at most `max_sample_distance` / `max_sample_rotation` apart,
// then timed with a velocity profile that starts and ends at rest, keeps
// every segment under speed_scale x the speed limits, and keeps the discrete
// accelerations (as SafetyEnvelope measures them) under the acceleration
// limits. Where a waypoint changes the gripper command the motion stops and
// dwells `gripper_dwell` seconds (a duplicate waypoint) so the fingers can act.

#include <string>
#include <string_view>

#include "vireskill/core/error.hpp"
#include "vireskill/core/trajectory.hpp"
#include "vireskill/export.hpp"
#include "vireskill/motion/motion_limits.hpp"

namespace vireskill {

struct TimeParametrisationOptions {
  MotionLimits limits;                ///< use the same limits as the SafetyEnvelope
  double max_sample_distance = 0.01;  ///< m between output samples
  double max_sample_rotation = 0.05;  ///< rad between output samples
  double gripper_dwell = 0.3;         ///< s of rest where the gripper command changes
  /// Fraction of each limit actually used (< 1 leaves headroom for tracking error).
  double limit_fraction = 0.95;
};

/// The JSON form of TimeParametrisationOptions: an object with "limits" {"max_linear_speed", "max_angular_speed", "max_linear_acceleration", "max_angular_acceleration"}, "max_sample_distance", "max_sample_rotation", "gripper_dwell", "limit_fraction". What is left out keeps its
/// default; parse_error naming the path for bad JSON, an unknown key (the
/// known ones listed), a missing required one or a value out of its range.
VIRESKILL_EXPORT Result<TimeParametrisationOptions> time_parametrisation_options_from_json(std::string_view text);
/// Its JSON form, compact; read back equal.
VIRESKILL_EXPORT std::string to_json(const TimeParametrisationOptions& options);

/// Errors: invalid_argument for an empty path, non-finite numbers, gripper
/// outside [0, 1], speed_scale outside (0, 1] or invalid options (message names
/// the waypoint or option). The output's first sample is the first waypoint at t = 0.
[[nodiscard]] VIRESKILL_EXPORT Result<Trajectory> time_parametrise(const Trajectory& path,
                                                                   const TimeParametrisationOptions& options = {});

}  // namespace vireskill
