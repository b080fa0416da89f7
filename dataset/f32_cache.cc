// The .f32 brick cache; layout in docs/formats.md.
#include "dataset/f32_cache.h"

#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "dataset/bytes.h"

namespace amrcast::dataset {
namespace {

using bytes::get;
using bytes::put;

constexpr char kMagic[8] = {'A', 'M', 'R', 'C', 'A', 'S', 'T', 'F'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint64_t kHeaderSize = 128;
constexpr std::uint64_t kTrailerSize = 8;
constexpr std::uint64_t kNameSize = 32;

std::uint64_t verticesOf(Index3 v) {
  return static_cast<std::uint64_t>(v.i) * static_cast<std::uint64_t>(v.j) *
         static_cast<std::uint64_t>(v.k);
}

}  // namespace

struct F32Writer::Impl {
  std::string path, variable;
  std::uint64_t count = 0, added = 0, vertices = 0, stride = 0;
  Index3 verts;
  AtomicFile out;
  FILE* f = nullptr;
  bool ok = true;
  uLong dataCrc = crc32(0L, Z_NULL, 0);
  std::vector<std::uint8_t> pad;

  Impl(const std::string& p, const std::string& var, std::uint64_t n, Index3 v)
      : path(p), variable(var), count(n), vertices(verticesOf(v)), verts(v), out(p) {
    if (var.size() >= kNameSize) throw UsageError(p + ": variable name '" + var + "' is too long");
    stride = bytes::align(4 * vertices);
    pad.assign(stride - 4 * vertices, 0);
  }
  ~Impl() {
    if (f) std::fclose(f);
  }
  void write(const std::uint8_t* d, std::uint64_t n) {
    ok = ok && (n == 0 || std::fwrite(d, 1, n, f) == n);
    dataCrc = bytes::crcOn(dataCrc, d, n);
  }
};

F32Writer::F32Writer(const std::string& path, const std::string& variable, std::uint64_t blockCount,
                     Index3 verts)
    : impl_(std::make_unique<Impl>(path, variable, blockCount, verts)) {
  Impl& m = *impl_;
  m.f = std::fopen(m.out.temp().c_str(), "wb");
  if (!m.f) throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  m.ok = std::fseek(m.f, static_cast<long>(kHeaderSize), SEEK_SET) == 0;
}

F32Writer::~F32Writer() = default;

void F32Writer::add(const float* brick) {
  Impl& m = *impl_;
  if (m.added == m.count) throw Error(m.path + ": more bricks than blocks");
  static_assert(sizeof(float) == 4, "float32 bricks");
  m.write(reinterpret_cast<const std::uint8_t*>(brick), 4 * m.vertices);
  m.write(m.pad.data(), m.pad.size());
  ++m.added;
}

void F32Writer::commit(std::uint32_t q8Crc) {
  Impl& m = *impl_;
  if (m.added != m.count) throw Error(m.path + ": fewer bricks than blocks");
  std::vector<std::uint8_t> head(kHeaderSize, 0);
  std::memcpy(head.data(), kMagic, 8);
  put<std::uint32_t>(head, 8, kVersion);
  put<std::uint32_t>(head, 12, static_cast<std::uint32_t>(kHeaderSize));
  std::memcpy(head.data() + 16, m.variable.data(), m.variable.size());
  put<std::uint64_t>(head, 48, m.count);
  for (int a = 0; a < 3; ++a) put<std::int64_t>(head, 56 + 8 * a, m.verts[a]);
  put<std::uint32_t>(head, 80, q8Crc);
  put<std::uint64_t>(head, 88, kHeaderSize);
  put<std::uint64_t>(head, 96, m.stride);
  const std::uint64_t data = m.count * m.stride;
  put<std::uint64_t>(head, 104, kHeaderSize + data + kTrailerSize);
  std::uint8_t trailer[8];
  bytes::trailerFor(head, m.dataCrc, data, trailer);
  bytes::finishFile(m.f, m.ok, head, trailer, m.path);
  m.out.commit();
}

F32File::F32File(const std::string& path, const Q8File& q8, Verify verify) : path_(path), q8_(q8) {
  auto fail = [&](const std::string& what) -> void { throw FormatError(path + ": " + what); };
  base_ = bytes::mapReadOnly(path, kHeaderSize + kTrailerSize, ".f32 cache", &size_);
  try {
    const std::uint8_t* b = base_;
    if (std::memcmp(b, kMagic, 8) != 0) fail("not an amrcast .f32 cache (bad magic)");
    const std::uint32_t version = get<std::uint32_t>(b, 8);
    if (version != kVersion)
      fail(".f32 version " + std::to_string(version) +
           " is not supported (this amrcast reads version 1)");
    if (get<std::uint32_t>(b, 12) != kHeaderSize) fail("bad header size");
    if (get<std::uint64_t>(b, 104) != size_) {
      fail("file size " + std::to_string(size_) + " differs from the recorded " +
           std::to_string(get<std::uint64_t>(b, 104)) + " (truncated or extended)");
    }
    if (get<std::uint32_t>(b, size_ - 4) != 0) fail("bad trailer");
    if (verify == Verify::kFull &&
        bytes::crc(b, size_ - kTrailerSize) != get<std::uint32_t>(b, size_ - kTrailerSize))
      fail("checksum mismatch (the file is damaged)");
    // Every field is checked even though the checksum matched: a file can be crafted.
    if (b[16 + kNameSize - 1] != 0) fail("variable name is not terminated");
    const Q8Header& h = q8.header();
    const std::string name(reinterpret_cast<const char*>(b + 16));
    if (name != h.variable)
      fail("holds variable '" + name + "', its .q8 cache '" + h.variable + "'");
    count_ = get<std::uint64_t>(b, 48);
    if (count_ != q8.blocks().size()) {
      fail("holds " + std::to_string(count_) + " bricks, its .q8 cache " +
           std::to_string(q8.blocks().size()) + " blocks");
    }
    for (int a = 0; a < 3; ++a) {
      if (get<std::int64_t>(b, 56 + 8 * a) != h.brickVerts[a])
        fail("brick vertices differ from its .q8 cache's");
    }
    if (get<std::uint32_t>(b, 80) != q8.crc()) {
      fail(
          "belongs to another .q8 cache (its recorded checksum is not the .q8 file's: convert "
          "again)");
    }
    vertices_ = verticesOf(h.brickVerts);
    stride_ = bytes::align(4 * vertices_);
    std::uint64_t data = 0;
    if (get<std::uint64_t>(b, 88) != kHeaderSize) fail("bad data offset");
    if (get<std::uint64_t>(b, 96) != stride_) fail("bad brick stride");
    if (!bytes::mulOk(count_, stride_, &data) || data != size_ - kHeaderSize - kTrailerSize)
      fail("its bricks do not fill the file");
  } catch (...) {
    munmap(const_cast<std::uint8_t*>(base_), size_);
    throw;
  }
}

F32File::~F32File() {
  if (base_) munmap(const_cast<std::uint8_t*>(base_), size_);
}

const float* F32File::brick(std::size_t i) const {
  const float* f = reinterpret_cast<const float*>(base_ + kHeaderSize + i * stride_);
  std::vector<std::uint8_t> q(vertices_);
  for (std::uint64_t j = 0; j < vertices_; ++j) {
    if (!std::isfinite(f[j]))
      throw FormatError(path_ + ": block " + std::to_string(i + 1) + ": a value is not finite");
  }
  q8_.header().quantizer.quantize(f, vertices_, q.data());
  if (std::memcmp(q.data(), q8_.brick(i), vertices_) != 0) {
    throw FormatError(path_ + ": block " + std::to_string(i + 1) +
                      ": values disagree with its .q8 cache's bytes (the file is damaged)");
  }
  return f;
}

}  // namespace amrcast::dataset
