// Image compositing strategies for partial images of disjoint subdomains (DESIGN §6; STYLE: one
// file per algorithm behind one signature, dispatched by name): binary-swap (binary_swap.cc),
// radix-k (radix_k.cc), direct-send (direct_send.cc). All use the k-d tree's visibility order.
#pragma once

#include <string>
#include <vector>

#include "common/image.h"
#include "render/comm/communicator.h"
#include "render/compositing/schedule.h"

namespace amrcast::render {

enum class Compositor { kBinarySwap, kRadixK, kDirectSend };
Compositor parseCompositor(const std::string& name);
const char* toString(Compositor c);

struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [x0, x1) × [y0, y1)
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

struct CompositeInput {
  Image* image = nullptr;     // this rank's full-size partial image (premultiplied); overwritten,
                              // and on rank 0 moved into the result
  std::vector<int> position;  // position[rank] front to back, for every rank
  std::vector<int> radices;   // radix-k factors (powers of two), product = the largest power of
                              // two ≤ P; empty: all 4s then a 2
};

// Rank 0 receives the composited image; the other ranks an empty Image. Collective.
Image composite(Compositor c, Communicator& comm, CompositeInput& in);

namespace compositing {

Image binarySwap(Communicator& comm, CompositeInput& in);
Image radixK(Communicator& comm, CompositeInput& in);
Image directSend(Communicator& comm, CompositeInput& in);
// The exchange radix-k and binary-swap share, replaying their schedule.
Image radixExchange(Communicator& comm, CompositeInput& in, const Schedule& schedule);

// Shared pieces.
Rect split(const Rect& r, int k, int i);         // the i-th of k strips across the longer side
Rect nonEmpty(const Image& img, const Rect& r);  // bounding rectangle of alpha > 0 (trimming)
Bytes pack(const Image& img, const Rect& r);     // the trimmed piece of r
// A packed piece's rectangle, and its pixels (row-major RGBA) where they lie in b: *pixels
// points into b, which must outlive it (a copy cost a fresh buffer's page faults).
Rect unpack(const Bytes& b, const float** pixels);
// dst[r] = front over back, where the back piece is given as a packed rectangle's pixels.
void overPiece(Image& dst, const Rect& r, const Rect& pieceRect, const float* piece,
               bool pieceInFront);
// One contribution to a region: this rank's own pixels, or a received piece (its message, and
// its pixels in it).
struct Piece {
  int front = 0;  // visibility position of its subtree (smaller is nearer)
  Rect rect;
  Bytes message;
  const float* px = nullptr;
  bool own = false;
};
// Composites the pieces front to back over `region` into `img` (own pixels read from img).
void compositeInOrder(Image& img, const Rect& region, std::vector<Piece>& pieces);
// Assembles each rank's final region on rank 0, in rank 0's image (moved into the result).
Image gatherRegions(Communicator& comm, Image& img, const Rect& mine, int width, int height);
// Tag values of the strategies' messages.
constexpr int kTagFold = 100, kTagStage = 101;

}  // namespace compositing
}  // namespace amrcast::render
