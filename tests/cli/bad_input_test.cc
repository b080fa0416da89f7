// Malformed FLASH files, generated here, each answered by `amrcast-info --check` with its own
// one-line message naming the file (and block) and exit code 1 — never a crash.
#include <gtest/gtest.h>

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>

#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "synth/tree_builder.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir("bad");
    synth::RandomOptions o;
    o.seed = 3;
    o.levels = 4;
    o.rootBlocks = {2, 1, 1};
    tree_ = synth::randomTree(o);
    ASSERT_GT(tree_.blocks.size(), 20u);
  }

  // Writes h (default: the valid base tree) and returns its path.
  std::string write(const std::string& name, const Hierarchy* h = nullptr) {
    const std::string path = dir_ + "/" + name;
    flash::writeFlash(path, h ? *h : tree_);
    return path;
  }

  // --check must fail with exit code 1, every stderr line one message naming the file, and one
  // of them containing `expected`.
  void expectRejected(const std::string& path, const std::string& expected) {
    test::CommandResult r = test::run(test::tool("amrcast-info") + " --check '" + path + "'");
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << "stderr was: " << r.err;
    std::size_t start = 0;
    int lines = 0;
    while (start < r.err.size()) {
      std::size_t end = r.err.find('\n', start);
      if (end == std::string::npos) end = r.err.size();
      const std::string line = r.err.substr(start, end - start);
      EXPECT_EQ(line.rfind("amrcast-info: " + path + ": ", 0), 0u) << line;
      ++lines;
      start = end + 1;
    }
    EXPECT_GE(lines, 1);
    // The JSON form reports the same problem as one object: not valid, the problem listed.
    test::CommandResult j = test::run(test::tool("amrcast-info") + " --json '" + path + "'");
    nlohmann::json parsed;
    ASSERT_NO_THROW(parsed = nlohmann::json::parse(j.out)) << "stdout was: " << j.out;
    EXPECT_EQ(parsed["path"], path);
    EXPECT_EQ(parsed["valid"], false);
    ASSERT_TRUE(parsed["violations"].is_array());
    ASSERT_FALSE(parsed["violations"].empty());
    bool listed = false;
    for (const nlohmann::json& v : parsed["violations"])
      listed = listed || v["message"].get<std::string>().find(expected) != std::string::npos;
    EXPECT_TRUE(listed) << "no violation names '" << expected << "': " << j.out;
  }

  int firstLeaf(int minLevel = 1) const {
    for (int b = 0; b < static_cast<int>(tree_.blocks.size()); ++b) {
      if (tree_.blocks[b].leaf && tree_.blocks[b].level >= minLevel) return b;
    }
    return -1;
  }

  std::string dir_;
  Hierarchy tree_;
};

TEST_F(BadInput, NotAnHdf5File) {
  const std::string path = dir_ + "/notes.txt";
  std::ofstream(path) << "this is not a FLASH file\n";
  expectRejected(path, "not an HDF5 file");
}

TEST_F(BadInput, EmptyFile) {
  const std::string path = dir_ + "/empty";
  std::ofstream(path).close();
  expectRejected(path, "not an HDF5 file");
}

TEST_F(BadInput, MissingFile) {
  expectRejected(dir_ + "/nowhere", "no such file");
}

TEST_F(BadInput, Hdf5ButNotFlash) {
  const std::string path = dir_ + "/other.h5";
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(f);
  test::replaceInts(path, "foo", {3}, {1, 2, 3});
  expectRejected(path, "missing dataset 'sim info'");
}

TEST_F(BadInput, TruncatedFile) {
  const std::string path = write("half_of_a_plot_file");
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), bytes.size() / 2);
  expectRejected(path, "cannot open the HDF5 file (truncated or damaged?)");
}

TEST_F(BadInput, MissingDataset) {
  const std::string path = write("no_refine_level");
  test::deleteDataset(path, "refine level");
  expectRejected(path, "missing dataset 'refine level'");
}

// FLASH's particle files (`*_hdf5_part_*`) keep the run's parameters and its particles but no
// mesh: named as what they are, not as a file missing 'refine level'.
TEST_F(BadInput, AParticleFileIsNamedAsSuch) {
  const std::string path = write("run_hdf5_part_0003");
  for (const char* mesh : {"refine level", "node type", "gid", "bounding box", "coordinates",
                           "block size", "unknown names", "dens"})
    test::deleteDataset(path, mesh);
  test::replaceDoubles(path, "tracer particles", {250, 9}, std::vector<double>(250 * 9, 0.5),
                       false);
  expectRejected(path,
                 "a FLASH particle file (250 particles of 9 properties), without mesh "
                 "data; amrcast reads the mesh of plot and checkpoint files");
}

TEST_F(BadInput, MissingVariableDataset) {
  const std::string path = write("no_dens");
  test::deleteDataset(path, "dens");
  expectRejected(path, "missing dataset 'dens'");
}

TEST_F(BadInput, WrongShapeOfGid) {
  const std::string path = write("gid_shape");
  const unsigned long long nb = tree_.blocks.size();
  test::replaceInts(path, "gid", {nb, 7}, std::vector<int>(nb * 7, -1));
  expectRejected(path, "dataset 'gid' has shape (" + std::to_string(nb) + ", 7), expected (" +
                           std::to_string(nb) + ", 15)");
}

TEST_F(BadInput, WrongShapeOfVariable) {
  const std::string path = write("dens_shape");
  const unsigned long long nb = tree_.blocks.size();
  test::replaceDoubles(path, "dens", {nb, 8, 8, 4}, std::vector<double>(nb * 256, 1.0), true);
  expectRejected(path, "dataset 'dens' has shape");
}

TEST_F(BadInput, WrongDtype) {
  const std::string path = write("level_dtype");
  std::vector<int> level = test::readInts(path, "refine level");
  test::replaceDoubles(path, "refine level", {level.size()},
                       std::vector<double>(level.begin(), level.end()), true);
  expectRejected(path, "dataset 'refine level' has the wrong dtype: expected an integer type");
}

TEST_F(BadInput, ZeroBlocks) {
  Hierarchy empty = tree_;
  empty.blocks.clear();
  for (Variable& v : empty.variables) v.data.clear();
  empty.link();
  expectRejected(write("zero_blocks", &empty), "the file holds no blocks [no-blocks]");
}

TEST_F(BadInput, BlockSizesDisagree) {
  const std::string path = write("block_size");
  std::vector<double> size = test::readDoubles(path, "block size");
  size[3 * 4 + 1] *= 1.5;
  test::replaceDoubles(path, "block size", {size.size() / 3, 3}, size, true);
  expectRejected(path, "block 5 (refine level");
  expectRejected(path, "\"block size\" ");
  expectRejected(path, "[block-size]");
}

TEST_F(BadInput, VariableShapeDisagreesWithBlockSize) {
  const std::string path = write("nxb");
  // integer scalars say 8 cells per edge; make the variable datasets 4 wide by rewriting nxb.
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  hid_t ds = H5Dopen2(f, "integer scalars", H5P_DEFAULT);
  struct Row {
    char name[80];
    int value;
  } rows[9];
  hid_t t = H5Dget_type(ds);
  H5Dread(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows);
  rows[0].value = 4;  // nxb
  H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows);
  H5Tclose(t);
  H5Dclose(ds);
  H5Fclose(f);
  expectRejected(path, "expected (" + std::to_string(tree_.blocks.size()) + ", 8, 8, 4)");
}

TEST_F(BadInput, NonContiguousLevels) {
  Hierarchy h = tree_;
  std::vector<Block> kept;
  for (const Block& b : h.blocks) {
    if (b.level != 1) kept.push_back(b);
  }
  std::vector<Variable> vars;
  h.blocks = kept;
  for (Variable& v : h.variables) v.data.resize(kept.size() * h.cellsPerBlock());
  h.link();
  expectRejected(write("levels", &h), "levels are not contiguous: refine level 2 has no block");
}

TEST_F(BadInput, BoundingBoxInconsistentWithLevel) {
  const std::string path = write("bbox_level");
  std::vector<int> level = test::readInts(path, "refine level");
  const int b = firstLeaf();
  level[b] += 1;
  test::replaceInts(path, "refine level", {level.size()}, level);
  expectRejected(path,
                 "block " + std::to_string(b + 1) + " (refine level " + std::to_string(level[b]));
  expectRejected(path, "does not match refine level");
}

TEST_F(BadInput, BoundingBoxOffTheLattice) {
  const std::string path = write("bbox_lattice");
  std::vector<double> box = test::readDoubles(path, "bounding box");
  const int b = firstLeaf();
  const double shift = (box[(b * 3 + 1) * 2 + 1] - box[(b * 3 + 1) * 2]) / 3;
  box[(b * 3 + 1) * 2] += shift;
  box[(b * 3 + 1) * 2 + 1] += shift;
  test::replaceDoubles(path, "bounding box", {box.size() / 6, 3, 2}, box, true);
  expectRejected(path, "is not on the refine level");
}

TEST_F(BadInput, OverlappingLeaves) {
  const std::string path = write("overlap");
  std::vector<int> type = test::readInts(path, "node type");
  int parent = -1;
  for (int b = 0; b < static_cast<int>(type.size()) && parent < 0; ++b) {
    if (type[b] != 1 && tree_.blocks[b].level > 0) parent = b;
  }
  ASSERT_GE(parent, 0);
  type[parent] = 1;
  test::replaceInts(path, "node type", {type.size()}, type);
  expectRejected(path, "is marked as a leaf but has 8 child block(s) (overlapping leaves)");
}

TEST_F(BadInput, DuplicateBlock) {
  Hierarchy h = tree_;
  h.blocks.push_back(h.blocks[firstLeaf()]);
  for (Variable& v : h.variables) v.data.resize(h.blocks.size() * h.cellsPerBlock(), 1.0f);
  h.link();
  expectRejected(write("duplicate", &h), "occupies the same place as block");
}

TEST_F(BadInput, GapInTheLeafCover) {
  Hierarchy h = tree_;
  const int b = firstLeaf();
  h.blocks.erase(h.blocks.begin() + b);
  for (Variable& v : h.variables) v.data.resize(h.blocks.size() * h.cellsPerBlock());
  h.link();
  expectRejected(write("gap", &h), "(gap in the leaf cover)");
}

TEST_F(BadInput, TwoToOneViolation) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8});
  synth::refineBalanced(h, 0);
  // Split a level-1 block's corner child again without balancing its neighbours.
  const int c = h.blocks[0].children[0];
  synth::refineBalanced(h, c);
  const int g = h.blocks[c].children[7];
  h.blocks[g].leaf = false;
  for (int k = 0; k < 8; ++k) {
    Block child;
    child.level = 3;
    const Index3 off = childOffset(k);
    for (int a = 0; a < 3; ++a) child.coord[a] = 2 * h.blocks[g].coord[a] + off[a];
    h.blocks.push_back(child);
  }
  h.link();
  synth::addField(h, "dens", [](Vec3 p) { return p.x; });
  const std::string path = write("unbalanced", &h);
  expectRejected(path, "2:1 balance violated");
  test::CommandResult ok =
      test::run(test::tool("amrcast-info") + " --check --allow-unbalanced " + path);
  EXPECT_EQ(ok.exitCode, 0) << ok.err;
}

TEST_F(BadInput, NaNValues) {
  Hierarchy h = tree_;
  h.variables[0].data[17] = std::numeric_limits<float>::quiet_NaN();
  expectRejected(write("nan", &h),
                 "block 1 (refine level 1, at 0,0,0): variable 'dens' has 1 NaN value(s)");
}

TEST_F(BadInput, InfValues) {
  Hierarchy h = tree_;
  const int b = firstLeaf();
  h.variables[1].data[b * h.cellsPerBlock() + 3] = -std::numeric_limits<float>::infinity();
  h.variables[1].data[b * h.cellsPerBlock() + 4] = std::numeric_limits<float>::infinity();
  expectRejected(write("inf", &h), "variable 'pres' has 2 Inf value(s)");
}

TEST_F(BadInput, GidContradictsGeometry) {
  const std::string path = write("gid");
  std::vector<int> gid = test::readInts(path, "gid");
  const int b = firstLeaf();
  gid[b * 15 + 6] = (gid[b * 15 + 6] % static_cast<int>(tree_.blocks.size())) + 1;  // wrong parent
  test::replaceInts(path, "gid", {gid.size() / 15, 15}, gid);
  expectRejected(path, "block " + std::to_string(b + 1));
  expectRejected(path, "as its parent, but the geometry says block");
}

TEST_F(BadInput, GidNamesAWrongNeighbour) {
  const std::string path = write("gid_neighbour");
  std::vector<int> gid = test::readInts(path, "gid");
  int b = -1;
  for (int i = 0; i < static_cast<int>(tree_.blocks.size()) && b < 0; ++i) {
    if (tree_.blocks[i].neighbors[1] >= 0) b = i;
  }
  ASSERT_GE(b, 0);
  gid[b * 15 + 1] = b + 1;  // names itself as its +x neighbour
  test::replaceInts(path, "gid", {gid.size() / 15, 15}, gid);
  expectRejected(path, "as its +x neighbour");
}

TEST_F(BadInput, InvalidNodeType) {
  const std::string path = write("node_type");
  std::vector<int> type = test::readInts(path, "node type");
  type[2] = 9;
  test::replaceInts(path, "node type", {type.size()}, type);
  expectRejected(path, "node type 9 is not 1 (leaf), 2 or 3 (parent)");
}

TEST_F(BadInput, BlockCountDisagreesWithScalars) {
  const std::string path = write("count");
  std::vector<int> level = test::readInts(path, "refine level");
  level.pop_back();
  test::replaceInts(path, "refine level", {level.size()}, level);
  expectRejected(path, "globalnumblocks is " + std::to_string(tree_.blocks.size()));
}

}  // namespace
}  // namespace amrcast
