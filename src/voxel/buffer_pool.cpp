#include "vireskill/voxel/buffer_pool.hpp"

#include <sys/mman.h>

#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

namespace vireskill::voxel_pool {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23  // Linux 5.14; older kernels say EINVAL and pages are touched instead
#endif

constexpr std::size_t kPage = 4096;

// Blocks of a huge page or more are whole huge pages; smaller ones whole pages.
std::size_t mapped_size(std::size_t bytes) {
  const std::size_t unit = bytes >= kHugePage ? kHugePage : kPage;
  return (bytes + unit - 1) / unit * unit;
}

void populate(char* block, std::size_t len) {
  if (::madvise(block, len, MADV_POPULATE_WRITE) != 0)
    for (std::size_t off = 0; off < len; off += kPage) block[off] = 0;  // the kernel's zero page is not enough
}

// A fresh block: 2 MiB-aligned (so THP can back it), huge pages asked for,
// and every page mapped and zeroed now rather than at first touch.
void* map_block(std::size_t bytes) {
  const std::size_t len = mapped_size(bytes);
  if (bytes < kHugePage) {
    void* raw = ::mmap(nullptr, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    populate(static_cast<char*>(raw), len);
    return raw;
  }
  void* raw = ::mmap(nullptr, len + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (start + kHugePage - 1) & ~(kHugePage - 1);
  if (aligned > start) ::munmap(raw, aligned - start);
  const std::uintptr_t end = aligned + len, raw_end = start + len + kHugePage;
  if (raw_end > end) ::munmap(reinterpret_cast<void*>(end), raw_end - end);
  auto* block = reinterpret_cast<char*>(aligned);
  (void)::madvise(block, len, MADV_HUGEPAGE);
  populate(block, len);
  return block;
}

void unmap_block(void* block, std::size_t bytes) noexcept { ::munmap(block, mapped_size(bytes)); }

struct Pool {
  std::mutex mutex;
  std::vector<std::pair<void*, std::size_t>> blocks;  // most recently released last
  std::size_t bytes = 0;
};

Pool& pool() {
  static Pool* p = new Pool();  // never destroyed: blocks may be released during static destruction
  return *p;
}

}  // namespace

void* acquire(std::size_t bytes) {
  Pool& p = pool();
  {
    std::lock_guard lock(p.mutex);
    for (auto it = p.blocks.rbegin(); it != p.blocks.rend(); ++it) {
      if (it->second != bytes) continue;
      void* block = it->first;
      p.bytes -= bytes;
      p.blocks.erase(std::next(it).base());
      return block;
    }
  }
  return map_block(bytes);
}

void release(void* block, std::size_t bytes) noexcept {
  if (!block) return;
  Pool& p = pool();
  {
    std::lock_guard lock(p.mutex);
    if (p.bytes + bytes <= kPoolCapacityBytes) {
      p.blocks.emplace_back(block, bytes);
      p.bytes += bytes;
      return;
    }
  }
  unmap_block(block, bytes);
}

std::size_t cached_bytes() noexcept {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.bytes;
}

void trim() noexcept {
  Pool& p = pool();
  std::vector<std::pair<void*, std::size_t>> blocks;
  {
    std::lock_guard lock(p.mutex);
    blocks.swap(p.blocks);
    p.bytes = 0;
  }
  for (auto& [b, n] : blocks) unmap_block(b, n);
}

}  // namespace vireskill::voxel_pool
