// The reduction schedule of binary-swap and radix-k as a pure value (STYLE: DIY's partners,
// IceT's round info): who talks to whom in which round, computed once and replayed by the
// exchange (radix_k.cc) and by the scaling model alike, and tested without MPI.
//
// With p2 the largest power of two ≤ P, ranks p2 … P−1 first fold their image into rank
// r − p2 (their k-d sibling) and take no further part. Then in each round, groups of k ranks
// that differ only in that round's digit — k-d subtrees, so contiguous in the visibility order —
// exchange strips of their current region. Digits are taken from the lowest bits up, so that
// siblings merge first; the radices multiply to p2.
#pragma once

#include <vector>

namespace amrcast::render::compositing {

struct Schedule {
  int ranks = 1;             // P
  int p2 = 1;                // the largest power of two ≤ P
  std::vector<int> radices;  // k of each round (powers of two ≥ 2), product p2

  int rounds() const { return static_cast<int>(radices.size()); }
  // Fold: a rank ≥ p2 sends to r − p2 and is done; a rank r < P − p2 receives from r + p2.
  bool foldsAway(int r) const { return r >= p2; }
  int foldSource(int r) const { return r + p2 < ranks && r < p2 ? r + p2 : -1; }
  int foldTarget(int r) const { return r >= p2 ? r - p2 : -1; }
  // Bits of the rank already merged before `round`.
  int shift(int round) const;
  // r's digit in `round` (its strip index among the group's k strips).
  int digit(int r, int round) const;
  // The member of r's group in `round` whose digit is m (m = digit(r, round) is r itself).
  int member(int r, int round, int m) const;
};

// Every factor 2 (Ma et al. 1994).
Schedule binarySwapSchedule(int ranks);
// The given factors (empty: 4s, then a 2 if needed). Throws UsageError naming --radix when a
// factor is not a power of two ≥ 2 or the product is not p2 — before any message is sent.
Schedule radixKSchedule(int ranks, const std::vector<int>& radices);

}  // namespace amrcast::render::compositing
