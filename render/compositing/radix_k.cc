// Radix-k compositing (Peterka et al. 2009); binary_swap.cc is its k = 2 case.
// Ranks p2..P−1 (p2 the largest power of two ≤ P) first fold their image into their k-d sibling
// i − p2; then in each round, groups of k ranks that differ only in that round's digit — k-d
// subtrees, so contiguous in the visibility order — split their current region into k strips,
// each keeps one and receives the other k−1 members' pieces of it, and composites the k pieces
// in visibility order. Digits are taken from the lowest bits up, so that siblings merge first.
#include <algorithm>

#include "common/error.h"
#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image radixExchange(Communicator& comm, CompositeInput& in, std::vector<int> radices) {
  const int P = comm.size(), r = comm.rank();
  Image& img = *in.image;
  const int W = img.width, H = img.height;
  int p2 = 1;
  while (p2 * 2 <= P) p2 *= 2;
  // The front-most position of each super-leaf (a rank below p2 and its folded partner).
  std::vector<int> leafFront(static_cast<std::size_t>(p2));
  for (int i = 0; i < p2; ++i) {
    leafFront[i] = in.position[i];
    if (p2 + i < P) leafFront[i] = std::min(leafFront[i], in.position[p2 + i]);
  }
  // Fold.
  if (r >= p2) {
    comm.send(r - p2, kTagFold, pack(img, {0, 0, W, H}));
    return gatherRegions(comm, img, {0, 0, 0, 0}, W, H);
  }
  if (r + p2 < P) {
    Bytes b;
    comm.recv(r + p2, kTagFold, &b);
    std::vector<float> px;
    const Rect pr = unpack(b, &px);
    overPiece(img, {0, 0, W, H}, pr, px, in.position[r + p2] < in.position[r]);
  }
  int product = 1;
  for (int k : radices) {
    if (k < 2 || (k & (k - 1)) != 0)
      throw UsageError("--radix: every factor must be a power of two >= 2");
    product *= k;
  }
  if (product != p2) {
    throw UsageError("--radix: the factors multiply to " + std::to_string(product) + ", not " +
                     std::to_string(p2) + " (the largest power of two <= the number of ranks)");
  }
  Rect region{0, 0, W, H};
  int shift = 0;  // bits below `shift` are already merged
  for (int k : radices) {
    int bits = 0;
    while ((1 << bits) < k) ++bits;
    const int digit = (r >> shift) & (k - 1);
    const int base = r & ~(((k - 1) << shift));
    // Front position of member m's subtree: super-leaves sharing m's bits from `shift` up.
    auto front = [&](int m) {
      const int member = base | (m << shift);
      int f = 1 << 30;
      for (int q = 0; q < p2; ++q) {
        if ((q >> shift) == (member >> shift)) f = std::min(f, leafFront[q]);
      }
      return f;
    };
    for (int m = 0; m < k; ++m) {
      if (m == digit) continue;
      comm.send(base | (m << shift), kTagStage, pack(img, split(region, k, m)));
    }
    const Rect keep = split(region, k, digit);
    std::vector<Piece> pieces;
    pieces.push_back({front(digit), keep, {}, true});
    for (int m = 0; m < k; ++m) {
      if (m == digit) continue;
      Bytes b;
      comm.recv(base | (m << shift), kTagStage, &b);
      Piece p;
      p.front = front(m);
      p.rect = unpack(b, &p.px);
      pieces.push_back(std::move(p));
    }
    compositeInOrder(img, keep, pieces);
    region = keep;
    shift += bits;
  }
  return gatherRegions(comm, img, region, W, H);
}

Image radixK(Communicator& comm, CompositeInput& in) {
  int p2 = 1;
  while (p2 * 2 <= comm.size()) p2 *= 2;
  std::vector<int> radices = in.radices;
  if (radices.empty()) {
    for (int left = p2; left > 1;) {
      const int k = left % 4 == 0 ? 4 : 2;
      radices.push_back(k);
      left /= k;
    }
  }
  return radixExchange(comm, in, radices);
}

}  // namespace amrcast::render::compositing
