// Fuzz target bodies; see fuzz_targets.h.
#include "tests/fuzz/fuzz_targets.h"

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "flash/block_table.h"
#include "common/error.h"
#include "dataset/manifest.h"
#include "dataset/q8_cache.h"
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

}  // namespace

int q8Reader(const std::uint8_t* data, std::size_t size) {
  FILE* f = std::fopen(scratch().c_str(), "wb");
  if (!f) return 0;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  for (auto verify : {dataset::Q8File::Verify::kFull, dataset::Q8File::Verify::kStructure}) {
    try {
      dataset::Q8File q(scratch(), verify);
      // Touch what a renderer touches.
      unsigned sum = 0;
      const Index3 v = q.header().brickVerts;
      const std::uint64_t n = static_cast<std::uint64_t>(v.i) * v.j * v.k;
      for (std::size_t b = 0; b < q.blocks().size(); ++b) {
        sum += q.brick(b)[0] + q.brick(b)[n - 1];
      }
      (void)q.header().quantizer.dequantize(static_cast<std::uint8_t>(sum));
    } catch (const FormatError&) {
    }
  }
  std::remove(scratch().c_str());
  return 0;
}

int manifestReader(const std::uint8_t* data, std::size_t size) {
  try {
    dataset::Manifest m = dataset::parseManifest(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    (void)m.variable("dens");
  } catch (const FormatError&) {
  }
  return 0;
}

int transferFunctionParser(const std::uint8_t* data, std::size_t size) {
  try {
    render::TransferFunction tf = render::TransferFunction::parse(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    for (double v : {-1e300, -1.0, 0.0, 0.5, 1.0, 1e300}) (void)tf.evaluate(v);
    (void)tf.maxOpacity(-1e300, 1e300);
    (void)tf.toText();
  } catch (const FormatError&) {
  }
  return 0;
}

int cameraParser(const std::uint8_t* data, std::size_t size) {
  try {
    render::Camera c =
        render::Camera::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz", {});
    Vec3 o, d;
    c.ray(0, 0, &o, &d);
    c.ray(c.width - 1, c.height - 1, &o, &d);
    (void)c.describe();
  } catch (const FormatError&) {
  }
  return 0;
}

int blockTable(const std::uint8_t* data, std::size_t size) {
  Reader r{data, size};
  flash::BlockTable t;
  t.dims = 1 + r.byte() % 3;
  for (int a = 0; a < 3; ++a) t.blockCells[a] = a < t.dims ? 1 + r.byte() % 9 : 1;
  const int nb = r.byte() % 65;
  const bool withGid = r.byte() & 1;
  t.geometryEpsilon = (r.byte() & 1) ? 0x1p-24 : 0x1p-53;
  const double scale = (r.byte() & 1) ? 1.0 : 1e-9;
  for (int b = 0; b < nb; ++b) {
    t.refineLevel.push_back(static_cast<int>(r.byte() % 9) - (r.byte() == 255 ? 3 : 0));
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
  if (built.usable) {
    for (const Violation& v : validateStructure(built.hierarchy)) (void)v.toString();
  }
  for (const Violation& v : built.violations) (void)v.toString();
  return 0;
}

}  // namespace amrcast::fuzz
