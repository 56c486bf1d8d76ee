#pragma once
// VoxelGrid<T>: a dense, contiguous 3-D array of voxels in C order
// (index (i, j, k) -> (i * ny + j) * nz + k; x slowest, z fastest), the same
// memory order as VoxPoser's numpy maps, so filters and golden files agree.
//
// Two kinds of access:
//  * unchecked operator()(i, j, k) for kernels (asserted in debug builds);
//  * checked / clamped access and Python-like slice fills for code that
//    handles untrusted indices (the LMP interpreter's `m[x, y, z] = 1`,
//    `m[a:b, :, z] = v`): these never touch memory outside the grid.

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/voxel/buffer_pool.hpp"

namespace vireskill {

/// Integer voxel coordinates (i, j, k) along (x, y, z).
using VoxelIndex = Eigen::Vector3i;

/// The number of voxels along x, y and z.
struct GridShape {
  int nx = 0;
  int ny = 0;
  int nz = 0;

  /// Largest grid we accept: 512^3 voxels (1 GiB of doubles) guards against
  /// accidental huge allocations from untrusted sizes.
  static constexpr std::size_t max_voxels = std::size_t{512} * 512 * 512;

  [[nodiscard]] static constexpr GridShape cube(int n) { return {n, n, n}; }
  [[nodiscard]] constexpr std::size_t size() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  [[nodiscard]] constexpr int dim(int axis) const { return axis == 0 ? nx : (axis == 1 ? ny : nz); }
  [[nodiscard]] constexpr bool valid() const { return nx > 0 && ny > 0 && nz > 0 && size() <= max_voxels; }
  [[nodiscard]] bool contains(const VoxelIndex& v) const {
    return v.x() >= 0 && v.y() >= 0 && v.z() >= 0 && v.x() < nx && v.y() < ny && v.z() < nz;
  }
  [[nodiscard]] VoxelIndex clamp(const VoxelIndex& v) const {
    return {std::clamp(v.x(), 0, nx - 1), std::clamp(v.y(), 0, ny - 1), std::clamp(v.z(), 0, nz - 1)};
  }
  /// "100x100x100"
  [[nodiscard]] std::string to_string() const {
    return std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz);
  }
  friend constexpr bool operator==(const GridShape&, const GridShape&) = default;
};

/// One axis of a slice fill, with Python slice semantics (`a:b:s`, negative
/// indices count from the end, out-of-range bounds are clipped), or a single
/// index (`x`), which VoxPoser's indexing wrapper rounds and clamps into the grid.
struct Slice {
  std::optional<long> start;  ///< empty = from the beginning
  std::optional<long> stop;   ///< empty = to the end
  long step = 1;              ///< must be >= 1 (negative steps are not supported)
  bool single = false;        ///< true: `start` is one index, clamped to [0, n - 1]

  [[nodiscard]] static Slice all() { return {}; }
  [[nodiscard]] static Slice index(long i) { return {i, std::nullopt, 1, true}; }
  [[nodiscard]] static Slice range(std::optional<long> a, std::optional<long> b, long s = 1) { return {a, b, s, false}; }
};

/// Round half to even, like numpy.round / Python round (the current FP
/// rounding mode must be the default, round-to-nearest).
[[nodiscard]] inline double round_half_even(double x) { return std::nearbyint(x); }

/// Rounds each coordinate half to even, then clamps into `shape` (VoxPoser's
/// indexing rule for LLM-computed coordinates). Non-finite input maps to 0.
[[nodiscard]] inline VoxelIndex round_clamp(const Eigen::Vector3d& p, const GridShape& shape) {
  VoxelIndex v;
  for (int a = 0; a < 3; ++a) {
    const double r = std::isfinite(p[a]) ? round_half_even(p[a]) : 0.0;
    const double c = std::clamp(r, 0.0, static_cast<double>(shape.dim(a) - 1));
    v[a] = static_cast<int>(c);
  }
  return v;
}

template <class T>
class VoxelGrid {
 public:
  using value_type = T;

  /// An empty grid (shape 0x0x0); call reshape() or use create().
  VoxelGrid() = default;

  /// A grid of `shape` with every voxel set to `value`; invalid_argument for
  /// a non-positive or oversized shape.
  [[nodiscard]] static Result<VoxelGrid> create(GridShape shape, const T& value = T{}) {
    VoxelGrid g;
    if (auto r = g.reshape(shape, value); !r) return std::move(r).error();
    return g;
  }

  /// Resize to `shape` and fill with `value`. Reuses the allocation when the
  /// capacity suffices (workspaces rely on this to avoid re-allocating).
  Result<void> reshape(GridShape shape, const T& value = T{}) {
    if (!shape.valid())
      return make_error(ErrorCode::invalid_argument, "voxel grid shape " + shape.to_string() +
                                                         " is invalid (each size >= 1, at most 512^3 voxels)");
    shape_ = shape;
    data_.assign(shape.size(), value);
    return ok();
  }
  /// Resize without initialising to a value (contents unspecified); for kernels
  /// that overwrite every voxel.
  Result<void> reshape_for_overwrite(GridShape shape) {
    if (!shape.valid())
      return make_error(ErrorCode::invalid_argument, "voxel grid shape " + shape.to_string() + " is invalid");
    shape_ = shape;
    data_.resize(shape.size());
    return ok();
  }

  [[nodiscard]] const GridShape& shape() const noexcept { return shape_; }
  [[nodiscard]] std::size_t size() const noexcept { return data_.size(); }
  [[nodiscard]] bool empty() const noexcept { return data_.empty(); }
  [[nodiscard]] std::span<T> data() noexcept { return data_; }
  [[nodiscard]] std::span<const T> data() const noexcept { return data_; }

  [[nodiscard]] std::size_t linear_index(int i, int j, int k) const noexcept {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(shape_.ny) + static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(shape_.nz) +
           static_cast<std::size_t>(k);
  }
  [[nodiscard]] std::size_t linear_index(const VoxelIndex& v) const noexcept { return linear_index(v.x(), v.y(), v.z()); }
  [[nodiscard]] bool contains(const VoxelIndex& v) const noexcept { return shape_.contains(v); }

  /// Unchecked access (asserted in debug builds).
  [[nodiscard]] T& operator()(int i, int j, int k) noexcept {
    assert(shape_.contains({i, j, k}));
    return data_[linear_index(i, j, k)];
  }
  [[nodiscard]] const T& operator()(int i, int j, int k) const noexcept {
    assert(shape_.contains({i, j, k}));
    return data_[linear_index(i, j, k)];
  }
  [[nodiscard]] T& operator[](const VoxelIndex& v) noexcept { return (*this)(v.x(), v.y(), v.z()); }
  [[nodiscard]] const T& operator[](const VoxelIndex& v) const noexcept { return (*this)(v.x(), v.y(), v.z()); }

  /// Checked read: out_of_range when `v` lies outside the grid.
  [[nodiscard]] Result<T> get(const VoxelIndex& v) const {
    if (!contains(v)) return out_of_range_error(v);
    return (*this)[v];
  }
  /// Checked write: out_of_range when `v` lies outside the grid.
  Result<void> set(const VoxelIndex& v, const T& value) {
    if (!contains(v)) return out_of_range_error(v);
    (*this)[v] = value;
    return ok();
  }
  /// Read at the clamped index (never fails on a non-empty grid).
  [[nodiscard]] const T& at_clamped(const VoxelIndex& v) const noexcept { return (*this)[shape_.clamp(v)]; }
  [[nodiscard]] T& at_clamped(const VoxelIndex& v) noexcept { return (*this)[shape_.clamp(v)]; }
  /// Read at a real-valued position, rounded half to even and clamped.
  [[nodiscard]] const T& at_rounded(const Eigen::Vector3d& p) const noexcept { return (*this)[round_clamp(p, shape_)]; }

  void fill(const T& value) { std::fill(data_.begin(), data_.end(), value); }

  /// Sets every voxel of the inclusive box [lo, hi], clipped to the grid.
  /// Returns how many voxels were set (0 when the box misses the grid).
  std::size_t fill_box(const VoxelIndex& lo, const VoxelIndex& hi, const T& value) {
    if (empty()) return 0;
    const VoxelIndex a = lo.cwiseMax(VoxelIndex::Zero());
    const VoxelIndex b = hi.cwiseMin(VoxelIndex(shape_.nx - 1, shape_.ny - 1, shape_.nz - 1));
    if ((a.array() > b.array()).any()) return 0;
    for (int i = a.x(); i <= b.x(); ++i)
      for (int j = a.y(); j <= b.y(); ++j) {
        T* row = &data_[linear_index(i, j, 0)];
        for (int k = a.z(); k <= b.z(); ++k) row[k] = value;
      }
    return static_cast<std::size_t>(b.x() - a.x() + 1) * static_cast<std::size_t>(b.y() - a.y() + 1) *
           static_cast<std::size_t>(b.z() - a.z() + 1);
  }

  /// `m[sx, sy, sz] = value` with Python slice semantics per axis. Returns the
  /// number of voxels set; invalid_argument for step < 1 or a single index
  /// without `start`.
  Result<std::size_t> fill_slices(const Slice& sx, const Slice& sy, const Slice& sz, const T& value) {
    if (empty()) return make_error(ErrorCode::invalid_argument, "slice fill on an empty voxel grid");
    long b[3], e[3], s[3];
    const Slice* sl[3] = {&sx, &sy, &sz};
    for (int a = 0; a < 3; ++a)
      if (auto r = resolve(*sl[a], shape_.dim(a), a, b[a], e[a], s[a]); !r) return std::move(r).error();
    std::size_t count = 0;
    for (long i = b[0]; i < e[0]; i += s[0])
      for (long j = b[1]; j < e[1]; j += s[1]) {
        T* row = &data_[linear_index(static_cast<int>(i), static_cast<int>(j), 0)];
        for (long k = b[2]; k < e[2]; k += s[2]) {
          row[k] = value;
          ++count;
        }
      }
    return count;
  }

 private:
  Error out_of_range_error(const VoxelIndex& v) const {
    return make_error(ErrorCode::out_of_range, "voxel (" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " +
                                                   std::to_string(v.z()) + ") is outside the " + shape_.to_string() +
                                                   " grid");
  }
  // Python's slice.indices() for step >= 1, and VoxPoser's round-and-clamp for single indices.
  static Result<void> resolve(const Slice& s, long n, int axis, long& begin, long& end, long& step) {
    static constexpr const char* names[3] = {"x", "y", "z"};
    if (s.single) {
      if (!s.start)
        return make_error(ErrorCode::invalid_argument, std::string("single index on axis ") + names[axis] + " has no value");
      begin = std::clamp(*s.start, 0L, n - 1);
      end = begin + 1;
      step = 1;
      return ok();
    }
    if (s.step < 1)
      return make_error(ErrorCode::invalid_argument, std::string("slice step on axis ") + names[axis] + " must be >= 1, got " +
                                                         std::to_string(s.step));
    auto norm = [n](std::optional<long> v, long dflt) {
      if (!v) return dflt;
      long x = *v;
      if (x < 0) x += n;
      return std::clamp(x, 0L, n);
    };
    begin = norm(s.start, 0);
    end = norm(s.stop, n);
    step = s.step;
    if (end < begin) end = begin;
    return ok();
  }

  GridShape shape_{};
  std::vector<T, voxel_pool::Allocator<T>> data_;  // large grids recycle their storage (buffer_pool.hpp)
};

}  // namespace vireskill
