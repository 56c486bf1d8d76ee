#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/gaussian_filter.hpp"
#include "vireskill/voxel/path_smoothing.hpp"

using namespace vireskill;

namespace {

// Brute-force squared distances: the definition, independent of the algorithm.
VoxelGrid<std::int32_t> brute_force_edt(const VoxelGrid<std::uint8_t>& f) {
  const GridShape s = f.shape();
  std::vector<VoxelIndex> feats;
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k)
        if (f(i, j, k)) feats.emplace_back(i, j, k);
  auto out = *VoxelGrid<std::int32_t>::create(s, 0);
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j)
      for (int k = 0; k < s.nz; ++k) {
        int best = 1 << 30;
        for (const auto& p : feats) best = std::min(best, (p - VoxelIndex(i, j, k)).squaredNorm());
        out(i, j, k) = best;
      }
  return out;
}

void check_edt(const VoxelGrid<std::uint8_t>& f) {
  VoxelGrid<std::int32_t> got;
  REQUIRE(squared_distance_transform(f, got).ok());
  const auto want = brute_force_edt(f);
  std::size_t bad = 0;
  for (std::size_t q = 0; q < want.size(); ++q) bad += got.data()[q] != want.data()[q];
  CHECK(bad == 0);
}

// Direct separable reference of scipy's filter: one full 1-D correlation per
// axis with the reflect rule written out, no zero skipping, no vectorisation.
VoxelGrid<double> reference_gaussian(const VoxelGrid<double>& in, const std::vector<double>& w) {
  const GridShape s = in.shape();
  const int r = static_cast<int>(w.size() / 2);
  auto reflect = [](long p, int n) {
    if (n == 1) return 0;
    while (p < 0 || p >= n) p = p < 0 ? -p - 1 : 2L * n - p - 1;
    return static_cast<int>(p);
  };
  VoxelGrid<double> cur = in, next = in;
  for (int axis = 0; axis < 3; ++axis) {
    const int n = s.dim(axis);
    for (int i = 0; i < s.nx; ++i)
      for (int j = 0; j < s.ny; ++j)
        for (int k = 0; k < s.nz; ++k) {
          int idx[3] = {i, j, k};
          auto at = [&](int p) {
            int v[3] = {i, j, k};
            v[axis] = reflect(p, n);
            return cur(v[0], v[1], v[2]);
          };
          const int p = idx[axis];
          double acc = at(p) * w[static_cast<std::size_t>(r)];
          for (int d = r; d >= 1; --d) acc += (at(p - d) + at(p + d)) * w[static_cast<std::size_t>(r - d)];
          next(i, j, k) = acc;
        }
    std::swap(cur, next);
  }
  return cur;
}

}  // namespace

TEST_CASE("EDT equals brute force for sparse and dense feature sets", "[voxel][edt]") {
  std::mt19937 rng(7);
  SECTION("a single voxel") {
    auto f = *VoxelGrid<std::uint8_t>::create({9, 11, 13}, 0);
    f(4, 0, 12) = 1;
    check_edt(f);
  }
  SECTION("a few scattered voxels (row-min passes)") {
    auto f = *VoxelGrid<std::uint8_t>::create({17, 12, 15}, 0);
    for (int t = 0; t < 6; ++t) f(rng() % 17, rng() % 12, rng() % 15) = 1;
    check_edt(f);
  }
  SECTION("many voxels (lower-envelope passes)") {
    auto f = *VoxelGrid<std::uint8_t>::create({26, 21, 19}, 0);
    for (auto& v : f.data()) v = (rng() % 100) < 7;
    check_edt(f);
  }
  SECTION("errors") {
    VoxelGrid<std::int32_t> out;
    CHECK(squared_distance_transform(*VoxelGrid<std::uint8_t>::create({4, 4, 4}, 0), out).error().code ==
          ErrorCode::invalid_argument);
    CHECK(squared_distance_transform(VoxelGrid<std::uint8_t>{}, out).error().code == ErrorCode::invalid_argument);
  }
}

TEST_CASE("distance_transform is the sqrt of the squared transform", "[voxel][edt]") {
  auto f = *VoxelGrid<std::uint8_t>::create({5, 6, 7}, 0);
  f(0, 0, 0) = 1;
  VoxelGrid<double> d;
  REQUIRE(distance_transform(f, d).ok());
  CHECK(d(4, 5, 6) == std::sqrt(16.0 + 25.0 + 36.0));
  CHECK(d(0, 0, 0) == 0.0);
}

TEST_CASE("Gaussian kernel follows scipy's construction", "[voxel][gaussian]") {
  auto k = gaussian_kernel(10.0, 4.0);
  REQUIRE(k.ok());
  REQUIRE(k->size() == 81);  // radius int(4 * 10 + 0.5) = 40
  double sum = 0.0;
  for (double v : *k) sum += v;
  CHECK(sum == Approx(1.0).epsilon(1e-15));
  for (std::size_t i = 0; i < 40; ++i) CHECK((*k)[i] == (*k)[80 - i]);
  CHECK((*k)[40] > (*k)[39]);
  CHECK(gaussian_kernel(0.0).error().code == ErrorCode::invalid_argument);
  CHECK(gaussian_kernel(1.0, -1.0).error().code == ErrorCode::invalid_argument);
  CHECK(gaussian_kernel(std::nan("")).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("Gaussian filter is bit-identical to the direct reference, for any thread count", "[voxel][gaussian]") {
  std::mt19937 rng(11);
  // Sizes below the kernel radius exercise repeated reflection; boxes near the
  // edges exercise mirrored taps; random values exercise the general path.
  for (GridShape s : {GridShape{20, 17, 23}, GridShape{7, 30, 5}, GridShape{1, 9, 12}}) {
    auto in = *VoxelGrid<double>::create(s, 0.0);
    in.fill_box({0, 2, 3}, {3, 5, 6}, 1.0);
    in.fill_box({s.nx - 2, s.ny - 3, 0}, {s.nx - 1, s.ny - 1, 2}, 0.5);
    for (int t = 0; t < 20; ++t) in(rng() % s.nx, rng() % s.ny, rng() % s.nz) = (rng() % 1000) / 999.0;
    const GaussianOptions opts{.sigma = 3.0, .truncate = 4.0, .threads = 1};
    const auto ref = reference_gaussian(in, *gaussian_kernel(opts.sigma, opts.truncate));
    VoxelGrid<double> one, all;
    REQUIRE(gaussian_filter(in, one, opts).ok());
    REQUIRE(gaussian_filter(in, all, GaussianOptions{.sigma = 3.0, .truncate = 4.0, .threads = 0}).ok());
    std::size_t differ_ref = 0, differ_threads = 0;
    for (std::size_t q = 0; q < ref.size(); ++q) {
      differ_ref += one.data()[q] != ref.data()[q];
      differ_threads += one.data()[q] != all.data()[q];
    }
    INFO("shape " << s.to_string());
    CHECK(differ_ref == 0);
    CHECK(differ_threads == 0);
  }
}

TEST_CASE("Gaussian filter handles empty input and rejects aliasing", "[voxel][gaussian]") {
  auto in = *VoxelGrid<double>::create({6, 6, 6}, 0.0);
  VoxelGrid<double> out;
  REQUIRE(gaussian_filter(in, out).ok());
  for (double v : out.data()) CHECK(v == 0.0);
  CHECK(gaussian_filter(in, in).error().code == ErrorCode::invalid_argument);
  CHECK(gaussian_filter(VoxelGrid<double>{}, out).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("Savitzky-Golay keeps polynomials up to its order, with even and odd windows", "[voxel][savgol]") {
  auto f = [](double t) { return Eigen::Vector3d(t, 0.1 * t * t - t, 0.01 * t * t * t + 2.0); };
  std::vector<Eigen::Vector3d> cubic;
  for (int i = 0; i < 37; ++i) cubic.push_back(f(i));
  for (int window : {20, 21, 4, 37}) {
    auto s = savgol_filter(cubic, window, 3);
    REQUIRE(s.ok());
    const int half = window / 2;
    const int n = static_cast<int>(cubic.size());
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      // scipy's even windows fit around the half sample after i; the 'interp'
      // edges evaluate their fitted polynomial at the sample itself.
      const bool interior = i >= half && i < n - half;
      const double t = (interior && window % 2 == 0) ? i + 0.5 : i;
      worst = std::max(worst, ((*s)[static_cast<std::size_t>(i)] - f(t)).cwiseAbs().maxCoeff());
    }
    INFO("window " << window);
    CHECK(worst < 1e-9);
  }
  // A non-polynomial signal is changed (the filter does something).
  std::vector<Eigen::Vector3d> zigzag;
  for (int i = 0; i < 30; ++i) zigzag.emplace_back(i % 2, 0.0, 0.0);
  auto z = savgol_filter(zigzag, 20, 3);
  REQUIRE(z.ok());
  CHECK(std::abs((*z)[15].x() - 0.5) < 0.2);
  CHECK(savgol_filter(cubic, 38, 3).error().code == ErrorCode::invalid_argument);
  CHECK(savgol_filter(cubic, 4, 4).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("path curvature of a circle is one over its radius", "[voxel][savgol]") {
  std::vector<Eigen::Vector3d> circle;
  const double r = 20.0;
  for (int i = 0; i < 200; ++i) {
    const double a = i * 0.01;
    circle.emplace_back(r * std::cos(a), r * std::sin(a), 3.0);
  }
  const auto k = path_curvature(circle);
  CHECK(k[100] == Approx(1.0 / r).epsilon(1e-3));
  std::vector<Eigen::Vector3d> still(4, Eigen::Vector3d(1, 2, 3));
  for (double v : path_curvature(still)) CHECK(v == 0.0);  // 0 / 0 -> 0
}
