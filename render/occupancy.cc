// Empty space inside a block; see occupancy.h.
#include "render/occupancy.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace amrcast::render {

namespace {

// The entries of opacity > 0 as runs [lo, hi] of consecutive values.
struct Run {
  int lo, hi;
};

std::vector<Run> visibleRuns(const std::array<Rgba, 256>& table) {
  std::vector<Run> runs;
  for (int q = 0; q < 256; ++q) {
    if (!(table[q].a > 0)) continue;
    if (!runs.empty() && runs.back().hi == q - 1) {
      runs.back().hi = q;
    } else {
      runs.push_back({q, q});
    }
  }
  return runs;
}

}  // namespace

CellBox occupiedCells(const std::uint8_t* brick, Index3 verts, const std::array<Rgba, 256>& table) {
  CellBox box{{verts.i, verts.j, verts.k}, {0, 0, 0}};
  const std::int64_t nx = verts.i, ny = verts.j, nz = verts.k;
  if (nx < 2 || ny < 2 || nz < 2) return box;
  const std::vector<Run> runs = visibleRuns(table);
  if (runs.empty()) return box;
  // Row by row (this file is compiled with -O3, so the loops over a row vectorize): the
  // smallest and largest of the four rows of corners, then of neighbouring pairs (the cells),
  // then whether the cells' ranges meet a visible run.
  // The rows are taken from both ends inwards, so that a block visible at its corners is done
  // after a few rows: once the box spans the block, no other row can change it.
  std::vector<std::uint8_t> lo(static_cast<std::size_t>(nx)), hi(lo.size()), vis(lo.size());
  const std::int64_t cells = nx - 1;
  auto outsideIn = [](std::int64_t n, std::int64_t m) {
    return m % 2 == 0 ? m / 2 : n - 1 - m / 2;
  };
  for (std::int64_t mk = 0; mk + 1 < nz; ++mk) {
    const std::int64_t k = outsideIn(nz - 1, mk);
    for (std::int64_t mj = 0; mj + 1 < ny; ++mj) {
      const std::int64_t j = outsideIn(ny - 1, mj);
      const std::uint8_t* r00 = brick + (k * ny + j) * nx;
      const std::uint8_t *r01 = r00 + nx, *r10 = r00 + nx * ny, *r11 = r10 + nx;
      for (std::int64_t i = 0; i < nx; ++i) {
        lo[i] = std::min(std::min(r00[i], r01[i]), std::min(r10[i], r11[i]));
        hi[i] = std::max(std::max(r00[i], r01[i]), std::max(r10[i], r11[i]));
      }
      for (std::int64_t i = 0; i < cells; ++i) {
        lo[i] = std::min(lo[i], lo[i + 1]);
        hi[i] = std::max(hi[i], hi[i + 1]);
      }
      std::fill(vis.begin(), vis.end(), std::uint8_t{0});
      for (const Run& r : runs) {
        const std::uint8_t a = static_cast<std::uint8_t>(r.lo), b = static_cast<std::uint8_t>(r.hi);
        for (std::int64_t i = 0; i < cells; ++i) vis[i] |= (lo[i] <= b) & (hi[i] >= a);
      }
      const void* first = std::memchr(vis.data(), 1, static_cast<std::size_t>(cells));
      if (!first) continue;
      const std::int64_t i0 = static_cast<const std::uint8_t*>(first) - vis.data();
      const std::int64_t i1 = static_cast<const std::uint8_t*>(
                                  memrchr(vis.data(), 1, static_cast<std::size_t>(cells))) -
                              vis.data() + 1;
      box.lo = {std::min(box.lo.i, i0), std::min(box.lo.j, j), std::min(box.lo.k, k)};
      box.hi = {std::max(box.hi.i, i1), std::max(box.hi.j, j + 1), std::max(box.hi.k, k + 1)};
      if (box.lo == Index3{0, 0, 0} && box.hi == Index3{cells, ny - 1, nz - 1}) return box;
    }
  }
  return box;
}

}  // namespace amrcast::render
