// Write → read round trips of FLASH files: the same hierarchy and bit-identical field values,
// for every synthetic kind, plot and checkpoint precision, format versions 7–9, 1D/2D/3D,
// and reading chosen blocks by hyperslab.
#include <gtest/gtest.h>

#include <limits>

#include "common/error.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::flash {
namespace {

using test::compareHierarchies;

void expectRoundTrip(const Hierarchy& h, const std::string& name, const WriteOptions& w = {}) {
  const std::string path = test::scratchDir("roundtrip") + "/" + name;
  writeFlash(path, h, w);
  FlashData d = readFlash(path);
  ASSERT_TRUE(d.usable);
  EXPECT_TRUE(d.violations.empty()) << name << ": " << d.violations[0].toString();
  EXPECT_EQ(compareHierarchies(h, d.hierarchy), "") << name;
  EXPECT_EQ(d.info.formatVersion, w.formatVersion);
  EXPECT_EQ(d.info.precision, w.precision);
  EXPECT_EQ(d.info.dims, h.dims);
}

TEST(FlashRoundTrip, BowShock) {
  expectRoundTrip(synth::bowShock({}), "bowshock");
}

TEST(FlashRoundTrip, BowShockCheckpoint) {
  WriteOptions w;
  w.precision = Precision::kFloat64;
  expectRoundTrip(synth::bowShock({}), "bowshock_chk", w);
}

TEST(FlashRoundTrip, Sedov3DAnd2D) {
  expectRoundTrip(synth::sedov({}), "sedov3d");
  synth::SedovOptions o;
  o.dims = 2;
  o.blockCells = {8, 8, 1};
  expectRoundTrip(synth::sedov(o), "sedov2d");
}

TEST(FlashRoundTrip, SlabSingleBlockAndDeep) {
  expectRoundTrip(synth::slab({}), "slab");
  synth::SlabOptions o;
  o.levels = 4;
  expectRoundTrip(synth::slab(o), "slab_deep");
}

TEST(FlashRoundTrip, TwentyRandomTrees) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    synth::RandomOptions o;
    o.seed = seed;
    o.dims = 1 + static_cast<int>(seed % 3);
    o.levels = 2 + static_cast<int>(seed % 5);
    o.rootBlocks = {1 + static_cast<std::int64_t>(seed % 3),
                    1 + static_cast<std::int64_t>(seed % 2), 2};
    const std::int64_t n[3][3] = {{8, 8, 8}, {4, 6, 2}, {16, 8, 4}};
    o.blockCells = {n[seed % 3][0], n[seed % 3][1], n[seed % 3][2]};
    for (int a = o.dims; a < 3; ++a) o.blockCells[a] = 1;
    WriteOptions w;
    w.precision = seed % 2 ? Precision::kFloat32 : Precision::kFloat64;
    w.formatVersion = seed % 4 == 0 ? 7 : (seed % 4 == 1 ? 8 : 9);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expectRoundTrip(synth::randomTree(o), "random" + std::to_string(seed), w);
  }
}

TEST(FlashRoundTrip, ReadsChosenBlocksAndVariablesByHyperslab) {
  Hierarchy h = synth::bowShock({});
  const std::string path = test::scratchDir("hyperslab") + "/bow";
  writeFlash(path, h);
  FlashFile f(path);
  const std::vector<int> blocks = {360, 3, 4, 5, 17, 200, 201};
  FloatBuffer got = f.readVariable("pres", blocks);
  ASSERT_EQ(got.size(), blocks.size() * 512);
  const Variable* pres = h.variable("pres");
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    for (int c = 0; c < 512; ++c) ASSERT_EQ(got[i * 512 + c], pres->data[blocks[i] * 512 + c]);
  }
  ReadOptions only;
  only.variables = {"magy"};
  FlashData d = readFlash(path, only);
  ASSERT_EQ(d.hierarchy.variables.size(), 1u);
  EXPECT_EQ(d.hierarchy.variables[0].name, "magy");
  EXPECT_THROW(f.readVariable("nope"), FormatError);
  EXPECT_THROW(f.readVariable("dens", {361}), FormatError);
}

// amrcast-info's streaming pass: in chunks of one block, of seven, or the whole file, ranges and
// non-finite violations (values, order, the cap) are those of loading the variables.
TEST(FlashRoundTrip, StreamingScanEqualsLoading) {
  Hierarchy h = synth::bowShock({});
  Variable& dens = *h.variable("dens");
  Variable& pres = *h.variable("pres");
  int leaf = 0;
  while (!h.blocks[leaf].leaf) ++leaf;
  dens.data[leaf * 512 + 5] = std::numeric_limits<float>::quiet_NaN();
  dens.data[0] = std::numeric_limits<float>::infinity();  // a parent: counted, not in the range
  dens.data[360 * 512 + 511] = -1e30f;  // the range's minimum, in the last block's last cell
  for (int b = 100; b < 106; ++b) pres.data[b * 512] = -std::numeric_limits<float>::infinity();
  const std::string path = test::scratchDir("scan") + "/bow";
  writeFlash(path, h);
  ReadOptions load;
  load.variables = {"dens", "pres", "magy"};
  load.validate.maxViolations = 5;
  const FlashData loaded = readFlash(path, load);
  ASSERT_EQ(loaded.ranges.size(), 3u);
  EXPECT_EQ(loaded.ranges[0].min, static_cast<double>(-1e30f));
  ASSERT_EQ(loaded.violations.size(), 5u);
  EXPECT_EQ(loaded.violations[0].block, 0);
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7 * 512 * 4}, std::size_t{1} << 30}) {
    ReadOptions scan = load;
    scan.loadFields = false;
    scan.scanFields = true;
    scan.scanChunkBytes = chunk;
    const FlashData d = readFlash(path, scan);
    EXPECT_TRUE(d.hierarchy.variables.empty());
    ASSERT_EQ(d.ranges.size(), loaded.ranges.size()) << chunk;
    for (std::size_t i = 0; i < d.ranges.size(); ++i) {
      EXPECT_EQ(d.ranges[i].name, loaded.ranges[i].name);
      EXPECT_EQ(d.ranges[i].min, loaded.ranges[i].min) << d.ranges[i].name << " " << chunk;
      EXPECT_EQ(d.ranges[i].max, loaded.ranges[i].max) << d.ranges[i].name << " " << chunk;
    }
    ASSERT_EQ(d.violations.size(), loaded.violations.size()) << chunk;
    for (std::size_t i = 0; i < d.violations.size(); ++i)
      EXPECT_EQ(d.violations[i].toString(), loaded.violations[i].toString()) << chunk;
  }
}

TEST(FlashRoundTrip, RefusesToOverwriteWithoutPermission) {
  const std::string path = test::scratchDir("overwrite") + "/slab";
  writeFlash(path, synth::slab({}));
  EXPECT_THROW(writeFlash(path, synth::slab({})), UsageError);
  WriteOptions w;
  w.overwrite = true;
  EXPECT_NO_THROW(writeFlash(path, synth::slab({}), w));
}

}  // namespace
}  // namespace amrcast::flash
