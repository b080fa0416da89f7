// What the dataset's binary formats (.q8, .f32; docs/formats.md) share: little-endian fields,
// 64-byte alignment and zlib's CRC-32 over any length.
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace amrcast::dataset::bytes {

constexpr std::uint64_t kAlign = 64;

inline std::uint64_t align(std::uint64_t x) {
  return (x + kAlign - 1) / kAlign * kAlign;
}

// Little-endian field access (amrcast targets little-endian machines; memcpy keeps it
// alignment-safe).
template <typename T>
void put(std::vector<std::uint8_t>& b, std::uint64_t off, T v) {
  std::memcpy(b.data() + off, &v, sizeof(T));
}
template <typename T>
T get(const std::uint8_t* b, std::uint64_t off) {
  T v;
  std::memcpy(&v, b + off, sizeof(T));
  return v;
}

// crc running on over n bytes (zlib's crc32 takes at most 4 GiB at a time).
inline uLong crcOn(uLong c, const std::uint8_t* data, std::uint64_t n) {
  while (n > 0) {
    const uInt chunk = static_cast<uInt>(std::min<std::uint64_t>(n, 1u << 30));
    c = crc32(c, data, chunk);
    data += chunk;
    n -= chunk;
  }
  return c;
}

inline std::uint32_t crc(const std::uint8_t* data, std::uint64_t n) {
  return static_cast<std::uint32_t>(crcOn(crc32(0L, Z_NULL, 0), data, n));
}

// a · b, false on overflow.
inline bool mulOk(std::uint64_t a, std::uint64_t b, std::uint64_t* out) {
  return !__builtin_mul_overflow(a, b, out);
}

// The regular file at path mapped read-only, whole (*size bytes; munmap it). Throws FormatError
// naming the file when it cannot be opened or mapped, is not a regular file, or holds fewer than
// minSize bytes ("too small to be an amrcast <kind>").
const std::uint8_t* mapReadOnly(const std::string& path, std::uint64_t minSize, const char* kind,
                                std::uint64_t* size);

// The 8-byte trailer of a file whose head (written last, at offset 0) is followed by dataBytes of
// data with CRC-32 dataCrc: the CRC-32 of the whole file before the trailer, then four zero bytes.
void trailerFor(const std::vector<std::uint8_t>& head, uLong dataCrc, std::uint64_t dataBytes,
                std::uint8_t out[8]);

// Ends a file written data first (f positioned after the data; ok: every write so far
// succeeded): the trailer there, the head at offset 0, then f closed (and set to null). Throws
// Error naming path when any of it failed.
void finishFile(std::FILE*& f, bool ok, const std::vector<std::uint8_t>& head,
                const std::uint8_t trailer[8], const std::string& path);

}  // namespace amrcast::dataset::bytes
