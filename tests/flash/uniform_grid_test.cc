// FLASH's Uniform Grid files (block_table.h): detected, their gid checked under the Uniform
// Grid's convention, converted and rendered like the same field written by PARAMESH.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <map>
#include <sstream>

#include "common/image.h"
#include "flash/block_table.h"
#include "flash/flash_file.h"
#include "render/colorbar.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::flash {
namespace {

namespace fs = std::filesystem;

// A one-level random field on a processor grid, written in the given layout.
std::string writeGrid(const std::string& dir, const std::string& name, Index3 roots, int dims,
                      GridUnit unit) {
  synth::RandomOptions o;
  o.dims = dims;
  o.levels = 1;
  o.rootBlocks = roots;
  o.blockCells = {8, dims >= 2 ? 4 : 1, dims >= 3 ? 8 : 1};  // anisotropic cells
  o.seed = 5;
  const Hierarchy h = synth::randomTree(o);
  WriteOptions w;
  w.grid = unit;
  w.overwrite = true;
  const std::string path = dir + "/" + name;
  writeFlash(path, h, w);
  return path;
}

TEST(UniformGrid, FilesAreDetectedAndTheirGidCheckedUnderTheirConvention) {
  const std::string dir = test::scratchDir("ug");
  for (const Index3 roots : {Index3{4, 2, 1}, Index3{1, 3, 2}, Index3{2, 2, 2}}) {
    const std::string ug = writeGrid(dir, "ug", roots, 3, GridUnit::kUniformGrid);
    const FlashFile f(ug);
    EXPECT_EQ(f.info().gridUnit, GridUnit::kUniformGrid);
    EXPECT_EQ(f.info().processorGrid, roots);
    const BuildResult r = buildHierarchy(f.blockTable());
    ASSERT_TRUE(r.usable);
    EXPECT_TRUE(r.violations.empty()) << r.violations[0].toString();
    EXPECT_EQ(r.hierarchy.rootBlocks, roots);
  }
  const std::string pm = writeGrid(dir, "pm", {4, 2, 1}, 3, GridUnit::kParamesh);
  EXPECT_EQ(FlashFile(pm).info().gridUnit, GridUnit::kParamesh);

  // Read as PARAMESH, the Uniform Grid's 0-based links would be wrong: that is the bug real
  // FLASH 4.0 and 4.6 files hit ("gid names block 1 as its +x neighbour, but the geometry says
  // block 2").
  const std::string ug = writeGrid(dir, "ug", {4, 2, 1}, 3, GridUnit::kUniformGrid);
  BlockTable t = FlashFile(ug).blockTable();
  t.gridUnit = GridUnit::kParamesh;
  const BuildResult asParamesh = buildHierarchy(t);
  ASSERT_FALSE(asParamesh.violations.empty());
  EXPECT_NE(asParamesh.violations[0].toString().find("gid names block 1 as its +x neighbour"),
            std::string::npos)
      << asParamesh.violations[0].toString();

  // Without its parameters the file is still recognised from its gid (0-based ids).
  t = FlashFile(ug).blockTable();
  EXPECT_EQ(detectGridUnit(t, false, false, ""), GridUnit::kUniformGrid);
  EXPECT_EQ(detectGridUnit(t, true, false, ""), GridUnit::kParamesh);
  EXPECT_EQ(detectGridUnit(FlashFile(pm).blockTable(), false, false, ""), GridUnit::kParamesh);

  // A wrong neighbour, a parent link, a processor grid that disagrees, blocks of unequal size.
  t = FlashFile(ug).blockTable();
  t.gid[0 * t.gidWidth + 1] = 3;  // block 0's +x neighbour is 1
  BuildResult bad = buildHierarchy(t);
  ASSERT_EQ(bad.violations.size(), 1u);
  EXPECT_EQ(bad.violations[0].rule, "gid");
  EXPECT_NE(bad.violations[0].toString().find("gid (Uniform Grid, 0-based ids) names -21, 3 as "
                                              "its x neighbours, but the geometry says -1, 1"),
            std::string::npos)
      << bad.violations[0].toString();
  t = FlashFile(ug).blockTable();
  t.gid[2 * t.gidWidth + 6] = 4;
  bad = buildHierarchy(t);
  ASSERT_EQ(bad.violations.size(), 1u);
  EXPECT_NE(bad.violations[0].toString().find("as a parent or child"), std::string::npos);
  t = FlashFile(ug).blockTable();
  t.processorGrid = {2, 4, 1};
  bad = buildHierarchy(t);
  ASSERT_EQ(bad.violations.size(), 1u);
  EXPECT_EQ(bad.violations[0].toString(),
            "the blocks form a 4x2x1 grid, but iprocs x jprocs x kprocs is 2x4x1 "
            "[processor-grid]");
  t = FlashFile(ug).blockTable();
  t.bbox[3].hi.x += 0.2;
  bad = buildHierarchy(t);
  EXPECT_FALSE(bad.usable);
  ASSERT_EQ(bad.violations.size(), 1u);
  EXPECT_NE(bad.violations[0].toString().find("a stretched grid"), std::string::npos)
      << bad.violations[0].toString();
}

// Converted and rendered, a Uniform Grid file gives the image of the same field written as a
// one-level PARAMESH file; 2D files are checked and described.
TEST(UniformGrid, RendersLikeTheSameFieldFromParamesh) {
  const std::string dir = test::scratchDir("ug-render");
  for (const Index3 roots : {Index3{4, 2, 1}, Index3{3, 1, 2}}) {
    const std::string ug = writeGrid(dir, "ug", roots, 3, GridUnit::kUniformGrid);
    const std::string pm = writeGrid(dir, "pm", roots, 3, GridUnit::kParamesh);
    for (const std::string& f : {ug, pm}) {
      test::CommandResult c =
          test::run(test::tool("amrcast-convert") + " -q --force " + f + " -o " + f + ".ds");
      ASSERT_EQ(c.exitCode, 0) << c.err;
      test::CommandResult r = test::run(test::tool("amrcast-render") + " " + f +
                                        ".ds --size 48x40 --force -o " + f + ".exr");
      ASSERT_EQ(r.exitCode, 0) << r.err;
    }
    const ImageMetrics m = compareImages(readExr(ug + ".exr"), readExr(pm + ".exr"));
    EXPECT_LE(m.maxError, 1e-6);
  }
  // 2D: the maps of the same field agree too.
  for (const Index3 roots : {Index3{3, 5, 1}, Index3{1, 1, 1}}) {
    const std::string ug = writeGrid(dir, "ug2d", roots, 2, GridUnit::kUniformGrid);
    const std::string pm = writeGrid(dir, "pm2d", roots, 2, GridUnit::kParamesh);
    test::CommandResult info = test::run(test::tool("amrcast-info") + " --check " + ug);
    EXPECT_EQ(info.exitCode, 0) << info.out << info.err;
    EXPECT_NE(info.out.find("grid unit:     Uniform Grid (iprocs x jprocs x kprocs = " +
                            std::to_string(roots.i) + "x" + std::to_string(roots.j) + "x1)"),
              std::string::npos)
        << info.out;
    for (const std::string& f : {ug, pm}) {
      test::CommandResult c =
          test::run(test::tool("amrcast-convert") + " -q --force " + f + " -o " + f + ".ds");
      ASSERT_EQ(c.exitCode, 0) << c.err;
      test::CommandResult r = test::run(test::tool("amrcast-render") + " " + f +
                                        ".ds --size 48 --force -o " + f + ".exr");
      ASSERT_EQ(r.exitCode, 0) << r.err;
    }
    const Image a = readExr(ug + ".exr"), b = readExr(pm + ".exr");
    EXPECT_GT(a.height, 0);
    const ImageMetrics m = compareImages(a, b);
    EXPECT_LE(m.maxError, 1e-6);
    double worst = 0;
    for (std::size_t i = 0; i < a.value.size(); ++i)
      worst = std::max(worst, static_cast<double>(std::fabs(a.value[i] - b.value[i])));
    EXPECT_LE(worst, 1e-6);
  }
}

}  // namespace
}  // namespace amrcast::flash

namespace amrcast::flash {
namespace {

// Non-Cartesian and stretched 3D files are described, and refused by convert and render.
TEST(UniformGrid, NonCartesianAndStretchedFilesAreDescribedAndRefused) {
  const std::string dir = test::scratchDir("geometry");
  synth::RandomOptions o;
  o.levels = 1;
  o.rootBlocks = {2, 1, 1};
  const Hierarchy h = synth::randomTree(o);
  struct Case {
    std::string name, value, described, refused;
  } cases[] = {
      {"geometry", "cylindrical",
       "geometry:      cylindrical (conversion and rendering need Cartesian in 3D)",
       "a 3D cylindrical geometry (the 'geometry' runtime parameter); amrcast converts "
       "Cartesian files only"},
      {"x_stretch", "geometric", "stretched:     x_stretch = geometric",
       "a stretched grid (x_stretch = geometric); amrcast converts uniform cell spacings only"},
  };
  for (const Case& c : cases) {
    WriteOptions w;
    w.overwrite = true;
    w.grid = GridUnit::kUniformGrid;
    w.stringParameters = {{c.name, c.value}};
    const std::string file = dir + "/" + c.name;
    writeFlash(file, h, w);
    test::CommandResult info = test::run(test::tool("amrcast-info") + " " + file);
    EXPECT_EQ(info.exitCode, 0) << info.err;
    EXPECT_NE(info.out.find(c.described), std::string::npos) << info.out;
    for (const std::string& cmd :
         {test::tool("amrcast-convert") + " -q " + file + " -o " + file + ".ds",
          test::tool("amrcast-render") + " " + file + " -o " + file + ".exr"}) {
      test::CommandResult r = test::run(cmd);
      EXPECT_EQ(r.exitCode, 1) << cmd;
      EXPECT_NE(r.err.find(file + ": " + c.refused), std::string::npos) << cmd << " -> " << r.err;
      EXPECT_FALSE(fs::exists(file + ".ds"));
      EXPECT_FALSE(fs::exists(file + ".exr"));
    }
  }
}

}  // namespace
}  // namespace amrcast::flash

namespace amrcast::flash {
namespace {

// 2D files in any of FLASH's geometries are maps in their own coordinates: the EXR names them
// and their ranges, and --axes adds them to the PNG around the unchanged map.
TEST(UniformGrid, TwoDimensionalFilesAreMapsInTheirOwnCoordinates) {
  const std::string dir = test::scratchDir("geometry-2d");
  synth::SedovOptions so;
  so.dims = 2;
  so.levels = 3;
  so.blockCells = {8, 8, 1};
  Hierarchy h = synth::sedov(so);
  struct Case {
    std::string geometry, names, described;
  } cases[] = {{"cylindrical", "r z", "geometry:      cylindrical (a map in r, z)"},
               {"polar", "r phi", "geometry:      polar (a map in r, phi)"},
               {"cartesian", "x y", "geometry:      cartesian\n"}};
  for (const Case& c : cases) {
    WriteOptions w;
    w.overwrite = true;
    w.stringParameters = {{"geometry", c.geometry}};
    const std::string file = dir + "/" + c.geometry;
    writeFlash(file, h, w);
    test::CommandResult info = test::run(test::tool("amrcast-info") + " " + file);
    EXPECT_NE(info.out.find(c.described), std::string::npos) << info.out;
    test::CommandResult cv = test::run(test::tool("amrcast-convert") + " -q " + file + " -o " +
                                       file + ".ds --vars dens");
    ASSERT_EQ(cv.exitCode, 0) << cv.err;
    const std::string render = test::tool("amrcast-render") + " " + file + ".ds --size 120 ";
    test::CommandResult r =
        test::run(render + "-o " + file + ".exr --png " + file + ".png --no-axes");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    r = test::run(render + "-o " + file + "-axes.png --axes");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    r = test::run(render + "-o " + file + "-default.png");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::map<std::string, std::string> attributes;
    readExr(file + ".exr", &attributes);
    const std::size_t space = c.names.find(' ');
    const std::string u = c.names.substr(0, space), v = c.names.substr(space + 1);
    std::ostringstream want;
    want << u << " " << h.domain.lo.x << " " << h.domain.hi.x << "; " << v << " " << h.domain.lo.y
         << " " << h.domain.hi.y;
    EXPECT_EQ(attributes["amrcast:map_axes"], want.str());
    const Image8 plain = readPng(file + ".png"), axes = readPng(file + "-axes.png");
    const render::AxesLayout l =
        render::axesLayout(plain.width, plain.height,
                           {u, v, h.domain.lo.x, h.domain.hi.x, h.domain.lo.y, h.domain.hi.y});
    ASSERT_EQ(axes.width, plain.width + l.left + l.right);
    ASSERT_EQ(axes.height, plain.height + l.top + l.bottom);
    int differ = 0, ink = 0;
    for (int y = 0; y < plain.height; ++y)
      for (int x = 0; x < plain.width; ++x)
        for (int k = 0; k < plain.channels; ++k)
          differ += plain.pixel(x, y)[k] != axes.pixel(x + l.left, y + l.top)[k];
    for (int y = 0; y < axes.height; ++y)
      for (int x = 0; x < l.left; ++x) ink += axes.pixel(x, y)[0] > 128;  // white on black
    EXPECT_EQ(differ, 0);
    EXPECT_GT(ink, plain.height);  // the axis line, its ticks and labels
    // By default a non-Cartesian map is labelled, a Cartesian one is not.
    const Image8 byDefault = readPng(file + "-default.png");
    const Image8& expected = c.geometry == "cartesian" ? plain : axes;
    EXPECT_EQ(byDefault.width, expected.width) << c.geometry;
    EXPECT_TRUE(byDefault.data == expected.data) << c.geometry;
  }
  // A geometry FLASH does not have is refused by name.
  WriteOptions w;
  w.overwrite = true;
  w.stringParameters = {{"geometry", "toroidal"}};
  const std::string odd = dir + "/toroidal";
  writeFlash(odd, h, w);
  test::CommandResult r =
      test::run(test::tool("amrcast-convert") + " -q " + odd + " -o " + odd + ".ds");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.err, "amrcast-convert: " + odd +
                       ": an unknown geometry 'toroidal' (the 'geometry' runtime parameter); "
                       "amrcast knows cartesian, cylindrical, polar and spherical\n");
  EXPECT_FALSE(fs::exists(odd + ".ds"));
}

}  // namespace
}  // namespace amrcast::flash
