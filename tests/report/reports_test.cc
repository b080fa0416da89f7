// The scaling, wait and trade-off reports on runs with known numbers, and amrcast-report as a
// user runs it (including the drawn figure).
#include "report/reports.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/image.h"
#include "tests/report/report_test_util.h"
#include "tests/test_util.h"

namespace amrcast::report {
namespace {

namespace fs = std::filesystem;

ViewRun run(const std::string& form, const std::string& sampling, std::vector<double> render,
            const std::string& file = "t.json") {
  test::FakeRun f;
  f.form = form;
  f.sampling = sampling;
  f.composite.assign(render.size(), 0.0);
  f.wait.assign(render.size(), 0.0);
  f.render = std::move(render);
  return parseTimings(test::fakeTimings(f).dump(), file).at(0);
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Reports, ParetoFrontKeepsOnlyUndominatedSettings) {
  std::vector<TradeoffPoint> p = {{"a", 1, 30},   {"b", 2, 40}, {"c", 3, 35},
                                  {"d", 0.5, 20}, {"e", 2, 40}, {"f", 3, 40}};
  markParetoFront(p);
  EXPECT_TRUE(p[0].front);
  EXPECT_TRUE(p[1].front);
  EXPECT_FALSE(p[2].front);  // slower and less accurate than b
  EXPECT_TRUE(p[3].front);
  EXPECT_TRUE(p[4].front);   // a tie with b is kept
  EXPECT_FALSE(p[5].front);  // as accurate as b, but slower
}

TEST(Reports, ScalingGivesSpeedupEfficiencyAndThePapersRatio) {
  // Totals: uniform/uniform 8 s and 4.5 s (one rank 4.5); adaptive/adaptive 1 s and 0.6 s; the
  // slower of two repeats is ignored.
  std::vector<ViewRun> runs = {run("uniform", "uniform", {8}, "uu1.json"),
                               run("uniform", "uniform", {4.5, 4}, "uu2.json"),
                               run("adaptive", "adaptive", {1}, "aa1.json"),
                               run("adaptive", "adaptive", {0.6, 0.5}, "aa2.json"),
                               run("adaptive", "adaptive", {0.9, 0.5}, "aa2-slow.json")};
  const Report r = scalingReport(runs, {});
  EXPECT_TRUE(contains(r.markdown,
                       "| uniform form, uniform sampling | 2 | 4.5 | 4.5 | 0 | 1.778 | 89% | "
                       "`uu2.json` |"))
      << r.markdown;
  EXPECT_TRUE(contains(r.markdown, "| adaptive form, adaptive sampling | 2 | 0.6 |"));
  EXPECT_FALSE(contains(r.markdown, "aa2-slow.json"));
  EXPECT_TRUE(contains(r.markdown, "P = 1: 8.0×; P = 2: 7.5×;")) << r.markdown;
  // The uniform-form case comes first, as in the paper.
  EXPECT_LT(r.markdown.find("uniform form, uniform sampling"),
            r.markdown.find("adaptive form, adaptive sampling"));
  EXPECT_EQ(std::count(r.csv.begin(), r.csv.end(), '\n'), 1 + 4);
  ASSERT_EQ(r.plot.panels.size(), 1u);
  EXPECT_TRUE(r.plot.panels[0].xlog && r.plot.panels[0].ylog);
  EXPECT_EQ(r.plot.panels[0].series.size(), 2u);
  // The model needs a P = 1 run of every case.
  ScalingOptions model;
  model.model = true;
  EXPECT_THROW(scalingReport({runs[1]}, model), UsageError);
}

TEST(Reports, WaitListsEveryRank) {
  test::FakeRun f;
  f.render = {1, 2, 3};
  f.composite = {0, 0, 0};
  f.wait = {0.5, 0.25, 0};
  const ViewRun r = parseTimings(test::fakeTimings(f).dump(), "w.json").at(0);
  const Report rep = waitReport({r}, {});
  EXPECT_TRUE(contains(rep.markdown,
                       "| adaptive form, adaptive sampling, round-robin blocks | 3 | 0.5 | 0.25 | "
                       "0 | 1.50 | `w.json` |"))
      << rep.markdown;
  EXPECT_TRUE(contains(rep.csv, ",3,1,0.25,2,measured\n")) << rep.csv;
  // The uniform form's runs name their k-d subdomains.
  f.form = "uniform", f.sampling = "uniform";
  const ViewRun balanced = parseTimings(test::fakeTimings(f).dump(), "b.json").at(0);
  f.subdomains = "equal";
  const ViewRun equal = parseTimings(test::fakeTimings(f).dump(), "e.json").at(0);
  const Report both = waitReport({balanced, equal}, {});
  EXPECT_TRUE(
      contains(both.markdown, "| uniform form, uniform sampling, k-d partition, balanced | 3"))
      << both.markdown;
  EXPECT_TRUE(
      contains(both.markdown, "| uniform form, uniform sampling, k-d partition, equal cells | 3"))
      << both.markdown;
}

TEST(Reports, TradeoffMeasuresEachImageAgainstTheReference) {
  const std::string d = amrcast::test::scratchDir("tradeoff-report");
  Image ref(8, 8), same(8, 8), off(8, 8);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      for (int c = 0; c < 4; ++c) {
        ref.pixel(x, y)[c] = same.pixel(x, y)[c] = 0.5f;
        off.pixel(x, y)[c] = 0.5f + (x == 0 && y == 0 ? 0.25f : 0.0f);
      }
    }
  }
  writeExr(d + "/ref.exr", ref, {});
  writeExr(d + "/same.exr", same, {});
  writeExr(d + "/off.exr", off, {});
  test::FakeRun slow;
  slow.output = d + "/same.exr";
  slow.render = {2};
  slow.composite = {0};
  test::FakeRun fast = slow;
  fast.output = d + "/off.exr";
  fast.render = {1};
  fast.stepFactor = 4;
  test::FakeRun fastRepeat = fast;
  fastRepeat.render = {3};
  std::vector<ViewRun> runs = {parseTimings(test::fakeTimings(slow).dump(), "s.json")[0],
                               parseTimings(test::fakeTimings(fast).dump(), "f.json")[0]};
  runs.push_back(parseTimings(test::fakeTimings(fastRepeat).dump(), "f2.json")[0]);
  const Report r = tradeoffReport(runs, d + "/ref.exr");
  EXPECT_FALSE(contains(r.markdown, "f2.json")) << "a slower repeat of a setting is left out";
  // Sorted by time; both on the front (one faster, one exact). One pixel off by 0.25 in four
  // channels: max error 0.25, RMSE 0.25 / 8, PSNR 20 log10(32) = 30.1 dB.
  EXPECT_LT(r.markdown.find("step 4"), r.markdown.find("step 1 "));
  EXPECT_TRUE(contains(r.markdown, "| adaptive/adaptive step 4 q8 conforming | 1 | 1000 | 30.1 |"))
      << r.markdown;
  EXPECT_TRUE(contains(r.markdown, "| inf | 1.0000 | 0 | ★ 2 |")) << r.markdown;
  // Image sizes must match.
  Image small(4, 4);
  writeExr(d + "/small.exr", small, {});
  try {
    tradeoffReport(runs, d + "/small.exr");
    ADD_FAILURE() << "an image of another size was compared";
  } catch (const UsageError& e) {
    EXPECT_TRUE(contains(e.what(), ": 8x8, but the reference " + d + "/small.exr is 4x4"))
        << e.what();
  }
}

TEST(ReportCli, ScalingTablesCsvAndADrawnFigure) {
  const std::string d = amrcast::test::scratchDir("report-cli");
  std::vector<std::string> files;
  int n = 0;
  for (const auto& [form, render] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"uniform", {8}}, {"uniform", {4, 4.5}}, {"adaptive", {1}}, {"adaptive", {0.6, 0.5}}}) {
    test::FakeRun f;
    f.form = f.sampling = form;
    f.render = render;
    f.composite.assign(render.size(), 0.0);
    f.wait.assign(render.size(), 0.0);
    files.push_back(d + "/t" + std::to_string(n++) + ".json");
    std::ofstream(files.back()) << test::fakeTimings(f).dump();
  }
  std::string all;
  for (const std::string& f : files) all += " " + f;
  amrcast::test::CommandResult r =
      amrcast::test::run(amrcast::test::tool("amrcast-report") + " scaling" + all + " -o " + d +
                         "/s.md --csv " + d + "/s.csv --plot " + d + "/s.png");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "| uniform form, uniform sampling | 2 | 4.5 |")) << r.out;
  EXPECT_TRUE(fs::file_size(d + "/s.png") > 1000);
  EXPECT_TRUE(fs::exists(d + "/s.plot.json"));
  EXPECT_TRUE(fs::exists(d + "/s.csv"));
  for (const auto& e : fs::directory_iterator(d))  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // A damaged timings file is named, with its field; nothing is written.
  std::ofstream(d + "/bad.json") << "{\"command\": \"x\"}";
  r = amrcast::test::run(amrcast::test::tool("amrcast-report") + " scaling " + d +
                         "/bad.json --csv " + d + "/bad.csv");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(contains(r.err, d + "/bad.json: settings: missing")) << r.err;
  EXPECT_FALSE(fs::exists(d + "/bad.csv"));
  r = amrcast::test::run(amrcast::test::tool("amrcast-report") + " scaling" + all + " --model");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(contains(r.err, "--model needs --machine FILE")) << r.err;
  // Without matplotlib's interpreter the figure fails clearly.
  r = amrcast::test::run("AMRCAST_PYTHON=/nonexistent/python " +
                         amrcast::test::tool("amrcast-report") + " scaling" + all + " --plot " + d +
                         "/n.png");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_TRUE(contains(r.err, d + "/n.png: ")) << r.err;
  EXPECT_FALSE(fs::exists(d + "/n.png"));
  EXPECT_FALSE(fs::exists(d + "/n.plot.json"));
}

}  // namespace
}  // namespace amrcast::report
