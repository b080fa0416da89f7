// timings.json: one type writes and reads it, so a run reads back field for field; the job's
// settings read back as the same typed job and print back as the same command line.
#include "render/run_record.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace amrcast::render {
namespace {

RunRecord sample() {
  RunRecord run;
  run.command = "amrcast-render ds -o x.exr --orbit 2";
  RenderJob& j = run.settings;
  j.dataset = "ds";
  j.var = "pres";
  j.tf = "my tf.txt";
  j.form = Form::kUniform;
  j.sampling = Sampling::kUniform;
  j.data = DataKind::kFloat;
  j.stepFactor = 0.25;
  j.integration = Integration::kPreintegrated;
  j.earlyTermination = 1;
  j.maxLevel = 4;
  j.shade = true;
  j.overlay = parseOverlay("blocks", "", 1.5);
  j.cull = false;
  j.ranks = 3;
  j.compositor = Compositor::kRadixK;
  j.radices = {2};
  j.distribution = Distribution::kCost;
  j.subdomains = Subdomains::kEqual;
  j.partition = ImagePartition::kTile;
  j.segmentBuffer = 1400;
  j.camera = "--eye 1,2,3 --look-at 0,0,0 --up 0,0,1 --fov 30 --size 64x32";
  j.views = 2;
  j.vertexMode = "average";
  run.blocks.blocks = 361, run.blocks.candidates = 316, run.blocks.loaded = 100;
  run.blocks.culledOpacity = 10, run.blocks.culledView = 6, run.blocks.belowCap = 45;
  run.bytesRead = 72900;
  run.loadSeconds = 0.125;
  run.dataset = {{{-1, -1, -1}, {1, 1, 1}}, 7,         361,      {8, 8, 8},
                 {512, 512, 512},           1.0 / 256, "average"};
  run.visible = {{3, 2, {1, 0, 3}, {{0, 0, 0.5}, {0.25, 0.25, 0.75}}},
                 {7, 6, {63, 1, 2}, {{0.9, 0.1, 0.2}, {0.95, 0.15, 0.25}}}};
  for (int v = 0; v < 2; ++v) {
    ViewRecord view;
    view.view = v;
    view.output = "x-000" + std::to_string(v) + ".exr";
    view.png = v ? "x-0001.png" : "";
    view.camera = j.camera;
    view.cameraText = "eye 1 2 3\nlook_at 0 0 0\nup 0 0 1\nfov 30\nsize 64x32\n";
    for (int r = 0; r < 3; ++r) {
      RankTimings t;
      t.rank = r;
      t.loadSeconds = 0.01 * r, t.renderSeconds = 1.5 + r, t.compositeSeconds = 0.25 * r;
      t.waitSeconds = 0.125, t.totalSeconds = 2 + r, t.cpuSeconds = 1.75;
      t.bytesRead = 1000u * r;
      t.comm.bytesSent = 4096, t.comm.bytesReceived = 2048;
      t.comm.messagesSent = 7, t.comm.messagesReceived = 5;
      t.segments = 123u + r, t.samples = 45678, t.blocksHeld = 30 + r;
      if (r == 1) t.blockCosts = {{3, 0.5, 100, 10}, {7, 0.25, 50, 5}}, t.setupSeconds = 0.0625;
      view.ranks.push_back(t);
    }
    view.summarize();
    run.views.push_back(view);
  }
  return run;
}

TEST(RunRecord, RoundTripsEveryField) {
  const RunRecord run = sample();
  const std::string text = run.toText();
  const RunRecord back = RunRecord::parse(text, "t.json");
  EXPECT_EQ(back.toText(), text);
  EXPECT_EQ(back.settings.toCommandLine(), run.settings.toCommandLine());
  ASSERT_EQ(back.views.size(), 2u);
  const ViewRecord& v = back.views[1];
  EXPECT_EQ(v.png, "x-0001.png");
  EXPECT_DOUBLE_EQ(v.renderSeconds, 3.5);  // the slowest rank
  EXPECT_DOUBLE_EQ(v.totalSeconds, 4);
  EXPECT_EQ(v.segments, 123u + 124u + 125u);
  EXPECT_EQ(v.ranks[1].blockCosts.size(), 2u);
  EXPECT_DOUBLE_EQ(v.ranks[1].setupSeconds, 0.0625);
  EXPECT_EQ(v.ranks[2].comm.messagesReceived, 5u);
  EXPECT_EQ(back.visible[1].coord, (Index3{63, 1, 2}));
  EXPECT_EQ(back.dataset.blockSize, (Index3{8, 8, 8}));
  EXPECT_EQ(back.blocks.belowCap, 45);
  EXPECT_EQ(back.settings.radices, std::vector<int>{2});
  EXPECT_EQ(back.settings.partition, ImagePartition::kTile);
  EXPECT_EQ(back.settings.integration, Integration::kPreintegrated);
  EXPECT_EQ(back.settings.subdomains, Subdomains::kEqual);
  // A record written before --subdomains: its uniform form had equal cells.
  nlohmann::json old = run.toJson();
  old["settings"].erase("subdomains");
  const RunRecord back2 = RunRecord::parse(old.dump(), "old.json");
  EXPECT_EQ(back2.settings.subdomains, Subdomains::kEqual);
}

TEST(RunRecord, ASingleViewIsMergedAtTheTopLevel) {
  RunRecord run = sample();
  run.views.resize(1);
  const nlohmann::json j = run.toJson();
  EXPECT_EQ(j["render_s"], j["views"][0]["render_s"]);
  EXPECT_EQ(j["output"], "x-0000.exr");
  EXPECT_EQ(RunRecord::parse(j.dump(), "t.json").toText(), run.toText());
}

TEST(RenderJob, PrintsItselfBackAndValidatesOnce) {
  RenderJob j = sample().settings;
  EXPECT_EQ(j.toCommandLine(),
            "amrcast-render ds --var pres --form uniform --sampling uniform --step-factor 0.25 "
            "--integration preintegrated --data float --tf 'my tf.txt' --eye 1,2,3 --look-at 0,0,0 "
            "--up 0,0,1 --fov 30 --size "
            "64x32 --max-level 4 --early-termination 1 --shade --overlay blocks --overlay-color "
            "0.85,0.85,0.85,0.8 "
            "--overlay-width 1.5 --no-cull "
            "--compositor radix-k --subdomains equal --distribution cost --image-partition tile "
            "--segment-buffer "
            "1400 --radix 2");
  EXPECT_EQ(j.validate(), "");
  EXPECT_FALSE(j.renderOptions().skipEmpty) << "--no-cull samples every cell";
  j.cull = true;
  EXPECT_TRUE(j.renderOptions().skipEmpty);
  j.radices = {4};
  EXPECT_EQ(j.validate(),
            "--radix: the factors multiply to 4, not 2 (the largest power of two <= the number of "
            "ranks)");
  j.radices.clear();
  j.stepFactor = 0;
  EXPECT_EQ(j.validate(), "--step-factor must be a positive number");
  j.stepFactor = 1;
  j.earlyTermination = 0;
  EXPECT_EQ(j.validate(), "--early-termination must be positive");
}

TEST(RunRecord, ErrorsNameTheField) {
  nlohmann::json j = sample().toJson();
  j["settings"]["compositor"] = "tree";
  try {
    RunRecord::parse(j.dump(), "t.json");
    FAIL() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_STREQ(e.what(), "t.json: settings.compositor: not a known name");
  }
}

}  // namespace
}  // namespace amrcast::render
