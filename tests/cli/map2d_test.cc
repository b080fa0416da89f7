// 2D datasets: FLASH's 2D files convert to one vertex layer per block, and amrcast-render draws
// them as maps of the conforming reconstruction.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/image.h"
#include "convert/vertex_field.h"
#include "dataset/manifest.h"
#include "dataset/q8_cache.h"
#include "flash/flash_file.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;

// The real FLASH 4.4 Sedov 2D file: its map at pixel centres is the conforming reconstruction of
// the cells (float data) to 1e-6, the uniform plane gives the same map (bilinear sampling of a
// bilinear field), and the 8-bit cache agrees to its quantization step.
TEST(Map2D, TheSedovFileConvertsAndItsMapIsTheConformingField) {
  const std::string d = test::scratchDir("map2d");
  const std::string file = test::dataFile("sedov2d_flash44_hdf5_plt_cnt_0005");
  test::CommandResult c = test::run(test::tool("amrcast-convert") + " -q " + file + " -o " + d +
                                    "/ds --vars dens --uniform --uniform-vdb");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  const dataset::Manifest m = dataset::readManifest(d + "/ds");
  EXPECT_EQ(m.dims, 2);
  EXPECT_EQ(m.uniformLattice, (Index3{257, 257, 1}));
  EXPECT_EQ(m.storage.blockVertices, 81u);
  const dataset::Q8File q8(d + "/ds/dens.q8");
  EXPECT_EQ(q8.header().brickVerts, (Index3{9, 9, 1}));
  EXPECT_EQ(q8.blocks().size(), 517u);
  // levels.vdb: the same grids, one voxel deep.
  test::CommandResult listing = test::run("vdb_print '" + d + "/ds/levels.vdb'");
  ASSERT_EQ(listing.exitCode, 0);
  EXPECT_NE(listing.out.find("dens.L1      float (0,0,0)->(8,8,0)"), std::string::npos)
      << listing.out;
  EXPECT_NE(listing.out.find("dens.L6      float"), std::string::npos) << listing.out;
  EXPECT_EQ(listing.out.find(",1) "), std::string::npos) << listing.out;
  // The storage report counts one vertex layer per block and the uniform plane.
  test::CommandResult s = test::run(test::tool("amrcast-report") + " storage " + d + "/ds");
  ASSERT_EQ(s.exitCode, 0) << s.err;
  EXPECT_NE(s.out.find("| uniform plane, uint8 vertices | 257×257 | 64.50 KiB |"),
            std::string::npos)
      << s.out;
  EXPECT_NE(s.out.find("| AMR blocks, uint8 vertices (.q8 cache) | 517 · 81 | 40.90 KiB |"),
            std::string::npos)
      << s.out;

  flash::ReadOptions ro;
  ro.variables = {"dens"};
  flash::FlashData fd = flash::readFlash(file, ro);
  Hierarchy& h = fd.hierarchy;
  restrictToParents(h);
  const convert::VertexField field = convert::computeVertexField(h, h.variables[0]);

  auto render = [&](const std::string& name, const std::string& args) {
    test::CommandResult r =
        test::run(test::tool("amrcast-render") + " " + d + "/ds --size 160 " + args + " -o " + d +
                  "/" + name + " --timings " + d + "/" + name + ".json");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return readExr(d + "/" + name);
  };
  const Image adaptive = render("f.exr", "--data float");
  ASSERT_EQ(adaptive.width, 160);
  ASSERT_EQ(adaptive.height, 160);  // the domain's aspect
  ASSERT_EQ(adaptive.valueName, "dens");
  double worst = 0;
  for (int y = 0; y < adaptive.height; ++y)
    for (int x = 0; x < adaptive.width; ++x) {
      const Vec3 p{(x + 0.5) / adaptive.width, 1 - (y + 0.5) / adaptive.height, h.domain.lo.z};
      const double want = convert::sampleField(h, field, p);
      const double got = adaptive.value[static_cast<std::size_t>(y) * adaptive.width + x];
      worst = std::max(worst, std::fabs(got - want) / std::max(1.0, std::fabs(want)));
      ASSERT_EQ(adaptive.pixel(x, y)[3], 1.0f);
    }
  EXPECT_LE(worst, 1e-6);

  const Image uniform = render("u.exr", "--data float --form uniform");
  double worstUniform = 0;
  for (std::size_t i = 0; i < uniform.value.size(); ++i)
    worstUniform = std::max(worstUniform,
                            static_cast<double>(std::fabs(uniform.value[i] - adaptive.value[i])));
  EXPECT_LE(worstUniform, 1e-5);

  const Image q = render("q.exr", "");
  double worstQ8 = 0;
  for (std::size_t i = 0; i < q.value.size(); ++i)
    worstQ8 = std::max(worstQ8, static_cast<double>(std::fabs(q.value[i] - adaptive.value[i])));
  const dataset::ManifestVariable& dens = *m.variable("dens");
  EXPECT_LE(worstQ8, dens.quantStep * 0.51 + 1e-6);
  EXPECT_GT(worstQ8, 0);  // it is the 8-bit cache that was read
}

// What has no meaning for a map is refused with the reason, and writes nothing.
TEST(Map2D, VolumeOptionsAreRefused) {
  const std::string d = test::scratchDir("map2d-bad");
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " sedov --dims 2 -q -o " + d + "/s").exitCode,
            0);
  test::CommandResult c =
      test::run(test::tool("amrcast-convert") + " -q " + d + "/s -o " + d + "/ds --vars dens");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  struct Bad {
    std::string args, message;
  } bad[] = {
      {"--slice z=0", d + "/ds is a 2D dataset, drawn as a map of its plane without --slice"},
      {"--eye 1,1,1", "--eye: has no effect on a 2D dataset (a map, not a volume render)"},
      {"--step-factor 2", "--step-factor: has no effect on a 2D dataset"},
      {"--axes -o " + d + "/bad.exr", "--axes: has no effect without a PNG output"}};
  for (const Bad& b : bad) {
    const std::string out = b.args.find(" -o ") == std::string::npos ? " -o " + d + "/bad.png" : "";
    test::CommandResult r =
        test::run(test::tool("amrcast-render") + " " + d + "/ds " + b.args + out);
    EXPECT_EQ(r.exitCode, 1) << b.args;
    EXPECT_NE(r.err.find(b.message), std::string::npos) << b.args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(d + "/bad.png"));
    EXPECT_FALSE(fs::exists(d + "/bad.exr"));
  }
}

}  // namespace
}  // namespace amrcast
