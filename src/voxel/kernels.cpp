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

struct PassTap {
  int left;
  int right;
  int d;
  bool left_in;
  bool right_in;
};

struct PassTable {
  std::vector<int> begin;
  std::vector<PassTap> taps;
};

// Tap lists for every output position of a pass along an axis of length n
// whose non-zero sources lie in [lo, hi]: from the outermost tap inwards,
// keeping only pairs with at least one source inside the box.
void build_pass_table(PassTable& t, int n, int lo, int hi, int radius) {
  t.begin.assign(static_cast<std::size_t>(n) + 1, 0);
  t.taps.clear();
  for (int p = 0; p < n; ++p) {
    t.begin[static_cast<std::size_t>(p)] = static_cast<int>(t.taps.size());
    for (int d = radius; d >= 1; --d) {
      const int a = reflect_index(static_cast<long>(p) - d, n);
      const int b = reflect_index(static_cast<long>(p) + d, n);
      const bool ain = a >= lo && a <= hi;
      const bool bin = b >= lo && b <= hi;
      if (ain || bin) t.taps.push_back({a, b, d, ain, bin});
    }
  }
  t.begin[static_cast<std::size_t>(n)] = static_cast<int>(t.taps.size());
}

inline std::size_t lin(const GridShape& s, int i, int j, int k) {
  return (static_cast<std::size_t>(i) * static_cast<std::size_t>(s.ny) + static_cast<std::size_t>(j)) *
             static_cast<std::size_t>(s.nz) +
         static_cast<std::size_t>(k);
}

// Pass along axis 0 or 1: whole rows along z are combined, so the inner loop
// is contiguous and vectorises while each output keeps scipy's order.
void row_pass(const double* in, const Box& b, double* out, const GridShape& s, int axis, const PassTable& t,
              const double* w, int radius, const double* zeros, int out_lo, int out_hi, int threads) {
  const int len = b.hi[2] - b.lo[2] + 1;
  const int outer_lo = axis == 0 ? out_lo : b.lo[0];
  const int outer_hi = axis == 0 ? out_hi : b.hi[0];
  const double w0 = w[radius];
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (int i = outer_lo; i <= outer_hi; ++i) {
    const int mid_lo = axis == 0 ? b.lo[1] : out_lo;
    const int mid_hi = axis == 0 ? b.hi[1] : out_hi;
    for (int j = mid_lo; j <= mid_hi; ++j) {
      const int p = axis == 0 ? i : j;  // position along the filtered axis
      double* o = out + lin(s, i, j, b.lo[2]);
      const bool centre_in = p >= b.lo[axis] && p <= b.hi[axis];
      if (centre_in) {
        const double* c = in + lin(s, i, j, b.lo[2]);
        for (int k = 0; k < len; ++k) o[k] = c[k] * w0;
      } else {
        for (int k = 0; k < len; ++k) o[k] = 0.0;
      }
      const int tb = t.begin[static_cast<std::size_t>(p)];
      const int te = t.begin[static_cast<std::size_t>(p) + 1];
      for (int ti = tb; ti < te; ++ti) {
        const PassTap& tap = t.taps[static_cast<std::size_t>(ti)];
        const double* l = tap.left_in ? in + (axis == 0 ? lin(s, tap.left, j, b.lo[2]) : lin(s, i, tap.left, b.lo[2]))
                                      : zeros;
        const double* r = tap.right_in
                              ? in + (axis == 0 ? lin(s, tap.right, j, b.lo[2]) : lin(s, i, tap.right, b.lo[2]))
                              : zeros;
        const double wd = w[radius - tap.d];
        for (int k = 0; k < len; ++k) o[k] += (l[k] + r[k]) * wd;
      }
    }
  }
}

// Pass along axis 2 (contiguous lines): each line is copied into a buffer
// that is zero outside the box, so reflected taps can read it directly.
void line_pass(const double* in, const Box& b, double* out, const GridShape& s, const PassTable& t, const double* w,
               int radius, std::vector<double>& line_buffers, int out_lo, int out_hi, int threads) {
  const int n = s.nz;
  line_buffers.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(threads), 0.0);
  const double w0 = w[radius];
  const int rows = b.hi[1] - b.lo[1] + 1;
  const int planes = b.hi[0] - b.lo[0] + 1;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (int q = 0; q < planes * rows; ++q) {
#ifdef _OPENMP
    const int tid = threads > 1 ? omp_get_thread_num() : 0;
#else
    const int tid = 0;
#endif
    double* line = line_buffers.data() + static_cast<std::size_t>(tid) * static_cast<std::size_t>(n);
    const int i = b.lo[0] + q / rows;
    const int j = b.lo[1] + q % rows;
    const double* src = in + lin(s, i, j, 0);
    for (int k = b.lo[2]; k <= b.hi[2]; ++k) line[k] = src[k];
    double* o = out + lin(s, i, j, 0);
    for (int k = out_lo; k <= out_hi; ++k) {
      double acc = line[k] * w0;
      const int tb = t.begin[static_cast<std::size_t>(k)];
      const int te = t.begin[static_cast<std::size_t>(k) + 1];
      for (int ti = tb; ti < te; ++ti) {
        const PassTap& tap = t.taps[static_cast<std::size_t>(ti)];
        acc += (line[tap.left] + line[tap.right]) * w[radius - tap.d];
      }
      o[k] = acc;
    }
    for (int k = b.lo[2]; k <= b.hi[2]; ++k) line[k] = 0.0;  // leave the buffer zero for the next line
  }
}

}  // namespace

Box gaussian_boxed(const double* in, const Box& in_box, double* out, const GridShape& shape,
                   const std::vector<double>& kernel, int threads, GaussianScratch& scratch) {
  if (in_box.empty()) return Box{};
  const int radius = static_cast<int>(kernel.size() / 2);
  const double* w = kernel.data();
  const std::size_t n = shape.size();
  if (scratch.pass_a.size() < n) scratch.pass_a.resize(n);
  if (scratch.pass_b.size() < n) scratch.pass_b.resize(n);
  const std::size_t max_row = static_cast<std::size_t>(std::max({shape.nx, shape.ny, shape.nz}));
  if (scratch.zeros.size() < max_row) scratch.zeros.assign(max_row, 0.0);

  PassTable table;
  Box b = in_box;
  // Axis 0: in -> pass_a.
  {
    const int lo = std::max(0, b.lo[0] - radius), hi = std::min(shape.nx - 1, b.hi[0] + radius);
    build_pass_table(table, shape.nx, b.lo[0], b.hi[0], radius);
    row_pass(in, b, scratch.pass_a.data(), shape, 0, table, w, radius, scratch.zeros.data(), lo, hi, threads);
    b.lo[0] = lo;
    b.hi[0] = hi;
  }
  // Axis 1: pass_a -> pass_b.
  {
    const int lo = std::max(0, b.lo[1] - radius), hi = std::min(shape.ny - 1, b.hi[1] + radius);
    build_pass_table(table, shape.ny, b.lo[1], b.hi[1], radius);
    row_pass(scratch.pass_a.data(), b, scratch.pass_b.data(), shape, 1, table, w, radius, scratch.zeros.data(), lo,
             hi, threads);
    b.lo[1] = lo;
    b.hi[1] = hi;
  }
  // Axis 2: pass_b -> out.
  {
    const int lo = std::max(0, b.lo[2] - radius), hi = std::min(shape.nz - 1, b.hi[2] + radius);
    build_pass_table(table, shape.nz, b.lo[2], b.hi[2], radius);
    line_pass(scratch.pass_b.data(), b, out, shape, table, w, radius, scratch.lines, lo, hi, threads);
    b.lo[2] = lo;
    b.hi[2] = hi;
  }
  return b;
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
  std::vector<int> planes;
  for (int i = fb.lo[0]; i <= fb.hi[0]; ++i) {
    std::vector<int> rows;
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
