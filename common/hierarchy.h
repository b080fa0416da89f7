// The block-structured AMR hierarchy (DESIGN §2): blocks on integer lattices per level, derived
// parent/child/neighbour links, cell-centred fields, and the validation of every rule.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/geometry.h"
#include "common/large_buffer.h"

namespace amrcast {

// Deepest level any lattice arithmetic here supports (2^kMaxLevel blocks per root edge).
constexpr int kMaxLevel = 40;

struct Block {
  int level = 0;  // 0-based: PARAMESH "refine level" minus one
  Index3 coord;   // lower corner in units of level-`level` blocks
  bool leaf = true;
  int parent = -1;  // index into Hierarchy::blocks; -1 for a root block
  // PARAMESH child order, x fastest: child c has offset (c&1, (c>>1)&1, (c>>2)&1).
  // Only the first 2^dims entries are used; -1 where there is no child.
  std::array<int, 8> children{-1, -1, -1, -1, -1, -1, -1, -1};
  // Same-level face neighbours -x,+x,-y,+y,-z,+z; -1 where the mesh is coarser or at the boundary.
  std::array<int, 6> neighbors{-1, -1, -1, -1, -1, -1};
};

struct Variable {
  std::string name;
  // blocks × cells; inside a block x is fastest: index (k*nyb + j)*nxb + i (FLASH's layout).
  FloatBuffer data;
};

// One broken rule, naming the block (-1: the file as a whole) and the rule.
struct Violation {
  int block = -1;  // 0-based index; printed 1-based, as FLASH's gid numbers blocks
  int level = -1;  // 0-based level of that block, printed as the 1-based refine level
  Index3 coord;
  std::string rule;  // short stable identifier, e.g. "unbalanced"
  std::string message;
  std::string toString() const;
};

struct Hierarchy {
  int dims = 3;  // refinement happens along the first `dims` axes only
  Box3 domain{{0, 0, 0}, {1, 1, 1}};
  Index3 rootBlocks{1, 1, 1};  // FLASH nblockx × nblocky × nblockz
  Index3 blockCells{8, 8, 8};  // FLASH nxb × nyb × nzb
  std::vector<Block> blocks;
  std::vector<Variable> variables;

  int levelCount() const;
  std::int64_t cellsPerBlock() const { return blockCells.i * blockCells.j * blockCells.k; }
  int childCount() const { return 1 << dims; }
  // Blocks per axis on the level-`level` lattice.
  Index3 levelBlocks(int level) const;
  Vec3 blockExtent(int level) const;
  Vec3 cellSize(int level) const;
  Box3 blockBox(const Block& b) const;
  std::int64_t leafCount() const;

  // Index of the block at (level, coord), or -1. Valid after link().
  int find(int level, Index3 coord) const;
  // Rebuilds the lookup and every parent/child/neighbour link from levels and coordinates.
  // Duplicate (level, coord) pairs are reported as violations and the later block is not indexed.
  std::vector<Violation> link();
  // Splits leaf b into its 2^dims children (appended, leaves), keeping every link and the lookup
  // up to date without relinking the whole hierarchy. Requires a linked hierarchy.
  void split(int b);

  const Variable* variable(const std::string& name) const;
  Variable* variable(const std::string& name);

 private:
  // (level, coordinates) → block; keyed by the exact values, so that distinct blocks never
  // collide (a hash collision only shares a bucket).
  struct Key {
    int level;
    Index3 c;
    bool operator==(const Key& o) const { return level == o.level && c == o.c; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  std::unordered_map<Key, int, KeyHash> index_;
};

// Structural rules of DESIGN §2 on a linked hierarchy: levels contiguous from 0, every
// non-root block's parent present, children exactly tiling their parent, the roots and so the
// leaves tiling the domain, leaf flags matching the tree, and (unless allowUnbalanced) 2:1
// balance across faces, edges and corners.
struct ValidateOptions {
  bool allowUnbalanced = false;
  std::size_t maxViolations = 100;  // stop collecting after this many
};
std::vector<Violation> validateStructure(const Hierarchy& h, const ValidateOptions& options = {});

// NaN and ±Inf cells of every loaded variable, one violation per (variable, block).
std::vector<Violation> findNonFinite(const Hierarchy& h, std::size_t maxViolations = 100);

// What leafRange() and findNonFinite() find in one variable, fed a run of blocks at a time, so
// that a variable can be streamed through in chunks of any size with the same answers.
class FieldScan {
 public:
  FieldScan(const Hierarchy& h, std::string name, std::size_t maxViolations = 100);
  // The cells of blocks first … first + count − 1, back to back (x fastest in each block).
  void add(int first, int count, const float* cells);
  double min() const { return min_; }  // over finite leaf cells: min() > max() when none
  double max() const { return max_; }
  std::vector<Violation>& violations() { return violations_; }

 private:
  const Hierarchy& h_;
  std::string name_;
  std::size_t maxViolations_;
  double min_, max_;
  std::vector<Violation> violations_;
};

// Parents get the average of their children, finest level first (FLASH's node type 3 blocks may
// hold stale data). Fields must be loaded for every block.
void restrictToParents(Hierarchy& h);
// One parent's cells from its children's (children[c]: PARAMESH slot c's cells), as
// restrictToParents() computes them; cells of a slot without a child keep dst's value.
void restrictBlock(const Hierarchy& h, const Block& parent, const float* const* children,
                   float* dst);

// The finite range of a variable over the leaves' cells: lo > hi when there is none.
void leafRange(const Hierarchy& h, const Variable& v, double* lo, double* hi);

// Offset of PARAMESH child slot c within its parent, in child-level blocks.
inline Index3 childOffset(int c) {
  return {c & 1, (c >> 1) & 1, (c >> 2) & 1};
}

}  // namespace amrcast
