// Direct-send compositing of partial images: the image is cut into P strips, rank t owns strip
// t, every rank sends each owner its (trimmed) piece, and owners composite all P pieces in
// visibility order.
#include <algorithm>

#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image directSend(Communicator& comm, CompositeInput& in) {
  const int P = comm.size(), r = comm.rank();
  Image& img = *in.image;
  const int W = img.width, H = img.height;
  const Rect full{0, 0, W, H};
  for (int t = 0; t < P; ++t) {
    if (t != r) comm.send(t, kTagStage, pack(img, split(full, P, t)));
  }
  const Rect mine = split(full, P, r);
  struct Piece {
    int front;
    Rect rect;
    std::vector<float> px;
    bool own;
  };
  std::vector<Piece> pieces;
  pieces.push_back({in.position[r], mine, {}, true});
  for (int i = 0; i < P - 1; ++i) {
    Bytes b;
    const int from = comm.recv(kAnySource, kTagStage, &b);
    Piece p{in.position[from], {}, {}, false};
    p.rect = unpack(b, &p.px);
    pieces.push_back(std::move(p));
  }
  std::sort(pieces.begin(), pieces.end(),
            [](const Piece& a, const Piece& b) { return a.front < b.front; });
  Image acc(W, H);
  for (const Piece& p : pieces) {
    if (p.own) {
      for (int y = mine.y0; y < mine.y1; ++y)
        for (int x = mine.x0; x < mine.x1; ++x) {
          float* d = acc.pixel(x, y);
          const float* s = img.pixel(x, y);
          const float t = 1 - d[3];
          for (int c = 0; c < 4; ++c) d[c] += t * s[c];
        }
    } else {
      overPiece(acc, mine, p.rect, p.px, false);
    }
  }
  return gatherRegions(comm, acc, mine, W, H);
}

}  // namespace amrcast::render::compositing
