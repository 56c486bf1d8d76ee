#include "vireskill/voxel/buffer_pool.hpp"

#include <mutex>
#include <utility>
#include <vector>

namespace vireskill::voxel_pool {
namespace {

constexpr std::align_val_t kAlign{64};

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
  return ::operator new(bytes, kAlign);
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
  ::operator delete(block, kAlign);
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
  for (auto& [b, n] : blocks) ::operator delete(b, kAlign);
}

}  // namespace vireskill::voxel_pool
