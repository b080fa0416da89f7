// Extremes through the whole pipeline (DESIGN §7): FLASH file → amrcast conversion → rendering,
// each checked against an analytic answer or for finite, sensible results.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"
#include "convert/conversion.h"
#include "dataset/levels_vdb.h"
#include "dataset/manifest.h"
#include "dataset/q8_cache.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "synth/tree_builder.h"
#include "tests/render/render_test_util.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

using render::Camera;
using render::TransferFunction;

using test::constantOpacity;
using test::orthoAlongZ;

// A constant field renders 1 − (1 − a)^(L/ref) through the domain along z at every pixel whose
// ray stays inside it.
void expectConstantOpacity(const Hierarchy& shape, const std::string& name) {
  Hierarchy h = shape;
  h.variables.clear();
  synth::addField(h, "dens", [](Vec3) { return 0.75; });
  const std::string ds = test::makeDataset(h, name);
  const Box3 d = h.domain;
  Camera cam = orthoAlongZ(d, 8);
  cam.orthoWidth = std::min(d.extent().x, d.extent().y * cam.width / cam.height) * 0.99;
  test::Scene s;
  s.render.referenceLength = d.extent().z / 16;
  const Image img = test::renderDataset(ds, "dens", cam, constantOpacity(0.05), s);
  const double expected = 1 - std::pow(0.95, 16.0);
  for (std::size_t i = 3; i < img.rgba.size(); i += 4)
    ASSERT_NEAR(img.rgba[i], expected, 1e-4) << name;
}

TEST(Pipeline, NonCubicBlocks) {
  synth::RandomOptions o;
  o.seed = 3;
  o.levels = 4;
  o.blockCells = {16, 8, 4};
  expectConstantOpacity(synth::randomTree(o), "noncubic");
}

TEST(Pipeline, SeveralRootBlocks) {
  synth::RandomOptions o;
  o.seed = 4;
  o.levels = 3;
  o.rootBlocks = {3, 2, 2};
  expectConstantOpacity(synth::randomTree(o), "roots");
}

TEST(Pipeline, OneBlockOnly) {
  expectConstantOpacity(synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8}),
                        "one-block");
}

TEST(Pipeline, TenThousandBlocks) {
  synth::RandomOptions o;
  o.seed = 10;
  o.levels = 7;
  o.maxBlocks = 10001;
  o.blockCells = {4, 4, 4};
  o.rootBlocks = {2, 2, 2};
  Hierarchy h = synth::randomTree(o);
  ASSERT_GT(h.blocks.size(), 9000u);
  expectConstantOpacity(h, "10k");
}

TEST(Pipeline, ValuesSpanningSixtyDecadesWithLogQuantization) {
  Hierarchy h = synth::makeRoots(3, {{-1, -1, -1}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8});
  synth::refineBalanced(h, 0);
  synth::addField(h, "wide", [](Vec3 p) { return std::pow(10.0, -30.0 + 30.0 * (p.x + 1)); });
  const std::string ds = test::makeDataset(h, "wide", false, dataset::Mapping::kLog);
  const dataset::Manifest m = dataset::readManifest(ds);
  EXPECT_GT(m.variable("wide")->vertexMin, 0);
  EXPECT_LT(m.variable("wide")->vertexMin, 1e-27);
  EXPECT_GT(m.variable("wide")->vertexMax, 1e27);
  dataset::Q8File q(ds + "/wide.q8");
  EXPECT_EQ(q.header().quantizer.mapping, dataset::Mapping::kLog);
  // Opacity rises with the decade: visible where the values are large.
  const TransferFunction tf(
      {{1e-30, {0, 0, 1, 0}}, {1e20, {0, 1, 0, 0.0f}}, {1e30, {1, 0, 0, 0.2f}}});
  test::Scene s;
  const Image img = test::renderDataset(ds, "wide", Camera::frame(h.domain, 16, 16), tf, s);
  EXPECT_TRUE(test::allFinite(img));
  double alpha = 0;
  for (std::size_t i = 3; i < img.rgba.size(); i += 4) alpha += img.rgba[i];
  EXPECT_GT(alpha, 0.1);
}

TEST(Pipeline, DenormalValues) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8});
  synth::refineBalanced(h, 0);
  synth::addField(h, "tiny", [](Vec3 p) { return 1e-41 * (1 + p.x); });  // float denormals
  const std::string ds = test::makeDataset(h, "denormal");
  const dataset::Manifest m = dataset::readManifest(ds);
  EXPECT_GT(m.variable("tiny")->vertexMax, m.variable("tiny")->vertexMin);
  const TransferFunction tf({{0, {1, 1, 1, 0}}, {2.1e-41, {1, 1, 1, 0.3f}}});
  test::Scene s;
  const Image img = test::renderDataset(ds, "tiny", orthoAlongZ(h.domain, 8), tf, s);
  EXPECT_TRUE(test::allFinite(img));
  EXPECT_GT(img.pixel(7, 4)[3], img.pixel(0, 4)[3]) << "opacity follows the value";
}

TEST(Pipeline, NonFiniteValuesUnderEachPolicy) {
  // Background 2, slab 3: zero repairs to 0, below the finite range; clamp repairs NaN and -Inf
  // to its low end (2) and +Inf to its high end (3).
  synth::SlabOptions so;
  so.inside = 3;
  so.outside = 2;
  Hierarchy h = synth::slab(so);
  const FloatBuffer original = h.variables[0].data;
  h.variables[0].data[10] = std::numeric_limits<float>::quiet_NaN();
  h.variables[0].data[20] = std::numeric_limits<float>::infinity();
  h.variables[0].data[30] = -std::numeric_limits<float>::infinity();
  const std::string dir = test::scratchDir("nonfinite");
  flash::writeFlash(dir + "/in", h);
  // Vertex (5, 3, 1) of block 0 is the mean of the 8 cells (4..5, 2..3, 0..1), cell 20 = (4, 2, 0)
  // (the +Inf) among them; neither cell 10 nor cell 30 is.
  auto vertexWith = [&](float cell20) {
    double sum = 0;
    for (int k = 0; k < 2; ++k)
      for (int j = 2; j < 4; ++j)
        for (int i = 4; i < 6; ++i) {
          const int c = (k * 8 + j) * 8 + i;
          sum += c == 20 ? cell20 : original[c];
        }
    return static_cast<float>(sum / 8);
  };
  const Index3 at{h.blocks[0].coord.i * 8 + 5, h.blocks[0].coord.j * 8 + 3,
                  h.blocks[0].coord.k * 8 + 1};
  for (dataset::NonFinitePolicy p :
       {dataset::NonFinitePolicy::kError, dataset::NonFinitePolicy::kZero,
        dataset::NonFinitePolicy::kClamp}) {
    convert::ConvertOptions o;
    o.input = dir + "/in";
    o.output = dir + "/ds" + std::to_string(static_cast<int>(p));
    o.progress = false;
    o.nonFinite = p;
    if (p == dataset::NonFinitePolicy::kError) {
      try {
        convert::convertDataset(o);
        ADD_FAILURE() << "non-finite values were accepted";
      } catch (const ValidationError& e) {
        EXPECT_EQ(std::string(e.what()),
                  o.input +
                      ": block 1: variable 'dens' has 3 NaN/Inf "
                      "value(s) in all (use --nonfinite=zero|clamp to repair)");
      }
      continue;
    }
    convert::convertDataset(o);
    const dataset::Manifest m = dataset::readManifest(o.output);
    const dataset::ManifestVariable& v = *m.variable("dens");
    EXPECT_EQ(v.nonFiniteRepaired, 3u);
    const dataset::VdbFile vdb(o.output + "/levels.vdb", {"dens.L1"});
    if (p == dataset::NonFinitePolicy::kZero) {
      EXPECT_EQ(v.cellMin, 0);
      EXPECT_EQ(v.cellMax, 3);
      EXPECT_FLOAT_EQ(vdb.floatValue("dens.L1", at), vertexWith(0));
    } else {
      EXPECT_EQ(v.cellMin, 2);
      EXPECT_EQ(v.cellMax, 3);
      EXPECT_FLOAT_EQ(vdb.floatValue("dens.L1", at), vertexWith(3));
    }
    test::Scene s;
    const Image img =
        test::renderDataset(o.output, "dens", orthoAlongZ(h.domain, 8), constantOpacity(0.01), s);
    EXPECT_TRUE(test::allFinite(img));
  }
}

}  // namespace
}  // namespace amrcast
