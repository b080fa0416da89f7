// TBB kept to a number of threads while a scope lives: the one way amrcast bounds its parallel
// loops (--threads). Header-only; the library that includes it links TBB.
#pragma once

#include <tbb/global_control.h>

#include <cstddef>
#include <memory>

namespace amrcast {

// At most `threads` threads in TBB's parallel loops while the result lives; none (no limit)
// for threads ≤ 0.
inline std::unique_ptr<tbb::global_control> limitThreads(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

}  // namespace amrcast
