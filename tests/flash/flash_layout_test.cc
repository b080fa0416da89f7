// The files amrcast writes follow the FLASH layout exactly, checked through the HDF5 C API
// directly (not amrcast's reader): dataset names, shapes, dtypes, the gid convention, the
// scalar tables and "sim info".
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <map>

#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::flash {
namespace {

struct Dataset {
  H5T_class_t cls;
  std::size_t size;
  std::vector<hsize_t> shape;
};

Dataset describe(hid_t f, const char* name) {
  hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << "missing dataset '" << name << "'";
  Dataset d{H5T_NO_CLASS, 0, {}};
  if (ds < 0) return d;
  hid_t t = H5Dget_type(ds);
  d.cls = H5Tget_class(t);
  d.size = H5Tget_size(t);
  if (d.cls == H5T_INTEGER) {
    EXPECT_EQ(H5Tget_order(t), H5T_ORDER_LE) << name;
  }
  hid_t sp = H5Dget_space(ds);
  d.shape.resize(H5Sget_simple_extent_ndims(sp));
  H5Sget_simple_extent_dims(sp, d.shape.data(), nullptr);
  H5Sclose(sp);
  H5Tclose(t);
  H5Dclose(ds);
  return d;
}

// Reads a {name S80, value} table into name → value, checking the member layout.
template <typename T>
std::map<std::string, T> table(hid_t f, const char* name, hid_t memValue, H5T_class_t valueClass) {
  hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << name;
  hid_t t = H5Dget_type(ds);
  EXPECT_EQ(H5Tget_class(t), H5T_COMPOUND);
  EXPECT_EQ(H5Tget_nmembers(t), 2);
  char* m0 = H5Tget_member_name(t, 0);
  char* m1 = H5Tget_member_name(t, 1);
  EXPECT_STREQ(m0, "name");
  EXPECT_STREQ(m1, "value");
  H5free_memory(m0);
  H5free_memory(m1);
  hid_t nt = H5Tget_member_type(t, 0);
  EXPECT_EQ(H5Tget_class(nt), H5T_STRING);
  EXPECT_EQ(H5Tget_size(nt), 80u);
  hid_t vt = H5Tget_member_type(t, 1);
  EXPECT_EQ(H5Tget_class(vt), valueClass);
  struct Row {
    char name[81];
    T value;
  };
  hid_t mt = H5Tcreate(H5T_COMPOUND, sizeof(Row));
  hid_t s81 = H5Tcopy(H5T_C_S1);
  H5Tset_size(s81, 81);
  H5Tinsert(mt, "name", HOFFSET(Row, name), s81);
  H5Tinsert(mt, "value", HOFFSET(Row, value), memValue);
  hid_t sp = H5Dget_space(ds);
  std::vector<Row> rows(H5Sget_simple_extent_npoints(sp));
  H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data());
  std::map<std::string, T> out;
  for (Row& r : rows) {
    std::string k(r.name);
    EXPECT_EQ(k.size(), 79u) << "FLASH pads names with spaces to 79 characters";
    while (!k.empty() && k.back() == ' ') k.pop_back();
    out[k] = r.value;
  }
  H5Sclose(sp);
  H5Tclose(s81);
  H5Tclose(mt);
  H5Tclose(vt);
  H5Tclose(nt);
  H5Tclose(t);
  H5Dclose(ds);
  return out;
}

void checkLayout(const std::string& path, bool checkpoint) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hsize_t nb = 361;
  const std::size_t real = checkpoint ? 8 : 4;

  Dataset un = describe(f, "unknown names");
  EXPECT_EQ(un.cls, H5T_STRING);
  EXPECT_EQ(un.size, 4u);
  EXPECT_EQ(un.shape, (std::vector<hsize_t>{8, 1}));
  for (const char* n : {"refine level", "node type", "which child", "processor number"}) {
    Dataset d = describe(f, n);
    EXPECT_EQ(d.cls, H5T_INTEGER) << n;
    EXPECT_EQ(d.size, 4u) << n;
    EXPECT_EQ(d.shape, (std::vector<hsize_t>{nb})) << n;
  }
  Dataset gid = describe(f, "gid");
  EXPECT_EQ(gid.cls, H5T_INTEGER);
  EXPECT_EQ(gid.shape, (std::vector<hsize_t>{nb, 15}));
  for (const char* n : {"coordinates", "block size"}) {
    Dataset d = describe(f, n);
    EXPECT_EQ(d.cls, H5T_FLOAT) << n;
    EXPECT_EQ(d.size, real) << n;
    EXPECT_EQ(d.shape, (std::vector<hsize_t>{nb, 3})) << n;
  }
  Dataset bb = describe(f, "bounding box");
  EXPECT_EQ(bb.cls, H5T_FLOAT);
  EXPECT_EQ(bb.size, real);
  EXPECT_EQ(bb.shape, (std::vector<hsize_t>{nb, 3, 2}));
  for (const char* v : {"dens", "pres", "velx", "vely", "velz", "magx", "magy", "magz"}) {
    Dataset d = describe(f, v);
    EXPECT_EQ(d.cls, H5T_FLOAT) << v;
    EXPECT_EQ(d.size, real) << v;
    EXPECT_EQ(d.shape, (std::vector<hsize_t>{nb, 8, 8, 8})) << v;
    hid_t ds = H5Dopen2(f, v, H5P_DEFAULT);
    EXPECT_GT(H5Aexists(ds, "minimum"), 0) << v;
    EXPECT_GT(H5Aexists(ds, "maximum"), 0) << v;
    H5Dclose(ds);
  }

  auto ints = table<int>(f, "integer scalars", H5T_NATIVE_INT, H5T_INTEGER);
  EXPECT_EQ(ints["nxb"], 8);
  EXPECT_EQ(ints["nyb"], 8);
  EXPECT_EQ(ints["nzb"], 8);
  EXPECT_EQ(ints["dimensionality"], 3);
  EXPECT_EQ(ints["globalnumblocks"], 361);
  EXPECT_EQ(ints.count("nstep"), 1u);
  auto reals = table<double>(f, "real scalars", H5T_NATIVE_DOUBLE, H5T_FLOAT);
  EXPECT_EQ(reals.count("time"), 1u);
  auto iparams = table<int>(f, "integer runtime parameters", H5T_NATIVE_INT, H5T_INTEGER);
  EXPECT_EQ(iparams["nblockx"], 1);
  EXPECT_EQ(iparams["lrefine_max"], 7);
  auto rparams = table<double>(f, "real runtime parameters", H5T_NATIVE_DOUBLE, H5T_FLOAT);
  EXPECT_EQ(rparams["xmin"], -1.0);
  EXPECT_EQ(rparams["zmax"], 1.0);

  // sim info: a one-row compound whose first member is the file format version.
  hid_t si = H5Dopen2(f, "sim info", H5P_DEFAULT);
  ASSERT_GE(si, 0);
  hid_t st = H5Dget_type(si);
  ASSERT_GE(H5Tget_member_index(st, "file format version"), 0);
  ASSERT_GE(H5Tget_member_index(st, "setup call"), 0);
  ASSERT_GE(H5Tget_member_index(st, "flash version"), 0);
  hid_t mt = H5Tcreate(H5T_COMPOUND, sizeof(int));
  H5Tinsert(mt, "file format version", 0, H5T_NATIVE_INT);
  int version = 0;
  H5Dread(si, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, &version);
  EXPECT_EQ(version, 9);
  H5Tclose(mt);
  H5Tclose(st);
  H5Dclose(si);
  H5Fclose(f);

  // gid convention, checked against the bounding boxes alone.
  std::vector<int> g = test::readInts(path, "gid");
  std::vector<int> level = test::readInts(path, "refine level");
  std::vector<int> type = test::readInts(path, "node type");
  std::vector<double> box = test::readDoubles(path, "bounding box");
  auto lo = [&](int b, int a) { return box[(b * 3 + a) * 2]; };
  auto hi = [&](int b, int a) { return box[(b * 3 + a) * 2 + 1]; };
  int leaves = 0;
  for (int b = 0; b < static_cast<int>(nb); ++b) {
    const int* row = &g[b * 15];
    const bool leaf = row[7] == -1;
    EXPECT_EQ(type[b] == 1, leaf) << "node type 1 exactly for blocks without children";
    leaves += leaf;
    if (level[b] == 1) {
      EXPECT_EQ(row[6], -1);
    } else {
      const int p = row[6] - 1;
      ASSERT_GE(p, 0);
      EXPECT_EQ(level[p], level[b] - 1);
    }
    for (int c = 0; c < 8 && !leaf; ++c) {
      const int child = row[7 + c] - 1;
      ASSERT_GE(child, 0);
      EXPECT_EQ(g[child * 15 + 6], b + 1) << "child's parent link";
      for (int a = 0; a < 3; ++a) {
        const double half = 0.5 * (hi(b, a) - lo(b, a));
        EXPECT_DOUBLE_EQ(lo(child, a), lo(b, a) + ((c >> a) & 1) * half)
            << "child order: x fastest";
      }
    }
    if (!leaf) {
      bool leafChild = false;
      for (int c = 0; c < 8; ++c) leafChild = leafChild || type[row[7 + c] - 1] == 1;
      EXPECT_EQ(type[b], leafChild ? 2 : 3);
    }
    for (int face = 0; face < 6; ++face) {
      const int a = face / 2;
      const bool up = face % 2;
      const int n = row[face];
      const bool atBoundary = up ? hi(b, a) == 1.0 : lo(b, a) == -1.0;
      if (atBoundary) {
        EXPECT_LE(n, -20) << "domain boundary code";
      } else if (n > 0) {
        EXPECT_EQ(level[n - 1], level[b]);
        EXPECT_DOUBLE_EQ(up ? lo(n - 1, a) : hi(n - 1, a), up ? hi(b, a) : lo(b, a));
      } else {
        EXPECT_EQ(n, -1) << "a coarser neighbour is -1";
      }
    }
  }
  EXPECT_EQ(leaves, 316);
}

TEST(FlashLayout, PlotFileMatchesFlash) {
  const std::string path = test::scratchDir("layout") + "/bow_plt";
  writeFlash(path, synth::bowShock({}));
  checkLayout(path, false);
}

TEST(FlashLayout, CheckpointMatchesFlash) {
  const std::string path = test::scratchDir("layout") + "/bow_chk";
  WriteOptions w;
  w.precision = Precision::kFloat64;
  writeFlash(path, synth::bowShock({}), w);
  checkLayout(path, true);
}

TEST(FlashLayout, Flash2LayoutHasSimulationParameters) {
  const std::string path = test::scratchDir("layout") + "/sedov2d_v7";
  synth::SedovOptions o;
  o.dims = 2;
  o.blockCells = {8, 8, 1};
  WriteOptions w;
  w.formatVersion = 7;
  Hierarchy h = synth::sedov(o);
  writeFlash(path, h, w);
  // FLASH 2: geometry arrays follow the dimensionality.
  EXPECT_EQ(test::shapeOf(path, "bounding box"),
            (std::vector<unsigned long long>{h.blocks.size(), 2, 2}));
  EXPECT_EQ(test::shapeOf(path, "coordinates"),
            (std::vector<unsigned long long>{h.blocks.size(), 2}));
  EXPECT_EQ(test::shapeOf(path, "gid"), (std::vector<unsigned long long>{h.blocks.size(), 9}));
  EXPECT_EQ(test::readInts(path, "file format version"), std::vector<int>{7});
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t sp = H5Dopen2(f, "simulation parameters", H5P_DEFAULT);
  ASSERT_GE(sp, 0);
  hid_t t = H5Dget_type(sp);
  for (const char* m :
       {"total blocks", "time", "timestep", "number of steps", "nxb", "nyb", "nzb"}) {
    EXPECT_GE(H5Tget_member_index(t, m), 0) << m;
  }
  H5Tclose(t);
  H5Dclose(sp);
  H5Fclose(f);
}

}  // namespace
}  // namespace amrcast::flash
