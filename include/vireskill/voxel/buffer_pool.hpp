#pragma once
// A process-wide cache of large voxel buffers. A 100^3 map of doubles is 8 MB;
// every LMP program and every optimiser call makes several, and glibc hands
// blocks that large straight back to the kernel on free, so each new map paid
// for ~2000 page faults before its first write (a third of the library's time
// per rollout, measured in docs/benchmarks.md). Freed blocks of at least
// `kPooledBytes` are kept here, up to `kPoolCapacityBytes` in all, and reused
// for the next block of the same size. Thread-safe.
//
// A block the cache does not have is mapped fresh, 2 MiB-aligned, with
// transparent huge pages asked for (madvise) and every page mapped and zeroed
// up front (MADV_POPULATE_WRITE): one call instead of ~2000 page faults per
// 8 MB, so the first optimise of a process is not several times a warm one
// (docs/benchmarks.md "voxel", first call).

#include <cstddef>
#include <new>
#include <vector>

#include "vireskill/export.hpp"

namespace vireskill::voxel_pool {

inline constexpr std::size_t kPooledBytes = std::size_t{256} << 10;        ///< smaller blocks go to operator new
inline constexpr std::size_t kPoolCapacityBytes = std::size_t{256} << 20;  ///< most kept at once

/// A block of `bytes` (from the cache when one of that size is free).
[[nodiscard]] VIRESKILL_EXPORT void* acquire(std::size_t bytes);
/// Returns a block from acquire(); kept for reuse while the cache has room.
VIRESKILL_EXPORT void release(void* block, std::size_t bytes) noexcept;
/// Bytes currently cached (for tests and diagnostics).
[[nodiscard]] VIRESKILL_EXPORT std::size_t cached_bytes() noexcept;
/// Frees every cached block.
VIRESKILL_EXPORT void trim() noexcept;

/// std::allocator replacement for VoxelGrid storage.
template <class T>
struct Allocator {
  using value_type = T;
  Allocator() noexcept = default;
  template <class U>
  Allocator(const Allocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kPooledBytes) return static_cast<T*>(::operator new(bytes, std::align_val_t{alignof(T) > 64 ? alignof(T) : 64}));
    return static_cast<T*>(acquire(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kPooledBytes) {
      ::operator delete(p, std::align_val_t{alignof(T) > 64 ? alignof(T) : 64});
      return;
    }
    release(p, bytes);
  }
  template <class U>
  friend bool operator==(const Allocator&, const Allocator<U>&) noexcept { return true; }
};

/// A std::vector whose large buffers come from the cache (workspaces kept
/// across calls and shared by the optimisers of a process).
template <class T>
using PooledVector = std::vector<T, Allocator<T>>;

}  // namespace vireskill::voxel_pool
