// Reading timings.json: the fields the reports use, and errors that name the file and field.
#include "report/timings.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/report/report_test_util.h"

namespace amrcast::report {
namespace {

std::string message(const nlohmann::json& j) {
  try {
    parseTimings(j.dump(), "t.json");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Timings, ReadsEveryFieldTheReportsUse) {
  test::FakeRun f;
  f.render = {2.0, 3.0};
  f.composite = {0.5, 0.25};
  f.wait = {0.7, 0.1};
  f.segments = 400;
  f.blocks = {{1.0, 100}, {2.0, 100}};
  f.output = "/abs/img.exr";
  const std::vector<ViewRun> runs = parseTimings(test::fakeTimings(f).dump(), "t.json");
  ASSERT_EQ(runs.size(), 1u);
  const ViewRun& r = runs[0];
  EXPECT_EQ(r.file, "t.json");
  EXPECT_EQ(r.ranks, 2);
  EXPECT_EQ(r.caseName(), "adaptive form, adaptive sampling");
  EXPECT_EQ(r.settingName(), "adaptive/adaptive step 1 q8 conforming");
  // The slowest rank's times.
  EXPECT_DOUBLE_EQ(r.renderSeconds, 3.0);
  EXPECT_DOUBLE_EQ(r.compositeSeconds, 0.5);
  EXPECT_DOUBLE_EQ(r.totalSeconds, 3.25);
  EXPECT_EQ(r.segments, 400u);
  EXPECT_DOUBLE_EQ(r.rankRecords[0].waitSeconds, 0.7);
  ASSERT_EQ(r.rankRecords[0].blockCosts.size(), 2u);
  EXPECT_DOUBLE_EQ(r.rankRecords[0].blockCosts[1].seconds, 2.0);
  ASSERT_EQ(r.visible.size(), 2u);
  EXPECT_DOUBLE_EQ(r.visible[1].box.lo.x, 0.25);
  EXPECT_EQ(r.output, "/abs/img.exr");
  EXPECT_TRUE(r.camera.ortho);
  EXPECT_EQ(r.camera.width, 10);
  EXPECT_EQ(r.uniformCells, (Index3{10, 10, 10}));
}

TEST(Timings, RelativeOutputsAreFoundBesideTheTimingsFile) {
  test::FakeRun f;
  f.output = "no-such-image-here.exr";
  const ViewRun r = parseTimings(test::fakeTimings(f).dump(), "runs/t.json").at(0);
  EXPECT_EQ(r.output, "runs/no-such-image-here.exr");
}

TEST(Timings, ErrorsNameTheFileAndTheField) {
  const nlohmann::json good = test::fakeTimings({});
  EXPECT_EQ(message(good), "accepted");
  nlohmann::json j = good;
  j["views"][0]["ranks"][0].erase("render_s");
  EXPECT_EQ(message(j), "t.json: views[0].ranks[0].render_s: missing");
  j = good;
  j["views"][0]["ranks"][0]["wait_s"] = "soon";
  EXPECT_EQ(message(j), "t.json: views[0].ranks[0].wait_s: not a number");
  j = good;
  j["views"][0]["ranks"][0]["wait_s"] = -1;
  EXPECT_EQ(message(j), "t.json: views[0].ranks[0].wait_s: out of range");
  j = good;
  j["settings"]["ranks"] = 3;
  EXPECT_EQ(message(j), "t.json: views[0].ranks: has 1 entries for 3 ranks");
  j = good;
  j["settings"]["form"] = "octree";
  EXPECT_EQ(message(j), "t.json: settings: form and sampling must be adaptive or uniform");
  j = good;
  j["dataset"]["domain"] = {0, 0, 0, 1, 1};
  EXPECT_EQ(message(j), "t.json: dataset.domain: needs 6 numbers");
  j = good;
  j["visible_blocks"] = {{0, 0, 0}};
  EXPECT_EQ(message(j), "t.json: visible_blocks[0]: needs 11 numbers");
  j = good;
  j["views"][0]["ranks"][0]["blocks_cast"] = {{1, -2.0, 0, 0}};
  EXPECT_EQ(message(j),
            "t.json: views[0].ranks[0].blocks_cast[0]: needs [block, seconds, "
            "samples, segments]");
  j = good;
  j["views"] = nlohmann::json::array();
  EXPECT_EQ(message(j), "t.json: views: empty");
  EXPECT_EQ(message(nlohmann::json::array()), "t.json: not a JSON object");
  EXPECT_THROW(parseTimings("{", "t.json"), FormatError);
  EXPECT_THROW(readTimings("/nonexistent/t.json"), FormatError);
}

}  // namespace
}  // namespace amrcast::report
