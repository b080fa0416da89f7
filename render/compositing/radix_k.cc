// Radix-k compositing (Peterka et al. 2009); binary_swap.cc is its k = 2 case.
// The schedule (schedule.h) says who exchanges with whom; in each round the members of a group
// split their current region into k strips, each keeps one and receives the other k−1 members'
// pieces of it, and composites the k pieces in visibility order.
#include <algorithm>

#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image radixExchange(Communicator& comm, CompositeInput& in, const Schedule& s) {
  const int r = comm.rank();
  PartialImage& img = *in.image;
  const int W = img.width, H = img.height;
  // The front-most position of each super-leaf (a rank below p2 and its folded partner).
  std::vector<int> leafFront(static_cast<std::size_t>(s.p2));
  for (int i = 0; i < s.p2; ++i) {
    leafFront[i] = in.position[i];
    if (s.foldSource(i) >= 0) leafFront[i] = std::min(leafFront[i], in.position[s.foldSource(i)]);
  }
  if (s.foldsAway(r)) {
    comm.send(s.foldTarget(r), kTagFold, pack(img, {0, 0, W, H}));
    return gatherRegions(comm, img, {0, 0, 0, 0});
  }
  if (const int from = s.foldSource(r); from >= 0) {
    Bytes b;
    comm.recv(from, kTagFold, &b);
    const float* px = nullptr;
    const Rect pr = unpack(b, &px);
    grow(img, pr);
    overPiece(img, pr, px, in.position[from] < in.position[r]);
  }
  Rect region{0, 0, W, H};
  for (int round = 0; round < s.rounds(); ++round) {
    const int k = s.radices[round], shift = s.shift(round), digit = s.digit(r, round);
    // Front position of member m's subtree: super-leaves sharing m's bits from `shift` up.
    auto front = [&](int m) {
      const int member = s.member(r, round, m);
      int f = 1 << 30;
      for (int q = 0; q < s.p2; ++q) {
        if ((q >> shift) == (member >> shift)) f = std::min(f, leafFront[q]);
      }
      return f;
    };
    for (int m = 0; m < k; ++m) {
      if (m != digit) comm.send(s.member(r, round, m), kTagStage, pack(img, split(region, k, m)));
    }
    const Rect keep = split(region, k, digit);
    std::vector<Piece> pieces;
    pieces.push_back({front(digit), keep, {}, nullptr, true});
    for (int m = 0; m < k; ++m) {
      if (m == digit) continue;
      Piece p;
      comm.recv(s.member(r, round, m), kTagStage, &p.message);
      p.front = front(m);
      p.rect = unpack(p.message, &p.px);
      pieces.push_back(std::move(p));
    }
    compositeInOrder(img, keep, pieces);
    region = keep;
  }
  return gatherRegions(comm, img, region);
}

Image radixK(Communicator& comm, CompositeInput& in) {
  return radixExchange(comm, in, radixKSchedule(comm.size(), in.radices));
}

}  // namespace amrcast::render::compositing
