// --target-psnr: the setting the probes choose reaches the target on small images, for three
// targets, two views and three datasets, and on a sharp transfer function; the error estimate
// extrapolates as far as the probes' differences line up; a target beyond reach is refused with
// what is reachable.
#include "render/target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "render/colormap.h"
#include "synth/datasets.h"
#include "tests/render/render_test_util.h"

namespace amrcast::render {
namespace {

// The reference renderer's settings (amrcast-render --reference).
Image reference(const std::string& ds, const Camera& cam, const TransferFunction& tf,
                double stepFactor = 0.1) {
  test::Scene s;
  s.load.data = DataKind::kFloat;
  s.render.sampling = Sampling::kUniform;
  s.render.stepFactor = stepFactor;
  s.render.earlyTermination = 1;
  return test::renderDataset(ds, "dens", cam, tf, s);
}

// The two views the target tests probe: a perspective one and an orthographic one.
std::vector<Camera> targetViews(const Box3& domain) {
  Camera persp = Camera::frame(domain, 96, 80);
  persp.eye = {2.2, 2.0, 4.2};
  persp.lookAt = {-0.1, 0, 0};
  Camera ortho = test::orthoAlongZ(domain, 88);
  ortho.eye = {1.5, -2.5, 3.0};
  return {persp, ortho};
}

// Asks for `target` dB on this view and checks that the chosen setting, rendered, reaches
// target − 1 dB against `ref`.
void expectTargetReached(const std::string& ds, const Camera& cam, const TransferFunction& tf,
                         const Image& ref, double target) {
  const TargetChoice c = chooseForTarget(ds, "dens", {}, tf, cam, {}, target);
  test::Scene s;
  s.load.data = c.data;
  s.render.sampling = c.sampling;
  s.render.stepFactor = c.stepFactor;
  s.render.integration = c.integration;
  s.render.earlyTermination = c.earlyTermination;
  const double achieved = compareImages(ref, test::renderDataset(ds, "dens", cam, tf, s)).psnr;
  EXPECT_GE(achieved, target - 1) << ds << " target " << target << ": " << c.describe()
                                  << ", predicted " << c.predictedPsnr;
}

// The cost model keeps what does not grow with the samples: a coarse pre-integrated setting
// with few samples but costly segments must not look cheaper than it is.
TEST(TargetPsnr, TheCostModelKeepsTheFixedCostOfRaysAndSegments) {
  // 2 ms that do not grow with the samples, then 10 ns per sample.
  const std::vector<ProbeCost> line = {{1e5, 3e-3}, {2e5, 4e-3}, {4e5, 6e-3}};
  EXPECT_NEAR(probeSecondsFor(line, 0), 2e-3, 1e-12);
  EXPECT_NEAR(probeSecondsFor(line, 1e6), 12e-3, 1e-12);
  // Times that do not rise with the samples: their mean.
  EXPECT_NEAR(probeSecondsFor({{1e5, 3e-3}, {2e5, 2e-3}}, 5e5), 2.5e-3, 1e-12);
  EXPECT_EQ(probeSecondsFor({}, 1e5), 0);
  // A line that would go below zero at no samples keeps a zero intercept, not a negative one.
  EXPECT_NEAR(probeSecondsFor({{1e5, 1e-3}, {2e5, 3e-3}}, 0), 0, 1e-15);
}

// The error left at step s, extrapolated pixel by pixel from the probes at s, s/2 and s/4: the
// whole geometric series where the halvings' differences point the same way, less where they
// are uncorrelated. Values are exact in float (multiples of 1/1024).
TEST(TargetPsnr, TheExtrapolatedErrorFollowsHowTheDifferencesLineUp) {
  // One pixel, every channel: c = 0, b = 1/1024, a = b + 2/1024. Shrink r = 2, g = 2: the
  // converged value is c − (b − c) = −1/1024, and a is 4/1024 from it.
  Image a(1, 1), b(1, 1), c(1, 1);
  for (int ch = 0; ch < 4; ++ch) b.rgba[ch] = 1.0f / 1024, a.rgba[ch] = 3.0f / 1024;
  EXPECT_NEAR(extrapolatedError(a, b, c, 2), 4.0 / 1024, 1e-15);
  // Two pixels, channel 0: the first halving changes only pixel 0 (by 2/1024), the second only
  // pixel 1 (by 1/1024). r = 2 again, but the error is sqrt((2² + 2²·1²) / 8) / 1024, not the
  // aligned sum.
  Image a2(2, 1), b2(2, 1), c2(2, 1);
  a2.rgba[0] = 2.0f / 1024;
  c2.rgba[4] = -1.0f / 1024;
  EXPECT_NEAR(extrapolatedError(a2, b2, c2, 2), std::sqrt(8.0 / 8) / 1024, 1e-15);
  EXPECT_EQ(extrapolatedError(Image(), Image(), Image(), 2), 0);
}

// The gain follows the correlation of successive differences: Richardson's where they line up,
// 1 (a − c) where they do not, linear in between.
TEST(TargetPsnr, TheExtrapolationGainFollowsTheDifferencesCorrelation) {
  EXPECT_DOUBLE_EQ(extrapolationGain(2, 1), 2);
  EXPECT_DOUBLE_EQ(extrapolationGain(3, 1), 1.5);
  EXPECT_DOUBLE_EQ(extrapolationGain(2, 0.5), 1.5);
  EXPECT_DOUBLE_EQ(extrapolationGain(2, 0), 1);
  EXPECT_DOUBLE_EQ(extrapolationGain(2, -0.4), 1);
  // Probes a, b, c whose errors against the truth x are e, e / r, e / r² pixel by pixel: the
  // differences line up (ρ = 1), and the gain gives the true error exactly; a − c alone would
  // give 1 − 1 / r² of it.
  std::mt19937 gen(7);
  auto uniform = [&] { return static_cast<double>(gen()) / std::mt19937::max() * 2 - 1; };
  const int n = 64;
  Image x(n, n), a(n, n), b(n, n), c(n, n);
  for (std::size_t i = 0; i < x.rgba.size(); ++i) {
    x.rgba[i] = 0.5f;
    const double e = uniform() / 16;
    a.rgba[i] = static_cast<float>(0.5 + e), b.rgba[i] = static_cast<float>(0.5 + e / 2);
    c.rgba[i] = static_cast<float>(0.5 + e / 4);
  }
  auto rms = [](const Image& p, const Image& q) {
    double s = 0;
    for (std::size_t i = 0; i < p.rgba.size(); ++i) {
      const double d = static_cast<double>(p.rgba[i]) - q.rgba[i];
      s += d * d;
    }
    return std::sqrt(s / static_cast<double>(p.rgba.size()));
  };
  EXPECT_NEAR(differenceCorrelation(a, b, c), 1, 1e-6);
  double r = rms(a, b) / rms(b, c);
  EXPECT_NEAR(extrapolatedError(a, b, c, extrapolationGain(r, differenceCorrelation(a, b, c))),
              rms(a, x), 1e-6);
  // Errors that move with the step, independent from one probe to the next (RMS in the ratio 1 :
  // 1 / 1.7 : 1 / 1.7², as a sharp transfer function's rings move): the differences do not line
  // up, and the gain gives a − c, within 10% of the true error. Richardson's gain alone would
  // extrapolate them as a bias, to about 1.5 × the true error.
  for (std::size_t i = 0; i < x.rgba.size(); ++i) {
    a.rgba[i] = static_cast<float>(0.5 + uniform() / 16);
    b.rgba[i] = static_cast<float>(0.5 + uniform() / (16 * 1.7));
    c.rgba[i] = static_cast<float>(0.5 + uniform() / (16 * 1.7 * 1.7));
  }
  r = rms(a, b) / rms(b, c);
  EXPECT_NEAR(r, 1.7, 0.1);
  const double truth = rms(a, x);
  const double e = extrapolatedError(a, b, c, extrapolationGain(r, differenceCorrelation(a, b, c)));
  EXPECT_NEAR(e / truth, 1, 0.1);
  EXPECT_GT(extrapolatedError(a, b, c, r / (r - 1)) / truth, 1.4);
}

// Of the settings that meet the target, the fastest predicted; pre-integration never where point
// sampling meets it at the same step or a coarser one, however close the predicted times.
TEST(TargetPsnr, PreintegrationIsNotChosenWherePointSamplingMeetsTheTargetAtItsStep) {
  auto choice = [](Integration m, double step, double seconds) {
    TargetChoice c;
    c.integration = m;
    c.stepFactor = step;
    c.predictedSeconds = seconds;
    return c;
  };
  const TargetChoice point2 = choice(Integration::kPoint, 2, 0.020);
  const TargetChoice pre2 = choice(Integration::kPreintegrated, 2, 0.019);  // timing noise
  const TargetChoice point1 = choice(Integration::kPoint, 1, 0.030);
  const TargetChoice pre4 = choice(Integration::kPreintegrated, 4, 0.025);
  EXPECT_EQ(fastestOf({pre2, point2}).integration, Integration::kPoint);
  EXPECT_EQ(fastestOf({pre2, point2}).stepFactor, 2);
  // Point sampling only at a finer step: the pre-integrated setting may be faster.
  EXPECT_EQ(fastestOf({point1, pre2}).integration, Integration::kPreintegrated);
  EXPECT_EQ(fastestOf({point1, pre4}).stepFactor, 4);
  // Otherwise the least predicted time.
  EXPECT_EQ(fastestOf({point1, point2}).stepFactor, 2);
  TargetChoice floatPoint = point2;
  floatPoint.data = DataKind::kFloat;
  EXPECT_EQ(fastestOf({floatPoint, pre2}).integration, Integration::kPreintegrated)
      << "point sampling on other data does not rule it out";
}

TEST(TargetPsnr, TheChosenSettingReachesTheTarget) {
  synth::RandomOptions r1, r2;
  r1.seed = 3, r1.levels = 4, r1.maxBlocks = 200;
  r2.seed = 11, r2.levels = 5, r2.maxBlocks = 300;
  const std::vector<std::string> datasets = {test::makeDataset(synth::bowShock({}), "target-bow"),
                                             test::makeDataset(synth::randomTree(r1), "target-r1"),
                                             test::makeDataset(synth::randomTree(r2), "target-r2")};
  for (const std::string& ds : datasets) {
    const Volume probe = loadVolume(ds, "dens", {}, TransferFunction(), Camera(), nullptr);
    const TransferFunction tf =
        TransferFunction::preset("density", probe.quantizer.min, probe.quantizer.max);
    for (const Camera& cam : targetViews(probe.domain)) {
      const Image ref = reference(ds, cam, tf);
      for (double target : {40.0, 50.0, 60.0}) expectTargetReached(ds, cam, tf, ref, target);
    }
  }
}

// On a sharp transfer function (two opacity peaks 2% of the range wide, as docs/results.md sweeps
// it), where the probes' errors move with the step instead of shrinking in place and the gain
// is nearer 1 than Richardson's, the chosen setting still reaches the target.
TEST(TargetPsnr, OnASharpTransferFunctionTheChosenSettingReachesTheTarget) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "target-sharp");
  const Volume probe = loadVolume(ds, "dens", {}, TransferFunction(), Camera(), nullptr);
  TransferFunctionSpec spec;
  spec.cmap = "viridis";
  spec.opacity = "peaks:1.5,3.0";
  const TransferFunction tf =
      buildTransferFunction(spec, "dens", probe.quantizer.min, probe.quantizer.max);
  for (const Camera& cam : targetViews(probe.domain)) {
    const Image ref = reference(ds, cam, tf, 0.05);
    for (double target : {30.0, 35.0, 40.0}) expectTargetReached(ds, cam, tf, ref, target);
  }
}

// With `probed`, the choice hands over the volume of the data it chose, loaded as the render
// loads it (for every view of the job, though only the first is probed): rendering it gives the
// image a fresh load gives, for a q8 choice and for a float one.
TEST(TargetPsnr, TheProbedVolumeIsTheOneTheRenderWouldLoad) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "target-probed");
  const Volume v = loadVolume(ds, "dens", {}, TransferFunction(), Camera(), nullptr);
  const TransferFunction tf = TransferFunction::preset("density", v.quantizer.min, v.quantizer.max);
  const Camera whole = Camera::frame(v.domain, 64, 64);
  Camera close = whole;  // sees a part of the domain: its load alone culls blocks
  close.eye = {0.9, 0.6, 1.5}, close.lookAt = {-0.4, 0, 0}, close.fovDeg = 20;
  const std::vector<Camera> views = {close, whole};
  LoadStats closeOnly;
  loadVolume(ds, "dens", {}, tf, close, &closeOnly);
  std::vector<DataKind> chosen;
  for (double target : {45.0, 72.0}) {
    ProbedVolume probed;
    const TargetChoice c = chooseForTarget(ds, "dens", {}, tf, views, {}, target, &probed);
    chosen.push_back(c.data);
    ASSERT_TRUE(probed.volume) << target;
    LoadOptions lo;
    lo.data = c.data;
    LoadStats freshStats;
    const Volume fresh = loadVolume(ds, "dens", lo, tf, views, &freshStats);
    EXPECT_EQ(probed.stats.loaded, freshStats.loaded) << target;
    EXPECT_LT(closeOnly.loaded, freshStats.loaded) << "the first view's load alone holds less";
    EXPECT_EQ(c.loadSeconds, probed.stats.seconds);
    RenderOptions o;
    o.sampling = c.sampling, o.stepFactor = c.stepFactor, o.integration = c.integration;
    o.earlyTermination = c.earlyTermination;
    for (const Camera& cam : views) {
      EXPECT_EQ(renderVolume(*probed.volume, cam, tf, o).rgba, renderVolume(fresh, cam, tf, o).rgba)
          << target << " " << toString(c.integration) << " step " << c.stepFactor;
    }
  }
  EXPECT_EQ(chosen, (std::vector<DataKind>{DataKind::kQ8, DataKind::kFloat}))
      << "45 dB is within the 8-bit cache's reach, 72 dB beyond it";
}

TEST(TargetPsnr, ATargetBeyondReachIsRefusedSayingWhatIsReachable) {
  const std::string ds = test::makeDataset(synth::bowShock({}), "target-beyond");
  const Volume v = loadVolume(ds, "dens", {}, TransferFunction(), Camera(), nullptr);
  const TransferFunction tf = TransferFunction::preset("density", v.quantizer.min, v.quantizer.max);
  try {
    chooseForTarget(ds, "dens", {}, tf, Camera::frame(v.domain, 64, 64), {}, 140);
    ADD_FAILURE() << "140 dB is beyond float data at step 0.125";
  } catch (const UsageError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--target-psnr 140: the best setting tried ("), std::string::npos) << m;
    EXPECT_NE(m.find("float data"), std::string::npos) << m;
    EXPECT_NE(m.find("ask for at most"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace amrcast::render
