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

Rect nonEmpty(const Image& img, const Rect& r) {
  Rect b{r.x1, r.y1, r.x0, r.y0};
  for (int y = r.y0; y < r.y1; ++y) {
    const float* row = img.pixel(0, y);
    for (int x = r.x0; x < r.x1; ++x) {
      const float* p = row + 4 * x;
      if (p[3] > 0 || p[0] != 0 || p[1] != 0 || p[2] != 0) {
        b.x0 = std::min(b.x0, x), b.x1 = std::max(b.x1, x + 1);
        b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y + 1);
      }
    }
  }
  if (b.empty()) b = {r.x0, r.y0, r.x0, r.y0};
  return b;
}

Bytes pack(const Image& img, const Rect& r) {
  const Rect t = nonEmpty(img, r);
  Bytes b;
  const int hdr[4] = {t.x0, t.y0, t.x1, t.y1};
  for (int v : hdr) put(b, v);
  const std::size_t n = t.empty() ? 0 : static_cast<std::size_t>(t.x1 - t.x0) * (t.y1 - t.y0) * 4;
  b.reserve(b.size() + n * sizeof(float));
  for (int y = t.y0; y < t.y1 && !t.empty(); ++y) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(img.pixel(t.x0, y));
    b.insert(b.end(), p, p + static_cast<std::size_t>(t.x1 - t.x0) * 4 * sizeof(float));
  }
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

void overPiece(Image& dst, const Rect& r, const Rect& pr, const float* piece, bool pieceInFront) {
  // Outside the piece's rectangle the piece is empty: dst stays as it is.
  const int x0 = std::max(r.x0, pr.x0), x1 = std::min(r.x1, pr.x1);
  const int y0 = std::max(r.y0, pr.y0), y1 = std::min(r.y1, pr.y1);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      float* d = dst.pixel(x, y);
      const float* s =
          &piece[(static_cast<std::size_t>(y - pr.y0) * (pr.x1 - pr.x0) + (x - pr.x0)) * 4];
      if (pieceInFront) {
        over(s, d, d);
      } else {
        over(d, s, d);
      }
    }
  }
}

void compositeInOrder(Image& img, const Rect& region, std::vector<Piece>& pieces) {
  std::sort(pieces.begin(), pieces.end(),
            [](const Piece& a, const Piece& b) { return a.front < b.front; });
  if (region.empty()) return;
  // The accumulator covers the region alone, at offset (x0, y0).
  const int x0 = region.x0, y0 = region.y0;
  Image acc(region.x1 - x0, region.y1 - y0);
  const Rect local{0, 0, acc.width, acc.height};
  for (const Piece& p : pieces) {
    if (p.own) {
      // Own pixels, behind what is accumulated.
      for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x) {
          float* d = acc.pixel(x - x0, y - y0);
          over(d, img.pixel(x, y), d);
        }
    } else {
      const Rect pr{p.rect.x0 - x0, p.rect.y0 - y0, p.rect.x1 - x0, p.rect.y1 - y0};
      overPiece(acc, local, pr, p.px, false);
    }
  }
  for (int y = region.y0; y < region.y1; ++y) {
    std::copy_n(acc.pixel(0, y - y0), acc.width * 4, img.pixel(region.x0, y));
  }
}

Image gatherRegions(Communicator& comm, Image& img, const Rect& mine, int width, int height) {
  // Rank 0's own region stays where it is, in its image, which becomes the result: it sends
  // only an empty piece, and one process copies nothing.
  const bool root = comm.rank() == 0;
  const Rect sent = root ? Rect{} : mine;
  Bytes b;
  const int hdr[4] = {sent.x0, sent.y0, sent.x1, sent.y1};
  for (int v : hdr) put(b, v);
  if (!sent.empty()) {
    b.reserve(b.size() + static_cast<std::size_t>(sent.x1 - sent.x0) * (sent.y1 - sent.y0) * 4 *
                             sizeof(float));
  }
  for (int y = sent.y0; y < sent.y1 && !sent.empty(); ++y) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(img.pixel(sent.x0, y));
    b.insert(b.end(), p, p + static_cast<std::size_t>(sent.x1 - sent.x0) * 4 * sizeof(float));
  }
  const Gathered all = comm.gatherInPlace(b, 0);
  if (!root) return {};
  // The ranks' final regions tile the image, so the others' regions cover every pixel of rank
  // 0's image outside its own, where its partial pixels still are. Each is copied from where
  // the gather put it.
  Image out = std::move(img);
  for (int rank = 0; rank < all.ranks(); ++rank) {
    const std::uint8_t* piece = all.data(rank);
    const Rect r = pieceRect(piece, all.size(rank));
    if (r.empty()) continue;  // rank 0's, or a strip of no pixels (more ranks than rows)
    if (r.x0 < 0 || r.y0 < 0 || r.x1 > width || r.y1 > height)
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
