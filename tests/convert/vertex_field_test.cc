// Cell → vertex conversion: linear fields are exact at every vertex (domain boundary included),
// and the conforming field is continuous across every coarse–fine face, edge and corner, in 3D
// and in 2D (one vertex layer per block).
#include "convert/vertex_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"

#include "synth/datasets.h"
#include "synth/tree_builder.h"

namespace amrcast::convert {
namespace {

synth::RandomOptions randomOptions(std::uint64_t seed, int dims = 3) {
  synth::RandomOptions o;
  o.seed = seed;
  o.dims = dims;
  o.levels = 3 + static_cast<int>(seed % 3) + (dims == 2 ? 1 : 0);
  o.maxBlocks = 400;
  o.rootBlocks = {1 + static_cast<std::int64_t>(seed % 2), 1,
                  1 + static_cast<std::int64_t>((seed / 2) % 2)};
  const std::int64_t n[3][3] = {{4, 4, 4}, {8, 8, 8}, {6, 4, 2}};
  o.blockCells = {n[seed % 3][0], n[seed % 3][1], n[seed % 3][2]};
  if (dims == 2) o.blockCells.k = o.rootBlocks.k = 1;
  return o;
}

TEST(VertexField, LinearFieldsAreExactAtEveryVertex) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    const int dims = seed <= 12 ? 3 : 2;
    Hierarchy h = synth::randomTree(randomOptions(seed, dims));
    ASSERT_EQ(h.dims, dims);
    h.variables.clear();
    const double a = u(rng), b = u(rng), c = dims == 3 ? u(rng) : 0, d = 10 + u(rng);
    auto f = [&](Vec3 p) { return a * p.x + b * p.y + c * p.z + d; };
    synth::addField(h, "lin", f);
    VertexField vf = computeVertexField(h, h.variables[0]);
    EXPECT_EQ(vf.verts.k, dims == 3 ? h.blockCells.k + 1 : 1);
    double scale = 0;
    for (int k = 0; k < 8; ++k) {
      Vec3 p;
      for (int ax = 0; ax < 3; ++ax) p[ax] = (k >> ax) & 1 ? h.domain.hi[ax] : h.domain.lo[ax];
      scale = std::max(scale, std::fabs(f(p)));
    }
    double worst = 0;
    for (int blk = 0; blk < static_cast<int>(h.blocks.size()); ++blk) {
      const Box3 box = h.blockBox(h.blocks[blk]);
      const Vec3 dx = h.cellSize(h.blocks[blk].level);
      for (std::int64_t k = 0; k < vf.verts.k; ++k)
        for (std::int64_t j = 0; j < vf.verts.j; ++j)
          for (std::int64_t i = 0; i < vf.verts.i; ++i) {
            const Vec3 p{box.lo.x + i * dx.x, box.lo.y + j * dx.y, box.lo.z + k * dx.z};
            worst = std::max(worst, std::fabs(vf.at(blk, i, j, k) - f(p)) / scale);
          }
    }
    EXPECT_LT(worst, 1e-5) << "seed " << seed;
  }
}

// Largest difference between the interpolants of the leaves meeting at sample points on every
// leaf's surface (faces, edges and corners), relative to the field's range.
double largestJump(const Hierarchy& h, const VertexField& vf) {
  const double fractions[] = {0.0, 0.3, 0.5, 0.85, 1.0};
  double worst = 0;
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    if (!h.blocks[b].leaf) continue;
    const Box3 box = h.blockBox(h.blocks[b]);
    const Vec3 e = box.extent();
    for (int axis = 0; axis < h.dims; ++axis)
      for (int side = 0; side < 2; ++side)
        for (double s : fractions)
          for (double t : fractions) {
            Vec3 p;
            p[axis] = side ? box.hi[axis] : box.lo[axis];
            p[(axis + 1) % 3] = box.lo[(axis + 1) % 3] + s * e[(axis + 1) % 3];
            p[(axis + 2) % 3] = box.lo[(axis + 2) % 3] + t * e[(axis + 2) % 3];
            const double mine = interpolateBlock(h, vf, b, p);
            for (int o = 0; o < h.childCount(); ++o) {
              Vec3 q = p;
              const double eps = 1e-7 * e.x;
              for (int a = 0; a < h.dims; ++a) q[a] += ((o >> a) & 1 ? eps : -eps);
              const int other = findLeaf(h, q);
              if (other < 0 || other == b) continue;
              worst = std::max(worst, std::fabs(interpolateBlock(h, vf, other, p) - mine));
            }
          }
  }
  return worst / std::max(1e-30, static_cast<double>(vf.max - vf.min));
}

TEST(VertexField, ConformingIsContinuousAcrossLevelJumpsAverageIsNot) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  double worstConforming = 0, worstAverage = 0;
  int cracked = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    // Every fifth tree is 2D.
    Hierarchy h = synth::randomTree(randomOptions(seed, seed % 5 == 0 ? 2 : 3));
    h.variables.clear();
    const double kx = 1 + 4 * u(rng), ky = 1 + 4 * u(rng), kz = 1 + 4 * u(rng), ph = 6 * u(rng);
    synth::addField(h, "wave", [&](Vec3 p) {
      return 2 + std::sin(kx * p.x + ph) * std::cos(ky * p.y) + 0.5 * std::sin(kz * p.z * p.x);
    });
    VertexOptions conforming;
    const double jc = largestJump(h, computeVertexField(h, h.variables[0], conforming));
    VertexOptions average;
    average.mode = VertexMode::kAverage;
    const double ja = largestJump(h, computeVertexField(h, h.variables[0], average));
    EXPECT_LT(jc, 1e-5) << "seed " << seed;
    worstConforming = std::max(worstConforming, jc);
    worstAverage = std::max(worstAverage, ja);
    cracked += ja > 1e-4 ? 1 : 0;
  }
  std::printf(
      "largest relative jump across level changes: conforming %.3g, average %.3g (%d of 50 trees > "
      "1e-4)\n",
      worstConforming, worstAverage, cracked);
  // The measurement is real: plain averaging leaves cracks on most trees.
  EXPECT_GT(cracked, 25);
  RecordProperty("conforming_jump", std::to_string(worstConforming));
  RecordProperty("average_jump", std::to_string(worstAverage));
}

TEST(VertexField, ConstantFieldStaysConstantAndPositiveFieldsStayPositive) {
  Hierarchy h = synth::randomTree(randomOptions(4));
  h.variables.clear();
  synth::addField(h, "one", [](Vec3) { return 3.25; });
  // A steep positive field at the boundary: extrapolation would go negative.
  synth::addField(h, "steep", [](Vec3 p) { return p.x > 0.45 ? 1e-3 : 10.0; });
  VertexField c = computeVertexField(h, h.variables[0]);
  EXPECT_EQ(c.min, 3.25f);
  EXPECT_EQ(c.max, 3.25f);
  VertexField s = computeVertexField(h, h.variables[1]);
  EXPECT_GT(s.min, 0.0f);
}

TEST(VertexField, Refuses1D) {
  Hierarchy h;
  h.dims = 1;
  h.blockCells = {4, 1, 1};
  h.blocks.resize(1);
  h.link();
  h.variables = {{"x", FloatBuffer(4, 1.0f)}};
  EXPECT_THROW(computeVertexField(h, h.variables[0]), UnsupportedError);
}

}  // namespace
}  // namespace amrcast::convert
