// The .f32 cache: every brick back to the bit, the layout docs/formats.md gives, and a clear
// FormatError naming the file (and the block) for a file that is damaged, truncated, or belongs
// to another .q8 cache.
#include "dataset/f32_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

#include "common/error.h"
#include "convert/vertex_field.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::dataset {
namespace {

using convert::computeVertexField;
using convert::VertexField;

struct Written {
  std::string q8, f32;
  VertexField field;
};

// The bow shock's dens as the converter writes it: dens.q8, then dens.f32 tied to it.
Written writeBoth(const std::string& dir, std::uint32_t crcOverride = 0) {
  Hierarchy h = synth::bowShock({});
  h.variables.resize(1);
  Written w{dir + "/dens.q8", dir + "/dens.f32", computeVertexField(h, h.variables[0])};
  const VertexField& f = w.field;
  Q8Header head;
  head.variable = "dens";
  head.domain = h.domain;
  head.blockCells = h.blockCells;
  head.rootBlocks = h.rootBlocks;
  head.levelCount = static_cast<std::uint32_t>(h.levelCount());
  head.brickVerts = f.verts;
  head.quantizer = Quantizer::make(Mapping::kLinear, f.min, f.max, 0);
  Q8Writer q8(w.q8, head, h.blocks.size());
  F32Writer f32(w.f32, "dens", h.blocks.size(), f.verts);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(f.perBlock()));
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    head.quantizer.quantize(f.brick(static_cast<int>(b)), bytes.size(), bytes.data());
    Q8Block e;
    e.level = h.blocks[b].level, e.leaf = h.blocks[b].leaf, e.coord = h.blocks[b].coord;
    q8.add(e, bytes.data());
    f32.add(f.brick(static_cast<int>(b)));
  }
  q8.commit();
  f32.commit(crcOverride ? crcOverride : Q8File(w.q8).crc());
  return w;
}

using test::readBytes;
using test::writeBytes;

// The message of the FormatError that f throws ("" when it throws none).
std::string formatError(const std::function<void()>& f) {
  try {
    f();
  } catch (const FormatError& e) {
    return e.what();
  }
  return "";
}

TEST(F32Cache, EveryBrickComesBackToTheBit) {
  const Written w = writeBoth(test::scratchDir("f32"));
  const Q8File q8(w.q8);
  const F32File f32(w.f32, q8, F32File::Verify::kFull);
  const std::uint64_t n = static_cast<std::uint64_t>(w.field.perBlock());
  ASSERT_EQ(n, 729u);
  // Header, bricks at a 64-byte stride (729 floats: 2916 bytes, padded to 2944), trailer.
  EXPECT_EQ(f32.fileSize(), 128 + q8.blocks().size() * 2944 + 8);
  for (std::size_t b = 0; b < q8.blocks().size(); ++b) {
    const float* got = f32.brick(b);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(got) % 64, 0u) << "bricks are 64-byte aligned";
    ASSERT_EQ(std::memcmp(got, w.field.brick(static_cast<int>(b)), 4 * n), 0) << "block " << b;
  }
}

TEST(F32Cache, ADamagedOrForeignFileIsRefusedNamingWhatIsWrong) {
  const std::string dir = test::scratchDir("f32-bad");
  const Written w = writeBoth(dir);
  const Q8File q8(w.q8);
  const std::string good = readBytes(w.f32);
  auto opened = [&](const std::string& bytes, F32File::Verify v = F32File::Verify::kStructure) {
    writeBytes(w.f32, bytes);
    return formatError([&] { F32File(w.f32, q8, v); });
  };
  auto expectMessage = [&](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(w.f32 + ": "), std::string::npos) << part << ": " << message;
    EXPECT_NE(message.find(part), std::string::npos) << part << ": " << message;
  };
  EXPECT_EQ(opened(good, F32File::Verify::kFull), "");
  expectMessage(opened(good.substr(0, good.size() - 100)), "truncated or extended");
  expectMessage(opened("AMRCASTQ" + good.substr(8)), "bad magic");
  expectMessage(opened(good.substr(0, 60)), "too small");
  std::string version = good;
  version[8] = 2;
  expectMessage(opened(version), ".f32 version 2 is not supported");
  std::string name = good;
  name[16] = 'D';
  expectMessage(opened(name), "holds variable 'Dens', its .q8 cache 'dens'");
  std::string count = good;
  count[48] = static_cast<char>(count[48] + 1);
  expectMessage(opened(count), "bricks, its .q8 cache");
  // A flipped bit in a brick: the checksum (kFull) finds it; kStructure maps the file, and the
  // brick is refused when it is taken, naming the block, if the value moves to another
  // quantization step (a flip of the exponent's lowest bit here). One in the lowest mantissa byte
  // stays within its step: only the checksum finds that.
  std::string low = good;
  low[128 + 2944 * 5 + 40] ^= 0x40;
  expectMessage(opened(low, F32File::Verify::kFull), "checksum mismatch");
  ASSERT_EQ(opened(low), "");
  EXPECT_EQ(formatError([&] { F32File(w.f32, q8).brick(5); }), "");
  std::string flipped = good;
  flipped[128 + 2944 * 5 + 42] ^= static_cast<char>(0x80);  // the exponent: × or ÷ 2
  expectMessage(opened(flipped, F32File::Verify::kFull), "checksum mismatch");
  EXPECT_EQ(opened(flipped), "");
  {
    const F32File f(w.f32, q8);
    expectMessage(formatError([&] { f.brick(5); }), "block 6: values disagree with its .q8");
    EXPECT_EQ(formatError([&] { f.brick(4); }), "");
  }
  std::string nan = good;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[128 + 2944 * 2], &q, 4);
  ASSERT_EQ(opened(nan), "");
  {
    const F32File f(w.f32, q8);
    expectMessage(formatError([&] { f.brick(2); }), "block 3: a value is not finite");
  }
  // Bricks of another conversion: the recorded checksum is not the .q8 file's.
  const Written other = writeBoth(test::scratchDir("f32-other"), q8.crc() + 1);
  writeBytes(w.f32, readBytes(other.f32));
  expectMessage(formatError([&] { F32File(w.f32, q8); }), "belongs to another .q8 cache");
}

// Every byte of the header and the trailer flipped three ways: the full check refuses each file
// (the checksum covers every byte before the trailer, the trailer's last four are zero), and the
// structural one, which a render uses, refuses it or hands out bricks that are checked against
// the .q8 cache; never a crash or a read outside the file (the suite runs under ASan too).
TEST(F32Cache, EveryCorruptedHeaderOrTrailerByteIsRefusedOrHarmless) {
  const Written w = writeBoth(test::scratchDir("f32-flips"));
  const Q8File q8(w.q8);
  const std::string good = readBytes(w.f32);
  std::vector<std::size_t> offsets;
  for (std::size_t i = 0; i < 128; ++i) offsets.push_back(i);
  for (std::size_t i = good.size() - 8; i < good.size(); ++i) offsets.push_back(i);
  // What the structural check does not read: the name's padding after its NUL, the reserved
  // fields, and the checksum itself. Every other byte is a field it checks.
  auto unread = [&](std::size_t at) {
    return (at > 20 && at < 47) || (at >= 84 && at < 88) || (at >= 112 && at < 128) ||
           (at >= good.size() - 8 && at < good.size() - 4);
  };
  for (std::size_t at : offsets) {
    for (int flip : {0x01, 0x80, 0xff}) {
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ flip);
      writeBytes(w.f32, bad);
      EXPECT_NE(formatError([&] { F32File(w.f32, q8, F32File::Verify::kFull); }), "")
          << "byte " << at << " ^ " << flip;
      bool accepted = false;
      try {
        const F32File f(w.f32, q8);
        accepted = true;
        for (std::size_t b = 0; b < q8.blocks().size(); ++b) f.brick(b);
      } catch (const FormatError&) {
      }
      EXPECT_EQ(accepted, unread(at)) << "byte " << at << " ^ " << flip;
    }
  }
}

}  // namespace
}  // namespace amrcast::dataset
