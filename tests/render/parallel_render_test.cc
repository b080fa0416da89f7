// Parallel equals serial: every compositor (uniform form) and every distribution and image
// partition (adaptive form) give the one-process image within 1e-5, for many rank counts, with
// the in-process communicator; and each rank reads only its share.
#include "render/parallel_render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "dataset/q8_cache.h"
#include "synth/datasets.h"
#include "tests/render/render_test_util.h"

namespace amrcast::render {
namespace {

// The bow shock for the adaptive form; a smaller random tree with its uniform mesh (65³) for
// the uniform form.
const std::string& bowShock() {
  static const std::string ds = test::makeDataset(synth::bowShock({}), "parallel-bow");
  return ds;
}
const std::string& smallTree() {
  static const std::string ds = [] {
    synth::RandomOptions o;
    o.seed = 8;
    o.levels = 4;
    o.rootBlocks = {2, 1, 1};
    return test::makeDataset(synth::randomTree(o), "parallel-uniform", true);
  }();
  return ds;
}
Form gForm = Form::kAdaptive;
const std::string& dataset() {
  return gForm == Form::kUniform ? smallTree() : bowShock();
}

const Camera* gCamera = nullptr;  // instead of camera()'s, when set

Camera camera() {
  if (gCamera) return *gCamera;
  return gForm == Form::kUniform ? Camera::frame({{-1, -0.5, -0.5}, {1, 0.5, 0.5}}, 40, 32)
                                 : Camera::frame({{-1, -1, -1}, {1, 1, 1}}, 40, 32);
}

const TransferFunction& tf() {
  static const TransferFunction bow = TransferFunction::preset("density", 0.225, 4.37);
  static const TransferFunction small({{1.0, {0.2f, 0.3f, 0.9f, 0.0f}},
                                       {2.0, {0.3f, 0.9f, 0.4f, 0.03f}},
                                       {3.0, {1.0f, 0.3f, 0.1f, 0.1f}}});
  return gForm == Form::kUniform ? small : bow;
}

// An opaque transfer function at the default early-termination threshold: most rays stop.
const TransferFunction& opaque() {
  static const TransferFunction t(
      {{0.225, {0.9f, 0.5f, 0.2f, 0.35f}}, {4.37, {0.2f, 0.4f, 1.0f, 0.9f}}});
  return t;
}
const TransferFunction* gTf = nullptr;  // instead of tf(), when set
double gEarlyTermination = 1;
Integration gIntegration = Integration::kPoint;
int gThreads = 1;  // each rank's
Subdomains gSubdomains = Subdomains::kBalanced;

const TransferFunction& sceneTf() {
  return gTf ? *gTf : tf();
}

Image serialImage(Form form, Sampling sampling, RenderStats* stats = nullptr) {
  gForm = form;
  LoadOptions lo;
  lo.form = form;
  Volume v = loadVolume(dataset(), "dens", lo, sceneTf(), camera(), nullptr);
  RenderOptions ro;
  ro.sampling = sampling;
  ro.earlyTermination = gEarlyTermination;
  ro.integration = gIntegration;
  return renderVolume(v, camera(), sceneTf(), ro, stats);
}

double alphaSum(const Image& img) {
  double s = 0;
  for (std::size_t i = 3; i < img.rgba.size(); i += 4) s += img.rgba[i];
  return s;
}

struct RunResult {
  Image image;
  std::vector<RankTimings> timings;
};

RunResult parallel(int P, Form form, Sampling sampling, const ParallelOptions& po,
                   Distribution d = Distribution::kRoundRobin) {
  gForm = form;
  RunResult run;
  run.timings.resize(static_cast<std::size_t>(P));
  runInProcess(P, [&](Communicator& comm) {
    LoadOptions lo;
    lo.form = form;
    lo.distribution = d;
    lo.subdomains = gSubdomains;
    RenderOptions ro;
    ro.sampling = sampling;
    ro.threads = gThreads;
    ro.earlyTermination = gEarlyTermination;
    ro.integration = gIntegration;
    Image img = renderParallel(comm, dataset(), "dens", lo, sceneTf(), camera(), ro, po,
                               &run.timings[comm.rank()]);
    if (comm.rank() == 0) run.image = std::move(img);
  });
  return run;
}

TEST(ParallelRender, UniformFormEveryCompositorEqualsSerial) {
  const Image serial = serialImage(Form::kUniform, Sampling::kUniform);
  ASSERT_GT(alphaSum(serial), 20.0) << "a scene worth compositing";
  for (Compositor c : {Compositor::kBinarySwap, Compositor::kRadixK, Compositor::kDirectSend}) {
    for (int P : {1, 2, 3, 4, 5, 8, 13}) {
      ParallelOptions po;
      po.compositor = c;
      RunResult r = parallel(P, Form::kUniform, Sampling::kUniform, po);
      EXPECT_LT(test::maxAbsDiff(r.image, serial), 1e-5) << "compositor " << int(c) << " P " << P;
    }
  }
}

TEST(ParallelRender, AdaptiveFormEveryDistributionAndPartitionEqualsSerial) {
  for (Sampling s : {Sampling::kAdaptive, Sampling::kUniform}) {
    const Image serial = serialImage(Form::kAdaptive, s);
    ASSERT_GT(alphaSum(serial), 20.0);
    for (Distribution d : {Distribution::kRoundRobin, Distribution::kMorton, Distribution::kCost}) {
      for (ImagePartition ip :
           {ImagePartition::kPixel, ImagePartition::kScanline, ImagePartition::kTile}) {
        for (int P : {1, 2, 3, 5, 8}) {
          ParallelOptions po;
          po.partition = ip;
          po.segmentBuffer = P == 3 ? 0 : 4096;
          RunResult r = parallel(P, Form::kAdaptive, s, po, d);
          EXPECT_LT(test::maxAbsDiff(r.image, serial), 1e-5)
              << "sampling " << int(s) << " distribution " << int(d) << " partition " << int(ip)
              << " P " << P;
        }
      }
    }
  }
}

// Early termination is defined once: a block's segment stops when its own opacity reaches the
// threshold, and a pixel takes no further segment once its composited opacity has. So the
// adaptive form gives the one-process image at default settings, with an opaque transfer
// function that stops most rays.
TEST(ParallelRender, AdaptiveFormWithEarlyTerminationEqualsSerial) {
  gTf = &opaque();
  gEarlyTermination = 1;
  RenderStats full, stopped;
  const Image all = serialImage(Form::kAdaptive, Sampling::kAdaptive, &full);
  gEarlyTermination = 0.99;  // the renderer's default
  const Image serial = serialImage(Form::kAdaptive, Sampling::kAdaptive, &stopped);
  int opaquePixels = 0;
  for (std::size_t i = 3; i < serial.rgba.size(); i += 4) opaquePixels += serial.rgba[i] >= 0.99f;
  EXPECT_GT(opaquePixels, 200) << "most of the 40x32 rays stop";
  EXPECT_LT(stopped.samples, full.samples * 3 / 4) << "early termination skips work";
  EXPECT_GT(test::maxAbsDiff(all, serial), 1e-4) << "and changes the image";
  for (Distribution d : {Distribution::kRoundRobin, Distribution::kMorton, Distribution::kCost}) {
    for (ImagePartition ip :
         {ImagePartition::kPixel, ImagePartition::kScanline, ImagePartition::kTile}) {
      for (int P = 1; P <= 8; ++P) {
        ParallelOptions po;
        po.partition = ip;
        RunResult r = parallel(P, Form::kAdaptive, Sampling::kAdaptive, po, d);
        EXPECT_LE(test::maxAbsDiff(r.image, serial), 1e-6)
            << "distribution " << int(d) << " partition " << int(ip) << " P " << P;
      }
    }
  }
  gTf = nullptr;
  gEarlyTermination = 1;
}

// Pre-integrated segments too: each block's chord is integrated on its own, entry to exit.
TEST(ParallelRender, AdaptiveFormPreintegratedEqualsSerial) {
  gTf = &opaque();
  gEarlyTermination = 0.99;
  gIntegration = Integration::kPreintegrated;
  RenderStats st;
  const Image serial = serialImage(Form::kAdaptive, Sampling::kAdaptive, &st);
  gIntegration = Integration::kPoint;
  const Image point = serialImage(Form::kAdaptive, Sampling::kAdaptive, &st);
  gIntegration = Integration::kPreintegrated;
  EXPECT_GT(test::maxAbsDiff(point, serial), 1e-4) << "pre-integration changes the image";
  for (ImagePartition ip : {ImagePartition::kPixel, ImagePartition::kTile}) {
    for (int P : {1, 3, 8}) {
      ParallelOptions po;
      po.partition = ip;
      RunResult r = parallel(P, Form::kAdaptive, Sampling::kAdaptive, po, Distribution::kCost);
      EXPECT_LE(test::maxAbsDiff(r.image, serial), 1e-6) << "partition " << int(ip) << " P " << P;
    }
  }
  gTf = nullptr;
  gEarlyTermination = 1;
  gIntegration = Integration::kPoint;
}

// The uniform form's subdomain images cannot know the opacity in front of them, so with early
// termination a ray may stop in one subdomain and not in another: the image then differs from
// the one-process image by at most 1 − threshold (docs/parallel.md).
// A transfer function that shows 15 of the small tree's 64 tiles, most of them on one side: the
// k-d subdomains balance the tiles shown, and the image does not change.
TEST(ParallelRender, UniformFormSubdomainsShareTheTilesShown) {
  const TransferFunction highValues(
      {{2.3, {0.2f, 0.3f, 0.9f, 0.0f}}, {3.0, {1.0f, 0.3f, 0.1f, 0.1f}}});
  gTf = &highValues;
  // At P = 2 the eye stands where the planes that equal cells and equal costs split at give
  // opposite visibility orders: the compositing must take the ranks' partition.
  gForm = Form::kUniform;
  LoadOptions lo;
  lo.form = Form::kUniform;
  lo.ranks = 2;
  const Volume v = loadVolume(dataset(), "dens", lo, highValues, camera(), nullptr);
  auto root = [](const KdPartition& kd) { return kd.nodes[static_cast<std::size_t>(kd.root)]; };
  const KdPartition::Node costs = root(v.partition);
  const KdPartition::Node cells = root(partitionLattice(v.partitionGrid, v.domain, 2));
  ASSERT_TRUE(costs.axis != cells.axis || costs.split != cells.split);
  Camera between = camera();
  between.lookAt = {0, 0, 0};
  between.eye = {0.4, 2.5, 0.3};
  if (costs.axis == cells.axis) {
    between.eye[costs.axis] = 0.5 * (costs.split + cells.split);
  } else {
    // Above the cost plane (rank 1 in front), below the cell plane (rank 0 in front).
    between.eye[costs.axis] = v.domain.hi[costs.axis] + 1.5;
    between.eye[cells.axis] = v.domain.lo[cells.axis] - 1.5;
  }
  between.fovDeg = 60;
  gCamera = &between;
  const Image serial = serialImage(Form::kUniform, Sampling::kUniform);
  ASSERT_GT(alphaSum(serial), 1.0);
  for (int P : {2, 4}) {
    for (Compositor c : {Compositor::kBinarySwap, Compositor::kDirectSend}) {
      ParallelOptions po;
      po.compositor = c;
      RunResult r = parallel(P, Form::kUniform, Sampling::kUniform, po);
      std::int64_t fewest = 1 << 30, most = 0, total = 0;
      for (const RankTimings& t : r.timings) {
        fewest = std::min(fewest, t.blocksHeld);
        most = std::max(most, t.blocksHeld);
        total += t.blocksHeld;
      }
      EXPECT_EQ(total, 15);
      EXPECT_LE(most - fewest, 1) << "P " << P;
      EXPECT_LT(test::maxAbsDiff(r.image, serial), 1e-5) << "compositor " << int(c) << " P " << P;
    }
  }
  // The paper's equal cells, asked for: one rank holds every tile shown.
  gSubdomains = Subdomains::kEqual;
  const RunResult equal = parallel(2, Form::kUniform, Sampling::kUniform, ParallelOptions{});
  gSubdomains = Subdomains::kBalanced;
  EXPECT_EQ(std::max(equal.timings[0].blocksHeld, equal.timings[1].blocksHeld), 15);
  EXPECT_LT(test::maxAbsDiff(equal.image, serial), 1e-5);
  gTf = nullptr;
  gCamera = nullptr;
}

TEST(ParallelRender, UniformFormWithEarlyTerminationStaysWithinTheBound) {
  gTf = &opaque();
  gEarlyTermination = 0.99;
  const Image serial = serialImage(Form::kUniform, Sampling::kUniform);
  int opaquePixels = 0;
  for (std::size_t i = 3; i < serial.rgba.size(); i += 4) opaquePixels += serial.rgba[i] >= 0.99f;
  EXPECT_GT(opaquePixels, 100);
  for (Compositor c : {Compositor::kBinarySwap, Compositor::kRadixK, Compositor::kDirectSend}) {
    for (int P : {2, 3, 4, 8}) {
      ParallelOptions po;
      po.compositor = c;
      RunResult r = parallel(P, Form::kUniform, Sampling::kUniform, po);
      EXPECT_LE(test::maxAbsDiff(r.image, serial), 1 - 0.99 + 1e-6)
          << "compositor " << int(c) << " P " << P;
    }
  }
  gTf = nullptr;
  gEarlyTermination = 1;
}

// A copy of the small tree whose uniform mesh is one dense brick, as caches were written before
// tiling (docs/formats.md); its tiles put back together.
std::string denseCopy() {
  namespace fs = std::filesystem;
  const fs::path to = fs::path(smallTree()).parent_path() / "parallel-uniform-dense";
  fs::remove_all(to);
  fs::copy(smallTree(), to, fs::copy_options::recursive);
  const std::string path = (to / "uniform-dens.q8").string();
  dataset::Q8Header h;
  std::vector<std::uint8_t> lattice;
  {
    const dataset::Q8File tiles(path);
    h = tiles.header();
    const Index3 t = h.blockCells, v = h.brickVerts;
    const Index3 n{h.rootBlocks.i * t.i + 1, h.rootBlocks.j * t.j + 1, h.rootBlocks.k * t.k + 1};
    lattice.resize(static_cast<std::size_t>(n.i * n.j * n.k));
    for (std::size_t b = 0; b < tiles.blocks().size(); ++b) {
      const Index3 c = tiles.blocks()[b].coord;
      for (std::int64_t k = 0; k < v.k; ++k)
        for (std::int64_t j = 0; j < v.j; ++j)
          for (std::int64_t i = 0; i < v.i; ++i)
            lattice[static_cast<std::size_t>(((c.k * t.k + k) * n.j + c.j * t.j + j) * n.i +
                                             c.i * t.i + i)] =
                tiles.brick(b)[(k * v.j + j) * v.i + i];
    }
    h.dense = true;
    h.brickVerts = n;
    h.blockCells = {n.i - 1, n.j - 1, n.k - 1};
    h.rootBlocks = {1, 1, 1};
  }
  dataset::writeQ8(path, h, {dataset::Q8Block{0, true, {0, 0, 0}, 0, 0}}, {lattice.data()});
  return to.string();
}

// A dense brick is split into subdomains of equal cells, whatever was asked, and the volume says
// so (the record takes it from there); it renders as the tiles do.
TEST(ParallelRender, ADenseUniformMeshIsSplitIntoEqualCells) {
  const std::string dense = denseCopy();
  gForm = Form::kUniform;
  LoadOptions lo;
  lo.form = Form::kUniform;
  lo.ranks = 2;
  lo.subdomains = Subdomains::kBalanced;
  EXPECT_EQ(loadVolume(smallTree(), "dens", lo, tf(), camera(), nullptr).subdomains,
            Subdomains::kBalanced);
  const Volume v = loadVolume(dense, "dens", lo, tf(), camera(), nullptr);
  EXPECT_EQ(v.subdomains, Subdomains::kEqual);
  const KdPartition::Node split = v.partition.nodes[static_cast<std::size_t>(v.partition.root)];
  EXPECT_EQ(split.axis, 0);  // the tree's 2 × 1 × 1 roots: halves at x = 0
  EXPECT_DOUBLE_EQ(split.split, 0.5 * (v.domain.lo.x + v.domain.hi.x));
  LoadOptions one;
  one.form = Form::kUniform;
  RenderOptions ro;
  ro.sampling = Sampling::kUniform;
  const Image tiled = renderVolume(loadVolume(smallTree(), "dens", one, tf(), camera(), nullptr),
                                   camera(), tf(), ro);
  const Image brick =
      renderVolume(loadVolume(dense, "dens", one, tf(), camera(), nullptr), camera(), tf(), ro);
  ASSERT_GT(alphaSum(tiled), 1.0);
  EXPECT_LT(test::maxAbsDiff(brick, tiled), 1e-6);
}

// The uniform form is split on its tiles (64 for this tree): more ranks than tiles are refused
// on every rank, rank 0 holding the reason, before anything is rendered.
TEST(ParallelRender, MoreRanksThanUniformTilesAreRefused) {
  gForm = Form::kUniform;
  std::vector<std::string> messages(65);
  runInProcess(65, [&](Communicator& comm) {
    LoadOptions lo;
    lo.form = Form::kUniform;
    try {
      loadShare(comm, dataset(), "dens", lo, tf(), {camera()}, nullptr);
    } catch (const std::exception& e) {
      messages[static_cast<std::size_t>(comm.rank())] = e.what();
    }
  });
  EXPECT_NE(messages[0].find("uniform-dens.q8: the uniform mesh has 64 tiles, fewer than the 65 "
                             "ranks"),
            std::string::npos)
      << messages[0];
  for (const std::string& m : messages) EXPECT_FALSE(m.empty()) << "every rank stops";
}

TEST(ParallelRender, EachRankReadsAboutItsShare) {
  for (Form form : {Form::kUniform, Form::kAdaptive}) {
    const int P = 4;
    ParallelOptions po;
    RunResult r = parallel(P, form, Sampling::kUniform, po);
    std::uint64_t total = 0, most = 0;
    for (const RankTimings& t : r.timings) {
      total += t.bytesRead;
      most = std::max(most, t.bytesRead);
    }
    const RunResult one = parallel(1, form, Sampling::kUniform, po);
    // The shares add up to about the whole (ghost layers for subdomains), and none is far above
    // 1/P.
    EXPECT_LT(static_cast<double>(total), 1.05 * one.timings[0].bytesRead);
    EXPECT_GT(static_cast<double>(total), 0.99 * one.timings[0].bytesRead);
    EXPECT_LT(static_cast<double>(most), 1.15 * one.timings[0].bytesRead / P)
        << "form " << int(form);
  }
}

TEST(ParallelRender, BufferingCutsTheMessageCount) {
  ParallelOptions naive, buffered;
  naive.segmentBuffer = 0;
  RunResult a = parallel(4, Form::kAdaptive, Sampling::kAdaptive, naive);
  RunResult b = parallel(4, Form::kAdaptive, Sampling::kAdaptive, buffered);
  std::uint64_t ma = 0, mb = 0;
  for (const RankTimings& t : a.timings) ma += t.comm.messagesSent;
  for (const RankTimings& t : b.timings) mb += t.comm.messagesSent;
  EXPECT_GT(ma, 10 * mb);
  EXPECT_LT(test::maxAbsDiff(a.image, b.image), 1e-6);
}

// The bow shock as one process loads it, and what casting one of its blocks alone gives (one
// thread, the scene's transfer function and early termination).
Volume sceneVolume() {
  LoadOptions lo;
  return loadVolume(dataset(), "dens", lo, sceneTf(), camera(), nullptr);
}
RenderStats castAlone(const Volume& v, int block) {
  RenderOptions ro;
  ro.sampling = Sampling::kAdaptive;
  ro.threads = 1;
  ro.earlyTermination = gEarlyTermination;
  RenderStats alone;
  castBlocks(
      v, {block}, camera(), sceneTf(), ro, [](const SegmentRecord*, std::size_t) {}, {}, &alone);
  return alone;
}

// The scaling model's calibration: each block a rank casts is listed once, with the samples and
// segments that casting that block alone gives (its tiles' shares summed), and the lists add up
// to the ranks' totals. Without early termination: with it, a rank casts nothing behind its own
// opaque pixels (the next test).
TEST(ParallelRender, EachBlocksCostIsThatOfCastingItAlone) {
  gEarlyTermination = 1;
  gTf = &opaque();
  const RunResult r = parallel(3, Form::kAdaptive, Sampling::kAdaptive, ParallelOptions{});
  const Volume v = sceneVolume();
  std::set<int> seen;
  std::uint64_t samples = 0, withSamples = 0;
  for (const RankTimings& t : r.timings) {
    std::uint64_t rankSamples = 0;
    for (const BlockCost& c : t.blockCosts) {
      EXPECT_TRUE(seen.insert(c.block).second) << "block " << c.block << " listed twice";
      const RenderStats alone = castAlone(v, c.block);
      EXPECT_EQ(c.samples, alone.samples) << "block " << c.block;
      EXPECT_EQ(c.segments, alone.segments) << "block " << c.block;
      rankSamples += c.samples;
      withSamples += c.samples > 0 ? 1 : 0;
    }
    EXPECT_EQ(rankSamples, t.samples) << "rank " << t.rank;
    samples += rankSamples;
  }
  EXPECT_GT(withSamples, 20u);
  EXPECT_GT(samples, 0u);
  // Ranks of several threads cast their tiles in parallel and hand on the same segments, in the
  // same order: the same image to the bit, and the same samples per block.
  gThreads = 3;
  const RunResult threaded = parallel(3, Form::kAdaptive, Sampling::kAdaptive, ParallelOptions{});
  gThreads = 1;
  EXPECT_EQ(test::maxAbsDiff(threaded.image, r.image), 0.0);
  for (int rank = 0; rank < 3; ++rank) {
    const auto& a = r.timings[rank].blockCosts;
    const auto& b = threaded.timings[rank].blockCosts;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].block, b[i].block);
      EXPECT_EQ(a[i].samples, b[i].samples);
      EXPECT_EQ(a[i].segments, b[i].segments);
    }
  }
  gTf = nullptr;
  gEarlyTermination = 1;
}

// With early termination a rank takes no segment for a pixel its own segments have made opaque
// (the owner would drop it): one rank does the one-process renderer's work, and three ranks do
// far less than their blocks cast alone, each block no more than alone; the image is the serial
// one (AdaptiveFormWithEarlyTerminationEqualsSerial).
TEST(ParallelRender, ARankCastsNothingBehindItsOwnOpaquePixels) {
  gTf = &opaque();
  gEarlyTermination = 0.99;
  RenderStats serial;
  const Image expected = serialImage(Form::kAdaptive, Sampling::kAdaptive, &serial);
  const RunResult one = parallel(1, Form::kAdaptive, Sampling::kAdaptive, ParallelOptions{});
  // Pixels whose opacity lands within kOwnOpacityMargin above the threshold may take one more.
  EXPECT_GE(one.timings[0].samples, serial.samples);
  EXPECT_LE(static_cast<double>(one.timings[0].samples), 1.01 * serial.samples);
  EXPECT_LE(test::maxAbsDiff(one.image, expected), 1e-6);
  const RunResult r =
      parallel(3, Form::kAdaptive, Sampling::kAdaptive, ParallelOptions{}, Distribution::kMorton);
  EXPECT_LE(test::maxAbsDiff(r.image, expected), 1e-6);
  const Volume v = sceneVolume();
  std::uint64_t cast = 0, alone = 0;
  for (const RankTimings& t : r.timings) {
    for (const BlockCost& c : t.blockCosts) {
      const RenderStats a = castAlone(v, c.block);
      EXPECT_LE(c.samples, a.samples) << "block " << c.block;
      cast += c.samples, alone += a.samples;
    }
  }
  EXPECT_LT(cast, alone * 3 / 4) << "the ranks skip what lies behind their own opaque pixels";
  gTf = nullptr;
  gEarlyTermination = 1;
}

}  // namespace
}  // namespace amrcast::render
