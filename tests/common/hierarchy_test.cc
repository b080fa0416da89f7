// Tests of the AMR hierarchy: derived links, structural validation and parent restriction.
#include "common/hierarchy.h"

#include <gtest/gtest.h>

#include "common/error.h"

#include "synth/datasets.h"
#include "synth/tree_builder.h"

namespace amrcast {
namespace {

// Splits a leaf without any balancing, for building invalid trees.
void splitRaw(Hierarchy& h, int b) {
  h.blocks[b].leaf = false;
  for (int c = 0; c < h.childCount(); ++c) {
    Block child;
    child.level = h.blocks[b].level + 1;
    const Index3 off = childOffset(c);
    for (int a = 0; a < h.dims; ++a) child.coord[a] = 2 * h.blocks[b].coord[a] + off[a];
    h.blocks.push_back(child);
  }
  h.link();
}

bool hasRule(const std::vector<Violation>& v, const std::string& rule) {
  for (const Violation& x : v) {
    if (x.rule == rule) return true;
  }
  return false;
}

TEST(Hierarchy, LinksAreSymmetricAndMatchCoordinates) {
  synth::RandomOptions o;
  o.seed = 7;
  o.rootBlocks = {2, 1, 2};
  Hierarchy h = synth::randomTree(o);
  ASSERT_GT(h.blocks.size(), 50u);
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    const Block& blk = h.blocks[b];
    for (int f = 0; f < 6; ++f) {
      const int n = blk.neighbors[f];
      if (n < 0) continue;
      EXPECT_EQ(h.blocks[n].level, blk.level);
      EXPECT_EQ(h.blocks[n].neighbors[f ^ 1], b) << "face " << f << " of block " << b;
      EXPECT_EQ(h.blocks[n].coord[f / 2] - blk.coord[f / 2], (f % 2) ? 1 : -1);
    }
    for (int c = 0; c < 8; ++c) {
      if (blk.children[c] < 0) continue;
      EXPECT_EQ(h.blocks[blk.children[c]].parent, b);
      const Index3 off = childOffset(c);
      for (int a = 0; a < 3; ++a)
        EXPECT_EQ(h.blocks[blk.children[c]].coord[a], 2 * blk.coord[a] + off[a]);
    }
  }
}

TEST(Hierarchy, RandomTreesAreValidAndBalanced) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    synth::RandomOptions o;
    o.seed = seed;
    o.levels = 3 + static_cast<int>(seed % 4);
    o.rootBlocks = {1 + static_cast<std::int64_t>(seed % 3), 1,
                    1 + static_cast<std::int64_t>(seed % 2)};
    Hierarchy h = synth::randomTree(o);
    EXPECT_TRUE(validateStructure(h).empty())
        << "seed " << seed << ": " << validateStructure(h)[0].toString();
  }
}

TEST(Hierarchy, DefaultBowShockIsThePapersDataset) {
  Hierarchy h = synth::bowShock({});
  EXPECT_EQ(h.blocks.size(), 361u);
  EXPECT_EQ(h.leafCount(), 316);
  EXPECT_EQ(h.levelCount(), 7);
  EXPECT_EQ(h.variables.size(), 8u);
  EXPECT_TRUE(validateStructure(h).empty());
  // The density jumps about fourfold across the shock, upstream 1.
  const Variable* dens = h.variable("dens");
  ASSERT_NE(dens, nullptr);
  float lo = 1e30f, hi = -1e30f;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    // Away from the body: leaves whose centre lies outside it.
    const Vec3 c = h.blockBox(h.blocks[b]).center();
    if (!h.blocks[b].leaf || (c.x + 0.25) * (c.x + 0.25) + c.y * c.y + c.z * c.z < 0.3 * 0.3)
      continue;
    for (int i = 0; i < 512; ++i) {
      lo = std::min(lo, dens->data[b * 512 + i]);
      hi = std::max(hi, dens->data[b * 512 + i]);
    }
  }
  EXPECT_NEAR(lo, 1.0f, 1e-3);
  EXPECT_GT(hi / lo, 3.5f);
  EXPECT_LT(hi / lo, 5.0f);
}

// The 2D bow shock: the same shock's z = 0 plane, 361 blocks of 8×8×1 in 7 levels.
TEST(Hierarchy, TwoDimensionalBowShockIsTheShocksPlane) {
  synth::BowShockOptions o;
  o.dims = 2;
  o.blockCells = {8, 8, 1};
  Hierarchy h = synth::bowShock(o);
  EXPECT_EQ(h.dims, 2);
  EXPECT_EQ(h.blocks.size(), 361u);
  EXPECT_EQ(h.levelCount(), 7);
  EXPECT_TRUE(validateStructure(h).empty());
  // The finest leaves lie mostly across the shock, where the density jumps (the rest are there
  // for balance, or spend the block budget nearest the shock).
  const Variable* dens = h.variable("dens");
  int finest = 0, alongTheShock = 0;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    if (!h.blocks[b].leaf || h.blocks[b].level != 6) continue;
    ++finest;
    float lo = 1e30f, hi = -1e30f;
    for (int i = 0; i < 64; ++i) {
      lo = std::min(lo, dens->data[b * 64 + i]);
      hi = std::max(hi, dens->data[b * 64 + i]);
    }
    alongTheShock += hi > 1.05f * lo;
  }
  EXPECT_GT(finest, 10);
  EXPECT_GT(alongTheShock, finest / 2);
  o.blocks = 362;
  EXPECT_THROW(synth::bowShock(o), UsageError);  // 1 + 4k blocks in 2D
}

TEST(Hierarchy, UnbalancedTreeIsReportedAcrossFacesEdgesAndCorners) {
  // Refine the root, then child 0 twice more: child 0's grandchildren touch level-1 blocks
  // through faces, edges and corners.
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8});
  splitRaw(h, 0);
  splitRaw(h, h.blocks[0].children[7]);  // high corner child of the root
  // Its low corner child touches the other level-1 blocks through faces, edges and corners.
  const int c = h.blocks[h.blocks[0].children[7]].children[0];
  splitRaw(h, c);
  std::vector<Violation> v = validateStructure(h);
  ASSERT_TRUE(hasRule(v, "unbalanced"));
  ValidateOptions allow;
  allow.allowUnbalanced = true;
  EXPECT_TRUE(validateStructure(h, allow).empty());
  // One line per offending leaf, naming the first coarse contact (here a corner).
  EXPECT_EQ(v.size(), 7u);  // the eighth (high corner) only touches level-2 blocks
  EXPECT_NE(v[0].message.find("offset -1,-1,-1"), std::string::npos) << v[0].toString();
  EXPECT_NE(v[0].message.find("is at refine level 2"), std::string::npos) << v[0].toString();
}

TEST(Hierarchy, EdgeOnlyImbalanceIsFound) {
  // 2D: refine root, then child 3 (high x, high y) twice at its low-low corner; the finest
  // blocks touch child 0 (low, low) only through a corner.
  Hierarchy h = synth::makeRoots(2, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 1});
  splitRaw(h, 0);
  const int c3 = h.blocks[0].children[3];
  splitRaw(h, c3);
  const int g0 = h.blocks[c3].children[0];
  // Make every face neighbour of g0's future children fine enough: refine children 1 and 2 of
  // the root so that only the corner contact with child 0 remains coarse.
  splitRaw(h, h.blocks[0].children[1]);
  splitRaw(h, h.blocks[0].children[2]);
  splitRaw(h, g0);
  std::vector<Violation> v = validateStructure(h);
  ASSERT_TRUE(hasRule(v, "unbalanced")) << (v.empty() ? "none" : v[0].toString());
  bool corner = false;
  for (const Violation& x : v)
    corner = corner || x.message.find("offset -1,-1,0") != std::string::npos;
  EXPECT_TRUE(corner);
}

TEST(Hierarchy, GapsAndOverlapsAreNamed) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {2, 1, 1}, {8, 8, 8});
  splitRaw(h, 1);
  Hierarchy gap = h;
  gap.blocks.erase(gap.blocks.begin() + 5);
  gap.link();
  EXPECT_TRUE(hasRule(validateStructure(gap), "gap"));
  Hierarchy overlap = h;
  overlap.blocks[1].leaf = true;
  EXPECT_TRUE(hasRule(validateStructure(overlap), "overlap"));
  Hierarchy dup = h;
  dup.blocks.push_back(dup.blocks[3]);
  EXPECT_TRUE(hasRule(dup.link(), "overlap"));
  Hierarchy noRoot = h;
  noRoot.blocks.erase(noRoot.blocks.begin());
  noRoot.link();
  EXPECT_TRUE(hasRule(validateStructure(noRoot), "gap"));
}

TEST(Hierarchy, ParentsHoldTheAverageOfTheirChildren) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {4, 4, 4});
  synth::refineBalanced(h, 0);
  synth::addField(h, "dens", [](Vec3 p) { return 1.0 + p.x + 10 * p.y * p.y + 100 * p.z * p.x; });
  const Variable& v = h.variables[0];
  // Parent cell (1,2,3) covers fine cells (2..3, 0..1, 2..3) of child 1|2 (x low, y high, z high)
  // = 6.
  const int child = h.blocks[0].children[6];
  double sum = 0;
  for (int k = 2; k < 4; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 2; i < 4; ++i) sum += v.data[child * 64 + (k * 4 + j) * 4 + i];
  EXPECT_FLOAT_EQ(v.data[0 * 64 + (3 * 4 + 2) * 4 + 1], static_cast<float>(sum / 8));
}

}  // namespace
}  // namespace amrcast
