#include "vireskill/voxel/path_smoothing.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace vireskill {
namespace {

using LMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using LVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

// scipy.signal.savgol_coeffs(w, p, use='conv'): minimum-norm least-squares
// solution of A c = e0 with A[r][k] = x_k^r, x_k = (w - 1) / 2 - k. Long
// double keeps the normal equations well within the 1e-6 path tolerance.
std::vector<long double> savgol_coeffs(int w, int p) {
  LMatrix a(p + 1, w);
  for (int k = 0; k < w; ++k) {
    const long double x = static_cast<long double>(w - 1) / 2.0L - k;
    long double v = 1.0L;
    for (int r = 0; r <= p; ++r) {
      a(r, k) = v;
      v *= x;
    }
  }
  LVector e = LVector::Zero(p + 1);
  e(0) = 1.0L;
  const LMatrix gram = a * a.transpose();
  const LVector y = gram.ldlt().solve(e);
  const LVector c = a.transpose() * y;
  return std::vector<long double>(c.data(), c.data() + c.size());
}

// numpy.polyfit over t = 0..w-1 of `ys`, evaluated at t_eval (least squares
// in a centred basis; the fitted values do not depend on the basis).
void fit_edge(const std::vector<Eigen::Vector3d>& pts, int window_start, int w, int p, int eval_begin, int eval_end,
              std::vector<Eigen::Vector3d>& out) {
  const long double centre = static_cast<long double>(w - 1) / 2.0L;
  LMatrix v(w, p + 1);
  for (int t = 0; t < w; ++t) {
    long double x = 1.0L;
    for (int r = 0; r <= p; ++r) {
      v(t, r) = x;
      x *= (static_cast<long double>(t) - centre);
    }
  }
  const LMatrix normal = v.transpose() * v;
  const auto ldlt = normal.ldlt();
  for (int axis = 0; axis < 3; ++axis) {
    LVector y(w);
    for (int t = 0; t < w; ++t) y(t) = pts[static_cast<std::size_t>(window_start + t)][axis];
    const LVector coef = ldlt.solve(v.transpose() * y);
    for (int t = eval_begin; t < eval_end; ++t) {
      long double x = 1.0L, val = 0.0L;
      for (int r = 0; r <= p; ++r) {
        val += coef(r) * x;
        x *= (static_cast<long double>(t) - centre);
      }
      out[static_cast<std::size_t>(window_start + t)][axis] = static_cast<double>(val);
    }
  }
}

std::vector<double> gradient(const std::vector<double>& f) {
  const std::size_t n = f.size();
  std::vector<double> g(n, 0.0);
  if (n < 2) return g;
  g[0] = f[1] - f[0];
  g[n - 1] = f[n - 1] - f[n - 2];
  for (std::size_t i = 1; i + 1 < n; ++i) g[i] = (f[i + 1] - f[i - 1]) / 2.0;
  return g;
}

}  // namespace

Result<std::vector<Eigen::Vector3d>> savgol_filter(const std::vector<Eigen::Vector3d>& points, int window_length,
                                                   int polyorder) {
  const int n = static_cast<int>(points.size());
  if (window_length < 1 || window_length > n)
    return make_error(ErrorCode::invalid_argument, "savgol_filter: window_length must be in [1, number of points]");
  if (polyorder < 0 || polyorder >= window_length)
    return make_error(ErrorCode::invalid_argument, "savgol_filter: polyorder must be in [0, window_length)");
  for (const auto& p : points)
    if (!p.allFinite()) return make_error(ErrorCode::invalid_argument, "savgol_filter: non-finite point");
  const int w = window_length;
  const int half = w / 2;
  const std::vector<long double> c = savgol_coeffs(w, polyorder);
  std::vector<Eigen::Vector3d> out(points.size(), Eigen::Vector3d::Zero());
  // Interior: scipy's convolve1d puts tap k on sample i + w/2 - k (even windows too).
  for (int i = half; i < n - half; ++i)
    for (int axis = 0; axis < 3; ++axis) {
      long double acc = 0.0L;
      for (int k = 0; k < w; ++k) acc += c[static_cast<std::size_t>(k)] * points[static_cast<std::size_t>(i + half - k)][axis];
      out[static_cast<std::size_t>(i)][axis] = static_cast<double>(acc);
    }
  if (half > 0) {
    fit_edge(points, 0, w, polyorder, 0, half, out);
    fit_edge(points, n - w, w, polyorder, w - half, w, out);
  }
  return out;
}

std::vector<double> path_curvature(const std::vector<Eigen::Vector3d>& points) {
  const std::size_t n = points.size();
  std::vector<double> curv(n, 0.0);
  if (n < 2) return curv;
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = points[i].x();
    y[i] = points[i].y();
    z[i] = points[i].z();
  }
  const auto dx = gradient(x), dy = gradient(y), dz = gradient(z);
  const auto ddx = gradient(dx), ddy = gradient(dy), ddz = gradient(dz);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = ddy[i] * dx[i] - ddx[i] * dy[i];
    const double b = ddz[i] * dx[i] - ddx[i] * dz[i];
    const double c = ddz[i] * dy[i] - ddy[i] * dz[i];
    const double num = std::sqrt(a * a + b * b + c * c);
    const double den = std::pow(dx[i] * dx[i] + dy[i] * dy[i] + dz[i] * dz[i], 1.5);
    const double k = num / den;
    curv[i] = std::isnan(k) ? 0.0 : k;
  }
  return curv;
}

}  // namespace vireskill
