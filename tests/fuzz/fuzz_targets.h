// Entry points of the fuzz targets (DESIGN §8 hardening): each takes arbitrary bytes and must
// answer with a clean error or a result — never a crash, a hang or undefined behaviour — and
// what it accepts must hold the invariants checked here (a broken invariant aborts, which the
// fuzzer reports as a finding). The same functions run the corpus and every regression input in
// the ordinary test suite, whose expected outcomes are pinned (corpus/outcomes.txt).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace amrcast::fuzz {

enum class Outcome { kRejected, kAccepted };
const char* toString(Outcome o);

Outcome q8Reader(const std::uint8_t* data, std::size_t size);
// The bytes are a .f32 cache, read against a fixed .q8 cache of one 3³-vertex block
// (f32Companion()). Accepted: it passes the full check.
Outcome f32Reader(const std::uint8_t* data, std::size_t size);
// The companion .q8 file (written once per process) and a valid .f32 file for it: the seed.
const std::string& f32Companion();
std::string validF32ForCompanion();
Outcome manifestReader(const std::uint8_t* data, std::size_t size);
Outcome transferFunctionParser(const std::uint8_t* data, std::size_t size);
Outcome cameraParser(const std::uint8_t* data, std::size_t size);
// The bytes describe a block table (dimensionality, block size, levels, node types, boxes,
// gid); it is placed on lattices, linked and validated. Accepted: no violation at all.
Outcome blockTable(const std::uint8_t* data, std::size_t size);
// The bytes are edits (4 bytes each: kind, which, where, what) made through the HDF5 API to a
// small valid FLASH file, which the real reader then reads. Accepted: read without a violation.
Outcome flashReader(const std::uint8_t* data, std::size_t size);

}  // namespace amrcast::fuzz
