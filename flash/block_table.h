// What a file says about its blocks, before any of it is trusted, and the step that turns it
// into a linked Hierarchy while checking geometry and the file's own links (gid) against it.
#pragma once

#include <string>
#include <vector>

#include "common/hierarchy.h"

namespace amrcast::flash {

// The FLASH grid unit that wrote a file (docs/flash-input.md): PARAMESH, the AMR one, whose gid
// holds 1-based links; or the Uniform Grid (setups with +ug), one level-1 block per processor
// on the iprocs x jprocs x kprocs grid, whose gid holds 0-based block ids, boundary codes on the
// domain's faces and in the parent and child slots, and the y pair as (+y, -y).
enum class GridUnit { kParamesh, kUniformGrid };
const char* toString(GridUnit unit);

struct BlockTable {
  int dims = 3;
  Index3 blockCells{8, 8, 8};
  std::vector<int> refineLevel;  // 1-based, as PARAMESH writes it
  std::vector<int> nodeType;     // 1 leaf, 2 parent of a leaf, 3 other ancestor
  std::vector<Box3> bbox;
  std::vector<Vec3> center;  // "coordinates"; empty when the file has none
  std::vector<Vec3> size;    // "block size"; empty when the file has none
  // blocks × gidWidth, 1-based links; empty when the file has none. gidWidth is
  // gidWidthFor(dims), or gidWidthFor(3) for writers that use the 3D layout in every run.
  std::vector<int> gid;
  int gidWidth = 0;
  GridUnit gridUnit = GridUnit::kParamesh;
  Index3 processorGrid{0, 0, 0};  // Uniform Grid: iprocs, jprocs, kprocs when the file says
  // Relative precision of the stored geometry: 2^-24 for float32 plot files, 2^-53 for float64.
  double geometryEpsilon = 0x1p-53;
};

struct BuildResult {
  Hierarchy hierarchy;
  std::vector<Violation> violations;
  bool usable = false;  // false when the geometry is too broken to place the blocks at all
};

// Places every block on its level's lattice from the bounding boxes (to the precision the file
// stores), derives the domain and root-block grid, links the tree and cross-checks the gid
// table, "block size" and "coordinates" against that geometry. Structure rules (tiling,
// balance) are left to validateStructure().
BuildResult buildHierarchy(const BlockTable& table);

// Which unit wrote the table: the Uniform Grid when every block is at refine level 1 and the
// file has iprocs but no lrefine_max among its parameters, or (files without them) a setup
// call naming +ug, or a gid of 0-based ids (a 0 among the face links) or without PARAMESH's -1
// parent links.
GridUnit detectGridUnit(const BlockTable& t, bool hasLrefineMax, bool hasIprocs,
                        const std::string& setupCall);

// Number of gid columns PARAMESH writes for a dimensionality: faces, parent, children.
inline int gidWidthFor(int dims) {
  return 2 * dims + 1 + (1 << dims);
}

}  // namespace amrcast::flash
