// levels.vdb: per-level vertex grids that read back exactly, with the transform and metadata of
// DESIGN §4, and that OpenVDB's own vdb_print opens.
#include "dataset/levels_vdb.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <set>
#include <tuple>

#include "convert/vertex_field.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::dataset {
namespace {

using convert::computeVertexField;
using convert::VertexField;

TEST(LevelsVdb, ReadsBackTheVertexValuesExactly) {
  synth::RandomOptions o;
  o.seed = 9;
  o.levels = 4;
  o.rootBlocks = {2, 1, 1};
  o.blockCells = {4, 4, 4};
  Hierarchy h = synth::randomTree(o);
  VertexField dens = computeVertexField(h, h.variables[0]);
  VertexField pres = computeVertexField(h, h.variables[1]);
  const std::string path = test::scratchDir("vdb") + "/levels.vdb";
  writeLevelsVdb(
      path, h,
      {{"dens", dens.verts, dens.data.data(), {}}, {"pres", pres.verts, pres.data.data(), {}}});

  VdbFile file(path);
  const int L = h.levelCount();
  EXPECT_EQ(file.gridNames().size(), static_cast<std::size_t>(3 * L));
  std::vector<std::set<std::tuple<std::int64_t, std::int64_t, std::int64_t>>> unique(L);
  for (int b = 0; b < static_cast<int>(h.blocks.size()); ++b) {
    const Block& blk = h.blocks[b];
    const std::string g = "dens.L" + std::to_string(blk.level + 1);
    for (std::int64_t k = 0; k <= 4; ++k)
      for (std::int64_t j = 0; j <= 4; ++j)
        for (std::int64_t i = 0; i <= 4; ++i) {
          const Index3 v{blk.coord.i * 4 + i, blk.coord.j * 4 + j, blk.coord.k * 4 + k};
          bool active = false;
          ASSERT_EQ(file.floatValue(g, v, &active), dens.at(b, i, j, k));
          ASSERT_TRUE(active);
          ASSERT_EQ(file.floatValue("pres.L" + std::to_string(blk.level + 1), v),
                    pres.at(b, i, j, k));
          unique[blk.level].insert({v.i, v.j, v.k});
        }
    bool active = false;
    EXPECT_EQ(file.blockKind("blocks.L" + std::to_string(blk.level + 1), blk.coord, &active),
              blk.leaf ? 1 : 2);
    EXPECT_TRUE(active);
  }
  for (int l = 0; l < L; ++l) {
    const std::string g = "dens.L" + std::to_string(l + 1);
    EXPECT_EQ(file.activeVoxels(g), static_cast<std::int64_t>(unique[l].size()));
    EXPECT_EQ(file.metadata(g, "level"), std::to_string(l + 1));
    EXPECT_EQ(file.metadata(g, "variable"), "dens");
    const Vec3 h0 = h.cellSize(l);
    EXPECT_DOUBLE_EQ(file.voxelSize(g).x, h0.x);
    const Vec3 w = file.indexToWorld(g, {3, 5, 7});
    EXPECT_NEAR(w.x, h.domain.lo.x + 3 * h0.x, 1e-12);
    EXPECT_NEAR(w.y, h.domain.lo.y + 5 * h0.y, 1e-12);
    EXPECT_NEAR(w.z, h.domain.lo.z + 7 * h0.z, 1e-12);
  }
  // OpenVDB's own tool reads it.
  test::CommandResult r = test::run("vdb_print -l '" + path + "'");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("dens.L1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("blocks.L" + std::to_string(L)), std::string::npos);
}

// A level of more leaf nodes than one batch of the parallel leaf writer (1024), filled in
// parallel from bricks in memory and in block order from bricks read one at a time: both files
// hold the same bytes (outside the header's UUID), and every vertex reads back.
TEST(LevelsVdb, ALevelOfManyLeafNodesIsWrittenAlikeFromMemoryAndFromBricksReadOneByOne) {
  synth::RandomOptions o;
  o.seed = 4;
  o.levels = 2;
  o.maxBlocks = 2000;
  o.rootBlocks = {12, 12, 12};  // (12 + 1)³ leaf nodes at level 1, 8³ vertices each
  Hierarchy h = synth::randomTree(o);
  VertexField dens = computeVertexField(h, h.variables[0]);
  const std::string dir = test::scratchDir("vdb-batches");
  writeLevelsVdb(dir + "/memory.vdb", h, {{"dens", dens.verts, dens.data.data(), {}}});
  writeLevelsVdb(dir + "/bricks.vdb", h, {{"dens", dens.verts, nullptr, [&dens](int b, float* out) {
                                             std::copy_n(dens.brick(b), dens.perBlock(), out);
                                           }}});
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = bytes(dir + "/memory.vdb"), b = bytes(dir + "/bricks.vdb");
  ASSERT_EQ(a.size(), b.size());
  constexpr std::size_t kUuidBegin = 21, kUuidEnd = 57;  // the random UUID (cmp's bytes 22–57)
  EXPECT_EQ(a.substr(0, kUuidBegin), b.substr(0, kUuidBegin));
  EXPECT_TRUE(a.compare(kUuidEnd, std::string::npos, b, kUuidEnd, std::string::npos) == 0);

  VdbFile file(dir + "/memory.vdb");
  EXPECT_GT(file.activeVoxels("dens.L1"), 1024 * 512);  // more than one batch of full leaves
  std::vector<float> box(static_cast<std::size_t>(dens.perBlock()));
  for (int blk = 0; blk < static_cast<int>(h.blocks.size()); ++blk) {
    const Block& block = h.blocks[static_cast<std::size_t>(blk)];
    const Index3 corner{block.coord.i * 8, block.coord.j * 8, block.coord.k * 8};
    file.floatBox("dens.L" + std::to_string(block.level + 1), corner, dens.verts, box.data());
    ASSERT_TRUE(std::equal(box.begin(), box.end(), dens.brick(blk))) << "block " << blk;
  }
}

}  // namespace
}  // namespace amrcast::dataset
