// Empty space inside an 8-bit block: the box around the cells that the transfer function can
// make visible. A trilinear value lies between its cell's smallest and largest corner, so a
// cell whose corner range holds only table entries of opacity 0 classifies every point in it
// as transparent, and point samples there add nothing. The ray caster samples a block's chord
// only where it meets this box, which leaves the image as it was (docs/rendering.md, "Empty
// space inside blocks").
#pragma once

#include <array>
#include <cstdint>

#include "common/geometry.h"
#include "render/transfer_function.h"

namespace amrcast::render {

// Cells [lo, hi) per axis; empty when no cell can be visible.
struct CellBox {
  Index3 lo, hi;
  bool empty() const { return !(lo.i < hi.i && lo.j < hi.j && lo.k < hi.k); }
};

// The cells of a brick of verts.i × verts.j × verts.k vertices (x fastest) whose corner range
// meets an entry of `table` with opacity > 0.
CellBox occupiedCells(const std::uint8_t* brick, Index3 verts, const std::array<Rgba, 256>& table);

}  // namespace amrcast::render
