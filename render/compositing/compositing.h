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
  bool operator==(const Rect& o) const {
    return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
  }
};
Rect intersect(const Rect& a, const Rect& b);
Rect unite(const Rect& a, const Rect& b);  // the bounding rectangle (an empty one adds nothing)

// A rank's partial image of a width × height frame: its pixels over `window`, transparent
// elsewhere. A subdomain's image covers its footprint only, and after each round of compositing
// what is left covers only what the rank keeps, so no rank holds a frame-sized buffer but the
// one that assembles the result.
struct PartialImage {
  int width = 0, height = 0;
  Rect window;
  Image pixels;  // the window's size
  PartialImage() = default;
  PartialImage(int w, int h, const Rect& win)  // blank
      : width(w), height(h), window(win), pixels(win.x1 - win.x0, win.y1 - win.y0) {}
  // Pixels whose first one sits at (x0, y0) of the frame.
  PartialImage(int w, int h, int x0, int y0, Image px)
      : width(w), height(h), window{x0, y0, x0 + px.width, y0 + px.height}, pixels(std::move(px)) {}
  static PartialImage whole(Image img) {  // a frame-sized image
    const int w = img.width, h = img.height;
    return PartialImage(w, h, 0, 0, std::move(img));
  }
  float* at(int x, int y) { return pixels.pixel(x - window.x0, y - window.y0); }
  const float* at(int x, int y) const { return pixels.pixel(x - window.x0, y - window.y0); }
};

struct CompositeInput {
  PartialImage* image = nullptr;  // this rank's partial image (premultiplied); overwritten
  std::vector<int> position;      // position[rank] front to back, for every rank
  std::vector<int> radices;       // radix-k factors (powers of two), product = the largest power of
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
Rect split(const Rect& r, int k, int i);  // the i-th of k strips across the longer side
// The bounding rectangle of the non-blank pixels in r (trimming); blank outside the window.
Rect nonEmpty(const PartialImage& img, const Rect& r);
Bytes pack(const PartialImage& img, const Rect& r);  // the trimmed piece of r
// A packed piece's rectangle, and its pixels (row-major RGBA) where they lie in b: *pixels
// points into b, which must outlive it (a copy cost a fresh buffer's page faults).
Rect unpack(const Bytes& b, const float** pixels);
// Within dst's window: the piece (a packed rectangle's pixels) composited over dst
// (pieceInFront) or under it. The piece is blank outside its rectangle.
void overPiece(PartialImage& dst, const Rect& pieceRect, const float* piece, bool pieceInFront);
// dst's window grown to take in r (its pixels copied; blank in the new part).
void grow(PartialImage& dst, const Rect& r);
// One contribution to a region: this rank's own pixels, or a received piece (its message, and
// its pixels in it).
struct Piece {
  int front = 0;  // visibility position of its subtree (smaller is nearer)
  Rect rect;
  Bytes message;
  const float* px = nullptr;
  bool own = false;
};
// Composites the pieces front to back over `region` (own pixels read from img); img is then
// the result, over the part of the region where any piece has pixels.
void compositeInOrder(PartialImage& img, const Rect& region, std::vector<Piece>& pieces);
// Assembles each rank's final region (img's pixels in it, trimmed) into the frame on rank 0.
Image gatherRegions(Communicator& comm, const PartialImage& img, const Rect& mine);
// Tag values of the strategies' messages.
constexpr int kTagFold = 100, kTagStage = 101;

}  // namespace compositing
}  // namespace amrcast::render
