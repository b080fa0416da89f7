// amrcast-render --slice: a map of the reconstructed field on a plane, from the cut blocks only.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/image.h"
#include "convert/vertex_field.h"
#include "flash/flash_file.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;

// Each pixel's value is the conforming reconstruction of the 3D field at the pixel centre on
// the plane (the float data path), and only the blocks the plane cuts are loaded.
TEST(SliceCli, TheMapIsTheFieldOnThePlaneFromTheCutBlocksOnly) {
  const std::string d = test::scratchDir("slice");
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + d + "/bow").exitCode, 0);
  ASSERT_EQ(
      test::run(test::tool("amrcast-convert") + " -q " + d + "/bow -o " + d + "/ds --vars dens")
          .exitCode,
      0);
  flash::ReadOptions ro;
  ro.variables = {"dens"};
  flash::FlashData fd = flash::readFlash(d + "/bow", ro);
  Hierarchy& h = fd.hierarchy;
  restrictToParents(h);
  const convert::VertexField field = convert::computeVertexField(h, h.variables[0]);

  struct Case {
    const char* slice;
    int axis;
    double value;
    int u, v;
  } cases[] = {{"z=0", 2, 0.0, 0, 1}, {"x=0.3", 0, 0.3, 1, 2}, {"y=-0.61", 1, -0.61, 2, 0}};
  for (const Case& c : cases) {
    const std::string out = d + "/s.exr", timings = d + "/s.json";
    test::CommandResult r =
        test::run(test::tool("amrcast-render") + " " + d + "/ds --slice " + c.slice +
                  " --data float --size 96x80 --force -o " + out + " --timings " + timings);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const Image img = readExr(out);
    ASSERT_EQ(img.valueName, "dens");
    ASSERT_EQ(img.value.size(), 96u * 80u);
    double worst = 0;
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < img.width; ++x) {
        Vec3 p;
        p[c.axis] = c.value;
        p[c.u] = h.domain.lo[c.u] + (x + 0.5) * (h.domain.hi[c.u] - h.domain.lo[c.u]) / img.width;
        p[c.v] = h.domain.hi[c.v] - (y + 0.5) * (h.domain.hi[c.v] - h.domain.lo[c.v]) / img.height;
        const int leaf = convert::findLeaf(h, p);
        ASSERT_GE(leaf, 0);
        const double want = convert::interpolateBlock(h, field, leaf, p);
        const double got = img.value[static_cast<std::size_t>(y) * img.width + x];
        worst = std::max(worst, std::fabs(got - want) / std::max(1.0, std::fabs(want)));
        EXPECT_EQ(img.pixel(x, y)[3], 1.0f);  // maps are opaque
      }
    }
    EXPECT_LE(worst, 1e-6) << c.slice;
    // The leaves the plane cuts (half-open boxes, closed at the domain's upper face), and no more.
    std::int64_t cut = 0;
    for (const Block& b : h.blocks) {
      const Box3 box = h.blockBox(b);
      cut += b.leaf && c.value >= box.lo[c.axis] &&
             (c.value < box.hi[c.axis] ||
              (c.value == box.hi[c.axis] && c.value == h.domain.hi[c.axis]));
    }
    std::ifstream in(timings);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["blocks"]["loaded"].get<std::int64_t>(), cut) << c.slice;
    EXPECT_LT(cut, static_cast<std::int64_t>(h.leafCount()) / 3) << c.slice;
  }
  // The 8-bit cache gives the same map to within its quantization step.
  ASSERT_EQ(test::run(test::tool("amrcast-render") + " " + d + "/ds --slice z=0 --size 96x80 -o " +
                      d + "/q.exr")
                .exitCode,
            0);
  ASSERT_EQ(test::run(test::tool("amrcast-render") + " " + d +
                      "/ds --slice z=0 --data float --size 96x80 -o " + d + "/f.exr")
                .exitCode,
            0);
  const Image q = readExr(d + "/q.exr"), f = readExr(d + "/f.exr");
  double worst = 0;
  for (std::size_t i = 0; i < q.value.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::fabs(q.value[i] - f.value[i])));
  EXPECT_LE(worst, (4.3825 - 0.225) / 255 * 0.51 + 1e-6);
  // Refusals: a plane outside the domain, camera options, a malformed spec.
  struct Bad {
    std::string args, message;
  } bad[] = {{"--slice z=3", "--slice: z=3 lies outside the domain [-1, 1]"},
             {"--slice z=0 --eye 1,1,1", "--eye: has no effect with --slice"},
             {"--slice w=0", "--slice: 'w=0' is not x=V, y=V or z=V"},
             {"--axes", "--axes: has no effect on a volume render"}};
  for (const Bad& b : bad) {
    test::CommandResult r = test::run(test::tool("amrcast-render") + " " + d + "/ds " + b.args +
                                      " -o " + d + "/bad.png");
    EXPECT_EQ(r.exitCode, 1) << b.args;
    EXPECT_NE(r.err.find(b.message), std::string::npos) << b.args << " -> " << r.err;
    EXPECT_FALSE(fs::exists(d + "/bad.png"));
  }
}

}  // namespace
}  // namespace amrcast
