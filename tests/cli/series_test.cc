// Time series: many plot files into one series folder with one quantization, rendered as
// numbered frames with one camera and range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "common/image.h"
#include "dataset/float_grids.h"
#include "dataset/manifest.h"
#include "dataset/names.h"
#include "dataset/q8_cache.h"
#include "dataset/series.h"
#include "flash/flash_file.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;

std::string files(const std::string& prefix, int from, int to) {
  std::string s;
  for (int i = from; i < to; ++i) {
    char n[32];
    std::snprintf(n, sizeof n, "_hdf5_plt_cnt_%04d", i);
    s += " " + prefix + n;
  }
  return s;
}

// Every vertex of a step's 8-bit cache is the series' quantization of its float value.
void expectSeriesQuantization(const dataset::Series& s, std::size_t step) {
  const std::string dir = s.stepFolder(step);
  const dataset::Manifest m = dataset::readManifest(dir);
  const dataset::SeriesVariable& sv = *s.variable("dens");
  const dataset::Q8File q8(dataset::inFolder(dir, "dens.q8"));
  const dataset::Quantizer want =
      dataset::Quantizer::make(dataset::Mapping::kLinear, sv.vertexMin, sv.vertexMax, 0);
  ASSERT_EQ(q8.header().quantizer.min, want.min) << dir;
  ASSERT_EQ(q8.header().quantizer.max, want.max) << dir;
  std::vector<std::string> grids;
  for (int l = 0; l < m.levels; ++l) grids.push_back(dataset::levelGridName("dens", l));
  const auto vdb = dataset::openFloatGrids(dataset::inFolder(dir, dataset::kLevelsVdbFile), grids);
  const Index3 v = q8.header().brickVerts;
  std::vector<float> values(static_cast<std::size_t>(v.i * v.j * v.k));
  int wrong = 0;
  for (std::size_t b = 0; b < q8.blocks().size(); ++b) {
    const dataset::Q8Block& e = q8.blocks()[b];
    vdb->floatBox(dataset::levelGridName("dens", e.level),
                  {e.coord.i * m.blockSize.i, e.coord.j * m.blockSize.j, e.coord.k * m.blockSize.k},
                  v, values.data());
    for (std::size_t i = 0; i < values.size(); ++i)
      wrong += q8.brick(b)[i] != want.quantize(values[i]);
  }
  EXPECT_EQ(wrong, 0) << dir;
}

TEST(Series, FortyFilesConvertWithOneQuantizationAndRenderAsFortyFrames) {
  const std::string d = test::scratchDir("series");
  const std::string synth = test::tool("amrcast-synth"), convert = test::tool("amrcast-convert");
  ASSERT_EQ(test::run(synth + " sedov --series 40 --levels 3 -q -o " + d + "/run").exitCode, 0);
  // 35 files first (listed out of order: the series is in time order).
  test::CommandResult c =
      test::run(convert + files(d + "/run", 20, 35) + files(d + "/run", 0, 20) + " -o " + d + "/S");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  EXPECT_NE(c.out.find(d + "/S: 35 steps (35 converted"), std::string::npos) << c.out;
  dataset::Series s = dataset::readSeries(d + "/S");
  ASSERT_EQ(s.steps.size(), 35u);
  EXPECT_TRUE(s.oneQuantization);
  double cellMin = 1e300, cellMax = -1e300;
  for (std::size_t i = 0; i < s.steps.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(s.steps[i].time, s.steps[i - 1].time);
    }
    EXPECT_EQ(s.steps[i].dataset,
              files("run", static_cast<int>(i), static_cast<int>(i) + 1).substr(1));
    const dataset::Manifest m = dataset::readManifest(s.stepFolder(i));
    const dataset::ManifestVariable& v = *m.variable("dens");
    cellMin = std::min(cellMin, v.cellMin);
    cellMax = std::max(cellMax, v.cellMax);
  }
  EXPECT_EQ(s.variable("dens")->cellMin, cellMin);
  EXPECT_EQ(s.variable("dens")->cellMax, cellMax);
  for (std::size_t i : {0u, 17u, 34u}) expectSeriesQuantization(s, i);

  // Five more: only those are converted; the range grew, so the others are requantized.
  c = test::run(convert + files(d + "/run", 0, 40) + " -o " + d + "/S");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  EXPECT_NE(c.out.find("40 steps (5 converted"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("35 already there"), std::string::npos) << c.out;
  s = dataset::readSeries(d + "/S");
  ASSERT_EQ(s.steps.size(), 40u);
  for (std::size_t i : {3u, 36u}) expectSeriesQuantization(s, i);
  // Nothing new: nothing is converted or rewritten.
  c = test::run(convert + files(d + "/run", 38, 40) + " -o " + d + "/S");
  EXPECT_NE(c.out.find("40 steps (0 converted"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("0 requantized"), std::string::npos) << c.out;

  // 40 frames with the series' range, camera and reference length.
  test::CommandResult r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 -o " +
                                    d + "/f.exr --png " + d + "/f.png");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (int i = 0; i < 40; ++i) {
    char n[32];
    std::snprintf(n, sizeof n, "/f-%04d", i);
    EXPECT_TRUE(fs::exists(d + n + ".exr") && fs::exists(d + n + ".png")) << n;
  }
  const dataset::SeriesVariable& sv = *s.variable("dens");
  std::ostringstream range;
  range.precision(17);
  range << sv.cellMin << "," << sv.cellMax;
  std::ostringstream ref;
  ref.precision(17);
  ref << s.finestCell;
  r = test::run(test::tool("amrcast-render") + " " + s.stepFolder(7) + " --size 40 --range " +
                range.str() + " --reference-length " + ref.str() + " -o " + d + "/one.exr");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(compareImages(readExr(d + "/f-0007.exr"), readExr(d + "/one.exr")).maxError, 0);
  // --steps picks frames, named by their step.
  r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 --steps 10:30:10 -o " + d +
                "/g.exr");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  int written = 0;
  for (const auto& e : fs::directory_iterator(d))
    written += e.path().filename().string().rfind("g-", 0) == 0;
  EXPECT_EQ(written, 3);
  EXPECT_TRUE(fs::exists(d + "/g-0020.exr"));

  // amrcast-info describes the series, and --check checks every step.
  test::CommandResult info = test::run(test::tool("amrcast-info") + " --check " + d + "/S");
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("steps:         40, 3D, blocks of 8x8x8 cells"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("quantization:  one over the whole series"), std::string::npos);
  // A damaged frame is reported; the others are written; exit 1.
  fs::resize_file(s.stepFolder(5) + "/dens.q8", 1000);
  info = test::run(test::tool("amrcast-info") + " --check " + d + "/S");
  EXPECT_EQ(info.exitCode, 1);
  EXPECT_NE(info.err.find("run_hdf5_plt_cnt_0005/dens.q8"), std::string::npos) << info.err;
  r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 --steps 4:6 -o " + d +
                "/h.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("amrcast-render: frame 5 (run_hdf5_plt_cnt_0005): "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1 of 3 frames failed; the others are written"), std::string::npos);
  EXPECT_TRUE(fs::exists(d + "/h-0004.exr") && fs::exists(d + "/h-0006.exr"));
  EXPECT_FALSE(fs::exists(d + "/h-0005.exr"));
  r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 --steps 5 -o " + d +
                "/i.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("amrcast-render: the one frame failed\n"), std::string::npos) << r.err;
  // A frame is written while the next one renders: one that cannot be put in place (a folder in
  // the way) is reported as a failed frame, with its timings; the frames around it are written.
  fs::create_directories(d + "/j-0007.exr");
  r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 --steps 6:8 -o " + d +
                "/j.exr --timings " + d + "/j.json --force");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.err, "amrcast-render: frame 7 (run_hdf5_plt_cnt_0007): " + d +
                       "/j-0007.exr: cannot rename the finished file into place (Is a directory)\n"
                       "amrcast-render: 1 of 3 frames failed; the others are written\n");
  for (const char* n : {"/j-0006", "/j-0008"}) {
    EXPECT_TRUE(fs::exists(d + n + ".exr") && fs::exists(d + n + ".json")) << n;
  }
  EXPECT_FALSE(fs::exists(d + "/j-0007.json"));
  EXPECT_EQ(compareImages(readExr(d + "/j-0008.exr"), readExr(d + "/f-0008.exr")).maxError, 0);
  // The frames' failures come in their order: frame 4's write, then frame 5's damaged data.
  fs::create_directories(d + "/k-0004.exr");
  r = test::run(test::tool("amrcast-render") + " " + d + "/S --size 40 --steps 4:5 -o " + d +
                "/k.exr --force");
  EXPECT_EQ(r.exitCode, 1);
  const std::size_t write4 = r.err.find("amrcast-render: frame 4 (run_hdf5_plt_cnt_0004): " + d +
                                        "/k-0004.exr: cannot rename");
  const std::size_t read5 = r.err.find("amrcast-render: frame 5 (run_hdf5_plt_cnt_0005): ");
  EXPECT_NE(write4, std::string::npos) << r.err;
  EXPECT_NE(read5, std::string::npos) << r.err;
  EXPECT_LT(write4, read5) << r.err;
  EXPECT_NE(r.err.find("amrcast-render: all 2 frames failed\n"), std::string::npos) << r.err;
}

// A file that fails to convert is named; the others make the series; exit 1.
TEST(Series, AFileThatFailsIsNamedAndTheOthersAreKept) {
  const std::string d = test::scratchDir("series-fail");
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " sedov --series 3 --levels 2 -q -o " + d + "/run")
          .exitCode,
      0);
  flash::FlashData fd = flash::readFlash(d + "/run_hdf5_plt_cnt_0002");
  fd.hierarchy.variable("dens")->data[5] = std::numeric_limits<float>::quiet_NaN();
  flash::WriteOptions w;
  w.time = 1;  // the last step
  flash::writeFlash(d + "/run_nan", fd.hierarchy, w);
  test::CommandResult c = test::run(test::tool("amrcast-convert") + " -q" +
                                    files(d + "/run", 0, 3) + " " + d + "/run_nan -o " + d + "/S");
  EXPECT_EQ(c.exitCode, 1);
  EXPECT_NE(
      c.err.find("amrcast-convert: " + d + "/run_nan: block 1: variable 'dens' has 1 NaN/Inf"),
      std::string::npos)
      << c.err;
  EXPECT_NE(c.err.find("files failed; the series holds the 3 others"), std::string::npos) << c.err;
  const dataset::Series s = dataset::readSeries(d + "/S");
  EXPECT_EQ(s.steps.size(), 3u);
  EXPECT_TRUE(s.oneQuantization);
  EXPECT_FALSE(fs::exists(d + "/S/run_nan"));
}

// --range-per-file keeps each file's own quantizer.
TEST(Series, RangePerFileKeepsEachFilesQuantizer) {
  const std::string d = test::scratchDir("series-per-file");
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " sedov --series 3 --levels 2 -q -o " + d + "/run")
          .exitCode,
      0);
  test::CommandResult c = test::run(test::tool("amrcast-convert") + files(d + "/run", 0, 3) +
                                    " --range-per-file -o " + d + "/S");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  const dataset::Series s = dataset::readSeries(d + "/S");
  EXPECT_FALSE(s.oneQuantization);
  const double a = dataset::Q8File(s.stepFolder(0) + "/dens.q8").header().quantizer.max;
  const double b = dataset::Q8File(s.stepFolder(2) + "/dens.q8").header().quantizer.max;
  EXPECT_NE(a, b);
  EXPECT_EQ(a, dataset::readManifest(s.stepFolder(0)).variable("dens")->vertexMax);
}

// A conversion killed midway leaves a series whose every listed step is complete; running it
// again finishes it.
TEST(Series, AKilledConversionLeavesAValidSeries) {
  const std::string d = test::scratchDir("series-kill");
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " sedov --series 40 --levels 3 -q -o " + d + "/run")
          .exitCode,
      0);
  const std::string cmd =
      test::tool("amrcast-convert") + " -q" + files(d + "/run", 0, 40) + " --jobs 1 -o " + d + "/S";
  test::CommandResult k = test::run("bash -c '" + cmd + " & pid=$!; while [ ! -s " + d +
                                    "/S/series.json ]; do sleep 0.01; done; sleep 0.3; kill -9 "
                                    "$pid; wait $pid; echo $?'");
  EXPECT_NE(k.out.find("137"), std::string::npos) << k.out << k.err;  // killed, not finished
  const dataset::Series s = dataset::readSeries(d + "/S");
  ASSERT_GE(s.steps.size(), 1u);
  ASSERT_LT(s.steps.size(), 40u);
  for (std::size_t i = 0; i < s.steps.size(); ++i) {
    EXPECT_NO_THROW(dataset::readManifest(s.stepFolder(i))) << i;
    EXPECT_NO_THROW(dataset::Q8File(s.stepFolder(i) + "/dens.q8")) << i;
  }
  test::CommandResult r =
      test::run(test::tool("amrcast-render") + " " + d + "/S --size 24 -o " + d + "/f.exr");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  test::CommandResult again =
      test::run(test::tool("amrcast-convert") + files(d + "/run", 0, 40) + " -o " + d + "/S");
  ASSERT_EQ(again.exitCode, 0) << again.err;
  // Every step series.json listed is kept. So may be one more: a step's folder is complete
  // before series.json is rewritten to list it, and the kill can fall between the two.
  const std::size_t at = again.out.find(" already there");
  ASSERT_NE(at, std::string::npos) << again.out;
  const std::size_t from = again.out.find_last_of(", ", at - 1) + 1;
  const std::size_t kept = std::stoul(again.out.substr(from, at - from));
  EXPECT_GE(kept, s.steps.size()) << again.out;
  EXPECT_LE(kept, s.steps.size() + 1) << again.out;
  EXPECT_TRUE(dataset::readSeries(d + "/S").oneQuantization);
  for (const auto& e : fs::directory_iterator(d + "/S"))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// Files that do not belong together are refused by name, before anything is written.
TEST(Series, MismatchedFilesAndOptionsAreRefused) {
  const std::string d = test::scratchDir("series-bad");
  const std::string synth = test::tool("amrcast-synth"), convert = test::tool("amrcast-convert");
  ASSERT_EQ(test::run(synth + " sedov --series 2 --levels 2 -q -o " + d + "/a").exitCode, 0);
  ASSERT_EQ(test::run(synth + " sedov --levels 2 --block-size 16 -q -o " + d + "/big").exitCode, 0);
  ASSERT_EQ(test::run(synth + " sedov --dims 2 --levels 2 -q -o " + d + "/flat").exitCode, 0);
  struct Bad {
    std::string args, message;
  } bad[] = {
      {files(d + "/a", 0, 2) + " " + d + "/big -o " + d + "/S",
       d + "/big: blocks of 16x16x16 cells, but " + d +
           "/a_hdf5_plt_cnt_0000 has 8x8x8: a series has one block size"},
      {files(d + "/a", 0, 2) + " " + d + "/flat -o " + d + "/S",
       d + "/flat: a 2D file, but " + d +
           "/a_hdf5_plt_cnt_0000 is 3D: a series has one dimensionality"},
      {files(d + "/a", 0, 1) + " --jobs 2 -o " + d + "/S",
       "--jobs: has no effect on one file (it applies to a series)"},
  };
  for (const Bad& b : bad) {
    test::CommandResult r = test::run(convert + " " + b.args);
    EXPECT_EQ(r.exitCode, 1) << b.args;
    EXPECT_EQ(r.err, "amrcast-convert: " + b.message + "\n") << b.args;
    EXPECT_FALSE(fs::exists(d + "/S"));
  }
  ASSERT_EQ(test::run(convert + " -q" + files(d + "/a", 0, 2) + " -o " + d + "/S").exitCode, 0);
  struct BadRender {
    std::string args, message;
  } badRender[] = {{"--steps 1:5", "--steps: '1:5' is not within the series' steps 0..1"},
                   {"--steps 1:0", "--steps: '1:0' is not within the series' steps 0..1"},
                   {"--steps x", "--steps: 'x' is not A, A:B or A:B:S (S >= 1)"},
                   {"--orbit 3", "--orbit: has no effect on a series (one view per step)"}};
  for (const BadRender& b : badRender) {
    test::CommandResult r =
        test::run(test::tool("amrcast-render") + " " + d + "/S " + b.args + " -o " + d + "/f.exr");
    EXPECT_EQ(r.exitCode, 1) << b.args;
    EXPECT_EQ(r.err, "amrcast-render: " + b.message + "\n") << b.args;
  }
  test::CommandResult r = test::run(test::tool("amrcast-render") + " " + d +
                                    "/S/a_hdf5_plt_cnt_0000 --steps 0 -o " + d + "/f.exr");
  EXPECT_EQ(r.err,
            "amrcast-render: --steps: has no effect on a dataset folder (it picks a series' "
            "frames)\n");
}

}  // namespace
}  // namespace amrcast
