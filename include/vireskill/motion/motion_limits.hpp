#pragma once
// Speed and acceleration limits of the end effector (tool centre point).

namespace vireskill {

/// Limits shared by time parametrisation and the SafetyEnvelope, so that a
/// trajectory timed with some limits passes an envelope with the same limits.
/// Defaults suit a tabletop arm moving carefully near people and objects.
struct MotionLimits {
  double max_linear_speed = 0.5;          ///< m/s of the tool centre point
  double max_angular_speed = 1.5;         ///< rad/s
  double max_linear_acceleration = 1.0;   ///< m/s^2
  double max_angular_acceleration = 3.0;  ///< rad/s^2

  /// All limits finite and > 0.
  [[nodiscard]] bool valid() const {
    const auto good = [](double v) { return v > 0.0 && v < 1e300; };  // also rejects NaN
    return good(max_linear_speed) && good(max_angular_speed) && good(max_linear_acceleration) &&
           good(max_angular_acceleration);
  }
};

}  // namespace vireskill
