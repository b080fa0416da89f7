// Per-level OpenVDB grids (DESIGN §4): `<var>.L<ℓ>` FloatGrids whose index coordinates are the
// level-ℓ vertex indices (voxel size h_ℓ, origin domain.lo), and `blocks.L<ℓ>` Int32Grids with
// one voxel per block (1 leaf, 2 parent). OpenVDB stays behind this header.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/hierarchy.h"
#include "convert/vertex_field.h"

namespace amrcast::convert {

// Writes every variable's per-level grids and the topology grids to `path` atomically.
void writeLevelsVdb(const std::string& path, const Hierarchy& h,
                    const std::vector<std::pair<std::string, const VertexField*>>& fields);

// Writes a dense lattice (x fastest, `verts` per axis) as one FloatGrid named `name` with voxel
// size `voxel` and origin `origin`.
void writeDenseVdb(const std::string& path, const std::string& name, const float* values,
                   Index3 verts, Vec3 voxel, Vec3 origin);

// Read access to a .vdb file written above, for tests and tools.
class VdbFile {
 public:
  // Reads the named grids only (all when empty).
  explicit VdbFile(const std::string& path, const std::vector<std::string>& grids = {});
  ~VdbFile();
  std::vector<std::string> gridNames() const;
  // Value and activity of a voxel; throws Error for an unknown grid.
  float floatValue(const std::string& grid, Index3 ijk, bool* active = nullptr) const;
  int intValue(const std::string& grid, Index3 ijk, bool* active = nullptr) const;
  std::int64_t activeVoxels(const std::string& grid) const;
  // Copies the FloatGrid values of the box [origin, origin + size) into out (x fastest).
  void floatBox(const std::string& grid, Index3 origin, Index3 size, float* out) const;
  std::string metadata(const std::string& grid, const std::string& key) const;  // as text
  Vec3 voxelSize(const std::string& grid) const;
  Vec3 indexToWorld(const std::string& grid, Index3 ijk) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace amrcast::convert
