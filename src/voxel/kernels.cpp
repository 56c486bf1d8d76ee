// The scans and row loops here are written to vectorise; GCC's -O2 cost
// model skips loops with unknown trip counts, so ask for it explicitly. This
// never reorders floating-point reductions (no -ffast-math), so results are unchanged.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-vectorize")
#pragma GCC optimize("vect-cost-model=dynamic")
#endif
#include "voxel/kernels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vireskill::voxel_detail {

int resolve_threads(int requested) {
#ifdef _OPENMP
  if (requested <= 0) return std::max(1, omp_get_num_procs());
  return requested;
#else
  (void)requested;
  return 1;
#endif
}

namespace {

inline std::size_t lin(const GridShape& s, int i, int j, int k) {
  return (static_cast<std::size_t>(i) * static_cast<std::size_t>(s.ny) + static_cast<std::size_t>(j)) *
             static_cast<std::size_t>(s.nz) +
         static_cast<std::size_t>(k);
}

typedef double v4d __attribute__((vector_size(32), aligned(8), may_alias));

// o[k] = c[k] * w0, then o[k] += (l[k] + r[k]) * w for every tap in order:
// exactly scipy's per-output operation order, vectorised across k (SIMD lanes
// are independent outputs, and no FMA is used, so results are bit-identical).
[[gnu::always_inline]] inline void row_kernel_body(double* __restrict o, const double* c, double w0, const RowTap* taps,
                                                   int ntaps, int len) {
  int k = 0;
  const v4d wv0 = {w0, w0, w0, w0};
  for (; k + 16 <= len; k += 16) {
    v4d a0 = *reinterpret_cast<const v4d*>(c + k) * wv0;
    v4d a1 = *reinterpret_cast<const v4d*>(c + k + 4) * wv0;
    v4d a2 = *reinterpret_cast<const v4d*>(c + k + 8) * wv0;
    v4d a3 = *reinterpret_cast<const v4d*>(c + k + 12) * wv0;
    for (int t = 0; t < ntaps; ++t) {
      const double* l = taps[t].left + k;
      const double* r = taps[t].right + k;
      const double w = taps[t].w;
      const v4d wv = {w, w, w, w};
      a0 += (*reinterpret_cast<const v4d*>(l) + *reinterpret_cast<const v4d*>(r)) * wv;
      a1 += (*reinterpret_cast<const v4d*>(l + 4) + *reinterpret_cast<const v4d*>(r + 4)) * wv;
      a2 += (*reinterpret_cast<const v4d*>(l + 8) + *reinterpret_cast<const v4d*>(r + 8)) * wv;
      a3 += (*reinterpret_cast<const v4d*>(l + 12) + *reinterpret_cast<const v4d*>(r + 12)) * wv;
    }
    *reinterpret_cast<v4d*>(o + k) = a0;
    *reinterpret_cast<v4d*>(o + k + 4) = a1;
    *reinterpret_cast<v4d*>(o + k + 8) = a2;
    *reinterpret_cast<v4d*>(o + k + 12) = a3;
  }
  for (; k + 4 <= len; k += 4) {
    v4d a0 = *reinterpret_cast<const v4d*>(c + k) * wv0;
    for (int t = 0; t < ntaps; ++t) {
      const double w = taps[t].w;
      const v4d wv = {w, w, w, w};
      a0 += (*reinterpret_cast<const v4d*>(taps[t].left + k) + *reinterpret_cast<const v4d*>(taps[t].right + k)) * wv;
    }
    *reinterpret_cast<v4d*>(o + k) = a0;
  }
  for (; k < len; ++k) {
    double acc = c[k] * w0;
    for (int t = 0; t < ntaps; ++t) acc += (taps[t].left[k] + taps[t].right[k]) * taps[t].w;
    o[k] = acc;
  }
}

__attribute__((target("avx2"))) void row_kernel_avx2(double* o, const double* c, double w0, const RowTap* taps,
                                                     int ntaps, int len) {
  row_kernel_body(o, c, w0, taps, ntaps, len);
}
void row_kernel_generic(double* o, const double* c, double w0, const RowTap* taps, int ntaps, int len) {
  row_kernel_body(o, c, w0, taps, ntaps, len);
}

// Whether this CPU runs the AVX2 clones (checked once; every kernel here dispatches on it).
bool have_avx2() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}
const bool kAvx2 = have_avx2();

using RowKernel = void (*)(double*, const double*, double, const RowTap*, int, int);
const RowKernel row_kernel = kAvx2 ? row_kernel_avx2 : row_kernel_generic;

// Taps for output position p along an axis whose source rows are non-zero
// where `nonzero` is set: outermost tap first, pairs of zero rows skipped.
// `ext[q + radius]` is the reflected index of position q (precomputed per
// pass: an integer modulo per tap dominated the passes).
inline int build_taps(RowTap* taps, int p, int radius, const int* ext, const unsigned char* nonzero, const double* w,
                      const double* const* rows, const double* zero_row) {
  int nt = 0;
  const int* centre = ext + p + radius;
  for (int d = radius; d >= 1; --d) {
    const int a = centre[-d];
    const int b = centre[d];
    const bool ain = nonzero[a] != 0, bin = nonzero[b] != 0;
    if (!ain && !bin) continue;
    taps[nt++] = {ain ? rows[a] : zero_row, bin ? rows[b] : zero_row, w[radius - d]};
  }
  return nt;
}

inline void reflect_table(std::vector<int>& ext, int n, int radius) {
  ext.resize(static_cast<std::size_t>(n) + 2 * static_cast<std::size_t>(radius));
  for (int q = -radius; q < n + radius; ++q) ext[static_cast<std::size_t>(q + radius)] = reflect_index(q, n);
}

inline bool row_nonzero(const double* r, int len) {
  for (int k = 0; k < len; ++k)
    if (r[k] != 0.0) return true;
  return false;
}

}  // namespace

Box gaussian_boxed(const double* in, const Box& in_box, double* out, const GridShape& shape,
                   const std::vector<double>& kernel, int threads, GaussianScratch& scratch) {
  if (in_box.empty()) return Box{};
  const int radius = static_cast<int>(kernel.size() / 2);
  const double* w = kernel.data();
  const double w0 = w[radius];
  const std::size_t n = shape.size();
  const int nx = shape.nx, ny = shape.ny, nz = shape.nz;
  if (scratch.pass_a.size() < n) scratch.pass_a.resize(n);
  if (scratch.pass_b.size() < n) scratch.pass_b.resize(n);
  const std::size_t max_row = static_cast<std::size_t>(std::max({nx, ny, nz}));
  if (scratch.zeros.size() < max_row + 16) scratch.zeros.assign(max_row + 16, 0.0);
  const double* zero_row = scratch.zeros.data();
  std::vector<GaussianThreadScratch>& per_thread = scratch.per_thread;
  if (per_thread.size() < static_cast<std::size_t>(threads)) per_thread.resize(static_cast<std::size_t>(threads));
  for (auto& t : per_thread) {
    t.taps.resize(static_cast<std::size_t>(radius) + 1);
    t.rows.resize(max_row);
    t.nonzero.resize(max_row);
  }
  auto thread_scratch = [&]() -> GaussianThreadScratch& {
#ifdef _OPENMP
    return per_thread[static_cast<std::size_t>(threads > 1 ? omp_get_thread_num() : 0)];
#else
    return per_thread[0];
#endif
  };

  std::vector<int> ext_x, ext_y, ext_z;
  reflect_table(ext_x, nx, radius);
  reflect_table(ext_y, ny, radius);
  reflect_table(ext_z, nz, radius);
  Box b = in_box;
  double* p0 = scratch.pass_a.data();
  double* p1 = scratch.pass_b.data();

  // Pass along x: rows (i, j, z-range of the box); x-sources flagged per column j.
  {
    const int zlo = b.lo[2], len = b.hi[2] - b.lo[2] + 1;
    const int olo = std::max(0, b.lo[0] - radius), ohi = std::min(nx - 1, b.hi[0] + radius);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j) {
      GaussianThreadScratch& ts = thread_scratch();
      for (int i = 0; i < nx; ++i) {
        const bool inside = i >= b.lo[0] && i <= b.hi[0];
        ts.rows[static_cast<std::size_t>(i)] = inside ? in + lin(shape, i, j, zlo) : zero_row;
        ts.nonzero[static_cast<std::size_t>(i)] = inside && row_nonzero(in + lin(shape, i, j, zlo), len);
      }
      for (int i = olo; i <= ohi; ++i) {
        const int nt = build_taps(ts.taps.data(), i, radius, ext_x.data(), ts.nonzero.data(), w, ts.rows.data(), zero_row);
        row_kernel(p0 + lin(shape, i, j, zlo), ts.rows[static_cast<std::size_t>(i)], w0, ts.taps.data(), nt, len);
      }
    }
    b.lo[0] = olo;
    b.hi[0] = ohi;
  }
  // Pass along y: rows (i, j, z-range); y-sources flagged per plane i.
  {
    const int zlo = b.lo[2], len = b.hi[2] - b.lo[2] + 1;
    const int olo = std::max(0, b.lo[1] - radius), ohi = std::min(ny - 1, b.hi[1] + radius);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int i = b.lo[0]; i <= b.hi[0]; ++i) {
      GaussianThreadScratch& ts = thread_scratch();
      for (int j = 0; j < ny; ++j) {
        const bool inside = j >= b.lo[1] && j <= b.hi[1];
        ts.rows[static_cast<std::size_t>(j)] = inside ? p0 + lin(shape, i, j, zlo) : zero_row;
        ts.nonzero[static_cast<std::size_t>(j)] = inside && row_nonzero(p0 + lin(shape, i, j, zlo), len);
      }
      for (int j = olo; j <= ohi; ++j) {
        const int nt = build_taps(ts.taps.data(), j, radius, ext_y.data(), ts.nonzero.data(), w, ts.rows.data(), zero_row);
        row_kernel(p1 + lin(shape, i, j, zlo), ts.rows[static_cast<std::size_t>(j)], w0, ts.taps.data(), nt, len);
      }
    }
    b.lo[1] = olo;
    b.hi[1] = ohi;
  }
  // Pass along z: each x-plane's (j, k) slab is transposed so that rows run
  // along y and the same row kernel applies; z-sources flagged per plane.
  {
    const int jlo = b.lo[1], lj = b.hi[1] - b.lo[1] + 1;
    const int olo = std::max(0, b.lo[2] - radius), ohi = std::min(nz - 1, b.hi[2] + radius);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int i = b.lo[0]; i <= b.hi[0]; ++i) {
      GaussianThreadScratch& ts = thread_scratch();
      ts.slab_in.resize(static_cast<std::size_t>(nz) * static_cast<std::size_t>(lj));
      ts.slab_out.resize(static_cast<std::size_t>(nz) * static_cast<std::size_t>(lj));
      double* tin = ts.slab_in.data();
      double* tout = ts.slab_out.data();
      for (int k = 0; k < nz; ++k) ts.nonzero[static_cast<std::size_t>(k)] = 0;
      for (int jj = 0; jj < lj; ++jj) {
        const double* src = p1 + lin(shape, i, jlo + jj, 0);
        for (int k = b.lo[2]; k <= b.hi[2]; ++k) {
          const double v = src[k];
          tin[static_cast<std::size_t>(k) * static_cast<std::size_t>(lj) + static_cast<std::size_t>(jj)] = v;
          if (v != 0.0) ts.nonzero[static_cast<std::size_t>(k)] = 1;
        }
      }
      for (int k = 0; k < nz; ++k)
        ts.rows[static_cast<std::size_t>(k)] =
            ts.nonzero[static_cast<std::size_t>(k)] ? tin + static_cast<std::size_t>(k) * static_cast<std::size_t>(lj)
                                                    : zero_row;
      for (int k = olo; k <= ohi; ++k) {
        const int nt = build_taps(ts.taps.data(), k, radius, ext_z.data(), ts.nonzero.data(), w, ts.rows.data(), zero_row);
        row_kernel(tout + static_cast<std::size_t>(k) * static_cast<std::size_t>(lj), ts.rows[static_cast<std::size_t>(k)],
                   w0, ts.taps.data(), nt, lj);
      }
      for (int jj = 0; jj < lj; ++jj) {
        double* dst = out + lin(shape, i, jlo + jj, 0);
        for (int k = olo; k <= ohi; ++k)
          dst[k] = tout[static_cast<std::size_t>(k) * static_cast<std::size_t>(lj) + static_cast<std::size_t>(jj)];
      }
    }
    b.lo[2] = olo;
    b.hi[2] = ohi;
  }
  return b;
}

namespace {
typedef long long v4l __attribute__((vector_size(32)));
}  // namespace

namespace {

// The scans' bodies, compiled twice: for AVX2 (where 256-bit compares are
// instructions) and portably. Without AVX2, GCC lowers these vector types to
// scalar code with stack spills, ~15x slower than the plain loops below.
[[gnu::always_inline]] inline RowScan scan_affordance_vector(const double* r, std::uint8_t* f, int n) {
  v4l bad = {0, 0, 0, 0}, any = {0, 0, 0, 0};
  const v4d one = {1.0, 1.0, 1.0, 1.0}, zero = {0.0, 0.0, 0.0, 0.0};
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const v4d v = *reinterpret_cast<const v4d*>(r + k);
    bad |= ~((v - v) == zero);  // v - v is 0 only for finite v
    const v4l t = v == one;
    any |= t;
    for (int m = 0; m < 4; ++m) f[k + m] = static_cast<std::uint8_t>(t[m] & 1);
  }
  RowScan out{(bad[0] | bad[1] | bad[2] | bad[3]) != 0, (any[0] | any[1] | any[2] | any[3]) != 0};
  for (; k < n; ++k) {
    out.bad = out.bad || !(r[k] - r[k] == 0.0);
    f[k] = r[k] == 1.0;
    out.any = out.any || f[k];
  }
  return out;
}
// `any`: a value is non-zero (obstacles) or, with kTargets, equals 1.
template <bool kTargets>
[[gnu::always_inline]] inline RowScan scan_any_vector(const double* r, int n) {
  v4l bad = {0, 0, 0, 0}, any = {0, 0, 0, 0};
  const v4d zero = {0.0, 0.0, 0.0, 0.0}, one = {1.0, 1.0, 1.0, 1.0};
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const v4d v = *reinterpret_cast<const v4d*>(r + k);
    bad |= ~((v - v) == zero);
    if constexpr (kTargets) any |= v == one;
    else any |= v != zero;
  }
  RowScan out{(bad[0] | bad[1] | bad[2] | bad[3]) != 0, (any[0] | any[1] | any[2] | any[3]) != 0};
  for (; k < n; ++k) {
    out.bad = out.bad || !(r[k] - r[k] == 0.0);
    out.any = out.any || (kTargets ? r[k] == 1.0 : r[k] != 0.0);
  }
  return out;
}

__attribute__((target("avx2"))) RowScan scan_affordance_avx2(const double* r, std::uint8_t* f, int n) {
  return scan_affordance_vector(r, f, n);
}
__attribute__((target("avx2"))) RowScan scan_obstacle_avx2(const double* r, int n) {
  return scan_any_vector<false>(r, n);
}
__attribute__((target("avx2"))) RowScan scan_target_avx2(const double* r, int n) { return scan_any_vector<true>(r, n); }
RowScan scan_affordance_portable(const double* r, std::uint8_t* f, int n) {
  bool bad = false, any = false;
  for (int k = 0; k < n; ++k) {
    const double v = r[k];
    bad |= !(v - v == 0.0);
    const bool t = v == 1.0;
    f[k] = t;
    any |= t;
  }
  return {bad, any};
}
template <bool kTargets>
RowScan scan_any_portable(const double* r, int n) {
  bool bad = false, any = false;
  for (int k = 0; k < n; ++k) {
    bad |= !(r[k] - r[k] == 0.0);
    any |= kTargets ? r[k] == 1.0 : r[k] != 0.0;
  }
  return {bad, any};
}

}  // namespace

RowScan scan_affordance_row(const double* r, std::uint8_t* f, int n) {
  return kAvx2 ? scan_affordance_avx2(r, f, n) : scan_affordance_portable(r, f, n);
}

RowScan scan_obstacle_row(const double* r, int n) {
  return kAvx2 ? scan_obstacle_avx2(r, n) : scan_any_portable<false>(r, n);
}

RowScan scan_target_row(const double* r, int n) {
  return kAvx2 ? scan_target_avx2(r, n) : scan_any_portable<true>(r, n);
}

namespace {

// 1-D lower envelope of parabolas (Felzenszwalb & Huttenlocher): out[p] =
// min over sites q of f[q] + (p - q)^2, sites given in increasing order.
void envelope_1d(const int* site_pos, const std::int64_t* site_val, int nsites, int n, std::int32_t* out,
                 std::ptrdiff_t out_stride, std::vector<int>& v, std::vector<double>& z) {
  v.resize(static_cast<std::size_t>(nsites));
  z.resize(static_cast<std::size_t>(nsites) + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  auto key = [&](int idx) {
    const double q = site_pos[idx];
    return static_cast<double>(site_val[idx]) + q * q;
  };
  for (int s = 1; s < nsites; ++s) {
    double inter = 0.0;
    for (;;) {
      const int t = v[static_cast<std::size_t>(k)];
      inter = (key(s) - key(t)) / (2.0 * (site_pos[s] - site_pos[t]));
      if (inter <= z[static_cast<std::size_t>(k)] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (inter <= z[static_cast<std::size_t>(k)]) {  // k == 0 and the new site dominates everything so far
      v[0] = s;
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    ++k;
    v[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k)] = inter;
    z[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int p = 0; p < n; ++p) {
    while (z[static_cast<std::size_t>(k) + 1] < p) ++k;
    const int t = v[static_cast<std::size_t>(k)];
    const std::int64_t dp = p - site_pos[t];
    out[p * out_stride] = static_cast<std::int32_t>(site_val[t] + dp * dp);
  }
}

// Sites with few members are combined row by row (vectorisable min); many
// sites use the envelope per line.
constexpr int row_min_max_sites = 16;

}  // namespace

void squared_edt(const std::uint8_t* feature, const Box& fb, std::int32_t* out, const GridShape& s,
                 EdtScratch& scratch, int threads) {
  const std::size_t n = s.size();
  if (scratch.pass_a.size() < n) scratch.pass_a.resize(n);
  if (scratch.pass_b.size() < n) scratch.pass_b.resize(n);
  std::int32_t* a = scratch.pass_a.data();
  std::int32_t* bbuf = scratch.pass_b.data();
  const int nx = s.nx, ny = s.ny, nz = s.nz;

  // Which (i, j) lines hold a feature; pass 1 along z for those lines only.
  std::vector<unsigned char>& line_has = scratch.plane_has_feature;
  line_has.assign(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), 0);
  for (int i = fb.lo[0]; i <= fb.hi[0]; ++i)
    for (int j = fb.lo[1]; j <= fb.hi[1]; ++j) {
      const std::uint8_t* f = feature + lin(s, i, j, 0);
      std::int32_t* o = a + lin(s, i, j, 0);
      int last = -1;
      for (int k = 0; k < nz; ++k) {
        if (f[k]) last = k;
        o[k] = last < 0 ? edt_infinity : (k - last);
      }
      if (last < 0) continue;
      line_has[static_cast<std::size_t>(i) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(j)] = 1;
      int next = -1;
      for (int k = nz - 1; k >= 0; --k) {
        if (f[k]) next = k;
        const int dn = next < 0 ? edt_infinity : (next - k);
        const int d = std::min(o[k], dn);
        o[k] = d * d;
      }
    }

  // Pass 2 along y, plane by plane (only planes with a feature line).
  std::vector<int>& planes = scratch.planes;
  planes.clear();
  std::vector<int>& rows = scratch.rows;
  for (int i = fb.lo[0]; i <= fb.hi[0]; ++i) {
    rows.clear();
    for (int j = fb.lo[1]; j <= fb.hi[1]; ++j)
      if (line_has[static_cast<std::size_t>(i) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(j)])
        rows.push_back(j);
    if (rows.empty()) continue;
    planes.push_back(i);
    const int nr = static_cast<int>(rows.size());
    if (nr <= row_min_max_sites) {
      for (int j = 0; j < ny; ++j) {
        std::int32_t* o = bbuf + lin(s, i, j, 0);
        for (int r = 0; r < nr; ++r) {
          const std::int32_t* src = a + lin(s, i, rows[static_cast<std::size_t>(r)], 0);
          const std::int32_t c = (j - rows[static_cast<std::size_t>(r)]) * (j - rows[static_cast<std::size_t>(r)]);
          if (r == 0) {
            for (int k = 0; k < nz; ++k) o[k] = src[k] + c;
          } else {
            for (int k = 0; k < nz; ++k) o[k] = std::min(o[k], src[k] + c);
          }
        }
      }
    } else {
      std::vector<std::int64_t> vals(static_cast<std::size_t>(nr));
      std::vector<int> v;
      std::vector<double> z;
      for (int k = 0; k < nz; ++k) {
        for (int r = 0; r < nr; ++r) vals[static_cast<std::size_t>(r)] = a[lin(s, i, rows[static_cast<std::size_t>(r)], k)];
        envelope_1d(rows.data(), vals.data(), nr, ny, bbuf + lin(s, i, 0, k), nz, v, z);
      }
    }
  }

  // Pass 3 along x over every (j, k) line.
  const int np = static_cast<int>(planes.size());
  const std::size_t plane = static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  if (np <= row_min_max_sites) {
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
    for (int i = 0; i < nx; ++i) {
      std::int32_t* o = out + static_cast<std::size_t>(i) * plane;
      for (int r = 0; r < np; ++r) {
        const int pi = planes[static_cast<std::size_t>(r)];
        const std::int32_t* src = bbuf + static_cast<std::size_t>(pi) * plane;
        const std::int32_t c = (i - pi) * (i - pi);
        if (r == 0) {
          for (std::size_t q = 0; q < plane; ++q) o[q] = src[q] + c;
        } else {
          for (std::size_t q = 0; q < plane; ++q) o[q] = std::min(o[q], src[q] + c);
        }
      }
    }
  } else {
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
      std::vector<std::int64_t> vals(static_cast<std::size_t>(np));
      std::vector<int> v;
      std::vector<double> z;
#pragma omp for schedule(static)
      for (long q = 0; q < static_cast<long>(plane); ++q) {
        for (int r = 0; r < np; ++r)
          vals[static_cast<std::size_t>(r)] = bbuf[static_cast<std::size_t>(planes[static_cast<std::size_t>(r)]) * plane +
                                                   static_cast<std::size_t>(q)];
        envelope_1d(planes.data(), vals.data(), np, nx, out + q, static_cast<std::ptrdiff_t>(plane), v, z);
      }
    }
  }
}

}  // namespace vireskill::voxel_detail
