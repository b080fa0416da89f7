// The .q8 brick cache; layout in docs/formats.md.
#include "dataset/q8_cache.h"

#include <blosc.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "common/atomic_file.h"
#include "common/error.h"
#include "dataset/bytes.h"

namespace amrcast::dataset {
namespace {

constexpr char kMagic[8] = {'A', 'M', 'R', 'C', 'A', 'S', 'T', 'Q'};
constexpr std::uint32_t kVersion = 1;                         // raw, aligned bricks
constexpr std::uint32_t kCompressedVersion = 2;               // per-brick compression (Codec)
constexpr std::uint32_t kCompressedFlag = 2;                  // flags bit 1
enum : std::uint8_t { kRaw = 0, kConstant = 1, kBlosc = 2 };  // how a brick is stored
constexpr std::uint64_t kHeaderSize = 256;
constexpr std::uint64_t kEntrySize = 40;
constexpr std::uint64_t kTrailerSize = 8;
constexpr std::int64_t kMaxVerts = 1 << 20;
using bytes::align;
using bytes::crc;
using bytes::get;
using bytes::mulOk;
using bytes::put;

// Brick i stored: nothing for a constant brick, Blosc's output where it is smaller, else raw.
std::vector<std::uint8_t> storeBrick(const std::uint8_t* d, std::uint64_t n, const Q8Block& b,
                                     Codec codec, std::uint8_t* kind) {
  if (b.qmin == b.qmax) {
    *kind = kConstant;
    return {};
  }
  std::vector<std::uint8_t> out(n + BLOSC_MAX_OVERHEAD);
  const int stored =
      blosc_compress_ctx(codec == Codec::kZstd ? 5 : 9, BLOSC_NOSHUFFLE, 1, n, d, out.data(),
                         out.size(), codec == Codec::kZstd ? "zstd" : "lz4", 0, 1);
  if (stored <= 0 || static_cast<std::uint64_t>(stored) >= n) {
    *kind = kRaw;
    return std::vector<std::uint8_t>(d, d + n);
  }
  *kind = kBlosc;
  out.resize(static_cast<std::size_t>(stored));
  return out;
}

}  // namespace

const char* toString(Codec c) {
  return c == Codec::kLz4 ? "lz4" : c == Codec::kZstd ? "zstd" : "none";
}

Codec parseCodec(const std::string& name) {
  if (name == "none") return Codec::kNone;
  if (name == "lz4") return Codec::kLz4;
  if (name == "zstd") return Codec::kZstd;
  throw UsageError("--compress: unknown codec '" + name + "' (none, lz4 or zstd)");
}

const char* toString(Mapping m) {
  return m == Mapping::kLog ? "log" : "linear";
}
const char* toString(NonFinitePolicy p) {
  return p == NonFinitePolicy::kZero ? "zero" : p == NonFinitePolicy::kClamp ? "clamp" : "error";
}

Quantizer Quantizer::make(Mapping mapping, double lo, double hi, double floor) {
  Quantizer q;
  q.mapping = mapping;
  q.min = lo;
  q.max = hi;
  if (mapping == Mapping::kLog) {
    if (!(hi > 0))
      throw UsageError("--quantize log needs positive values (the maximum is " +
                       std::to_string(hi) + ")");
    q.floor = floor > 0 ? floor : (lo > 0 ? lo : hi * 1e-30);
  }
  return q;
}

double Quantizer::map(double v) const {
  return mapping == Mapping::kLog ? std::log10(std::max(v, floor)) : v;
}
double Quantizer::mappedLo() const {
  return map(min);
}
double Quantizer::mappedHi() const {
  return map(max);
}

std::uint8_t Quantizer::quantize(double v) const {
  const double lo = mappedLo(), hi = mappedHi();
  if (!(hi > lo)) return 0;
  const double t = (map(v) - lo) / (hi - lo);
  if (!(t > 0)) return 0;  // also NaN
  if (t >= 1) return 255;
  return static_cast<std::uint8_t>(255.0 * t + 0.5);  // t in (0, 1): round half up
}

void Quantizer::quantize(const float* v, std::size_t n, std::uint8_t* out) const {
  if (mapping != Mapping::kLinear) {
    for (std::size_t i = 0; i < n; ++i) out[i] = quantize(v[i]);
    return;
  }
  const double lo = min, hi = max;  // mappedLo(), mappedHi() of the linear mapping
  if (!(hi > lo)) {
    std::fill_n(out, n, std::uint8_t{0});
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double t = (static_cast<double>(v[i]) - lo) / (hi - lo);
    out[i] = !(t > 0) ? 0 : t >= 1 ? 255 : static_cast<std::uint8_t>(255.0 * t + 0.5);
  }
}

double Quantizer::dequantize(std::uint8_t q) const {
  const double lo = mappedLo(), hi = mappedHi();
  const double m = hi > lo ? lo + (hi - lo) * (q / 255.0) : lo;
  return mapping == Mapping::kLog ? std::pow(10.0, m) : m;
}

double Quantizer::step() const {
  return (mappedHi() - mappedLo()) / 255.0;
}

struct Q8Writer::Impl {
  std::string path;
  Q8Header header;
  std::uint64_t count = 0, brickBytes = 0, stride = 0, dataOffset = 0, end = 0;
  bool compressed = false;
  AtomicFile out;
  FILE* f = nullptr;
  bool ok = true;
  uLong dataCrc = crc32(0L, Z_NULL, 0);
  std::vector<Q8Block> blocks;
  std::vector<std::uint8_t> kinds;
  std::vector<std::uint64_t> offsets;
  std::vector<std::uint8_t> pad;

  // The layout of a file of n blocks; a share's spool (n unknown) holds bricks from offset 0.
  Impl(const std::string& p, const Q8Header& h, std::uint64_t n, bool share = false)
      : path(p), header(h), count(n), out(p) {
    if (h.variable.size() >= 32)
      throw UsageError(p + ": variable name '" + h.variable + "' is too long");
    brickBytes = static_cast<std::uint64_t>(h.brickVerts.i * h.brickVerts.j * h.brickVerts.k);
    compressed = h.codec != Codec::kNone;
    // Version 1: bricks at a 64-byte stride. Version 2: packed, each as storeBrick left it.
    stride = compressed ? brickBytes : align(brickBytes);
    pad.assign(compressed ? 0 : stride - brickBytes, 0);
    dataOffset = share ? 0 : dataStart(n);
    end = dataOffset;
  }
  // Where the bricks of a file of n blocks start: after the header and the block table.
  static std::uint64_t dataStart(std::uint64_t n) { return align(kHeaderSize + kEntrySize * n); }
  ~Impl() {
    if (f) std::fclose(f);
  }

  void write(const std::uint8_t* d, std::uint64_t bytes) {
    ok = ok && (bytes == 0 || std::fwrite(d, 1, bytes, f) == bytes);
    dataCrc = bytes::crcOn(dataCrc, d, bytes);
    end += bytes;
  }

  // The trailer: the CRC-32 of the whole file before it (the head's, then the bricks' after
  // it) and four zero bytes.
  void trailer(const std::vector<std::uint8_t>& head, std::uint8_t bytes[8]) const {
    bytes::trailerFor(head, dataCrc, end - dataOffset, bytes);
  }

  // The header and the block table, padded to the first brick.
  std::vector<std::uint8_t> head() const {
    const Q8Header& h = header;
    std::vector<std::uint8_t> head(dataOffset, 0);
    std::memcpy(head.data(), kMagic, 8);
    put<std::uint32_t>(head, 8, compressed ? kCompressedVersion : kVersion);
    put<std::uint32_t>(head, 12, static_cast<std::uint32_t>(kHeaderSize));
    std::memcpy(head.data() + 16, h.variable.data(), h.variable.size());
    for (int a = 0; a < 3; ++a) {
      put<double>(head, 48 + 8 * a, h.domain.lo[a]);
      put<double>(head, 72 + 8 * a, h.domain.hi[a]);
      put<std::int32_t>(head, 96 + 4 * a, static_cast<std::int32_t>(h.blockCells[a]));
      put<std::int64_t>(head, 112 + 8 * a, h.rootBlocks[a]);
      put<std::int64_t>(head, 192 + 8 * a, h.brickVerts[a]);
    }
    put<std::uint32_t>(head, 108, h.levelCount);
    put<std::uint64_t>(head, 136, count);
    put<double>(head, 144, h.quantizer.min);
    put<double>(head, 152, h.quantizer.max);
    put<std::uint32_t>(head, 160, static_cast<std::uint32_t>(h.quantizer.mapping));
    put<std::uint32_t>(head, 164, static_cast<std::uint32_t>(h.nonFinite));
    put<double>(head, 168, h.quantizer.floor);
    put<std::uint64_t>(head, 176, h.nonFiniteCount);
    put<std::uint32_t>(head, 184, (h.dense ? 1u : 0u) | (compressed ? kCompressedFlag : 0u));
    put<std::uint32_t>(head, 188, static_cast<std::uint32_t>(h.codec));
    put<std::uint64_t>(head, 216, kHeaderSize);
    put<std::uint64_t>(head, 224, dataOffset);
    put<std::uint64_t>(head, 232, stride);
    put<std::uint64_t>(head, 240, end + kTrailerSize);
    for (std::uint64_t i = 0; i < count; ++i) {
      const Q8Block& b = blocks[i];
      const std::uint64_t e = kHeaderSize + kEntrySize * i;
      put<std::int32_t>(head, e, b.level);
      head[e + 4] = b.leaf ? 1 : 2;
      head[e + 5] = b.qmin;
      head[e + 6] = b.qmax;
      if (compressed) head[e + 7] = kinds[i];
      for (int a = 0; a < 3; ++a) put<std::int64_t>(head, e + 8 + 8 * a, b.coord[a]);
      put<std::uint64_t>(head, e + 32, offsets[i]);
    }
    return head;
  }
};

Q8Writer::Q8Writer(const std::string& path, const Q8Header& h, std::uint64_t blockCount) {
  impl_ = std::make_unique<Impl>(path, h, blockCount);
  Impl& m = *impl_;
  m.blocks.reserve(blockCount);
  m.offsets.reserve(blockCount);
  m.f = std::fopen(m.out.temp().c_str(), "wb");
  if (!m.f) throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  // The bricks first, from the data offset; the header and table once every brick is known.
  m.ok = std::fseek(m.f, static_cast<long>(m.dataOffset), SEEK_SET) == 0;
}

Q8Writer::Q8Writer(Share, const std::string& spool, const Q8Header& h) {
  impl_ = std::make_unique<Impl>(spool, h, std::numeric_limits<std::uint64_t>::max(), true);
  Impl& m = *impl_;
  m.f = std::fopen(m.out.temp().c_str(), "wb");  // never committed: removed with the writer
  if (!m.f) throw Error(spool + ": cannot create (" + std::strerror(errno) + ")");
}

Q8Writer::~Q8Writer() = default;

std::uint64_t Q8Writer::storedBytes() const {
  return impl_->end - impl_->dataOffset;
}

namespace {

// Writes n bytes at `at` of fd; false on failure.
bool writeAt(int fd, const std::uint8_t* d, std::uint64_t n, std::uint64_t at) {
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, d, n, static_cast<off_t>(at));
    if (w <= 0) return false;
    d += w;
    at += static_cast<std::uint64_t>(w);
    n -= static_cast<std::uint64_t>(w);
  }
  return true;
}

}  // namespace

std::vector<std::uint8_t> Q8Writer::placeShare(const std::string& file, std::uint64_t blockCount,
                                               std::uint64_t offset) {
  Impl& m = *impl_;
  bool ok = m.ok && std::fflush(m.f) == 0;
  const int to = ::open(file.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  const int from = ::open(m.out.temp().c_str(), O_RDONLY | O_CLOEXEC);
  ok = ok && to >= 0 && from >= 0;
  const std::uint64_t at = Impl::dataStart(blockCount) + offset;
  std::vector<std::uint8_t> buffer(std::size_t{1} << 20);
  for (std::uint64_t done = 0; ok && done < m.end;) {
    const ssize_t got = ::pread(from, buffer.data(), buffer.size(), static_cast<off_t>(done));
    ok = got > 0 && writeAt(to, buffer.data(), static_cast<std::uint64_t>(got), at + done);
    done += got > 0 ? static_cast<std::uint64_t>(got) : 0;
  }
  if (from >= 0) ::close(from);
  ok = to >= 0 && ::close(to) == 0 && ok;
  if (!ok) throw Error(file + ": cannot write (" + std::strerror(errno) + ")");
  std::vector<std::uint8_t> s;
  auto put64 = [&s](std::uint64_t v) {
    for (int b = 0; b < 8; ++b) s.push_back(static_cast<std::uint8_t>(v >> (8 * b)));
  };
  put64(m.blocks.size());
  put64(m.end);
  put64(m.dataCrc);
  for (std::size_t i = 0; i < m.blocks.size(); ++i) {
    const Q8Block& b = m.blocks[i];
    put64(static_cast<std::uint64_t>(static_cast<std::int64_t>(b.level)));
    s.push_back(b.leaf ? 1 : 0);
    s.push_back(b.qmin);
    s.push_back(b.qmax);
    s.push_back(m.compressed ? m.kinds[i] : 0);
    for (int a = 0; a < 3; ++a) put64(static_cast<std::uint64_t>(b.coord[a]));
    put64(m.offsets[i]);
  }
  return s;
}

void Q8Writer::finishShared(const std::string& file, const Q8Header& h, std::uint64_t blockCount,
                            const std::vector<std::vector<std::uint8_t>>& shares) {
  Impl m(file, h, blockCount);
  for (const std::vector<std::uint8_t>& s : shares) {
    std::size_t at = 0;
    auto get64 = [&]() {
      std::uint64_t v = 0;
      for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(s.at(at++)) << (8 * b);
      return v;
    };
    const std::uint64_t count = get64(), bytes = get64();
    const uLong crc = static_cast<uLong>(get64());
    for (std::uint64_t i = 0; i < count; ++i) {
      Q8Block b;
      b.level = static_cast<int>(static_cast<std::int64_t>(get64()));
      b.leaf = s.at(at++) != 0;
      b.qmin = s.at(at++);
      b.qmax = s.at(at++);
      m.kinds.push_back(s.at(at++));
      for (int a = 0; a < 3; ++a) b.coord[a] = static_cast<std::int64_t>(get64());
      m.offsets.push_back(m.end + get64());
      m.blocks.push_back(b);
    }
    m.dataCrc = crc32_combine(m.dataCrc, crc, static_cast<z_off_t>(bytes));
    m.end += bytes;
  }
  if (m.blocks.size() != blockCount) throw Error(file + ": block table and bricks disagree");
  const std::vector<std::uint8_t> head = m.head();
  std::uint8_t trailer[8];
  m.trailer(head, trailer);
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  bool ok = fd >= 0 && writeAt(fd, trailer, 8, m.end) && writeAt(fd, head.data(), head.size(), 0);
  ok = fd >= 0 && ::close(fd) == 0 && ok;
  if (!ok) throw Error(file + ": cannot write (" + std::strerror(errno) + ")");
}

void Q8Writer::add(Q8Block b, const std::uint8_t* d) {
  Impl& m = *impl_;
  if (m.blocks.size() >= m.count) throw Error(m.path + ": more bricks than blocks");
  b.qmin = 255;
  b.qmax = 0;
  for (std::uint64_t j = 0; j < m.brickBytes; ++j) {
    b.qmin = std::min(b.qmin, d[j]);
    b.qmax = std::max(b.qmax, d[j]);
  }
  m.offsets.push_back(m.end);
  if (m.compressed) {
    std::uint8_t kind = 0;
    const std::vector<std::uint8_t> stored = storeBrick(d, m.brickBytes, b, m.header.codec, &kind);
    m.kinds.push_back(kind);
    m.write(stored.data(), stored.size());
  } else {
    m.write(d, m.brickBytes);
    m.write(m.pad.data(), m.pad.size());
  }
  m.blocks.push_back(b);
}

void Q8Writer::commit() {
  Impl& m = *impl_;
  if (m.blocks.size() != m.count) throw Error(m.path + ": block table and bricks disagree");
  const std::vector<std::uint8_t> head = m.head();
  std::uint8_t trailer[8];
  m.trailer(head, trailer);
  bytes::finishFile(m.f, m.ok, head, trailer, m.path);
  m.out.commit();
}

void writeQ8(const std::string& path, const Q8Header& h, std::vector<Q8Block> blocks,
             const std::vector<const std::uint8_t*>& bricks) {
  if (blocks.size() != bricks.size()) throw Error(path + ": block table and bricks disagree");
  Q8Writer w(path, h, blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) w.add(blocks[i], bricks[i]);
  w.commit();
}

Q8File::Q8File(const std::string& path, Verify verify) : path_(path) {
  auto fail = [&](const std::string& what) -> void { throw FormatError(path + ": " + what); };
  base_ = bytes::mapReadOnly(path, kHeaderSize + kTrailerSize, ".q8 cache", &size_);
  try {
    const std::uint8_t* b = base_;
    if (std::memcmp(b, kMagic, 8) != 0) fail("not an amrcast .q8 cache (bad magic)");
    const std::uint32_t version = get<std::uint32_t>(b, 8);
    if (version != kVersion && version != kCompressedVersion)
      fail(".q8 version " + std::to_string(version) +
           " is not supported (this amrcast reads versions 1 and 2)");
    const bool compressed = version == kCompressedVersion;
    if (get<std::uint32_t>(b, 12) != kHeaderSize) fail("bad header size");
    if (get<std::uint64_t>(b, 240) != size_) {
      fail("file size " + std::to_string(size_) + " differs from the recorded " +
           std::to_string(get<std::uint64_t>(b, 240)) + " (truncated or extended)");
    }
    std::uint32_t stored;
    std::memcpy(&stored, b + size_ - kTrailerSize, 4);
    if (get<std::uint32_t>(b, size_ - 4) != 0) fail("bad trailer");
    if (verify == Verify::kFull && bytes::crc(b, size_ - kTrailerSize) != stored) {
      fail("checksum mismatch (the file is damaged)");
    }

    // Every field is checked even though the checksum matched: a file can be crafted.
    Q8Header& h = header_;
    if (b[16 + 31] != 0) fail("variable name is not terminated");
    h.variable = std::string(reinterpret_cast<const char*>(b + 16));
    for (int a = 0; a < 3; ++a) {
      h.domain.lo[a] = get<double>(b, 48 + 8 * a);
      h.domain.hi[a] = get<double>(b, 72 + 8 * a);
      h.blockCells[a] = get<std::int32_t>(b, 96 + 4 * a);
      h.rootBlocks[a] = get<std::int64_t>(b, 112 + 8 * a);
      h.brickVerts[a] = get<std::int64_t>(b, 192 + 8 * a);
      if (!std::isfinite(h.domain.lo[a]) || !std::isfinite(h.domain.hi[a]) ||
          !(h.domain.hi[a] > h.domain.lo[a])) {
        fail("bad domain");
      }
      if (h.blockCells[a] < 1 || h.blockCells[a] > kMaxVerts) fail("bad block size");
      if (h.rootBlocks[a] < 1 || h.rootBlocks[a] > kMaxVerts) fail("bad root block count");
      // One vertex layer along z is a 2D cache: one cell and one root block deep.
      const bool flat =
          a == 2 && h.brickVerts[a] == 1 && h.blockCells[a] == 1 && h.rootBlocks[a] == 1;
      if ((h.brickVerts[a] < 2 && !flat) || h.brickVerts[a] > kMaxVerts) fail("bad brick size");
    }
    h.levelCount = get<std::uint32_t>(b, 108);
    if (h.levelCount < 1 || h.levelCount > 40)
      fail("bad level count " + std::to_string(h.levelCount));
    const std::uint64_t n = get<std::uint64_t>(b, 136);
    const std::uint32_t mapping = get<std::uint32_t>(b, 160), policy = get<std::uint32_t>(b, 164);
    if (mapping > 1) fail("bad quantization mapping");
    if (policy > 2) fail("bad non-finite policy");
    h.quantizer.mapping = static_cast<Mapping>(mapping);
    h.nonFinite = static_cast<NonFinitePolicy>(policy);
    h.quantizer.min = get<double>(b, 144);
    h.quantizer.max = get<double>(b, 152);
    h.quantizer.floor = get<double>(b, 168);
    if (!std::isfinite(h.quantizer.min) || !std::isfinite(h.quantizer.max) ||
        h.quantizer.min > h.quantizer.max) {
      fail("bad value range");
    }
    if (h.quantizer.mapping == Mapping::kLog &&
        !(h.quantizer.floor > 0 && std::isfinite(h.quantizer.floor))) {
      fail("bad log floor");
    }
    h.nonFiniteCount = get<std::uint64_t>(b, 176);
    const std::uint32_t flags = get<std::uint32_t>(b, 184), codec = get<std::uint32_t>(b, 188);
    if ((flags & ~(1u | kCompressedFlag)) != 0 || ((flags & kCompressedFlag) != 0) != compressed ||
        get<std::uint64_t>(b, 248) != 0 || (compressed ? codec < 1 || codec > 2 : codec != 0))
      fail("bad flags");
    h.dense = (flags & 1u) != 0;
    h.codec = static_cast<Codec>(codec);
    const std::uint64_t brickBytes =
        static_cast<std::uint64_t>(h.brickVerts.i) * h.brickVerts.j * h.brickVerts.k;
    std::uint64_t table = 0, bricks = 0;
    if (!mulOk(n, kEntrySize, &table) || !mulOk(n, compressed ? 0 : align(brickBytes), &bricks))
      fail("bad block count");
    dataOffset_ = get<std::uint64_t>(b, 224);
    stride_ = get<std::uint64_t>(b, 232);
    if (get<std::uint64_t>(b, 216) != kHeaderSize) fail("bad block table offset");
    if (table > size_ || dataOffset_ != align(kHeaderSize + table)) fail("bad data offset");
    if (stride_ != (compressed ? brickBytes : align(brickBytes))) fail("bad brick stride");
    if (!compressed && (bricks > size_ || dataOffset_ + bricks + kTrailerSize != size_))
      fail("sizes do not add up to the file size");
    if (compressed && dataOffset_ + kTrailerSize > size_)
      fail("sizes do not add up to the file size");
    if (h.dense && n != 1) fail("a dense cache holds exactly one brick");
    blocks_.resize(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t e = kHeaderSize + kEntrySize * i;
      Q8Block& blk = blocks_[i];
      blk.level = get<std::int32_t>(b, e);
      const std::string where = "block " + std::to_string(i + 1) + ": ";
      if (blk.level < 0 || blk.level >= static_cast<int>(h.levelCount)) fail(where + "bad level");
      if (b[e + 4] != 1 && b[e + 4] != 2) fail(where + "bad leaf/parent flag");
      blk.leaf = b[e + 4] == 1;
      blk.qmin = b[e + 5];
      blk.qmax = b[e + 6];
      if (b[e + 7] != 0 && !compressed) fail(where + "bad padding");
      for (int a = 0; a < 3; ++a) {
        blk.coord[a] = get<std::int64_t>(b, e + 8 + 8 * a);
        const std::int64_t limit = h.rootBlocks[a] << std::min(blk.level, 40);
        if (blk.coord[a] < 0 || blk.coord[a] >= limit)
          fail(where + "coordinates outside the domain");
      }
      if (!compressed && get<std::uint64_t>(b, e + 32) != dataOffset_ + stride_ * i)
        fail(where + "bad brick offset");
    }
    if (compressed) readTable(brickBytes);
    for (std::uint64_t i = 0; i < n && verify == Verify::kFull; ++i) {
      const Q8Block& blk = blocks_[i];
      const std::string where = "block " + std::to_string(i + 1) + ": ";
      std::uint8_t lo = 255, hi = 0;
      const std::uint8_t* d = brick(i);
      for (std::uint64_t j = 0; j < brickBytes; ++j) {
        lo = std::min(lo, d[j]);
        hi = std::max(hi, d[j]);
      }
      if (lo != blk.qmin || hi != blk.qmax) fail(where + "stored min/max disagree with the brick");
    }
  } catch (...) {
    munmap(const_cast<std::uint8_t*>(base_), size_);
    base_ = nullptr;
    throw;
  }
}

// A compressed cache's table: offsets in order within the data, and each brick's stored form
// consistent with its size (raw: the brick's bytes; constant: none, and min = max; Blosc: a
// valid Blosc buffer that decodes to the brick's bytes).
void Q8File::readTable(std::uint64_t brickBytes) {
  const std::uint64_t n = blocks_.size(), end = size_ - kTrailerSize;
  offsets_.resize(n);
  sizes_.resize(n);
  kinds_.resize(n);
  decoded_.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint64_t e = kHeaderSize + kEntrySize * i;
    offsets_[i] = get<std::uint64_t>(base_, e + 32);
    kinds_[i] = base_[e + 7];
  }
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::string where = path_ + ": block " + std::to_string(i + 1) + ": ";
    const std::uint64_t next = i + 1 < n ? offsets_[i + 1] : end;
    if (offsets_[i] < dataOffset_ || offsets_[i] > next || next > end)
      throw FormatError(where + "bad brick offset");
    sizes_[i] = next - offsets_[i];
    const std::uint8_t kind = kinds_[i];
    bool ok = false;
    if (kind == kRaw) {
      ok = sizes_[i] == brickBytes;
    } else if (kind == kConstant) {
      ok = sizes_[i] == 0 && blocks_[i].qmin == blocks_[i].qmax;
    } else if (kind == kBlosc) {
      std::size_t decoded = 0;
      ok = sizes_[i] >= BLOSC_MIN_HEADER_LENGTH &&
           blosc_cbuffer_validate(base_ + offsets_[i], sizes_[i], &decoded) == 0 &&
           decoded == brickBytes;
    }
    if (!ok) throw FormatError(where + "bad stored brick (kind " + std::to_string(kind) + ")");
  }
  if (n > 0 && offsets_[0] != dataOffset_) throw FormatError(path_ + ": bad data offset");
}

std::uint32_t Q8File::crc() const {
  return get<std::uint32_t>(base_, size_ - kTrailerSize);
}

std::uint64_t Q8File::storedBytes(std::size_t i) const {
  return header_.codec == Codec::kNone ? stride_ : sizes_[i];
}

const std::uint8_t* Q8File::decoded(std::size_t i) const {
  if (kinds_[i] == kRaw) return base_ + offsets_[i];
  std::lock_guard<std::mutex> lock(decodeMutex_);
  if (decoded_[i]) return decoded_[i].get();
  const std::uint64_t n = stride_;  // the brick's bytes
  auto out = std::make_unique<std::uint8_t[]>(n);
  if (kinds_[i] == kConstant) {
    std::memset(out.get(), blocks_[i].qmin, n);
  } else if (blosc_decompress_ctx(base_ + offsets_[i], out.get(), n, 1) != static_cast<int>(n)) {
    throw FormatError(path_ + ": block " + std::to_string(i + 1) + ": cannot decode its brick");
  }
  decoded_[i] = std::move(out);
  return decoded_[i].get();
}

Q8File::~Q8File() {
  if (base_) munmap(const_cast<std::uint8_t*>(base_), size_);
}

}  // namespace amrcast::dataset
