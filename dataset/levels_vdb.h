// Per-level OpenVDB grids (DESIGN §4): `<var>.L<ℓ>` FloatGrids whose index coordinates are the
// level-ℓ vertex indices (voxel size h_ℓ, origin domain.lo), and `blocks.L<ℓ>` FloatGrids with
// one voxel per block (1 leaf, 2 parent): grid types Debian's pyopenvdb reads. OpenVDB stays behind
// this header, in a library of its own (amrcast_dataset_vdb) that a renderer loads only when it
// reads float data (float_grids.h).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/hierarchy.h"

namespace amrcast::dataset {

// One variable's vertex bricks, one per block of the hierarchy in its order: `verts` per axis,
// x fastest, block b's brick at data + b · verts.i · verts.j · verts.k.
struct VertexBricks {
  std::string name;
  Index3 verts;
  const float* data = nullptr;
  // Where data is null: copies block b's brick into out (a streamed conversion's spill file).
  std::function<void(int block, float* out)> read;
};

// Writes every variable's per-level grids and the topology grids to `path` atomically, one
// grid at a time: only one level grid of one variable is in memory at once.
void writeLevelsVdb(const std::string& path, const Hierarchy& h,
                    const std::vector<VertexBricks>& fields);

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
  // A topology grid's value at a block: 1 leaf, 2 parent, 0 none.
  int blockKind(const std::string& grid, Index3 ijk, bool* active = nullptr) const;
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

}  // namespace amrcast::dataset
