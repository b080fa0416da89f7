// The reduction schedule; see schedule.h.
#include "render/compositing/schedule.h"

#include <cassert>
#include <string>

#include "common/error.h"

namespace amrcast::render::compositing {
namespace {

int largestPowerOfTwo(int n) {
  int p = 1;
  while (p * 2 <= n) p *= 2;
  return p;
}

int log2Of(int k) {
  int bits = 0;
  while ((1 << bits) < k) ++bits;
  return bits;
}

}  // namespace

int Schedule::shift(int round) const {
  assert(round >= 0 && round <= rounds());
  int s = 0;
  for (int i = 0; i < round; ++i) s += log2Of(radices[i]);
  return s;
}

int Schedule::digit(int r, int round) const {
  return (r >> shift(round)) & (radices[round] - 1);
}

int Schedule::member(int r, int round, int m) const {
  const int s = shift(round);
  const int base = r & ~((radices[round] - 1) << s);
  return base | (m << s);
}

Schedule binarySwapSchedule(int ranks) {
  Schedule s;
  s.ranks = ranks;
  s.p2 = largestPowerOfTwo(ranks);
  for (int left = s.p2; left > 1; left /= 2) s.radices.push_back(2);
  return s;
}

Schedule radixKSchedule(int ranks, const std::vector<int>& radices) {
  Schedule s;
  s.ranks = ranks;
  s.p2 = largestPowerOfTwo(ranks);
  if (radices.empty()) {
    for (int left = s.p2; left > 1;) {
      const int k = left % 4 == 0 ? 4 : 2;
      s.radices.push_back(k);
      left /= k;
    }
    return s;
  }
  long long product = 1;
  for (int k : radices) {
    if (k < 2 || (k & (k - 1)) != 0)
      throw UsageError("--radix: every factor must be a power of two >= 2");
    product *= k;
    if (product > (1LL << 40)) break;  // no overflow; the message still shows the excess
  }
  if (product != s.p2) {
    throw UsageError("--radix: the factors multiply to " + std::to_string(product) + ", not " +
                     std::to_string(s.p2) + " (the largest power of two <= the number of ranks)");
  }
  s.radices = radices;
  return s;
}

}  // namespace amrcast::render::compositing
