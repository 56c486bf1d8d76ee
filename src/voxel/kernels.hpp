#pragma once
// Private kernels of the voxel module: box-restricted EDT and Gaussian passes
// that the public filters and the ValueMapOptimiser share. All buffers are
// caller-owned so a workspace can reuse them across calls.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "vireskill/voxel/buffer_pool.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill::voxel_detail {

/// Inclusive index box; empty when any hi < lo.
struct Box {
  int lo[3] = {0, 0, 0};
  int hi[3] = {-1, -1, -1};
  [[nodiscard]] bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
  [[nodiscard]] bool contains(int i, int j, int k) const {
    return i >= lo[0] && i <= hi[0] && j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2];
  }
  void include(int i, int j, int k) {
    const int v[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
      if (hi[a] < lo[a]) {
        lo[a] = hi[a] = v[a];
      } else {
        lo[a] = v[a] < lo[a] ? v[a] : lo[a];
        hi[a] = v[a] > hi[a] ? v[a] : hi[a];
      }
    }
  }
  [[nodiscard]] static Box whole(const GridShape& s) { return Box{{0, 0, 0}, {s.nx - 1, s.ny - 1, s.nz - 1}}; }
};

/// One pair of source rows (either may be the zero row) and its weight.
struct RowTap {
  const double* left;
  const double* right;
  double w;
};

/// Per-thread buffers of the Gaussian passes.
struct GaussianThreadScratch {
  std::vector<RowTap> taps;
  std::vector<const double*> rows;
  std::vector<unsigned char> nonzero;
  std::vector<double> slab_in, slab_out;
};

struct GaussianScratch {
  voxel_pool::PooledVector<double> pass_a;  // full-grid buffers between passes
  voxel_pool::PooledVector<double> pass_b;
  std::vector<double> zeros;   // a zero row for taps outside the box
  std::vector<GaussianThreadScratch> per_thread;
};

/// scipy's 'reflect' index for any integer position (period 2n).
[[nodiscard]] inline int reflect_index(long p, int n) {
  if (n == 1) return 0;
  const long period = 2L * n;
  long m = p % period;
  if (m < 0) m += period;
  return static_cast<int>(m < n ? m : period - 1 - m);
}

/// Three separable passes (axis 0, 1, 2) of `kernel` (taps -r..r) over `in`,
/// whose voxels outside `in_box` must be treated as exact zeros (they are not
/// read). Writes `out` only inside the returned box; everything outside it is
/// exactly zero. `out` must hold shape.size() values.
Box gaussian_boxed(const double* in, const Box& in_box, double* out, const GridShape& shape,
                   const std::vector<double>& kernel, int threads, GaussianScratch& scratch);

struct EdtScratch {
  voxel_pool::PooledVector<std::int32_t> pass_a;
  voxel_pool::PooledVector<std::int32_t> pass_b;
  std::vector<unsigned char> plane_has_feature;
  std::vector<int> planes;
  std::vector<int> rows;
};

inline constexpr std::int32_t edt_infinity = 1 << 29;

/// Exact squared EDT to the voxels where `feature` != 0; `feature_box` must
/// bound every feature voxel and must not be empty. Writes every voxel of `out`.
void squared_edt(const std::uint8_t* feature, const Box& feature_box, std::int32_t* out, const GridShape& shape,
                 EdtScratch& scratch, int threads);

/// numpy's pairwise summation (8-way unrolled blocks of at most 128 values),
/// which numpy's sum() uses; the order matters for bit-identical results.
inline double numpy_pairwise_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double res = 0.0;
    for (std::size_t i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8)
      for (std::size_t j = 0; j < 8; ++j) r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_pairwise_sum(a, n2) + numpy_pairwise_sum(a + n2, n - n2);
}

/// Row scans for input validation: `bad` when a value is NaN or infinite,
/// `any` when a value equals 1 (affordance; the flags go to `feature`) or is
/// non-zero (obstacles).
struct RowScan {
  bool bad = false;
  bool any = false;
};
RowScan scan_affordance_row(const double* row, std::uint8_t* feature, int n);
RowScan scan_obstacle_row(const double* row, int n);
/// As scan_affordance_row without writing a mask: `any` when a value equals 1.
RowScan scan_target_row(const double* row, int n);

/// Number of OpenMP threads to use for `requested` (0 = all cores); 1 without OpenMP.
int resolve_threads(int requested);

}  // namespace vireskill::voxel_detail
