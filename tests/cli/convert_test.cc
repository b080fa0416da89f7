// amrcast-convert and amrcast-report storage as a user runs them: the default bow shock, the
// uniform mesh, refusing 2D data, memory limits, --force, invalid and non-finite input.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include "common/image.h"
#include "convert/conversion.h"
#include "dataset/float_grids.h"
#include "dataset/manifest.h"
#include "dataset/q8_cache.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Every file below `dir`, with its bytes: to compare a folder before and after.
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[e.path().string()] = slurp(e.path().string());
  }
  return out;
}

class ConvertCli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::scratchDir("convert"); }
  test::CommandResult convert(const std::string& args) {
    return test::run(test::tool("amrcast-convert") + " -q " + args);
  }
  std::string dir_;
};

TEST_F(ConvertCli, DefaultBowShockStorageIsWellUnderOnePercent) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
            0);
  test::CommandResult r =
      test::run(test::tool("amrcast-convert") + " " + dir_ + "/bow -o " + dir_ + "/ds");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("361 blocks (316 leaves) in 7 levels, 8 variable(s)"), std::string::npos)
      << r.out;
  for (const char* v : {"dens", "pres", "velx", "vely", "velz", "magx", "magy", "magz"}) {
    EXPECT_TRUE(fs::exists(dir_ + "/ds/" + v + std::string(".q8"))) << v;
    EXPECT_NO_THROW(dataset::Q8File(dir_ + "/ds/" + v + std::string(".q8")));
  }
  EXPECT_TRUE(fs::exists(dir_ + "/ds/levels.vdb"));
  dataset::Manifest m = dataset::readManifest(dir_ + "/ds");
  EXPECT_EQ(m.blocks, 361);
  EXPECT_EQ(m.leaves, 316);
  EXPECT_EQ(m.levels, 7);
  EXPECT_EQ(m.uniformLattice, (Index3{513, 513, 513}));
  const double ratio = m.storage.q8Bytes / m.storage.uniformU8Bytes;
  EXPECT_LT(ratio, 0.01);
  EXPECT_EQ(m.storage.uniformU8Bytes, 513.0 * 513 * 513);
  // The paper's ratio: the 8-bit uniform mesh (513³ vertices) over the 8-bit brick cache.
  EXPECT_DOUBLE_EQ(m.storage.ratioUniformU8ToQ8, 513.0 * 513 * 513 / m.storage.q8Bytes);
  EXPECT_DOUBLE_EQ(m.storage.ratioUniformCellsToAmrCells, 512.0 * 512 * 512 / (361.0 * 512));
  EXPECT_EQ(m.storage.vertexFloatBytes, 361.0 * 729 * 4);
  EXPECT_EQ(static_cast<double>(m.variable("dens")->q8Bytes), m.storage.q8Bytes);
  EXPECT_EQ(static_cast<std::uint64_t>(fs::file_size(dir_ + "/ds/dens.q8")),
            m.variable("dens")->q8Bytes);
  json j = json::parse(m.text);
  EXPECT_EQ(j["input"]["bytes"], fs::file_size(dir_ + "/bow"));
  // The input's CRC-32 (taken on a thread of its own while the conversion runs), by zlib here.
  const std::string input = slurp(dir_ + "/bow");
  EXPECT_EQ(j["input"]["crc32"],
            crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(input.data()),
                  static_cast<uInt>(input.size())));
  EXPECT_EQ(j["options"]["vertex_mode"], "conforming");

  test::CommandResult rep =
      test::run(test::tool("amrcast-report") + " storage " + dir_ + "/ds --csv " + dir_ + "/s.csv");
  ASSERT_EQ(rep.exitCode, 0) << rep.err;
  EXPECT_NE(rep.out.find("| AMR blocks, uint8 vertices (.q8 cache) | 361 · 729 |"),
            std::string::npos)
      << rep.out;
  EXPECT_NE(rep.out.find("513×513×513"), std::string::npos);
  EXPECT_NE(slurp(dir_ + "/s.csv").find("uniform mesh, uint8 vertices"), std::string::npos);
  test::CommandResult info = test::run(test::tool("amrcast-info") + " --check " + dir_ + "/ds");
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("361 (316 leaves) in 7 levels"), std::string::npos) << info.out;
}

// The float brick cache beside the 8-bit one, listed with its size; --check reads it whole and
// names it when damaged.
TEST_F(ConvertCli, TheFloatCacheIsWrittenListedAndChecked) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
            0);
  test::CommandResult r = convert(dir_ + "/bow -o " + dir_ + "/ds --vars dens");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const dataset::Manifest m = dataset::readManifest(dir_ + "/ds");
  ASSERT_EQ(m.variable("dens")->f32File, "dens.f32");
  EXPECT_EQ(static_cast<std::uint64_t>(fs::file_size(dir_ + "/ds/dens.f32")),
            m.variable("dens")->f32Bytes);
  EXPECT_EQ(m.variable("dens")->f32Bytes, 128u + 361u * 2944u + 8u);
  EXPECT_TRUE(m.options.floatCache);
  r = convert(dir_ + "/bow -o " + dir_ + "/none --vars dens --no-float-cache");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const dataset::Manifest none = dataset::readManifest(dir_ + "/none");
  EXPECT_FALSE(none.options.floatCache);
  EXPECT_EQ(none.variable("dens")->f32File, "");
  EXPECT_FALSE(fs::exists(dir_ + "/none/dens.f32"));
  EXPECT_EQ(none.text.find("f32"), std::string::npos) << "the manifest names no .f32 file";
  // The storage report measures it beside the formula (4 bytes per vertex, and the file's header
  // and 64-byte padding), and has no such row without it.
  ASSERT_TRUE(m.storage.f32Bytes.has_value());
  EXPECT_EQ(*m.storage.f32Bytes, static_cast<double>(m.variable("dens")->f32Bytes));
  test::CommandResult rep = test::run(test::tool("amrcast-report") + " storage " + dir_ + "/ds");
  ASSERT_EQ(rep.exitCode, 0) << rep.err;
  EXPECT_NE(rep.out.find("| AMR blocks, float32 vertices (.f32 cache) | 361 · 729 · 4 | 1.00 MiB | "
                         "1.01 MiB |"),
            std::string::npos)
      << rep.out;
  rep = test::run(test::tool("amrcast-report") + " storage " + dir_ + "/none");
  EXPECT_EQ(rep.out.find(".f32 cache"), std::string::npos) << rep.out;
  test::CommandResult info = test::run(test::tool("amrcast-info") + " --check " + dir_ + "/ds");
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(info.out.find("dens.q8 285.13 KiB  dens.f32 1.01 MiB"), std::string::npos) << info.out;
  std::string bytes = slurp(dir_ + "/ds/dens.f32");
  bytes[128 + 2944 * 100 + 8] ^= 1;  // the lowest mantissa bit: only the checksum sees it
  std::ofstream(dir_ + "/ds/dens.f32", std::ios::binary | std::ios::trunc) << bytes;
  info = test::run(test::tool("amrcast-info") + " --check " + dir_ + "/ds");
  EXPECT_EQ(info.exitCode, 1);
  EXPECT_NE((info.out + info.err).find(dir_ + "/ds/dens.f32: checksum mismatch"), std::string::npos)
      << info.out << info.err;
}

// --compress: the same bricks and the same image from a far smaller cache; the storage table's
// ratio is the measured file's.
TEST_F(ConvertCli, CompressedCacheRendersTheSameImage) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
            0);
  for (const char* c : {"none", "zstd"}) {
    test::CommandResult r =
        convert(dir_ + "/bow -o " + dir_ + "/" + c + " --vars dens --compress " + c);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    r = test::run(test::tool("amrcast-render") + " " + dir_ + "/" + c + " --size 96x96 -o " + dir_ +
                  "/" + c + ".exr");
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
  const dataset::Manifest raw = dataset::readManifest(dir_ + "/none");
  const dataset::Manifest zstd = dataset::readManifest(dir_ + "/zstd");
  EXPECT_EQ(zstd.options.compress, "zstd");
  EXPECT_LT(zstd.storage.q8Bytes * 3, raw.storage.q8Bytes);
  EXPECT_GT(zstd.storage.ratioUniformU8ToQ8, 1000) << "the paper reports about 800";
  EXPECT_EQ(static_cast<std::uint64_t>(fs::file_size(dir_ + "/zstd/dens.q8")),
            zstd.variable("dens")->q8Bytes);
  const Image a = readExr(dir_ + "/none.exr"), b = readExr(dir_ + "/zstd.exr");
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  EXPECT_TRUE(a.rgba == b.rgba) << "the same bricks render the same image";
  test::CommandResult info = test::run(test::tool("amrcast-info") + " --check " + dir_ + "/zstd");
  EXPECT_EQ(info.exitCode, 0) << info.err;
  EXPECT_NE(convert(dir_ + "/bow -o " + dir_ + "/x --compress gzip").exitCode, 0);
}

TEST_F(ConvertCli, UniformMeshAndVdbOnASmallTree) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " random -q --levels 3 --block-size 4 -o " +
                      dir_ + "/r")
                .exitCode,
            0);
  test::CommandResult r = convert(dir_ + "/r -o " + dir_ + "/ds --uniform-vdb --vars dens");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // The 17³ lattice in 4 × 4 × 4 tiles of 4³ cells, each brick 5³ vertices sharing its faces'
  // with its neighbours: every vertex is the quantized float vertex of uniform-dens.vdb.
  dataset::Q8File u(dir_ + "/ds/uniform-dens.q8");
  const dataset::Q8Header& h = u.header();
  EXPECT_FALSE(h.dense);
  EXPECT_EQ(h.blockCells, (Index3{4, 4, 4}));
  EXPECT_EQ(h.rootBlocks, (Index3{4, 4, 4}));
  EXPECT_EQ(h.brickVerts, (Index3{5, 5, 5}));
  ASSERT_EQ(u.blocks().size(), 64u);
  ASSERT_TRUE(fs::exists(dir_ + "/ds/uniform-dens.vdb"));
  std::vector<float> lattice(17 * 17 * 17);
  dataset::openFloatGrids(dir_ + "/ds/uniform-dens.vdb", {"dens"})
      ->floatBox("dens", {0, 0, 0}, {17, 17, 17}, lattice.data());
  int wrong = 0;
  for (std::size_t t = 0; t < u.blocks().size(); ++t) {
    const Index3 c = u.blocks()[t].coord;
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 5; ++i) {
          const float v = lattice[((c.k * 4 + k) * 17 + c.j * 4 + j) * 17 + c.i * 4 + i];
          wrong += u.brick(t)[(k * 5 + j) * 5 + i] != h.quantizer.quantize(v) ? 1 : 0;
        }
  }
  EXPECT_EQ(wrong, 0) << "tile vertices that are not the lattice's";
  EXPECT_FALSE(fs::exists(dir_ + "/ds/pres.q8"));
  test::CommandResult p = test::run("vdb_print '" + dir_ + "/ds/uniform-dens.vdb'");
  EXPECT_EQ(p.exitCode, 0);
  dataset::Manifest m = dataset::readManifest(dir_ + "/ds");
  EXPECT_EQ(m.variable("dens")->uniformQ8File, "uniform-dens.q8");
  ASSERT_TRUE(m.storage.uniformQ8Bytes.has_value());
  EXPECT_GT(*m.storage.uniformQ8Bytes, 17.0 * 17 * 17);
}

TEST_F(ConvertCli, RefusesOneDimensionalData) {
  const std::string file = test::dataFile("neitest1d_flash31_hdf5_chk_0014");
  test::CommandResult r = convert(file + " -o " + dir_ + "/ds");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_EQ(r.err,
            "amrcast-convert: " + file + ": a 1D file; amrcast converts 2D and 3D files only\n");
  EXPECT_FALSE(fs::exists(dir_ + "/ds"));
}

TEST_F(ConvertCli, RefusesTheUniformMeshOverTheMemoryLimitBeforeAllocating) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
            0);
  test::CommandResult r = convert(dir_ + "/bow -o " + dir_ + "/ds --uniform --max-memory 64M");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--max-memory: the uniform mesh of 513x513x513 vertices needs about"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir_ + "/ds"));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
  // The adaptive form over the limit is streamed; not even a streamed window fits in 1 MiB.
  r = convert(dir_ + "/bow -o " + dir_ + "/ds --max-memory 1M");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--max-memory: even streamed, converting needs about"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("more than the limit of 1.00 MiB"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ + "/ds"));
  test::CommandResult bad = convert(dir_ + "/bow -o " + dir_ + "/ds --max-memory lots");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.err.find("--max-memory: 'lots' is not a size"), std::string::npos);
  // 0 is refused: it read as the default here and as no limit in amrcast-render.
  bad = convert(dir_ + "/bow -o " + dir_ + "/ds --max-memory 0");
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_EQ(bad.err, "amrcast-convert: --max-memory: '0' is less than one byte\n");
  EXPECT_FALSE(fs::exists(dir_ + "/ds"));
}

// Two conversions into one folder (or one series) at once: the second exits at once, naming the
// first, and leaves the folder alone. The test holds the lock the way a conversion does.
TEST_F(ConvertCli, ASecondConversionIntoTheSameFolderIsRefusedWhileTheFirstRuns) {
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " slab -q --levels 2 -o " + dir_ + "/slab").exitCode,
      0);
  ASSERT_EQ(convert(dir_ + "/slab -o " + dir_ + "/ds").exitCode, 0);
  const auto before = snapshot(dir_ + "/ds");
  {
    const convert::OutputLock first(dir_ + "/ds");
    test::CommandResult r = convert(dir_ + "/slab -o " + dir_ + "/ds --force");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find(dir_ + "/ds: another amrcast-convert (pid " + std::to_string(getpid()) +
                         ") is writing this dataset"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(snapshot(dir_ + "/ds"), before);
    const convert::OutputLock series(dir_ + "/S");
    r = convert(dir_ + "/slab " + dir_ + "/slab -o " + dir_ + "/S");
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.err.find("/S: another amrcast-convert"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ + "/S/series.json"));
  }
  EXPECT_EQ(convert(dir_ + "/slab -o " + dir_ + "/ds --force").exitCode, 0);  // released
}

// The render's pixels of every frame in `folder` (f-0000.exr, ...).
std::vector<std::vector<float>> frames(const std::string& folder, int count) {
  std::vector<std::vector<float>> out;
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/f-%04d.exr", i);
    const Image img = readExr(folder + name);
    out.emplace_back(img.rgba.begin(), img.rgba.end());
  }
  return out;
}

// A render that has opened a dataset folder reads that dataset whole while a conversion swaps
// a new one in: the render is stopped (SIGSTOP) as soon as it holds the folder, the folder is
// replaced, and the resumed render's frames are the old dataset's. The old folder is kept
// while the render holds it, and removed by the next conversion.
TEST_F(ConvertCli, ARenderThatOpenedTheDatasetReadsItWholeWhileAConversionReplacesIt) {
  ASSERT_EQ(test::run(test::tool("amrcast-synth") + " bowshock -q -o " + dir_ + "/bow").exitCode,
            0);
  ASSERT_EQ(convert(dir_ + "/bow -o " + dir_ + "/ds --vars dens").exitCode, 0);
  const std::string args = " --orbit 40 --size 32x32 -o ";
  for (const char* d : {"/old", "/run", "/new"}) fs::create_directory(dir_ + d);
  ASSERT_EQ(
      test::run(test::tool("amrcast-render") + " " + dir_ + "/ds" + args + dir_ + "/old/f.exr")
          .exitCode,
      0);
  const std::string ds = fs::canonical(dir_ + "/ds").string(), out = dir_ + "/run/f.exr";
  const std::string render = test::tool("amrcast-render");
  std::vector<std::string> argv = {render, ds, "--orbit", "40", "--size", "32x32", "-o", out};
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, render.c_str(), nullptr, nullptr, cargv.data(), environ), 0);
  // Run in slices of ~50 µs and stopped as soon as it holds the folder (its shared flock in
  // /proc/locks): before it has read the dataset, which takes milliseconds.
  bool holds = false;
  int status = 0;
  kill(pid, SIGSTOP);
  ASSERT_EQ(waitpid(pid, &status, WUNTRACED), pid);
  for (int slice = 0; slice < 200000 && !holds && WIFSTOPPED(status); ++slice) {
    kill(pid, SIGCONT);
    usleep(50);
    kill(pid, SIGSTOP);
    ASSERT_EQ(waitpid(pid, &status, WUNTRACED), pid);
    std::ifstream locks("/proc/locks");
    for (std::string line; std::getline(locks, line);) {
      std::istringstream f(line);
      std::string n, kind, mode, access, owner;
      f >> n >> kind >> mode >> access >> owner;
      holds = holds || (kind == "FLOCK" && access == "READ" && owner == std::to_string(pid));
    }
  }
  ASSERT_TRUE(holds) << "the render never held " << ds;
  test::CommandResult r = test::run(test::tool("amrcast-convert") + " " + dir_ + "/bow -o " + dir_ +
                                    "/ds --vars dens --quantize log --force");
  kill(pid, SIGCONT);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("the previous dataset is still being read"), std::string::npos) << r.err;
  std::vector<std::string> kept;
  for (const fs::directory_entry& e : fs::directory_iterator(dir_)) {
    if (e.path().filename().string().rfind("ds.old-", 0) == 0) kept.push_back(e.path());
  }
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(json::parse(dataset::readManifest(kept[0]).text)["options"]["quantize"], "linear");
  EXPECT_EQ(json::parse(dataset::readManifest(dir_ + "/ds").text)["options"]["quantize"], "log");
  EXPECT_TRUE(frames(dir_ + "/run", 40) == frames(dir_ + "/old", 40));
  // The new dataset renders otherwise (so the equality above is the old dataset's).
  ASSERT_EQ(test::run(render + " " + dir_ + "/ds" + args + dir_ + "/new/f.exr").exitCode, 0);
  EXPECT_FALSE(frames(dir_ + "/new", 1) == frames(dir_ + "/old", 1));
  // Free now: the next conversion removes it.
  ASSERT_EQ(convert(dir_ + "/bow -o " + dir_ + "/ds --vars dens --force").exitCode, 0);
  EXPECT_FALSE(fs::exists(kept[0]));
}

TEST_F(ConvertCli, ReplacesAnExistingDatasetOnlyWithForce) {
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " slab -q --levels 2 -o " + dir_ + "/slab").exitCode,
      0);
  ASSERT_EQ(convert(dir_ + "/slab -o " + dir_ + "/ds").exitCode, 0);
  const auto before = snapshot(dir_ + "/ds");
  test::CommandResult again = convert(dir_ + "/slab -o " + dir_ + "/ds --vertex-mode average");
  EXPECT_EQ(again.exitCode, 1);
  EXPECT_NE(again.err.find("exists (use --force to replace it)"), std::string::npos);
  EXPECT_EQ(snapshot(dir_ + "/ds"), before);
  ASSERT_EQ(convert(dir_ + "/slab -o " + dir_ + "/ds --vertex-mode average --force").exitCode, 0);
  EXPECT_EQ(json::parse(dataset::readManifest(dir_ + "/ds").text)["options"]["vertex_mode"],
            "average");
  test::CommandResult self = convert(dir_ + "/slab -o " + dir_ + "/slab --force");
  EXPECT_EQ(self.exitCode, 1);
  EXPECT_NE(self.err.find("would overwrite the input"), std::string::npos) << self.err;
}

TEST_F(ConvertCli, InvalidAndNonFiniteInput) {
  Hierarchy h = synth::slab({});
  h.variables[0].data[5] = std::numeric_limits<float>::quiet_NaN();
  h.variables[0].data[6] = std::numeric_limits<float>::infinity();
  flash::writeFlash(dir_ + "/nan", h);
  test::CommandResult r = convert(dir_ + "/nan -o " + dir_ + "/ds");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("block 1: variable 'dens' has 2 NaN/Inf value(s)"), std::string::npos)
      << r.err;
  ASSERT_EQ(convert(dir_ + "/nan -o " + dir_ + "/ds --nonfinite zero").exitCode, 0);
  json j = json::parse(dataset::readManifest(dir_ + "/ds").text);
  EXPECT_EQ(j["variables"][0]["nonfinite_repaired"], 2);
  EXPECT_EQ(j["variables"][0]["vertex_max"], 1.0);
  ASSERT_EQ(convert(dir_ + "/nan -o " + dir_ + "/ds2 --nonfinite clamp").exitCode, 0);

  test::CommandResult missing = convert(dir_ + "/nowhere.h5 -o " + dir_ + "/ds3");
  EXPECT_EQ(missing.exitCode, 1);
  EXPECT_NE(missing.err.find("nowhere.h5: no such file"), std::string::npos);
  test::CommandResult var = convert(dir_ + "/nan -o " + dir_ + "/ds3 --vars temp");
  EXPECT_EQ(var.exitCode, 1);
  EXPECT_NE(var.err.find("--vars: no variable 'temp'"), std::string::npos) << var.err;
  EXPECT_FALSE(fs::exists(dir_ + "/ds3"));
  // Counts out of range name their range (not CLI11's 0 to 1.8e308), and nothing is written.
  for (const auto& [args, message] :
       {std::pair<std::string, std::string>{"--jobs 0", "--jobs: Value 0 not in range 1 to 65536"},
        {"--threads -2", "--threads: Value -2 not in range 0 to 65536"}}) {
    test::CommandResult bad = convert(dir_ + "/nan -o " + dir_ + "/ds3 " + args);
    EXPECT_NE(bad.exitCode, 0) << args;
    EXPECT_EQ(bad.err.substr(0, bad.err.find('\n')), message) << args;
    EXPECT_FALSE(fs::exists(dir_ + "/ds3")) << args;
  }
}

TEST_F(ConvertCli, InvalidHierarchyNamesTheBlock) {
  ASSERT_EQ(
      test::run(test::tool("amrcast-synth") + " random -q --seed 4 -o " + dir_ + "/r").exitCode, 0);
  std::vector<int> type = test::readInts(dir_ + "/r", "node type");
  type[0] = 1;  // the root claims to be a leaf
  test::replaceInts(dir_ + "/r", "node type", {type.size()}, type);
  test::CommandResult r = convert(dir_ + "/r -o " + dir_ + "/ds");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("block 1 (refine level 1, at 0,0,0): is marked as a leaf"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace amrcast
