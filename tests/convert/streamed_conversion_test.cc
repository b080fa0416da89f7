// A streamed conversion (bounded memory, convert/streamed_pass.h) gives the dataset of an
// in-memory one: every .q8 byte, every levels.vdb vertex, and the manifest apart from its
// timings and time stamps; for windows from one block up, on trees that exercise every halo.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "convert/conversion.h"
#include "dataset/levels_vdb.h"
#include "dataset/names.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::convert {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json comparable(const std::string& folder) {
  nlohmann::json m = nlohmann::json::parse(slurp(folder + "/manifest.json"));
  for (const char* k : {"timings", "peak_rss_bytes", "created", "command"}) m.erase(k);
  std::sort(m["outputs"].begin(), m["outputs"].end(),
            [](const nlohmann::json& x, const nlohmann::json& y) { return x["file"] < y["file"]; });
  return m;
}

// Whether two datasets of one file hold the same .q8 bytes, vertices and manifest.
void expectSameDataset(const std::string& file, const std::string& a, const std::string& b,
                       const std::string& what) {
  const nlohmann::json ma = comparable(a), mb = comparable(b);
  EXPECT_EQ(ma.dump(1), mb.dump(1)) << what;
  const flash::FlashData d = flash::readFlash(file, {{}, false, false, 0, {}});
  const Hierarchy& h = d.hierarchy;
  const dataset::VdbFile va(a + "/levels.vdb"), vb(b + "/levels.vdb");
  EXPECT_EQ(va.gridNames(), vb.gridNames()) << what;
  const Index3 n = h.blockCells;
  const Index3 verts{n.i + 1, n.j + 1, h.dims == 3 ? n.k + 1 : 1};
  std::vector<float> x(static_cast<std::size_t>(verts.i * verts.j * verts.k)), y(x.size());
  for (const auto& v : ma["variables"]) {
    const std::string name = v["name"];
    EXPECT_EQ(slurp(a + "/" + dataset::q8FileName(name)),
              slurp(b + "/" + dataset::q8FileName(name)))
        << what << ": " << name << ".q8";
    int differing = 0;
    for (const Block& blk : h.blocks) {
      const Index3 origin{blk.coord.i * n.i, blk.coord.j * n.j, blk.coord.k * n.k};
      const std::string grid = dataset::levelGridName(name, blk.level);
      va.floatBox(grid, origin, verts, x.data());
      vb.floatBox(grid, origin, verts, y.data());
      differing += x != y ? 1 : 0;
    }
    EXPECT_EQ(differing, 0) << what << ": blocks of " << name << " whose vertices differ";
  }
}

void expectStreamedEqualsInMemory(const Hierarchy& h, const std::string& name,
                                  const std::vector<int>& windows, ConvertOptions base = {}) {
  const std::string dir = test::scratchDir("streamed-" + name);
  const std::string file = dir + "/plt";
  flash::writeFlash(file, h, {});
  base.input = file;
  base.progress = false;
  base.force = true;
  ConvertOptions whole = base;
  whole.output = dir + "/whole";
  convertDataset(whole);
  for (int w : windows) {
    ConvertOptions streamed = base;
    streamed.output = dir + "/streamed-" + std::to_string(w);
    streamed.streamWindowBlocks = w;
    convertDataset(streamed);
    expectSameDataset(file, whole.output, streamed.output, name + ", window " + std::to_string(w));
  }
}

TEST(StreamedConversion, BowShockEqualsInMemory) {
  expectStreamedEqualsInMemory(synth::bowShock({}), "bow", {1, 7, 100000});
}

TEST(StreamedConversion, RandomTreesWithSeveralRootsAndSmallBlocksEqualInMemory) {
  synth::RandomOptions o;
  o.rootBlocks = {3, 2, 2};
  o.levels = 5;
  o.maxBlocks = 900;
  o.seed = 4;
  expectStreamedEqualsInMemory(synth::randomTree(o), "roots", {5, 64});
  o.rootBlocks = {1, 1, 1};
  o.blockCells = {2, 2, 2};  // halos two blocks deep
  o.seed = 9;
  expectStreamedEqualsInMemory(synth::randomTree(o), "small", {3});
  o.blockCells = {16, 16, 16};
  o.levels = 4;
  o.maxBlocks = 120;
  expectStreamedEqualsInMemory(synth::randomTree(o), "big", {2});
}

TEST(StreamedConversion, TwoDimensionsAverageModeDerivedAndRepairedEqualInMemory) {
  synth::SedovOptions s;
  s.dims = 2;
  s.blockCells = {8, 8, 1};
  expectStreamedEqualsInMemory(synth::sedov(s), "sedov2d", {4});
  Hierarchy h = synth::bowShock({});
  Variable& dens = *h.variable("dens");
  dens.data[200 * 512 + 7] = std::numeric_limits<float>::quiet_NaN();
  dens.data[5 * 512] = std::numeric_limits<float>::infinity();
  ConvertOptions o;
  o.variables = {"dens", "pres"};
  o.derive = {"beta=2*pres/(magx^2+magy^2+magz^2)"};
  o.nonFinite = dataset::NonFinitePolicy::kClamp;
  o.vertexMode = VertexMode::kAverage;
  o.quantize = dataset::Mapping::kLog;
  expectStreamedEqualsInMemory(h, "options", {9}, o);
}

TEST(StreamedConversion, RefusesWhatItCannotStream) {
  const std::string dir = test::scratchDir("streamed-refusals");
  Hierarchy h = synth::bowShock({});
  h.variable("dens")->data[300 * 512] = std::numeric_limits<float>::quiet_NaN();
  flash::writeFlash(dir + "/plt", h, {});
  ConvertOptions o;
  o.input = dir + "/plt";
  o.output = dir + "/out";
  o.progress = false;
  o.streamWindowBlocks = 8;
  o.variables = {"dens"};
  try {
    convertDataset(o);
    ADD_FAILURE() << "a NaN was converted";
  } catch (const ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("block 301: variable 'dens' has 1 NaN/Inf"),
              std::string::npos)
        << e.what();
  }
  o.variables = {"pres"};
  o.uniform = true;
  EXPECT_THROW(convertDataset(o), UsageError);
  o.uniform = false;
  o.streamWindowBlocks = 0;
  o.maxMemory = 1 << 20;  // not even the parents' cells fit
  try {
    convertDataset(o);
    ADD_FAILURE() << "converted within 1 MiB";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory: even streamed"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(o.output));
}

}  // namespace
}  // namespace amrcast::convert
