// Fuzz target bodies; see fuzz_targets.h.
#include "tests/fuzz/fuzz_targets.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>

#include "common/error.h"
#include "dataset/f32_cache.h"
#include "dataset/manifest.h"
#include "dataset/q8_cache.h"
#include "flash/block_table.h"
#include "render/camera.h"
#include "render/transfer_function.h"

namespace amrcast::fuzz {
namespace {

// A per-process scratch file for readers that map files.
const std::string& scratch() {
  static const std::string path = [] {
    const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(dir) + "/amrcast-fuzz-" + std::to_string(getpid()) + ".q8";
  }();
  return path;
}

struct Reader {
  const std::uint8_t* d;
  std::size_t n, pos = 0;
  std::uint8_t byte() { return pos < n ? d[pos++] : 0; }
  std::int32_t i32() {
    std::int32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<std::int32_t>(byte()) << (8 * k);
    return v;
  }
};

// A broken invariant on an accepted input: abort, so that the fuzzer reports it.
void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
}

}  // namespace

const char* toString(Outcome o) {
  return o == Outcome::kAccepted ? "accepted" : "rejected";
}

Outcome q8Reader(const std::uint8_t* data, std::size_t size) {
  FILE* f = std::fopen(scratch().c_str(), "wb");
  if (!f) return Outcome::kRejected;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  Outcome full = Outcome::kRejected;
  for (auto verify : {dataset::Q8File::Verify::kFull, dataset::Q8File::Verify::kStructure}) {
    try {
      dataset::Q8File q(scratch(), verify);
      // What a renderer touches: every brick's first and last vertex, the quantizer's values.
      const Index3 v = q.header().brickVerts;
      const std::uint64_t n = static_cast<std::uint64_t>(v.i) * v.j * v.k;
      for (std::size_t b = 0; b < q.blocks().size(); ++b) {
        const dataset::Q8Block& e = q.blocks()[b];
        if (verify == dataset::Q8File::Verify::kFull) {
          require(q.brick(b)[0] >= e.qmin && q.brick(b)[0] <= e.qmax, "brick within its range");
          require(q.brick(b)[n - 1] >= e.qmin && q.brick(b)[n - 1] <= e.qmax,
                  "brick within its range");
        }
      }
      double last = -1e308;
      for (int i = 0; i < 256; ++i) {
        const double x = q.header().quantizer.dequantize(static_cast<std::uint8_t>(i));
        require(std::isfinite(x) && x >= last, "dequantized values finite and increasing");
        last = x;
      }
      if (verify == dataset::Q8File::Verify::kFull) full = Outcome::kAccepted;
    } catch (const FormatError&) {
      require(verify == dataset::Q8File::Verify::kFull || full == Outcome::kRejected,
              "a fully verified file passes the structural check");
    }
  }
  std::remove(scratch().c_str());
  return full;
}

const std::string& f32Companion() {
  static const std::string path = [] {
    const std::string p = scratch() + ".companion.q8";
    dataset::Q8Header h;
    h.variable = "dens";
    h.domain = {{0, 0, 0}, {1, 1, 1}};
    h.blockCells = {2, 2, 2};
    h.brickVerts = {3, 3, 3};
    h.quantizer = dataset::Quantizer::make(dataset::Mapping::kLinear, 0, 26, 0);
    std::vector<std::uint8_t> brick(27);
    for (int j = 0; j < 27; ++j) brick[static_cast<std::size_t>(j)] = h.quantizer.quantize(j);
    dataset::Q8Block b;
    dataset::writeQ8(p, h, {b}, {brick.data()});
    return p;
  }();
  return path;
}

std::string validF32ForCompanion() {
  const std::string p = scratch() + ".seed.f32";
  float values[27];
  for (int j = 0; j < 27; ++j) values[j] = static_cast<float>(j);
  dataset::F32Writer w(p, "dens", 1, {3, 3, 3});
  w.add(values);
  w.commit(dataset::Q8File(f32Companion()).crc());
  FILE* f = std::fopen(p.c_str(), "rb");
  std::string bytes;
  for (int ch; f && (ch = std::fgetc(f)) != EOF;) bytes.push_back(static_cast<char>(ch));
  if (f) std::fclose(f);
  std::remove(p.c_str());
  return bytes;
}

Outcome f32Reader(const std::uint8_t* data, std::size_t size) {
  const std::string path = scratch() + ".f32";
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return Outcome::kRejected;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  const dataset::Q8File q8(f32Companion());
  Outcome full = Outcome::kRejected;
  for (auto verify : {dataset::F32File::Verify::kFull, dataset::F32File::Verify::kStructure}) {
    try {
      const dataset::F32File file(path, q8, verify);
      // What a renderer takes: every brick, each checked against the .q8 brick.
      for (std::size_t b = 0; b < q8.blocks().size(); ++b) {
        try {
          const float* v = file.brick(b);
          require(std::isfinite(v[0]) && std::isfinite(v[26]), "a brick handed out is finite");
        } catch (const FormatError&) {
        }
      }
      if (verify == dataset::F32File::Verify::kFull) full = Outcome::kAccepted;
    } catch (const FormatError&) {
      require(verify == dataset::F32File::Verify::kFull || full == Outcome::kRejected,
              "a fully verified file passes the structural check");
    }
  }
  std::remove(path.c_str());
  return full;
}

Outcome manifestReader(const std::uint8_t* data, std::size_t size) {
  dataset::Manifest m;
  try {
    m = dataset::parseManifest(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const FormatError&) {
    return Outcome::kRejected;
  }
  // What is accepted is written back and read again unchanged.
  const std::string text = dataset::toJson(m);
  require(dataset::toJson(dataset::parseManifest(text, "fuzz")) == text,
          "an accepted manifest round-trips");
  require(!m.variables.empty() && m.variable(m.variables[0].name) != nullptr,
          "variables are found by name");
  return Outcome::kAccepted;
}

Outcome transferFunctionParser(const std::uint8_t* data, std::size_t size) {
  render::TransferFunction tf;
  try {
    tf = render::TransferFunction::parse(std::string(reinterpret_cast<const char*>(data), size),
                                         "fuzz");
  } catch (const FormatError&) {
    return Outcome::kRejected;
  }
  const render::TransferFunction back = render::TransferFunction::parse(tf.toText(), "fuzz");
  for (double v : {-1e300, -1.0, 0.0, 0.5, 1.0, 1e300}) {
    const render::Rgba c = tf.evaluate(v), d = back.evaluate(v);
    for (float x : {c.r, c.g, c.b, c.a})
      require(std::isfinite(x) && x >= 0 && x <= 1, "colour and opacity in [0, 1]");
    require(c.a == d.a && c.r == d.r, "the text form evaluates the same");
  }
  const double m = tf.maxOpacity(-1e300, 1e300);
  require(m >= 0 && m <= 1, "max opacity in [0, 1]");
  return Outcome::kAccepted;
}

Outcome cameraParser(const std::uint8_t* data, std::size_t size) {
  render::Camera c;
  try {
    c = render::Camera::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz", {});
  } catch (const FormatError&) {
    return Outcome::kRejected;
  }
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{c.width - 1, c.height - 1}}) {
    Vec3 o, d;
    c.ray(x, y, &o, &d);
    const double len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    require(std::isfinite(o.x + o.y + o.z) && std::fabs(len - 1) < 1e-9,
            "rays start at finite points along unit directions");
  }
  (void)c.describe();
  return Outcome::kAccepted;
}

Outcome blockTable(const std::uint8_t* data, std::size_t size) {
  Reader r{data, size};
  flash::BlockTable t;
  t.dims = 1 + r.byte() % 3;
  for (int a = 0; a < 3; ++a) t.blockCells[a] = a < t.dims ? 1 + r.byte() % 9 : 1;
  const int nb = r.byte() % 65;
  const bool withGid = r.byte() & 1;
  t.geometryEpsilon = (r.byte() & 1) ? 0x1p-24 : 0x1p-53;
  const double scale = (r.byte() & 1) ? 1.0 : 1e-9;
  for (int b = 0; b < nb; ++b) {
    // Two bytes: the level, and 255 for a level below 1 (read in this order).
    const int level = r.byte() % 9;
    const bool below = r.byte() == 255;
    t.refineLevel.push_back(level - (below ? 3 : 0));
    t.nodeType.push_back(r.byte() % 5);
    Box3 box;
    for (int a = 0; a < 3; ++a) {
      // Boxes on a coarse dyadic grid, so that valid trees are likely, with rare wild values.
      const int lo = r.byte(), len = r.byte();
      box.lo[a] = scale * lo / 16.0;
      box.hi[a] = scale * (lo + (len % 17)) / 16.0;
      if (len == 255) box.hi[a] = 1e308 * 10;  // inf
    }
    t.bbox.push_back(box);
  }
  if (withGid) {
    t.gidWidth = flash::gidWidthFor(t.dims);
    for (int i = 0; i < nb * t.gidWidth; ++i) t.gid.push_back(static_cast<int>(r.byte()) - 30);
  }
  flash::BuildResult built = flash::buildHierarchy(t);
  for (const Violation& v : built.violations) (void)v.toString();
  if (!built.usable || !built.violations.empty()) return Outcome::kRejected;
  const std::vector<Violation> structure = validateStructure(built.hierarchy);
  for (const Violation& v : structure) (void)v.toString();
  if (!structure.empty()) return Outcome::kRejected;
  // An accepted table is a linked tree: parents and children name each other, leaves have none.
  const Hierarchy& h = built.hierarchy;
  for (std::size_t b = 0; b < h.blocks.size(); ++b) {
    const Block& blk = h.blocks[b];
    for (int c = 0; c < 8; ++c) {
      const int child = blk.children[c];
      if (blk.leaf || c >= (1 << h.dims)) {
        require(child < 0, "leaves have no children");
      } else {
        require(child >= 0, "a parent has all its children");
        require(h.blocks[child].parent == static_cast<int>(b), "a child names its parent");
      }
    }
    if (blk.parent >= 0) require(!h.blocks[blk.parent].leaf, "a parent is not a leaf");
  }
  return Outcome::kAccepted;
}

}  // namespace amrcast::fuzz
