// Reading a dataset folder's manifest.json (written by amrcast-convert), with every field the
// tools use checked before it is trusted.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace amrcast {

struct ManifestVariable {
  std::string name;
  double vertexMin = 0, vertexMax = 0;
  std::string mapping;  // linear | log
  std::string q8File, uniformQ8File, uniformVdbFile;
  std::uint64_t q8Bytes = 0, uniformQ8Bytes = 0, uniformVdbBytes = 0;
};

struct Manifest {
  std::string folder;
  std::string text;  // the JSON as stored
  int levels = 0;
  std::int64_t blocks = 0, leaves = 0;
  Box3 domain;
  Index3 rootBlocks, blockSize, uniformLattice;
  std::string vertexMode;
  std::string inputPath;
  std::vector<ManifestVariable> variables;
  std::map<std::string, double> storage;  // the storage table, by key
  const ManifestVariable* variable(const std::string& name) const;
};

// Throws FormatError naming the folder and the field.
Manifest readManifest(const std::string& folder);
// The same checks on JSON text (for tests and fuzzing); `where` names it in errors.
Manifest parseManifest(const std::string& text, const std::string& where);

}  // namespace amrcast
