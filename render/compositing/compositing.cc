// Dispatch and the pieces the compositing strategies share; see compositing.h.
#include "render/compositing/compositing.h"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <utility>

#include "common/error.h"
#include "common/name_table.h"
#include "render/over.h"

namespace amrcast::render {

namespace {

// The one name table of the strategies: --compositor, timings.json, the scaling model.
constexpr NameTable<Compositor, 3> kCompositorNames{"--compositor",
                                                    {{Compositor::kBinarySwap, "binary-swap"},
                                                     {Compositor::kRadixK, "radix-k"},
                                                     {Compositor::kDirectSend, "direct-send"}}};

}  // namespace

Compositor parseCompositor(const std::string& name) {
  return kCompositorNames.parse(name);
}
const char* toString(Compositor c) {
  return kCompositorNames.name(c);
}

Image composite(Compositor c, Communicator& comm, CompositeInput& in) {
  assert(static_cast<int>(in.position.size()) == comm.size() &&
         "the visibility order covers every rank");
  switch (c) {
    case Compositor::kBinarySwap:
      return compositing::binarySwap(comm, in);
    case Compositor::kRadixK:
      return compositing::radixK(comm, in);
    case Compositor::kDirectSend:
      return compositing::directSend(comm, in);
  }
  return {};
}

Rect intersect(const Rect& a, const Rect& b) {
  const Rect r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1),
               std::min(a.y1, b.y1)};
  return r.empty() ? Rect{} : r;
}

Rect unite(const Rect& a, const Rect& b) {
  if (a.empty()) return b.empty() ? Rect{} : b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

namespace compositing {

Rect split(const Rect& r, int k, int i) {
  Rect out = r;
  if (r.x1 - r.x0 >= r.y1 - r.y0) {
    const int len = r.x1 - r.x0;
    out.x0 = r.x0 + static_cast<int>(static_cast<long>(len) * i / k);
    out.x1 = r.x0 + static_cast<int>(static_cast<long>(len) * (i + 1) / k);
  } else {
    const int len = r.y1 - r.y0;
    out.y0 = r.y0 + static_cast<int>(static_cast<long>(len) * i / k);
    out.y1 = r.y0 + static_cast<int>(static_cast<long>(len) * (i + 1) / k);
  }
  return out;
}

Rect nonEmpty(const PartialImage& img, const Rect& r) {
  const Rect w = intersect(r, img.window);
  Rect b{w.x1, w.y1, w.x0, w.y0};
  for (int y = w.y0; y < w.y1; ++y) {
    const float* row = img.at(img.window.x0, y);
    for (int x = w.x0; x < w.x1; ++x) {
      const float* p = row + 4 * (x - img.window.x0);
      if (p[3] > 0 || p[0] != 0 || p[1] != 0 || p[2] != 0) {
        b.x0 = std::min(b.x0, x), b.x1 = std::max(b.x1, x + 1);
        b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y + 1);
      }
    }
  }
  if (b.empty()) b = {r.x0, r.y0, r.x0, r.y0};
  return b;
}

Bytes pack(const PartialImage& img, const Rect& r) {
  const Rect t = nonEmpty(img, r);
  const int hdr[4] = {t.x0, t.y0, t.x1, t.y1};
  const std::size_t rowBytes =
      t.empty() ? 0 : static_cast<std::size_t>(t.x1 - t.x0) * 4 * sizeof(float);
  // Sized once and filled by row copies (an insert per row went byte by byte: the allocator is
  // not std::allocator, so the library does not reach for memmove).
  Bytes b(sizeof hdr + (t.empty() ? 0 : rowBytes * static_cast<std::size_t>(t.y1 - t.y0)));
  std::memcpy(b.data(), hdr, sizeof hdr);
  for (int y = t.y0; y < t.y1 && !t.empty(); ++y)
    std::memcpy(b.data() + sizeof hdr + rowBytes * static_cast<std::size_t>(y - t.y0),
                img.at(t.x0, y), rowBytes);
  return b;
}

namespace {

// The rectangle of a piece of `size` bytes at b; its pixels follow the 16-byte header. Throws
// unless the piece holds exactly the rectangle's pixels.
Rect pieceRect(const std::uint8_t* b, std::size_t size) {
  if (size < 4 * sizeof(int)) throw Error("compositing: a piece has the wrong size");
  int v[4];
  std::memcpy(v, b, sizeof v);
  const Rect r{v[0], v[1], v[2], v[3]};
  const std::size_t n = r.empty() ? 0 : static_cast<std::size_t>(r.x1 - r.x0) * (r.y1 - r.y0) * 4;
  if (size != sizeof v + n * sizeof(float)) throw Error("compositing: a piece has the wrong size");
  return r;
}

}  // namespace

Rect unpack(const Bytes& b, const float** pixels) {
  const Rect r = pieceRect(b.data(), b.size());
  *pixels = reinterpret_cast<const float*>(b.data() + 4 * sizeof(int));
  return r;
}

void overPiece(PartialImage& dst, const Rect& pr, const float* piece, bool pieceInFront) {
  // Outside the piece's rectangle the piece is blank: dst stays as it is.
  const Rect r = intersect(dst.window, pr);
  for (int y = r.y0; y < r.y1; ++y) {
    float* d = dst.at(r.x0, y);
    const float* s =
        &piece[(static_cast<std::size_t>(y - pr.y0) * (pr.x1 - pr.x0) + (r.x0 - pr.x0)) * 4];
    for (int x = r.x0; x < r.x1; ++x, d += 4, s += 4) {
      if (pieceInFront) {
        over(s, d, d);
      } else {
        over(d, s, d);
      }
    }
  }
}

void grow(PartialImage& dst, const Rect& r) {
  const Rect w = unite(dst.window, r);
  if (w == dst.window) return;
  PartialImage g(dst.width, dst.height, w);
  const std::size_t rowFloats = static_cast<std::size_t>(dst.window.x1 - dst.window.x0) * 4;
  for (int y = dst.window.y0; y < dst.window.y1 && rowFloats > 0; ++y)
    std::copy_n(dst.at(dst.window.x0, y), rowFloats, g.at(dst.window.x0, y));
  dst = std::move(g);
}

void compositeInOrder(PartialImage& img, const Rect& region, std::vector<Piece>& pieces) {
  std::sort(pieces.begin(), pieces.end(),
            [](const Piece& a, const Piece& b) { return a.front < b.front; });
  // The result covers only where some piece has pixels in the region.
  const Rect own = intersect(img.window, region);
  Rect bound;
  for (const Piece& p : pieces) bound = unite(bound, intersect(p.own ? own : p.rect, region));
  PartialImage acc(img.width, img.height, bound);
  for (const Piece& p : pieces) {
    if (p.own) {
      // Own pixels, behind what is accumulated.
      for (int y = own.y0; y < own.y1; ++y) {
        float* d = acc.at(own.x0, y);
        const float* s = img.at(own.x0, y);
        for (int x = own.x0; x < own.x1; ++x, d += 4, s += 4) over(d, s, d);
      }
    } else {
      overPiece(acc, p.rect, p.px, false);
    }
  }
  img = std::move(acc);
}

Image gatherRegions(Communicator& comm, const PartialImage& img, const Rect& mine) {
  // Every rank but rank 0 sends its region's pixels, trimmed; rank 0 places them, and its own,
  // in a clear frame. The ranks' regions tile the frame, so whatever is left out is blank.
  const bool root = comm.rank() == 0;
  const Gathered all = comm.gatherInPlace(pack(img, root ? Rect{} : mine), 0);
  if (!root) return {};
  Image out(img.width, img.height);
  const Rect own = intersect(img.window, mine);
  for (int y = own.y0; y < own.y1; ++y)
    std::copy_n(img.at(own.x0, y), static_cast<std::size_t>(own.x1 - own.x0) * 4,
                out.pixel(own.x0, y));
  for (int rank = 0; rank < all.ranks(); ++rank) {
    const std::uint8_t* piece = all.data(rank);
    const Rect r = pieceRect(piece, all.size(rank));
    if (r.empty()) continue;  // a blank region, or a strip of no pixels (more ranks than rows)
    if (r.x0 < 0 || r.y0 < 0 || r.x1 > img.width || r.y1 > img.height)
      throw Error("compositing: a region lies outside the image");
    const std::size_t rowBytes = static_cast<std::size_t>(r.x1 - r.x0) * 4 * sizeof(float);
    for (int y = r.y0; y < r.y1; ++y) {
      std::memcpy(out.pixel(r.x0, y), piece + 4 * sizeof(int) + (y - r.y0) * rowBytes, rowBytes);
    }
  }
  return out;
}

}  // namespace compositing
}  // namespace amrcast::render
