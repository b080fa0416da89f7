// One variable's cell → vertex pass in bounded memory (docs/conversion.md, "Streaming"): the
// cells are read a window of blocks at a time, in Morton order, with the halo each window's
// vertices need (vertexDependencies()), and every block's float vertex brick goes to a spill
// file in block order. The bricks are bit for bit those of computeVertexField() on the whole
// variable, after the same repair of non-finite values and restriction to the parents.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/hierarchy.h"
#include "convert/vertex_field.h"
#include "dataset/q8_cache.h"

namespace amrcast::render {
class Communicator;
}

namespace amrcast::convert {

// The file's cells of the given blocks (sorted, 0-based), back to back: a file variable's, or
// a derived one computed from its operands' cells.
using CellReader = std::function<FloatBuffer(const std::vector<int>& blocks)>;

struct StreamOptions {
  std::string input;  // for messages
  std::string name;   // the variable
  dataset::NonFinitePolicy nonFinite = dataset::NonFinitePolicy::kError;
  VertexOptions vertex;
  int windowBlocks = 4096;  // blocks per window, halo not counted
  // Under mpirun: each rank scans its share of the blocks in file order and converts its share
  // of the Morton order, writing those bricks into the one spill file (which rank 0 created);
  // ranges and counts are combined, so that every rank returns the same StreamedField.
  // Collective. Every rank still restricts every parent (reading every leaf once).
  render::Communicator* comm = nullptr;
};

struct StreamedField {
  std::uint64_t nonFiniteRepaired = 0;
  double parentMaxDifference = 0;  // between the file's parents and their restriction
  float cellMin = 0, cellMax = 0;  // over the leaves' (repaired) cells
  float vertexMin = 0, vertexMax = 0;
  double smallestPositive = 0;  // of the vertex values; 0 when none is positive
};

// Writes block b's brick ((n+1)³ floats; one layer in 2D) at b · brick bytes of `spillPath`
// (created, or under mpirun opened: createSpill() made it).
// Throws ValidationError for non-finite cells under kError, as the in-memory pass does.
StreamedField streamVertexField(const Hierarchy& h, const CellReader& read,
                                const StreamOptions& options, const std::string& spillPath);

// Creates an empty spill file for every block's brick (rank 0, before a collective pass).
void createSpill(const std::string& spillPath);

// The conversion's repair of non-finite cells, given the variable's finite range [lo, hi]:
// zero, or (clamp) NaN and −Inf to lo and +Inf to hi. And its refusal under kError, naming the
// first bad block (0-based here) and the count.
void repairNonFinite(FloatBuffer& data, float lo, float hi, dataset::NonFinitePolicy policy);
std::string nonFiniteError(const std::string& input, std::int64_t firstBlock,
                           const std::string& name, std::uint64_t count);

// The blocks in Morton order of their lower corner at the finest level (coarser first at one
// corner): windows of consecutive blocks in it are compact, so their halos are small.
std::vector<int> mortonOrder(const Hierarchy& h);

// Reads bricks back from a spill file: `count` bricks from block `first` into out.
// Under mpirun, this rank's share [first, last) of n items (consecutive, balanced by count);
// all of them in one process.
std::pair<std::size_t, std::size_t> shareOf(const render::Communicator* comm, std::size_t n);

class SpillReader {
 public:
  SpillReader(const std::string& path, std::size_t brickFloats);
  ~SpillReader();
  SpillReader(const SpillReader&) = delete;
  SpillReader& operator=(const SpillReader&) = delete;
  void read(std::size_t first, std::size_t count, float* out) const;

 private:
  std::string path_;
  int fd_ = -1;
  std::size_t brickFloats_;
};

}  // namespace amrcast::convert
