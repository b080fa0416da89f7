// Entry points of the fuzz targets (DESIGN §8 hardening): each takes arbitrary bytes and must
// answer with a clean error or a result — never a crash, a hang or undefined behaviour. The same
// functions run the corpus and every regression input in the ordinary test suite.
#pragma once

#include <cstddef>
#include <cstdint>

namespace amrcast::fuzz {

int q8Reader(const std::uint8_t* data, std::size_t size);
int manifestReader(const std::uint8_t* data, std::size_t size);
int transferFunctionParser(const std::uint8_t* data, std::size_t size);
int cameraParser(const std::uint8_t* data, std::size_t size);
// The bytes describe a block table (dimensionality, block size, levels, node types, boxes,
// gid); it is placed on lattices, linked and validated.
int blockTable(const std::uint8_t* data, std::size_t size);

}  // namespace amrcast::fuzz
