#include <algorithm>
#include <cmath>
#include <limits>

#include "vireskill/core/observation.hpp"

namespace vireskill {

Footprint footprint_of(const std::vector<Eigen::Vector3d>& points) {
  constexpr double kPi = 3.14159265358979323846;
  Footprint f;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (const auto& p : points)
    if (p.allFinite()) mean += p.head<2>(), ++n;
  if (n == 0) return f;
  mean /= static_cast<double>(n);
  double a = 0, b = 0, c = 0;  // the horizontal covariance [[a, b], [b, c]]
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector2d d = p.head<2>() - mean;
    a += d.x() * d.x(), b += d.x() * d.y(), c += d.y() * d.y();
  }
  // The major axis of a 2x2 covariance, in closed form; the narrow one is across it.
  const double major = 0.5 * std::atan2(2.0 * b, a - c);
  Eigen::Vector2d along(std::cos(major), std::sin(major));
  Eigen::Vector2d across(-along.y(), along.x());
  constexpr double inf = std::numeric_limits<double>::infinity();
  double lo_a = inf, hi_a = -inf, lo_c = inf, hi_c = -inf;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double u = along.dot(p.head<2>()), v = across.dot(p.head<2>());
    lo_a = std::min(lo_a, u), hi_a = std::max(hi_a, u), lo_c = std::min(lo_c, v), hi_c = std::max(hi_c, v);
  }
  f.wide = hi_a - lo_a;
  f.narrow = hi_c - lo_c;
  f.centre = along * (0.5 * (lo_a + hi_a)) + across * (0.5 * (lo_c + hi_c));
  // The spread's axes and the extents' can disagree (an L shape): the narrow
  // axis is the one with the smaller extent.
  if (f.narrow > f.wide) std::swap(f.narrow, f.wide), std::swap(along, across);
  double yaw = std::atan2(across.y(), across.x());
  while (yaw > 0.5 * kPi) yaw -= kPi;
  while (yaw <= -0.5 * kPi) yaw += kPi;
  f.narrow_yaw = yaw;
  return f;
}

}  // namespace vireskill
