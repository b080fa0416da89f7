// manifest.json, the description of a dataset folder (docs/formats.md): one type, written by
// amrcast-convert and read by every tool, with every field checked before it is trusted. Its
// keys are spelled in manifest.cc only.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast::dataset {

// The FLASH file a dataset was converted from.
struct ManifestInput {
  std::string path;
  std::uint64_t bytes = 0;
  std::uint32_t crc32 = 0;
  int formatVersion = 0;
  std::string flashVersion, fileType, precision;
  double time = 0;
  std::int64_t nstep = 0;
};

// The conversion's options, as given.
struct ManifestOptions {
  std::vector<std::string> variables;
  std::string quantize = "linear";
  double logFloor = 0;
  bool uniform = false;
  std::vector<std::string> uniformVariables;
  bool uniformVdb = false;
  std::string nonFinite = "error";
  bool allowUnbalanced = false;
  std::uint64_t maxMemory = 0;
  int threads = 0;
  std::string compress = "none";  // the .q8 files' codec (--compress)
  bool floatCache = false;        // <var>.f32 written (absent before session 14: false)
};

struct ManifestLevel {
  int level = 1;  // the refine level, from 1 at the root (as FLASH counts)
  std::int64_t blocks = 0, leaves = 0;
  Vec3 cellSize;
};

struct ManifestVariable {
  std::string name;
  std::string derived;                  // amrcast-convert --derive's expression; "" for the file's
  double cellMin = 0, cellMax = 0;      // over the leaves' cells
  double vertexMin = 0, vertexMax = 0;  // over every stored vertex
  std::uint64_t nonFiniteRepaired = 0;
  double parentMaxDifference = 0;  // file's parent values against the children's average
  // The quantizer of its .q8 files.
  std::string mapping = "linear";  // linear | log
  double quantMin = 0, quantMax = 0, quantFloor = 0, quantStep = 0;
  // The .f32 and uniform ones empty when not written.
  std::string q8File, f32File, uniformQ8File, uniformVdbFile;
  std::uint64_t q8Bytes = 0, f32Bytes = 0, uniformQ8Bytes = 0, uniformVdbBytes = 0;
};

struct ManifestOutput {
  std::string file;
  std::uint64_t bytes = 0;
};

// The paper's storage comparison (DESIGN §4), per variable: formulas beside measured sizes.
struct StorageTable {
  std::uint64_t blocks = 0, leaves = 0, blockCells = 0, blockVertices = 0;
  int levels = 0;
  double cellFloatBytes = 0, leafCellFloatBytes = 0, vertexFloatBytes = 0, vertexU8Bytes = 0;
  double q8Bytes = 0, vdbBytes = 0;  // measured
  double uniformCells = 0, uniformVertices = 0, uniformFloatBytes = 0, uniformU8Bytes = 0,
         uniformCellFloatBytes = 0;
  double ratioUniformU8ToQ8 = 0, ratioUniformFloatToVertexFloat = 0,
         ratioUniformCellsToAmrCells = 0, ratioUniformFloatToVdb = 0;
  std::optional<double> uniformQ8Bytes, uniformVdbBytes;  // measured, when written
  std::optional<double> f32Bytes;                         // the .f32 caches, when written
};

struct ConversionTimings {
  double open = 0, read = 0, vertex = 0, q8 = 0, uniform = 0, vdb = 0, total = 0;  // seconds
};

struct Manifest {
  std::string folder;  // where it was read from (not stored)
  std::string text;    // the JSON as stored (not stored)
  std::string created, command;
  ManifestInput input;
  ManifestOptions options;
  std::string vertexMode = "conforming";  // options.vertex_mode
  // 2: a 2D dataset, one vertex layer per block (block_size and uniform_lattice have 1 along
  // z). Absent in the file: 3.
  int dims = 3;
  // FLASH's geometry: cartesian, or for a 2D dataset cylindrical (r, z), polar (r, phi) or
  // spherical (r, theta); its domain is then in those coordinates. Absent in the file: cartesian.
  std::string geometry = "cartesian";
  Box3 domain;
  Index3 rootBlocks, blockSize, uniformLattice;
  int levels = 0;
  std::int64_t blocks = 0, leaves = 0;
  std::vector<ManifestLevel> perLevel;
  std::vector<ManifestVariable> variables;
  std::vector<ManifestOutput> outputs;
  StorageTable storage;
  ConversionTimings timings;
  std::uint64_t peakRssBytes = 0;

  const ManifestVariable* variable(const std::string& name) const;
};

// The names of a geometry's coordinates, in axis order: x y z; r z phi; r phi z; r theta phi.
// Throws FormatError for an unknown geometry.
std::array<std::string, 3> coordinateNames(const std::string& geometry);

// The version this build writes and reads; an older or newer file is refused with both named.
constexpr int kManifestVersion = 2;  // 2: levels numbered from 1 (levels.vdb names, per_level)

// The JSON text of a manifest (what writeManifest stores).
std::string toJson(const Manifest& m);
// Writes folder/manifest.json atomically.
void writeManifest(const std::string& folder, const Manifest& m);
// Throws FormatError naming the folder and the field.
Manifest readManifest(const std::string& folder);
// The same checks on JSON text (for tests and fuzzing); `where` names it in errors.
Manifest parseManifest(const std::string& text, const std::string& where);

}  // namespace amrcast::dataset
