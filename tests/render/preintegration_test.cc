// Pre-integration: the table's limits and extremes, and exact answers through the renderer (a
// linear ramp through a linear transfer function, in closed form, at any step).
#include "render/preintegration.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace amrcast::render
