// Uniform resampling of the conforming field; see uniform_mesh.h.
#include "convert/uniform_mesh.h"

#include <tbb/parallel_for.h>

#include <atomic>

namespace amrcast::convert {

Index3 uniformLattice(const Hierarchy& h) {
  Index3 n = h.levelBlocks(h.levelCount() - 1);
  for (int a = 0; a < 3; ++a) n[a] = n[a] * h.blockCells[a] + 1;
  return n;
}

std::uint64_t uniformBytes(const Hierarchy& h, bool keepFloat) {
  const Index3 n = uniformLattice(h);
  const std::uint64_t points = static_cast<std::uint64_t>(n.i) * n.j * n.k;
  return points * (keepFloat ? 5 : 1);
}

void resampleUniform(const Hierarchy& h, const VertexField& f,
                     const std::function<void(std::uint64_t, float)>& store,
                     const std::function<void(std::size_t, std::size_t)>& progress) {
  const int finest = h.levelCount() - 1;
  const Index3 lattice = uniformLattice(h);
  const Vec3 dx = h.cellSize(finest);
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
    // upper faces when it touches them: the same rule findLeaf() follows.
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = blk.coord[a] * h.blockCells[a] * r;
      hi[a] = lo[a] + h.blockCells[a] * r;
      if (hi[a] == lattice[a] - 1) hi[a] = lattice[a];
    }
    for (std::int64_t k = lo[2]; k < hi[2]; ++k)
      for (std::int64_t j = lo[1]; j < hi[1]; ++j)
        for (std::int64_t i = lo[0]; i < hi[0]; ++i) {
          const Vec3 p{h.domain.lo.x + static_cast<double>(i) * dx.x, h.domain.lo.y + static_cast<double>(j) * dx.y,
                       h.domain.lo.z + static_cast<double>(k) * dx.z};
          store(static_cast<std::uint64_t>((k * lattice.j + j) * lattice.i + i),
                static_cast<float>(interpolateBlock(h, f, b, p)));
        }
    const std::size_t d = ++done;
    if (progress) progress(d, leaves.size());
  });
}

}  // namespace amrcast::convert
