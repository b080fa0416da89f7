// Cell → vertex conversion per level (DESIGN §4, paper §4 Fig. 4), crack-free across level
// jumps, and the reconstructed field it defines: trilinear inside the leaf containing a point.
#pragma once

#include <cstdint>
#include <vector>

#include "common/hierarchy.h"
#include "common/trilinear.h"

namespace amrcast::convert {

enum class VertexMode {
  kConforming,  // vertices on a coarser leaf's surface take its trilinear interpolant
  kAverage,     // plain mean of the incident cells (the paper's cracks, kept to measure them)
};

// One variable's vertex values for every block, leaves and parents alike. A level-ℓ block at
// block coordinate b owns the level-ℓ lattice vertices b·n … b·n+n on each axis (x fastest,
// (nx+1)(ny+1)(nz+1) per block); same-level neighbours hold identical copies of shared vertices.
// A 2D hierarchy has one layer of vertices per block, (nx+1)(ny+1): verts.k is 1.
struct VertexField {
  Index3 verts{9, 9, 9};  // vertices per block edge: cells + 1
  FloatBuffer data;
  float min = 0, max = 0;  // over all stored vertices
  std::int64_t perBlock() const { return verts.i * verts.j * verts.k; }
  const float* brick(int block) const { return data.data() + block * perBlock(); }
  float at(int block, std::int64_t i, std::int64_t j, std::int64_t k) const {
    return brick(block)[(k * verts.j + j) * verts.i + i];
  }
};

struct VertexOptions {
  VertexMode mode = VertexMode::kConforming;
  int threads = 0;  // 0: all cores
};

// Requires a valid, linked 2D or 3D hierarchy whose parents already hold their children's average.
// Conforming mode (the default) is exact for linear fields everywhere, domain boundary
// included: see docs/conversion.md for the boundary rule and why it departs from a plain mean.
VertexField computeVertexField(const Hierarchy& h, const Variable& v,
                               const VertexOptions& options = {});

// The vertex pass over chosen blocks, for a caller that holds only some blocks' data (a streamed
// conversion): cells[b] points at block b's cells and bricks[b] at its vertex brick, for every
// block vertexDependencies() names; the others may be null. Blocks are converted coarse to
// fine, so that a brick is written before a finer block reads it. The bits are those of
// computeVertexField(), which is this over every block.
void convertBlocks(const Hierarchy& h, const std::vector<const float*>& cells,
                   const std::vector<float*>& bricks, const std::vector<int>& blocks,
                   const VertexOptions& options = {});

// What converting `blocks` needs, in block order: the blocks to convert with them (they and,
// transitively, the coarser leaves whose interpolant their vertices take) and the blocks whose
// cells those read (a superset).
struct VertexDependencies {
  std::vector<int> convert, cells;
};
VertexDependencies vertexDependencies(const Hierarchy& h, const std::vector<int>& blocks);

// The leaf whose closed box contains p (ties go to the block of higher coordinate, so that every
// point has one answer); -1 outside the domain.
int findLeaf(const Hierarchy& h, Vec3 p);
// The block at level ≤ maxLevel covering p: a leaf, or the parent standing in for it at the cap.
int findBlock(const Hierarchy& h, Vec3 p, int maxLevel);

// Trilinear interpolation inside one cell of a brick: cell idx (lower vertex), fractions t. A
// flat axis (one vertex layer, a 2D brick) has idx 0 and t 0, and its stride is 0, so that the
// corners it reads are the layer's own: bilinear.
inline double trilinear(const float* b, const Index3& verts, const std::int64_t idx[3],
                        const double t[3]) {
  const std::int64_t base = (idx[2] * verts.j + idx[1]) * verts.i + idx[0];
  const std::int64_t sy = verts.j > 1 ? verts.i : 0, sz = verts.k > 1 ? verts.i * verts.j : 0;
  const double c[8] = {b[base],      b[base + 1],      b[base + sy],      b[base + sy + 1],
                       b[base + sz], b[base + sz + 1], b[base + sz + sy], b[base + sz + sy + 1]};
  return amrcast::trilinear(c, t[0], t[1], t[2]);
}

// Trilinear interpolation of a block's vertex brick at p (clamped into the block).
double interpolateBlock(const Hierarchy& h, const VertexField& f, int block, Vec3 p);
double interpolateBrick(const Hierarchy& h, const float* brick, Index3 verts, int block, Vec3 p);

// The reconstructed field at p; NaN outside the domain.
double sampleField(const Hierarchy& h, const VertexField& f, Vec3 p);

}  // namespace amrcast::convert
