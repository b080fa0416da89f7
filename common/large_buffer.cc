// Large buffers in huge pages; see large_buffer.h.
#include "common/large_buffer.h"

#include <sys/mman.h>

#include <cstdint>
#include <new>

namespace amrcast {
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

// Whole huge pages: a tail in 4 KiB pages faults page by page (about 10 µs each on the
// development VM; a 5.9 MB buffer's last 1.9 MB took 4 ms, its first 4 MB 0.2 ms).
std::size_t pagesFor(std::size_t bytes) {
  return (bytes + kHugePage - 1) / kHugePage * kHugePage;
}

}  // namespace

void* allocateLarge(std::size_t bytes) {
  if (bytes < kLargeBuffer) return ::operator new (bytes, std::align_val_t{64});
  // Map a huge page more than needed, keep the 2 MiB-aligned part, and ask for huge pages.
  const std::size_t length = pagesFor(bytes);
  void* raw =
      mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto begin = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (begin + kHugePage - 1) & ~(kHugePage - 1);
  if (aligned > begin) munmap(raw, aligned - begin);
  const std::uintptr_t tail = aligned + length, end = begin + length + kHugePage;
  if (end > tail) munmap(reinterpret_cast<void*>(tail), end - tail);
#ifdef MADV_HUGEPAGE
  madvise(reinterpret_cast<void*>(aligned), length, MADV_HUGEPAGE);  // a hint: may be refused
#endif
  return reinterpret_cast<void*>(aligned);
}

void freeLarge(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kLargeBuffer) {
    ::operator delete (p, std::align_val_t{64});
    return;
  }
  munmap(p, pagesFor(bytes));
}

}  // namespace amrcast
