// Memory for large buffers (images) in transparent huge pages where the kernel offers them. A
// 4 KiB page fault is expensive on virtual machines: on the development machine, first touching
// a 512² float RGBA image (4 MiB) took 11.7 ms in 4 KiB pages and 0.4 ms in 2 MiB ones, a
// third of a whole render. Small requests go to the ordinary heap.
#pragma once

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace amrcast {

// At least `bytes` of memory, aligned to 64 bytes; zero-filled when at least kLargeBuffer bytes
// (fresh pages). Throws std::bad_alloc.
void* allocateLarge(std::size_t bytes);
// Gives back what allocateLarge(bytes) returned.
void freeLarge(void* p, std::size_t bytes) noexcept;
constexpr std::size_t kLargeBuffer = std::size_t{1} << 20;

// allocateLarge's memory for std::vector, value-initialized as with std::allocator (resize(n)
// zero-fills): for byte buffers whose code relies on that, such as messages.
template <typename T>
struct LargeValueAllocator {
  using value_type = T;
  LargeValueAllocator() = default;
  template <typename U>
  LargeValueAllocator(const LargeValueAllocator<U>&) {}  // NOLINT: allocators convert
  T* allocate(std::size_t n) { return static_cast<T*>(allocateLarge(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { freeLarge(p, n * sizeof(T)); }
  template <typename U>
  bool operator==(const LargeValueAllocator<U>&) const {
    return true;
  }
  template <typename U>
  bool operator!=(const LargeValueAllocator<U>&) const {
    return false;
  }
};

// The same memory, default-initialized, not zero-filled: resize(n) leaves a buffer's values to
// whoever fills it, so that its pages are first touched (faulted in) by the parallel code that
// fills them rather than by a serial fill of hundreds of MiB. A value given is still copied in.
template <typename T>
struct LargeBufferAllocator : LargeValueAllocator<T> {
  LargeBufferAllocator() = default;
  template <typename U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) {}  // NOLINT: allocators convert
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

// A field's values (a variable's cells, a vertex field): hundreds of MiB on large files, where
// 4 KiB page faults took a quarter of a conversion (80 001 blocks, one variable: 5.1 s, 3.9 s
// with every allocation in huge pages).
using FloatBuffer = std::vector<float, LargeBufferAllocator<float>>;

}  // namespace amrcast
