// amrcast-render and amrcast-report compare as a user runs them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "common/image.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class RenderCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::scratchDir("render-cli"));
    ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + *dir_ + "/bow").exitCode,
              0);
    test::CommandResult c = test::run(test::tool("amrcast-convert") + " -q " + *dir_ + "/bow -o " +
                                      *dir_ + "/ds --vars dens,pres --uniform --uniform-vars dens");
    ASSERT_EQ(c.exitCode, 0) << c.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  test::CommandResult render(const std::string& args) {
    return test::run(test::tool("amrcast-render") + " " + *dir_ + "/ds " + args);
  }
  static std::string* dir_;
};
std::string* RenderCli::dir_ = nullptr;

TEST_F(RenderCli, WritesExrPngAndTimingsThatSayHowTheyWereMade) {
  const std::string d = *dir_;
  test::CommandResult r = render("--size 64x48 --overlay blocks --shade -o " + d + "/a.exr --png " +
                                 d + "/a.png --timings " + d + "/a.json -v");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("blocks: 361 in the dataset"), std::string::npos) << r.err;
  std::map<std::string, std::string> attrs;
  Image img = readExr(d + "/a.exr", &attrs);
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.height, 48);
  EXPECT_NE(attrs["amrcast:command"].find("--overlay blocks"), std::string::npos);
  EXPECT_NE(attrs["amrcast:settings"].find("\"sampling\":\"adaptive\""), std::string::npos);
  EXPECT_TRUE(fs::file_size(d + "/a.png") > 100);
  std::ifstream in(d + "/a.json");
  json t = json::parse(in);
  EXPECT_EQ(t["blocks"]["total"], 361);
  EXPECT_GT(t["blocks"]["culled_opacity"].get<int>(), 0);
  EXPECT_EQ(t["ranks"][0]["rank"], 0);
  EXPECT_GT(t["bytes_read"].get<double>(), 0);
}

// --integration auto pre-integrates a sharp transfer function and point-samples a smooth one, and
// says which in the EXR header and timings.json; a wrong name is refused by name.
TEST_F(RenderCli, AutoIntegrationPreintegratesSharpTransferFunctions) {
  const std::string d = *dir_;
  // A sharp one also gets step factor 0.5, unless a step is given.
  for (auto [opacity, method, step, given] :
       {std::tuple{"ramp", "point", 1.0, ""}, std::tuple{"peaks:1.5,3.0", "preintegrated", 0.5, ""},
        std::tuple{"peaks:1.5,3.0", "preintegrated", 1.0, " --step-factor 1"}}) {
    const std::string out = d + "/auto-" + method + (*given ? "-given" : "");
    test::CommandResult r =
        render("--size 32x32 --cmap viridis --opacity " + std::string(opacity) + given + " -o " +
               out + ".exr --timings " + out + ".json --force");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::ifstream in(out + ".json");
    const json settings = json::parse(in)["settings"];
    EXPECT_EQ(settings["integration"], method) << opacity;
    EXPECT_EQ(settings["step_factor"], step) << opacity << given;
    std::map<std::string, std::string> attrs;
    readExr(out + ".exr", &attrs);
    EXPECT_NE(attrs["amrcast:settings"].find("\"integration\":\"" + std::string(method) + "\""),
              std::string::npos)
        << attrs["amrcast:settings"];
  }
  test::CommandResult bad = render("--integration simpson -o " + d + "/x.exr");
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.err.find("--integration"), std::string::npos) << bad.err;
}

// --target-psnr prints its choice and prediction, records both, and refuses what it chooses.
TEST_F(RenderCli, TargetPsnrPrintsAndRecordsItsChoice) {
  const std::string d = *dir_;
  test::CommandResult r = render("--size 64x64 --target-psnr 45 -o " + d +
                                 "/target.exr --timings " + d + "/target.json --force");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("amrcast-render: --target-psnr 45: adaptive sampling, step factor "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("predicted "), std::string::npos) << r.err;
  std::ifstream in(d + "/target.json");
  const json t = json::parse(in);
  EXPECT_EQ(t["settings"]["target_psnr"], 45.0);
  EXPECT_GE(t["settings"]["predicted_psnr"].get<double>(), 45.5);
  std::map<std::string, std::string> attrs;
  readExr(d + "/target.exr", &attrs);
  EXPECT_NE(attrs["amrcast:settings"].find("\"target_psnr\":45"), std::string::npos);
  test::CommandResult bad = render("--target-psnr 45 --step-factor 2 -o " + d + "/x.exr");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("--step-factor: has no effect with --target-psnr, which chooses it"),
            std::string::npos)
      << bad.err;
  bad = render("--target-psnr 0.5 -o " + d + "/x.exr");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("--target-psnr must lie between 1 and 150 dB"), std::string::npos)
      << bad.err;
}

// --half: the same image in half-float channels, within half's precision and smaller.
TEST_F(RenderCli, HalfWritesHalfFloatChannels) {
  const std::string d = *dir_;
  ASSERT_EQ(render("--size 64x48 -o " + d + "/full.exr").exitCode, 0);
  test::CommandResult r = render("--size 64x48 --half -o " + d + "/half.exr");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const Image full = readExr(d + "/full.exr"), half = readExr(d + "/half.exr");
  double worst = 0;
  for (std::size_t i = 0; i < full.rgba.size(); ++i)
    worst = std::max(worst, std::fabs(static_cast<double>(full.rgba[i]) - half.rgba[i]));
  EXPECT_GT(worst, 0);
  EXPECT_LE(worst, 1.0 / 2048);
  EXPECT_LT(fs::file_size(d + "/half.exr"), fs::file_size(d + "/full.exr"));
}

// Only what the scene requires: a render of float data maps the .f32 cache and never loads the
// OpenVDB library (the dynamic loader's own log, LD_DEBUG=files, lists every library a process
// opens, dlopen included), from a dataset folder and from a FLASH file; a dataset converted with
// --no-float-cache has no cache, and its float renders load OpenVDB for levels.vdb.
TEST_F(RenderCli, FloatRendersLoadOpenVdbOnlyWithoutTheFloatCache) {
  const std::string d = *dir_;
  test::CommandResult c = test::run(test::tool("amrcast-convert") + " -q " + d + "/bow -o " + d +
                                    "/no-f32 --vars dens --no-float-cache");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  ASSERT_FALSE(fs::exists(d + "/no-f32/dens.f32"));
  ASSERT_TRUE(fs::exists(d + "/ds/dens.f32"));
  auto opensOpenVdb = [&](const std::string& input) {
    test::CommandResult r =
        test::run("LD_DEBUG=files " + test::tool("amrcast-render") + " " + input +
                  " --data float --size 32x32 --force -o " + d + "/ld.exr");
    EXPECT_EQ(r.exitCode, 0) << input << ": " << r.err.substr(r.err.size() - 400);
    EXPECT_NE(r.err.find("file=libamrcast_render.so"), std::string::npos)
        << "the loader's log is there";
    return r.err.find("file=libopenvdb") != std::string::npos;
  };
  EXPECT_FALSE(opensOpenVdb(d + "/ds"));
  EXPECT_FALSE(opensOpenVdb(d + "/bow"));
  EXPECT_TRUE(opensOpenVdb(d + "/no-f32"));
}

// amrcast-render PLOTFILE: the variable converted as amrcast-convert converts it, into a
// temporary folder that is gone afterwards; the image is the dataset's.
TEST_F(RenderCli, RendersAFlashFileAsItsDataset) {
  const std::string d = *dir_, tmp = test::scratchDir("render-cli-tmpdir");
  // The uniform form's float mesh (which the suite's dataset lacks) on a smaller bow shock: 5
  // levels, a 128^3 mesh.
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " bowshock -q --levels 5 -o " + d + "/bow5").exitCode,
      0);
  ASSERT_EQ(test::run(test::tool("amrcast-convert") + " -q " + d + "/bow5 -o " + d +
                      "/ds-vdb --vars dens --uniform-vdb --force")
                .exitCode,
            0);
  for (const std::string choice :
       {"adaptive", "uniform", "adaptive --data float", "uniform --data float"}) {
    const std::string args = "--size 64x48 --form " + choice;
    const bool floatMesh = choice == "uniform --data float";
    const std::string form = choice.substr(0, choice.find(' ')) +
                             (choice.find("float") != std::string::npos ? "-float" : "");
    ASSERT_EQ(test::run(test::tool("amrcast-render") + " " + d + (floatMesh ? "/ds-vdb " : "/ds ") +
                        args + " -o " + d + "/from-ds-" + form + ".exr --force")
                  .exitCode,
              0)
        << form;
    const std::string plotfile = d + (floatMesh ? "/bow5" : "/bow");
    test::CommandResult r =
        test::run("TMPDIR=" + tmp + " " + test::tool("amrcast-render") + " " + plotfile + " " +
                  args + " -o " + d + "/from-file-" + form + ".exr --force");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const Image a = readExr(d + "/from-ds-" + form + ".exr");
    std::map<std::string, std::string> attrs;
    const Image b = readExr(d + "/from-file-" + form + ".exr", &attrs);
    double worst = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i)
      worst = std::max(worst, std::fabs(static_cast<double>(a.rgba[i]) - b.rgba[i]));
    EXPECT_LE(worst, 1e-6) << form;
    EXPECT_NE(attrs["amrcast:settings"].find("\"dataset\":\"" + plotfile + "\""), std::string::npos)
        << "the settings name the FLASH file: " << attrs["amrcast:settings"];
  }
  EXPECT_TRUE(fs::is_empty(tmp)) << "nothing left in TMPDIR";
  test::CommandResult bad = test::run("TMPDIR=" + tmp + " " + test::tool("amrcast-render") + " " +
                                      d + "/bow --var nosuch -o " + d + "/x.exr");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("nosuch"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find(d + "/bow"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d + "/x.exr"));
  {
    std::ofstream junk(d + "/junk.txt");
    junk << "not a FLASH file\n";
  }
  bad = test::run("TMPDIR=" + tmp + " " + test::tool("amrcast-render") + " " + d + "/junk.txt -o " +
                  d + "/x.exr");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find(d + "/junk.txt"), std::string::npos) << bad.err;
  EXPECT_TRUE(fs::is_empty(tmp)) << "nothing left after a failure either";
}

TEST_F(RenderCli, ComparesTheThreePaperCasesAgainstTheReference) {
  const std::string d = *dir_;
  ASSERT_EQ(
      render("--size 48x48 --reference --step-factor 0.25 -o " + d + "/ref.exr --force").exitCode,
      0);
  // Thresholds a few dB under what each case measures (69.8, 69.4 and 56.5 dB; max error
  // 0.0035, 0.0033, 0.028): a coarser level cap (51 and 50 dB), early termination at 0.9
  // (48 dB), averaged vertices (62 dB on the uniform form) or a step factor of 4 with adaptive
  // sampling (37 dB) all fall below.
  struct Case {
    const char* options;
    double psnr, maxError;
  };
  for (const Case& c : {Case{"--form uniform --sampling uniform", 67.5, 0.005},
                        Case{"--form adaptive --sampling uniform", 67.0, 0.005},
                        Case{"--form adaptive --sampling adaptive", 55.0, 0.04}}) {
    ASSERT_EQ(
        render("--size 48x48 " + std::string(c.options) + " -o " + d + "/c.exr --force").exitCode,
        0)
        << c.options;
    test::CommandResult cmp = test::run(test::tool("amrcast-report") + " compare --json " + d +
                                        "/ref.exr " + d + "/c.exr --diff " + d + "/diff.png");
    ASSERT_EQ(cmp.exitCode, 0) << cmp.err;
    json m = json::parse(cmp.out);
    EXPECT_GT(m["psnr"].get<double>(), c.psnr) << c.options;
    EXPECT_LT(m["max_error"].get<double>(), c.maxError) << c.options;
    EXPECT_GT(m["ssim"].get<double>(), 0.998) << c.options;
  }
  test::CommandResult same =
      test::run(test::tool("amrcast-report") + " compare " + d + "/ref.exr " + d + "/ref.exr");
  EXPECT_NE(same.out.find("PSNR inf dB"), std::string::npos) << same.out;
}

TEST_F(RenderCli, BatchRendersEveryViewOfAnOrbitOrACameraFileFromOneRead) {
  const std::string d = *dir_;
  test::CommandResult r = render("--size 40x30 --orbit 3 -o " + d + "/orbit.exr --png " + d +
                                 "/orbit.png --timings " + d + "/orbit.json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::ifstream in(d + "/orbit.json");
  const json t = json::parse(in);
  ASSERT_EQ(t["views"].size(), 3u);
  EXPECT_EQ(t["settings"]["views"], 3);
  for (int v = 0; v < 3; ++v) {
    const std::string exr = d + "/orbit-000" + std::to_string(v) + ".exr";
    EXPECT_EQ(t["views"][v]["output"], exr);
    EXPECT_TRUE(fs::exists(d + "/orbit-000" + std::to_string(v) + ".png"));
    // Each view equals a render of that camera alone.
    std::ofstream cam(d + "/one.cam");
    cam << t["views"][v]["camera_text"].get<std::string>();
    cam.close();
    ASSERT_EQ(render("--camera " + d + "/one.cam -o " + d + "/one.exr --force").exitCode, 0);
    const ImageMetrics m = compareImages(readExr(exr), readExr(d + "/one.exr"));
    EXPECT_EQ(m.maxError, 0) << "view " << v;
  }
  // The views differ: the orbit turns.
  EXPECT_GT(compareImages(readExr(d + "/orbit-0000.exr"), readExr(d + "/orbit-0001.exr")).maxError,
            0.01);
  // A camera file with two views; the blocks any view sees are loaded once.
  std::ofstream views(d + "/two.cam");
  views << "size 24x24\nview\neye 0 0 6\nview\neye 6 0 0\n";
  views.close();
  r = render("--camera " + d + "/two.cam -o " + d + "/two.exr --timings " + d + "/two.json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(fs::exists(d + "/two-0000.exr"));
  EXPECT_TRUE(fs::exists(d + "/two-0001.exr"));
  EXPECT_FALSE(fs::exists(d + "/two.exr"));
  // Outputs of every view are checked before anything is rendered.
  r = render("--camera " + d + "/two.cam -o " + d + "/two.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find(d + "/two-0000.exr: exists (use --force to replace it)"), std::string::npos)
      << r.err;
  r = render("--camera " + d + "/two.cam --orbit 4 -o " + d + "/x.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--orbit: " + d + "/two.cam already holds several views"), std::string::npos)
      << r.err;
}

// A view number in an output's file name, "%d" or "%0Nd" as ffmpeg reads frames, is filled in
// (for one view too); without one, a batch appends -NNNN. Two numbers, or one in the batch's
// single timings file, are refused.
TEST_F(RenderCli, ViewNumbersInFileNamesAreFilledInAsFfmpegReadsThem) {
  const std::string d = *dir_ + "/numbers";
  fs::create_directories(d);
  test::CommandResult r = render("--size 40x30 --orbit 3 -o " + d + "/v_%04d.exr --png " + d +
                                 "/p%d.png --timings " + d + "/t.json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  ASSERT_EQ(render("--size 40x30 -o " + d + "/one_%03d.png").exitCode, 0);
  std::set<std::string> written;
  for (const auto& e : fs::directory_iterator(d)) written.insert(e.path().filename().string());
  EXPECT_EQ(written, (std::set<std::string>{"v_0000.exr", "v_0001.exr", "v_0002.exr", "p0.png",
                                            "p1.png", "p2.png", "t.json", "one_000.png"}));
  // The names are those of the views: the timings record them, and view 2 is the orbit's third.
  std::ifstream in(d + "/t.json");
  EXPECT_EQ(json::parse(in)["views"][2]["output"], d + "/v_0002.exr");
  ASSERT_EQ(render("--size 40x30 --orbit 3 -o " + d + "/o.exr").exitCode, 0);
  EXPECT_EQ(compareImages(readExr(d + "/v_0002.exr"), readExr(d + "/o-0002.exr")).maxError, 0);
  r = render("--size 40x30 --orbit 2 -o " + d + "/a%d_%02d.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.err,
            "amrcast-render: -o: '" + d + "/a%d_%02d.exr' holds more than one view number\n");
  r = render("--size 40x30 --orbit 2 -o " + d + "/b.exr --timings " + d + "/t%d.json");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--timings: '" + d + "/t%d.json': a batch writes one timings file"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(d + "/b-0000.exr"));
}

// A batch's images are written while the next view renders. A view whose image cannot be put in
// place (a folder in the way) stops the batch with one line naming it and exit 1; the views
// before it are whole, and nothing after it, no timings and no temporary is left.
TEST_F(RenderCli, ABatchStopsAtAViewThatCannotBeWrittenWithTheViewsBeforeItWhole) {
  const std::string d = *dir_ + "/stop";
  fs::create_directories(d + "/orbit-0002.exr");
  test::CommandResult r = render("--size 40x30 --orbit 5 -o " + d + "/orbit.exr --png " + d +
                                 "/orbit.png --timings " + d + "/orbit.json --force");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.err, "amrcast-render: " + d +
                       "/orbit-0002.exr: cannot rename the finished file into place (Is a "
                       "directory)\n");
  std::set<std::string> left;
  for (const auto& e : fs::directory_iterator(d)) left.insert(e.path().filename().string());
  EXPECT_EQ(left, (std::set<std::string>{"orbit-0000.exr", "orbit-0000.png", "orbit-0001.exr",
                                         "orbit-0001.png", "orbit-0002.exr"}));
  // The views written are those of the whole batch.
  ASSERT_EQ(render("--size 40x30 --orbit 5 -o " + *dir_ + "/all.exr --force").exitCode, 0);
  for (int v = 0; v < 2; ++v) {
    const std::string n = "-000" + std::to_string(v) + ".exr";
    EXPECT_EQ(compareImages(readExr(d + "/orbit" + n), readExr(*dir_ + "/all" + n)).maxError, 0);
  }
}

TEST_F(RenderCli, ClearErrors) {
  const std::string d = *dir_;
  struct Case {
    std::string args, message;
  } cases[] = {
      {"--var temp -o " + d + "/x.exr", "--var: " + d + "/ds has no variable 'temp'"},
      {"--var pres --form uniform -o " + d + "/x.exr",
       "no uniform mesh of 'pres' (convert with --uniform)"},
      {"--form uniform --data float -o " + d + "/x.exr",
       "no uniform mesh of 'dens' (convert with --uniform-vdb)"},
      {"--tf /nonexistent.tf -o " + d + "/x.exr",
       "/nonexistent.tf: no such file (the transfer function)"},
      {"--tf rainbow -o " + d + "/x.exr",
       "--tf: 'rainbow' is neither a preset (density, contrast) nor a file (no such file)"},
      {"--size 0x5 -o " + d + "/x.exr", "--size"},
      {"--eye 1,2 -o " + d + "/x.exr", "--eye: '1,2' is not X,Y,Z"},
      {"--eye 0,0,0 --look-at 0,0,0 -o " + d + "/x.exr", "--eye and --look-at are the same point"},
      {"--max-level 9 -o " + d + "/x.exr", "--max-level must lie between 1 and 7"},
      // Given, a 0 or a negative camera number is refused, not taken as "not given".
      {"--max-level 0 -o " + d + "/x.exr", "--max-level must lie between 1 and 7"},
      {"--fov 0 -o " + d + "/x.exr", "--fov: must lie strictly between 0 and 180 degrees"},
      {"--ortho -1 -o " + d + "/x.exr", "--ortho: the width must be positive"},
      {"--step-factor 0 -o " + d + "/x.exr", "--step-factor must be a positive number"},
      {"--step-factor 1e-7 -o " + d + "/x.exr", "--step-factor 1e-07 would need"},
      {"--size 4096x4096 --max-memory 64M -o " + d + "/x.exr",
       "--max-memory: this render needs about"},
      {"--max-memory lots -o " + d + "/x.exr", "--max-memory: 'lots' is not a size"},
      {"--max-memory 0 -o " + d + "/x.exr", "--max-memory: '0' is less than one byte"},
  };
  for (const Case& c : cases) {
    test::CommandResult r = render(c.args);
    EXPECT_EQ(r.exitCode, 1) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_FALSE(fs::exists(d + "/x.exr")) << c.args;
  }
  ASSERT_EQ(render("--size 8x8 -o " + d + "/once.exr").exitCode, 0);
  test::CommandResult again = render("--size 8x8 -o " + d + "/once.exr");
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("exists (use --force to replace it)"), std::string::npos);
  test::CommandResult nods =
      test::run(test::tool("amrcast-render") + " " + d + " -o " + d + "/y.exr");
  EXPECT_EQ(nods.exitCode, 1);
  EXPECT_NE(nods.err.find("no manifest.json (not an amrcast dataset folder)"), std::string::npos)
      << nods.err;
}

}  // namespace
}  // namespace amrcast
