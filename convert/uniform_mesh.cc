// Uniform resampling of the conforming field; see uniform_mesh.h.
#include "convert/uniform_mesh.h"

#include <tbb/parallel_for.h>

#include <atomic>

namespace amrcast::convert {

Index3 uniformLattice(const Hierarchy& h) {
  Index3 n = h.levelBlocks(h.levelCount() - 1);
  for (int a = 0; a < 3; ++a) n[a] = a < h.dims ? n[a] * h.blockCells[a] + 1 : 1;
  return n;
}

std::uint64_t uniformBytes(const Hierarchy& h, bool keepFloat) {
  const Index3 n = uniformLattice(h);
  const std::uint64_t points = static_cast<std::uint64_t>(n.i) * n.j * n.k;
  return points * (keepFloat ? 5 : 1);
}

void resampleUniform(const Hierarchy& h, const VertexField& f, const RowSink& storeRow,
                     const std::function<void(std::size_t, std::size_t)>& progress) {
  const int finest = h.levelCount() - 1;
  const Index3 lattice = uniformLattice(h);
  std::vector<int> leaves;
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    if (h.blocks[b].leaf) leaves.push_back(b);
  }
  std::atomic<std::size_t> done{0};
  tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t li) {
    const int b = leaves[li];
    const Block& blk = h.blocks[b];
    const std::int64_t r = std::int64_t(1) << (finest - blk.level);
    // The leaf owns the lattice points of its half-open box [lo, hi), and those on the domain's
    // upper faces when it touches them: the same rule findLeaf() follows. A lattice point at
    // local index m lies at u = m / r cells into the block (exact: r is a power of two).
    std::int64_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a) {
      if (lattice[a] == 1) {  // a 2D mesh's one layer
        hi[a] = 1;
        continue;
      }
      lo[a] = blk.coord[a] * h.blockCells[a] * r;
      hi[a] = lo[a] + h.blockCells[a] * r;
      if (hi[a] == lattice[a] - 1) hi[a] = lattice[a];
    }
    auto split = [&](int a, std::int64_t m, std::int64_t* idx, double* t) {
      const std::int64_t cells = f.verts[a] - 1;
      if (cells == 0) {
        *idx = 0;
        *t = 0;
        return;
      }
      const double u = static_cast<double>(m) / static_cast<double>(r);
      *idx = std::min<std::int64_t>(m / r, cells - 1);
      *t = u - static_cast<double>(*idx);
    };
    const float* brick = f.brick(b);
    std::vector<float> row(static_cast<std::size_t>(hi[0] - lo[0]));
    std::vector<std::int64_t> ix(row.size());
    std::vector<double> tx(row.size());
    for (std::size_t i = 0; i < row.size(); ++i)
      split(0, static_cast<std::int64_t>(i), &ix[i], &tx[i]);
    for (std::int64_t k = lo[2]; k < hi[2]; ++k)
      for (std::int64_t j = lo[1]; j < hi[1]; ++j) {
        std::int64_t idx[3];
        double t[3];
        split(1, j - lo[1], &idx[1], &t[1]);
        split(2, k - lo[2], &idx[2], &t[2]);
        for (std::size_t i = 0; i < row.size(); ++i) {
          idx[0] = ix[i];
          t[0] = tx[i];
          row[i] = static_cast<float>(trilinear(brick, f.verts, idx, t));
        }
        storeRow(static_cast<std::uint64_t>((k * lattice.j + j) * lattice.i + lo[0]), row.data(),
                 row.size());
      }
    const std::size_t d = ++done;
    if (progress) progress(d, leaves.size());
  });
}

}  // namespace amrcast::convert
