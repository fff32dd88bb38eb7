// Output buffers of the hot path: std::vector without zero-fill on resize(), whose large blocks are
// recycled between calls. A fresh 20 MB block costs ~3 ms of page faults per call on a 5 x 120k
// stack, more than the pillarization itself; a recycled block is already resident.
#pragma once

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace cad {

namespace detail {
// Thread-safe cache of recently freed large blocks (bounded; see buffer.cpp).
void* acquire_block(std::size_t bytes);
void release_block(void* block, std::size_t bytes) noexcept;
inline constexpr std::size_t kRecycledMinBytes = std::size_t{1} << 20;
}  // namespace detail

template <typename T>
struct RecyclingAllocator {
  using value_type = T;
  RecyclingAllocator() = default;
  template <typename U>
  RecyclingAllocator(const RecyclingAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= detail::kRecycledMinBytes) return static_cast<T*>(detail::acquire_block(bytes));
    return static_cast<T*>(::operator new(bytes));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= detail::kRecycledMinBytes) return detail::release_block(p, bytes);
    ::operator delete(p);
  }
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;  // default-init: no zeroing
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const RecyclingAllocator&, const RecyclingAllocator&) { return true; }
};

template <typename T>
using Buffer = std::vector<T, RecyclingAllocator<T>>;

}  // namespace cad
