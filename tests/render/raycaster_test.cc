// Rendering with exact answers: the analytic slab at any step, no seams on deep trees, the
// same samples giving the same image in both forms, exact culling, and the extremes.
#include "render/raycaster.h"

#include <gtest/gtest.h>
#include <tbb/parallel_invoke.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "dataset/manifest.h"
#include "synth/datasets.h"
#include "synth/tree_builder.h"
#include "tests/render/render_test_util.h"

namespace amrcast::render {
namespace {

using test::Scene;

using test::constantOpacity;
using test::orthoAlongZ;

// A slab of density 1 spanning the whole domain in z and [-0.5, 0.5] in x and y.
Hierarchy zSlab(int levels) {
  synth::SlabOptions o;
  o.levels = levels;
  o.slab = {{-0.5, -0.5, -1.5}, {0.5, 0.5, 1.5}};
  return synth::slab(o);
}

TEST(Raycaster, AnalyticSlabAtEveryStepFactorBothSamplingsSingleBlockAndDeepTree) {
  const std::string single = test::makeDataset(zSlab(1), "slab1");
  const std::string deep = test::makeDataset(zSlab(4), "slab4");
  const double aRef = 0.05, ref = 0.25, L = 2.0;
  const double expected = 1 - std::exp(std::log(1 - aRef) / ref * L);  // 1 − exp(−σL)
  TransferFunction tf({{0, {1, 1, 1, 0}}, {1, {1, 1, 1, static_cast<float>(aRef)}}});
  const Camera cam = orthoAlongZ({{-1, -1, -1}, {1, 1, 1}}, 16);
  for (const std::string& ds : {single, deep}) {
    for (Sampling s : {Sampling::kUniform, Sampling::kAdaptive}) {
      for (double f : {0.001, 0.01, 0.1, 0.37, 1.0, 2.5, 10.0}) {
        for (Integration in : {Integration::kPoint, Integration::kPreintegrated}) {
          Scene sc;
          sc.render.integration = in;
          sc.render.sampling = s;
          sc.render.stepFactor = f;
          sc.render.referenceLength = ref;
          Image img = test::renderDataset(ds, "dens", cam, tf, sc);
          // Pixels whose rays stay in the slab's constant interior (|x|, |y| < 0.25).
          double worst = 0;
          for (int y = 6; y < 10; ++y)
            for (int x = 6; x < 10; ++x)
              worst = std::max(worst, std::fabs(img.pixel(x, y)[3] - expected));
          EXPECT_LT(worst, 1e-4) << ds << " sampling " << int(s) << " factor " << f
                                 << " integration " << toString(in);
          // Outside the slab the density is 0: transparent.
          EXPECT_EQ(img.pixel(0, 0)[3], 0.0f);
        }
      }
    }
  }
}

Hierarchy constantTree(const Hierarchy& shape, double value) {
  Hierarchy h = shape;
  h.variables.clear();
  synth::addField(h, "dens", [value](Vec3) { return value; });
  return h;
}

TEST(Raycaster, NoSeamsOnADeepTreeAlongFacesEdgesCornersAndFromInside) {
  synth::RandomOptions o;
  o.seed = 17;
  o.levels = 5;
  o.maxBlocks = 800;
  Hierarchy deepShape = synth::randomTree(o);
  Hierarchy single = synth::makeRoots(3, deepShape.domain, {1, 1, 1}, {8, 8, 8});
  const std::string a = test::makeDataset(constantTree(deepShape, 0.7), "seams-deep");
  const std::string b = test::makeDataset(constantTree(single, 0.7), "seams-single");
  const TransferFunction tf = constantOpacity(0.02);
  std::vector<Camera> cams;
  // Orthographic, pixel centres exactly on the block faces x, y = k/16 (rays along faces/edges).
  Camera faces = orthoAlongZ(deepShape.domain, 16);
  faces.eye.x += 0.5 / 16;
  faces.eye.y -= 0.5 / 16;
  faces.lookAt.x += 0.5 / 16;
  faces.lookAt.y -= 0.5 / 16;
  cams.push_back(faces);
  // Perspective, the centre ray through the corner (0,0,0) where eight blocks meet.
  Camera corner;
  corner.eye = {0.6, 0.45, 1.3};
  corner.lookAt = {0, 0, 0};
  corner.width = corner.height = 17;
  cams.push_back(corner);
  // From inside a block.
  Camera inside;
  inside.eye = {0.11, 0.07, 0.03};
  inside.lookAt = {-0.5, -0.4, -0.45};
  inside.fovDeg = 80;
  inside.width = inside.height = 24;
  cams.push_back(inside);
  for (Sampling s : {Sampling::kUniform, Sampling::kAdaptive}) {
    for (std::size_t i = 0; i < 2 * cams.size(); ++i) {
      Scene sa, sb;
      sa.render.integration = sb.render.integration =
          i < cams.size() ? Integration::kPoint : Integration::kPreintegrated;
      sa.render.sampling = sb.render.sampling = s;
      sa.render.stepFactor = sb.render.stepFactor = 0.8;
      sa.render.referenceLength = sb.render.referenceLength = 0.01;
      Image ia = test::renderDataset(a, "dens", cams[i % cams.size()], tf, sa);
      Image ib = test::renderDataset(b, "dens", cams[i % cams.size()], tf, sb);
      ASSERT_TRUE(test::allFinite(ia));
      EXPECT_LT(test::maxAbsDiff(ia, ib), 1e-5) << "camera " << i << " sampling " << int(s);
      if (i % cams.size() == 1) {
        EXPECT_GT(ia.pixel(8, 8)[3], 0.1f);
      }
    }
  }
}

TEST(Raycaster, UniformSamplingGivesTheSameImageOnBothForms) {
  synth::RandomOptions o;
  o.seed = 5;
  o.levels = 4;
  o.blockCells = {4, 4, 4};
  const std::string ds = test::makeDataset(synth::randomTree(o), "forms", true);
  const TransferFunction tf({{1.0, {0.2f, 0.3f, 0.9f, 0.0f}},
                             {2.0, {0.9f, 0.8f, 0.1f, 0.05f}},
                             {3.0, {1, 0.2f, 0.1f, 0.3f}}});
  Camera cam = Camera::frame({{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}}, 48, 40);
  Scene adaptive, uniform;
  adaptive.load.data = uniform.load.data = DataKind::kFloat;
  uniform.load.form = Form::kUniform;
  adaptive.render.sampling = uniform.render.sampling = Sampling::kUniform;
  adaptive.render.stepFactor = uniform.render.stepFactor = 0.5;
  Image a = test::renderDataset(ds, "dens", cam, tf, adaptive);
  Image u = test::renderDataset(ds, "dens", cam, tf, uniform);
  EXPECT_LT(test::maxAbsDiff(a, u), 1e-4);
  double sum = 0;
  for (int i = 3; i < static_cast<int>(a.rgba.size()); i += 4) sum += a.rgba[i];
  EXPECT_GT(sum, 10.0) << "the image is not empty";
}

// Float data comes from the .f32 cache where the dataset has one (no OpenVDB: levels.vdb is not
// read), and from levels.vdb where it has none; both give the same floats, so the same images,
// whole and at a level cap.
TEST(Raycaster, FloatDataFromTheF32CacheEqualsLevelsVdbs) {
  namespace fs = std::filesystem;
  const std::string ds = test::makeDataset(synth::bowShock({}), "f32");
  ASSERT_TRUE(fs::exists(ds + "/dens.f32"));
  const std::string vdbOnly = ds + "-vdb-only";
  fs::remove_all(vdbOnly);
  fs::copy(ds, vdbOnly);
  dataset::Manifest m = dataset::readManifest(vdbOnly);
  m.variables[0].f32File.clear();
  dataset::writeManifest(vdbOnly, m);
  fs::remove(vdbOnly + "/dens.f32");
  // levels.vdb made unreadable in the dataset with the cache: its float renders must not need it.
  std::ofstream(ds + "/levels.vdb", std::ios::trunc) << "not a vdb file";
  const Camera cam = Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 48, 40);
  const TransferFunction tf = TransferFunction::preset("density", 0.2, 4.4);
  for (int cap : {-1, 3}) {
    Scene cached, vdb;
    cached.load.data = vdb.load.data = DataKind::kFloat;
    cached.load.maxLevel = vdb.load.maxLevel = cap;
    const Image a = test::renderDataset(ds, "dens", cam, tf, cached);
    const Image b = test::renderDataset(vdbOnly, "dens", cam, tf, vdb);
    EXPECT_EQ(a.rgba, b.rgba) << "level cap " << cap;
    EXPECT_EQ(cached.loadStats.bytesRead, vdb.loadStats.bytesRead);
    EXPECT_GT(cached.loadStats.loaded, 20);
  }
  Scene noVdb;
  noVdb.load.data = DataKind::kFloat;
  fs::copy_file(ds + "/levels.vdb", vdbOnly + "/levels.vdb", fs::copy_options::overwrite_existing);
  EXPECT_THROW(test::renderDataset(vdbOnly, "dens", cam, tf, noVdb), FormatError)
      << "without the cache, levels.vdb is read";
}

TEST(Raycaster, CullingIsExactAndCountsDrop) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "cull");
  const Camera cam = Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 64, 64);
  // Hides the low densities (the solar wind), shows the sheath.
  const TransferFunction tf({{0.0, {0, 0, 0, 0}},
                             {2.0, {0, 0, 0, 0}},
                             {3.0, {0.2f, 0.8f, 0.4f, 0.01f}},
                             {4.5, {1, 0.3f, 0.1f, 0.05f}}});
  for (DataKind d : {DataKind::kQ8, DataKind::kFloat}) {
    Scene on, off;
    on.load.data = off.load.data = d;
    off.load.cull = false;
    Image a = test::renderDataset(ds, "dens", cam, tf, on);
    Image b = test::renderDataset(ds, "dens", cam, tf, off);
    EXPECT_LE(test::maxAbsDiff(a, b), 1e-6);
    EXPECT_GT(on.loadStats.culledOpacity, 20);
    EXPECT_LT(on.loadStats.loaded, off.loadStats.loaded);
    EXPECT_LT(on.loadStats.bytesRead, off.loadStats.bytesRead);
    EXPECT_EQ(off.loadStats.loaded, 316);
  }
  // A view of one corner culls blocks by view, still exactly.
  Camera close;
  close.eye = {0.9, 0.9, 2.5};
  close.lookAt = {0.7, 0.7, 0};
  close.fovDeg = 10;
  close.width = close.height = 32;
  Scene on, off;
  off.load.cull = false;
  Image a = test::renderDataset(ds, "dens", close, constantOpacity(0.01), on);
  Image b = test::renderDataset(ds, "dens", close, constantOpacity(0.01), off);
  EXPECT_LE(test::maxAbsDiff(a, b), 1e-6);
  EXPECT_GT(on.loadStats.culledView, 50);
}

// Both integrations sample an 8-bit block only where the ray meets the box of its cells that
// the transfer function can make visible (pre-integration from the last point before the box
// to the first after it): the same image, with fewer samples.
TEST(Raycaster, EmptyCellsInsideBlocksAreSkippedExactly) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "skip-empty");
  Camera oblique;
  oblique.eye = {3.2, -2.6, 1.9};
  oblique.lookAt = {-0.2, 0, 0};
  oblique.up = {0, 0, 1};
  oblique.fovDeg = 35;
  oblique.width = oblique.height = 96;
  Camera inside = oblique;  // from within the domain, in the sheath
  inside.eye = {0.3, 0.1, 0.05};
  inside.fovDeg = 90;
  // The sheath only, and a narrow window whose cells have no visible corner.
  const TransferFunction sheath({{0.0, {0, 0, 0, 0}},
                                 {2.0, {0, 0, 0, 0}},
                                 {3.0, {0.2f, 0.8f, 0.4f, 0.02f}},
                                 {4.5, {1, 0.3f, 0.1f, 0.08f}}});
  const TransferFunction window(
      {{0.0, {0, 0, 0, 0}}, {2.4, {0, 0, 0, 0}}, {2.45, {1, 1, 1, 0.3f}}, {2.5, {0, 0, 0, 0}}});
  int cases = 0;
  std::uint64_t taken = 0, all = 0;
  for (const Camera* cam : {&oblique, &inside}) {
    for (const TransferFunction* tf : {&sheath, &window}) {
      for (Sampling s : {Sampling::kAdaptive, Sampling::kUniform}) {
        for (double et : {1.0, 0.95}) {
          for (int c = 0; c < 4; ++c) {
            const bool shade = c % 2 == 1;
            const Integration integration =
                c < 2 ? Integration::kPoint : Integration::kPreintegrated;
            Scene on, off;
            on.render.integration = off.render.integration = integration;
            on.render.sampling = off.render.sampling = s;
            on.render.earlyTermination = off.render.earlyTermination = et;
            on.render.shade = off.render.shade = shade;
            on.render.stepFactor = off.render.stepFactor = s == Sampling::kUniform ? 2 : 0.7;
            off.render.skipEmpty = false;
            const Image a = test::renderDataset(ds, "dens", *cam, *tf, on);
            const Image b = test::renderDataset(ds, "dens", *cam, *tf, off);
            const std::string what = std::to_string(cases++);
            EXPECT_EQ(test::maxAbsDiff(a, b), 0.0) << what;
            EXPECT_LT(on.renderStats.samples, off.renderStats.samples) << what;
            taken += on.renderStats.samples, all += off.renderStats.samples;
            double sum = 0;
            for (std::size_t i = 3; i < a.rgba.size(); i += 4) sum += a.rgba[i];
            EXPECT_GT(sum, 1.0) << what << ": something is drawn";
          }
        }
      }
    }
  }
  EXPECT_LT(taken, all * 8 / 10) << "samples taken of all";
}

// A batch's views share their tables through a RenderCache; what they were built from changing
// (the transfer function, the step, the integration) rebuilds them. Every render equals the
// same render without a cache, to the bit.
TEST(Raycaster, ABatchSharesItsTablesAndRebuildsThemWhenTheirInputsChange) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "render-cache");
  const TransferFunction sheath({{0.0, {0, 0, 0, 0}},
                                 {2.0, {0, 0, 0, 0}},
                                 {3.0, {0.2f, 0.8f, 0.4f, 0.02f}},
                                 {4.5, {1, 0.3f, 0.1f, 0.08f}}});
  const TransferFunction shifted({{0.0, {0, 0, 0, 0}},
                                  {1.0, {0, 0, 0, 0}},
                                  {2.0, {0.2f, 0.8f, 0.4f, 0.02f}},
                                  {4.5, {1, 0.3f, 0.1f, 0.08f}}});
  const Volume v =
      loadVolume(ds, "dens", {}, sheath, Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 8, 8), nullptr);
  Camera a = Camera::frame(v.domain, 64, 48), b = a;
  b.eye = {3.2, -2.6, 1.9};
  b.up = {0, 0, 1};
  RenderOptions point, coarse, pre;
  coarse.stepFactor = 2;
  pre.integration = Integration::kPreintegrated;
  RenderCache cache;
  struct Step {
    const Camera* cam;
    const TransferFunction* tf;
    const RenderOptions* o;
  };
  int i = 0;
  for (const Step& s :
       {Step{&a, &sheath, &point}, Step{&b, &sheath, &point}, Step{&b, &shifted, &point},
        Step{&b, &shifted, &coarse}, Step{&a, &shifted, &pre}, Step{&a, &sheath, &pre}}) {
    const Image cached = renderVolume(v, *s.cam, *s.tf, *s.o, nullptr, &cache);
    const Image fresh = renderVolume(v, *s.cam, *s.tf, *s.o);
    EXPECT_EQ(test::maxAbsDiff(cached, fresh), 0.0) << "render " << i++;
  }
  // Side by side through one cache (--target-psnr's probes), with options that differ.
  Image x, y;
  tbb::parallel_invoke([&] { x = renderVolume(v, a, sheath, coarse, nullptr, &cache); },
                       [&] { y = renderVolume(v, b, sheath, pre, nullptr, &cache); });
  EXPECT_EQ(test::maxAbsDiff(x, renderVolume(v, a, sheath, coarse)), 0.0);
  EXPECT_EQ(test::maxAbsDiff(y, renderVolume(v, b, sheath, pre)), 0.0);
}

// The uniform form's 8-bit mesh is stored in tiles; tiles the transfer function leaves
// transparent are skipped (empty-space skipping), exactly.
TEST(Raycaster, UniformFormSkipsTransparentTilesExactly) {
  synth::BowShockOptions small;  // a 129³ mesh
  small.levels = 5;
  small.blocks = 161;
  const std::string ds = test::makeDataset(synth::bowShock(small), "cull-uniform", true);
  const Camera cam = Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 64, 64);
  const TransferFunction tf({{0.0, {0, 0, 0, 0}},
                             {2.0, {0, 0, 0, 0}},
                             {3.0, {0.2f, 0.8f, 0.4f, 0.01f}},
                             {4.5, {1, 0.3f, 0.1f, 0.05f}}});
  Scene on, off;
  on.load.form = off.load.form = Form::kUniform;
  on.render.sampling = off.render.sampling = Sampling::kUniform;
  off.load.cull = false;
  off.render.skipEmpty = false;  // as --no-cull
  Image a = test::renderDataset(ds, "dens", cam, tf, on);
  Image b = test::renderDataset(ds, "dens", cam, tf, off);
  EXPECT_LE(test::maxAbsDiff(a, b), 1e-6);
  EXPECT_EQ(off.loadStats.loaded, 64) << "the 129³ mesh in 4³ tiles of 32³ cells";
  EXPECT_GT(on.loadStats.culledOpacity, 20);                            // 28 of 64
  EXPECT_LT(on.renderStats.samples, off.renderStats.samples * 6 / 10);  // 84 k of 161 k
  double sum = 0;
  for (std::size_t i = 3; i < a.rgba.size(); i += 4) sum += a.rgba[i];
  EXPECT_GT(sum, 50.0) << "the sheath is drawn";
}

// The hierarchy cut at level `cap` (0-based): finer blocks dropped, the parents at the cap leaves
// holding their children's average.
Hierarchy cutAt(const Hierarchy& full, int cap) {
  Hierarchy h = full;
  h.blocks.clear();
  for (Variable& v : h.variables) v.data.clear();
  const std::int64_t cells = full.cellsPerBlock();
  for (std::size_t b = 0; b < full.blocks.size(); ++b) {
    const Block& blk = full.blocks[b];
    if (blk.level > cap) continue;
    Block keep;
    keep.level = blk.level;
    keep.coord = blk.coord;
    keep.leaf = blk.leaf || blk.level == cap;
    h.blocks.push_back(keep);
    for (std::size_t v = 0; v < h.variables.size(); ++v) {
      const float* d = full.variables[v].data.data() + b * cells;
      h.variables[v].data.insert(h.variables[v].data.end(), d, d + cells);
    }
  }
  EXPECT_TRUE(h.link().empty());
  return h;
}

TEST(Raycaster, LevelCapUsesParentsAndLoadsFewerBlocks) {
  Hierarchy h = synth::bowShock({});
  restrictToParents(h);
  const int cap = 2;  // refine level 3
  const std::string ds = test::makeDataset(h, "cap");
  const std::string cut = test::makeDataset(cutAt(h, cap), "cap-cut");
  const Camera cam = Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 32, 32);
  // Opacity and colour follow the value, so the image shows the data the blocks hold.
  double lo = 1e300, hi = -1e300;
  for (float x : h.variables[0].data) lo = std::min(lo, double(x)), hi = std::max(hi, double(x));
  const TransferFunction tf({{lo, {0.1f, 0.2f, 1, 0.002f}}, {hi, {1, 0.5f, 0.1f, 0.05f}}});
  Scene full, capped, ofCut;
  for (Scene* s : {&full, &capped, &ofCut}) {
    s->load.data = DataKind::kFloat;       // no quantizer: both datasets hold equal floats
    s->render.referenceLength = 1.0 / 64;  // the same opacity scale for both datasets
  }
  capped.load.maxLevel = cap;
  const Image a = test::renderDataset(ds, "dens", cam, tf, full);
  const Image b = test::renderDataset(ds, "dens", cam, tf, capped);
  const Image c = test::renderDataset(cut, "dens", cam, tf, ofCut);
  EXPECT_EQ(capped.loadStats.candidates, 64 + 0);  // every level-2 block (refine level 3) stands in
  EXPECT_GT(capped.loadStats.belowCap, 0);
  EXPECT_LT(capped.loadStats.bytesRead, full.loadStats.bytesRead);
  EXPECT_TRUE(test::allFinite(b));
  // Exactly the cut hierarchy's image, and not the full one's.
  EXPECT_LT(test::maxAbsDiff(b, c), 1e-6);
  EXPECT_GT(test::maxAbsDiff(a, b), 1e-3);
}

// Early termination across blocks: once a pixel's opacity reaches the threshold it takes no
// further block, so a nearly opaque volume costs a fraction of the samples, and the image stays
// within 1 − threshold of the one without early termination.
TEST(Raycaster, EarlyTerminationSkipsTheBlocksBehind) {
  const std::string ds = test::makeDataset(zSlab(4), "early-termination");
  const Camera cam = orthoAlongZ({{-1, -1, -1}, {1, 1, 1}}, 16);
  const TransferFunction tf = constantOpacity(0.5);  // per finest cell: opaque within a few cells
  Scene stop, full;
  stop.render.earlyTermination = 0.99;
  full.render.earlyTermination = 1;
  const Image a = test::renderDataset(ds, "dens", cam, tf, stop);
  const Image b = test::renderDataset(ds, "dens", cam, tf, full);
  EXPECT_LT(stop.renderStats.samples * 4, full.renderStats.samples)
      << stop.renderStats.samples << " against " << full.renderStats.samples;
  EXPECT_LT(stop.renderStats.segments * 2, full.renderStats.segments);
  EXPECT_LE(test::maxAbsDiff(a, b), 0.01 + 1e-6);
  for (std::size_t i = 3; i < a.rgba.size(); i += 4) EXPECT_GE(a.rgba[i], 0.99f);
}

TEST(Raycaster, Extremes) {
  const std::string ds = test::makeDataset(zSlab(2), "extremes");
  const Camera cam = orthoAlongZ({{-1, -1, -1}, {1, 1, 1}}, 8);
  TransferFunction tf({{0, {1, 1, 1, 0}}, {1, {1, 1, 1, 0.1f}}});
  // Step factors 1e-6 (refused with a clear message at this size, fine for one pixel) and 1e3.
  Scene tiny;
  tiny.render.stepFactor = 1e-6;
  tiny.render.maxSamples = 1e9;
  try {
    test::renderDataset(ds, "dens", cam, tf, tiny);
    ADD_FAILURE() << "a 1e-6 step over 64 pixels should be refused";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--step-factor 1e-06 would need"), std::string::npos)
        << e.what();
  }
  Camera one = cam;
  one.width = one.height = 1;
  one.orthoWidth = 0.1;
  Image i1 = test::renderDataset(ds, "dens", one, tf, tiny);
  Scene big;
  big.render.stepFactor = 1e3;
  Image i2 = test::renderDataset(ds, "dens", one, tf, big);
  const double expected = 1 - std::pow(0.9, 2.0 / (2.0 / 16));
  EXPECT_NEAR(i1.pixel(0, 0)[3], expected, 1e-4);
  EXPECT_NEAR(i2.pixel(0, 0)[3], expected, 1e-4);
  // Opacity 0 and 1 everywhere.
  Scene s0, s1;
  Image zero = test::renderDataset(ds, "dens", cam, constantOpacity(0), s0);
  for (float v : zero.rgba) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(s0.loadStats.loaded, 0) << "everything is invisible, nothing is loaded";
  Image full = test::renderDataset(ds, "dens", cam, constantOpacity(1), s1);
  for (int i = 3; i < static_cast<int>(full.rgba.size()); i += 4) ASSERT_EQ(full.rgba[i], 1.0f);
  ASSERT_TRUE(test::allFinite(full));
  // 4096 × 4096.
  Camera huge = cam;
  huge.width = huge.height = 4096;
  Scene sh;
  sh.render.stepFactor = 4;
  Image ih = test::renderDataset(ds, "dens", huge, tf, sh);
  EXPECT_TRUE(test::allFinite(ih));
  EXPECT_NEAR(ih.pixel(2048, 2048)[3], expected, 1e-4);
}

// A direction component so small that its reciprocal overflows (a look-at point off the axis by
// a subnormal distance) is taken as parallel: the image of the exactly axis-aligned view.
TEST(Raycaster, SubnormalDirectionComponentsActAsZero) {
  const std::string ds = test::makeDataset(zSlab(3), "subnormal");
  const Camera axis = orthoAlongZ({{-1, -1, -1}, {1, 1, 1}}, 16);
  Camera off = axis;
  off.lookAt.x = 1e-310;
  off.lookAt.y = -1e-310;
  TransferFunction tf({{0, {1, 1, 1, 0}}, {1, {1, 1, 1, 0.1f}}});
  for (Sampling s : {Sampling::kUniform, Sampling::kAdaptive}) {
    Scene a, b;
    a.render.sampling = b.render.sampling = s;
    const Image ia = test::renderDataset(ds, "dens", axis, tf, a);
    const Image ib = test::renderDataset(ds, "dens", off, tf, b);
    ASSERT_TRUE(test::allFinite(ib));
    EXPECT_LT(test::maxAbsDiff(ia, ib), 1e-6) << int(s);
    EXPECT_GT(ia.pixel(8, 8)[3], 0.5f);
  }
}

// A constant field on blocks refined toward one corner down to `levels`, in a domain of size
// `scale`: the orthographic opacity through it is 1 − (1 − a)^(L/ref).
void expectConstantChain(int levels, double scale, const std::string& name) {
  const Box3 d{{-scale, -scale, -scale}, {scale, scale, scale}};
  Hierarchy h = synth::makeRoots(3, d, {1, 1, 1}, {4, 4, 4});
  int b = 0;
  for (int l = 0; l + 1 < levels; ++l) {
    synth::refineBalanced(h, b);
    b = h.blocks[b].children[7];
  }
  synth::addField(h, "dens", [](Vec3) { return 2.0; });
  const std::string ds = test::makeDataset(h, name);
  Camera cam = orthoAlongZ(d, 8);
  // One ray through the finest corner region too.
  Scene s;
  s.render.referenceLength = scale / 4;
  s.render.sampling = Sampling::kAdaptive;
  const TransferFunction tf = constantOpacity(0.05);
  Image img = test::renderDataset(ds, "dens", cam, tf, s);
  ASSERT_TRUE(test::allFinite(img));
  const double expected = 1 - std::pow(0.95, 2 * scale / (scale / 4));
  for (int i = 3; i < static_cast<int>(img.rgba.size()); i += 4)
    ASSERT_NEAR(img.rgba[i], expected, 1e-4) << name;
}

TEST(Raycaster, LevelTwentyFiveBlocks) {
  expectConstantChain(26, 1.0, "level25");
}
TEST(Raycaster, TinyAndHugeDomains) {
  expectConstantChain(4, 1e-12, "tiny");
  expectConstantChain(4, 1e12, "huge");
}

TEST(Raycaster, OpacityCorrectionIsStable) {
  EXPECT_EQ(correctOpacity(0.5, 0, 1), 0);
  EXPECT_EQ(correctOpacity(1.0, 1e-9, 1), 1);
  EXPECT_EQ(correctOpacity(0.0, 5, 1), 0);
  EXPECT_NEAR(correctOpacity(0.5, 2, 1), 0.75, 1e-15);
  const double tiny = correctOpacity(1e-12, 1e-6, 1);
  EXPECT_NEAR(tiny, 1e-18, 1e-27);
  EXPECT_GT(tiny, 0);
}

}  // namespace
}  // namespace amrcast::render
