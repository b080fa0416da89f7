// amrcast-info and amrcast-synth as a user runs them: the real FLASH files, the default bow
// shock, --help, and refusing to overwrite.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

using nlohmann::json;

json infoJson(const std::string& path) {
  test::CommandResult r = test::run(test::tool("amrcast-info") + " --json '" + path + "'");
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return json::parse(r.out);
}

TEST(InfoCli, Flash44SedovPlotFile) {
  json j = infoJson(test::dataFile("sedov2d_flash44_hdf5_plt_cnt_0005"));
  EXPECT_EQ(j["blocks"], 517);
  EXPECT_EQ(j["leaves"], 388);
  EXPECT_EQ(j["levels"], 6);
  EXPECT_EQ(j["level_min"], 1);
  EXPECT_EQ(j["level_max"], 6);
  EXPECT_EQ(j["block_size"], json({8, 8, 1}));
  EXPECT_EQ(j["dimensionality"], 2);
  EXPECT_EQ(j["variables"], json({"dens", "pres", "temp"}));
  EXPECT_EQ(j["precision"], "float32");
  EXPECT_EQ(j["file_type"], "plot");
  EXPECT_EQ(j["format_version"], 9);
  EXPECT_EQ(j["flash_version"], "FLASH 4.4");
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["volume_tools"], "maps");
}

TEST(InfoCli, Flash31NeiTestCheckpoint) {
  json j = infoJson(test::dataFile("neitest1d_flash31_hdf5_chk_0014"));
  EXPECT_EQ(j["blocks"], 27);
  EXPECT_EQ(j["leaves"], 16);
  EXPECT_EQ(j["levels"], 6);
  EXPECT_EQ(j["block_size"], json({8, 1, 1}));
  EXPECT_EQ(j["dimensionality"], 1);
  EXPECT_EQ(j["variable_count"], 192);
  EXPECT_EQ(j["variables"][0], "dens");
  EXPECT_EQ(j["variables"][1], "eint");
  EXPECT_EQ(j["precision"], "float64");
  EXPECT_EQ(j["file_type"], "checkpoint");
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["volume_tools"], "needs a 2D or 3D dataset");
  // The densities are tiny (2e-16 .. 1.4e-14): ranges must survive.
  const double lo = j["ranges"][0]["min"], hi = j["ranges"][0]["max"];
  EXPECT_GT(lo, 1e-16);
  EXPECT_LT(hi, 2e-14);
  EXPECT_GT(hi, lo);
}

TEST(InfoCli, DefaultBowShock) {
  const std::string path = test::scratchDir("info") + "/bow";
  test::CommandResult s = test::run(test::tool("amrcast-synth") + " bowshock -o " + path);
  ASSERT_EQ(s.exitCode, 0) << s.err;
  json j = infoJson(path);
  EXPECT_EQ(j["blocks"], 361);
  EXPECT_EQ(j["leaves"], 316);
  EXPECT_EQ(j["levels"], 7);
  EXPECT_EQ(j["block_size"], json({8, 8, 8}));
  EXPECT_EQ(j["variable_count"], 8);
  EXPECT_EQ(j["variables"], json({"dens", "pres", "velx", "vely", "velz", "magx", "magy", "magz"}));
  EXPECT_EQ(j["uniform"]["cells"], json({512, 512, 512}));
  EXPECT_EQ(j["dimensionality"], 3);
  EXPECT_EQ(j["valid"], true);
  test::CommandResult check = test::run(test::tool("amrcast-info") + " --check " + path);
  EXPECT_EQ(check.exitCode, 0);
  EXPECT_NE(check.out.find("valid:         yes"), std::string::npos);
}

// Ranges are over the leaves' cells: a parent holding a stale value outside them (FLASH's node
// type 3 blocks may) changes nothing.
TEST(InfoCli, RangesAreOverLeavesOnly) {
  synth::SlabOptions so;
  so.levels = 2;
  Hierarchy h = synth::slab(so);
  int parent = -1;
  for (std::size_t b = 0; b < h.blocks.size() && parent < 0; ++b)
    if (!h.blocks[b].leaf) parent = static_cast<int>(b);
  ASSERT_GE(parent, 0);
  h.variables[0].data[static_cast<std::size_t>(parent) * h.cellsPerBlock()] = 1e9f;
  const std::string path = test::scratchDir("info-ranges") + "/stale";
  flash::writeFlash(path, h);
  const test::CommandResult r = test::run(test::tool("amrcast-info") + " --json " + path);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["ranges"][0]["name"], "dens");
  EXPECT_EQ(j["ranges"][0]["max"], 1.0);
  EXPECT_EQ(j["ranges"][0]["min"], 0.0);
}

// Face-centred variables and particles beside the cell data: listed by info, skipped by convert
// with one note.
TEST(InfoCli, FaceCentredVariablesAndParticlesAreListedAndSkipped) {
  const std::string d = test::scratchDir("extras");
  const std::string file = d + "/extras";
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " random -q --levels 2 -o " + file).exitCode,
            0);
  std::vector<unsigned long long> shape = test::shapeOf(file, "dens");
  shape.back() += 1;  // one more face than cells along x
  std::size_t n = 1;
  for (unsigned long long s : shape) n *= s;
  for (const char* fc : {"fcx1", "fcy1", "fcz1"})
    test::replaceDoubles(file, fc, shape, std::vector<double>(n, 0.5), false);
  test::replaceDoubles(file, "tracer particles", {100, 12}, std::vector<double>(1200, 1.0), false);
  test::CommandResult info = test::run(test::tool("amrcast-info") + " " + file);
  ASSERT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("face-centred:  fcx1, fcy1, fcz1 (not converted)"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("particles:     tracer particles (100, 12) (not converted)"),
            std::string::npos)
      << info.out;
  test::CommandResult conv =
      test::run(test::tool("amrcast-convert") + " " + file + " -o " + d + "/ds");
  ASSERT_EQ(conv.exitCode, 0) << conv.err;
  EXPECT_EQ(conv.err,
            "amrcast-convert: note: " + file +
                " also holds face-centred variables (fcx1, fcy1, fcz1) and particles (tracer "
                "particles (100, 12)): skipped; only cell-centred variables are converted\n");
}

TEST(InfoCli, HelpExplainsTheOptions) {
  test::CommandResult r = test::run(test::tool("amrcast-info") + " --help");
  EXPECT_EQ(r.exitCode, 0);
  EXPECT_NE(r.out.find("--check"), std::string::npos);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
  test::CommandResult s = test::run(test::tool("amrcast-synth") + " --help");
  EXPECT_EQ(s.exitCode, 0);
  EXPECT_NE(s.out.find("bowshock"), std::string::npos);
}

TEST(SynthCli, RefusesToOverwriteWithoutForceAndRejectsImpossibleTrees) {
  const std::string path = test::scratchDir("synth") + "/slab";
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " slab -q -o " + path).exitCode, 0);
  test::CommandResult again = test::run(test::tool("amrcast-synth") + " slab -o " + path);
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("exists (use --force"), std::string::npos) << again.err;
  EXPECT_EQ(test::run(test::tool("amrcast-synth") + " slab -q --force -o " + path).exitCode, 0);
  test::CommandResult bad =
      test::run(test::tool("amrcast-synth") + " bowshock --blocks 9 -o " + path + "x");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("cannot build a balanced bow shock of exactly 9 blocks"),
            std::string::npos)
      << bad.err;
  test::CommandResult size =
      test::run(test::tool("amrcast-synth") + " random --block-size 7 -o " + path + "y");
  EXPECT_EQ(size.exitCode, 1);
  EXPECT_NE(size.err.find("--block-size"), std::string::npos);
  // Counts are checked before anything is built: a given 0 is not the default, and a mistyped
  // --roots 1000 (10⁹ roots) is refused at once instead of running towards out-of-memory.
  for (const auto& [args, message] :
       {std::pair<std::string, std::string>{"bowshock --levels 0",
                                            "--levels: Value 0 not in range"},
        {"random --blocks 0", "--blocks: Value 0 not in range"},
        {"random --roots 2x0", "--roots: every axis needs at least"},
        {"random --block-size 1000", "--block-size: 1000000000 cells a block, more than"},
        {"random --roots 1000", "--roots: 1000000000 root blocks, more than 4194304"}}) {
    test::CommandResult r =
        test::run("timeout 20 " + test::tool("amrcast-synth") + " " + args + " -o " + path + "z");
    EXPECT_NE(r.exitCode, 0) << args;
    EXPECT_NE(r.exitCode, 124) << args << ": timed out";
    EXPECT_NE(r.err.find(message), std::string::npos) << args << " -> " << r.err;
    EXPECT_FALSE(std::filesystem::exists(path + "z")) << args;
  }
}

TEST(SynthCli, WritesNonCubicBlocksAndSeveralRoots) {
  const std::string path = test::scratchDir("synth") + "/r";
  ASSERT_EQ(test::run(test::tool("amrcast-synth") +
                      " random -q --block-size 16x8x4 --roots 3x2x1 --levels 3 -o " + path)
                .exitCode,
            0);
  json j = infoJson(path);
  EXPECT_EQ(j["block_size"], json({16, 8, 4}));
  EXPECT_EQ(j["root_blocks"], json({3, 2, 1}));
  EXPECT_EQ(j["valid"], true);
}

}  // namespace
}  // namespace amrcast
