// The block table: blocks placed from their bounding boxes (to the stored precision, through
// gid where that precision cannot tell), and the file's own links cross-checked.
#include "flash/block_table.h"

#include <gtest/gtest.h>

#include "synth/datasets.h"
#include "synth/tree_builder.h"

namespace amrcast::flash {
namespace {

TEST(BlockTable, PlacesBlocksFromBoundingBoxesAndChecksGid) {
  BlockTable t;
  t.dims = 2;
  t.blockCells = {8, 8, 1};
  // A root [0,1]^2 and its four children.
  t.refineLevel = {1, 2, 2, 2, 2};
  t.nodeType = {2, 1, 1, 1, 1};
  t.bbox = {{{0, 0, 0}, {1, 1, 1}},
            {{0, 0, 0}, {0.5, 0.5, 1}},
            {{0.5, 0, 0}, {1, 0.5, 1}},
            {{0, 0.5, 0}, {0.5, 1, 1}},
            {{0.5, 0.5, 0}, {1, 1, 1}}};
  t.gidWidth = gidWidthFor(2);
  t.gid = {-21, -21, -21, -21, -1, 2,  3,  4,  5,   //
           -21, 3,   -21, 4,   1,  -1, -1, -1, -1,  //
           2,   -21, -21, 5,   1,  -1, -1, -1, -1,  //
           -21, 5,   2,   -21, 1,  -1, -1, -1, -1,  //
           4,   -21, 3,   -21, 1,  -1, -1, -1, -1};
  BuildResult r = buildHierarchy(t);
  ASSERT_TRUE(r.usable);
  EXPECT_TRUE(r.violations.empty()) << r.violations[0].toString();
  EXPECT_EQ(r.hierarchy.blocks[4].coord, (Index3{1, 1, 0}));
  t.gid[1 * 9 + 1] = 5;  // block 2's +x neighbour named wrongly
  BuildResult bad = buildHierarchy(t);
  ASSERT_EQ(bad.violations.size(), 1u);
  EXPECT_EQ(bad.violations[0].rule, "gid");
  EXPECT_EQ(bad.violations[0].block, 1);
}

TEST(BlockTable, DeepLevelsBeyondFloatPrecisionArePlacedThroughGid) {
  // A chain of refinements to level 30 in float32 geometry: bounding boxes cannot resolve the
  // deepest blocks, so their places come from gid.
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {2, 2, 2});
  int b = 0;
  for (int l = 0; l < 29; ++l) {
    synth::refineBalanced(h, b);
    b = h.blocks[b].children[7];
  }
  BlockTable t;
  t.blockCells = {2, 2, 2};
  t.gidWidth = gidWidthFor(3);
  t.geometryEpsilon = 0x1p-24;
  for (const Block& blk : h.blocks) {
    t.refineLevel.push_back(blk.level + 1);
    t.nodeType.push_back(blk.leaf ? 1 : 2);
    Box3 box = h.blockBox(blk);
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = static_cast<float>(box.lo[a]);
      box.hi[a] = static_cast<float>(box.hi[a]);
    }
    t.bbox.push_back(box);
    for (int f = 0; f < 6; ++f) t.gid.push_back(blk.neighbors[f] >= 0 ? blk.neighbors[f] + 1 : -21);
    t.gid.push_back(blk.parent >= 0 ? blk.parent + 1 : -1);
    for (int c = 0; c < 8; ++c) t.gid.push_back(blk.children[c] >= 0 ? blk.children[c] + 1 : -1);
  }
  BuildResult r = buildHierarchy(t);
  ASSERT_TRUE(r.usable) << (r.violations.empty() ? "" : r.violations[0].toString());
  for (std::size_t i = 0; i < h.blocks.size(); ++i) {
    EXPECT_EQ(r.hierarchy.blocks[i].coord, h.blocks[i].coord) << i;
  }
}

}  // namespace
}  // namespace amrcast::flash
