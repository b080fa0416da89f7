// Empty space inside a block; see occupancy.h.
#include "render/occupancy.h"

#include <algorithm>
#include <vector>

namespace amrcast::render {

CellBox occupiedCells(const std::uint8_t* brick, Index3 verts, const std::array<Rgba, 256>& table) {
  // visible[q + 1] − visible[p]: how many entries p … q have opacity.
  std::array<int, 257> visible{};
  for (int q = 0; q < 256; ++q) visible[q + 1] = visible[q] + (table[q].a > 0 ? 1 : 0);
  CellBox box{{verts.i, verts.j, verts.k}, {0, 0, 0}};
  const std::int64_t nx = verts.i, ny = verts.j, nz = verts.k;
  if (nx < 2 || ny < 2 || nz < 2) return box;
  std::vector<std::uint8_t> lo(static_cast<std::size_t>(nx)), hi(lo.size());
  for (std::int64_t k = 0; k + 1 < nz; ++k) {
    for (std::int64_t j = 0; j + 1 < ny; ++j) {
      // The four rows of the cells' corners, reduced to one row of smallest and largest.
      const std::uint8_t* r00 = brick + (k * ny + j) * nx;
      const std::uint8_t *r01 = r00 + nx, *r10 = r00 + nx * ny, *r11 = r10 + nx;
      for (std::int64_t i = 0; i < nx; ++i) {
        lo[i] = std::min(std::min(r00[i], r01[i]), std::min(r10[i], r11[i]));
        hi[i] = std::max(std::max(r00[i], r01[i]), std::max(r10[i], r11[i]));
      }
      for (std::int64_t i = 0; i + 1 < nx; ++i) {
        const int a = std::min(lo[i], lo[i + 1]), b = std::max(hi[i], hi[i + 1]);
        if (visible[b + 1] == visible[a]) continue;
        box.lo = {std::min(box.lo.i, i), std::min(box.lo.j, j), std::min(box.lo.k, k)};
        box.hi = {std::max(box.hi.i, i + 1), std::max(box.hi.j, j + 1), std::max(box.hi.k, k + 1)};
      }
    }
  }
  return box;
}

}  // namespace amrcast::render
