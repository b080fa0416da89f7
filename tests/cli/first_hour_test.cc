// A new user's first hour (docs/robustness.md, "Pictures and messages"): colour maps and bars,
// colour semantics, outputs by extension and committed together, warnings, messages, the
// overlay's choices, reports that refuse mixed runs, and derived variables.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/image.h"
#include "render/colorbar.h"
#include "render/colormap.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class FirstHour : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(test::scratchDir("first-hour"));
    const std::string d = *dir_;
    ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + d + "/bow").exitCode, 0);
    test::CommandResult c = test::run(test::tool("amrcast-convert") + " -q " + d + "/bow -o " + d +
                                      "/ds --derive 'vmag=sqrt(velx^2+vely^2+velz^2)'");
    ASSERT_EQ(c.exitCode, 0) << c.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::CommandResult render(const std::string& args) {
    return test::run(test::tool("amrcast-render") + " " + *dir_ + "/ds " + args);
  }
  static json manifest() {
    std::ifstream in(*dir_ + "/ds/manifest.json");
    return json::parse(in);
  }
  static std::string* dir_;
};
std::string* FirstHour::dir_ = nullptr;

bool isPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::string(magic + 1, 3) == "PNG";
}

TEST_F(FirstHour, TheOutputFormatFollowsTheExtension) {
  const std::string d = *dir_;
  ASSERT_EQ(render("--size 32x24 -o " + d + "/ext.png").exitCode, 0);
  EXPECT_TRUE(isPng(d + "/ext.png"));
  const Image8 png = readPng(d + "/ext.png");
  EXPECT_EQ(png.width, 32);
  EXPECT_EQ(png.height, 24);
  test::CommandResult jpg = render("--size 8x8 -o " + d + "/x.jpg");
  EXPECT_EQ(jpg.exitCode, 1);
  EXPECT_NE(jpg.err.find("-o: '" + d + "/x.jpg' has no known image extension"), std::string::npos)
      << jpg.err;
  EXPECT_FALSE(fs::exists(d + "/x.jpg"));
  // --png-alpha keeps the transparent background.
  ASSERT_EQ(render("--size 32x24 -o " + d + "/alpha.png --png-alpha").exitCode, 0);
  const Image8 a = readPng(d + "/alpha.png");
  ASSERT_EQ(a.channels, 4);
  EXPECT_EQ(a.pixel(0, 0)[3], 0);  // a corner ray misses the domain
}

TEST_F(FirstHour, AnImagesOutputsAppearTogetherOrNotAtAll) {
  const std::string d = *dir_;
  // The PNG cannot be put in place (a folder is in the way): no EXR, no timings either.
  fs::create_directories(d + "/blocked.png");
  test::CommandResult png = render("--size 8x8 -o " + d + "/t1.exr --png " + d +
                                   "/blocked.png --timings " + d + "/t1.json --force");
  EXPECT_EQ(png.exitCode, 1);
  EXPECT_NE(png.err.find(d + "/blocked.png: cannot rename"), std::string::npos) << png.err;
  EXPECT_FALSE(fs::exists(d + "/t1.exr"));
  EXPECT_FALSE(fs::exists(d + "/t1.json"));
  // And the other way round: a failed EXR leaves no PNG.
  fs::create_directories(d + "/blocked.exr");
  test::CommandResult exr =
      render("--size 8x8 -o " + d + "/blocked.exr --png " + d + "/t2.png --force");
  EXPECT_EQ(exr.exitCode, 1);
  EXPECT_FALSE(fs::exists(d + "/t2.png"));
  // A missing folder is found before the render, and messages name the user's path.
  test::CommandResult nodir = render("--size 8x8 -o " + d + "/t3.exr --png " + d + "/no/t3.png");
  EXPECT_EQ(nodir.exitCode, 1);
  EXPECT_NE(nodir.err.find(d + "/no/t3.png: cannot write into"), std::string::npos) << nodir.err;
  EXPECT_EQ(nodir.err.find(".tmp-"), std::string::npos) << nodir.err;
  EXPECT_FALSE(fs::exists(d + "/t3.exr"));
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
}

// A constant field seen face-on through opaque grey 0.5 (display value) gives PNG 128: colours
// are sRGB display values, composited in linear light and encoded back.
TEST_F(FirstHour, AGreyOfOneHalfIs128InThePng) {
  const std::string d = *dir_;
  const std::string file = d + "/slab";
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " slab -q -o " + file).exitCode, 0);
  const std::vector<double> dens = test::readDoubles(file, "dens");
  test::replaceDoubles(file, "dens", test::shapeOf(file, "dens"),
                       std::vector<double>(dens.size(), 3.0), true);
  ASSERT_EQ(
      test::run(test::tool("amrcast-convert") + " -q " + file + " -o " + d + "/const").exitCode, 0);
  for (const std::string range : {" --range 2,4", ""}) {  // default: the constant is mid-map
    test::CommandResult r =
        test::run(test::tool("amrcast-render") + " " + d + "/const --cmap grey --opacity flat:1" +
                  range + " --ortho 1 --eye 0,0,5 --look-at 0,0,0 --up 0,1,0 --size 16x16 -o " + d +
                  "/grey.png --force");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const Image8 png = readPng(d + "/grey.png");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(png.pixel(8, 8)[c], 128, 1) << range;
  }
  // The EXR stays linear and says so.
  ASSERT_EQ(test::run(test::tool("amrcast-render") + " " + d +
                      "/const --cmap grey --opacity flat:1 --range 2,4 --ortho 1 --eye 0,0,5 "
                      "--look-at 0,0,0 --up 0,1,0 --size 16x16 -o " +
                      d + "/grey.exr")
                .exitCode,
            0);
  std::map<std::string, std::string> attrs;
  const Image exr = readExr(d + "/grey.exr", &attrs);
  EXPECT_NEAR(exr.pixel(8, 8)[0], 0.214 * exr.pixel(8, 8)[3], 0.002);
  EXPECT_NE(attrs["amrcast:color_space"].find("linear light"), std::string::npos);
}

TEST_F(FirstHour, LogColourBarsOnPositiveVariablesAndRefusalsOnSignedOnes) {
  const std::string d = *dir_;
  const render::Colormap& viridis = render::colormap("viridis");
  int positive = 0, signedOnes = 0;
  const json m = manifest();
  for (const json& v : m["variables"]) {
    const std::string name = v["name"];
    const double lo = v["cell_min"];
    const std::string out = d + "/bar-" + name + ".png";
    test::CommandResult r =
        render("--var " + name + " --cmap viridis --scale log --colorbar --size 96x80 -o " + out);
    if (lo <= 0) {
      ++signedOnes;
      EXPECT_EQ(r.exitCode, 1) << name;
      EXPECT_NE(r.err.find("--scale log: '" + name + "' has cell values in ["), std::string::npos)
          << r.err;
      EXPECT_FALSE(fs::exists(out));
      continue;
    }
    ++positive;
    ASSERT_EQ(r.exitCode, 0) << name << ": " << r.err;
    const Image8 png = readPng(out);
    const render::ColorbarLayout l = render::colorbarLayout(96, 80);
    ASSERT_EQ(png.width, 96 + l.panelWidth);
    const int x = (l.barX0 + l.barX1) / 2;
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(png.pixel(x, l.barY0)[c], std::lround(viridis.colors.back()[c] * 255)) << name;
      EXPECT_EQ(png.pixel(x, l.barY1)[c], std::lround(viridis.colors.front()[c] * 255)) << name;
    }
    // Some tick label's ink lies right of the bar.
    int ink = 0;
    for (int y = l.barY0; y <= l.barY1; ++y)
      for (int xx = l.barX1 + 2; xx < png.width; ++xx) ink += png.pixel(xx, y)[0] > 128;
    EXPECT_GT(ink, 20) << name;
  }
  EXPECT_EQ(positive, 4);  // dens, pres, magy and the derived vmag
  EXPECT_EQ(signedOnes, 5);
}

TEST_F(FirstHour, WarningsSaveAWastedRender) {
  const std::string d = *dir_;
  struct Case {
    std::string args, warning;
  } cases[] = {
      {"--tf density --range 10,20", "outside the cell range of 'dens'"},
      {"--cmap grey --opacity flat:0", "transparent over the cell range of 'dens'"},
      {"--cmap grey --opacity flat:1", "opaque over the cell range of 'dens'"},
      {"--eye 0,0,-5 --look-at 0,0,-10", "the view misses the domain"},
  };
  for (const Case& c : cases) {
    test::CommandResult r = render(c.args + " --size 8x8 -o " + d + "/warn.png --force");
    EXPECT_EQ(r.exitCode, 0) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("amrcast-render: warning: ", 0), 0u) << c.args << " -> " << r.err;
    EXPECT_NE(r.err.find(c.warning), std::string::npos) << c.args << " -> " << r.err;
  }
  test::CommandResult quiet = render("--size 8x8 -o " + d + "/warn.png --force");
  EXPECT_EQ(quiet.err, "");
}

TEST_F(FirstHour, PresetsSpanTheCellRangeNotTheExtrapolatedVertexRange) {
  const std::string d = *dir_;
  ASSERT_EQ(render("--var pres --tf contrast --size 8x8 -o " + d + "/pres.exr").exitCode, 0);
  std::map<std::string, std::string> attrs;
  readExr(d + "/pres.exr", &attrs);
  double first = 0;
  std::istringstream(attrs["amrcast:transfer_function"]) >> first;
  double cellMin = 0;
  const json m = manifest();
  for (const json& v : m["variables"])
    if (v["name"] == "pres") cellMin = v["cell_min"];
  EXPECT_NEAR(first, cellMin, 1e-6 * std::fabs(cellMin));
}

TEST_F(FirstHour, ALogQuantizedVariableIsColouredOnALogScale) {
  const std::string d = *dir_;
  ASSERT_EQ(test::run(test::tool("amrcast-convert") + " -q " + d + "/bow -o " + d +
                      "/logds --vars dens --quantize log")
                .exitCode,
            0);
  for (const std::string scale : {"", " --scale linear"}) {
    ASSERT_EQ(test::run(test::tool("amrcast-render") + " " + d + "/logds --size 8x8 --force -o " +
                        d + "/log.exr" + scale)
                  .exitCode,
              0);
    std::map<std::string, std::string> attrs;
    readExr(d + "/log.exr", &attrs);
    EXPECT_EQ(attrs["amrcast:transfer_function"].rfind("scale log\n", 0) == 0, scale.empty())
        << scale;
  }
  // --colormap is --cmap.
  EXPECT_EQ(render("--colormap viridis --size 8x8 -o " + d + "/alias.png").exitCode, 0);
}

TEST_F(FirstHour, MessagesNameWhatIsWrongAndOptionsWithoutEffectAreRefused) {
  const std::string d = *dir_;
  const std::string o = " --size 8x8 -o " + d + "/m.png";
  struct Case {
    std::string args, message;
    int code;
  } cases[] = {
      {"--cmpa viridis" + o, "unknown option --cmpa (did you mean --cmap?)", 109},
      {"--opactiy ramp" + o, "unknown option --opactiy (did you mean --opacity?)", 109},
      {"--cmap rainbow" + o, "--cmap: no colour map 'rainbow' (cividis, coolwarm, grey,", 1},
      {"--var density" + o, "has no variable 'density' (it has: dens, pres, velx,", 1},
      {"--tf " + d + "/none.tf" + o, d + "/none.tf: no such file", 1},
      {"--compositor radix-k" + o, "--compositor: has no effect in one process", 1},
      {"--subdomains equal" + o, "--subdomains: has no effect in one process", 1},
      {"--ortho 3 --fov 20" + o, "--fov: has no effect with --ortho", 1},
      {"--orbit 0" + o, "--orbit must lie between 1 and 100000", 1},
      {"--background 255,255,255" + o,
       "--background: '255,255,255' must be R,G,B with each in [0,1]", 1},
      {"--half" + o, "--half: has no effect without an EXR output", 1},
      {"--colorbar --size 8x8 -o " + d + "/m.exr", "--colorbar: has no effect without a PNG", 1},
      {"--png-alpha --background 1,1,1" + o, "--background: has no effect with --png-alpha", 1},
      {"--overlay-color 1,0,0,1" + o, "--overlay-color: has no effect without --overlay", 1},
      {"--overlay blocks:3" + o, "--overlay: 'blocks:3' is not blocks:LMIN-LMAX", 1},
      {"--overlay blocks --overlay-color 1,0,0" + o, "--overlay-color: '1,0,0' is not R,G,B,A", 1},
      {"--opacity peaks:" + o, "--opacity: 'peaks:' is not ramp[:A], flat:A or peaks:", 1},
      {"--opacity flat:2" + o, "--opacity: 2 is not an opacity in [0, 1]", 1},
      {"--range 4,1" + o, "--range: LO must be less than HI", 1},
      {"--reference --data q8" + o, "--data: has no effect with --reference", 1},
  };
  for (const Case& c : cases) {
    test::CommandResult r = render(c.args);
    EXPECT_EQ(r.exitCode, c.code) << c.args << " -> " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << " -> " << r.err;
    EXPECT_FALSE(fs::exists(d + "/m.png")) << c.args;
  }
  // Levels count from 1: -v shows the level cap actually used.
  test::CommandResult v = render("-v" + o);
  EXPECT_EQ(v.exitCode, 0) << v.err;
  EXPECT_NE(v.err.find("--max-level 7"), std::string::npos) << v.err;
}

TEST_F(FirstHour, TheOverlayDrawsTheChosenLevelsInTheChosenColour) {
  const std::string d = *dir_;
  // Pure red edges over a transparent volume: count the pixels they colour.
  auto redPixels = [&](const std::string& overlay) {
    const std::string out = d + "/overlay.exr";
    test::CommandResult r = render("--cmap grey --opacity flat:0 --size 96x96 --overlay " +
                                   overlay + " --overlay-color 1,0,0,1 -o " + out + " --force");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    const Image img = readExr(out);
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const float* p = img.pixel(x, y);
        n += p[0] > 0.5f && p[1] < 0.01f && p[2] < 0.01f;
      }
    return n;
  };
  // A transparent transfer function shows no block, so only "all" draws.
  EXPECT_EQ(redPixels("blocks"), 0);
  const int all = redPixels("all");
  EXPECT_GT(all, 200);
  // The opaque default shows blocks; a level range draws a subset of them.
  auto defaultRed = [&](const std::string& overlay) {
    const std::string out = d + "/overlay2.exr";
    EXPECT_EQ(render("--size 96x96 --overlay " + overlay + " --overlay-color 1,0,0,1 -o " + out +
                     " --force")
                  .exitCode,
              0);
    const Image img = readExr(out);
    int n = 0;
    for (std::size_t i = 0; i < img.rgba.size(); i += 4)
      n += img.rgba[i] > 0.5f && img.rgba[i + 1] < 0.05f;
    return n;
  };
  const int blocks = defaultRed("blocks");
  const int coarse = defaultRed("blocks:1-4");
  EXPECT_GT(blocks, coarse);
  EXPECT_GT(coarse, 0);
}

TEST_F(FirstHour, ReportsRefuseMixedRuns) {
  const std::string d = *dir_;
  ASSERT_EQ(render("--size 16x16 -o " + d + "/r1.exr --timings " + d + "/r1.json").exitCode, 0);
  ASSERT_EQ(
      render("--size 16x16 --tf contrast -o " + d + "/r2.exr --timings " + d + "/r2.json").exitCode,
      0);
  ASSERT_EQ(render("--size 16x16 --step-factor 2 -o " + d + "/r3.exr --timings " + d + "/r3.json")
                .exitCode,
            0);
  const std::string report = test::tool("amrcast-report");
  const std::string ref = " --reference " + d + "/r1.exr";
  test::CommandResult tf =
      test::run(report + " tradeoff " + d + "/r1.json " + d + "/r2.json" + ref);
  EXPECT_EQ(tf.exitCode, 1);
  EXPECT_NE(tf.err.find("the runs differ in their transfer function: "), std::string::npos)
      << tf.err;
  EXPECT_EQ(test::run(report + " tradeoff " + d + "/r1.json " + d + "/r3.json" + ref).exitCode, 0);
  test::CommandResult scaling = test::run(report + " scaling " + d + "/r1.json " + d + "/r3.json");
  EXPECT_EQ(scaling.exitCode, 1);
  EXPECT_NE(scaling.err.find("the runs differ in their settings (other than P): "),
            std::string::npos)
      << scaling.err;
  EXPECT_EQ(
      test::run(report + " scaling --allow-mixed " + d + "/r1.json " + d + "/r3.json").exitCode, 0);
}

TEST_F(FirstHour, ADerivedVariableIsComputedRecordedAndRendered) {
  const std::string d = *dir_;
  const std::vector<double> vx = test::readDoubles(d + "/bow", "velx"),
                            vy = test::readDoubles(d + "/bow", "vely"),
                            vz = test::readDoubles(d + "/bow", "velz");
  const std::vector<int> node = test::readInts(d + "/bow", "node type");
  const std::size_t cells = vx.size() / node.size();
  double most = 0;
  for (std::size_t b = 0; b < node.size(); ++b) {
    if (node[b] != 1) continue;  // leaves
    for (std::size_t c = b * cells; c < (b + 1) * cells; ++c)
      most = std::max(most, std::sqrt(vx[c] * vx[c] + vy[c] * vy[c] + vz[c] * vz[c]));
  }
  bool found = false;
  const json m = manifest();
  for (const json& v : m["variables"]) {
    if (v["name"] != "vmag") continue;
    found = true;
    EXPECT_EQ(v["derived"], "sqrt(velx^2+vely^2+velz^2)");
    EXPECT_NEAR(v["cell_max"].get<double>(), most, 1e-6 * most);
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(render("--var vmag --cmap magma --size 16x16 -o " + d + "/vmag.png").exitCode, 0);
  struct Case {
    std::string derive, message;
  } bad[] = {
      {"vmag", "--derive: 'vmag' is not NAME=EXPRESSION"},
      {"dens=2*pres", "--derive: 'dens' is already a variable of the file"},
      {"t=temp*2", "--derive: t uses 'temp', which is not a cell variable of the file"},
      {"t=sqrt(dens", "--derive: t = sqrt(dens: "},
      {"t=3", "uses no variable"},
  };
  for (const Case& c : bad) {
    test::CommandResult r = test::run(test::tool("amrcast-convert") + " -q " + d + "/bow -o " + d +
                                      "/bad-derive --derive '" + c.derive + "'");
    EXPECT_EQ(r.exitCode, 1) << c.derive;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.derive << " -> " << r.err;
    EXPECT_FALSE(fs::exists(d + "/bad-derive"));
  }
}

}  // namespace
}  // namespace amrcast
