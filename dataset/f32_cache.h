// The float brick cache `<var>.f32` (docs/formats.md): the float32 vertex bricks of the blocks of
// `<var>.q8`, in its block table's order, so that a render of float data (`--data float`, and
// --target-psnr's measure of the 8-bit cache's error) maps them instead of loading OpenVDB,
// whose library alone costs ~70 ms of start-up. Written beside the .q8 cache by a one-process
// conversion that writes levels.vdb; without it, float data comes from levels.vdb as before.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "common/geometry.h"
#include "dataset/q8_cache.h"

namespace amrcast::dataset {

// Writes the bricks in block order, each as it is added; the file appears at `path` on
// commit() only (destroyed before, it leaves nothing).
class F32Writer {
 public:
  // blockCount bricks of verts vertices each (x fastest), for the variable `variable`.
  F32Writer(const std::string& path, const std::string& variable, std::uint64_t blockCount,
            Index3 verts);
  ~F32Writer();
  F32Writer(const F32Writer&) = delete;
  F32Writer& operator=(const F32Writer&) = delete;
  void add(const float* brick);
  // q8Crc: the checksum of the .q8 file these bricks belong to (Q8File::crc()), which ties the
  // two together.
  void commit(std::uint32_t q8Crc);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A memory-mapped .f32 file (q8 must outlive it), checked against the .q8 file it belongs to
// before any byte is trusted: its layout, variable, block count, brick size and the .q8 file's
// checksum; with kFull, its own CRC-32 too. Throws FormatError naming the file and the field.
class F32File {
 public:
  enum class Verify { kFull, kStructure };
  F32File(const std::string& path, const Q8File& q8, Verify verify = Verify::kStructure);
  ~F32File();
  F32File(const F32File&) = delete;
  F32File& operator=(const F32File&) = delete;

  // Brick i's vertices (x fastest), after checking that every one is finite and quantizes to
  // the byte the .q8 brick holds: a damaged brick is named, not rendered. Thread-safe.
  const float* brick(std::size_t i) const;
  std::uint64_t fileSize() const { return size_; }

 private:
  std::string path_;
  const Q8File& q8_;
  const std::uint8_t* base_ = nullptr;
  std::uint64_t size_ = 0, count_ = 0, vertices_ = 0, stride_ = 0;
};

}  // namespace amrcast::dataset
