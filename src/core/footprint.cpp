#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "vireskill/core/observation.hpp"

namespace vireskill {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/// The convex hull of `p` (Andrew's monotone chain), counterclockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

}  // namespace

Footprint footprint_of(const std::vector<Eigen::Vector3d>& points) {
  constexpr double kPi = 3.14159265358979323846;
  Footprint f;
  std::vector<Eigen::Vector2d> xy;
  xy.reserve(points.size());
  for (const auto& p : points)
    if (p.allFinite()) xy.push_back(p.head<2>());
  if (xy.empty()) return f;
  // The smallest rectangle around the points, one side along an edge of
  // their hull (rotating calipers, tried edge by edge): a box's faces, which
  // the principal axes miss for a nearly square one (a milk carton's top and
  // two visible sides gave a diagonal, and the jaws landed on its top).
  const std::vector<Eigen::Vector2d> hull = convex_hull(xy);
  std::vector<Eigen::Vector2d> directions;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - hull[i];
    if (e.norm() > 0) directions.push_back(e.normalized());
  }
  if (directions.empty()) directions.emplace_back(1.0, 0.0);  // one point
  constexpr double inf = std::numeric_limits<double>::infinity();
  double best_area = inf;
  Eigen::Vector2d along(1, 0), across(0, 1);
  double lo_a = 0, hi_a = 0, lo_c = 0, hi_c = 0;
  for (const Eigen::Vector2d& d : directions) {
    const Eigen::Vector2d n(-d.y(), d.x());
    double la = inf, ha = -inf, lc = inf, hc = -inf;
    for (const auto& p : hull.size() >= 3 ? hull : xy) {
      const double u = d.dot(p), v = n.dot(p);
      la = std::min(la, u), ha = std::max(ha, u), lc = std::min(lc, v), hc = std::max(hc, v);
    }
    const double area = (ha - la) * (hc - lc);
    if (area < best_area - 1e-15) {
      best_area = area;
      along = d, across = n, lo_a = la, hi_a = ha, lo_c = lc, hi_c = hc;
    }
  }
  f.wide = hi_a - lo_a;
  f.narrow = hi_c - lo_c;
  f.centre = along * (0.5 * (lo_a + hi_a)) + across * (0.5 * (lo_c + hi_c));
  if (f.narrow > f.wide) std::swap(f.narrow, f.wide), std::swap(along, across);
  double yaw = std::atan2(across.y(), across.x());
  while (yaw > 0.5 * kPi) yaw -= kPi;
  while (yaw <= -0.5 * kPi) yaw += kPi;
  // Exactly across a side, for points on a grid: the hull's edge directions
  // carry the coordinates' rounding.
  if (std::abs(yaw) < 1e-12) yaw = 0.0;
  f.narrow_yaw = yaw;
  return f;
}

Eigen::Vector3d front_normal_of(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& normal) {
  const Eigen::Vector2d n = normal.head<2>();
  if (!n.allFinite() || n.norm() < 1e-6) return Eigen::Vector3d::Zero();
  const Footprint f = footprint_of(points);
  const Eigen::Vector2d a(std::cos(f.narrow_yaw), std::sin(f.narrow_yaw)), b(-a.y(), a.x());
  Eigen::Vector2d best = a;
  for (const Eigen::Vector2d& d : {a, Eigen::Vector2d(-a), b, Eigen::Vector2d(-b)})
    if (d.dot(n) > best.dot(n)) best = d;
  return {best.x(), best.y(), 0.0};
}

std::optional<FrontHandle> front_handle_of(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& normal) {
  if (points.size() < 16) return std::nullopt;
  FrontHandle h;
  h.normal = front_normal_of(points, normal);
  if (h.normal.squaredNorm() < 0.5) return std::nullopt;
  const Eigen::Vector2d n = h.normal.head<2>(), across(-n.y(), n.x());
  double front = -std::numeric_limits<double>::infinity();
  for (const auto& p : points)
    if (p.allFinite()) front = std::max(front, p.head<2>().dot(n));
  constexpr double kSlab = 0.005;
  std::array<int, 16> slabs{};
  for (const auto& p : points) {
    const double behind = front - p.head<2>().dot(n);
    if (p.allFinite() && behind < kSlab * static_cast<double>(slabs.size())) ++slabs[static_cast<std::size_t>(behind / kSlab)];
  }
  const auto densest = static_cast<std::size_t>(std::max_element(slabs.begin(), slabs.end()) - slabs.begin());
  if (densest < 2) return std::nullopt;  // nothing stands a centimetre out of the face
  // The face: the middle of that slab's points (its edges cut a plane of points anywhere).
  std::vector<double> in_face;
  for (const auto& p : points) {
    const double behind = front - p.head<2>().dot(n);
    if (p.allFinite() && behind >= 0.0 && static_cast<std::size_t>(behind / kSlab) == densest) in_face.push_back(p.head<2>().dot(n));
  }
  std::nth_element(in_face.begin(), in_face.begin() + static_cast<std::ptrdiff_t>(in_face.size() / 2), in_face.end());
  h.face = in_face[in_face.size() / 2];
  double face_lo = std::numeric_limits<double>::infinity(), face_hi = -face_lo, lo = face_lo, hi = -face_lo;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double s = p.head<2>().dot(n), l = p.head<2>().dot(across);
    if (s > h.face + kSlab) {
      h.points.push_back(p);
      lo = std::min(lo, l), hi = std::max(hi, l);
    } else if (s > h.face - kSlab) {
      face_lo = std::min(face_lo, l), face_hi = std::max(face_hi, l);
    }
  }
  if (h.points.size() < 8 || hi - lo >= 0.9 * (face_hi - face_lo)) return std::nullopt;
  constexpr double kThin = 0.0025;
  std::vector<int> thin(static_cast<std::size_t>((front - h.face) / kThin) + 1, 0);
  for (const auto& p : h.points)
    ++thin[std::min(thin.size() - 1, static_cast<std::size_t>((front - p.head<2>().dot(n)) / kThin))];
  const int dense = std::max(1, static_cast<int>(0.3 * *std::max_element(thin.begin(), thin.end())));
  std::size_t k = 0;
  while (k < thin.size() && thin[k] < dense) ++k;  // a stray point or two ahead of the bar
  while (k < thin.size() && thin[k] >= dense) ++k;
  h.depth = front - h.face;
  h.gap = std::max(0.0, h.depth - kThin * static_cast<double>(k));
  return h;
}

Eigen::Vector3d pixel_normal(const Eigen::Vector3d& p, const std::optional<Eigen::Vector3d>& right,
                             const std::optional<Eigen::Vector3d>& down, const Eigen::Vector3d& eye) {
  if (!right || !down) return Eigen::Vector3d::UnitZ();
  Eigen::Vector3d n = (*right - p).cross(*down - p);
  if (n.norm() <= 1e-12) return Eigen::Vector3d::UnitZ();
  n.normalize();
  return n.dot(eye - p) < 0 ? Eigen::Vector3d(-n) : n;
}

ObjectObservation observation_of(std::string name, PointCloud points) {
  ObjectObservation obs;
  obs.name = std::move(name);
  if (points.empty()) return obs;
  obs.aabb = Aabb::of(points.points);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), nsum = Eigen::Vector3d::Zero();
  for (const auto& p : points.points) sum += p;
  for (const auto& n : points.normals) nsum += n;
  obs.position = sum / static_cast<double>(points.size());
  obs.normal = nsum.norm() > 1e-9 ? Eigen::Vector3d(nsum.normalized()) : Eigen::Vector3d::UnitZ();
  obs.points = std::move(points);
  return obs;
}

}  // namespace vireskill
