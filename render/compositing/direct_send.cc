// Direct-send compositing of partial images: the image is cut into P strips, rank t owns strip
// t, every rank sends each owner its (trimmed) piece, and owners composite all P pieces in
// visibility order.
#include <algorithm>

#include "render/compositing/compositing.h"

namespace amrcast::render::compositing {

Image directSend(Communicator& comm, CompositeInput& in) {
  const int P = comm.size(), r = comm.rank();
  PartialImage& img = *in.image;
  const int W = img.width, H = img.height;
  const Rect full{0, 0, W, H};
  for (int t = 0; t < P; ++t) {
    if (t != r) comm.send(t, kTagStage, pack(img, split(full, P, t)));
  }
  const Rect mine = split(full, P, r);
  std::vector<Piece> pieces;
  pieces.push_back({in.position[r], mine, {}, nullptr, true});
  for (int i = 0; i < P - 1; ++i) {
    Piece p;
    const int from = comm.recv(kAnySource, kTagStage, &p.message);
    p.front = in.position[from];
    p.rect = unpack(p.message, &p.px);
    pieces.push_back(std::move(p));
  }
  compositeInOrder(img, mine, pieces);
  return gatherRegions(comm, img, mine);
}

}  // namespace amrcast::render::compositing
