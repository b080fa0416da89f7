// The 8-bit brick cache `<var>.q8` (DESIGN §4, paper §4): quantization, writing, and a
// memory-mapped reader that checks every size, offset and the checksum before it trusts a
// byte. The byte layout is written down in docs/formats.md.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast::dataset {

enum class Mapping : std::uint32_t { kLinear = 0, kLog = 1 };
enum class NonFinitePolicy : std::uint32_t { kError = 0, kZero = 1, kClamp = 2 };
const char* toString(Mapping m);
const char* toString(NonFinitePolicy p);

// q = round(255 · (v − min)/(max − min)); log mapping does the same on log10(max(v, floor)).
// min == max is legal: every value quantizes to 0.
struct Quantizer {
  Mapping mapping = Mapping::kLinear;
  double min = 0, max = 0;  // data units
  double floor = 0;         // log mapping: smallest value represented (> 0)

  // Linear: over [lo, hi]. Log: floor = the given floor, or the smallest positive value seen.
  static Quantizer make(Mapping mapping, double lo, double hi, double floor);
  std::uint8_t quantize(double v) const;
  // quantize() of n values at once: the same bytes, without a call per value.
  void quantize(const float* v, std::size_t n, std::uint8_t* out) const;
  double dequantize(std::uint8_t q) const;
  // The width of one quantization step in the mapped domain (data units or decades).
  double step() const;

 private:
  double mappedLo() const;
  double mappedHi() const;
  double map(double v) const;
};

// Per-brick lossless compression of a .q8 cache (docs/formats.md, version 2): Blosc with LZ4 or
// Zstandard inside; constant bricks stored as their one value either way.
enum class Codec { kNone, kLz4, kZstd };
const char* toString(Codec c);
Codec parseCodec(const std::string& name);  // throws UsageError naming --compress

struct Q8Header {
  std::string variable;
  Box3 domain;
  Index3 blockCells{8, 8, 8};
  Index3 rootBlocks{1, 1, 1};
  std::uint32_t levelCount = 1;
  Index3 brickVerts{9, 9, 9};  // vertices per brick edge ((n+1) per block; the lattice if dense)
  Quantizer quantizer;
  NonFinitePolicy nonFinite = NonFinitePolicy::kError;
  std::uint64_t nonFiniteCount = 0;
  bool dense = false;          // one brick holding a whole uniform lattice
  Codec codec = Codec::kNone;  // kNone: version 1, bricks stored raw and aligned
};

struct Q8Block {
  int level = 0;
  bool leaf = true;
  Index3 coord;
  std::uint8_t qmin = 0, qmax = 0;  // for empty-space skipping
};

// Writes header, block table and bricks (each brickVerts-sized, x fastest) atomically.
// qmin/qmax of each block are computed here from its brick.
void writeQ8(const std::string& path, const Q8Header& header, std::vector<Q8Block> blocks,
             const std::vector<const std::uint8_t*>& bricks);

// writeQ8() a brick at a time, so that the bricks need not be in memory together: each is
// encoded and written as it is added, in block order, and the header and block table go in
// last. The file appears at `path` on commit() only; destroyed before, it leaves nothing.
//
// Several processes can write one file together (mpirun amrcast-convert): each encodes a run
// of consecutive blocks into a spool of its own (the Share constructor, then add()); the
// shares' stored sizes, exclusive-scanned in block order (MPI_Exscan), are their offsets;
// each copies its bricks into the file there (placeShare()), and one process writes the
// header, table and checksum from every share's summary (finishShared()). The file's bytes
// are those one Q8Writer would write.
class Q8Writer {
 public:
  Q8Writer(const std::string& path, const Q8Header& header, std::uint64_t blockCount);
  struct Share {};
  Q8Writer(Share, const std::string& spool, const Q8Header& header);
  ~Q8Writer();
  Q8Writer(const Q8Writer&) = delete;
  Q8Writer& operator=(const Q8Writer&) = delete;
  void add(Q8Block block, const std::uint8_t* brick);  // qmin/qmax computed here
  void commit();

  // A share's bytes so far.
  std::uint64_t storedBytes() const;
  // A share: its bricks copied into `file` (created if need be) at `offset` bytes past where
  // the file's bricks start, for a file of `blockCount` blocks (the spool goes with the
  // writer). Returns the share's summary (its table entries and checksum) for finishShared().
  std::vector<std::uint8_t> placeShare(const std::string& file, std::uint64_t blockCount,
                                       std::uint64_t offset);
  // The header, block table and trailer of `file`, whose shares are all placed, from their
  // summaries in block order.
  static void finishShared(const std::string& file, const Q8Header& header,
                           std::uint64_t blockCount,
                           const std::vector<std::vector<std::uint8_t>>& shares);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A memory-mapped, fully validated .q8 file. Throws FormatError naming the file and the field.
class Q8File {
 public:
  // kFull also checks the CRC-32 and every brick's stored min/max, reading the whole file;
  // kStructure checks every header and table field and the layout, so that a renderer can map
  // the file and touch only the bricks it needs.
  enum class Verify { kFull, kStructure };
  explicit Q8File(const std::string& path, Verify verify = Verify::kFull);
  ~Q8File();
  Q8File(const Q8File&) = delete;
  Q8File& operator=(const Q8File&) = delete;

  const Q8Header& header() const { return header_; }
  const std::vector<Q8Block>& blocks() const { return blocks_; }
  // Brick i's (n+1)³ bytes: in the mapping, or decoded once (a compressed cache) and kept for
  // the file's life. Thread-safe.
  const std::uint8_t* brick(std::size_t i) const {
    if (header_.codec == Codec::kNone) return base_ + dataOffset_ + i * stride_;
    return decoded(i);
  }
  std::uint64_t fileSize() const { return size_; }
  // The CRC-32 its trailer holds (of every byte before it; checked on opening with kFull).
  std::uint32_t crc() const;
  // Stored bytes of brick i (a compressed cache's may be 0: a constant brick).
  std::uint64_t storedBytes(std::size_t i) const;

 private:
  const std::uint8_t* decoded(std::size_t i) const;
  void readTable(std::uint64_t brickBytes);

  std::string path_;
  const std::uint8_t* base_ = nullptr;
  std::uint64_t size_ = 0, dataOffset_ = 0, stride_ = 0;
  Q8Header header_;
  std::vector<Q8Block> blocks_;
  // A compressed cache: each brick's offset and stored size, how it is stored (0 raw, 1
  // constant, 2 Blosc), and the bricks decoded so far.
  std::vector<std::uint64_t> offsets_, sizes_;
  std::vector<std::uint8_t> kinds_;
  mutable std::vector<std::unique_ptr<std::uint8_t[]>> decoded_;
  mutable std::mutex decodeMutex_;
};

}  // namespace amrcast::dataset
