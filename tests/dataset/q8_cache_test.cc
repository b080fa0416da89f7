// The .q8 cache: round trips within half a quantization step (linear and log, constant
// fields, 1e-30…1e30), and a clear FormatError — never a crash — for any corrupted byte.
#include "dataset/q8_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "common/error.h"
#include "convert/vertex_field.h"
#include "synth/datasets.h"
#include "synth/tree_builder.h"
#include "tests/test_util.h"

namespace amrcast::dataset {
namespace {

using convert::computeVertexField;
using convert::VertexField;

// Quantizes a vertex field and writes it as the converter does.
std::string writeField(const std::string& path, const Hierarchy& h, const VertexField& f,
                       const Quantizer& q, Codec codec = Codec::kNone) {
  std::vector<std::uint8_t> bytes(f.data.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = q.quantize(f.data[i]);
  Q8Header head;
  head.variable = h.variables[0].name;
  head.domain = h.domain;
  head.blockCells = h.blockCells;
  head.rootBlocks = h.rootBlocks;
  head.levelCount = static_cast<std::uint32_t>(h.levelCount());
  head.brickVerts = f.verts;
  head.quantizer = q;
  head.codec = codec;
  std::vector<Q8Block> table(h.blocks.size());
  std::vector<const std::uint8_t*> bricks;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    table[b].level = h.blocks[b].level;
    table[b].leaf = h.blocks[b].leaf;
    table[b].coord = h.blocks[b].coord;
    bricks.push_back(bytes.data() + b * f.perBlock());
  }
  writeQ8(path, head, table, bricks);
  return path;
}

using test::readBytes;
using test::writeBytes;

TEST(Q8Cache, LinearRoundTripIsWithinHalfAStep) {
  Hierarchy h = synth::bowShock({});
  h.variables.resize(1);  // dens
  VertexField f = computeVertexField(h, h.variables[0]);
  const Quantizer q = Quantizer::make(Mapping::kLinear, f.min, f.max, 0);
  const std::string path = writeField(test::scratchDir("q8") + "/dens.q8", h, f, q);
  Q8File file(path);
  ASSERT_EQ(file.blocks().size(), h.blocks.size());
  EXPECT_EQ(file.header().variable, "dens");
  EXPECT_EQ(file.header().levelCount, 7u);
  double worst = 0;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    EXPECT_EQ(file.blocks()[b].coord, h.blocks[b].coord);
    EXPECT_EQ(file.blocks()[b].leaf, h.blocks[b].leaf);
    const std::uint8_t* brick = file.brick(b);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(brick) % 64, 0u) << "bricks are 64-byte aligned";
    std::uint8_t lo = 255, hi = 0;
    for (std::int64_t i = 0; i < f.perBlock(); ++i) {
      const double got = file.header().quantizer.dequantize(brick[i]);
      worst = std::max(worst, std::fabs(got - f.brick(static_cast<int>(b))[i]));
      lo = std::min(lo, brick[i]);
      hi = std::max(hi, brick[i]);
    }
    EXPECT_EQ(file.blocks()[b].qmin, lo);
    EXPECT_EQ(file.blocks()[b].qmax, hi);
  }
  EXPECT_LE(worst, 0.5 * q.step() * (1 + 1e-9) + 1e-6);
}

TEST(Q8Cache, ConstantFieldIsLegal) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {4, 4, 4});
  synth::refineBalanced(h, 0);
  synth::addField(h, "c", [](Vec3) { return 7.5; });
  VertexField f = computeVertexField(h, h.variables[0]);
  const Quantizer q = Quantizer::make(Mapping::kLinear, f.min, f.max, 0);
  Q8File file(writeField(test::scratchDir("q8") + "/c.q8", h, f, q));
  for (std::size_t b = 0; b < file.blocks().size(); ++b) {
    for (std::int64_t i = 0; i < f.perBlock(); ++i) {
      ASSERT_EQ(file.brick(b)[i], 0);
      ASSERT_EQ(file.header().quantizer.dequantize(file.brick(b)[i]), 7.5);
    }
  }
}

TEST(Q8Cache, LogModeSpansSixtyDecades) {
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {1, 1, 1}}, {1, 1, 1}, {8, 8, 8});
  synth::refineBalanced(h, 0);
  synth::refineBalanced(h, h.blocks[0].children[3]);
  synth::addField(h, "wide", [](Vec3 p) { return std::pow(10.0, -30.0 + 60.0 * p.x); });
  VertexField f = computeVertexField(h, h.variables[0]);
  ASSERT_GT(f.min, 0.0f);
  const Quantizer q = Quantizer::make(Mapping::kLog, f.min, f.max, f.min);
  EXPECT_NEAR(q.step(), (std::log10(double(f.max)) - std::log10(double(f.min))) / 255, 1e-12);
  Q8File file(writeField(test::scratchDir("q8") + "/wide.q8", h, f, q));
  EXPECT_EQ(file.header().quantizer.mapping, Mapping::kLog);
  double worst = 0;
  for (std::size_t b = 0; b < file.blocks().size(); ++b) {
    for (std::int64_t i = 0; i < f.perBlock(); ++i) {
      const double got = file.header().quantizer.dequantize(file.brick(b)[i]);
      ASSERT_TRUE(std::isfinite(got) && got > 0);
      worst =
          std::max(worst, std::fabs(std::log10(got) - std::log10(f.brick(static_cast<int>(b))[i])));
    }
  }
  EXPECT_LE(worst, 0.5 * q.step() + 1e-6) << "decades";
}

// Compressed caches hold the same bricks byte for byte, constant ones as their value, in a
// smaller file.
TEST(Q8Cache, CompressedCachesHoldTheSameBricks) {
  Hierarchy h = synth::bowShock({});
  h.variables.resize(1);  // dens
  const VertexField f = computeVertexField(h, h.variables[0]);
  const Quantizer q = Quantizer::make(Mapping::kLinear, f.min, f.max, 0);
  const std::string dir = test::scratchDir("q8codec");
  const Q8File raw(writeField(dir + "/raw.q8", h, f, q));
  EXPECT_EQ(raw.header().codec, Codec::kNone);
  const std::uint64_t n = f.perBlock();
  for (Codec c : {Codec::kLz4, Codec::kZstd}) {
    const Q8File packed(writeField(dir + "/" + toString(c) + ".q8", h, f, q, c));
    EXPECT_EQ(packed.header().codec, c);
    EXPECT_LT(packed.fileSize() * 2, raw.fileSize()) << toString(c);
    int constant = 0;
    for (std::size_t b = 0; b < h.blocks.size(); ++b) {
      ASSERT_EQ(std::memcmp(packed.brick(b), raw.brick(b), n), 0) << toString(c) << " block " << b;
      EXPECT_EQ(packed.brick(b), packed.brick(b)) << "decoded once, then kept";
      constant += packed.storedBytes(b) == 0 ? 1 : 0;
      EXPECT_EQ(packed.blocks()[b].qmin, raw.blocks()[b].qmin);
    }
    EXPECT_GT(constant, 50) << "the bow shock's free stream is stored as single values";
  }
  EXPECT_EQ(parseCodec("zstd"), Codec::kZstd);
  EXPECT_THROW(parseCodec("gzip"), UsageError);
}

// Shares written by three writers (as three ranks would: consecutive runs of blocks, each at
// the sum of the stored sizes before it) make the file one writer makes, for every codec.
TEST(Q8Cache, SharesPlacedAtTheirExclusiveScanOffsetsMakeTheOneWriterFile) {
  Hierarchy h = synth::bowShock({});
  h.variables.resize(1);
  const VertexField f = computeVertexField(h, h.variables[0]);
  const Quantizer q = Quantizer::make(Mapping::kLinear, f.min, f.max, 0);
  const std::string dir = test::scratchDir("q8share");
  std::vector<std::uint8_t> bytes(f.data.size());
  q.quantize(f.data.data(), f.data.size(), bytes.data());
  for (Codec c : {Codec::kNone, Codec::kLz4, Codec::kZstd}) {
    const std::string one = writeField(dir + "/one.q8", h, f, q, c);
    const Q8Header head = Q8File(one).header();
    const std::string file = dir + "/shared-" + toString(c) + ".q8";
    const std::size_t n = h.blocks.size(), cuts[] = {0, 100, 101, n};  // one share of one block
    std::vector<std::unique_ptr<Q8Writer>> shares;
    std::vector<std::uint64_t> offsets;  // the exclusive scan of the stored sizes
    for (int r = 0; r < 3; ++r) {
      shares.push_back(
          std::make_unique<Q8Writer>(Q8Writer::Share{}, dir + "/spool" + std::to_string(r), head));
      for (std::size_t b = cuts[r]; b < cuts[r + 1]; ++b) {
        Q8Block blk;
        blk.level = h.blocks[b].level;
        blk.leaf = h.blocks[b].leaf;
        blk.coord = h.blocks[b].coord;
        shares.back()->add(blk, bytes.data() + b * f.perBlock());
      }
      offsets.push_back(r == 0 ? 0 : offsets.back() + shares[r - 1]->storedBytes());
    }
    std::vector<std::vector<std::uint8_t>> summaries(3);
    for (int r = 2; r >= 0; --r) summaries[r] = shares[r]->placeShare(file, n, offsets[r]);
    Q8Writer::finishShared(file, head, n, summaries);
    EXPECT_EQ(readBytes(file), readBytes(one)) << toString(c);
    EXPECT_NO_THROW(Q8File(file, Q8File::Verify::kFull));
  }
}

class Q8Corruption : public ::testing::TestWithParam<Codec> {};

TEST_P(Q8Corruption, EveryCorruptedByteIsRejected) {
  // Three blocks, so that a brick has neighbours whose offsets bound it.
  Hierarchy h = synth::makeRoots(3, {{0, 0, 0}, {3, 1, 1}}, {3, 1, 1}, {2, 2, 2});
  synth::addField(h, "d", [](Vec3 p) { return p.x + 2 * p.y; });
  VertexField f = computeVertexField(h, h.variables[0]);
  const std::string dir = test::scratchDir("q8corrupt");
  const std::string good = readBytes(writeField(
      dir + "/d.q8", h, f, Quantizer::make(Mapping::kLinear, f.min, f.max, 0), GetParam()));
  ASSERT_GT(good.size(), 300u);
  EXPECT_NO_THROW(Q8File(dir + "/d.q8"));
  const std::string bad = dir + "/bad.q8";
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (unsigned char flip : {0x01, 0x80, 0xFF}) {
      std::string b = good;
      b[i] = static_cast<char>(b[i] ^ flip);
      writeBytes(bad, b);
      try {
        Q8File file(bad);
        ADD_FAILURE() << "byte " << i << " ^ " << int(flip) << " was accepted";
      } catch (const FormatError& e) {
        ASSERT_EQ(std::string(e.what()).rfind(bad + ": ", 0), 0u) << e.what();
      }
    }
  }
  // Without the checksum (what a renderer maps), a wrong brick offset or kind is still refused.
  const std::size_t blocks = h.blocks.size();
  for (std::size_t i = 0; i < blocks; ++i) {
    for (std::size_t k : {std::size_t(7), std::size_t(32), std::size_t(33), std::size_t(39)}) {
      std::string b = good;
      const std::size_t at = 256 + 40 * i + k;
      b[at] = static_cast<char>(b[at] ^ (k == 7 ? 0x03 : 0x01));
      writeBytes(bad, b);
      EXPECT_THROW(Q8File(bad, Q8File::Verify::kStructure), FormatError)
          << "block " << i << " byte " << k;
    }
  }
  for (std::size_t n : {std::size_t(0), std::size_t(7), std::size_t(100), good.size() - 1}) {
    writeBytes(bad, good.substr(0, n));
    EXPECT_THROW(Q8File{bad}, FormatError) << "truncated to " << n;
  }
  writeBytes(bad, good + "x");
  EXPECT_THROW(Q8File{bad}, FormatError);
  EXPECT_THROW(Q8File{dir + "/missing.q8"}, FormatError);
  // Another version (bytes 8..11) is refused with the versions read named.
  std::string v3 = good;
  v3[8] = 3;
  writeBytes(bad, v3);
  try {
    Q8File file(bad);
    ADD_FAILURE() << "version 3 was accepted";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()),
              bad + ": .q8 version 3 is not supported (this amrcast reads versions 1 and 2)");
  }
}

INSTANTIATE_TEST_SUITE_P(Q8Cache, Q8Corruption,
                         ::testing::Values(Codec::kNone, Codec::kLz4, Codec::kZstd));

// The converter quantizes whole bricks at once: the same byte as one value at a time, for
// values inside, at and beyond both ends, and NaN, in both mappings and for min == max.
TEST(Q8Cache, QuantizingManyValuesEqualsOneAtATime) {
  std::vector<float> v = {-2.0f,
                          -1.0f,
                          -0.999f,
                          0.0f,
                          1e-7f,
                          0.25f,
                          0.5f,
                          0.50196f,
                          1.0f,
                          3.0f,
                          std::numeric_limits<float>::quiet_NaN()};
  for (int i = 0; i < 1000; ++i) v.push_back(-1.0f + 2.0f * static_cast<float>(i) / 999.0f);
  for (const Quantizer& q : {Quantizer::make(Mapping::kLinear, -1.0, 1.0, 0),
                             Quantizer::make(Mapping::kLinear, 0.5, 0.5, 0),
                             Quantizer::make(Mapping::kLog, 1e-3, 3.0, 1e-4)}) {
    std::vector<std::uint8_t> many(v.size());
    q.quantize(v.data(), v.size(), many.data());
    for (std::size_t i = 0; i < v.size(); ++i)
      ASSERT_EQ(many[i], q.quantize(v[i]))
          << "value " << v[i] << ", mapping " << toString(q.mapping);
  }
}

TEST(Q8Cache, QuantizerEdges) {
  const Quantizer q = Quantizer::make(Mapping::kLinear, -1, 3, 0);
  EXPECT_EQ(q.quantize(-1), 0);
  EXPECT_EQ(q.quantize(3), 255);
  EXPECT_EQ(q.quantize(-100), 0);
  EXPECT_EQ(q.quantize(100), 255);
  EXPECT_EQ(q.quantize(std::nan("")), 0);
  EXPECT_DOUBLE_EQ(q.dequantize(255), 3);
  EXPECT_THROW(Quantizer::make(Mapping::kLog, -2, -1, 0), UsageError);
  const Quantizer lg = Quantizer::make(Mapping::kLog, 0, 1e10, 1e-10);
  EXPECT_EQ(lg.quantize(0), 0);  // below the floor
  EXPECT_EQ(lg.quantize(1e10), 255);
}

}  // namespace
}  // namespace amrcast::dataset
