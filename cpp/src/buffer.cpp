#include "cad/buffer.hpp"

#include <deque>
#include <mutex>

namespace cad::detail {

namespace {

// Two pillarizations' worth of HDL-64 output stays resident at most.
constexpr std::size_t kMaxCachedBytes = std::size_t{128} << 20;

struct CachedBlock {
  void* block;
  std::size_t bytes;
};

struct BlockCache {
  std::mutex mutex;
  std::deque<CachedBlock> blocks;  // oldest first
  std::size_t cached_bytes = 0;
};

BlockCache& cache() {
  static auto* instance = new BlockCache;  // never destroyed: arrays may outlive static teardown
  return *instance;
}

}  // namespace

void* acquire_block(std::size_t bytes) {
  BlockCache& c = cache();
  {
    std::lock_guard lock(c.mutex);
    // Take the newest block that fits without wasting more than half of it.
    for (auto it = c.blocks.rbegin(); it != c.blocks.rend(); ++it) {
      if (it->bytes >= bytes && it->bytes / 2 <= bytes) {
        void* block = it->block;
        c.cached_bytes -= it->bytes;
        c.blocks.erase(std::next(it).base());
        return block;
      }
    }
  }
  return ::operator new(bytes);
}

// `bytes` may be less than a recycled block's real size; the block is then remembered as smaller.
void release_block(void* block, std::size_t bytes) noexcept {
  BlockCache& c = cache();
  std::lock_guard lock(c.mutex);
  if (bytes > kMaxCachedBytes) return ::operator delete(block);
  try {
    c.blocks.push_back({block, bytes});
  } catch (...) {  // no memory to remember it: give it back instead
    return ::operator delete(block);
  }
  c.cached_bytes += bytes;
  while (c.cached_bytes > kMaxCachedBytes) {
    ::operator delete(c.blocks.front().block);
    c.cached_bytes -= c.blocks.front().bytes;
    c.blocks.pop_front();
  }
}

}  // namespace cad::detail
