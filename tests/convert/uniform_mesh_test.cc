// The uniform mesh is exactly the trilinear sampling of the adaptive conforming field at every
// lattice point, in 3D and in 2D (one layer).
#include "convert/uniform_mesh.h"

#include <gtest/gtest.h>

#include <cmath>

#include "synth/datasets.h"

namespace amrcast::convert {
namespace {

TEST(UniformMesh, EqualsSamplingTheAdaptiveFieldAtEveryLatticePoint) {
  for (int dims : {3, 2}) {
    synth::RandomOptions o;
    o.seed = 21;
    o.dims = dims;
    o.levels = 4;
    o.rootBlocks = {2, 1, dims == 3 ? 2 : 1};
    o.blockCells = {4, 4, dims == 3 ? 4 : 1};
    Hierarchy h = synth::randomTree(o);
    VertexField f = computeVertexField(h, h.variables[0]);
    const Index3 n = uniformLattice(h);
    EXPECT_EQ(n.i, 2 * 4 * 8 + 1);
    EXPECT_EQ(n.j, 4 * 8 + 1);
    EXPECT_EQ(n.k, dims == 3 ? 2 * 4 * 8 + 1 : 1);
    std::vector<float> mesh(static_cast<std::size_t>(n.i * n.j * n.k), std::nanf(""));
    std::vector<int> writes(mesh.size(), 0);
    resampleUniform(h, f, [&](std::uint64_t first, const float* values, std::size_t count) {
      for (std::size_t i = 0; i < count; ++i) {
        mesh[first + i] = values[i];
        writes[first + i]++;  // leaves own disjoint points, so this is race-free
      }
    });
    const Vec3 dx = h.cellSize(h.levelCount() - 1);
    for (std::int64_t k = 0; k < n.k; ++k)
      for (std::int64_t j = 0; j < n.j; ++j)
        for (std::int64_t i = 0; i < n.i; ++i) {
          const std::size_t idx = static_cast<std::size_t>((k * n.j + j) * n.i + i);
          ASSERT_EQ(writes[idx], 1) << i << "," << j << "," << k;
          const Vec3 p{h.domain.lo.x + i * dx.x, h.domain.lo.y + j * dx.y,
                       h.domain.lo.z + k * dx.z};
          ASSERT_EQ(mesh[idx], static_cast<float>(sampleField(h, f, p)))
              << dims << "D " << i << "," << j << "," << k;
        }
  }
}

}  // namespace
}  // namespace amrcast::convert
