// Pre-integration: the table's limits and extremes, and exact answers through the renderer (a
// linear ramp through a linear transfer function, in closed form, at any step).
#include "render/preintegration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "render/q8_kernel.h"
#include "synth/datasets.h"
#include "synth/tree_builder.h"
#include "tests/render/render_test_util.h"

namespace amrcast::render {
namespace {

using Pos = Preintegration::Pos;

SegmentAccum one(const Preintegration& p, double xa, double xb, double length) {
  SegmentAccum s;
  p.addInterval(p.locate(xa), p.locate(xb), length, &s);
  return s;
}

bool finite(const SegmentAccum& s) {
  return std::isfinite(s.r) && std::isfinite(s.g) && std::isfinite(s.b) && std::isfinite(s.a) &&
         std::isfinite(s.t) && s.a >= 0 && s.a <= 1 && s.t >= 0 && s.t <= 1;
}

// A ramp of opacity 0.01 → 0.3 over [0, 1].
TransferFunction ramp() {
  return TransferFunction({{0, {0.2f, 0.5f, 1, 0.01f}}, {1, {0.9f, 0.5f, 0.1f, 0.3f}}});
}

TEST(Preintegration, EqualAndNearlyEqualEndsUseTheLimit) {
  const Preintegration p = Preintegration::forFloat(ramp(), 0, 1);
  for (double x : {0.0, 0.25, 0.5, 0.999, 1.0}) {
    const double a = ramp().evaluateAt(x).a;
    for (double len : {1e-6, 0.5, 1.0, 7.0}) {
      const SegmentAccum s = one(p, x, x, len);
      ASSERT_TRUE(finite(s));
      EXPECT_NEAR(s.a, 1 - std::pow(1 - a, len), 1e-9) << x << " " << len;
      // Ends 1e-13 apart, on either side of a node too: the same within rounding, no 0/0.
      for (double d : {1e-13, -1e-13, 1e-9}) {
        const SegmentAccum n = one(p, x, std::min(1.0, std::max(0.0, x + d)), len);
        ASSERT_TRUE(finite(n));
        EXPECT_NEAR(n.a, s.a, 1e-9) << x << " " << d;
      }
    }
  }
  // Exactly on a node boundary, from both sides.
  const double node = 1.0 / 4096 * 100;
  EXPECT_NEAR(one(p, node - 1e-15, node + 1e-15, 1).a, one(p, node, node, 1).a, 1e-12);
}

// The table's model exactly, on a coarse table: τ = −ln(1 − a) at the nodes and linear between
// them, integrated here independently (midpoint rule, 10⁶ steps) over partial and whole cells.
TEST(Preintegration, IntervalsIntegrateTheTablesModelExactly) {
  const std::vector<Rgba> nodes = {
      {1, 1, 1, 0.1f}, {1, 1, 1, 0.6f}, {1, 1, 1, 0.2f}, {1, 1, 1, 0.9f}, {1, 1, 1, 0.05f}};
  const Preintegration p(0, 4, nodes, std::vector<Rgba>(4));
  auto tau = [&](double x) {
    const int c = std::min(static_cast<int>(x), 3);
    const double f = x - c, t0 = -std::log1p(-nodes[c].a), t1 = -std::log1p(-nodes[c + 1].a);
    return t0 + f * (t1 - t0);
  };
  for (auto [xa, xb] : {std::pair{0.3, 2.6}, std::pair{3.9, 0.05}, std::pair{1.2, 1.7},
                        std::pair{0.5, 1.5}, std::pair{2.0, 3.0}}) {
    const int n = 1000000;
    double integral = 0;
    for (int i = 0; i < n; ++i) integral += tau(xa + (xb - xa) * (i + 0.5) / n);
    const double expected = 1 - std::exp(-0.7 * integral / n);  // 0.7 reference lengths
    EXPECT_NEAR(one(p, xa, xb, 0.7).a, expected, 1e-7) << xa << " " << xb;
  }
}

TEST(Preintegration, TablesStayFiniteAndMonotoneForTwoAndTenThousandPoints) {
  std::vector<ControlPoint> many;
  for (int i = 0; i < 10000; ++i) {
    const float a = (i % 7 == 0) ? 1.0f : static_cast<float>((i * 37 % 101) / 100.0);
    many.push_back({i * 1e-4, {0.5f, 0.1f, static_cast<float>(i % 3) / 2, a}});
  }
  for (const TransferFunction& tf : {ramp(), TransferFunction(many)}) {
    const Preintegration p = Preintegration::forFloat(tf, 0, 1);
    double last = -1;
    for (int i = 0; i <= 20000; ++i) {
      const double T = p.runningExtinction(p.locate(i / 20000.0));
      ASSERT_TRUE(std::isfinite(T));
      ASSERT_GE(T, last) << i;
      last = T;
    }
    for (double len : {1e-6, 1e-3, 1.0, 1e3}) {
      for (int i = 0; i < 200; ++i) {
        const SegmentAccum s = one(p, i / 200.0, (i * 7 % 200) / 200.0, len);
        ASSERT_TRUE(finite(s)) << i << " " << len;
      }
    }
  }
}

TEST(Preintegration, LongerIntervalsAreNeverMoreTransparent) {
  const Preintegration p = Preintegration::forFloat(ramp(), 0, 1);
  double last = 0;
  for (double len = 1e-6; len <= 1e3; len *= 1.5) {
    const SegmentAccum s = one(p, 0.1, 0.8, len);
    ASSERT_TRUE(finite(s));
    EXPECT_GE(s.a, last);
    last = s.a;
  }
  EXPECT_EQ(last, 1.0);
}

TEST(Preintegration, AnIntervalThatReachesOpacityOneEndsTheRayThere) {
  // Transparent below 0.5, opaque red above: a step.
  const TransferFunction tf(
      {{0, {0, 1, 0, 0}}, {0.5, {0, 1, 0, 0}}, {0.5, {1, 0, 0, 1}}, {1, {1, 0, 0, 1}}});
  for (const Preintegration& p :
       {Preintegration::forFloat(tf, 0, 1),
        Preintegration::forQ8(
            tableFor(tf, dataset::Quantizer::make(dataset::Mapping::kLinear, 0, 1, 0)))}) {
    const double hi = p.x1();
    for (auto [a, b] : {std::pair{0.1, 0.9}, std::pair{0.9, 0.1}, std::pair{0.7, 0.7}}) {
      const SegmentAccum s = one(p, a * hi, b * hi, 1e-6);
      ASSERT_TRUE(finite(s));
      EXPECT_EQ(s.a, 1.0);
      EXPECT_EQ(s.t, 0.0);
      EXPECT_NEAR(s.r, 1.0, 1e-6) << a << " " << b;
      EXPECT_NEAR(s.g, 0.0, 1e-6);  // the 8-bit table ramps up between entries 127 and 128
    }
    // Below the step nothing is seen.
    EXPECT_EQ(one(p, 0.1 * hi, 0.3 * hi, 1e3).a, 0.0);
  }
  // Opacity 1 at a single control point between nodes still makes its cell opaque.
  const TransferFunction peak({{0, {1, 1, 1, 0}}, {0.50001, {1, 1, 1, 1}}, {1, {1, 1, 1, 0}}});
  const Preintegration pp = Preintegration::forFloat(peak, 0, 1, 16);
  EXPECT_EQ(one(pp, 0.2, 0.8, 1e-9).a, 1.0);
}

// The AVX2 kernel's batch of intervals against addInterval one at a time: ends equal, nearly
// equal, on nodes and anywhere, lengths from 0 to 1e3 reference lengths (and the lengths ≤ 0 and
// NaN that addInterval ignores), tables with and without
// opaque cells, with and without early termination. Only rounding may differ.
TEST(Preintegration, BatchesOfIntervalsMatchOneAtATime) {
  if (!q8KernelSimd()) GTEST_SKIP() << "no AVX2 on this CPU";
  const TransferFunction step(
      {{0, {0, 1, 0, 0}}, {0.5, {0, 1, 0, 0.2f}}, {0.5, {1, 0, 0, 1}}, {1, {1, 0, 0, 1}}});
  const Preintegration tables[] = {
      Preintegration::forFloat(ramp(), 0, 1), Preintegration::forFloat(step, 0, 1),
      Preintegration::forQ8(
          tableFor(TransferFunction::preset("density", 0, 1),
                   dataset::Quantizer::make(dataset::Mapping::kLinear, 0, 1, 0)))};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  int opaqueSeen = 0, stoppedEarly = 0;
  for (const Preintegration& p : tables) {
    const double hi = p.x1();
    for (int trial = 0; trial < 3000; ++trial) {
      const int n = 1 + trial % 8;
      Pos pos[9];
      double length[8];
      double x = u(rng) * hi;
      pos[0] = p.locate(x);
      for (int l = 0; l < n; ++l) {
        const int kind = static_cast<int>(rng() % 5);
        x = kind == 0   ? x
            : kind == 1 ? std::min(hi, x + 1e-13)
            : kind == 2 ? std::round(u(rng) * p.cells()) * hi / p.cells()
                        : u(rng) * hi;
        pos[l + 1] = p.locate(x);
        // Lengths ≤ 0 and NaN (which no caller passes) add nothing in both.
        const int lk = static_cast<int>(rng() % 8);
        length[l] = lk == 0   ? 0
                    : lk == 1 ? 1e-6
                    : lk == 2 ? 1e3
                    : lk == 3 ? -1
                    : lk == 4 ? std::nan("")
                              : u(rng) * 2;
      }
      for (double stopT : {-1.0, 0.5}) {
        SegmentAccum one, batch;
        int taken = 0;
        for (int l = 0; l < n; ++l) {
          p.addInterval(pos[l], pos[l + 1], length[l], &one);
          ++taken;
          if (one.t <= stopT) break;
        }
        const int batchTaken = p.addIntervalsAvx2(pos, length, n, stopT, &batch);
        ASSERT_EQ(batchTaken, taken) << trial;
        stoppedEarly += taken < n ? 1 : 0;
        // t = 0 exactly: an opaque cell (α = 1), not a long interval, where none is 1e3 long
        // (a depth ≤ 2 · 16.6 leaves exp(−depth) far above the rounding of 1 − α).
        const bool longOne = std::find(length, length + n, 1e3) != length + n;
        opaqueSeen += one.t == 0 && !longOne ? 1 : 0;
        for (auto [a, b] :
             {std::pair{one.r, batch.r}, std::pair{one.g, batch.g}, std::pair{one.b, batch.b},
              std::pair{one.a, batch.a}, std::pair{one.t, batch.t}})
          ASSERT_NEAR(a, b, 1e-13 + 1e-12 * std::fabs(a)) << trial << " " << n;
      }
    }
  }
  EXPECT_GT(opaqueSeen, 100);
  EXPECT_GT(stoppedEarly, 100);
}

TEST(Preintegration, LogScaleOverThirtyDecadesEachWay) {
  const TransferFunction tf({{-30, {1, 1, 1, 0}}, {30, {1, 1, 1, 0.5f}}}, ValueScale::kLog);
  const Preintegration p = Preintegration::forFloat(tf, 1e-30, 1e30);
  EXPECT_DOUBLE_EQ(p.x0(), -30);
  EXPECT_DOUBLE_EQ(p.x1(), 30);
  for (double v : {1e-30, 1e-10, 1.0, 1e29, 1e30}) {
    const SegmentAccum s = one(p, tf.toScale(v), tf.toScale(v), 1);
    ASSERT_TRUE(finite(s));
    EXPECT_NEAR(s.a, tf.evaluate(v).a, 1e-6) << v;
  }
}

// The closed form of a ray along a field linear in z, through a transfer function whose opacity
// is linear in the value: optical depth L/Δx ∫ −ln(1 − a(x)) dx, with ∫ −ln u = u − u ln u.
TEST(Preintegration, LinearRampThroughLinearTransferFunctionMatchesTheClosedForm) {
  Hierarchy h = synth::makeRoots(3, {{-1, -1, -1}, {1, 1, 1}}, {2, 2, 2}, {8, 8, 8});
  synth::addField(h, "dens", [](Vec3 p) { return p.z; });
  const std::string ds = test::makeDataset(h, "ramp-z");
  const double a0 = 0.01, a1 = 0.3, ref = 0.25;
  const TransferFunction tf(
      {{-1, {1, 1, 1, static_cast<float>(a0)}}, {1, {1, 1, 1, static_cast<float>(a1)}}});
  const double fa0 = static_cast<float>(a0), fa1 = static_cast<float>(a1);
  auto F = [](double u) { return u - u * std::log(u); };
  // u = 1 − a runs from 1 − a0 to 1 − a1 while x runs over [−1, 1] (Δx = 2).
  const double meanTau = (F(1 - fa1) - F(1 - fa0)) / (fa0 - fa1);
  const double expected = 1 - std::exp(-(2.0 / ref) * meanTau);
  const Camera cam = test::orthoAlongZ(h.domain, 8);
  for (Sampling s : {Sampling::kAdaptive, Sampling::kUniform}) {
    for (double f : {0.3, 1.0, 4.0, 32.0}) {
      test::Scene sc;
      sc.load.data = DataKind::kFloat;
      sc.render.sampling = s;
      sc.render.stepFactor = f;
      sc.render.integration = Integration::kPreintegrated;
      sc.render.referenceLength = ref;
      sc.render.earlyTermination = 1;
      const Image img = test::renderDataset(ds, "dens", cam, tf, sc);
      EXPECT_NEAR(img.pixel(3, 4)[3], expected, 1e-5) << int(s) << " " << f;
      EXPECT_NEAR(img.pixel(3, 4)[0], expected, 1e-5) << int(s) << " " << f;
    }
  }
}

// The distance between a ray (o + t d, t ≥ 0, |d| = 1) and the segment [a, b].
double raySegmentDistance(Vec3 o, Vec3 d, Vec3 a, Vec3 b) {
  const Vec3 u = b - a, w = a - o;
  const double uu = u.x * u.x + u.y * u.y + u.z * u.z, ud = u.x * d.x + u.y * d.y + u.z * d.z;
  const double wd = w.x * d.x + w.y * d.y + w.z * d.z, wu = w.x * u.x + w.y * u.y + w.z * u.z;
  const double den = uu - ud * ud;                    // |d| = 1
  double s = den > 1e-12 ? (ud * wd - wu) / den : 0;  // along the segment
  s = std::min(1.0, std::max(0.0, s));
  const Vec3 p = a + u * s;
  const double t = std::max(0.0, (p.x - o.x) * d.x + (p.y - o.y) * d.y + (p.z - o.z) * d.z);
  const Vec3 q = o + d * t, e = p - q;
  return std::sqrt(e.x * e.x + e.y * e.y + e.z * e.z);
}

// Which pixels' rays pass within half a cell (of that block's level) of an edge of a sampled
// block, anywhere along the ray, hidden or not.
std::vector<bool> nearBlockEdges(const Volume& v, const Camera& cam) {
  std::vector<bool> near(static_cast<std::size_t>(cam.width) * cam.height, false);
  const RayGenerator rays(cam);
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      Vec3 o, d;
      rays.ray(x, y, &o, &d);
      const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      d = d * (1 / n);
      bool hit = false;
      for (const VolumeBlock& b : v.blocks) {
        if (!b.sampled || hit) continue;
        const double r = 0.5 * std::min({b.cell.x, b.cell.y, b.cell.z});
        for (int axis = 0; axis < 3 && !hit; ++axis) {
          for (int corner = 0; corner < 4 && !hit; ++corner) {
            Vec3 a = b.box.lo;
            const int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
            if (corner & 1) a[o1] = b.box.hi[o1];
            if (corner & 2) a[o2] = b.box.hi[o2];
            Vec3 e = a;
            e[axis] = b.box.hi[axis];
            hit = raySegmentDistance(o, d, a, e) < r;
          }
        }
      }
      near[static_cast<std::size_t>(y) * cam.width + x] = hit;
    }
  }
  return near;
}

double percentile99(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
}

// No seams: against the reference, the pixels whose rays pass near a block edge are not worse
// than the others (99th percentile within 1.5×) under pre-integration. Point sampling's end
// samples stand for up to 1.5 steps of a short chord, and show the edges.
TEST(Preintegration, BlockEdgesLeaveNoSeams) {
  synth::RandomOptions ro;
  // Blocks of 16³ cells, so that about half the rays pass near no edge.
  ro.seed = 7, ro.levels = 4, ro.maxBlocks = 100, ro.blockCells = {16, 16, 16};
  const std::string ds = test::makeDataset(synth::randomTree(ro), "seams-random");
  const Volume all = loadVolume(ds, "dens", {}, TransferFunction(), Camera(), nullptr);
  const TransferFunction tf =
      TransferFunction::preset("density", all.quantizer.min, all.quantizer.max);
  Camera cam = Camera::frame(all.domain, 96, 96);
  cam.eye = {1.7, 1.1, 2.3};
  cam.lookAt = {0, 0, 0};
  test::Scene rs;
  rs.load.data = DataKind::kFloat;
  rs.render.sampling = Sampling::kUniform;
  rs.render.stepFactor = 0.1;
  rs.render.earlyTermination = 1;
  const Image ref = test::renderDataset(ds, "dens", cam, tf, rs);
  const std::vector<bool> near = nearBlockEdges(all, cam);
  double ratio[2];
  for (Integration in : {Integration::kPoint, Integration::kPreintegrated}) {
    test::Scene s;
    s.render.integration = in;
    s.render.stepFactor = 2;
    const Image img = test::renderDataset(ds, "dens", cam, tf, s);
    std::vector<double> edge, rest;
    for (std::size_t p = 0; p < near.size(); ++p) {
      double e = 0;
      for (int c = 0; c < 4; ++c)
        e = std::max(e, std::fabs(double(img.rgba[4 * p + c]) - ref.rgba[4 * p + c]));
      if (ref.rgba[4 * p + 3] > 0) (near[p] ? edge : rest).push_back(e);
    }
    ASSERT_GT(edge.size(), 200u);
    ASSERT_GT(rest.size(), 200u);
    ratio[in == Integration::kPreintegrated] = percentile99(edge) / percentile99(rest);
    std::printf(
        "%s: 99th percentile near edges %.4g (%zu pixels), elsewhere %.4g (%zu), ratio %.2f\n",
        toString(in), percentile99(edge), edge.size(), percentile99(rest), rest.size(),
        ratio[in == Integration::kPreintegrated]);
  }
  EXPECT_LE(ratio[1], 1.5);
}

}  // namespace
}  // namespace amrcast::render
