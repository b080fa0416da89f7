// amrcast's FLASH reader against the files FLASH itself wrote (tests/data/README.md): every value
// equals a direct read through the HDF5 C API in the test (which shares no code with the
// reader), and a few cells equal the numbers h5dump and h5py print for them, so that a cell-order
// mistake shared by the reader and the writer cannot pass.
#include <gtest/gtest.h>

#include "common/error.h"
#include "flash/flash_file.h"
#include "tests/test_util.h"

namespace amrcast::flash {
namespace {

// Cell (block, k, j, i) of a variable read by amrcast: x fastest inside each block.
double cell(const FloatBuffer& v, const FlashInfo& info, std::size_t b, int k, int j, int i) {
  const Index3 n = info.blockCells;
  return v[((b * n.k + k) * n.j + j) * n.i + i];
}

TEST(RealFlashFiles, EveryValueEqualsADirectHdf5Read) {
  for (const char* name :
       {"sedov2d_flash44_hdf5_plt_cnt_0005", "neitest1d_flash31_hdf5_chk_0014"}) {
    const std::string path = test::dataFile(name);
    const FlashFile f(path);
    for (const std::string var : {"dens", "pres"}) {
      ASSERT_TRUE(f.hasVariable(var)) << name << " " << var;
      const FloatBuffer mine = f.readVariable(var);
      const std::vector<double> direct = test::readDoubles(path, var);  // (nb, nzb, nyb, nxb)
      ASSERT_EQ(mine.size(), direct.size()) << name << " " << var;
      for (std::size_t c = 0; c < mine.size(); ++c)
        ASSERT_EQ(mine[c], static_cast<float>(direct[c])) << name << " " << var << " cell " << c;
      // Chosen blocks only, any order, by hyperslab.
      const FloatBuffer two = f.readVariable(var, {5, 2});
      const std::size_t cells = static_cast<std::size_t>(
          f.info().blockCells.i * f.info().blockCells.j * f.info().blockCells.k);
      for (std::size_t c = 0; c < cells; ++c) {
        ASSERT_EQ(two[c], mine[5 * cells + c]);
        ASSERT_EQ(two[cells + c], mine[2 * cells + c]);
      }
    }
  }
}

// Other writers: h5py writes Python strings as variable-length strings. Variable names, the
// parameter tables and 'sim info' read from them equal what FLASH's fixed-length ones give.
TEST(RealFlashFiles, VariableLengthStringsReadLikeFixedLengthOnes) {
  const std::string original = test::dataFile("sedov2d_flash44_hdf5_plt_cnt_0005");
  const std::string copy = test::scratchDir("vlen-names") + "/sedov2d_hdf5_plt_cnt_0005";
  test::writeBytes(copy, test::readBytes(original));
  const FlashFile fixed(original);
  std::vector<std::string> padded;
  for (const std::string& v : fixed.info().variables)
    padded.push_back(v + std::string(4 - v.size(), ' '));
  test::replaceStrings(copy, "unknown names", {padded.size(), 1}, padded);
  for (const char* table : {"sim info", "integer runtime parameters", "real runtime parameters",
                            "string runtime parameters", "logical runtime parameters",
                            "integer scalars", "real scalars", "string scalars", "logical scalars"})
    test::makeStringsVariableLength(copy, table);
  {
    const FlashFile vlen(copy);
    const FlashInfo &a = vlen.info(), &b = fixed.info();
    EXPECT_EQ(a.variables, b.variables);
    EXPECT_EQ(a.integers, b.integers);
    EXPECT_EQ(a.reals, b.reals);
    EXPECT_EQ(a.strings, b.strings);
    EXPECT_EQ(a.flashVersion, b.flashVersion);
    EXPECT_EQ(a.setupCall, b.setupCall);
    EXPECT_EQ(a.creationTime, b.creationTime);
    EXPECT_EQ(a.nstep, b.nstep);
    EXPECT_EQ(a.time, b.time);
    EXPECT_GT(a.strings.size(), 3u);
    EXPECT_FALSE(a.flashVersion.empty());
    EXPECT_EQ(vlen.readVariable("pres"), fixed.readVariable("pres"));
  }  // closed before the file is edited again
  test::replaceStrings(copy, "unknown names", {2, 1}, {"dens", ""});
  try {
    FlashFile bad(copy);
    FAIL() << "an empty name was accepted";
  } catch (const amrcast::FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("empty name at row 1"), std::string::npos) << e.what();
  }
}

// Other writers may leave out FLASH's integer scalars: the block size and dimensionality then come
// from the variables' shape, (blocks, nzb, nyb, nxb), and the blocks read as before.
TEST(RealFlashFiles, WithoutIntegerScalarsTheBlockSizeIsTheVariablesShape) {
  const std::string original = test::dataFile("sedov2d_flash44_hdf5_plt_cnt_0005");
  const std::string copy = test::scratchDir("no-int-scalars") + "/sedov2d_hdf5_plt_cnt_0005";
  test::writeBytes(copy, test::readBytes(original));
  test::deleteDataset(copy, "integer scalars");
  const FlashFile fixed(original), bare(copy);
  EXPECT_EQ(bare.info().blockCells.i, fixed.info().blockCells.i);
  EXPECT_EQ(bare.info().blockCells.j, fixed.info().blockCells.j);
  EXPECT_EQ(bare.info().blockCells.k, fixed.info().blockCells.k);
  EXPECT_EQ(bare.info().dims, 2);
  EXPECT_EQ(bare.info().blockCount, fixed.info().blockCount);
  EXPECT_EQ(bare.readVariable("dens"), fixed.readVariable("dens"));
  const FlashData a = readFlash(copy), b = readFlash(original);
  EXPECT_TRUE(a.usable);
  EXPECT_EQ(a.violations.size(), b.violations.size());
  EXPECT_EQ(test::compareHierarchies(a.hierarchy, b.hierarchy), "");
}

TEST(RealFlashFiles, CellsPinnedFromH5dump) {
  // h5dump -d dens -s "64,0,7,0" -c "1,1,1,1" tests/data/sedov2d_flash44_hdf5_plt_cnt_0005, …
  const FlashFile sedov(test::dataFile("sedov2d_flash44_hdf5_plt_cnt_0005"));
  const FloatBuffer dens = sedov.readVariable("dens");
  EXPECT_EQ(cell(dens, sedov.info(), 64, 0, 7, 0), 4.699672698974609);  // the largest density
  EXPECT_EQ(cell(dens, sedov.info(), 64, 0, 1, 6), 2.7113537788391113);
  EXPECT_EQ(cell(dens, sedov.info(), 64, 0, 6, 1), 4.671500205993652);  // x and y not swapped
  EXPECT_EQ(cell(sedov.readVariable("pres"), sedov.info(), 200, 0, 7, 0), 1.536759853363037);
  const FlashFile nei(test::dataFile("neitest1d_flash31_hdf5_chk_0014"));
  const std::vector<double> direct =
      test::readDoubles(test::dataFile("neitest1d_flash31_hdf5_chk_0014"), "dens");
  EXPECT_EQ(direct[13 * 8 + 5], 1.9988435435032784e-16);  // float64: a checkpoint
  EXPECT_EQ(cell(nei.readVariable("dens"), nei.info(), 13, 0, 0, 5),
            static_cast<float>(1.9988435435032784e-16));
}

}  // namespace
}  // namespace amrcast::flash
