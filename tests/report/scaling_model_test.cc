// The scaling model's arithmetic on cases small enough to check by hand.
#include "report/scaling_model.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/report/report_test_util.h"

namespace amrcast::report {
namespace {

Machine machine(double latency, double bandwidth, double blend = 0) {
  Machine m;
  m.name = "test";
  m.latency = latency;
  m.bandwidth = bandwidth;
  m.blendPerPixel = blend;
  return m;
}

TEST(ScalingModel, AdaptiveFormByHand) {
  // Four blocks costing 1, 2, 3 and 4 s with 100 segments each; 0.4 s to composite the 400
  // segments on one rank.
  test::FakeRun f;
  f.blocks = {{1, 100}, {2, 100}, {3, 100}, {4, 100}};
  f.segments = 400;
  f.render = {10};
  f.composite = {0.4};
  const ViewRun run = parseTimings(test::fakeTimings(f).dump(), "t.json").at(0);
  const Machine m = machine(0.01, 2800);  // 100 segments of 28 bytes: 1 s
  const Calibration c = calibrate(run, m);
  EXPECT_DOUBLE_EQ(c.secondsPerSegment, 0.001);
  // P = 1: the measured run back.
  Prediction p = predict(c, 1, m);
  EXPECT_DOUBLE_EQ(p.render, 10);
  EXPECT_DOUBLE_EQ(p.composite, 0.4);
  EXPECT_DOUBLE_EQ(p.gather, 0);
  // P = 2, round-robin: rank 0 casts blocks 0 and 2 (4 s), rank 1 blocks 1 and 3 (6 s). Rank 1
  // sends half its 200 segments (2800 bytes) to rank 0 in ceil(2800 / 1400) = 2 messages plus
  // "done": 6 + 3 × 0.01. Each owner composites 200 segments: 0.2 s. The gather moves half the
  // 10×10 image of 16-byte pixels, 800 bytes: 0.01 + 800 / 2800.
  p = predict(c, 2, m);
  EXPECT_DOUBLE_EQ(p.rankRender[0], 4);
  EXPECT_DOUBLE_EQ(p.rankRender[1], 6);
  EXPECT_NEAR(p.render, 6.03, 1e-12);
  EXPECT_NEAR(p.composite, 0.2, 1e-12);
  EXPECT_NEAR(p.gather, 0.01 + 800.0 / 2800, 1e-12);
  EXPECT_NEAR(p.total, 6.03 + 0.2 + 0.01 + 800.0 / 2800, 1e-12);
  EXPECT_NEAR(p.wait[0], 2, 1e-12);
  EXPECT_NEAR(p.wait[1], 0, 1e-12);
  EXPECT_DOUBLE_EQ(p.blocksPerRank, 2);
  // P = 8: ranks 0–3 cast one block each (1, 2, 3, 4 s), ranks 4–7 none. A casting rank sends
  // 100 × 28 / 8 = 350 bytes to each of 7 others in one message plus "done": 14 latencies, so
  // rank 3 takes 4 + 0.14 s; the largest block bounds the render phase. Each owner composites
  // 400 / 8 segments: 0.05 s. The gather: 7 latencies + 7/8 of 1600 bytes at 2800 B/s.
  p = predict(c, 8, m);
  EXPECT_NEAR(p.render, 4.14, 1e-12);
  EXPECT_NEAR(p.composite, 0.05, 1e-12);
  EXPECT_NEAR(p.gather, 0.07 + 1400.0 / 2800, 1e-12);
  EXPECT_NEAR(p.total, 4.14 + 0.05 + 0.57, 1e-12);
  EXPECT_NEAR(p.wait[0], 4.14 - 1.14, 1e-12);
  EXPECT_NEAR(p.wait[7], 4.14 - 1225.0 / 2800, 1e-12);  // bandwidth-bound receiving
  EXPECT_DOUBLE_EQ(p.blocksPerRank, 0.5);
  // Two cores for four ranks: the phase takes the summed work over the cores, (1.06 + 2.06 +
  // 3.06 + 4.06) / 2, not the slowest rank's 4.06.
  Machine two = m;
  two.cores = 2;
  p = predict(c, 4, two);
  EXPECT_NEAR(p.render, 10.24 / 2, 1e-12);
  // A slower machine scales the compute.
  Machine slow = m;
  slow.cpuScale = 3;
  EXPECT_NEAR(predict(c, 1, slow).total, 3 * 10.4, 1e-12);
}

TEST(ScalingModel, TheRenderOutsideTheBlocksIsPaidByEveryRankAndPerSegment) {
  // The blocks' casts add up to 10 s of a 12 s render, 1 s of it the tables and tiles: every
  // rank pays that second, and the last one is 1/400 s per segment handed on.
  test::FakeRun f;
  f.blocks = {{1, 100}, {2, 100}, {3, 100}, {4, 100}};
  f.segments = 400;
  f.render = {12};
  f.setup = 1;
  f.composite = {0.4};
  const Machine m = machine(0, 1e30);
  const Calibration c = calibrate(parseTimings(test::fakeTimings(f).dump(), "t.json").at(0), m);
  EXPECT_DOUBLE_EQ(c.renderSetup, 1);
  EXPECT_DOUBLE_EQ(c.secondsPerHandover, 1.0 / 400);
  EXPECT_DOUBLE_EQ(predict(c, 1, m).render, 12);
  // Round-robin: 4 s and 6 s of blocks, 200 segments each.
  const Prediction p = predict(c, 2, m);
  EXPECT_DOUBLE_EQ(p.rankRender[0], 1 + 4 + 0.5);
  EXPECT_DOUBLE_EQ(p.rankRender[1], 1 + 6 + 0.5);
  // At P = 8 the four ranks without blocks still make the tables and tiles.
  EXPECT_DOUBLE_EQ(predict(c, 8, m).rankRender[7], 1);
  // A render shorter than its parts (timed apart) hands segments on for nothing.
  f.render = {9};
  EXPECT_DOUBLE_EQ(
      calibrate(parseTimings(test::fakeTimings(f).dump(), "t.json").at(0), m).secondsPerHandover,
      0);
}

TEST(ScalingModel, RepeatsCalibrateEachBlockByItsFastestCast) {
  test::FakeRun a, b;
  a.blocks = {{1, 10}, {5, 10}};
  a.render = {6};
  b.blocks = {{3, 10}, {2, 10}};
  b.render = {5};
  const ViewRun ra = parseTimings(test::fakeTimings(a).dump(), "a.json").at(0);
  const ViewRun rb = parseTimings(test::fakeTimings(b).dump(), "b.json").at(0);
  const Calibration c = calibrate({&ra, &rb}, machine(0, 1e30));
  EXPECT_EQ(c.blockSeconds, (std::vector<double>{1, 2}));
  EXPECT_EQ(c.run.file, "b.json");  // the fastest repeat
  test::FakeRun other = a;
  other.blocks = {{1, 10}};
  const ViewRun ro = parseTimings(test::fakeTimings(other).dump(), "o.json").at(0);
  EXPECT_THROW(calibrate({&ra, &ro}, machine(0, 1e30)), FormatError);
}

TEST(ScalingModel, UniformFormSamplesAndSubdomains) {
  // An orthographic 10×10 view straight through the unit cube: every ray is 1 long, 10 samples
  // at step 0.1, 1000 in all; the k-d halves take 500 each.
  test::FakeRun f;
  f.form = "uniform";
  f.sampling = "uniform";
  f.render = {2.0};
  f.composite = {0.0};
  const ViewRun run = parseTimings(test::fakeTimings(f).dump(), "t.json").at(0);
  EXPECT_NEAR(subdomainSamples(run.camera, {run.domain}, 0.1).at(0), 1000, 1e-9);
  const std::vector<double> halves = subdomainSamples(
      run.camera, {{{0, 0, 0}, {1, 1, 0.5}}, {{0, 0, 0.5}, {1, 1, 1}}, {{2, 2, 2}, {3, 3, 3}}},
      0.1);
  EXPECT_NEAR(halves[0], 500, 1e-9);
  EXPECT_NEAR(halves[1], 500, 1e-9);
  EXPECT_EQ(halves[2], 0);
  const Machine m = machine(0, 1e30);
  const Calibration c = calibrate(run, m);
  EXPECT_NEAR(c.secondsPerSample, 2.0 / 1000, 1e-15);
  const Prediction p = predict(c, 2, m);
  EXPECT_NEAR(p.rankRender[0], 1.0, 1e-12);
  EXPECT_NEAR(p.rankRender[1], 1.0, 1e-12);
}

TEST(ScalingModel, CompositingSchedulesByHand) {
  // 4×2 pixels, latency 1 s, 80 bytes/s, 0.5 s per blended pixel.
  const Machine m = machine(1, 80);
  const std::array<int, 4> full{0, 0, 4, 2}, none{0, 0, 0, 0};
  // Two ranks covering everything: one round, each sends and receives half (4 pixels of 16
  // bytes + a 16-byte header = 80 bytes) and blends 4 pixels: 1 + 80/80 + 4 × 0.5 = 4 s. The
  // gather brings rank 1's half: 1 + 80/80 = 2 s.
  for (const render::Compositor name :
       {render::Compositor::kBinarySwap, render::Compositor::kRadixK,
        render::Compositor::kDirectSend}) {
    const ScheduleCost s = compositeSchedule(name, 4, 2, {full, full}, 0.5, m);
    EXPECT_DOUBLE_EQ(s.seconds, 4) << render::toString(name);
    EXPECT_DOUBLE_EQ(s.gatherSeconds, 2) << render::toString(name);
    EXPECT_DOUBLE_EQ(s.bytes, 80 + 80 + 80) << render::toString(name);
    EXPECT_EQ(s.rounds, 1) << render::toString(name);
  }
  // Rank 1 covers nothing: rank 0 gets a bare header and blends nothing (1 + 80/80 = 2 s);
  // rank 1 still receives and blends rank 0's 4 pixels (4 s).
  ScheduleCost s = compositeSchedule(render::Compositor::kBinarySwap, 4, 2, {full, none}, 0.5, m);
  EXPECT_DOUBLE_EQ(s.seconds, 4);
  EXPECT_DOUBLE_EQ(s.bytes, 80 + 16 + 80);
  // Three ranks: rank 2 first folds its 8 pixels into rank 0 (1 + 144/80 + 8 × 0.5), then the
  // two-rank round; the gather still takes one region from rank 1 and nothing from rank 2.
  s = compositeSchedule(render::Compositor::kBinarySwap, 4, 2, {full, full, full}, 0.5, m);
  EXPECT_EQ(s.rounds, 2);
  EXPECT_DOUBLE_EQ(s.seconds, (1 + 144.0 / 80 + 4) + 4);
  EXPECT_DOUBLE_EQ(s.gatherSeconds, 2 * 1 + (80.0 + 16) / 80);
  // One rank: nothing to do.
  s = compositeSchedule(render::Compositor::kRadixK, 4, 2, {full}, 0.5, m);
  EXPECT_EQ(s.seconds + s.gatherSeconds + s.bytes, 0);
}

TEST(ScalingModel, CalibrationAndMachineErrors) {
  test::FakeRun f;
  f.render = {1, 1};
  f.composite = {0, 0};
  f.wait = {0, 0};
  const ViewRun two = parseTimings(test::fakeTimings(f).dump(), "t.json").at(0);
  try {
    calibrate(two, machine(0, 1));
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_STREQ(e.what(), "t.json: calibration needs a run on one rank (mpiexec -np 1), not 2");
  }
  test::FakeRun noCosts;
  noCosts.blocks = {{1, 1}};
  nlohmann::json j = test::fakeTimings(noCosts);
  j["views"][0]["ranks"][0].erase("blocks_cast");
  EXPECT_THROW(calibrate(parseTimings(j.dump(), "t.json").at(0), machine(0, 1)), FormatError);
  const Machine m = parseMachine(
      R"({"name": "x", "cpu_scale": 2, "latency_s": 1e-6, "bandwidth_Bps": 1e9, "cores": 4})",
      "m.json");
  EXPECT_EQ(m.cpuScale, 2);
  EXPECT_EQ(m.cores, 4);
  EXPECT_EQ(m.blendPerPixel, 0);
  auto message = [](const std::string& text) {
    try {
      parseMachine(text, "m.json");
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(R"({"name": "x", "latency_s": 0, "bandwidth_Bps": 1})"),
            "m.json: cpu_scale: missing");
  EXPECT_EQ(message(R"({"name": "x", "cpu_scale": 1, "latency_s": 0, "bandwidth_Bps": 0})"),
            "m.json: bandwidth_Bps: out of range");
  EXPECT_EQ(message("[1]"), "m.json: not a JSON object");
}

}  // namespace
}  // namespace amrcast::report
